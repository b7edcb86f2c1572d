"""The master's semantics with the real FMUs: Gauss-Seidel sweep (zero measurement delay,
commands act over the next plant step), timed events on the grid, multi-rate stepping,
bit-identical reruns, and an FMU failure mid-run (component, time and log message named;
results so far kept; summary marked incomplete)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from orchestration.api import run_scenario
from orchestration.errors import FmuCallError
from orchestration.scenario.definition import Event, load_scenario
from orchestration.ssp.package import build_ssp
from support.builds import needs_fmus

pytestmark = needs_fmus

T_LIMIT = 0.625e-3  # N.m, CONASAT wheel torque limit (seed 001)


@pytest.fixture(scope="module")
def ssp(tmp_path_factory):
    return build_ssp(tmp_path_factory.mktemp("ssp") / "CubeSatADCS.ssp")


def _nominal(signals=(), interval=0.1, events=()):
    sc = load_scenario("conasat-nominal")
    sc.record_interval = interval
    sc.record_signals = list(signals)
    sc.kpis = {}
    sc.events = list(events)
    return sc


@pytest.fixture(scope="module")
def sweep_run(ssp, tmp_path_factory):
    """20 s of conasat-nominal with a noiseless, bias-free gyro, every step recorded, a GNSS
    outage from 5 s for 3 s and wheel 3 failing at 10 s."""
    sc = _nominal(["adcs_fsw.tau_w_cmd", "plant.tau_wheel", "sensors.gyro_w_B", "plant.w_BI_B",
                   "sensors.gnss_valid", "adcs_fsw.mode"],
                  events=[Event(10.0, {"plant.wheel_failed[3]": True, "adcs_fsw.wheel_failed_tc[3]": True}),
                          Event(5.0, {"sensors.gnss_outage": True}, duration=3.0)])
    return run_scenario(sc, stop_time=20.0, ssp=ssp, plots=False,
                        overrides={"sensors.gyro_bias_deg_h": [0.0, 0.0, 0.0],
                                   "sensors.gyro_noise_deg_h": 0.0},
                        out_dir=tmp_path_factory.mktemp("sweep"))


def test_sensors_see_the_plant_state_of_the_same_instant(sweep_run):
    s = sweep_run.signals
    assert len(s) == 200 and s["time"][-1] == pytest.approx(19.9)
    for k in (1, 2, 3):  # gyro = truth exactly: no lag between plant output and measurement
        assert np.array_equal(s[f"sensors.gyro_w_B[{k}]"], s[f"plant.w_BI_B[{k}]"])
    assert np.any(np.diff(s["plant.w_BI_B[1]"]) != 0.0)


def test_commands_act_over_the_following_plant_step(sweep_run):
    s = sweep_run.signals
    for k in (1, 2, 3):
        cmd, delivered = s[f"adcs_fsw.tau_w_cmd[{k}]"], s[f"plant.tau_wheel[{k}]"]
        # the torque the plant delivered over [t_n-1, t_n] is the command computed at t_n-1
        assert delivered[0] == 0.0
        assert np.array_equal(delivered[1:100], np.clip(cmd[:99], -T_LIMIT, T_LIMIT))


def test_wheel_failure_event_acts_at_its_time(sweep_run):
    s = sweep_run.signals
    t = s["time"]
    i = int(np.searchsorted(t, 10.0))
    assert t[i] == pytest.approx(10.0)
    assert s["plant.tau_wheel[3]"][i] != 0.0      # delivered over [9.9, 10.0]: before the event
    assert np.all(s["plant.tau_wheel[3]"][i + 1:] == 0.0)   # the failed wheel delivers nothing
    assert np.all(s["adcs_fsw.mode"][:i] == 2) and np.all(s["adcs_fsw.mode"][i:] == 3)  # telecommand at 10 s
    assert np.all(s["adcs_fsw.tau_w_cmd[3]"][i:] == 0.0)


def test_event_with_duration_restores_the_input(sweep_run):
    s = sweep_run.signals
    t = s["time"]
    outage = (t >= 5.0 - 1e-9) & (t < 8.0 - 1e-9)
    assert not s["sensors.gnss_valid"][outage].any()
    assert s["sensors.gnss_valid"][t < 5.0 - 1e-9].all() and s["sensors.gnss_valid"][t >= 8.0 - 1e-9].all()
    applied = [(e["time"], e["applied_at"]) for e in sweep_run.summary["events"]]
    assert applied == [(5.0, 5.0), (8.0, 8.0), (10.0, 10.0)]


def test_event_off_the_grid_applies_at_the_next_step(ssp, tmp_path):
    sc = _nominal(["plant.tau_wheel"], events=[Event(2.03, {"plant.wheel_failed[1]": True})])
    r = run_scenario(sc, stop_time=3.0, ssp=ssp, plots=False, out_dir=tmp_path)
    assert r.summary["events"][0]["applied_at"] == pytest.approx(2.1)
    t, tau = r.signals["time"], r.signals["plant.tau_wheel[1]"]
    # the plant step from 2.1 s is the first without wheel 1: its output at 2.2 s shows it
    assert np.all(tau[(t > 0.05) & (t < 2.15)] != 0.0) and np.all(tau[t > 2.15] == 0.0)


def test_multi_rate_flight_software(ssp, tmp_path):
    sc = _nominal(["adcs_fsw.tau_w_cmd"])
    sc.multiples = {"sensors": 1, "adcs_fsw": 10, "plant": 1}
    r = run_scenario(sc, stop_time=10.0, ssp=ssp, plots=False, out_dir=tmp_path,
                     overrides={"adcs_fsw.fsw_period": 1.0})
    s = r.signals
    cmd = s["adcs_fsw.tau_w_cmd[1]"].reshape(10, 10)   # ten rows per 1 s flight-software step
    assert np.all(cmd == cmd[:, :1])               # held between its steps
    assert len(np.unique(cmd[:, 0])) > 5           # and recomputed at each one
    assert r.complete and r.summary["timing"]["steps"] == 100


def test_reruns_are_bit_identical_and_the_seed_matters(ssp, tmp_path):
    signals = ["sensors.gyro_w_B", "sensors.mag_B_B", "adcs_fsw.q_BI_est", "plant.q_BI"]
    runs = [run_scenario(_nominal(signals, 0.5), stop_time=30.0, ssp=ssp, plots=False,
                         out_dir=tmp_path / f"r{k}", overrides=o)
            for k, o in enumerate([{}, {}, {"sensors.seed": 2}])]
    csv = [(r.out_dir / "signals.csv").read_bytes() for r in runs]
    assert csv[0] == csv[1]
    assert csv[0] != csv[2]
    a, b = runs[0].signals, runs[1].signals
    assert all(np.array_equal(a[n], b[n]) for n in a.dtype.names)


def test_fmu_error_mid_run_is_reported_and_results_kept(ssp, tmp_path):
    sc = _nominal(["adcs_fsw.mode"], events=[Event(5.0, {"adcs_fsw.mode_request": 9})])
    with pytest.raises(FmuCallError) as info:
        run_scenario(sc, stop_time=10.0, ssp=ssp, plots=False, out_dir=tmp_path)
    err = info.value
    assert err.component == "adcs_fsw" and err.time == pytest.approx(5.0)
    assert err.status == 3  # fmi2Error
    msg = str(err)
    assert "\n" not in msg and "adcs_fsw" in msg and "t = 5 s" in msg and "mode_request" in msg
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["complete"] is False and "mode_request" in summary["error"]
    lines = (tmp_path / "signals.csv").read_text().splitlines()
    assert len(lines) == 1 + 50 and lines[-1].startswith("4.9")  # rows 0 .. 4.9 s kept
    assert not (tmp_path / "signals.csv.part").exists()
