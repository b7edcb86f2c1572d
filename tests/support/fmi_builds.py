"""The FMUs the wrapper's tests run: the test model (tests/support/fmi_model) built here, and the
project's FMUs from build/fmus, each as FMI 2.0, FMI 3.0 and the Python flavour."""
from __future__ import annotations

import functools
import tempfile
from pathlib import Path

from fmus import build
from fmus.compile import Model
from fmus.python.build import python_fmu
from support import ROOT

COUNTER = Model("Counter", ROOT / "tests" / "support" / "fmi_model", "support.fmi_model.interface", "COUNTER")
MODELS = ("Plant", "Sensors", "AdcsFsw")


@functools.lru_cache(maxsize=None)
def counter() -> dict[str, Path]:
    """The test model's three FMUs, built once per session."""
    out = Path(tempfile.mkdtemp(prefix="adcs_counter_"))
    return {"fmi2": build.native_fmu(COUNTER, 2, out), "fmi3": build.native_fmu(COUNTER, 3, out),
            "python": python_fmu(COUNTER, out / "python")}


def project(model_identifier: str, kind: str) -> Path:
    """build/fmus/<Model>.fmu (fmi2), build/fmus/fmi3/ (fmi3) or build/fmus/python/."""
    sub = {"fmi2": "", "fmi3": "fmi3", "python": "python"}[kind]
    path = ROOT / "build" / "fmus" / sub / f"{model_identifier}.fmu"
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: run `make build` first")
    return path
