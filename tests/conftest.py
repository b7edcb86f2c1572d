"""Shared fixtures: the compiled kernels (tests/test_*_kernel.py), the vendor FMU and socket traces
(tests/test_testbench_*.py)."""
from __future__ import annotations

from pathlib import Path

import pytest

from fmus.native.loader import build_kernels

FMUS = Path(__file__).resolve().parent.parent / "fmus"


@pytest.fixture(scope="session")
def kernel_dir(tmp_path_factory) -> Path:
    """Every model's compiled kernels (fmus/common's included), built once per session."""
    d = tmp_path_factory.mktemp("kernels")
    for model in ("plant", "sensors", "adcs_fsw"):
        build_kernels(FMUS / model, d)
    return d


@pytest.fixture
def use_kernel(kernel_dir, monkeypatch):
    """use_kernel(True / False): what is built or unpickled next gets the kernels / the Python."""
    monkeypatch.setenv("ADCS_KERNEL_DIR", str(kernel_dir))

    def switch(on: bool):
        monkeypatch.setenv("ADCS_KERNELS", "on" if on else "off")
    return switch


@pytest.fixture(scope="session")
def ideal_sensors(tmp_path_factory) -> Path:
    """The vendor-style IdealSensors FMU (tools/build_vendor_fmu.py), built once per session."""
    from test_interop_vendor import load_vendor_tool
    return load_vendor_tool().build_vendor_fmu(tmp_path_factory.mktemp("vendor"), "ideal")


@pytest.fixture(scope="session")
def nominal_traces(tmp_path_factory) -> dict[str, Path]:
    """Our three components' socket traces of the first 100 s of conasat-nominal."""
    from orchestration.reference_traces import make_traces
    paths = make_traces(["conasat-nominal"], stop=100.0, root=tmp_path_factory.mktemp("traces"))
    return {p.stem.removeprefix("trace_"): p for p in paths}
