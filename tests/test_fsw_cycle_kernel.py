"""The flight software's whole cycle in its kernel (fsw_kernel.c's fsw_step, FswModel.step_flat)
against the Python model, bit for bit: closed-loop runs (plant, sensors and the Python FSW core
wired, the kernel FSW core fed the same inputs), every output of every step and the whole state
at the end, over NOMINAL with eclipses, the star tracker, GNSS fixes and outages, telecommands,
wheel failures, faults, dumping, several reference periods and step sizes, pickles taken with
the kernel and restored without it and back, and the FMU. The kernels are built by
tests/conftest.py and found through $ADCS_KERNEL_DIR; ADCS_KERNELS=off gives the Python model."""
from __future__ import annotations

import ctypes
import pickle

import pytest

from fmus.adcs_fsw import fsw_kernel, modes
from fmus.adcs_fsw.interface import ADCS_FSW
from fmus.adcs_fsw.model import FswModel
from fmus.common import rotation as rot
from fmus.common.interface import FmuError, InputError
from fmus.plant.interface import PLANT
from fmus.plant.model import PlantModel
from fmus.sensors.interface import SENSORS
from fmus.sensors.model import SensorsModel
from orchestration.parameter_sets import core_values
from tests.fmu_harness import FmuRunner, flat, fmu_finds_kernel
from tests.test_fsw_kernel import _first_difference, _pair, _same, _state

P = 0.1     # fsw_period
# a moderate initial error that NOMINAL settles from
_SETTLING = {"att0_euler_deg": (10.0, -5.0, 8.0), "w0_BI_B_rpm": (0.1, 0.05, -0.1)}


class _Counting:
    """Counts the cycles kernel models run in Python and their reference requests."""

    def __init__(self, monkeypatch):
        self.python = self.refs = 0
        cycle, resolve = FswModel._cycle, FswModel.kernel_resolve

        def counted_cycle(model, k, tc, u):
            self.python += model._kern is not None
            cycle(model, k, tc, u)

        def counted_resolve(model, rc, t, h, inputs):
            self.refs += rc == fsw_kernel.FSW_NEED_REF
            resolve(model, rc, t, h, inputs)
        monkeypatch.setattr(FswModel, "_cycle", counted_cycle)
        monkeypatch.setattr(FswModel, "kernel_resolve", counted_resolve)


def _restore(blob, use_kernel, on):
    use_kernel(on)
    m = pickle.loads(blob)
    assert (m._kern is not None) == on
    return m


def _run(use_kernel, monkeypatch, n, h=P, plant_over=(), sensors_over=(), fsw_over=(), events=None, pickles=()):
    """The Python FSW core in the loop with the plant and sensors; the kernel core (step_flat)
    fed the same inputs, its outputs compared on every step. At each step of `pickles` the kernel
    core is pickled with its state in the kernel and restored without the kernel, and at the
    next one pickled again and restored with it. Returns (Python core, kernel core, cycles the
    kernel core did in C, Python modes seen, counter)."""
    pin = core_values(PLANT, "input")
    plant = PlantModel(core_values(PLANT, "parameter", plant_over), 0.0, pin)
    sin_ = core_values(SENSORS, "input")
    truth = plant.outputs()
    sin_.update({k: v for k, v in truth.items() if k in sin_})
    sensors = SensorsModel(core_values(SENSORS, "parameter", sensors_over), 0.0, sin_)
    fin = core_values(ADCS_FSW, "input")
    fin.update({k: v for k, v in sensors.outputs().items() if k in fin})
    py, k = _pair(use_kernel, core_values(ADCS_FSW, "parameter", fsw_over), fin)
    counter = _Counting(monkeypatch)
    seen, python_only = set(), 0
    for i in range(n):
        t = i * h
        sin_.update({name: truth[name] for name in sin_ if name in truth})
        y_s = sensors.step(t, h, sin_)
        u = dict(fin, **{name: y_s[name] for name in fin if name in y_s})
        if events is not None:
            events(t, u, truth, py)
        k_before = py.k
        y = py.step(t, h, u)
        got = k.step_flat(t, h, u)
        if k._kern is None:
            python_only += py.k - k_before
        assert _same(got, ADCS_FSW.flatten_outputs(y)), (i, t)
        if i in pickles:
            assert k._kern is not None and k._kern.loaded
            k = _restore(pickle.dumps(k), use_kernel, False)
            assert _same(_state(k), _state(py)), _first_difference(_state(k), _state(py))
        elif i - 1 in pickles:
            k = _restore(pickle.dumps(k), use_kernel, True)
        seen.add(y["mode"])
        pin["tau_w_cmd"], pin["m_cmd_B"] = y["tau_w_cmd"], y["m_cmd_B"]
        truth = plant.step(t, h, pin)
    assert _same(k.outputs(), py.outputs())
    assert _same(_state(k), _state(py)), _first_difference(_state(k), _state(py))
    return py, k, py.k - python_only - counter.python, seen, counter


def _window(t, start, end):
    return start <= t < end


def test_nominal_long_run(use_kernel, monkeypatch):
    """3000 cycles of NOMINAL from a moderate error: eclipses (no single-frame attitude: the
    finite-difference rate reset, no MEKF update), the star tracker on and off, a GNSS outage,
    fixes at 1 Hz and then every cycle (the truth fed straight in), 4 wheels with one failed and
    repaired (still three-axis), dumping switching on and off with its hysteresis."""
    dumping = []

    def events(t, u, truth, py):
        if _window(t, 40.0, 70.0) or _window(t, 250.0, 262.0):
            u["css_I"] = (0.0,) * 6
        if _window(t, 80.0, 95.0):
            u["st_valid"], u["st_q_BI"] = True, tuple(2.0 * x for x in truth["q_BI"])
        if _window(t, 100.0, 120.0):
            u["gnss_valid"] = False
        if t >= 200.0:
            u["gnss_r_I"], u["gnss_v_I"], u["gnss_valid"] = truth["r_I"], truth["v_I"], True
        if _window(t, 150.0, 180.0):
            u["wheel_failed_tc"] = (False, False, True, False)
        if _window(t, 20.0, 30.0) or _window(t, 220.0, 221.0):   # a tachometer reading 0.5 h_max
            u["tach_w_wheel"] = (u["tach_w_wheel"][0] + 314.0, *u["tach_w_wheel"][1:])
        dumping.append(py.dumping.active)

    py, k, in_c, seen, counter = _run(
        use_kernel, monkeypatch, 3000, plant_over=_SETTLING,
        fsw_over={"mode_initial": 2, "n_wheels": 4}, events=events)
    assert seen == {modes.NOMINAL}
    assert in_c > 2800 and counter.refs == 0     # the IGRF references are evaluated in C
    assert sum(a != b for a, b in zip(dumping, dumping[1:])) >= 4


@pytest.mark.parametrize("field_model", [0, 1])
@pytest.mark.parametrize("ref_period", [0.0, 1.0, 0.7])
@pytest.mark.parametrize("h", [P, 3 * P, 0.05 * P])
def test_reference_periods_and_step_sizes(use_kernel, monkeypatch, field_model, ref_period, h):
    """The field extrapolated between evaluations every cycle, every 10 and every 7 cycles, on
    steps of one cycle, of three, and of a twentieth (most steps run no cycle); the IGRF
    references evaluated in C (env_kernel.h), the tilted dipole's asked of the Python."""
    n = {P: 600, 3 * P: 200}.get(h, 4000)
    plant_over = {"att0_euler_deg": (5.0, 5.0, -5.0), "integrator_step": min(h, 0.05)}
    py, k, in_c, seen, counter = _run(use_kernel, monkeypatch, n, h=h, plant_over=plant_over,
                                      fsw_over={"mode_initial": 2, "ref_model_period": ref_period,
                                                "field_model": field_model})
    assert seen == {modes.NOMINAL} and in_c > 0.95 * py.k
    if field_model == 0:
        assert counter.refs == 0
    else:
        assert counter.refs >= in_c // max(1, round(ref_period / P)) - 1


def test_faults_telecommands_and_wheel_failure(use_kernel, monkeypatch):
    """Telecommands to ACQUISITION and back to NOMINAL, the z wheel failed (TWO_AXIS) and
    repaired, a star tracker 25 deg off that makes the pointing fault fire after its persistence
    (NOMINAL -> ACQUISITION in the Python), with pickles with and without the kernel in between."""
    def events(t, u, truth, py):
        if _window(t, 30.0, 32.0):
            u["mode_request"] = 1
        if _window(t, 40.0, 50.0):
            u["mode_request"] = 2
        if _window(t, 60.0, 80.0):
            u["wheel_failed_tc"] = (False, False, True, False)
        if _window(t, 100.0, 115.0):
            u["st_valid"] = True
            u["st_q_BI"] = rot.qmul(rot.quat_from_axis_angle((1.0, 0.0, 0.0), 0.44), truth["q_BI"])
    py, k, in_c, seen, _ = _run(
        use_kernel, monkeypatch, 1100, plant_over=_SETTLING,
        fsw_over={"mode_initial": 2, "safe_error_deg": 20.0, "safe_persistence": 2.0}, events=events,
        pickles=(450, 950))
    assert seen == {modes.ACQUISITION, modes.NOMINAL, modes.TWO_AXIS}
    assert py.logic.last_reason == "persistent fault: pointing" and in_c > 600


def test_acquisition_to_nominal(use_kernel, monkeypatch):
    """From ACQUISITION at low rates: the MEKF starts, the pointing runs on it (Python cycles),
    the logic enters NOMINAL, and the kernel takes the cycles over from there."""
    py, k, in_c, seen, _ = _run(
        use_kernel, monkeypatch, 2500,
        plant_over={"att0_euler_deg": (20.0, -10.0, 30.0), "w0_BI_B_rpm": (0.05, -0.05, 0.05)},
        fsw_over={"mode_initial": 1, "acq_persistence": 30.0}, pickles=(1200,))
    assert seen == {modes.ACQUISITION, modes.NOMINAL} and py.logic.mode == modes.NOMINAL
    assert in_c > 500


def test_not_the_common_case_stays_python(use_kernel, monkeypatch):
    """QUEST: every cycle runs in Python (through the kernel's pieces), the same bits."""
    py, k, in_c, seen, _ = _run(use_kernel, monkeypatch, 200, plant_over={"att0_euler_deg": (5.0, 5.0, 5.0)},
                                fsw_over={"mode_initial": 2, "attitude_method": 1})
    assert in_c == 0 and seen == {modes.NOMINAL}


def test_errors_are_the_pythons(use_kernel):
    """What step() raises, step_flat raises, with the state in the kernel: a mode request out
    of range, too long a step, a GNSS fix beyond any orbit; the state stays the Python's."""
    u = core_values(ADCS_FSW, "input", {"css_I": (0.6, 0.0, 0.3, 0.0, 0.5, 0.0), "mag_B_B": (2e-5, -1e-5, 3e-5)})
    py, k = _pair(use_kernel, core_values(ADCS_FSW, "parameter", {"mode_initial": 2}), u)
    for i in range(5):
        assert _same(k.step_flat(i * P, P, u), ADCS_FSW.flatten_outputs(py.step(i * P, P, u)))
    t = 5 * P
    for h, bad, error in ((P, {"mode_request": 7}, InputError), (1e300, {}, FmuError),
                          (P, {"gnss_r_I": (1e10, 0.0, 0.0)}, InputError)):
        for step in (py.step, k.step_flat):
            with pytest.raises(error):
                step(t, h, dict(u, **bad))
        assert _same(_state(k), _state(py))
    assert _same(k.step_flat(t, P, u), ADCS_FSW.flatten_outputs(py.step(t, P, u)))


def test_orchestrator_entry_points(use_kernel):
    """fsw_step called through its address on the context's, rc resolved by kernel_resolve: the
    outputs of step_flat."""
    params = core_values(ADCS_FSW, "parameter", {"mode_initial": 2})
    u = core_values(ADCS_FSW, "input", {"css_I": (0.6, 0.0, 0.3, 0.0, 0.5, 0.0), "mag_B_B": (2e-5, -1e-5, 3e-5)})
    use_kernel(True)
    a, b = FswModel(params, 0.0, u), FswModel(params, 0.0, u)
    step = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_void_p,
                            ctypes.c_void_p)(b._kern.step_address)
    flat_in = (ctypes.c_double * fsw_kernel.N_IN)(*[x for v in ADCS_FSW.of("input") for x in _flat(u[v.name])])
    out = (ctypes.c_double * fsw_kernel.N_OUT)()
    for i in range(30):
        t = i * P
        y = a.step_flat(t, P, u)
        while rc := step(b._kern.ctx_address, t, P, flat_in, out):
            b.kernel_resolve(rc, t, P, u)
        assert list(out) == [float(x) for x in y]
    assert _same(_state(a), _state(b))


def _flat(x):
    return x if isinstance(x, tuple) else (x,)


def test_fmu_same_as_python(monkeypatch):
    """The built FMU (python -m fmus.build) carries the kernel, finds it, and gives the Python
    model's outputs, with the kernel and without."""
    monkeypatch.delenv("ADCS_KERNEL_DIR", raising=False)
    assert fmu_finds_kernel("AdcsFsw", "fsw_kernel")
    u = core_values(ADCS_FSW, "input", {"css_I": (0.6, 0.0, 0.3, 0.0, 0.5, 0.0), "mag_B_B": (2e-5, -1e-5, 3e-5),
                                      "gyro_w_B": (1e-3, -2e-3, 5e-4), "tach_w_wheel": (50.0, -30.0, 80.0, 0.0)})
    monkeypatch.setenv("ADCS_KERNELS", "off")
    py = FswModel(core_values(ADCS_FSW, "parameter", {"mode_initial": 2}), 0.0, u)
    names = [v.name for v in ADCS_FSW.of("output")]
    runs = []
    for on in ("on", "off"):
        monkeypatch.setenv("ADCS_KERNELS", on)
        with FmuRunner("AdcsFsw", flat({"mode_initial": 2}), inputs=flat(u)) as fmu:
            rows = []
            for i in range(60):
                fmu.step(P)
                rows.append([fmu.get(n) for n in fmu.vars if fmu.vars[n].causality == "output"])
            runs.append(rows)
    assert runs[0] == runs[1]
    for i, row in enumerate(runs[0]):
        y = ADCS_FSW.flatten_outputs(py.step(i * P, P, u))
        assert row == y, (i, names)
