"""ACQUISITION (safe mode) of the flight software in the closed loop with the project's plant
and sensors cores (fmus.core.Core, the orchestrator's order sensors(t) -> fsw(t) ->
plant(t -> t + h)), CONASAT parameter set; and the residual-dipole compensation and eclipse
laws of ACQUISITION driven directly."""
from __future__ import annotations

import math

import numpy as np
import pytest

from fmus.adcs_fsw.interface import ADCS_FSW
from fmus.core import Core
from fmus.plant.interface import PLANT
from fmus.sensors.interface import SENSORS
from support.adcs_fsw import rotation_angle
from support.cores import core_values
from support.fmu_harness import flat

H = 0.1
RPM = 2.0 * math.pi / 60.0
M_RES = PLANT.by_name["m_residual_B"].start   # CONASAT's residual dipole, the plant's default


def _core(model, interface, params, inputs):
    core = Core.load(model)
    core.initialize(0.0, flat({**core_values(interface, "parameter", params), **inputs}))
    return core


def _feed(core, interface, source, names=None):
    """Set the inputs of `core` that the outputs of `source` (a Core) carry under the same name."""
    names = names or [v.name for v in interface.of("input") if v.name in source.interface.by_name
                      and source.interface.by_name[v.name].causality == "output"]
    core.set(flat({n: source.get(n) for n in names}))
    return names


def _closed_loop(t_end, plant_params, fsw_params):
    """Rows (t, mode, filter_converged, 3-sigma attitude deg, max |w_BI_i| rad/s, q_BO angle deg)
    after every step: the mode and filter flags of the cycle at t, the truth at t."""
    plant = _core("Plant", PLANT, plant_params, {})
    sens = _core("Sensors", SENSORS, {}, {n: plant.get(n) for n in ("w_BI_B", "B_B", "sun_B", "illumination",
                                                                     "r_I", "v_I", "q_BI", "w_wheel")})
    fsw = _core("AdcsFsw", ADCS_FSW, fsw_params,
                {v.name: sens.get(v.name) for v in ADCS_FSW.of("input") if v.name in SENSORS.by_name})
    links = [None, None, None]
    rows = []
    for k in range(round(t_end / H)):
        t = k * H
        links[0] = _feed(sens, SENSORS, plant, links[0])
        sens.step(t, H)
        links[1] = _feed(fsw, ADCS_FSW, sens, links[1])
        fsw.step(t, H)
        links[2] = _feed(plant, PLANT, fsw, links[2])
        w = plant.get("w_BI_B")
        rows.append((t, fsw.get("mode"), fsw.get("filter_converged"),
                     3.0 * math.degrees(math.sqrt(max(fsw.get("P_att_diag")))), max(abs(x) for x in w),
                     math.degrees(rotation_angle(plant.get("q_BO")))))
        plant.step(t, H)
    return rows


def test_detumble_then_automatic_switch_to_nominal_and_pointing():
    """From 1.3 rpm about body x (the other axes 0.3 rpm) in sunlight, CONASAT set with the
    residual dipole on: magnetic PD on TRIAD + finite-difference rate detumbles below 1 rpm,
    the MEKF starts in the background, and the automatic logic switches to NOMINAL exactly
    once, on a cycle where the filter is converged and after every body rate has been below
    1 rpm (truth, 1e-3 margin for the gyro noise) for the whole persistence; then the wheels
    point within 5 deg and stay there."""
    persistence = 300.0
    rows = _closed_loop(2200.0, {"att0_euler_deg": (60.0, 30.0, 40.0), "w0_BI_B_rpm": (1.3, 0.3, -0.3)},
                        {"mode_initial": 1, "fd_dtheta_deg": 6.0, "acq_persistence": persistence,
                         "m_residual_comp_B": M_RES, "acq_eclipse_margin": 0.0})   # the paper's entry
    switches = [k for k in range(1, len(rows)) if rows[k][1] != rows[k - 1][1]]
    assert len(switches) == 1 and rows[switches[0]][1] == 2, [(rows[k][0], rows[k][1]) for k in switches]
    k_nom = switches[0]
    t_nom = rows[k_nom][0]
    assert rows[0][4] > 1.2 * RPM                       # it really had to detumble
    assert rows[k_nom][2] and rows[k_nom][3] < 2.0      # converged on the switching cycle
    n_p = round(persistence / H)
    assert all(r[4] < RPM * (1.0 - 1e-3) for r in rows[k_nom - n_p:k_nom])
    # not earlier than the persistence allows: the rates were not low 1 s before it began
    t_low = next(r[0] for i, r in enumerate(rows) if all(x[4] < RPM for x in rows[i:k_nom]))
    assert t_nom - t_low >= persistence - 1e-6
    assert t_nom < 1700.0                               # leaves >= 500 s of sunlight to point
    k5 = next(k for k in range(k_nom, len(rows)) if rows[k][5] < 5.0)
    assert rows[k5][0] - t_nom < 300.0
    assert max(r[5] for r in rows[k5 + round(100.0 / H):]) < 5.0


def _acq_model(params, rate_rpm, css):
    """The FSW core in ACQUISITION with a fixed field and the given gyro rate and sun currents."""
    u = {"mode_request": 1, "mag_B_B": (2e-5, -1e-5, 3e-5), "gyro_w_B": (rate_rpm * RPM, 0.0, 0.0), "css_I": css}
    core = Core.load("AdcsFsw")
    core.initialize(0.0, flat({**core_values(ADCS_FSW, "parameter", {"mode_initial": 1, **params}), **u}))
    return core


def test_eclipse_hold_commands_the_compensation_and_bdot_above_the_threshold():
    """In eclipse (no sun current) below acq_eclipse_bdot_rpm the coils only cancel the known
    residual dipole: m = -m_residual_comp_B exactly, so m_res + m = 0 and no torque acts;
    above twice the threshold B-dot is back, with the compensation added; between the
    thresholds the hysteresis keeps the current law."""
    fsw = _acq_model({"acq_law": 0, "m_residual_comp_B": M_RES, "acq_eclipse_bdot_rpm": 0.5}, 0.2, (0.0,) * 6)
    for k in range(3):
        fsw.step(k * H, H)
        assert fsw.get("m_cmd_B") == tuple(-x for x in M_RES)
    # a changing field at a high rate: B-dot plus the compensation (hand calculation)
    B_prev = (2e-5, -1e-5, 3e-5)
    B = (2.1e-5, -1.05e-5, 2.9e-5)
    fsw.set(flat({"gyro_w_B": (0.7 * RPM, 0.0, 0.0), "mag_B_B": B}))    # between 0.5 and 1.0 rpm: still held
    fsw.step(3 * H, H)
    assert fsw.get("m_cmd_B") == tuple(-x for x in M_RES)
    fsw.set(flat({"gyro_w_B": (1.1 * RPM, 0.0, 0.0), "mag_B_B": B_prev}))
    fsw.step(4 * H, H)
    m = fsw.get("m_cmd_B")
    k = -5.0 / (H * np.linalg.norm(B_prev))
    expect = tuple(max(-0.07, min(0.07, (b - a) * k - r)) for b, a, r in zip(B_prev, B, M_RES))
    assert m == pytest.approx(expect, rel=1e-12, abs=1e-15)
    assert m != tuple(-x for x in M_RES)
    # the seed's behaviour (threshold 0): B-dot at any rate
    fsw = _acq_model({}, 0.2, (0.0,) * 6)
    fsw.step(0.0, H)
    fsw.set(flat({"mag_B_B": B}))
    fsw.step(H, H)
    k = -5.0 / (H * np.linalg.norm(B))
    assert fsw.get("m_cmd_B") == pytest.approx(tuple(max(-0.07, min(0.07, (b - a) * k)) for b, a in zip(B, B_prev)),
                                               rel=1e-12)


def test_no_magnetorquers_no_dipole_and_no_bdot():
    """mtq_dipole_max = 0: ACQUISITION commands nothing, whatever the field does."""
    fsw = _acq_model({"mtq_dipole_max": (0.0, 0.0, 0.0), "m_residual_comp_B": (0.0, 0.0, 0.0)}, 3.0, (0.0,) * 6)
    for k in range(5):
        fsw.set(flat({"mag_B_B": (2e-5 + 1e-7 * k, -1e-5, 3e-5)}))
        fsw.step(k * H, H)
        assert fsw.get("m_cmd_B") == (0.0, 0.0, 0.0) and fsw.get("mode") == 1
