"""Pointing without the gyro through an eclipse (fmus/adcs_fsw/fsw.c, momentum_update): the gyro of
conasat-gyro-zero reads zero from 6000 s; the flight software leaves it out and takes the rate
from the angular momentum J w + h, propagated by Euler's equation with the residual dipole it
estimated while the gyro was healthy. Through the eclipse of 8065-10189 s the magnetometer alone
updates the filter. In process, 10400 s each (the report's row runs to 12000 s)."""
import numpy as np
import pytest

from orchestration.api import run_scenario
from orchestration.validation.runs import pointing_deg

STOP = 10400.0
ECLIPSE = (8065.0, 10189.0)


def _run(tmp_path_factory, name, overrides):
    r = run_scenario("conasat-gyro-zero", stop_time=STOP, overrides=overrides, plots=False, engine="inprocess",
                     out_dir=tmp_path_factory.mktemp(name))
    assert r.complete
    return r.signals


@pytest.fixture(scope="module")
def momentum(tmp_path_factory):
    return _run(tmp_path_factory, "momentum", {})


def test_the_gyro_is_left_out_and_nominal_holds(momentum):
    t = np.asarray(momentum["time"])
    assert np.asarray(momentum["adcs_fsw.gyro_health"])[t >= 6002.0].min() > 0
    assert set(np.asarray(momentum["adcs_fsw.mode"]).astype(int)) == {2}


def test_pointing_within_10_deg_through_the_eclipse(momentum):
    t, p = np.asarray(momentum["time"]), pointing_deg(momentum)
    dark = (t >= ECLIPSE[0]) & (t <= ECLIPSE[1])
    assert p[dark].max() < 10.0          # measured 6.8 deg
    assert p[t >= 6000.0].max() < 10.0


def test_the_orbit_frames_rate_alone_loses_it(tmp_path_factory):
    """The previous substitute (the body turning with the orbit frame) with its own noise: the
    eclipse is lost, so the momentum is what holds the attitude."""
    s = _run(tmp_path_factory, "orbit-rate", {"adcs_fsw.fdir_gyroless_rate": 0, "adcs_fsw.fdir_gyroless_Q_b": 1e-6})
    t, p = np.asarray(s["time"]), pointing_deg(s)
    assert p[(t >= ECLIPSE[0]) & (t <= ECLIPSE[1])].max() > 30.0
