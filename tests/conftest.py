"""Fixtures of the compiled-kernel tests (tests/test_*_kernel.py)."""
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
