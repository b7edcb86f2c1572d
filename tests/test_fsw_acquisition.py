"""ACQUISITION (safe mode) of the flight software in the closed loop with the project's plant
and sensors model cores (in process, the orchestrator's order sensors(t) -> fsw(t) ->
plant(t -> t + h)), CONASAT parameter set, and the residual-dipole compensation and
eclipse laws of ACQUISITION driven directly."""
from __future__ import annotations

import math

import pytest

from fmus.adcs_fsw import control
from fmus.adcs_fsw.interface import ADCS_FSW
from fmus.adcs_fsw.model import FswModel
from fmus.common import rotation as rot
from fmus.plant.interface import PLANT
from fmus.plant.model import PlantModel
from fmus.sensors.interface import SENSORS
from fmus.sensors.model import SensorsModel
from orchestration.parameter_sets import PARAMETER_SETS, core_values

H = 0.1
RPM = 2.0 * math.pi / 60.0
M_RES = PARAMETER_SETS["CONASAT"]["m_residual_B"]


def _closed_loop(t_end, plant_params, fsw_params):
    """Rows (t, mode, filter_converged, 3-sigma attitude deg, max |w_BI_i| rad/s, q_BO angle deg)
    after every step."""
    pin = core_values(PLANT, "input")
    plant = PlantModel(core_values(PLANT, "parameter", plant_params), 0.0, pin)
    py = plant.outputs()
    sin_ = core_values(SENSORS, "input")
    sin_.update({k: py[k] for k in sin_ if k in py})
    sens = SensorsModel(core_values(SENSORS, "parameter"), 0.0, sin_)
    sy = sens.outputs()
    fin = core_values(ADCS_FSW, "input")
    fin.update({k: sy[k] for k in fin if k in sy})
    fsw = FswModel(core_values(ADCS_FSW, "parameter", fsw_params), 0.0, fin)
    fy = fsw.outputs()
    rows = []
    for k in range(round(t_end / H)):
        t = k * H
        sin_.update({n: py[n] for n in sin_ if n in py})
        sy = sens.step(t, H, sin_)
        fin.update({n: sy[n] for n in fin if n in sy})
        fy = fsw.step(t, H, fin)
        pin["tau_w_cmd"], pin["m_cmd_B"] = fy["tau_w_cmd"], fy["m_cmd_B"]
        # the mode and filter flags of the cycle at t, the truth at t (before the plant step)
        rows.append((t, fy["mode"], fy["filter_converged"],
                     3.0 * math.degrees(math.sqrt(max(fy["P_att_diag"]))),
                     max(abs(x) for x in py["w_BI_B"]), math.degrees(rot.rotation_angle(py["q_BO"]))))
        py = plant.step(t, H, pin)
    return rows


def test_detumble_then_automatic_switch_to_nominal_and_pointing():
    """From 1.3 rpm about body x (the other axes 0.3 rpm) in sunlight, CONASAT set with the
    residual dipole on: magnetic PD on TRIAD + finite-difference rate detumbles below 1 rpm,
    the MEKF starts in the background, and the automatic logic switches to NOMINAL exactly once,
    on a cycle where the filter is converged and after every body rate has been below 1 rpm
    (truth, 1e-3 margin for the gyro noise) for the whole persistence; then the wheels point
    within 5 deg and stay there."""
    persistence = 300.0
    rows = _closed_loop(2200.0, {"att0_euler_deg": (60.0, 30.0, 40.0), "w0_BI_B_rpm": (1.3, 0.3, -0.3)},
                        {"mode_initial": 1, "fd_dtheta_deg": 6.0, "acq_persistence": persistence,
                         "m_residual_comp_B": M_RES})
    switches = [k for k in range(1, len(rows)) if rows[k][1] != rows[k - 1][1]]
    assert len(switches) == 1 and rows[switches[0]][1] == 2, [(rows[k][0], rows[k][1]) for k in switches]
    k_nom = switches[0]
    t_nom = rows[k_nom][0]
    assert rows[0][4] > 1.2 * RPM                       # it really had to detumble
    assert rows[k_nom][2] and rows[k_nom][3] < 2.0      # converged on the switching cycle
    n_p = round(persistence / H)
    assert all(r[4] < RPM * (1.0 - 1e-3) for r in rows[k_nom - n_p:k_nom])
    # not earlier than the persistence allows: the rates were not low 1 s before it began
    t_low = next(r[0] for r in rows if all(x[4] < RPM for x in rows[rows.index(r):k_nom]))
    assert t_nom - t_low >= persistence - 1e-6
    assert t_nom < 1700.0                               # leaves >= 500 s of sunlight to point
    k5 = next(k for k in range(k_nom, len(rows)) if rows[k][5] < 5.0)
    assert rows[k5][0] - t_nom < 300.0
    assert max(r[5] for r in rows[k5 + round(100.0 / H):]) < 5.0


def _acq_model(params, rate_rpm, css):
    """FSW core in ACQUISITION with a fixed field and the given gyro rate and sun currents."""
    p = core_values(ADCS_FSW, "parameter", dict(mode_initial=1))
    p.update(params)
    u = core_values(ADCS_FSW, "input")
    u.update(mode_request=1, mag_B_B=(2e-5, -1e-5, 3e-5), gyro_w_B=(rate_rpm * RPM, 0.0, 0.0), css_I=css)
    return FswModel(p, 0.0, u), u


def test_eclipse_hold_commands_the_compensation_and_bdot_above_the_threshold():
    """In eclipse (no sun current) below acq_eclipse_bdot_rpm the coils only cancel the known
    residual dipole: m = -m_residual_comp_B exactly, so m_res + m = 0 and no torque acts;
    above twice the threshold B-dot is back, with the compensation added; between the
    thresholds the hysteresis keeps the current law."""
    params = dict(m_residual_comp_B=M_RES, acq_eclipse_bdot_rpm=0.5)
    fsw, u = _acq_model(params, 0.2, (0.0,) * 6)
    for k in range(3):
        m = fsw.step(k * H, H, u)["m_cmd_B"]
        assert m == tuple(-x for x in M_RES)
    # a changing field at a high rate: B-dot plus the compensation (hand calculation)
    B_prev = u["mag_B_B"]
    B = (2.1e-5, -1.05e-5, 2.9e-5)
    u.update(gyro_w_B=(0.7 * RPM, 0.0, 0.0), mag_B_B=B)     # between 0.5 and 1.0 rpm: still held
    assert fsw.step(3 * H, H, u)["m_cmd_B"] == tuple(-x for x in M_RES)
    u.update(gyro_w_B=(1.1 * RPM, 0.0, 0.0), mag_B_B=B_prev)
    m = fsw.step(4 * H, H, u)["m_cmd_B"]
    k = -5.0 / (H * rot.norm(B_prev))
    expect = tuple(max(-0.07, min(0.07, (b - a) * k - r)) for b, a, r in zip(B_prev, B, M_RES))
    assert m == pytest.approx(expect, rel=1e-12, abs=1e-15)
    assert m != tuple(-x for x in M_RES)
    # the seed's behaviour (threshold 0): B-dot at any rate
    fsw, u = _acq_model({}, 0.2, (0.0,) * 6)
    fsw.step(0.0, H, u)
    u["mag_B_B"] = B
    m = fsw.step(H, H, u)["m_cmd_B"]
    k = -5.0 / (H * rot.norm(B))
    assert m == pytest.approx(tuple(max(-0.07, min(0.07, (b - a) * k)) for b, a in zip(B, B_prev)), rel=1e-12)


def test_bdot_bias_is_added_before_clipping():
    B_prev, B = (2e-5, 0.0, 1e-5), (2e-5, 1e-9, 1e-5)
    bias = (0.01, -0.02, 0.03)
    k = -1e-3 / (0.1 * rot.norm(B))
    m = control.bdot_dipole(B, B_prev, 0.1, 1e-3, (0.07,) * 3, True, bias)
    assert m == pytest.approx((bias[0], 1e-9 * k + bias[1], bias[2]), rel=1e-14)
    assert control.bdot_dipole(B, B_prev, 0.1, 1e3, (0.07,) * 3, True, bias)[1] == -0.07   # clipped sum
    assert control.bdot_dipole((0.0,) * 3, B_prev, 0.1, 1.0, (0.07,) * 3, True, bias) == bias


def test_residual_comp_beyond_the_coils_is_a_parameter_error():
    from fmus.common.interface import ParameterError
    with pytest.raises(ParameterError, match="m_residual_comp_B"):
        _acq_model({"m_residual_comp_B": (0.08, 0.0, 0.0)}, 0.0, (0.0,) * 6)
