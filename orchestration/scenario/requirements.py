"""Requirements a scenario declares, and their verdicts on a run's KPIs.

    [[requirements]]
    id = "pointing"                                     # unique in the file
    text = "Pointing error after the initial slew"      # what a person reads
    kpi = "pointing.max_deg"                            # a KPI value, flattened with dots (kpi.flatten)
    max = 2.0                                           # and/or min, in the KPI's unit (kpi_labels)
    paper = "below 2 deg in steady state (Carrara et al.)"    # optional: the source's figure

A vector KPI (`actuators.peak_wheel_torque_Nm`) is judged by its worst element. The margin is
the distance to the nearest limit, positive when the requirement is met; a value the run did
not produce (an error that never settled, a KPI whose signals were not recorded) fails.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from orchestration.analysis.kpi import flatten
from orchestration.analysis.kpi_labels import unit
from orchestration.errors import ScenarioError

_KEYS = {"id", "text", "kpi", "max", "min", "paper"}


@dataclass(frozen=True)
class Requirement:
    id: str
    text: str
    kpi: str
    max: float | None = None
    min: float | None = None
    paper: str = ""

    def rule(self) -> dict:
        """The limits as a campaign criterion ({"max": x} and/or {"min": y})."""
        return {k: v for k, v in (("max", self.max), ("min", self.min)) if v is not None}

    def margin(self, value: float) -> float:
        return min(lim for lim in (self.max - value if self.max is not None else math.inf,
                                   value - self.min if self.min is not None else math.inf))


def parse(tables, where: str, kpis: dict) -> list[Requirement]:
    """The [[requirements]] of a scenario file; each must read a KPI the scenario evaluates."""
    if not isinstance(tables, list):
        raise ScenarioError(f"{where}: requirements must be an array of tables ([[requirements]])")
    out, seen = [], set()
    for i, t in enumerate(tables):
        w = f"{where}: requirements[{i}]"
        if not isinstance(t, dict):
            raise ScenarioError(f"{w} is not a table")
        unknown = set(t) - _KEYS
        if unknown:
            raise ScenarioError(f"{w}: unknown keys {sorted(unknown)} (known: {', '.join(sorted(_KEYS))})")
        for key in ("id", "text", "kpi"):
            if not isinstance(t.get(key), str) or not t[key].strip():
                raise ScenarioError(f"{w}: {key} must be a non-empty string")
        if t["id"] in seen:
            raise ScenarioError(f"{w}: id {t['id']!r} is used twice")
        seen.add(t["id"])
        group = t["kpi"].split(".", 1)[0]
        if group not in kpis:
            raise ScenarioError(f"{w}: kpi {t['kpi']!r} needs [kpis.{group}], which the scenario "
                                f"does not evaluate (it has {', '.join(kpis) or 'none'})")
        limits = {}
        for key in ("max", "min"):
            v = t.get(key)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)):
                raise ScenarioError(f"{w}: {key} = {v!r} is not a finite number")
            limits[key] = float(v) if v is not None else None
        if limits["max"] is None and limits["min"] is None:
            raise ScenarioError(f"{w}: give max, min or both")
        if not isinstance(t.get("paper", ""), str):
            raise ScenarioError(f"{w}: paper must be a string")
        out.append(Requirement(t["id"], t["text"], t["kpi"], limits["max"], limits["min"], t.get("paper", "")))
    return out


def _judged(req: Requirement, flat: dict):
    """(value, element name or None): the KPI value, or a vector KPI's element nearest to failing."""
    if req.kpi in flat:
        return flat[req.kpi], None
    elements = [(k, v) for k, v in flat.items() if k.startswith(req.kpi + "[")]
    if not elements:
        return None, None
    missing = [k for k, v in elements if not _is_number(v)]
    if missing:
        return None, missing[0]
    key, value = min(elements, key=lambda kv: req.margin(kv[1]))
    return value, key[len(req.kpi):]


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def evaluate(requirements: list[Requirement], kpis: dict) -> list[dict]:
    """One row per requirement: id, text, kpi, element, max, min, unit, value, margin, passed,
    paper; the numbers in the KPI's unit."""
    flat = flatten(kpis)
    rows = []
    for req in requirements:
        value, element = _judged(req, flat)
        margin = req.margin(value) if _is_number(value) else None
        rows.append({"id": req.id, "text": req.text, "kpi": req.kpi, "element": element,
                     "max": req.max, "min": req.min, "unit": unit(req.kpi),
                     "value": value if _is_number(value) else None, "margin": margin,
                     "passed": margin is not None and margin >= 0.0, "paper": req.paper})
    return rows


def verdict(rows: list[dict]) -> dict:
    """{"met": n, "failed": m, "all_met": bool}; all_met is None when nothing was required."""
    met = sum(r["passed"] for r in rows)
    return {"met": met, "failed": len(rows) - met, "all_met": (met == len(rows)) if rows else None}
