"""The Python flavour (fmus/python): our models' pythonfmu FMUs over their C cores, and a component
prototyped in Python (docs/examples/bdot_fsw.py).

The flavour gives the native bits (tests/fmi/test_compliance.py); here: pythonfmu travels inside
the FMU; a C host without Python runs it through the loader (fmus/python/loader.c), which finds CPython
from ADCS_FMU_PYTHON, resources/python_host.txt or python3 on PATH, and says why when it cannot;
a rejected call is fmi2Error and the instance refuses calls until fmi2Reset or fmi2SetFMUstate;
the prototype builds, validates and closes the acquisition loop with --replace.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from fmus.compile import compiler
from fmus.python import loader
from fmus.python.deploy import deploy
from fmus.python.build import prototype_fmu
from orchestration.api import run_scenario
from orchestration.engine.recorder import read_signals
from support import ROOT
from support.fmi_builds import MODELS, project
from support.fmu_harness import FmuRunner

NATIVE = ROOT / "tests" / "support" / "native"
CC = compiler("linux64")
H = 0.1


@pytest.fixture(scope="module")
def mini_host(tmp_path_factory) -> Path:
    exe = tmp_path_factory.mktemp("host") / "mini_host"
    subprocess.run([CC, "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{ROOT / 'fmus' / 'fmi' / 'headers'}",
                    "-o", str(exe), str(NATIVE / "mini_host.c"), "-ldl"], check=True)
    return exe


def _host(exe, fmu: Path, unzip: Path, steps: int, env: dict) -> subprocess.CompletedProcess:
    md = read_model_description(str(fmu))
    outs = [f"R:{v.valueReference}" for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    base = {k: v for k, v in os.environ.items() if k not in ("PYTHONHOME", "PYTHONPATH", "ADCS_FMU_PYTHON")}
    return subprocess.run([str(exe), extract(str(fmu), str(unzip)), md.coSimulation.modelIdentifier, md.guid,
                           str(H), str(steps), *outs], capture_output=True, text=True, env={**base, **env},
                          timeout=300)


def _rows(out: str) -> list[str]:
    return [line for line in out.splitlines() if line.startswith("OUT ")]


def test_pythonfmu_and_the_cores_travel_inside_the_fmu():
    with zipfile.ZipFile(project("Plant", "python")) as z:
        names = set(z.namelist())
        assert z.read("binaries/linux64/Plant.so") == loader.loader_binary()
    assert {"resources/pythonfmu/fmi2slave.py", "resources/slavemodule.txt", "resources/core/linux64/Plant.so",
            "resources/core/win64/Plant.dll", "binaries/win64/Plant.dll",
            f"binaries/linux64/{loader.PYTHONFMU_BINARY}"} <= names


@pytest.mark.parametrize("model", MODELS)
def test_a_c_host_runs_the_python_flavour_as_the_native_fmu(mini_host, tmp_path, model):
    py = _host(mini_host, project(model, "python"), tmp_path / "py", 20, {"ADCS_FMU_PYTHON": sys.prefix})
    native = _host(mini_host, project(model, "fmi2"), tmp_path / "native", 20, {})
    assert "STATUS" not in py.stdout and "DONE" in py.stdout, py.stdout[-2000:] + py.stderr[-2000:]
    assert _rows(py.stdout) == _rows(native.stdout) and len(_rows(py.stdout)) == 21


def _bare_path() -> str:
    """A PATH without this venv's python (the system's, if any, lacks this project's pythonfmu)."""
    return os.pathsep.join(p for p in ("/usr/bin", "/bin") if Path(p).is_dir())


def test_python_from_resources_python_host_txt(mini_host, tmp_path):
    fmu = shutil.copyfile(project("Plant", "python"), tmp_path / "Plant.fmu")
    deploy(fmu, sys.executable)
    r = _host(mini_host, fmu, tmp_path / "x", 2, {"PATH": _bare_path()})
    assert "DONE" in r.stdout and "STATUS" not in r.stdout and len(_rows(r.stdout)) == 3, r.stdout


def test_python3_on_path(mini_host, tmp_path):
    r = _host(mini_host, project("Plant", "python"), tmp_path, 2,
              {"PATH": os.pathsep.join([str(Path(sys.prefix) / "bin"), _bare_path()])})
    assert "DONE" in r.stdout and "STATUS" not in r.stdout and len(_rows(r.stdout)) == 3, r.stdout


def test_a_clear_error_without_a_usable_python(mini_host, tmp_path):
    target = str(tmp_path / "no" / "such" / "python")
    r = _host(mini_host, project("Plant", "python"), tmp_path / "x", 2, {"ADCS_FMU_PYTHON": target})
    assert "INSTANTIATE_NULL" in r.stdout and "DONE" in r.stdout, r.stdout
    (log,) = [line for line in r.stdout.splitlines() if line.startswith("LOG ")]
    assert log.startswith("LOG Error ") and "ADCS_FMU_PYTHON" in log and target in log and "no such interpreter" in log


def test_after_a_rejected_call_the_instance_refuses_until_reset_or_set_state():
    path = project("Plant", "python")
    with FmuRunner(path) as clean:
        clean.step(H)
        expected = clean.get_vec("w_BI_B")
    with FmuRunner(path) as run:
        state = run.slave.getFMUstate()
        run.set({"m_cmd_B[1]": float("nan")})
        with pytest.raises(FMICallException) as exc:
            run.step(H)
        assert exc.value.status == 3 and any("input m_cmd_B = nan is invalid" in m for m in run.messages)
        for call in (lambda: run.slave.getReal([0]), lambda: run.slave.doStep(0.0, H)):
            with pytest.raises(FMICallException) as exc:
                call()
            assert exc.value.status == 3 and "refused" in run.messages[-1]
        run.slave.setFMUstate(state)      # a fresh pythonfmu instance, then the state restored
        run.set({"m_cmd_B[1]": 0.0})
        run.slave.doStep(0.0, H)
        assert run.get_vec("w_BI_B") == expected


# ---------------------------------------------------------------------------- a prototype
EXAMPLE = ROOT / "docs" / "examples" / "bdot_fsw.py"


@pytest.fixture(scope="module")
def bdot(tmp_path_factory) -> Path:
    return prototype_fmu(EXAMPLE, tmp_path_factory.mktemp("prototype"))


def test_the_prototype_builds_and_validates(bdot):
    assert bdot.name == "BdotFsw.fmu" and validate_fmu(str(bdot)) == []
    names = {v.name for v in read_model_description(str(bdot)).modelVariables}
    assert {"bdot_gain", "mag_B_B[1]", "m_cmd_B[3]", "mode"} <= names and "pid_kp" not in names


def test_the_prototype_detumbles_in_the_closed_loop(bdot, tmp_path):
    r = run_scenario("conasat-acquisition", stop_time=1200.0, replace={"adcs_fsw": bdot}, plots=False,
                     out_dir=tmp_path / "run", progress=False)
    assert r.complete
    s = read_signals(r.out_dir / "signals.csv")
    w = np.linalg.norm(np.column_stack([s[f"plant.w_BI_B[{k}]"] for k in (1, 2, 3)]), axis=1)
    m = np.column_stack([s[f"plant.m_B[{k}]"] for k in (1, 2, 3)])
    assert np.max(np.abs(m)) == pytest.approx(0.07)          # the Python law drives the coils, saturated
    assert w[-1] < 0.95 * w[0]                               # B-dot removes momentum: 5 -> 4.5 rpm in 1200 s
