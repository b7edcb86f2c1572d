"""The plant's C core as a component (fmus.core.Core): initial state and evaluation outputs,
every parameter check with its whole message, bad inputs, instance isolation, the FMU state,
the reference result and the README's variable table."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.util import read_csv

from fmus.core import CoreError
from fmus.plant.reference import make_reference
from support.common import C
from support.plant import QUIET, Plant, angle_between, dcm, record, run

MU = 3.986004418e14
RE = 6378137.0


# ---------------------------------------------------------------- initial state, frames
def test_initial_attitude_relative_to_each_frame():
    angles = (60.0, 30.0, 40.0)
    for frame, seq, out in ((0, 123, "euler123_BO"), (2, 121, "euler121_BL")):
        p = Plant({"att0_frame": frame, "att0_euler_seq": seq, "att0_euler_deg": angles})
        assert np.allclose(np.degrees(p.get(out)), angles, rtol=0, atol=1e-12)
    q0 = (0.1, -0.2, 0.3, 0.9)
    p = Plant({"att0_frame": 1, "att0_euler_seq": 0, "q0": q0})
    assert np.allclose(p.get("q_BI"), np.array(q0) / np.linalg.norm(q0), rtol=0, atol=1e-15)
    assert np.allclose(p.get("w_BI_B"), np.array([0.6, 0.3, 0.9]) * math.pi / 30, rtol=1e-15)


def test_evaluation_outputs_for_an_orbit_frame_follower():
    """Body aligned with the orbit frame and spinning at the orbital rate about the orbit normal
    (circular two-body orbit, no torques): it stays aligned, so q_BO = identity, w_BO_B = 0,
    -x_B points to nadir; q_BL and euler121_BL agree with an LVLH frame built in the test."""
    a = RE + 630e3
    n = math.sqrt(MU / a**3)
    rec = run({**QUIET, "j2_on": False, "orbit_a": a, "att0_euler_deg": (0.0, 0.0, 0.0),
               "w0_BI_B_rpm": (0.0, 0.0, n * 30 / math.pi)}, 60, 10.0)
    assert np.abs(rec["euler123_BO"]).max() < 1e-9
    assert np.abs(rec["w_BO_B"]).max() < 1e-14
    assert np.abs(rec["nadir_angle"]).max() < 1e-9
    Rx = lambda t: np.array([[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]])
    Ry = lambda t: np.array([[math.cos(t), 0, math.sin(t)], [0, 1, 0], [-math.sin(t), 0, math.cos(t)]])
    for q, r, v, q_BL, e121 in zip(rec["q_BI"], rec["r_I"], rec["v_I"], rec["q_BL"], rec["euler121_BL"]):
        z_L = -r / np.linalg.norm(r)
        y_L = -np.cross(r, v) / np.linalg.norm(np.cross(r, v))
        C_LI = np.array([np.cross(y_L, z_L), y_L, z_L])
        C_BL = dcm(q) @ C_LI.T
        assert angle_between(dcm(q_BL), C_BL) < 1e-12
        a_, b_, g_ = e121   # seed 000 eq. 2: v_LVLH = Rx(alpha) Ry(beta) Rx(gamma) v_sat (active)
        assert np.allclose(Rx(a_) @ Ry(b_) @ Rx(g_), C_BL.T, atol=1e-9)


def test_w_BO_B_is_the_rate_relative_to_the_orbit_frame():
    """w_BO_B against a finite difference of q_BO (tumbling, J2 on): [w x] = -C_dot C^T."""
    rec = run({}, 200, 0.1, names=("q_BO", "w_BO_B"))
    h = 0.1
    for k in range(1, 199, 20):
        C_m, C_p = dcm(rec["q_BO"][k - 1]), dcm(rec["q_BO"][k + 1])
        W = -(C_p - C_m) / (2 * h) @ dcm(rec["q_BO"][k]).T
        w_fd = np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2
        assert np.allclose(w_fd, rec["w_BO_B"][k], rtol=0, atol=1e-4 * np.linalg.norm(w_fd))


# ---------------------------------------------------------------- bad parameters and inputs
def _rest(valid):
    return f"is invalid: valid range is {valid}"


# (name, values, the whole message): the reference Python model's words
BAD_PARAMETERS = [
    ("J_B", {"J_B[1,2]": 0.01}, "parameter J_B = ((0.0547, 0.01, 0), (0, 0.0519, 0), (0, 0, 0.0574)) "
     + _rest("a symmetric matrix (J_B[i,j] = J_B[j,i])")),
    ("J_B", {"J_B[1,1]": -0.0547}, "parameter J_B = ((-0.0547, 0, 0), (0, 0.0519, 0), (0, 0, 0.0574)) "
     + _rest("a positive-definite matrix (all leading minors > 0)")),
    ("J_B", {"J_B[1,2]": 0.06, "J_B[2,1]": 0.06}, None),                 # symmetric, indefinite
    ("J_B", {"J_B[1,1]": 0.2}, "parameter J_B = ((0.2, 0, 0), (0, 0.0519, 0), (0, 0, 0.0574)) "
     + _rest("a rigid body's inertia: each principal moment <= the sum of the other two")),
    ("wheel_J", {"wheel_J[2]": 0.0}, "parameter wheel_J = (1.88e-05, 0, 1.88e-05, 1.88e-05) "
     + _rest("> 0 for each of the first 3 wheels")),
    ("wheel_J", {"wheel_J[1]": 0.06}, "parameter wheel_J = (0.06, 1.88e-05, 1.88e-05, 1.88e-05) "
     + _rest("small enough that J_B - sum Jw a a^T (the body without the rotors' spin inertia) stays "
             "positive definite")),
    ("n_wheels", {"n_wheels": 5}, "parameter n_wheels = 5 " + _rest("0 to 4")),
    ("n_wheels", {"n_wheels": -1}, None),
    ("wheel_axis_B", {"wheel_axis_B[3,1]": 0.0, "wheel_axis_B[3,2]": 0.0, "wheel_axis_B[3,3]": 0.0},
     "parameter wheel_axis_B = ((1, 0, 0), (0, 1, 0), (0, 0, 0), (0.577350269, 0.577350269, 0.577350269)) "
     + _rest("a non-zero axis in each of the first 3 rows")),
    ("orbit_e", {"orbit_e": 1.0}, "parameter orbit_e = 1 " + _rest("0 <= e < 1")),
    ("orbit_e", {"orbit_e": -0.1}, None),
    ("orbit_a", {"orbit_a": 6000e3}, "parameter orbit_a = 6000000 "
     + _rest("a (1 - e) > R_EARTH = 6378137 m (perigee above the Earth's surface; e = 0)")),
    ("orbit_a", {"orbit_a": 7000e3, "orbit_e": 0.2}, None),                # perigee 5600 km
    ("orbit_a", {"orbit_a": 1.7976931348623157e308}, None),               # r^2 overflows
    ("orbit_a", {"orbit_a": 1e9, "orbit_e": 0.6}, "parameter orbit_a = 1e+09 "
     + _rest("a (1 + e) < 1.5e+09 m (apogee inside the Earth's Hill sphere, where a two-body + J2 orbit "
             "means something; e = 0.6)")),
    ("att0_euler_seq", {"att0_euler_seq": 124}, "parameter att0_euler_seq = 124 "
     + _rest("0 (use q0) or one of 123, 132, 213, 231, 312, 321, 121, 131, 212, 232, 313, 323")),
    ("q0", {"att0_euler_seq": 0, "q0[4]": 0.0}, "parameter q0 = (0, 0, 0, 0) "
     + _rest("a non-zero quaternion (it is normalised)")),
    ("field_model", {"field_model": 2}, "parameter field_model = 2 " + _rest("0 (IGRF) or 1 (tilted dipole)")),
    ("igrf_degree", {"igrf_degree": 14}, "parameter igrf_degree = 14 " + _rest("1 to 13")),
    ("igrf_degree", {"igrf_degree": 0}, None),
    ("epoch_utc", {"epoch_utc": "yesterday"}, "parameter epoch_utc = 'yesterday' "
     + _rest("an ISO 8601 UTC time 'YYYY-MM-DDTHH:MM:SS[.fff]Z'")),
    ("epoch_utc", {"epoch_utc": "2026-13-01T00:00:00Z"}, None),
    ("epoch_utc", {"epoch_utc": "2050-01-01T00:00:00Z"}, "parameter epoch_utc = '2050-01-01T00:00:00Z' "
     + _rest("a date within the geomagnetic model's range 1900 to 2035")),
    ("integrator_step", {"integrator_step": 0.0}, "parameter integrator_step = 0 " + _rest("> 0 s")),
    ("integrator_step", {"integrator_step": -0.05}, None),
    ("env_period", {"env_period": 0.07}, "parameter env_period = 0.07 "
     + _rest("a whole multiple (1, 2, ...) of integrator_step = 0.05 s, at most 60 s (the orbit's RK4 step "
             "and the interpolation interval)")),
    ("env_period", {"env_period": 0.0}, None),
    ("env_period", {"env_period": 1e300}, None),                         # beyond a minute
    ("env_period", {"integrator_step": 1e-300}, "parameter env_period = 1 "
     + _rest("at most 2^53 times integrator_step = 1e-300 s")),
    ("att0_frame", {"att0_frame": 3}, "parameter att0_frame = 3 "
     + _rest("0 (orbit frame), 1 (inertial) or 2 (LVLH)")),
    ("wheel_h0", {"wheel_h0[1]": 0.02}, "parameter wheel_h0 = (0.02, 0, 0, 0) "
     + _rest("|h0| <= wheel_h_max for each wheel")),
    ("wheel_h_max", {"wheel_h_max[3]": 0.0}, None),
    ("wheel_torque_max", {"wheel_torque_max[1]": -1e-3}, "parameter wheel_torque_max = (-0.001, 0.000625, "
     "0.000625, 0.000625) " + _rest(">= 0 for each of the first 3 wheels")),
    ("wheel_viscous", {"wheel_viscous[1]": -1e-7}, None),
    ("wheel_coulomb", {"wheel_coulomb[3]": -1e-7}, None),
    ("mtq_dipole_max", {"mtq_dipole_max[2]": -0.07}, "parameter mtq_dipole_max = (0.07, -0.07, 0.07) "
     + _rest(">= 0 per axis")),
    ("aero_area", {"aero_area": -1.0}, "parameter aero_area = -1 " + _rest(">= 0")),
    ("aero_cd", {"aero_cd": -2.2}, None),
    ("nadir_axis_B", {"nadir_axis_B[1]": 0.0}, "parameter nadir_axis_B = (0, 0, 0) " + _rest("a non-zero vector")),
    ("orbit_i_deg", {"orbit_i_deg": 200.0}, "parameter orbit_i_deg = 200 " + _rest("0 to 180 deg")),
    ("w0_BI_B_rpm", {"w0_BI_B_rpm[1]": float("nan")}, "parameter w0_BI_B_rpm = (nan, 0.3, 0.9) "
     + _rest("finite numbers")),
]


def _init_error(values) -> str:
    with pytest.raises(CoreError) as err:
        Plant(values)
    assert err.value.status == 3  # error
    return err.value.message.split(": ", 1)[1]     # after the instance name


@pytest.mark.parametrize("name, values, message", BAD_PARAMETERS,
                         ids=[f"{n}-{i}" for i, (n, _, _) in enumerate(BAD_PARAMETERS)])
def test_bad_parameter_fails_initialisation_naming_it(name, values, message):
    got = _init_error(values)
    assert got.startswith(f"parameter {name} = ") and "is invalid: valid range is" in got, got
    if message is not None:
        assert got == message


def test_a_run_past_the_field_model_years_fails_naming_the_grid_point():
    """The environment grid's point at 2035.000 + 1 s is outside IGRF-14's years: at
    initialisation when the epoch is the last valid instant, mid-run otherwise."""
    assert _init_error({"epoch_utc": "2035-01-01T00:00:00Z"}) == (
        "geomagnetic field at the environment grid point t - t0 = 1 x env_period = 1.0 s: date 2035.000 "
        "outside the IGRF-14 range 1900 .. 2035")
    p = Plant({"epoch_utc": "2034-12-31T23:59:00Z"})
    for _ in range(60):
        p.step(1.0)
    with pytest.raises(CoreError, match="grid point t - t0 = 61 x env_period = 61.0 s: date 2035.000"):
        p.step(1.0)


def test_a_diverging_integration_names_the_step_and_the_remedy():
    p = Plant({"integrator_step": 5.0, "env_period": 5.0, "w0_BI_B_rpm": (3e150, -2e150, 2.5e150),
               "gravity_gradient_on": False})
    with pytest.raises(CoreError) as err:
        p.step(5.0)
    assert err.value.message.endswith(
        "parameter integrator_step = 5.0 s is too large for this motion: the attitude integration diverged in the "
        "step from t = 0.0 s (reduce it, the wheel friction wheel_viscous / wheel_coulomb or the initial rate "
        "w0_BI_B_rpm)")


@pytest.mark.parametrize("name, value", [("tau_w_cmd[2]", float("nan")), ("m_cmd_B[3]", float("inf")),
                                         ("tau_w_cmd[4]", -float("inf"))])
def test_non_finite_input_fails_the_step_and_the_host_survives(name, value):
    p = Plant()
    p.step(0.1)
    p.set({name: value})
    with pytest.raises(CoreError) as err:
        p.step(0.1)
    assert err.value.status == 3
    base = name.split("[")[0]
    assert f"input {base} = {value}" in err.value.message and "must be a finite number" in err.value.message
    rec = run({}, 3, 0.1, names=("q_BI",))    # the process goes on: a fresh instance runs normally
    assert np.all(np.isfinite(rec["q_BI"]))


def test_a_step_of_more_than_a_million_sub_steps_is_refused():
    p = Plant()
    with pytest.raises(CoreError) as err:
        p.step(50000.05)
    assert err.value.message.endswith("input communication step size = 50000.05 is invalid: must be at most 1000000 "
                                      "RK4 sub-steps of integrator_step = 0.05 s (50000 s)")


def test_two_instances_share_no_state():
    pb = {"J_B": ((0.02, 0.001, 0.0), (0.001, 0.03, 0.0), (0.0, 0.0, 0.025)), "w0_BI_B_rpm": (2.0, -1.0, 0.5),
          "orbit_i_deg": 98.0, "igrf_degree": 8}
    u_a, u_b = {"tau_w_cmd": (1e-4, 0.0, -1e-4, 0.0)}, {"m_cmd_B": (0.05, 0.02, -0.03)}
    names = ("q_BI", "w_BI_B", "r_I", "B_B", "h_wheel")
    fa, fb = Plant({}, name="a"), Plant(pb, name="b")
    ra, rb = {n: [] for n in names}, {n: [] for n in names}
    for _ in range(50):
        fa.set(u_a)
        fa.step(0.1)
        fb.set(u_b)
        fb.step(0.2)
        for n in names:
            ra[n].append(fa.get(n))
            rb[n].append(fb.get(n))
    alone_a = run({}, 50, 0.1, names=names, inputs=u_a)
    alone_b = record(Plant(pb), 50, 0.2, names=names, inputs=u_b)
    for n in names:
        assert np.array_equal(np.array(ra[n]), alone_a[n][1:]), n
        assert np.array_equal(np.array(rb[n]), alone_b[n][1:]), n


@pytest.mark.parametrize("h", [0.1, 0.07])
def test_fmu_state_round_trip_is_bit_exact(h):
    """A state saved mid-run (on the sub-step lattice, and off it after a step of 0.07 s)
    restores the inputs and continues with the same bits, in the same and in a fresh instance."""
    f = Plant({"n_wheels": 4, "wheel_coulomb": (1e-6,) * 4})
    f.step(h)
    state, t_saved = f.core.get_state(), f.time
    f.set({"tau_w_cmd[1]": 3e-4})
    for _ in range(25):
        f.step(0.1)
    first = np.concatenate([f.get("q_BI"), f.get("h_wheel"), f.get("r_I")])
    for g in (f, Plant()):
        g.core.set_state(state)
        g.time = t_saved
        assert g.get("tau_w_cmd")[0] == 0.0
        g.set({"tau_w_cmd[1]": 3e-4})
        for _ in range(25):
            g.step(0.1)
        assert np.array_equal(np.concatenate([g.get("q_BI"), g.get("h_wheel"), g.get("r_I")]), first)


# ---------------------------------------------------------------- reference result
def test_reference_result_is_reproduced():
    """A regression guard on the whole default run (the physics is tested above): the C gives
    the CSV's bits (its numbers are the shortest texts that read back to the same doubles)."""
    ref = read_csv(str(make_reference.HERE / "tumbling.csv"))
    new = make_reference.simulate()
    assert ref.dtype.names == new.dtype.names and len(ref) == len(new) == 601
    for name in ref.dtype.names:
        assert np.array_equal(new[name], ref[name]), name



def test_orbit_frame_rate_of_a_circular_orbit():
    """plant_orbit_frame_rate on a circular two-body orbit: (0, 0, n), n the mean motion; with
    J2 the x component |r| (a . h_hat) / |h| (the plane's turn about x_O), a hand formula."""
    from support import clib
    from support.plant import lib
    a = RE + 630e3
    r, v = C.elements_to_rv(a, 0.0, math.radians(25.0), 0.3, 0.0, math.radians(80.0))
    c_oi = C.orbit_frame(r, v)
    w = clib.zeros(3)
    lib().plant_orbit_frame_rate(clib.arr(*r), clib.arr(*v), clib.arr(*[x for row in c_oi for x in row]), 0, w)
    assert np.allclose(w, (0.0, 0.0, math.sqrt(MU / a**3)), rtol=1e-14, atol=1e-18)
    lib().plant_orbit_frame_rate(clib.arr(*r), clib.arr(*v), clib.arr(*[x for row in c_oi for x in row]), 1, w)
    acc, h = np.array(C.gravity_accel(r, True)), np.cross(r, v)
    assert w[0] == pytest.approx(np.linalg.norm(r) * acc @ h / np.linalg.norm(h) ** 2, rel=1e-12)
    assert w[0] != 0.0
