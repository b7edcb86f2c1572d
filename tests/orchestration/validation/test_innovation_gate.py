"""The MEKF's innovation gate in closed loop (fmus/adcs_fsw/fsw.c, mekf.c, fdir.c), against the
same run with every update taken (spec_innovation_gate 0). In process, fault scenarios with the
fault moved to where the gate matters:
- a gyro bias jump at 4506 s: the filter with its tight covariance takes the biased attitude
  for the measurements' error and swings 22 deg; gated, it drifts with the gyro until the
  gate's vote declares it (3 s) and restarts from the single-frame attitude;
- a magnetometer bias jump at 7000 s, nearly normal to the field: the norm test is blind to it
  for 1790 s, while the filter follows the biased field to 14 deg; gated, the vote declares it
  in 20 s;
- a sun-sensor bias jump at 9000 s, in the eclipse: frozen currents on opposite faces are a bias
  jump (3), not a stuck sensor."""
import pytest

from orchestration.campaign.montecarlo import run_one

UNGATED = {"adcs_fsw.spec_innovation_gate": 0.0}


def _run(scenario, t_fault, tmp_path, extra=None):
    return run_one(scenario, {"events[1].time": t_fault, **(extra or {})}, str(tmp_path))


@pytest.mark.parametrize("gated", [True, False])
def test_gyro_bias_jump_is_declared_in_seconds_and_the_estimate_holds(tmp_path, gated):
    k = _run("conasat-gyro-bias", 4506.0, tmp_path, None if gated else UNGATED)
    h = k["health"]
    assert h["gyro_code"] == [3] and h["flags_other"] == 0
    assert h["gyro_declared_s"][0] - 4506.0 <= 5.0
    if gated:
        assert k["estimation"]["max_deg"] < 3.0 and k["pointing"]["max_deg"] < 7.0    # 2.0 and 5.6
    else:
        assert k["estimation"]["max_deg"] > 15.0                                         # 22.0


@pytest.mark.parametrize("gated", [True, False])
def test_magnetometer_bias_normal_to_the_field_is_declared_by_the_vote(tmp_path, gated):
    k = _run("conasat-mag-bias", 7000.0, tmp_path, None if gated else UNGATED)
    h = k["health"]
    assert h["mag_code"] == [3] and h["flags_other"] == 0
    latency = h["mag_declared_s"][0] - 7000.0
    if gated:
        assert latency <= 25.0 and k["pointing"]["max_deg"] < 0.5                       # 20 s, 0.21 deg
    else:
        assert latency > 1000.0 and k["pointing"]["max_deg"] > 10.0                      # 1790 s, 14.3 deg


def test_sun_sensor_bias_in_the_eclipse_is_a_bias(tmp_path):
    h = _run("conasat-css-bias", 9000.0, tmp_path)["health"]
    assert h["css_code"] == [3] and h["css_declared_s"][0] - 9000.0 <= 2.0 and h["flags_other"] == 0
