"""Shared test configuration: the fixtures of the vendor FMU and the socket traces
(tests/orchestration/testbench/). The tests' helpers are in support/ (`from support.fmu_harness
import FmuRunner`: pyproject's pytest `pythonpath` puts this folder on sys.path)."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

# the helpers' asserts (support.fmi_child.run, support.reliability_system.altered_ssp, ...) explained as the tests' own
pytest.register_assert_rewrite("support")


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item, call):
    """With ADCS_REQUIRE_SYSTEM_DEPS set (CI sets it), a test skipped for want of a Debian package
    that tools/system-deps installs fails instead: CI would otherwise pass with the win64 and
    browser checks silently skipped, as it did while the package list missed `wine`."""
    report = yield
    if report.skipped and os.environ.get("ADCS_REQUIRE_SYSTEM_DEPS") and "system-deps" in str(report.longrepr):
        report.outcome = "failed"
    return report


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
