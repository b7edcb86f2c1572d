"""The flight software's compiled kernel (fmus/adcs_fsw/fsw_kernel.c) against the Python it
mirrors, bit for bit: each piece on thousands of random and edge-case inputs, the whole model
core over closed-loop runs with injected events (every output of every cycle, and the state at
the end), a pickle round trip in the middle of a run, and the Python's exceptions where its
arithmetic raises. The kernels are built by tests/conftest.py (fmus.native.loader.build_kernels)
and found through $ADCS_KERNEL_DIR; ADCS_KERNELS=off gives the Python model."""
from __future__ import annotations

import copy
import ctypes
import math
import pickle
import random

import numpy as np
import pytest

from fmus.adcs_fsw import fsw_kernel, mekf as mekf_module
from fmus.adcs_fsw.interface import ADCS_FSW
from fmus.adcs_fsw.mekf import Mekf
from fmus.adcs_fsw.model import FswModel
from fmus.common import rotation as rot
from fmus.plant.interface import PLANT
from fmus.plant.model import PlantModel
from fmus.sensors.interface import SENSORS
from fmus.sensors.model import SensorsModel
from orchestration.parameter_sets import PARAMETER_SETS, core_values

H = 0.1
Doubles = ctypes.c_double


@pytest.fixture
def lib(use_kernel):
    use_kernel(True)
    lib = fsw_kernel.load()
    assert lib is not None
    return lib


def _same(a, b) -> bool:
    """Equal to the bit: floats by their hex (0.0 is not -0.0), sequences, dicts and objects
    member by member (a list equals a tuple of the same items)."""
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(map(_same, a, b))
    if type(a) is not type(b):
        return False
    if isinstance(a, float):
        return a.hex() == b.hex()
    if isinstance(a, (bool, int, str, type(None))):
        return a == b
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and np.array_equal(a, b)
    return _same(_state(a), _state(b))


def _state(obj):
    state = obj.__getstate__()
    if isinstance(obj, FswModel):
        state = dict(state, alloc=obj.alloc._cache)   # alloc._last only memoises the Python path
    return state


def _first_difference(a: dict, b: dict):
    return next(((k, a[k], b[k]) for k in a if not _same(a[k], b[k])), None)


def _params(**over):
    p = {v.name: v.start for v in ADCS_FSW.of("parameter")}
    p.update({k: v for k, v in PARAMETER_SETS["CONASAT"].items() if k in p})
    p.update(over)
    return p


def _inputs(**over):
    u = {v.name: v.start for v in ADCS_FSW.of("input")}
    u.update(gnss_r_I=(7.0e6, 1.0e5, 3.0e4), gnss_v_I=(-100.0, 6800.0, 3200.0))
    u.update(over)
    return u


def _pair(use_kernel, params, inputs):
    """(Python model, kernel model), built alike."""
    use_kernel(False)
    py = FswModel(params, 0.0, inputs)
    use_kernel(True)
    k = FswModel(params, 0.0, inputs)
    assert py._kern is None and isinstance(k._kern, fsw_kernel.FswKernel)
    return py, k


def _unit(rng, n=3):
    v = [rng.gauss(0.0, 1.0) for _ in range(n)]
    s = math.sqrt(sum(x * x for x in v))
    return tuple(x / s for x in v)


def _vec(rng, scale):
    return tuple(scale * x for x in _unit(rng))


# ---------------------------------------------------------------- the pieces on their own
def test_kernel_loads_and_is_switched_off(use_kernel, lib):
    assert (lib.fsw_ws_size(), lib.fsw_mekf_size()) == (fsw_kernel.WS_SIZE, fsw_kernel.MEKF_SIZE)
    use_kernel(False)
    assert fsw_kernel.load() is None
    assert FswModel(_params(), 0.0, _inputs())._kern is None


def test_quat_from_dcm(lib):
    rng = random.Random(1)
    cases = [rot.dcm(rot.qnormalize(_unit(rng, 4))) for _ in range(4000)]
    # every branch of Shepperd's method: near 180 deg about each axis, near 0, exact flips
    for axis in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), _unit(rng)):
        for angle in (0.0, 1e-12, 1e-3, 2.0, math.pi - 1e-3, math.pi - 1e-9, math.pi):
            cases.append(rot.dcm(rot.quat_from_axis_angle(axis, angle)))
    for d in ((1.0, -1.0, -1.0), (-1.0, 1.0, -1.0), (-1.0, -1.0, 1.0), (1.0, 1.0, 1.0)):
        cases.append(((d[0], 0.0, 0.0), (0.0, d[1], 0.0), (0.0, 0.0, d[2])))
    # not quite orthonormal (TRIAD's rounding, and worse)
    cases += [tuple(tuple(x + rng.gauss(0.0, 1e-3) for x in row) for row in c) for c in cases[:1000]]
    c_in, q_out = (Doubles * 9)(), (Doubles * 4)()
    for c in cases:
        c_in[:] = [x for row in c for x in row]
        lib.fsw_quat_from_dcm(c_in, q_out)
        assert _same(tuple(q_out), rot.quat_from_dcm(c)), c


def test_triad(lib):
    from fmus.adcs_fsw import attitude
    rng = random.Random(2)
    cases = []
    for _ in range(4000):
        cases.append(tuple(_vec(rng, 10.0 ** rng.uniform(-6.0, 7.0)) for _ in range(4)))
    for _ in range(200):   # parallel, antiparallel and nearly parallel pairs; zero first vectors
        b1, r1 = _unit(rng), _unit(rng)
        tilt = rng.choice((0.0, 1e-10, 1e-9, 1.1e-9, 1e-6))
        b2 = tuple(rng.choice((-3.0, 2.0)) * x + tilt * y for x, y in zip(b1, _unit(rng)))
        cases += [(b1, b2, r1, _unit(rng)), (_unit(rng), _unit(rng), r1, b2), ((0.0,) * 3, b1, r1, b2)]
    io, c_out = (Doubles * 12)(), (Doubles * 9)()
    failed = 0
    for b1, b2, r1, r2 in cases:
        io[:] = b1 + b2 + r1 + r2
        ok = lib.fsw_triad(io, c_out)
        try:
            c = attitude.triad(b1, b2, r1, r2)
        except ValueError:
            assert not ok
            failed += 1
            continue
        assert ok and _same(tuple(c_out), [x for row in c for x in row])
    assert failed > 200
    # a zero second vector: the Python divides by zero, the C gives NaN (fsw_estimate's rule)
    io[:] = (1.0, 0.0, 0.0) + (0.0,) * 3 + (0.0, 1.0, 0.0, 1.0, 0.0, 0.0)
    assert lib.fsw_triad(io, c_out) and not all(map(math.isfinite, c_out))
    with pytest.raises(ZeroDivisionError):
        attitude.triad((1.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0))


def test_mekf_propagate_and_update(lib):
    """Random filters through random sequences of steps: rates from zero (the gyro reading equals
    the bias) through the small-angle series (th < 0.1, and either side of it) to large, a
    changing dt (Qd recomputed), measurements of either sign, an explicit R."""
    rng = random.Random(3)
    x = (Doubles * fsw_kernel.MEKF_SIZE)()
    w_in, q_in, r_in = (Doubles * 3)(), (Doubles * 4)(), (Doubles * 9)()
    var = lambda lo, hi: (10.0 ** rng.uniform(lo, hi) if rng.random() < 0.5  # noqa: E731
                          else tuple(10.0 ** rng.uniform(lo, hi) for _ in range(3)))
    steps = 0
    for _ in range(80):
        f = Mekf(_unit(rng, 4), _vec(rng, 1e-3 * rng.random()), var(-6, -1), var(-8, -2), var(-8, -3),
                 rng.choice((0.0, var(-14, -8))), var(-6, -2))
        x[:] = f.flat_state()
        dt = rng.choice((0.1, 1.0, rng.uniform(1e-3, 5.0)))
        for _ in range(60):
            if rng.random() < 0.55:
                if rng.random() < 0.1:
                    dt = rng.uniform(1e-3, 5.0)
                kind = rng.random()
                if kind < 0.15:
                    w = f.bias
                elif kind < 0.3:
                    th = 0.1 * (1.0 + rng.choice((-1e-12, 0.0, 1e-12, -1e-3, 1e-3)))
                    w = tuple(b + th / dt * e for b, e in zip(f.bias, _unit(rng)))
                else:
                    w = _vec(rng, 10.0 ** rng.uniform(-7.0, 0.5))
                f.propagate(w, dt)
                w_in[:] = w
                lib.fsw_mekf_propagate(x, w_in, dt)
            else:
                q = rot.qmul(rot.quat_from_axis_angle(_unit(rng), 10.0 ** rng.uniform(-6.0, 0.5)), f.q)
                if rng.random() < 0.5:
                    q = tuple(-e for e in q)
                R = None
                if rng.random() < 0.2:
                    R = [[rng.gauss(0.0, 1e-6) + (1e-4 if i == j else 0.0) for j in range(3)] for i in range(3)]
                f.update(q, R)
                q_in[:] = q
                r_in[:] = f._R if R is None else mekf_module._sym(tuple(e for row in R for e in row))
                lib.fsw_mekf_update(x, q_in, r_in)
            assert _same(tuple(x), f.flat_state())
            steps += 1
    assert steps > 4000


def test_orbit_propagation(use_kernel):
    rng = random.Random(4)
    for j2 in (True, False):
        py, k = _pair(use_kernel, _params(onboard_j2=j2), _inputs())
        for _ in range(400):
            rn = rng.uniform(6.6e6, 4.3e7)
            r = _vec(rng, rn)
            v = _vec(rng, math.sqrt(3.986004418e14 / rn) * rng.uniform(0.7, 1.3))
            t_orbit = rng.uniform(0.0, 1e4)
            span = rng.choice((0.0, -0.05, 1e-10, rng.uniform(0.0, 0.1), rng.uniform(0.1, 2.0), 0.3))
            for m in (py, k):
                m.r, m.v, m.t_orbit = r, v, t_orbit
                m._propagate_orbit(t_orbit + span)
            assert _same((py.r, py.v, py.t_orbit), (k.r, k.v, k.t_orbit))
        # r^2 underflows to 0: the Python divides by zero, the kernel hands the step back to it
        for m in (py, k):
            m.r, m.v, m.t_orbit = (1e-170, 0.0, 0.0), (0.0, 1.0, 0.0), 0.0
            with pytest.raises(ZeroDivisionError):
                m._propagate_orbit(0.1)


def _filters(rng, n):
    """Filters with a random history (full covariance blocks), and no filter."""
    out = [None]
    for _ in range(n):
        f = Mekf(_unit(rng, 4), _vec(rng, 1e-3), 10.0 ** rng.uniform(-5, -2), 10.0 ** rng.uniform(-7, -3))
        for _ in range(rng.randrange(0, 30)):
            f.propagate(_vec(rng, 10.0 ** rng.uniform(-4, -1)), H)
            f.update(rot.qmul(rot.quat_from_axis_angle(_unit(rng), rng.uniform(0.0, 0.1)), f.q))
        out.append(f)
    return out


@pytest.mark.parametrize("over", [{}, {"target_frame": 2, "triad_primary": 1, "n_wheels": 4}])
def test_estimate(use_kernel, over):
    """FswModel._estimate (frames, sun sensors, TRIAD, MEKF, wheel momentum) on random states and
    measurements: sunlit, eclipse, currents below the threshold, a field below its threshold or
    parallel to the sun (no TRIAD), the star tracker, no filter, a zero rate, failed wheels."""
    rng = random.Random(5)
    py, k = _pair(use_kernel, _params(**over), _inputs())
    filters = _filters(rng, 12)
    kinds = set()
    for _ in range(2000):
        rn = rng.uniform(6.6e6, 8e6)
        r, v = _vec(rng, rn), _vec(rng, 7.5e3)
        sun_I, B_I = _unit(rng), _vec(rng, rng.uniform(1e-5, 6e-5))
        s_true = _unit(rng)
        css = tuple(max(0.0, rot.dot(n, s_true)) * rng.uniform(0.8, 1.1) for n in k.css_normals)
        B_B = _vec(rng, rng.uniform(1e-5, 6e-5))
        kind = rng.choice(("lit", "lit", "eclipse", "dim", "weak field", "parallel", "star tracker"))
        if kind == "eclipse":
            css = (0.0,) * 6
        elif kind == "dim":
            css = tuple(0.01 * c for c in css)
        elif kind == "weak field":
            B_B = _vec(rng, 1e-7)
        elif kind == "parallel":
            css, B_B = (0.7, 0.0, 0.0, 0.0, 0.0, 0.0), (rng.choice((-3e-5, 2e-5)), 0.0, 0.0)
        kinds.add(kind)
        f = rng.choice(filters)
        gyro = _vec(rng, 10.0 ** rng.uniform(-5, -1))
        gyro_prev = rng.choice((None, gyro, f.bias if f else gyro))   # f.bias: a zero rate
        u = _inputs(css_I=css, mag_B_B=B_B, gyro_w_B=gyro, st_valid=kind == "star tracker",
                    st_q_BI=_vec(rng, rng.uniform(0.5, 2.0)) + (rng.gauss(0.0, 1.0),),
                    tach_w_wheel=tuple(rng.uniform(-600.0, 600.0) for _ in range(4)),
                    wheel_failed_tc=tuple(rng.random() < 0.2 for _ in range(4)))
        results = []
        for m in (py, k):
            m.r, m.v, m.sun_I, m.gyro_prev, m.mekf = r, v, sun_I, gyro_prev, copy.deepcopy(f)
            results.append(m._estimate(u, B_I, m._wheel_config(u["wheel_failed_tc"])[1]))
        assert _same(*results), (kind, results)
        assert _same(py.mekf, k.mekf)
    assert len(kinds) == 6


def test_estimate_raises_what_the_python_raises(use_kernel):
    """Where the Python's arithmetic raises, the kernel's result is not finite: the model redoes
    the step in Python, from the same state, and raises the same."""
    rng = random.Random(6)
    py, k = _pair(use_kernel, _params(mode_initial=2), _inputs())
    for u, error in ((_inputs(st_valid=True, st_q_BI=(0.0, 0.0, 0.0, 0.0)), ZeroDivisionError),
                     (_inputs(gyro_w_B=(1e300, 0.0, 0.0)), ValueError)):       # math.sin(inf)
        f = _filters(rng, 1)[1]
        for m in (py, k):
            m.sun_I, m.gyro_prev, m.mekf = (0.0, 0.0, 1.0), u["gyro_w_B"], copy.deepcopy(f)
            with pytest.raises(error):
                m._estimate(u, (2e-5, 0.0, 1e-5), m._wheel_config(u["wheel_failed_tc"])[1])
        assert _same(py.mekf, k.mekf)
        assert k._kern.mx_of is None            # the kernel's copy of the filter is stale


@pytest.mark.parametrize("over", [{}, {"n_wheels": 4, "pid_kp": 0.05, "pid_ki": 0.0}])
def test_nominal_control(use_kernel, over):
    """FswModel._nominal (PID with conditional integration, allocation with saturation, dumping)
    on random errors, rates, integrals (inside and beyond the clamp), failed wheels, fields (zero
    included) and dumping flags."""
    rng = random.Random(7)
    py, k = _pair(use_kernel, _params(**over), _inputs())
    i_max = py.pid.i_max
    clipped = 0
    for _ in range(3000):
        att_err = _vec(rng, 10.0 ** rng.uniform(-5, 0.5))
        q_att, w_gyro, w_OI = _unit(rng, 4), _vec(rng, 10.0 ** rng.uniform(-5, -1)), _vec(rng, 1.1e-3)
        h_B = _vec(rng, rng.uniform(0.0, 0.02))
        B_B = rng.choice((_vec(rng, 3e-5), (0.0, 0.0, 0.0)))
        dump = rng.random() < 0.5
        integral = tuple(rng.uniform(-1.5, 1.5) * i_max for _ in range(3))
        failed = tuple(rng.random() < 0.15 for _ in range(4))
        results = []
        for m in (py, k):
            m.pid.integral = integral
            active = m._wheel_config(failed)[1]
            results.append((m._nominal(att_err, q_att, w_gyro, w_OI, active, dump, h_B, B_B), m.pid.integral))
        assert _same(*results), results
        clipped += max(abs(x) for x in results[0][0][0]) == py.alloc.tmax[0]
    assert clipped > 100


# ---------------------------------------------------------------- the model core over runs
def _world(plant_over, fsw_over):
    pin = core_values(PLANT, "input")
    plant = PlantModel(core_values(PLANT, "parameter", plant_over), 0.0, pin)
    sin_ = core_values(SENSORS, "input")
    sin_.update({k: v for k, v in plant.outputs().items() if k in sin_})
    sensors = SensorsModel(core_values(SENSORS, "parameter"), 0.0, sin_)
    fin = core_values(ADCS_FSW, "input")
    fin.update({k: v for k, v in sensors.outputs().items() if k in fin})
    return plant, pin, sensors, sin_, core_values(ADCS_FSW, "parameter", fsw_over), fin


def _events(i, u, truth):
    """The input events of cycle i: eclipse, GNSS outage, star tracker (an unnormalised
    quaternion), a wheel failure and its repair, telecommanded modes."""
    if 100 <= i < 160:
        u["css_I"] = (0.0,) * 6
    if 180 <= i < 230:
        u["gnss_valid"] = False
    if 250 <= i < 270:
        u["st_valid"], u["st_q_BI"] = True, tuple(2.0 * x for x in truth["q_BI"])
    if 300 <= i < 340:
        u["wheel_failed_tc"] = (False, False, True, False)
    if 360 <= i < 380:
        u["mode_request"] = 1
    return u


def _closed_loop(use_kernel, n, plant_over, fsw_over, check=True):
    """The Python FSW core in the loop with the plant and sensors cores, the kernel FSW core fed the
    same inputs, every output of every step compared (unless not check). Returns the two models,
    the FSW's parameters, initial and per-step inputs [(t, h, inputs)], and the modes seen."""
    plant, pin, sensors, sin_, params, fin = _world(plant_over, fsw_over)
    fsw_py, fsw_k = _pair(use_kernel, params, fin)
    truth = plant.outputs()
    steps, modes = [], set()
    for i in range(n):
        t = i * H
        sin_.update({name: truth[name] for name in sin_ if name in truth})
        y_s = sensors.step(t, H, sin_)
        u = _events(i, dict(fin, **{name: y_s[name] for name in fin if name in y_s}), truth)
        steps.append((t, H, u))
        y_py = fsw_py.step(t, H, u)
        if check:
            y_k = fsw_k.step(t, H, u)
            assert _same(y_py, y_k), (i, _first_difference(y_py, y_k))
        modes.add(y_py["mode"])
        pin["tau_w_cmd"], pin["m_cmd_B"] = y_py["tau_w_cmd"], y_py["m_cmd_B"]
        truth = plant.step(t, H, pin)
    return fsw_py, fsw_k, params, fin, steps, modes


@pytest.mark.parametrize("plant_over, fsw_over, modes", [
    # NOMINAL from a large error: slew, saturation, dumping, the events (4 wheels: one may fail)
    ({"att0_euler_deg": (60.0, 30.0, 40.0), "w0_BI_B_rpm": (0.6, 0.3, 0.9)},
     {"mode_initial": 2, "n_wheels": 4}, {1, 2}),
    # ACQUISITION at low rates: the MEKF starts and the safe-mode pointing runs on it
    ({"att0_euler_deg": (20.0, -10.0, 30.0), "w0_BI_B_rpm": (0.2, -0.1, 0.1)},
     {"mode_initial": 1, "m_residual_comp_B": (0.01, -0.01, 0.005)}, {1}),
    # QUEST and LVLH: the single-frame attitude stays Python, orbit and control go to the kernel;
    # the failed z wheel leaves x and y (TWO_AXIS)
    ({"w0_BI_B_rpm": (0.3, 0.3, 0.3)}, {"mode_initial": 2, "attitude_method": 1, "target_frame": 2},
     {1, 2, 3}),
])
def test_model_core_over_a_run(use_kernel, plant_over, fsw_over, modes):
    fsw_py, fsw_k, _, _, _, seen = _closed_loop(use_kernel, 420, plant_over, fsw_over)
    assert seen == modes
    assert _same(_state(fsw_py), _state(fsw_k))
    # the kernel was used: the MEKF went through it (TRIAD), the wheel PID did (QUEST)
    triad = fsw_over.get("attitude_method", 0) == 0
    assert fsw_k._kern.triad_cube == triad
    if triad:
        assert fsw_k.mekf is not None and fsw_k._kern.mx_of is fsw_k.mekf
    else:
        assert fsw_k._kern.rows_of is not None


def test_pickle_round_trip_mid_run(use_kernel):
    """A kernel model pickled after 200 cycles (an FMU state) and restored, with the kernel and
    without, continues bit for bit like the Python model that ran through."""
    _, _, params, fin, steps, _ = _closed_loop(use_kernel, 400, {"att0_euler_deg": (60.0, 30.0, 40.0)},
                                               {"mode_initial": 2}, check=False)
    ref, k = _pair(use_kernel, params, fin)
    for t, h, u in steps[:200]:
        ref.step(t, h, u)
        k.step(t, h, u)
    blob = pickle.dumps(k)
    assert _same(_state(pickle.loads(pickle.dumps(ref))), _state(pickle.loads(blob)))
    use_kernel(True)
    restored_k = pickle.loads(blob)
    use_kernel(False)
    restored_py = pickle.loads(blob)
    assert isinstance(restored_k._kern, fsw_kernel.FswKernel) and restored_py._kern is None
    for t, h, u in steps[200:]:
        y = ref.step(t, h, u)
        for m in (k, restored_k, restored_py):
            assert _same(m.step(t, h, u), y), t
    for m in (k, restored_k, restored_py):
        assert _same(_state(m), _state(ref))
