"""A short closed loop with the real FMUs: 600 s of conasat-nominal (seed 001). Physical
assertions: the initial attitude error is the rotation of the seed's 1-2-3 Euler angles
(checked with scipy), the wheels start at their torque limit, the pointing error converges
below the seed's 2 deg, the MEKF estimate stays within 2 deg and its 3-sigma bounds, the gyro
bias estimate converges, and the flight software stays in NOMINAL."""
from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from orchestration.api import run_scenario
from orchestration.analysis.kpi import quat_angle, vec
from orchestration.ssp.package import build_ssp
from support.builds import needs_fmus

pytestmark = needs_fmus


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    ssp = build_ssp(tmp_path_factory.mktemp("ssp") / "CubeSatADCS.ssp")
    return run_scenario("conasat-nominal", stop_time=600.0, ssp=ssp,
                        out_dir=tmp_path_factory.mktemp("nominal"))


def test_run_completes_with_all_outputs(run):
    assert run.complete and run.summary["reached_time"] == 600.0
    for name in ("signals.csv", "summary.json", "report.html", "attitude_error.png",
                 "body_rates.png", "wheels.png", "dipoles.png", "modes.png", "estimation_error.png"):
        assert (run.out_dir / name).stat().st_size > 0, name
    assert not list(run.out_dir.glob("*.tmp*")) and not list(run.out_dir.glob("*.part"))
    summary = json.loads((run.out_dir / "summary.json").read_text())
    assert summary["kpis"] == run.kpis
    html = (run.out_dir / "report.html").read_text()
    assert "pointing.settles_at_s" in html and "estimation_error.png" in html


def test_initial_error_is_the_seed_attitude(run):
    # q_BO at t = 0 is the 1-2-3 sequence (60, 30, 40) deg: C = R3 R2 R1 (frame rotations),
    # whose rotation angle equals that of scipy's intrinsic XYZ composition
    expected = Rotation.from_euler("XYZ", [60.0, 30.0, 40.0], degrees=True).magnitude()
    q0 = vec(run.signals, "plant.q_BO")[0]
    assert quat_angle(q0[None, :])[0] == pytest.approx(expected, abs=1e-9)
    assert run.kpis["pointing"]["initial_deg"] == pytest.approx(np.degrees(expected), abs=1e-6)


def test_wheels_saturate_at_the_start(run):
    s = run.signals
    tau = np.abs(vec(s, "plant.tau_wheel")[:, :3])
    early = s["time"] <= 20.0
    assert np.max(tau[early]) == pytest.approx(0.625e-3, rel=1e-12)   # seed 001: at the limit
    assert np.all(tau <= 0.625e-3 * (1 + 1e-12))
    assert np.max(tau[s["time"] >= 300.0]) < 0.1e-3                   # and then decays


def test_pointing_error_converges(run):
    p = run.kpis["pointing"]
    assert p["settles_at_s"] is not None and p["settles_at_s"] < 200.0   # below 5 deg for good
    s = run.signals
    err = np.degrees(quat_angle(vec(s, "plant.q_BO")))
    assert np.max(err[s["time"] >= 300.0]) < 2.0    # seed 001: steady-state error below 2 deg
    assert err[-1] < 1.0


def test_estimation_within_bounds(run):
    e = run.kpis["estimation"]
    assert e["after_s"] is not None and e["after_s"] < 60.0
    assert e["max_deg"] < 2.0                       # seed 001: estimation error below 2 deg
    assert all(f >= 0.9 for f in e["within_3sigma"])


def test_gyro_bias_converges(run):
    g = run.kpis["gyro_bias"]
    assert g["initial_error_deg_h"] == pytest.approx(50.0 * np.sqrt(3.0), rel=1e-3)
    assert g["final_error_deg_h"] < 0.2 * g["initial_error_deg_h"]


def test_stays_nominal(run):
    m = run.kpis["modes"]
    assert [seg["name"] for seg in m["segments"]] == ["NOMINAL"]
    assert m["time_in_mode_s"]["NOMINAL"] == pytest.approx(600.0)
