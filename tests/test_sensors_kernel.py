"""The sensor suite's compiled kernel (fmus/sensors/sensors_kernel.c) against the Python model it
stands in for: the same inputs give the same bits (==, no tolerance, and the same types) over
long random runs with every fault code on every sensor switching on and off, GNSS outages, the
star tracker on and off, every deterministic sensor error, communication steps that do and do
not divide the sample periods, and noise blocks crossed and skipped; a pickled state restores
with or without the kernel and continues bit-identically; bad inputs raise the same errors; the
built FMU carries the kernel. The kernels are built by tests/conftest.py
(fmus.native.loader.build_kernels) and found through $ADCS_KERNEL_DIR; ADCS_KERNELS=off gives the Python model."""
from __future__ import annotations

import gc
import math
import pickle
import random

import numpy as np
import pytest

from fmus.sensors import kernel as sensors_kernel
from fmus.sensors.interface import SENSORS
from fmus.sensors.model import SensorsModel
from fmus.sensors.sensor import Sensor
from orchestration.parameter_sets import PARAMETER_SETS
from tests.fmu_harness import FmuRunner, fmu_finds_kernel

PARAMS = {v.name: v.start for v in SENSORS.of("parameter")}
PARAMS.update({k: x for k, x in PARAMETER_SETS["CONASAT"].items() if k in PARAMS})
INPUTS = {v.name: v.start for v in SENSORS.of("input")}
FAULTS = ("gyro_fault", "mag_fault", "css_fault", "gnss_fault", "tach_fault", "st_fault")


def _unit(v):
    n = math.sqrt(sum(x * x for x in v))
    return tuple(x / n for x in v)


_TILTED_CSS = tuple(_unit(n) for n in ((1.0, 0.2, -0.1), (-1.0, 0.1, 0.3), (0.2, 1.0, 0.1),
                                       (0.0, -1.0, 0.4), (0.3, -0.2, 1.0), (0.1, 0.1, -1.0)))
CASES = {
    "CONASAT": {},
    # every sensor error on, periods that 0.05 / 0.1 / 0.3 / 1 s do and do not divide
    "all-errors": {
        "seed": 5, "st_on": True, "gyro_period": 0.05, "mag_period": 0.07, "css_period": 0.1,
        "gnss_period": 1.0, "tach_period": 0.3, "st_period": 0.25,
        "gyro_arw": 1e-4, "gyro_rrw": 1e-5, "gyro_scale_factor": (0.01, -0.02, 0.005),
        "gyro_misalignment": (0.01, -0.005, 0.02), "gyro_range": 0.5, "gyro_quantum": 1e-4,
        "mag_scale_factor": (-0.03, 0.01, 0.02), "mag_misalignment": (-0.02, 0.01, 0.005),
        "mag_quantum": 5e-9, "mag_mtq_coupling": ((1e-7, -2e-8, 0.0), (3e-8, 1.5e-7, 1e-8), (0.0, 5e-8, -1e-7)),
        "css_normals_B": _TILTED_CSS, "css_fov_deg": 60.0, "css_noise": 0.05,
        "tach_quantum": 0.5, "st_boresight_B": _unit((1.0, -2.0, 2.0)),
        "gyro_fault_bias": (0.01, -0.02, 0.03), "mag_fault_bias": (5e-6, -1e-6, 2e-6),
    },
    # star tracker off, random-walk bias without the other errors, slow and odd periods
    "rrw-st-off": {"seed": 11, "gyro_rrw": 3e-5, "gyro_period": 0.2, "mag_period": 0.15,
                   "css_period": 0.3, "gnss_period": 0.5, "tach_period": 0.1, "st_period": 0.3,
                   "css_fov_deg": 180.0},
}
STEPS = (0.05, 0.1, 0.3, 1.0, "mixed")


def _model(use_kernel, on: bool, over: dict, block: int | None = None, t0: float = 0.0) -> SensorsModel:
    use_kernel(on)
    m = SensorsModel({**PARAMS, **over}, t0, INPUTS)
    assert (m.kernel is not None) == on
    if block is not None:  # later blocks of `block` rows (the Python draws them either way)
        for s in _streams(m):
            s._block = block
    return m


def _streams(m):
    return [s for s in (m.gyro.white, m.gyro.walk, m.mag.white, m.css.white, m.gnss.white,
                        m.tach.white, m.st.white) if s is not None]


class Truth:
    """Random truth, faults switching on and off on every sensor, GNSS outages."""

    def __init__(self, seed: int):
        self.rng = random.Random(seed)
        self.faults = dict.fromkeys(FAULTS, 0)
        self.outage = False

    def __call__(self) -> dict:
        r = self.rng
        for name in FAULTS:
            if r.random() < 0.04:
                self.faults[name] = r.choice((0, 0, 1, 2, 3, 4))
        if r.random() < 0.03:
            self.outage = not self.outage
        sun = r.choice(((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), _unit([r.gauss(0, 1) for _ in range(3)]),
                        _unit([r.gauss(0, 1) for _ in range(3)])))
        return {"w_BI_B": tuple(r.uniform(-0.8, 0.8) for _ in range(3)),
                "B_B": tuple(r.uniform(-5e-5, 5e-5) for _ in range(3)),
                "sun_B": sun, "illumination": r.choice((0.0, 1.0, r.random())),
                "r_I": tuple(r.uniform(-7e6, 7e6) for _ in range(3)),
                "v_I": tuple(r.uniform(-7.5e3, 7.5e3) for _ in range(3)),
                "q_BI": _unit([r.gauss(0, 1) for _ in range(4)]),
                "w_wheel": tuple(r.uniform(-600.0, 600.0) for _ in range(4)),
                "m_cmd_B": tuple(r.uniform(-0.2, 0.2) for _ in range(3)),
                "gnss_outage": self.outage, **self.faults}


def _steps(step, n: int, seed: int):
    """(t, h) of n steps from t0 = 100 s, t accumulated as the master does."""
    rng, t, out = random.Random(seed), 100.0, []
    for _ in range(n):
        h = rng.choice((0.05, 0.1, 0.3, 1.0)) if step == "mixed" else step
        out.append((t, h))
        t += h
    return out


def _state(m) -> list:
    """The Python sensors' state (after the kernel has copied its own back)."""
    m.outputs()
    return [(s.next, s.out) for s in (m.gyro, m.mag, m.css, m.gnss, m.tach, m.st)] + \
        [m.gnss.valid, m.st.valid] + [(s._base, s._end) for s in _streams(m)]


def _compare_runs(a, b, n: int, step, seed: int):
    truth = Truth(seed)
    for j, (t, h) in enumerate(_steps(step, n, seed)):
        u = truth()
        x, y = a.step_flat(t, h, u), b.step_flat(t, h, u)
        assert x == y, f"step {j} at t = {t}"
        assert [type(v) for v in x] == [type(v) for v in y]
        if j % 97 == 0:  # the dict API, which copies the kernel's state back mid-run
            assert a.outputs() == b.outputs()
    return x


@pytest.mark.parametrize("block", (None, 7))
@pytest.mark.parametrize("step", STEPS)
@pytest.mark.parametrize("case", CASES)
def test_kernel_bit_identical_to_python(use_kernel, case, step, block):
    fast = _model(use_kernel, True, CASES[case], block, t0=100.0)
    slow = _model(use_kernel, False, CASES[case], block, t0=100.0)
    n = 2200 if block is None else 400
    _compare_runs(fast, slow, n, step, seed=list(CASES).index(case) * 10 + STEPS.index(step))
    assert fast.kernel is not None
    assert _state(fast) == _state(slow)
    # past a 1024-row block of the fastest stream (or many small blocks)
    assert max(s.next for s in fast.sensors) > (1024 if block is None else 100)
    # the FMU adapter's path and the dict API agree
    assert fast.step_flat(1e4, 0.1, INPUTS) == SENSORS.flatten_outputs(slow.step(1e4, 0.1, INPUTS))


def test_kernel_does_the_work(use_kernel, monkeypatch):
    """With the kernel, the Python checks, clocks and sensor updates never run."""
    fast = _model(use_kernel, True, CASES["all-errors"])
    slow = _model(use_kernel, False, CASES["all-errors"])
    truth, ref = Truth(3), []
    steps = _steps("mixed", 600, 3)
    inputs = [truth() for _ in steps]
    for (t, h), u in zip(steps, inputs):
        ref.append(slow.step_flat(t, h, u))

    def no_python(*args, **kw):
        raise AssertionError("the Python sensor code ran")
    monkeypatch.setattr(SensorsModel, "_sample_python", no_python)
    monkeypatch.setattr(SensorsModel, "_check", no_python)
    monkeypatch.setattr(Sensor, "last_sample", no_python)
    monkeypatch.setattr(Sensor, "update", no_python)
    got = [fast.step_flat(t, h, u) for (t, h), u in zip(steps, inputs)]
    assert got == ref
    assert fast.kernel.ws.next[0] > 1000 and fast.gyro.next == 0  # the clocks ran in the kernel


def test_kernel_switched_off_and_absent(use_kernel, monkeypatch, tmp_path):
    use_kernel(False)
    assert sensors_kernel.attach(SensorsModel(PARAMS, 0.0, INPUTS)) is None
    monkeypatch.setenv("ADCS_KERNEL_DIR", str(tmp_path))  # no binary there: the Python runs
    monkeypatch.setenv("ADCS_KERNELS", "on")
    monkeypatch.setattr("fmus.common.kernels._loaded", {})
    assert SensorsModel(PARAMS, 0.0, INPUTS).kernel is None


@pytest.mark.parametrize("saved_with_kernel", (True, False))
@pytest.mark.parametrize("restore_with_kernel", (True, False))
def test_pickled_state_continues_bit_identically(use_kernel, saved_with_kernel, restore_with_kernel):
    over = CASES["all-errors"]
    ref = _model(use_kernel, False, over, block=50)
    m = _model(use_kernel, saved_with_kernel, over, block=50)
    truth = Truth(9)
    steps = _steps("mixed", 700, 9)
    inputs = [truth() for _ in steps]
    for (t, h), u in zip(steps[:300], inputs[:300]):
        assert m.step_flat(t, h, u) == ref.step_flat(t, h, u)
    state = pickle.dumps(m)
    assert m.kernel is not None or not saved_with_kernel  # pickling leaves the kernel running
    reference = [ref.step_flat(t, h, u) for (t, h), u in zip(steps[300:], inputs[300:])]
    assert [m.step_flat(t, h, u) for (t, h), u in zip(steps[300:], inputs[300:])] == reference
    use_kernel(restore_with_kernel)
    restored = pickle.loads(state)
    assert (restored.kernel is not None) == restore_with_kernel
    assert [restored.step_flat(t, h, u) for (t, h), u in zip(steps[300:], inputs[300:])] == reference
    # the saved state is the Python model's: the streams' rows are lists in the pickle
    plain = pickle.loads(state) if not restore_with_kernel else None
    if plain is not None:
        assert all(isinstance(s._rows, list) for s in _streams(plain))


def _bad(u: dict, **changes) -> dict:
    v = dict(u, **changes)
    for k, x in changes.items():
        if x is KeyError:
            del v[k]
    return v


_FIX = {"gnss_outage": False, "gnss_fault": 0}  # a GNSS fix is measured
# (parameter overrides, the bad step: (t, h) and changes to the inputs, steps it is repeated)
BAD = {
    "fault code 5": ({}, (None, None, {"gyro_fault": 5}), 1),
    "fault code -1 on st": ({}, (None, None, {"st_fault": -1}), 1),
    "fault code 1.5": ({}, (None, None, {"css_fault": 1.5}), 1),
    "fault code text": ({}, (None, None, {"tach_fault": "x"}), 1),
    "fault code None": ({}, (None, None, {"mag_fault": None}), 1),
    "fault code 2.0 and True are codes": ({}, (None, None, {"gnss_fault": 2.0, "mag_fault": True}), 3),
    "sun not unit": ({}, (None, None, {"sun_B": (1.0, 0.1, 0.0)}), 1),
    "illumination > 1": ({}, (None, None, {"illumination": 1.5}), 1),
    "illumination nan": ({}, (None, None, {"illumination": math.nan}), 1),
    "q not unit, st on": ({"st_on": True}, (None, None, {"q_BI": (0.0, 0.0, 0.0, 1.1)}), 1),
    "q not unit, st off (unused)": ({}, (None, None, {"q_BI": (0.0, 0.0, 0.0, 1.1)}), 3),
    "q not numbers, st off (unused)": ({}, (None, None, {"q_BI": "abcd"}), 3),
    "input missing": ({}, (None, None, {"sun_B": KeyError}), 1),
    "r_I not numbers at a fix": ({"gnss_period": 0.1}, (None, None, {"r_I": "abc", **_FIX}), 3),
    "v_I missing at a fix": ({"gnss_period": 0.1}, (None, None, {"v_I": KeyError, **_FIX}), 3),
    "outage a text (truthy)": ({}, (None, None, {"gnss_outage": "yes"}), 12),
    "three wheels": ({}, (None, None, {"w_wheel": (1.0, 2.0, 3.0)}), 3),
    "step too long": ({}, (None, 1e300, {}), 1),
    "step too long for the tachometer only": ({"tach_period": 1e-6}, (None, 20.0, {}), 1),
    "t nan": ({}, (math.nan, None, {}), 1),
    "t inf": ({}, (math.inf, None, {}), 1),
    "t -inf": ({}, (-math.inf, None, {}), 1),
    "t before t0": ({}, (-50.0, 0.1, {}), 2),
    "star-tracker angle overflows (math.sin raises)": (
        {"st_on": True, "st_period": 0.1, "st_fault_bias": 1e200}, (None, None, {"st_fault": 3}), 2),
}


def _outcome(f):
    try:
        return "ok", f()
    except Exception as err:  # noqa: BLE001 - the Python's own exceptions are the reference
        return type(err).__name__, str(err)


@pytest.mark.parametrize("bad", BAD)
def test_bad_inputs_raise_the_same_errors(use_kernel, bad):
    over, (bt, bh, changes), repeat = BAD[bad]
    # the kernel's model last: a hand-back starts a new kernel if ADCS_KERNELS says so
    models = [_model(use_kernel, on, {"seed": 4, **over}) for on in (False, True)][::-1]
    truth = Truth(21)
    outcomes = []
    t = 0.0
    for j in range(60):
        u = truth()
        h = 0.1
        if 20 <= j < 20 + repeat:
            u = _bad(u, **changes)
            tt, hh = (bt if bt is not None else t), (bh if bh is not None else h)
        else:
            tt, hh = t, h
        got = [_outcome(lambda m=m: m.step_flat(tt, hh, u)) for m in models]
        assert got[0] == got[1], f"step {j}: {got}"
        if 20 <= j < 20 + repeat:
            outcomes.append(got[0][0])
        assert _state(models[0]) == _state(models[1])
        t += h
    if bad in ("three wheels",):
        assert models[0].kernel is None  # the Python holds three tachometer outputs: it goes on
    else:
        assert models[0].kernel is not None  # a new kernel started from the Python's state
    expect_ok = bad in ("fault code 2.0 and True are codes", "q not unit, st off (unused)",
                        "q not numbers, st off (unused)", "outage a text (truthy)", "three wheels",
                        "t before t0")
    assert all(o == "ok" for o in outcomes) == expect_ok, outcomes
    if not expect_ok:
        assert any(o in ("InputError", "FmuError", "KeyError", "TypeError", "ValueError",
                                "OverflowError") for o in outcomes)


def test_block_refill_arrays_are_read_in_place(use_kernel):
    """The kernel reads the numpy blocks the streams draw (no tolist on its path)."""
    m = _model(use_kernel, True, {"gyro_period": 0.1})
    for j in range(2100):
        m.step_flat(0.1 * j, 0.1, INPUTS)
    w = m.gyro.white
    assert isinstance(w._rows, np.ndarray) and w._rows.flags.c_contiguous and w._base == 2048
    assert m.kernel.ws.rows[0] == w._rows.ctypes.data


def _fmu_cores():
    return [o for o in gc.get_objects()
            if type(o).__name__ == "SensorsModel" and type(o).__module__.startswith("adcs_sensors_")]


def test_fmu_runs_its_kernel_and_matches_python(monkeypatch):
    """The built Sensors FMU carries the kernel for linux64, finds it from its resources/, and
    gives the Python code's bits."""
    monkeypatch.delenv("ADCS_KERNEL_DIR", raising=False)
    monkeypatch.setenv("ADCS_KERNELS", "on")
    assert fmu_finds_kernel("Sensors", "sensors_kernel")
    runs = []
    for on in ("on", "off"):
        monkeypatch.setenv("ADCS_KERNELS", on)
        gc.collect()
        before = {id(o) for o in _fmu_cores()}
        with FmuRunner("Sensors", {"st_on": True, "gyro_rrw": 1e-5, "gyro_period": 0.05}) as fmu:
            # pythonfmu runs the slave in this interpreter: its model core can be looked at
            [core] = [o for o in _fmu_cores() if id(o) not in before]
            assert (core.kernel is not None) == (on == "on")
            del core
            names = [n for n in fmu.vars if fmu.vars[n].causality == "output"]
            rows = []
            for k in range(300):
                fmu.set({"w_BI_B[1]": 0.01 * (k % 7 - 3), "gyro_fault": (k // 40) % 5,
                         "css_fault": (k // 30) % 5, "gnss_outage": k % 50 > 40})
                fmu.step(0.1)
                rows.append([fmu.get(n) for n in names])
            runs.append(rows)
    assert runs[0] == runs[1]
    assert len(runs[0][0]) == sum(v.size for v in SENSORS.of("output"))
