"""Closed-loop acceptance of a swapped-in FMU: `adcs-cosim test-fmu COMPONENT FILE.fmu
--closed-loop SCENARIO` runs the scenario with FILE.fmu in the component's socket and checks
the run's KPIs against the scenario's requirements.

A requirement is a flattened KPI column with a rule, {max = x}, {min = x} or {} (the value
exists), judged by campaign_report.violation, the rule of the Monte Carlo success criteria.
A scenario's requirements are today the thresholds of its [kpis] tables, as a campaign's
default criteria (montecarlo.default_criteria): the pointing error below threshold_deg from
`after` on (or settled by the end when there is no `after`), the body rate settled below the
detumble threshold. check_requirements() takes any table of that shape.
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass
from pathlib import Path

from orchestration.campaign.montecarlo import default_criteria
from orchestration.campaign.report import flatten, violation
from orchestration.scenario.definition import Scenario, load_scenario


@dataclass
class RequirementCheck:
    requirement: str      # a KPI column, e.g. pointing.settles_at_s
    rule: dict
    value: object
    failure: str | None   # why it is missed, None when met

    @property
    def ok(self) -> bool:
        return self.failure is None

    @property
    def rule_text(self) -> str:
        if "max" in self.rule and "min" in self.rule:
            return f"in [{self.rule['min']:g}, {self.rule['max']:g}]"
        if "max" in self.rule:
            return f"<= {self.rule['max']:g}"
        if "min" in self.rule:
            return f">= {self.rule['min']:g}"
        return "reached (exists)"


def scenario_requirements(sc: Scenario) -> dict[str, dict]:
    return default_criteria(sc.kpis)


def check_requirements(kpis: dict, requirements: dict[str, dict]) -> list[RequirementCheck]:
    """Each requirement against a run's KPIs (summary["kpis"], nested as kpi.evaluate gives)."""
    flat = flatten(kpis)
    return [RequirementCheck(column, rule, flat.get(column), violation(column, flat.get(column), rule))
            for column, rule in requirements.items()]


@dataclass
class ClosedLoopResult:
    scenario: Scenario
    out_dir: Path
    complete: bool
    error: str | None
    checks: list[RequirementCheck]
    warnings: list[str]
    wall_s: float

    @property
    def ok(self) -> bool:
        return self.complete and all(c.ok for c in self.checks)


def closed_loop(component: str, fmu, scenario, *, stop_time: float | None = None, out_dir=None,
                requirements: dict | None = None, progress: bool = False) -> ClosedLoopResult:
    """Run `scenario` with `fmu` in `component`'s socket; its KPIs against `requirements`
    (the scenario's by default). A run that fails misses every requirement."""
    from orchestration.api import run_scenario
    wall0 = _time.perf_counter()
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    result = run_scenario(sc, stop_time=stop_time, out_dir=out_dir, replace={component: Path(fmu)},
                          raise_on_error=False, progress=progress)
    reqs = scenario_requirements(sc) if requirements is None else requirements
    checks = check_requirements(result.kpis if result.complete else {}, reqs)
    return ClosedLoopResult(result.scenario, result.out_dir, result.complete, result.error, checks,
                            result.summary["warnings"], _time.perf_counter() - wall0)
