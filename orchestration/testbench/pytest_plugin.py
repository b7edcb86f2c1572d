"""The pytest plugin (entry point `pytest11` orchestration.testbench.pytest_plugin, loaded by every
pytest run once the package is installed; before that `pytest -p orchestration.testbench.pytest_plugin`):
fixtures for a user's tests of their own FMU. The assertions are in orchestration/testbench/fmu_asserts.py.

    def test_gyro_reads_the_rate(adcs_fmu):
        fmu = adcs_fmu("MySensors.fmu", values={"w_BI_B": [0.01, 0.0, 0.0]})
        fmu.step(0.1)
        assert fmu.get("gyro_w_B")[0] == pytest.approx(0.01, abs=1e-3)

    def test_follows_our_trace(adcs_trace):
        assert_matches_trace("sensors", "MySensors.fmu", adcs_trace("sensors", "conasat-nominal"))
"""
from __future__ import annotations

import pytest


@pytest.fixture
def adcs_fmu():
    """adcs_fmu(path, values=None, start_time=0.0) -> an initialised fmu_driver.FmuDriver
    (set, get, step by name; its log in .messages), freed after the test."""
    from orchestration.engine.fmu_driver import FmuDriver
    drivers = []

    def load(path, values=None, start_time: float = 0.0):
        drivers.append(FmuDriver(path, values=values, start_time=start_time))
        return drivers[-1]
    yield load
    for d in drivers:
        d.close()


@pytest.fixture
def adcs_trace():
    """adcs_trace(component, scenario="conasat-nominal") -> our reference socket trace of the
    component in that scenario (socket_trace.Trace), recorded into build/traces when missing."""
    from orchestration.engine.socket_trace import Trace
    from orchestration.names import component as canonical
    from orchestration.testbench.reference_traces import reference_trace
    from orchestration.testbench.runner import DEFAULT_SCENARIO

    def get(component: str, scenario: str = DEFAULT_SCENARIO):
        return Trace.read(reference_trace(scenario, canonical(component, "adcs_trace")))
    return get
