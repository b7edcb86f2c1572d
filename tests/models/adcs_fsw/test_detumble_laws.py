"""The ACQUISITION detumbling laws acq_law 1-3 (fmus/adcs_fsw/control.c), tested directly.

References: hand calculations; the box optimum checked against every vertex and random points
of the box; an ideal rigid body (RK4 on Euler's equation and the quaternion kinematics, written
here, the dipole held over each 0.1 s cycle) whose kinetic energy and inertial momentum judge
the Lyapunov property of the gyro laws.
"""
from __future__ import annotations

import itertools
import math
from ctypes import POINTER, c_double, c_int

import numpy as np
import pytest

from support import clib

D = POINTER(c_double)
M_MAX = (0.07, 0.07, 0.07)
J_DIAG = (0.0547, 0.0519, 0.0574)
J9 = (J_DIAG[0], 0, 0, 0, J_DIAG[1], 0, 0, 0, J_DIAG[2])


def _f(name, *argtypes):
    return clib.fn(clib.model("AdcsFsw"), name, None, *argtypes)


def _arr(x):
    x = np.asarray(x, float).ravel()
    return (c_double * len(x))(*x)


def bdot_bang(bdot, bias=(0.0, 0.0, 0.0)):
    m = (c_double * 3)()
    _f("fsw_bdot_bang_dipole", D, D, D, D)(_arr(bdot), _arr(M_MAX), _arr(bias), m)
    return np.array(m)


def bdot_filter(state, fresh, B, B_prev, dt, tau):
    f = _arr(state)
    _f("fsw_bdot_filter", D, c_int, D, D, c_double, c_double)(f, int(fresh), _arr(B), _arr(B_prev), dt, tau)
    return np.array(f)


def rate_cross(w, B, gain, per_axis=True, bias=(0.0, 0.0, 0.0)):
    m = (c_double * 3)()
    _f("fsw_rate_cross_dipole", D, D, c_double, D, c_int, D, D)(_arr(w), _arr(B), gain, _arr(M_MAX),
                                                                int(per_axis), _arr(bias), m)
    return np.array(m)


def momentum_bang(w, B, J=J9, bias=(0.0, 0.0, 0.0)):
    m = (c_double * 3)()
    _f("fsw_momentum_bang_dipole", D, D, D, D, D, D)(_arr(J), _arr(w), _arr(B), _arr(M_MAX), _arr(bias), m)
    return np.array(m)


def bdot_eq32(B, B_prev, dt, gain, per_axis=True):
    m = (c_double * 3)()
    _f("fsw_bdot_dipole", D, D, c_double, c_double, D, c_int, D, D)(_arr(B), _arr(B_prev), dt, gain, _arr(M_MAX),
                                                                    int(per_axis), _arr((0.0, 0.0, 0.0)), m)
    return np.array(m)


# ---------------------------------------------------------------- hand calculations
def test_bang_bang_bdot_by_hand():
    bdot = (1e-5, 0.0, -1e-5)
    np.testing.assert_array_equal(bdot_bang(bdot), [-0.07, 0.0, 0.07])
    # with a compensation dipole b: m_i = b_i -+ (m_max - |b_i|), the compensation kept whole
    np.testing.assert_allclose(bdot_bang(bdot, (0.01, -0.02, 0.01)), [-0.05, -0.02, 0.07], rtol=0, atol=1e-15)
    np.testing.assert_allclose(bdot_bang((-1e-5, 1e-5, 0.0), (0.01, -0.02, 0.01)), [0.07, -0.07, 0.01],
                               rtol=0, atol=1e-15)


def test_bdot_filter_is_the_first_order_recursion():
    """fresh: the raw difference quotient; then f += dt/(tau + dt) (dB/dt - f); tau = 0: raw."""
    B_prev, B, dt = np.array([20e-6, -10e-6, 30e-6]), np.array([20.3e-6, -10.1e-6, 29.9e-6]), 0.1
    raw = (B - B_prev) / dt
    np.testing.assert_allclose(bdot_filter((5.0, 5.0, 5.0), True, B, B_prev, dt, 0.3), raw, rtol=1e-12)
    f0 = np.array([1e-6, 2e-6, -3e-6])
    np.testing.assert_allclose(bdot_filter(f0, False, B, B_prev, dt, 0.3), f0 + 0.25 * (raw - f0), rtol=1e-12)
    np.testing.assert_allclose(bdot_filter(f0, False, B, B_prev, dt, 0.0), raw, rtol=1e-12)
    # a constant field rate is passed unchanged (unit DC gain), white noise is cut: the
    # variance ratio of the recursion is a / (2 - a) = 1/7 at a = 0.25
    rng = np.random.default_rng(3)
    f, out = np.zeros(3), []
    for k in range(20000):
        n = rng.normal(size=3) * 1e-7
        f = bdot_filter(f, k == 0, B + n, B_prev, dt, 0.3)
        out.append(f)
    out = np.array(out[100:])
    np.testing.assert_allclose(out.mean(0), raw, atol=3e-8)
    assert np.var(out, 0) / (1e-7 / dt) ** 2 == pytest.approx(np.full(3, 1 / 7), rel=0.06)


def test_rate_cross_is_eq32_with_the_rigid_body_field_rate():
    """m = k (w x B)/|B|: by hand, and equal to eq. 32's -k dB/(dt |B|) when dB = dt (B x w)
    (an inertially fixed field seen from a body turning at w)."""
    w, B = np.array([0.01, -0.02, 0.005]), np.array([20e-6, -10e-6, 30e-6])
    k = 1e-3                                                       # unclipped
    expect = k * np.cross(w, B) / np.linalg.norm(B)
    np.testing.assert_allclose(rate_cross(w, B, k), expect, rtol=1e-14)
    big = rate_cross(w, B, 5.0, per_axis=False)                    # scaled: direction kept
    np.testing.assert_allclose(big, expect * 0.07 / np.abs(expect).max(), rtol=1e-14)
    np.testing.assert_allclose(rate_cross(w, B, 5.0), np.clip(expect * 5e3, -0.07, 0.07), rtol=1e-14)
    dt = 0.1
    np.testing.assert_allclose(rate_cross(w, B, 1e-3), bdot_eq32(B, B - dt * np.cross(B, w), dt, 1e-3), rtol=1e-9)
    # torque m x B = -k |B| w_perp: removes energy
    tau = np.cross(rate_cross(w, B, 1e-3), B)
    w_perp = w - (w @ B) * B / (B @ B)
    np.testing.assert_allclose(tau, -1e-3 * np.linalg.norm(B) * w_perp, rtol=1e-12)
    assert np.all(rate_cross(w, (0.0, 0.0, 0.0), k) == 0.0)


def test_momentum_bang_is_the_box_optimum():
    """m_i = -m_max sign((B x J w)_i) minimises d|H|/dt = m.(B x H)/|H| over the box: no vertex
    and no random point of the box does better, and the minimum is -m_max ||B x H||_1 / |H|."""
    rng = np.random.default_rng(1)
    J = np.diag(J_DIAG)
    vertices = np.array(list(itertools.product((-0.07, 0.07), repeat=3)))
    for _ in range(200):
        w, B = rng.normal(size=3) * 0.3, rng.normal(size=3) * 3e-5
        H = J @ w
        c = np.cross(B, H) / np.linalg.norm(H)
        m = momentum_bang(w, B)
        np.testing.assert_array_equal(m, -0.07 * np.sign(c))
        rate = m @ c
        assert rate == pytest.approx(-0.07 * np.abs(c).sum(), rel=1e-14)
        assert rate <= (vertices @ c).min() * (1 - 1e-14)
        assert rate <= (rng.uniform(-0.07, 0.07, size=(500, 3)) @ c).min()
        assert rate <= 0.0


# ---------------------------------------------------------------- ideal rigid body
def _rotate(q, v):
    """C(q) v, scalar-last q (Carrara et al., eq. 3)."""
    e, n = np.asarray(q[:3]), q[3]
    v = np.asarray(v)
    return (n * n - e @ e) * v + 2.0 * (e @ v) * e - 2.0 * n * np.cross(e, v)


def _step(q, w, m, B_I, dt, n_sub=4):
    """RK4 of J w' = m x B_B - w x J w, q' = 1/2 Omega(w) q, the dipole held."""
    J = np.array(J_DIAG)

    def f(q, w):
        tau = np.cross(m, _rotate(q, B_I))
        wd = (tau - np.cross(w, J * w)) / J
        e, n = q[:3], q[3]
        qd = np.concatenate([0.5 * (n * w - np.cross(w, e)), [-0.5 * (w @ e)]])
        return qd, wd

    h = dt / n_sub
    for _ in range(n_sub):
        k1 = f(q, w)
        k2 = f(q + 0.5 * h * k1[0], w + 0.5 * h * k1[1])
        k3 = f(q + 0.5 * h * k2[0], w + 0.5 * h * k2[1])
        k4 = f(q + h * k3[0], w + h * k3[1])
        q = q + h / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        w = w + h / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        q = q / np.linalg.norm(q)
    return q, w


@pytest.mark.parametrize("law", ["rate_cross", "momentum_bang"])
def test_gyro_laws_are_lyapunov_on_a_rigid_body(law):
    """From 5 rpm in a constant inertial field (30 uT), 0.1 s cycles, 400 s: the kinetic
    energy (rate_cross: dE/dt = -k |B| |w_perp|^2) or the inertial momentum norm (momentum_bang:
    d|H|/dt = -m_max ||B x H^||_1) never rises over a cycle beyond the hold's effect, and the
    momentum along B, which no coil can touch, is kept."""
    J = np.array(J_DIAG)
    B_I = np.array([20e-6, -10e-6, 20e-6])
    b = B_I / np.linalg.norm(B_I)
    q = np.array([0.1, -0.2, 0.3, 0.9])
    q = q / np.linalg.norm(q)
    w = 5.0 * 2 * math.pi / 60 * np.array([1.0, -1.0, 1.0]) / math.sqrt(3)

    def H_I(q, w):
        return _rotate(np.concatenate([-q[:3], q[3:]]), J * w)

    def lyap(q, w):
        return 0.5 * np.sum(J * w * w) if law == "rate_cross" else np.linalg.norm(H_I(q, w))

    H0 = H_I(q, w)
    h_par0 = H0 @ b
    h_perp0 = np.linalg.norm(H0 - h_par0 * b)
    v0 = v = lyap(q, w)
    worst = 0.0
    for _ in range(4000):
        B_B = _rotate(q, B_I)
        m = rate_cross(w, B_B, 5.0) if law == "rate_cross" else momentum_bang(w, B_B)
        q, w = _step(q, w, m, B_I, 0.1, 2)
        v_new = lyap(q, w)
        worst = max(worst, (v_new - v) / v0)
        v = v_new
    # the dipole is held over each cycle while the body turns 3 deg: no rise measured
    assert worst < 1e-9
    assert H_I(q, w) @ b == pytest.approx(h_par0, rel=1e-6)
    H = H_I(q, w)
    assert np.linalg.norm(H - (H @ b) * b) < 0.8 * h_perp0        # measured 0.71 and 0.70


# ---------------------------------------------------------------- in the flight software's cycle
def _core(params):
    from fmus.core import Core
    c = Core.load("AdcsFsw")
    c.setup(0.0)
    c.enter_init()
    c.set({"mode_initial": 1, **params})
    c.exit_init()
    return c


@pytest.mark.parametrize("law", [1, 2, 3])
def test_acquisition_runs_the_chosen_law_in_eclipse_and_sunlight(law):
    """ACQUISITION before the MEKF runs (rates far above 1 rpm): the dipole of acq_law, with the
    sun seen or not; acq_law 1's filter starts from the raw difference."""
    w = (0.3, -0.2, 0.25)
    B0, B1 = np.array([20e-6, -10e-6, 30e-6]), np.array([20.2e-6, -10.3e-6, 29.9e-6])
    for css in ((0.0,) * 6, (0.6, 0.0, 0.0, 0.3, 0.5, 0.0)):
        c = _core({"acq_law": law})
        inputs = {f"gyro_w_B[{i + 1}]": w[i] for i in range(3)} | {f"css_I[{i + 1}]": css[i] for i in range(6)}
        c.set({**inputs, **{f"mag_B_B[{i + 1}]": B0[i] for i in range(3)}})
        c.step(0.0, 0.1)
        c.set({f"mag_B_B[{i + 1}]": B1[i] for i in range(3)})
        c.step(0.1, 0.1)
        m = np.array(c.get("m_cmd_B"))
        if law == 1:
            expect = bdot_bang((B1 - B0) / 0.1)
        elif law == 2:
            expect = rate_cross(w, B1, 5.0)
        else:
            expect = momentum_bang(w, B1)
        np.testing.assert_array_equal(m, expect)
        assert np.any(m != 0.0)


def test_acq_law_outside_its_set_is_a_parameter_error():
    from fmus.core import CoreError
    for bad in ({"acq_law": 4}, {"acq_bdot_tau": -1.0}):
        with pytest.raises(CoreError, match=f"parameter {next(iter(bad))} = "):
            _core(bad)
