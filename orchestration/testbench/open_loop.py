"""Drive one FMU alone with a socket trace's inputs (open loop) and collect its outputs.

    rep = replay("Vendor.fmu", Trace.read("trace_sensors.parquet"))
    rep.outputs["gyro_w_B[1]"]      # one value per trace row, NaN after a failure

The FMU gets what the recorded component got: setupExperiment with the run's start and stop
time; in initialisation mode every recorded parameter it declares, then the inputs of the
initialisation row; then per row the row's inputs and fmi2DoStep(time, step_size). Inputs
and outputs go by name; a unit the contract calls convertible (deg/s for rad/s) is converted
into the FMU's unit and back.
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy.fmi1 import FMICallException

from orchestration.engine.fmu_driver import FmuDriver
from orchestration.engine.socket_trace import Trace
from orchestration.ssp.contract import unit_conversions

_SETTABLE = ("parameter", "input")


@dataclass
class Replay:
    fmu: str
    outputs: dict[str, np.ndarray]          # scalar name -> one value per trace row
    rows_done: int
    skipped_parameters: list[str] = field(default_factory=list)  # the trace's, not in the FMU
    error: str | None = None                # why the run stopped before the trace's end
    messages: list[tuple[int, str]] = field(default_factory=list)
    wall_s: float = 0.0


def replay(fmu, trace: Trace) -> Replay:
    wall0 = _time.perf_counter()
    driver = FmuDriver(fmu, start_time=float(trace.time[0]), stop_time=trace.meta["stop_time"],
                       initialise=False)
    try:
        conv = unit_conversions(driver.md, trace.units)   # name -> (factor, offset)
        has = driver.variables
        params = {n: v for n, v in trace.parameters.items()
                  if n in has and has[n].causality == "parameter" and has[n].initial != "calculated"}
        skipped = [n for n in trace.parameters if n not in params]
        ins = _groups(driver, {n: _to_fmu(c, conv.get(n)) for n, c in trace.inputs.items()
                               if n in has and has[n].causality == "input"})
        outs = _groups(driver, {n: None for n in trace.outputs if n in has and has[n].causality == "output"})
        n_rows = len(trace.time)
        outputs = {n: np.full(n_rows, np.nan) for _t, _vrs, names, _c in outs for n in names}
        rep = Replay(str(fmu), outputs, 0, skipped)
        k, logged = 0, 0
        try:
            driver.initialise({**params, **{n: c[0] for n, c in _named(ins)}})
            _read(driver, outs, outputs, 0)
            for k in range(1, n_rows):
                logged = len(driver.messages)
                for t, vrs, names, cols in ins:
                    driver.setter(t)(vrs, [c[k] for c in cols])
                driver.slave.doStep(currentCommunicationPoint=float(trace.time[k]),
                                    communicationStepSize=float(trace.step_size[k]))
                _read(driver, outs, outputs, k)
            rep.rows_done = n_rows
        except FMICallException as err:
            where = "initialisation" if k == 0 else f"row {k}, t = {trace.time[k]:g} s"
            rep.rows_done = k
            rep.error = f"{err} ({where})" + (f": {driver.cause(logged)}" if driver.cause(logged) else "")
        for name, (factor, offset) in ((n, conv[n]) for n in outputs if n in conv):
            outputs[name] = factor * outputs[name] + offset
        rep.messages = list(driver.messages)
    finally:
        driver.close()
    rep.wall_s = _time.perf_counter() - wall0
    return rep


def _to_fmu(column: np.ndarray, conversion):
    if conversion is None:
        return column
    factor, offset = conversion
    return (column - offset) / factor


def _groups(driver, columns: dict) -> list[tuple[str, list, list, list]]:
    """[(FMI type, value references, names, columns)] of `columns`, by type."""
    out: dict[str, tuple[list, list, list]] = {}
    for name, col in columns.items():
        sv = driver.variables[name]
        vrs, names, cols = out.setdefault(sv.type, ([], [], []))
        vrs.append(sv.valueReference)
        names.append(name)
        cols.append(col.tolist() if col is not None else None)
    return [(t, *g) for t, g in out.items()]


def _named(groups):
    for _t, _vrs, names, cols in groups:
        yield from zip(names, cols)


def _read(driver, groups, outputs: dict, k: int) -> None:
    for t, vrs, names, _ in groups:
        for name, x in zip(names, driver.getter(t)(vrs)):
            outputs[name][k] = x


def replay_in_child(fmu, trace_path) -> Replay:
    """replay() in a child process: an FMU that crashes gives a Replay with the error."""
    from orchestration.engine.child import Crash, run_cases
    [rep] = run_cases("orchestration.testbench.open_loop:_replay_case", [(str(fmu), str(trace_path))], timeout=3600.0)
    if isinstance(rep, Crash):
        return Replay(str(fmu), {}, 0, error=rep.message)
    return rep


def _replay_case(case, workdir: Path) -> Replay:
    fmu, trace_path = case
    return replay(fmu, Trace.read(trace_path))
