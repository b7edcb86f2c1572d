"""Environment and disturbance outputs of the plant's C core (grid.c, dynamics.c): geomagnetic
field at the output position (and ppigrf), interpolation error of the environment grid against
the exact models (fmus/common's C, evaluated at the output instant), sun vector, eclipse
fraction at beta = 0, and the disturbance torques against their formulas."""
from __future__ import annotations

import datetime as dt
import math

import numpy as np
import ppigrf
import pytest

from support.common import C
from support.plant import ENV_EPOCH as EPOCH
from support.plant import MU, QUIET, RE, dcm, interpolation_errors
from support.plant import env_jd as _jd
from support.plant import run_at_env_epoch as run

JD0 = C.jd_from_iso(EPOCH)
J_CONASAT = np.diag([0.0547, 0.0519, 0.0574])


@pytest.mark.parametrize("kind, degree", [(0, 13), (0, 6), (1, 13)])
def test_field_in_body_axes_is_the_model_field_at_the_output_position(kind, degree):
    rec = run({"field_model": kind, "igrf_degree": degree}, 600, 1.0, names=("q_BI", "r_I", "B_B"), every=20)
    field = C.GeoField(kind, degree)
    worst = 0.0
    for t, q, r, B_B in zip(rec["t"], rec["q_BI"], rec["r_I"], rec["B_B"]):
        B_I = np.array(C.field_I(field, tuple(r), float(_jd(t))))
        worst = max(worst, np.linalg.norm(dcm(q).T @ B_B - B_I) / np.linalg.norm(B_I))
    assert worst < 1e-13
    if (kind, degree) != (0, 13):
        return
    # |B| against ppigrf (IGRF-14) at the Earth-fixed position of the output
    for t, r, B_B in list(zip(rec["t"], rec["r_I"], rec["B_B"]))[::5]:
        jd = float(_jd(t))
        x, y, z = np.array(C.eci_to_ecef(jd)) @ r
        rn = math.sqrt(x * x + y * y + z * z)
        when = dt.datetime(2026, 3, 20) + dt.timedelta(seconds=float(t))
        Br, Bt, Bp = ppigrf.igrf_gc(rn / 1e3, math.degrees(math.acos(z / rn)), math.degrees(math.atan2(y, x)), when)
        ref = math.sqrt(float(np.squeeze(Br)) ** 2 + float(np.squeeze(Bt)) ** 2 + float(np.squeeze(Bp)) ** 2) * 1e-9
        assert abs(np.linalg.norm(B_B) - ref) < 1e-9, (t, np.linalg.norm(B_B), ref)   # 1 nT


def test_environment_interpolation_error_against_exact_evaluation():
    """Orbit, field and sun are computed on the env_period grid and interpolated in between
    (grid.c). At env_period = 1 s on the 630 km orbit, against the exact models at
    every sub-step (0.05 s outputs over 200 s) and at the interval midpoints, where the linear
    interpolant of B_I is worst (0.5 s outputs over one orbit): B_I < 0.03 nT; sun direction
    < 1e-11 rad (JD round-off: 4e-5 s); illumination < 1e-8; r within 2e-5 m of DOP853.
    At env_period = 10 s the B_I error grows as T^2 (x 100) and the RK4 orbit error as T^4."""
    sub = interpolation_errors({}, 4000, 0.05)
    # the grid does not depend on integrator_step (only B_I = C^T B_B is used): 0.5 s sub-steps
    mid = interpolation_errors({"integrator_step": 0.5}, 11677, 0.5)
    coarse = interpolation_errors({"env_period": 10.0, "integrator_step": 0.5}, 1168, 5.0)
    for label, (d_B, d_sun, d_ill, d_r) in (("1 s, every sub-step", sub), ("1 s, midpoints", mid),
                                           ("10 s, midpoints", coarse)):
        print(f"env_period {label}: B_I {d_B * 1e9:.4f} nT, sun {d_sun:.1e} rad, illumination {d_ill:.1e}, "
              f"r vs DOP853 {d_r:.1e} m")
    for d_B, d_sun, d_ill, d_r in (sub, mid):
        assert d_B < 0.03e-9 and d_sun < 1e-11 and d_ill < 1e-8 and d_r < 2e-5
    assert 80 < coarse[0] / mid[0] < 120 and coarse[0] < 2.5e-9
    assert coarse[3] > 100 * mid[3]


def test_sun_vector_and_eclipse_fraction_at_beta_zero():
    """630 km circular orbit whose plane contains the sun (beta = 0): the Earth's shadow covers
    2 asin(R/r) of the orbit, 36.4 % (seed 001 reports eclipses of about 2130 s per 5840 s)."""
    s = np.array(C.sun_direction_I(JD0))
    i = math.radians(25.0)
    raan = math.atan2(s[1], s[0]) + math.asin(-math.cos(i) * s[2] / (math.hypot(s[0], s[1]) * math.sin(i)))
    a = RE + 630e3
    T = 2 * math.pi * math.sqrt(a**3 / MU)
    n = int(T // 2.0)
    rec = run({**QUIET, "orbit_a": a, "orbit_i_deg": 25.0, "orbit_raan_deg": math.degrees(raan),
               "integrator_step": 2.0, "env_period": 2.0}, n, 2.0,
              names=("q_BI", "r_I", "v_I", "sun_B", "illumination"))
    normal = np.cross(rec["r_I"][0], rec["v_I"][0])
    beta = math.degrees(math.asin(normal @ s / np.linalg.norm(normal)))
    dark = np.mean(rec["illumination"][:-1] < 0.5)
    expected = math.asin(RE / a) / math.pi
    print(f"eclipse at beta = {beta:.1e} deg: {dark:.4f} of the orbit in shadow ({dark * T:.0f} s), "
          f"cylindrical-shadow value {expected:.4f}")
    assert abs(beta) < 1e-6
    assert abs(dark - expected) < 2e-3
    ill = rec["illumination"]
    assert np.all((ill >= 0) & (ill <= 1)) and np.any((ill > 0) & (ill < 1))   # penumbra seen
    for t, q, r, s_B in list(zip(rec["t"], rec["q_BI"], rec["r_I"], rec["sun_B"]))[::100]:
        d = np.array(C.sun_position_I(float(_jd(t)))) - r
        assert np.allclose(dcm(q).T @ s_B, d / np.linalg.norm(d), rtol=0, atol=1e-14)


def test_gravity_gradient_torque_formula():
    """tau_gg = 3 mu / |r|^3 (r_hat_B x J_B r_hat_B), total inertia J_B (wheel rotors included)."""
    rec = run({"residual_dipole_on": False}, 100, 1.0, names=("q_BI", "r_I", "tau_dist_B"))
    for q, r, tau in zip(rec["q_BI"], rec["r_I"], rec["tau_dist_B"]):
        u = dcm(q) @ r / np.linalg.norm(r)
        ref = 3 * MU / np.linalg.norm(r) ** 3 * np.cross(u, J_CONASAT @ u)
        assert np.allclose(tau, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    assert np.abs(rec["tau_dist_B"]).max() > 1e-9   # a real torque, not zero


def test_residual_dipole_torque_formula():
    rec = run({"gravity_gradient_on": False}, 100, 1.0, names=("B_B", "tau_dist_B"))
    ref = np.cross([0.01, -0.01, 0.005], rec["B_B"])
    assert np.allclose(rec["tau_dist_B"], ref, rtol=1e-14, atol=1e-14 * np.abs(ref).max())
    assert np.abs(ref).max() > 1e-7


def _geodetic_height(r_ecef):
    """Exact height above the WGS-84 ellipsoid by fixed-point iteration on the latitude."""
    f = 1 / 298.257223563
    e2 = f * (2 - f)
    p = math.hypot(r_ecef[0], r_ecef[1])
    lat = math.atan2(r_ecef[2], p * (1 - e2))
    for _ in range(20):
        N = RE / math.sqrt(1 - e2 * math.sin(lat) ** 2)
        h = p / math.cos(lat) - N
        lat = math.atan2(r_ecef[2], p * (1 - e2 * N / (N + h)))
    return h


@pytest.mark.parametrize("corotating", [True, False])
def test_aerodynamic_torque_formula(corotating):
    """tau_aero = c_p x F, F = -1/2 rho Cd A |v_rel| v_rel, v_rel = v - w_E x r (body axes);
    rho from the exponential atmosphere at the geodetic height (the plant's first-order
    height differs by < 100 m: 0.2 % in rho at 630 km)."""
    w_E = 7.292115e-5
    rec = run({"residual_dipole_on": False, "gravity_gradient_on": False, "aero_on": True,
               "aero_corotating": corotating}, 60, 1.0,
              names=("q_BI", "r_I", "v_I", "tau_dist_B"), every=10)
    for t, q, r, v, tau in zip(rec["t"], rec["q_BI"], rec["r_I"], rec["v_I"], rec["tau_dist_B"]):
        rho = C.density(_geodetic_height(np.array(C.eci_to_ecef(float(_jd(t)))) @ r))
        v_rel = dcm(q) @ (v - np.cross([0, 0, w_E if corotating else 0.0], r))
        F = -0.5 * rho * 2.2 * 0.06 * np.linalg.norm(v_rel) * v_rel
        ref = np.cross([0.01, 0.0, 0.0], F)
        assert np.allclose(tau, ref, rtol=0, atol=3e-3 * np.linalg.norm(ref))
        assert np.linalg.norm(ref) > 1e-10
