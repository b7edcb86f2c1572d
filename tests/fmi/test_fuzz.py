"""Property-based fuzzing of each native FMU (build/fmus) through fmpy, in child processes
(support.reliability).

The variables come from each built FMU's modelDescription. Each case sets a few parameters and inputs to hostile values (extreme magnitudes 1e300,
1e-300, 5e-324, signed zeros, NaN, infinities, sign flips and 1e-12..1e12 rescalings of the
default, any int32, random strings) and steps 1 to 3 times with a step size that may itself be
hostile (0, negative, NaN, infinite, 1e300). The property, for every FMI call:
  * it returns (no crash: the child process is not killed by a signal) within the timeout
    (no hang);
  * it succeeds with every Real output finite (no silent NaN), or it is rejected with
    fmi2Error (never fmi2Fatal) and an error-level log message that names the cause: a declared
    parameter or input ("parameter X = v is invalid: valid range is ...") or the step size;
    a message reporting an internal error (an exception the model did not anticipate) fails.
Default run: 300 cases per FMU, derandomised (the same cases every run); `-m slow` runs
3000 fresh random cases per FMU. Hypothesis draws the cases, one child process runs them all
(restarted after a crash or hang) and the assertion prints each failing case exactly, so
there is no shrinking.
"""
from __future__ import annotations

import functools
import math
import re

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from fmpy import read_model_description

from support.fmu_harness import FMU_DIR
from support.reliability import ChildFailure, run_cases

FMUS = ("AdcsFsw", "Plant", "Sensors")
BATCH = 30
EXTREMES = (0.0, -0.0, 1e300, -1e300, 1e-300, -1e-300, 5e-324, 1.7976931348623157e308,
            math.nan, math.inf, -math.inf)
BAD_STEPS = (0.0, -0.0, -0.1, math.nan, math.inf, -math.inf, 1e300, 1e-300, 5e-324)
INT32 = (-2**31, 2**31 - 1)
EPOCHS = ("2026-03-20T00:00:00Z", "2026-02-30T00:00:00Z", "1900-01-01T00:00:00Z",
          "2100-01-01T00:00:00Z", "2026-03-20T24:00:00Z", "2026-03-20", "", "not a date",
          "2026-13-01T00:00:00Z", "9999-12-31T23:59:59.999Z")
# what a rejection's log message must say: a declared variable with its value (an output only
# for the adapter's non-finite-output guard), or the step size
_NAMED = re.compile(r"\b(parameter|input|output) ([A-Za-z_][A-Za-z0-9_]*)(\[[0-9,:]+\])? = ")
_STEP = re.compile(r"communication step size\b.*\bmust be")


@functools.lru_cache(maxsize=None)
def model_variables(fmu: str) -> tuple:
    """The variables of the FMU as built (the artifact under test, not the source tables)."""
    return tuple(read_model_description(str(FMU_DIR / f"{fmu}.fmu")).modelVariables)


def _scalars(fmu, causality):
    return [(v.name, v.type, v.start) for v in model_variables(fmu) if v.causality == causality]


def _value(type_, start):
    if type_ == "Real":
        s = float(start) if start and float(start) else 1.0
        return st.one_of(st.sampled_from(EXTREMES),
                         st.builds(lambda sign, k: sign * s * 10.0 ** k, st.sampled_from((1.0, -1.0)),
                                   st.integers(-12, 12)),
                         st.floats(allow_nan=True, allow_infinity=True))
    if type_ == "Integer":
        return st.one_of(st.sampled_from((0, -1, 1, 2, 3, 4, 5, 13, 14, 123, 121, *INT32)),
                         st.integers(*INT32))
    if type_ == "Boolean":
        return st.booleans()
    return st.one_of(st.sampled_from(EPOCHS), st.text(st.characters(blacklist_categories=("Cs",),
                                                                     blacklist_characters="\0"), max_size=30))


def _perturb(fmu, causality, max_n):
    table = _scalars(fmu, causality)

    @st.composite
    def draw(data):
        picks = data(st.lists(st.sampled_from(table), max_size=max_n, unique_by=lambda x: x[0]))
        return {name: data(_value(type_, start)) for name, type_, start in picks}
    return draw()


def _step_size():
    # whole multiples of the plant's default 0.05 s sub-step (the plant accepts only those), any
    # step up to 2 s, and hostile ones
    return st.one_of(st.integers(1, 40).map(lambda k: k * 0.05), st.sampled_from((0.1, 1.0)),
                     st.floats(1e-3, 2.0), st.sampled_from(BAD_STEPS))


def cases(fmu):
    step = st.fixed_dictionaries({"h": _step_size(), "inputs": _perturb(fmu, "input", 2)})
    return st.fixed_dictionaries({"params": _perturb(fmu, "parameter", 3),
                                  "inputs": _perturb(fmu, "input", 2),
                                  "steps": st.lists(step, min_size=1, max_size=3)})


def problems(fmu: str, case: dict, result) -> list[str]:
    """What is wrong with one case's result (empty: the property holds)."""
    if isinstance(result, ChildFailure):
        return [f"{result!r}"]
    if "driver_error" in result:
        return [f"driver error: {result['driver_error']}"]
    declared = {v.name.split("[")[0] for v in model_variables(fmu)}
    found = []
    for call in result["calls"]:
        status, errors = call["status"], call["errors"]
        if status in (0, 1):
            if call["nonfinite"]:
                found.append(f"{call['call']} succeeded with non-finite outputs {call['nonfinite'][:4]}")
            continue
        if status != 3:  # rejected calls are fmi2Error
            found.append(f"{call['call']} returned status {status}")
        if not errors:
            found.append(f"{call['call']} was rejected (status {status}) with no error message logged")
            continue
        cause = errors[0]
        if "internal error" in cause:
            found.append(f"{call['call']}: internal error, cause not named: {cause.splitlines()[0]}")
            continue
        named = _NAMED.search(cause)
        if not (named and named.group(2) in declared) and not _STEP.search(cause):
            found.append(f"{call['call']}: the message names no declared variable nor the step size: {cause!r}")
    return found


def draw_cases(fmu: str, n_batches: int, derandomize: bool) -> list[dict]:
    """n_batches x BATCH cases drawn by hypothesis (run afterwards in one child process: a
    child start costs ~0.6 s, a case ~6 ms)."""
    drawn = []

    @settings(max_examples=n_batches, deadline=None, database=None, derandomize=derandomize,
              phases=(Phase.explicit, Phase.generate),
              suppress_health_check=(HealthCheck.too_slow, HealthCheck.data_too_large))
    @given(st.lists(cases(fmu), min_size=BATCH, max_size=BATCH))
    def collect(batch):
        drawn.extend(batch)

    collect()
    return drawn


def fuzz(fmu: str, n_batches: int, derandomize: bool):
    if not (FMU_DIR / f"{fmu}.fmu").exists():
        pytest.skip(f"{fmu}.fmu not built")
    batch = draw_cases(fmu, n_batches, derandomize)
    assert len(batch) == n_batches * BATCH
    stats = {"cases": len(batch), "bad_values": 0, "calls": 0, "rejected": 0}
    failures = []
    for case, result in zip(batch, run_cases(fmu, batch)):
        stats["bad_values"] += len(case["params"]) + len(case["inputs"]) + sum(len(s["inputs"]) for s in case["steps"])
        if not isinstance(result, ChildFailure) and "calls" in result:
            stats["calls"] += len(result["calls"])
            stats["rejected"] += sum(c["status"] in (3, 4) for c in result["calls"])
        failures += [f"{p}\n    case: {case!r}" for p in problems(fmu, case, result)]
    print(f"\n{fmu}: {stats['cases']} cases, {stats['bad_values']} hostile values, "
          f"{stats['calls']} FMI calls checked, {stats['rejected']} rejected with a named cause")
    assert not failures, f"{len(failures)} of {len(batch)} cases broke the property:\n" + "\n".join(failures[:6])


@pytest.mark.parametrize("fmu", FMUS)
def test_fuzz_every_call_succeeds_finite_or_fails_with_a_named_cause(fmu):
    fuzz(fmu, 10, derandomize=True)


@pytest.mark.slow
@pytest.mark.parametrize("fmu", FMUS)
def test_fuzz_long(fmu):
    fuzz(fmu, 100, derandomize=False)
