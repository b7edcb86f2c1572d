"""Shared test configuration: the fixtures of the vendor FMU and the socket traces
(tests/orchestration/testbench/). The tests' helpers are in support/ (`from support.fmu_harness
import FmuRunner`: pyproject's pytest `pythonpath` puts this folder on sys.path)."""
from __future__ import annotations

from pathlib import Path

import pytest

# the helpers' asserts (support.fmi_child.run, support.reliability_system.altered_ssp, ...) explained as the tests' own
pytest.register_assert_rewrite("support")


@pytest.fixture(scope="session")
def ideal_sensors(tmp_path_factory) -> Path:
    """The vendor-style IdealSensors FMU (tools/build_vendor_fmu.py), built once per session."""
    from support.vendor_fmu import load_vendor_tool
    return load_vendor_tool().build_vendor_fmu(tmp_path_factory.mktemp("vendor"), "ideal")


@pytest.fixture(scope="session")
def nominal_traces(tmp_path_factory) -> dict[str, Path]:
    """Our three components' socket traces of the first 100 s of conasat-nominal."""
    from orchestration.testbench.reference_traces import make_traces
    paths = make_traces(["conasat-nominal"], stop=100.0, root=tmp_path_factory.mktemp("traces"))
    return {p.stem.removeprefix("trace_"): p for p in paths}
