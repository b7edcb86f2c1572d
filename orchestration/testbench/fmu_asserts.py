"""Assertions for a user's pytest tests of their own FMU, one per test level; each raises
AssertionError with the failing findings spelled out (docs/examples/ has two test files).

    assert_fits_socket("sensors", FMU)                       # the contract
    assert_matches_trace("sensors", FMU, trace)              # open loop, the socket's tolerances
    assert_nan_inputs_rejected(FMU)                          # fmi2Error, not fmi2Fatal, no crash
    assert_wrong_order_refused(FMU)                          # calls in the wrong state refused
    assert_requirements_met("sensors", FMU, "goliat-case1")  # closed loop, the KPI requirements

The FMU runs in a child process wherever a crash would otherwise end the test session.
"""
from __future__ import annotations

from pathlib import Path

from orchestration.names import component as _component


def assert_fits_socket(component: str, fmu):
    """The contract check (check-contract) passes; returns its report."""
    from orchestration.ssp.contract import check_contract
    report = check_contract(_component(component, "assert_fits_socket"), fmu)
    if not report.ok:
        raise AssertionError(report.format())
    return report


def assert_matches_trace(component: str, candidate, trace, signals=None):
    """The candidate's outputs match the trace's under the socket's tolerances. `candidate` is
    an FMU file (replayed with the trace's inputs in a child process), an open_loop.Replay or
    a dict of output columns (one value per trace row); `trace` a socket_trace.Trace or its
    file; `signals` the output variables to check (default all). Returns the comparisons."""
    from orchestration.engine.socket_trace import Trace
    from orchestration.testbench.open_loop import Replay, replay_in_child
    from orchestration.testbench.signal_checks import compare, failures
    trace = trace if isinstance(trace, Trace) else Trace.read(trace)
    if isinstance(candidate, (str, Path)):
        candidate = replay_in_child(candidate, trace.path)
    outputs, rows = (candidate.outputs, candidate.rows_done) if isinstance(candidate, Replay) \
        else (candidate, None)
    stopped = [f"the replay stopped: {candidate.error}"] if isinstance(candidate, Replay) and candidate.error else []
    component = _component(component, "assert_matches_trace")
    comparisons = compare(component, trace, outputs, rows, signals) if rows != 0 else []
    bad = stopped + [f"{c.signal} {c.kind}: {c.reason} [measured {c.measured}; tolerance {c.tolerance}]"
                     for c in failures(comparisons)]
    if bad:
        raise AssertionError(f"{len(bad)} finding(s) against {trace.path}:\n  " + "\n  ".join(bad))
    return comparisons


def assert_nan_inputs_rejected(fmu, inputs=None, values=None):
    """A NaN on each Real input (or on `inputs`) gives fmi2Error, never fmi2Fatal or a crash."""
    from orchestration.testbench.fmi_behaviour import nan_inputs
    return _behaviour(nan_inputs(fmu, inputs, values))


def assert_wrong_order_refused(fmu):
    """Every call of fmi_behaviour.WRONG_ORDER is refused, without a crash."""
    from orchestration.testbench.fmi_behaviour import wrong_order
    return _behaviour(wrong_order(fmu))


def _behaviour(checks):
    bad = [f"{c.case}: {c.found}" for c in checks if not c.ok]
    if bad:
        raise AssertionError(f"{len(bad)} of {len(checks)} cases:\n  " + "\n  ".join(bad))
    return checks


def assert_requirements_met(component: str, fmu, scenario, *, stop_time=None, out_dir=None,
                            requirements=None):
    """The scenario, run with the FMU swapped in, meets its requirements (acceptance.py);
    returns the closed-loop result."""
    from orchestration.testbench.acceptance import closed_loop
    component = _component(component, "assert_requirements_met")
    res = closed_loop(component, fmu, scenario, stop_time=stop_time, out_dir=out_dir,
                      requirements=requirements)
    if not res.ok:
        raise AssertionError(
            f"{res.scenario.name} with {fmu} as {component}: "
            + ("" if res.complete else f"the run failed: {res.error}; ")
            + "; ".join(c.failure for c in res.checks if not c.ok) + f" (report {res.out_dir})")
    return res
