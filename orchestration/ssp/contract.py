"""Does an FMU fit one of our component sockets? The check a user runs before a swap.

    report = check_contract("sensors", "vendor/IdealSensors.fmu")
    print(report.format()); assert report.ok

The socket is the component's interface table (fmus/<component>/interface.py): every input
and output there is a required connector. The FMU fits when
  - it is a valid FMI 2.0 co-simulation FMU (fmpy's validation, XML schema included, finds
    no problem);
  - each required connector exists under the same name with the same causality and type;
  - each Real connector's unit is ours or convertible to ours the way SSP 1.0 converts
    units (same base-unit exponents; SI = factor * x + offset): a convertible unit is
    reported with its conversion, not rejected, because the SSP connection can carry it;
  - a short run of the FMU alone, with our interface's start values on its inputs, gives
    finite outputs (the run happens in a child process, so an FMU that crashes cannot take
    the checker down with it).
Extra connectors and missing or extra parameters do not stop a swap; they are listed (a
vendor model rarely exposes our parameters).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

from orchestration.engine.child import Crash, run_cases
from orchestration.engine.values import variable_unit
from orchestration.names import COMPONENTS
from orchestration.names import component as canonical
_BASES = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
SMOKE_STEPS = 10
SMOKE_STEP_SIZE = 0.1  # s


def socket(component: str):
    """Our interface table for `component`."""
    if component == "plant":
        from fmus.plant.interface import PLANT as itf
    elif component == "sensors":
        from fmus.sensors.interface import SENSORS as itf
    elif component == "adcs_fsw":
        from fmus.adcs_fsw.interface import ADCS_FSW as itf
    else:
        raise ValueError(f"unknown component {component!r}: one of {', '.join(COMPONENTS)}")
    return itf


@dataclass(frozen=True)
class Mismatch:
    name: str
    kind: str  # "missing", "causality", "type" or "unit"
    expected: str
    found: str

    def __str__(self):
        if self.kind == "missing":
            return f"{self.name}: missing (expected {self.expected})"
        return f"{self.name}: {self.kind} is {self.found}, expected {self.expected}"


@dataclass(frozen=True)
class UnitConversion:
    """value in our unit = factor * value in the FMU's unit + offset."""
    name: str
    unit: str
    fmu_unit: str
    factor: float
    offset: float = 0.0

    def __str__(self):
        off = f" + {self.offset:.9g}" if self.offset else ""
        return (f"{self.name}: FMU unit {self.fmu_unit!r}, ours {self.unit!r}: "
                f"x[{self.unit}] = {self.factor:.12g} x[{self.fmu_unit}]{off}")


@dataclass
class SmokeRun:
    ok: bool
    steps: int
    step_size: float
    message: str = ""
    non_finite: list[str] = field(default_factory=list)
    outputs: dict = field(default_factory=dict)  # last values of the checked outputs
    log: list[str] = field(default_factory=list)


@dataclass
class ContractReport:
    component: str
    fmu: str
    model_name: str = ""
    problems: list[str] = field(default_factory=list)
    mismatches: list[Mismatch] = field(default_factory=list)
    conversions: list[UnitConversion] = field(default_factory=list)
    extra_connectors: list[str] = field(default_factory=list)
    missing_parameters: list[str] = field(default_factory=list)  # base names
    extra_parameters: list[str] = field(default_factory=list)
    smoke: SmokeRun | None = None

    @property
    def ok(self) -> bool:
        # without a smoke run (--no-smoke) the verdict rests on the connectors alone
        return not self.problems and not self.mismatches and (self.smoke is None or self.smoke.ok)

    def format(self) -> str:
        lines = [f"{self.fmu} ({self.model_name or '?'}) in the {self.component} socket: "
                 f"{'FITS' if self.ok else 'DOES NOT FIT'}"]

        def block(title, items, inline=False):
            if not items:
                return
            lines.append(f"  {title} ({len(items)}):")
            if inline:
                lines.extend(textwrap.wrap(", ".join(map(str, items)), 96,
                                           initial_indent="    ", subsequent_indent="    "))
            else:
                lines.extend(f"    {x}" for x in _collapse(items))
        block("FMU problems", self.problems)
        block("connector mismatches", self.mismatches)
        block("unit conversions (allowed, applied by the SSP connection)", self.conversions)
        block("extra connectors (ignored)", self.extra_connectors, inline=True)
        block("our parameters the FMU does not expose (its own values apply)",
              self.missing_parameters, inline=True)
        block("parameters only the FMU has", self.extra_parameters, inline=True)
        s = self.smoke
        if s is None:
            lines.append("  smoke run: not run")
        else:
            lines.append(f"  smoke run ({s.steps} steps of {s.step_size:g} s, our start values on "
                         f"the inputs): {'finite outputs' if s.ok else 'FAILED'}"
                         + (f": {s.message}" if s.message else ""))
            if s.non_finite:
                lines.append(f"    non-finite outputs: {', '.join(s.non_finite)}")
        return "\n".join(lines)


def _collapse(items) -> list[str]:
    """One line for the scalars of a vector that share a finding: q_BI[1..4]: ..."""
    out, prev = [], None
    for x in items:
        name = getattr(x, "name", None)
        key = (name.split("[")[0], str(x).replace(name, "")) if name and "[" in name else None
        if key is not None and prev is not None and key == prev[0]:
            prev[2] = name
        else:
            prev = [key, x, name]
            out.append(prev)
    lines = []
    for key, x, last in out:
        text = str(x)
        if key is not None and last != x.name:
            text = text.replace(x.name, f"{x.name[:-1]}..{last[len(key[0]) + 1:]}", 1)
        lines.append(text)
    return lines


# ---------------------------------------------------------------------------- units
def _definition(unit: str, fmu_units: dict):
    """(base exponents, factor, offset) of `unit`: the FMU's own definition first, then the
    project's table; None when neither knows it."""
    if unit in ("", "1"):
        return (0,) * len(_BASES), 1.0, 0.0
    bu = fmu_units.get(unit)
    if bu is not None:
        return tuple(getattr(bu, b) for b in _BASES), float(bu.factor), float(bu.offset)
    from fmus.common.units import UNITS
    if unit in UNITS:
        d = UNITS[unit]
        return (tuple(d.get(b, 0) for b in _BASES), float(d.get("factor", 1.0)),
                float(d.get("offset", 0.0)))
    return None


def unit_conversions(md, units: dict[str, str]) -> dict[str, tuple[float, float]]:
    """{name: (factor, offset)} for the Real variables of the modelDescription `md` whose unit
    is not ours (`units`: name -> our unit) but converts to it: ours = factor * theirs + offset."""
    fmu_units = {u.name: u.baseUnit for u in md.unitDefinitions if u.baseUnit is not None}
    out = {}
    for sv in md.modelVariables:
        if sv.type == "Real" and sv.name in units:
            found = _compare_units(sv.name, units[sv.name], variable_unit(sv), fmu_units)
            if isinstance(found, UnitConversion):
                out[sv.name] = (found.factor, found.offset)
    return out


def _compare_units(name, ours, theirs, fmu_units):
    """None if identical, a UnitConversion if convertible, a Mismatch otherwise."""
    if ours == theirs and (theirs not in fmu_units or _definition(theirs, fmu_units) == _definition(theirs, {})):
        return None
    a, b = _definition(ours, {}), _definition(theirs, fmu_units)
    if a is None or b is None or a[0] != b[0]:
        why = "unknown unit" if b is None else "different base units"
        return Mismatch(name, "unit", repr(ours), f"{theirs!r} ({why})")
    (_, fa, oa), (_, fb, ob) = a, b
    if fa == fb and oa == ob:
        return None
    return UnitConversion(name, ours, theirs, fb / fa, (ob - oa) / fa)


# ---------------------------------------------------------------------------- the check
def check_contract(component: str, fmu_path, smoke: bool = True) -> ContractReport:
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    component = canonical(component, "check_contract")
    itf = socket(component)
    report = ContractReport(component, str(fmu_path))
    try:
        report.problems += validate_fmu(str(fmu_path))
        md = read_model_description(str(fmu_path), validate=False)
    except Exception as err:  # noqa: BLE001 - not an FMU we can read: that is the finding
        report.problems.append(f"cannot read the FMU: {err}")
        return report
    report.model_name = md.modelName
    if md.fmiVersion != "2.0":
        report.problems.append(f"fmiVersion {md.fmiVersion}: the sockets are FMI 2.0")
    if md.coSimulation is None:
        report.problems.append("no CoSimulation interface")
    theirs = {v.name: v for v in md.modelVariables}
    fmu_units = {u.name: u.baseUnit for u in md.unitDefinitions if u.baseUnit is not None}

    required = [(n, v, k) for n, v, k in itf.scalars if v.causality in ("input", "output")]
    usable = []  # (scalar name, our var, offset, their variable, conversion or None)
    for name, var, k in required:
        tv = theirs.get(name)
        if tv is None:
            report.mismatches.append(Mismatch(name, "missing", f"{var.causality} {var.type}", ""))
            continue
        bad = False
        if tv.causality != var.causality:
            report.mismatches.append(Mismatch(name, "causality", var.causality, tv.causality))
            bad = True
        if tv.type != var.type:
            report.mismatches.append(Mismatch(name, "type", var.type, tv.type))
            bad = True
        conv = None
        if not bad and var.type == "Real":
            found = _compare_units(name, var.unit, variable_unit(tv), fmu_units)
            if isinstance(found, Mismatch):
                report.mismatches.append(found)
                bad = True
            elif found is not None:
                report.conversions.append(found)
                conv = found
        if not bad:
            usable.append((name, var, k, tv, conv))

    ours = {n for n, _, _ in itf.scalars}
    report.extra_connectors = [f"{n} ({v.causality} {v.type})" for n, v in theirs.items()
                               if v.causality in ("input", "output") and n not in ours]
    params = {n: v.name for n, v, _ in itf.scalars if v.causality == "parameter"}
    report.missing_parameters = sorted({base for n, base in params.items() if n not in theirs},
                                       key=[v.name for v in itf.variables].index)
    report.extra_parameters = [n for n, v in theirs.items()
                               if v.causality == "parameter" and n not in ours]
    if smoke and not report.problems:
        report.smoke = _smoke(fmu_path, usable)
    return report


def _smoke(fmu_path, usable) -> SmokeRun:
    """Run the FMU alone in a child process and report what it gave."""
    inputs, outputs = {}, []
    for name, var, k, tv, conv in usable:
        if var.causality == "input":
            x = var.flat_start()[k]
            if conv is not None:  # our start value expressed in the FMU's unit
                x = (x - conv.offset) / conv.factor
            inputs[name] = x
        else:
            outputs.append(name)
    job = {"fmu": str(fmu_path), "inputs": inputs, "outputs": outputs,
           "steps": SMOKE_STEPS, "h": SMOKE_STEP_SIZE}
    [run] = run_cases("orchestration.ssp.contract:_smoke_child", [job])
    if isinstance(run, Crash):
        return SmokeRun(False, 0, SMOKE_STEP_SIZE, run.message)
    return SmokeRun(**run)


def _smoke_child(job: dict, workdir) -> dict:
    """In the child process: instantiate, initialise with the inputs, step, read outputs."""
    from orchestration.engine.fmu_driver import FmuDriver

    run = {"ok": False, "steps": 0, "step_size": job["h"], "message": "", "non_finite": [],
           "outputs": {}, "log": []}
    where, fmu = "fmi2Instantiate", None
    try:
        fmu = FmuDriver(job["fmu"], initialise=False, instance_name="contract")
        where = "initialisation"
        fmu.initialise(job["inputs"])
        for n in range(job["steps"]):
            where = f"step {n + 1} at t = {fmu.time:g} s"
            fmu.set(job["inputs"])
            fmu.step(job["h"])
            run["steps"] = n + 1
            for name in job["outputs"]:
                x = fmu.get(name)
                if isinstance(x, float) and not math.isfinite(x) and name not in run["non_finite"]:
                    run["non_finite"].append(name)
                run["outputs"][name] = x
        run["ok"] = not run["non_finite"]
        if run["non_finite"]:
            run["message"] = f"{len(run['non_finite'])} outputs not finite"
    except Exception as err:  # noqa: BLE001 - any failure of the FMU is the finding
        log = fmu.messages if fmu is not None else []
        run["message"] = f"{where}: {err}" + (f" (log: {log[-1][1]})" if log else "")
    finally:
        if fmu is not None:
            run["log"] = [text for _, text in fmu.messages]
            fmu.close()
    return run


# ---------------------------------------------------------------------------- command line
def add_arguments(ap: argparse.ArgumentParser) -> None:
    """The arguments of `adcs-cosim check-contract COMPONENT FILE.fmu`."""
    ap.add_argument("component", type=lambda name: canonical(name, "check-contract"), choices=COMPONENTS)
    ap.add_argument("fmu", type=Path)
    ap.add_argument("--no-smoke", action="store_true", help="skip the short run of the FMU alone")
    ap.add_argument("--json", action="store_true", help="print the report as JSON")


def run(args) -> int:
    """Check, print the report; 0 if the FMU fits, 1 if not."""
    report = check_contract(args.component, args.fmu, smoke=not args.no_smoke)
    if args.json:
        from dataclasses import asdict
        print(json.dumps({**asdict(report), "ok": report.ok}, indent=2, default=str))
    else:
        print(report.format())
    return 0 if report.ok else 1


def main_check_contract(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="adcs-cosim check-contract",
                                 description="Check that an FMU fits one of our component sockets "
                                             "before swapping it in.")
    add_arguments(ap)
    return run(ap.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main_check_contract())
