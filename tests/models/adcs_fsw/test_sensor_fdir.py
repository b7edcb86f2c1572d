"""The sensor FDIR of the flight software (fmus/adcs_fsw/fdir.c) on synthetic readings with the
sensors' Gaussian noise, and the MEKF's one-vector update (mekf.c, fsw_mekf_update_vector)
against a numpy Kalman update of the same linearisation and against a static attitude."""
from __future__ import annotations

import ctypes
import math
from ctypes import POINTER, Structure, c_double, c_int, c_int64

import numpy as np
import pytest

from support import clib
from support.adcs_fsw import Mekf

D = POINTER(c_double)
DEG_H = math.pi / 180.0 / 3600.0
SIGMA = (5.0 * DEG_H, 100e-9, 0.01)                 # gyro, magnetometer, sun sensors
P, N_FROZEN, N_WIN, PERSIST = 0.1, 10, 100, 2
N_DRIFT, DRIFT_TOL = 10, math.radians(2.0)           # the drift test: 1 s windows, 2 deg
GYRO, MAG, CSS = 0, 1, 2


class SensorTest(Structure):
    _fields_ = [*[(f, c_int) for f in ("health", "n_hist", "noise_fails", "bias_fails", "lit1", "lit2")],
                *[(f, c_int64) for f in ("frozen", "n_e", "n_b")], ("x1", c_double * 6), ("x2", c_double * 6),
                *[(f, c_double) for f in ("e2", "ref", "b_sum", "ratio_last", "bias_last")]]


class SensorFdir(Structure):
    _fields_ = [("on", c_int), ("persistence", c_int), ("g_open", c_int), ("n_frozen", c_int64), ("n_win", c_int64),
                ("g_n", c_int64), ("ratio", c_double), ("var6", c_double * 3), ("mag_norm_tol", c_double),
                ("css_pair_tol", c_double), ("gyro_rate_tol", c_double), ("s", SensorTest * 3), ("q_g", c_double * 4),
                ("n_drift", c_int64), ("d_n", c_int64), ("drift_tol", c_double), ("d_sun", c_double),
                ("d_field", c_double), ("d_rise", c_int64)]


class Inputs(Structure):
    _fields_ = [*[(f, D) for f in ("gyro", "mag", "css", "gyro_d2", "q_meas", "w_prev")],
                ("sun_residual", c_double), ("field_residual", c_double), ("blame", POINTER(c_int64)),
                ("B_model_norm", c_double), ("P", c_double), ("lit_model", c_int), ("css_lit", c_int), ("cube", c_int)]


@pytest.fixture(scope="module")
def lib():
    lib = clib.model("AdcsFsw")
    lib.fsw_sensor_fdir_init.argtypes = [POINTER(SensorFdir), c_int, c_int64, c_int64, c_int, c_double, D, c_double,
                                         c_double, c_double, c_int64, c_double]
    lib.fsw_sensor_fdir_update.argtypes = [POINTER(SensorFdir), POINTER(Inputs)]
    lib.fsw_sensor_fdir_update.restype = c_int
    lib.fsw_mekf_init.argtypes = [POINTER(Mekf), D, D, c_double, c_double, c_double, c_double, c_double]
    lib.fsw_mekf_update_vector.argtypes = [POINTER(Mekf), D, D, D, D, D, c_double]
    lib.fsw_mekf_update_vector.restype = c_int
    return lib


def arr(x):
    x = np.asarray(x, float).ravel()
    return (c_double * len(x))(*x)


def run(lib, n, reading, mag_norm=30e-6, lit=True, q_meas=None, w_prev=None, residuals=None, blame=None):
    """n cycles of reading(k) -> (gyro, mag, css); returns the health codes and the cycles at
    which each sensor was declared. blame(k): the MEKF gate's counts (gyro, mag, css)."""
    f = SensorFdir()
    lib.fsw_sensor_fdir_init(ctypes.byref(f), 1, N_FROZEN, N_WIN, PERSIST, 9.0, arr(SIGMA), 3e-6, 0.05, 5e-3,
                             N_DRIFT, DRIFT_TOL)
    declared = [None] * 3
    for k in range(n):
        g, m, c = reading(k)
        keep = [arr(g), arr(m), arr(c), arr([0.0, 0.0, 0.0])]
        qm = arr(q_meas(k)) if q_meas else None
        wp = arr(w_prev(k)) if w_prev else None
        sun_r, field_r = residuals(k) if residuals else (-1.0, -1.0)
        votes = (c_int64 * 3)(*(blame(k) if blame else (0, 0, 0)))
        inp = Inputs(*keep, qm, wp, sun_r, field_r, votes, mag_norm, P, int(lit), int(sum(c) >= 0.1), 1)
        bits = lib.fsw_sensor_fdir_update(ctypes.byref(f), ctypes.byref(inp))
        for i in range(3):
            if bits & (1 << i):
                declared[i] = k
    return [f.s[i].health for i in range(3)], declared


def nominal(rng, gyro_scale=1.0, mag_scale=1.0, css_scale=1.0, mag_bias=0.0, css_bias=0.0):
    B = np.array([20e-6, -15e-6, 16.6e-6])             # |B| = 30 uT
    s = np.array([0.6, -0.48, 0.64])                   # the sun, unit
    cos = np.array([max(x, 0.0) for v in s for x in (v, -v)])

    def reading(k):
        g = np.array([0.0, 0.0, 1.1e-3]) + gyro_scale * SIGMA[0] * rng.standard_normal(3)
        m = B + mag_bias + mag_scale * SIGMA[1] * rng.standard_normal(3)
        c = np.where(cos > 0.0, cos * (1.0 + css_scale * SIGMA[2] * rng.standard_normal(6)), 0.0) + css_bias
        return g, m, np.maximum(c, 0.0)
    return reading


def test_nominal_noise_raises_nothing_in_1e4_cycles(lib):
    health, declared = run(lib, 10000, nominal(np.random.default_rng(1)))
    assert health == [0, 0, 0]


def test_noise_of_the_dispersed_gyro_is_not_an_increase(lib):
    """7 deg/h, the campaign's largest: ratio (7/5)^2 = 2, under 9."""
    assert run(lib, 5000, nominal(np.random.default_rng(2), gyro_scale=1.4))[0] == [0, 0, 0]


@pytest.mark.parametrize("i, kw", [(GYRO, {"gyro_scale": 10.0}), (MAG, {"mag_scale": 10.0}),
                                   (CSS, {"css_scale": 10.0})])
def test_noise_increase_is_declared_after_two_windows(lib, i, kw):
    health, declared = run(lib, 400, nominal(np.random.default_rng(3), **kw))
    assert health == [4 if j == i else 0 for j in range(3)]
    assert declared[i] == 2 * N_WIN + 1          # the first window opens with the third reading


@pytest.mark.parametrize("i", [GYRO, MAG, CSS])
def test_frozen_reading_is_stuck_and_zeros_are_zero(lib, i):
    base = nominal(np.random.default_rng(4))
    held = {}

    def stuck(k):
        x = list(base(k))
        if k >= 50:
            held.setdefault(k >= 50, x[i])
            x[i] = held[True]
        return x

    def zero(k):
        x = list(base(k))
        if k >= 50:
            x[i] = np.zeros_like(x[i])
        return x
    for reading, code in ((stuck, 1), (zero, 2)):
        health, declared = run(lib, 200, reading)
        assert health[i] == code and declared[i] == 50 + N_FROZEN
        assert [h for j, h in enumerate(health) if j != i] == [0, 0]


def test_sun_sensors_at_zero_in_the_shadow_are_no_fault(lib):
    base = nominal(np.random.default_rng(5))
    dark = lambda k: (*base(k)[:2], np.zeros(6))          # noqa: E731
    assert run(lib, 500, dark, lit=False)[0] == [0, 0, 0]
    assert run(lib, 500, dark, lit=True)[0] == [0, 0, 2]


def test_magnetometer_bias_jump_changes_the_norm(lib):
    """(5, 5, 5) uT on a 30 uT field: the norm grows by 9.4 uT, beyond 3 uT."""
    health, declared = run(lib, 300, nominal(np.random.default_rng(6), mag_bias=5e-6), mag_norm=30e-6)
    assert health == [0, 3, 0] and declared[MAG] == 2 * N_WIN - 1


def test_sun_sensor_bias_lights_opposite_faces(lib):
    health, declared = run(lib, 300, nominal(np.random.default_rng(7), css_bias=0.1))
    assert health == [0, 0, 3] and declared[CSS] == 2 * N_WIN - 1


def test_gyro_bias_jump_disagrees_with_the_single_frame_attitudes(lib):
    """The body turns at 1.1e-3 rad/s about z; the single-frame attitudes follow it, the gyro
    reads 0.01 rad/s more per axis: the propagated attitude is 10 deg off after the 10 s window."""
    w = np.array([0.0, 0.0, 1.1e-3])

    def q_true(k):
        a = w[2] * k * P
        return [0.0, 0.0, math.sin(a / 2), math.cos(a / 2)]
    for jump, code in ((0.0, 0), (0.01, 3)):
        health, _ = run(lib, 400, nominal(np.random.default_rng(8)), q_meas=q_true,
                        w_prev=lambda k: w + jump)
        assert health == [code, 0, 0]


def test_gyro_drift_is_declared_when_both_vectors_turn_away_from_the_estimate(lib):
    """The drift test on given residual angles (rad) of the sun and the field against the filter's
    attitude: both growing at 1 deg/s declare a bias jump in the first 1 s window whose means are
    both above 2 deg (the window 2-3 s: means 2.45 deg, at cycle 29); one vector alone, however far
    off (a vector sensor's own fault), both just below, or both rising from half the threshold to
    beyond it over more than 60 s (0.01 deg/s: a filter pulled off by a vector sensor's
    undeclared fault), declare nothing."""
    ramp = lambda k: math.radians(1.0) * k * P                                     # noqa: E731
    cases = {"both ramp": (lambda k: (ramp(k), ramp(k)), 3, 29),
             "the field alone": (lambda k: (math.radians(0.3), math.radians(20.0)), 0, None),
             "the sun alone": (lambda k: (math.radians(20.0), math.radians(0.3)), 0, None),
             "both below": (lambda k: (0.99 * DRIFT_TOL, 0.99 * DRIFT_TOL), 0, None),
             # a vector sensor's fault pulling the estimate off over minutes: 1 to 2 deg in 100 s
             "both slowly": (lambda k: (math.radians(0.01) * k * P, math.radians(0.01) * k * P), 0, None)}
    for name, (residuals, code, cycle) in cases.items():
        n = 3000 if name == "both slowly" else 300   # the slow ramp passes 2 deg at 200 s
        health, declared = run(lib, n, nominal(np.random.default_rng(3)), residuals=residuals)
        assert (health[GYRO], declared[GYRO]) == (code, cycle), name
        assert health[MAG] == health[CSS] == 0, name


# ---------------------------------------------------------------- the one-vector MEKF update
def cross(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def dcm(q):
    e, n = np.asarray(q[:3]), q[3]
    return (n * n - e @ e) * np.eye(3) + 2.0 * np.outer(e, e) - 2.0 * n * cross(e)


def test_vector_update_is_the_kalman_update_of_its_linearisation(lib):
    """z = b - C(q-) r, H = [2 [b^ x], 0] on (de, db), with a full, anisotropic R (the sun
    sensors' covariance is one): numpy's K = P H^T (H P H^T + R)^-1, P+ = (I - K H) P,
    q+ = (de, 1) (x) q- normalised, b+ = b + db."""
    rng = np.random.default_rng(9)
    f = Mekf()
    q0 = np.array([0.1, -0.2, 0.3, 0.9])
    q0 /= np.linalg.norm(q0)
    lib.fsw_mekf_init(ctypes.byref(f), arr(q0), arr([1e-4, -2e-4, 5e-5]), 2.5e-3, 1e-3, 1e-4, 1e-10, 1e-4)
    L = rng.standard_normal((6, 6)) * 1e-2
    Pm = L @ L.T + np.diag([1e-3] * 3 + [1e-5] * 3)
    for name, block in (("A", Pm[:3, :3]), ("B", Pm[:3, 3:]), ("D", Pm[3:, 3:])):
        getattr(f, name)[:] = block.ravel()
    r = np.array([0.3, 0.5, -0.8])
    r /= np.linalg.norm(r)
    b_meas = dcm(q0) @ r + np.array([0.01, -0.02, 0.005])
    M = rng.standard_normal((3, 3))
    R = math.radians(2.0) ** 2 * (M @ M.T + 0.1 * np.eye(3))
    lib.fsw_mekf_update_vector(ctypes.byref(f), arr(r), arr(b_meas), arr(R), None, None, 0.0)
    bh = dcm(q0) @ r
    H = np.hstack([2.0 * cross(bh), np.zeros((3, 3))])
    K = Pm @ H.T @ np.linalg.inv(H @ Pm @ H.T + R)
    x = K @ (b_meas - bh)
    Pp = (np.eye(6) - K @ H) @ Pm
    de = x[:3]
    e, n = q0[:3], q0[3]
    q = np.array([*(e + n * de + np.cross(e, de)), n - e @ de])
    assert np.allclose(np.array(f.q), q / np.linalg.norm(q), rtol=0, atol=1e-14)
    assert np.allclose(np.array(f.b), np.array([1e-4, -2e-4, 5e-5]) + x[3:], rtol=0, atol=1e-16)
    Pc = np.block([[np.reshape(f.A, (3, 3)), np.reshape(f.B, (3, 3))],
                   [np.reshape(f.B, (3, 3)).T, np.reshape(f.D, (3, 3))]])
    assert np.allclose(Pc, 0.5 * (Pp + Pp.T), rtol=0, atol=1e-15 * np.abs(Pm).max())


def test_the_gate_leaves_out_an_innovation_beyond_it(lib):
    """The update of the Kalman test above with a gate just above its normalised innovation
    squared z^T (H P H^T + R)^-1 z (numpy) is taken, bit for bit as without a gate; just below,
    it is left out and the filter is untouched."""
    rng = np.random.default_rng(14)
    q0 = np.array([0.1, -0.2, 0.3, 0.9])
    q0 /= np.linalg.norm(q0)
    L = rng.standard_normal((6, 6)) * 1e-2
    Pm = L @ L.T + np.diag([1e-3] * 3 + [1e-5] * 3)
    r = np.array([0.3, 0.5, -0.8])
    r /= np.linalg.norm(r)
    b_meas = dcm(q0) @ r + np.array([0.01, -0.02, 0.005])
    R = math.radians(0.5) ** 2 * np.eye(3)
    bh = dcm(q0) @ r
    H = 2.0 * cross(bh)
    z = b_meas - bh
    nis = z @ np.linalg.solve(H @ Pm[:3, :3] @ H.T + R, z)

    def update(gate):
        f = Mekf()
        lib.fsw_mekf_init(ctypes.byref(f), arr(q0), arr([0.0, 0.0, 0.0]), 2.5e-3, 1e-3, 1e-4, 1e-10, 1e-4)
        for name, block in (("A", Pm[:3, :3]), ("B", Pm[:3, 3:]), ("D", Pm[3:, 3:])):
            getattr(f, name)[:] = block.ravel()
        before = bytes(f)
        taken = lib.fsw_mekf_update_vector(ctypes.byref(f), arr(r), arr(b_meas), arr(R), None, None, gate)
        return taken, before, bytes(f)
    print(f"NIS {nis:.2f}")
    assert nis > 0.1
    taken, _, after = update(nis * (1 + 1e-9))
    assert taken == 1 and after == update(0.0)[2]
    taken, before, after = update(nis * (1 - 1e-9))
    assert taken == 0 and after == before


def test_two_vectors_in_turn_find_a_static_attitude(lib):
    """The sun and the field, one a cycle with their noise (1 and 2 deg), from a 10 deg error: after
    400 updates within 0.5 deg and within the filter's own 3 sigma (about 0.07 deg per axis)."""
    rng = np.random.default_rng(10)
    q_true = np.array([0.2, 0.1, -0.3, 0.93])
    q_true /= np.linalg.norm(q_true)
    ax = np.array([1.0, 1.0, 0.0]) / math.sqrt(2)
    dq = np.array([*(math.sin(math.radians(5)) * ax), math.cos(math.radians(5))])
    e, n, de, dn = q_true[:3], q_true[3], dq[:3], dq[3]
    q0 = np.array([*(dn * e + n * de - np.cross(de, e)), dn * n - de @ e])     # dq (x) q_true
    f = Mekf()
    lib.fsw_mekf_init(ctypes.byref(f), arr(q0), arr([0.0, 0.0, 0.0]), 2.5e-3, 1e-12, 1e-4, 1e-14, 1e-4)
    refs = [np.array([0.6, -0.48, 0.64]), np.array([0.0, 0.6, 0.8])]
    sig = [math.radians(1.0), math.radians(2.0)]
    for k in range(400):
        j = k % 2
        b = dcm(q_true) @ refs[j] + sig[j] * rng.standard_normal(3)
        lib.fsw_mekf_update_vector(ctypes.byref(f), arr(refs[j]), arr(b / np.linalg.norm(b)),
                                   arr(sig[j] ** 2 * np.eye(3)), None, None, 0.0)
    qe = np.array(f.q)
    err = 2.0 * math.acos(min(1.0, abs(qe @ q_true)))
    sigma = math.sqrt(4.0 * (f.A[0] + f.A[4] + f.A[8]))
    print(f"two vectors in turn: error {math.degrees(err):.3f} deg, filter 1-sigma {math.degrees(sigma):.3f} deg")
    assert math.degrees(err) < 0.5 and err < 3.0 * sigma


def test_frozen_currents_no_single_sun_makes_are_a_bias(lib):
    """In the shadow the cells' relative noise vanishes, so a bias jump there reads frozen: 0.1 on
    all six faces, which no single sun lights (two opposite faces), is a bias jump (3), not stuck."""
    base = nominal(np.random.default_rng(11))
    biased_dark = lambda k: (*base(k)[:2], np.full(6, 0.1))       # noqa: E731
    health, declared = run(lib, 100, biased_dark, lit=False)
    assert health == [0, 0, 3] and declared[CSS] == N_FROZEN


@pytest.mark.parametrize("i", [MAG, CSS])
def test_the_gate_leaving_out_one_vector_blames_its_sensor(lib, i):
    """The MEKF's gate leaving out one vector while it takes the other, with the gyro healthy,
    declares that vector's sensor a bias jump once the count reaches the bias tests' n_win x
    persistence cycles (from cycle 50: declared at 50 + 199); one cycle short, nothing."""
    n_vote = N_WIN * PERSIST
    for stop, code in ((50 + n_vote - 1, 3), (50 + n_vote - 2, 0)):
        votes = lambda k: tuple(max(0, min(k, stop) - 49) if j == i else 0 for j in range(3))   # noqa: E731
        health, declared = run(lib, 300, nominal(np.random.default_rng(12)), blame=votes)
        assert health == [code if j == i else 0 for j in range(3)]
        assert declared[i] == (50 + n_vote - 1 if code else None)


def test_the_gate_leaving_out_both_vectors_blames_the_gyro(lib):
    """Both vectors left out for n_drift cycles in the drift test's conditions (its residuals
    given) declare the gyro at once; without the residuals (no converged filter in NOMINAL),
    nothing."""
    votes = lambda k: (max(0, k - 49), 0, 0)                             # noqa: E731
    small = lambda k: (math.radians(0.5), math.radians(0.5))             # noqa: E731
    health, declared = run(lib, 100, nominal(np.random.default_rng(13)), residuals=small, blame=votes)
    assert health == [3, 0, 0] and declared[GYRO] == 50 + N_DRIFT - 1
    assert run(lib, 100, nominal(np.random.default_rng(13)), blame=votes)[0] == [0, 0, 0]
