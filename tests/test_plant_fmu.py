"""Plant.fmu as a component: model-description validity, initial state and evaluation
outputs, bad parameters and inputs, instance isolation, FMU state, and the reference result."""
from __future__ import annotations

import math
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.util import read_csv
from fmpy.validation import validate_fmu
from lxml import etree

import fmpy
from fmus.common import frames
from fmus.plant.reference import make_reference
from fmu_harness import FmuRunner, fmu_path
from test_plant_dynamics import angle_between, dcm
from test_plant_support import QUIET, flat, record, run

MU = 3.986004418e14
RE = 6378137.0


def test_validates_with_fmpy_and_the_fmi2_schema():
    assert validate_fmu(str(fmu_path("Plant"))) == []
    xsd = Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
    schema = etree.XMLSchema(etree.parse(str(xsd)))
    with zipfile.ZipFile(fmu_path("Plant")) as z:
        doc = etree.fromstring(z.read("modelDescription.xml"))
    assert schema.validate(doc), schema.error_log


# ---------------------------------------------------------------- initial state, frames
def test_initial_attitude_relative_to_each_frame():
    angles = (60.0, 30.0, 40.0)
    for frame, seq, out in ((0, 123, "euler123_BO"), (2, 121, "euler121_BL")):
        with FmuRunner("Plant", flat({"att0_frame": frame, "att0_euler_seq": seq, "att0_euler_deg": angles})) as f:
            assert np.allclose(np.degrees(f.get_vec(out)), angles, rtol=0, atol=1e-12)
    q0 = (0.1, -0.2, 0.3, 0.9)
    with FmuRunner("Plant", flat({"att0_frame": 1, "att0_euler_seq": 0, "q0": q0})) as f:
        q = np.array(f.get_vec("q_BI"))
        assert np.allclose(q, np.array(q0) / np.linalg.norm(q0), rtol=0, atol=1e-15)
        assert np.allclose(f.get_vec("w_BI_B"), np.array([0.6, 0.3, 0.9]) * math.pi / 30, rtol=1e-15)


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
    for q, r, v, q_BL, e121 in zip(rec["q_BI"], rec["r_I"], rec["v_I"], rec["q_BL"], rec["euler121_BL"]):
        C_LI = np.array(frames.lvlh_frame(tuple(r), tuple(v)))
        C_BL = dcm(q) @ C_LI.T
        assert angle_between(dcm(q_BL), C_BL) < 1e-12
        a_, b_, g_ = e121   # seed 000 eq. 2: v_LVLH = Rx(alpha) Ry(beta) Rx(gamma) v_sat (active)
        Rx = lambda t: np.array([[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]])
        Ry = lambda t: np.array([[math.cos(t), 0, math.sin(t)], [0, 1, 0], [-math.sin(t), 0, math.cos(t)]])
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
BAD_PARAMETERS = [
    ("J_B", {"J_B[1,2]": 0.01}, "(0.0547, 0.01, 0)"),                    # not symmetric
    ("J_B", {"J_B[1,1]": -0.0547}, "-0.0547"),                            # not positive definite
    ("J_B", {"J_B[1,2]": 0.06, "J_B[2,1]": 0.06}, "0.06"),               # symmetric, indefinite
    ("wheel_J", {"wheel_J[2]": 0.0}, "(1.88e-05, 0, 1.88e-05"),
    ("wheel_J", {"wheel_J[1]": 0.06}, "0.06"),                            # bigger than the body
    ("n_wheels", {"n_wheels": 5}, "5"),
    ("n_wheels", {"n_wheels": -1}, "-1"),
    ("wheel_axis_B", {"wheel_axis_B[3,1]": 0.0, "wheel_axis_B[3,2]": 0.0, "wheel_axis_B[3,3]": 0.0}, "(0, 0, 0)"),
    ("orbit_e", {"orbit_e": 1.0}, "1"),
    ("orbit_e", {"orbit_e": -0.1}, "-0.1"),
    ("orbit_a", {"orbit_a": 6000e3}, "6000000"),
    ("orbit_a", {"orbit_a": 7000e3, "orbit_e": 0.2}, "7000000"),          # perigee 5600 km
    ("orbit_a", {"orbit_a": 1.7976931348623157e308}, "1.797"),          # r^2 overflows
    ("orbit_a", {"orbit_a": 1e9, "orbit_e": 0.6}, "1e+09"),                # apogee beyond the Hill sphere
    ("att0_euler_seq", {"att0_euler_seq": 124}, "124"),
    ("q0", {"att0_euler_seq": 0, "q0[4]": 0.0}, "(0, 0, 0, 0)"),
    ("field_model", {"field_model": 2}, "2"),
    ("igrf_degree", {"igrf_degree": 14}, "14"),
    ("igrf_degree", {"igrf_degree": 0}, "0"),
    ("epoch_utc", {"epoch_utc": "yesterday"}, "'yesterday'"),
    ("epoch_utc", {"epoch_utc": "2026-13-01T00:00:00Z"}, "'2026-13-01T00:00:00Z'"),
    ("epoch_utc", {"epoch_utc": "2050-01-01T00:00:00Z"}, "'2050-01-01T00:00:00Z'"),   # beyond IGRF
    ("integrator_step", {"integrator_step": 0.0}, "0"),
    ("integrator_step", {"integrator_step": -0.05}, "-0.05"),
    ("env_period", {"env_period": 0.07}, "0.07"),                        # not a multiple of 0.05 s
    ("env_period", {"env_period": 0.0}, "0"),
    ("env_period", {"env_period": 1e300}, "1e+300"),                     # beyond a minute
    ("att0_frame", {"att0_frame": 3}, "3"),
    ("wheel_h0", {"wheel_h0[1]": 0.02}, "0.02"),
    ("wheel_h_max", {"wheel_h_max[3]": 0.0}, "0"),
    ("wheel_torque_max", {"wheel_torque_max[1]": -1e-3}, "-0.001"),
    ("wheel_viscous", {"wheel_viscous[1]": -1e-7}, "-1e-07"),
    ("mtq_dipole_max", {"mtq_dipole_max[2]": -0.07}, "-0.07"),
    ("nadir_axis_B", {"nadir_axis_B[1]": 0.0}, "(0, 0, 0)"),
    ("orbit_i_deg", {"orbit_i_deg": 200.0}, "200"),
    ("w0_BI_B_rpm", {"w0_BI_B_rpm[1]": float("nan")}, "nan"),
]


class _KeepLog(FmuRunner):
    """FmuRunner that hands its log to `sink` even when initialisation fails."""

    def __init__(self, params, sink: list):
        try:
            super().__init__("Plant", params)
        finally:
            sink.extend(self.messages)


@pytest.mark.parametrize("name, values, shown", BAD_PARAMETERS,
                         ids=[f"{n}-{i}" for i, (n, _, _) in enumerate(BAD_PARAMETERS)])
def test_bad_parameter_fails_initialisation_naming_it(name, values, shown):
    log: list[str] = []
    with pytest.raises(FMICallException) as err:
        _KeepLog(values, log)
    assert err.value.status == 3  # fmi2Error
    assert any(f"parameter {name} = " in m and shown in m and "valid range is" in m for m in log), log


@pytest.mark.parametrize("name, value", [("tau_w_cmd[2]", float("nan")), ("m_cmd_B[3]", float("inf")),
                                         ("tau_w_cmd[4]", -float("inf"))])
def test_non_finite_input_fails_the_step_and_the_host_survives(name, value):
    fmu = FmuRunner("Plant")
    try:
        fmu.step(0.1)
        fmu.set({name: value})
        with pytest.raises(FMICallException) as err:
            fmu.step(0.1)
        assert err.value.status == 3  # fmi2Error
        base = name.split("[")[0]
        assert any(f"input {base} = " in m and str(value) in m for m in fmu.messages), fmu.messages
    finally:
        fmu.__exit__()
    # the process goes on: a fresh instance runs normally
    rec = run({}, 3, 0.1, names=("q_BI",))
    assert np.all(np.isfinite(rec["q_BI"]))


@pytest.mark.parametrize("h", [0.07, 0.025, 0.1 + 1e-6])
def test_communication_step_not_a_whole_number_of_sub_steps_fails_naming_both(h):
    fmu = FmuRunner("Plant")
    try:
        fmu.step(0.1)
        with pytest.raises(FMICallException) as err:
            fmu.step(h)
        assert err.value.status == 3  # fmi2Error
        assert any(f"communication step size = {h:.9g} is invalid" in m and "integrator_step = 0.05 s" in m
                   for m in fmu.messages), fmu.messages
    finally:
        fmu.__exit__()


def test_communication_steps_of_whole_sub_steps_pass_float_rounding():
    """0.3 / 0.05 = 5.999999999999999 in floats: a whole number of sub-steps all the same."""
    rec = run({}, 10, 0.3, names=("q_BI",))
    assert np.allclose(rec["t"][-1], 3.0) and np.all(np.isfinite(rec["q_BI"]))


def test_two_instances_share_no_state():
    pa = flat({})
    pb = flat({"J_B": ((0.02, 0.001, 0.0), (0.001, 0.03, 0.0), (0.0, 0.0, 0.025)), "w0_BI_B_rpm": (2.0, -1.0, 0.5),
               "orbit_i_deg": 98.0, "igrf_degree": 8})
    u_a = flat({"tau_w_cmd": (1e-4, 0.0, -1e-4, 0.0)})
    u_b = flat({"m_cmd_B": (0.05, 0.02, -0.03)})
    names = ("q_BI", "w_BI_B", "r_I", "B_B", "h_wheel")
    with FmuRunner("Plant", pa, instance_name="a") as fa, FmuRunner("Plant", pb, instance_name="b") as fb:
        ra, rb = {n: [] for n in names}, {n: [] for n in names}
        for _ in range(50):
            fa.set(u_a)
            fa.step(0.1)
            fb.set(u_b)
            fb.step(0.2)
            for n in names:
                ra[n].append(fa.get_vec(n))
                rb[n].append(fb.get_vec(n))
    alone_a = run({}, 50, 0.1, names=names, inputs={"tau_w_cmd": (1e-4, 0.0, -1e-4, 0.0)})
    with FmuRunner("Plant", pb) as fb:
        alone_b = record(fb, 50, 0.2, names=names, inputs={"m_cmd_B": (0.05, 0.02, -0.03)})
    for n in names:
        assert np.array_equal(np.array(ra[n]), alone_a[n][1:]), n
        assert np.array_equal(np.array(rb[n]), alone_b[n][1:]), n


def test_fmu_state_round_trip_is_bit_exact():
    with FmuRunner("Plant") as f:
        f.step(0.1)
        state = f.slave.getFMUstate()
        t_saved = f.time
        f.set({"tau_w_cmd[1]": 3e-4})
        for _ in range(5):
            f.step(0.1)
        first = f.get_vec("q_BI") + f.get_vec("h_wheel")
        f.slave.setFMUstate(state)   # restores the inputs too
        f.time = t_saved
        assert f.get("tau_w_cmd[1]") == 0.0
        f.set({"tau_w_cmd[1]": 3e-4})
        for _ in range(5):
            f.step(0.1)
        again = f.get_vec("q_BI") + f.get_vec("h_wheel")
        f.slave.freeFMUstate(state)
    assert first == again


# ---------------------------------------------------------------- reference result
def test_reference_result_is_reproduced():
    ref = read_csv(str(make_reference.HERE / "tumbling.csv"))
    new = make_reference.simulate()
    assert ref.dtype.names == new.dtype.names and len(ref) == len(new) == 601
    for name in ref.dtype.names:
        scale = max(np.abs(ref[name]).max(), 1e-300)
        assert np.abs(new[name] - ref[name]).max() <= 1e-9 * scale, name


def test_readme_variable_table_is_current():
    from fmus.plant.reference import variable_table
    text = variable_table.README.read_text()
    assert variable_table.render(text) == text, "run fmus/plant/reference/variable_table.py"
