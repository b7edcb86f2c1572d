"""An FMU's behaviour under misuse, as FMI 2.0 and this project's conventions ask:
  - a NaN on a Real input gives fmi2Error (from fmi2SetReal or the next fmi2DoStep), never
    fmi2Fatal, and never a crash;
  - a call in the wrong state (fmi2DoStep before initialisation, ...) is refused with
    fmi2Error or fmi2Fatal, and never crashes.
Each case runs on a fresh instance in a child process (orchestration/engine/child.py), so an FMU
that crashes fails its case instead of taking the caller down.

    for c in nan_inputs("Vendor.fmu") + wrong_order("Vendor.fmu"):
        print(c.ok, c.case, c.found)
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from orchestration.engine.child import Crash, run_cases

STATUS = {0: "fmi2OK", 1: "fmi2Warning", 2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal"}
ERROR = 3
_T0, _H = 0.0, 0.1
_SETUP = ("setupExperiment", {"startTime": _T0})
_ENTER = ("enterInitializationMode", {})
_EXIT = ("exitInitializationMode", {})
_STEP = ("doStep", {"currentCommunicationPoint": _T0, "communicationStepSize": _H})
# case -> (the calls that set it up, the call in the wrong state)
WRONG_ORDER = {
    "fmi2DoStep right after fmi2Instantiate": ([], _STEP),
    "fmi2DoStep in initialisation mode": ([_SETUP, _ENTER], _STEP),
    "fmi2ExitInitializationMode before fmi2EnterInitializationMode": ([_SETUP], _EXIT),
    "fmi2EnterInitializationMode twice": ([_SETUP, _ENTER], _ENTER),
    "fmi2SetupExperiment after initialisation": ([_SETUP, _ENTER, _EXIT], _SETUP),
    "fmi2DoStep after fmi2Terminate": ([_SETUP, _ENTER, _EXIT, ("terminate", {})], _STEP),
}


@dataclass(frozen=True)
class BehaviourCheck:
    case: str
    ok: bool
    found: str      # what the FMU did


def nan_inputs(fmu, inputs: list[str] | None = None, values: dict | None = None) -> list[BehaviourCheck]:
    """NaN on each of `inputs` (Real input scalars; default: the first scalar of every Real
    input variable) after initialising with `values`."""
    if inputs is None:
        from fmpy import read_model_description
        firsts: dict[str, str] = {}
        for v in read_model_description(str(fmu), validate=False).modelVariables:
            if v.causality == "input" and v.type == "Real":
                firsts.setdefault(v.name.split("[")[0], v.name)
        inputs = list(firsts.values())
    cases = [(str(fmu), name, values or {}) for name in inputs]
    return [_nan_verdict(name, r) for name, r in zip(inputs, run_cases(f"{__name__}:_nan_case", cases))]


def _nan_case(case, workdir: Path):
    from orchestration.engine.fmu_driver import FmuDriver
    fmu, name, values = case
    try:
        d = FmuDriver(fmu, values=values)
    except Exception as err:  # noqa: BLE001 - an FMU that cannot start fails the case
        return "setup", str(err)
    with d:
        vr, logged = d.variables[name].valueReference, len(d.messages)
        set_status = d.status("setReal", [vr], [float("nan")])
        step_status = None if set_status >= ERROR else d.status(_STEP[0], **_STEP[1])
        return set_status, step_status, d.cause(logged)


def _nan_verdict(name: str, r) -> BehaviourCheck:
    case = f"NaN on {name}"
    if isinstance(r, Crash):
        return BehaviourCheck(case, False, r.message)
    if r[0] == "setup":
        return BehaviourCheck(case, False, f"could not initialise the FMU first: {r[1]}")
    set_status, step_status, message = r
    first = set_status if set_status >= ERROR else step_status
    found = f"fmi2SetReal {STATUS[set_status]}" + (
        f", fmi2DoStep {STATUS[step_status]}" if step_status is not None else "")
    found += f": {message}" if first >= ERROR and message else ""
    if first < ERROR:
        found += ": the NaN was accepted"
    return BehaviourCheck(case, first == ERROR, found)


def wrong_order(fmu) -> list[BehaviourCheck]:
    """Each WRONG_ORDER case on a fresh instance."""
    results = run_cases(f"{__name__}:_order_case", [(str(fmu), case) for case in WRONG_ORDER])
    return [_order_verdict(case, r) for case, r in zip(WRONG_ORDER, results)]


def _order_case(case, workdir: Path):
    from orchestration.engine.fmu_driver import FmuDriver
    fmu, name = case
    prefix, wrong = WRONG_ORDER[name]
    try:
        d = FmuDriver(fmu, initialise=False)
    except Exception as err:  # noqa: BLE001
        return "setup", f"fmi2Instantiate: {err}"
    with d:
        for call in prefix:
            logged = len(d.messages)
            if (status := d.status(call[0], **call[1])) >= ERROR:
                return "setup", f"{call[0]} {STATUS[status]}: {d.cause(logged)}"
        logged = len(d.messages)
        status = d.status(wrong[0], **wrong[1])
        return status, d.cause(logged)


def _order_verdict(case: str, r) -> BehaviourCheck:
    if isinstance(r, Crash):
        return BehaviourCheck(case, False, r.message)
    if r[0] == "setup":
        return BehaviourCheck(case, False, f"could not set the case up: {r[1]}")
    status, message = r
    if status >= ERROR:
        return BehaviourCheck(case, True, f"refused, {STATUS[status]}" + (f": {message}" if message else ""))
    return BehaviourCheck(case, False, f"accepted ({STATUS[status]})")
