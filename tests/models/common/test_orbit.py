"""Elements <-> state, two-body + J2 gravity and its RK4 step (fmus/common/orbit.c): textbook
example, round trips, singular geometries, and scipy DOP853 integrations (periods, energy, J2
nodal regression, the RK4 step's order)."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from support.common import C as orbit

DEG = math.pi / 180.0
SEED000 = dict(a=7153.14e3, e=0.0594, i=71.0 * DEG)            # Goliat
SEED001 = dict(a=orbit.R_EARTH + 630e3, e=0.0, i=25.0 * DEG)   # CONASAT


def _angle_diff(a, b):
    return (a - b + math.pi) % (2 * math.pi) - math.pi


def test_vallado_example_2_5_rv2coe():
    # Vallado 4th ed. Example 2-5 (mu = 398600.4418 km3/s2)
    r = (6524.834e3, 6862.875e3, 6448.296e3)
    v = (4.901327e3, 5.533756e3, -1.976341e3)
    a, e, i, raan, argp, nu = orbit.rv_to_elements(r, v)
    assert a == pytest.approx(36127.343e3, rel=2e-7)
    assert e == pytest.approx(0.832853, abs=2e-6)
    assert i / DEG == pytest.approx(87.870, abs=1e-3)
    assert raan / DEG == pytest.approx(227.89, abs=1e-2)
    assert argp / DEG == pytest.approx(53.38, abs=1e-2)
    assert nu / DEG == pytest.approx(92.335, abs=1e-3)


def test_elements_round_trip_generic():
    rng = np.random.default_rng(1)
    for _ in range(200):
        el = (rng.uniform(6.6e6, 4.2e7), rng.uniform(1e-4, 0.9), rng.uniform(1e-3, math.pi - 1e-3),
              rng.uniform(0, 2 * math.pi), rng.uniform(0, 2 * math.pi), rng.uniform(0, 2 * math.pi))
        back = orbit.rv_to_elements(*orbit.elements_to_rv(*el))
        assert back[0] == pytest.approx(el[0], rel=1e-10)
        assert back[1] == pytest.approx(el[1], abs=1e-10)
        for k in (2, 3, 4, 5):
            assert abs(_angle_diff(back[k], el[k])) < 1e-8


@pytest.mark.parametrize("e,i", [(0.0, 25 * DEG), (0.1, 0.0), (0.0, 0.0), (0.0, math.pi), (0.2, math.pi),
                                 (1e-13, 1e-13), (0.0, 90 * DEG)])
def test_singular_geometries_give_finite_elements_and_exact_state_round_trip(e, i):
    r, v = orbit.elements_to_rv(7.0e6, e, i, 0.7, 1.1, 2.3)
    el = orbit.rv_to_elements(r, v)
    assert all(math.isfinite(x) for x in el)
    r2, v2 = orbit.elements_to_rv(*el)
    np.testing.assert_allclose(r2, r, rtol=0, atol=1e-6)
    np.testing.assert_allclose(v2, v, rtol=0, atol=1e-9)
    a, e2, i2, raan, argp, nu = el
    if e < 1e-11:
        assert argp == 0.0
    if math.sin(i) < 1e-11:
        assert raan == 0.0
    # the conventions put the whole in-plane angle into what is left defined
    if e < 1e-11 and math.sin(i) < 1e-11:
        true_longitude = (0.7 + 1.1 + 2.3) if i < 1 else (0.7 - 1.1 - 2.3)
        assert abs(_angle_diff(nu, true_longitude if i < 1 else -true_longitude)) < 1e-9


def _rhs(j2_on):
    def f(t, y):
        a = orbit.gravity_accel((y[0], y[1], y[2]), j2_on)
        return [y[3], y[4], y[5], a[0], a[1], a[2]]
    return f


def _integrate(el, t_end, j2_on, **kw):
    r, v = orbit.elements_to_rv(el["a"], el["e"], el["i"], 0.3, 0.4, 0.0)
    return solve_ivp(_rhs(j2_on), (0.0, t_end), [*r, *v], method="DOP853", rtol=1e-12, atol=1e-6, **kw)


def _return_time(el):
    """Time of the first return to the initial argument of latitude, two-body."""
    r0, v0 = orbit.elements_to_rv(el["a"], el["e"], el["i"], 0.3, 0.4, 0.0)
    q0 = np.cross(np.cross(r0, v0), r0)            # in-plane, 90 deg ahead of r0

    def crossing(t, y):
        return np.dot(y[:3], q0)
    crossing.direction = 1.0
    sol = _integrate(el, 1.6 * orbit.period(el["a"]), False, events=crossing)
    # q0 . r starts at 0 going up (scipy may report that as an event at t ~ 0), goes + -> -
    # at half a turn and - -> + at the return
    return [t for t in sol.t_events[0] if t > 1.0][0]


def test_two_body_periods_seed_000_and_001():
    t000 = _return_time(SEED000)
    assert t000 == pytest.approx(orbit.period(SEED000["a"]), abs=1e-3)
    assert t000 == pytest.approx(6020.8, abs=0.1)                  # seed 000's printed period
    t001 = _return_time(SEED001)
    assert t001 == pytest.approx(orbit.period(SEED001["a"]), abs=1e-3)
    assert t001 == pytest.approx(5838.68, abs=0.1)   # 630 km above the WGS-84 equatorial radius


def _energy(y, j2_on):
    r = np.linalg.norm(y[:3], axis=0)
    v2 = np.sum(y[3:] ** 2, axis=0)
    u = -orbit.MU_EARTH / r
    if j2_on:   # U = -mu/r [1 - J2 (R/r)^2 P2(z/r)]
        u = u * (1.0 - orbit.J2 * (orbit.R_EARTH / r) ** 2 * 0.5 * (3.0 * (y[2] / r) ** 2 - 1.0))
    return 0.5 * v2 + u


@pytest.mark.parametrize("j2_on", [False, True])
def test_energy_and_polar_angular_momentum_conserved(j2_on):
    sol = _integrate(SEED000, 86400.0, j2_on, t_eval=np.linspace(0, 86400.0, 200))
    e = _energy(sol.y, j2_on)
    assert np.max(np.abs(e / e[0] - 1.0)) < 1e-10
    hz = sol.y[0] * sol.y[4] - sol.y[1] * sol.y[3]   # J2 is axisymmetric about z
    assert np.max(np.abs(hz / hz[0] - 1.0)) < 1e-10


def test_j2_acceleration_is_the_gradient_of_the_j2_potential():
    def potential(p):
        r = np.linalg.norm(p)
        return -orbit.MU_EARTH / r * (1.0 - orbit.J2 * (orbit.R_EARTH / r) ** 2 * 0.5 * (3.0 * (p[2] / r) ** 2 - 1.0))
    rng = np.random.default_rng(3)
    for _ in range(10):
        p = rng.normal(size=3)
        p = p / np.linalg.norm(p) * rng.uniform(6.6e6, 8e6)
        h = 10.0
        grad = np.array([(potential(p + h * e) - potential(p - h * e)) / (2 * h) for e in np.eye(3)])
        np.testing.assert_allclose(orbit.gravity_accel(tuple(p), True), -grad, rtol=0, atol=1e-9)
        # and the J2 part alone (~1e-2 m/s2) to 1e-5 of itself
        a_j2 = np.array(orbit.gravity_accel(tuple(p), True)) - np.array(orbit.gravity_accel(tuple(p), False))
        grad_j2 = grad - orbit.MU_EARTH * p / np.linalg.norm(p) ** 3
        np.testing.assert_allclose(a_j2, -grad_j2, rtol=1e-5)


@pytest.mark.parametrize("el", [SEED000, SEED001], ids=["seed000", "seed001"])
def test_j2_nodal_regression_rate(el):
    days = 3.0
    t = np.linspace(0.0, days * 86400.0, 2000)
    sol = _integrate(el, t[-1], True, t_eval=t)
    raan = np.unwrap([orbit.rv_to_elements(sol.y[:3, k], sol.y[3:, k])[3] for k in range(t.size)])
    rate = np.polyfit(t, raan, 1)[0]
    # osculating a and e differ from the mean ones by O(J2), which is the error of this check
    assert rate == pytest.approx(orbit.raan_rate_j2(el["a"], el["e"], el["i"]), rel=0.01)


def test_period_and_rate_formulas():
    assert orbit.period(7153.14e3) == pytest.approx(2 * math.pi * math.sqrt(7153.14e3 ** 3 / 3.986004418e14))
    # sun-synchronous check: 98.0 deg at 700 km regresses ~ +0.9856 deg/day
    rate = orbit.raan_rate_j2(orbit.R_EARTH + 700e3, 0.0, 98.19 * DEG)
    assert rate * 86400 / DEG == pytest.approx(0.9856, abs=0.01)


def test_rk4_step_is_fourth_order_against_dop853():
    """orbit_rk4_step (the plant's environment grid, the onboard propagator) over one Goliat
    orbit with J2: against DOP853 (rtol 1e-12) the position error at 10 s steps is metres at
    most and falls by 2^4 when the step is halved."""
    el = SEED000
    r0, v0 = orbit.elements_to_rv(el["a"], el["e"], el["i"], 0.3, 0.4, 0.0)
    t_end = 6000.0
    ref = solve_ivp(_rhs(True), (0.0, t_end), [*r0, *v0], method="DOP853", rtol=1e-12, atol=1e-6).y[:3, -1]
    err = {}
    for dt in (20.0, 10.0):
        r, v = r0, v0
        for _ in range(int(t_end / dt)):
            r, v = orbit.rk4_step(r, v, dt, True)
        err[dt] = np.linalg.norm(np.array(r) - ref)
    assert err[10.0] < 1.0
    assert 13 < err[20.0] / err[10.0] < 19
