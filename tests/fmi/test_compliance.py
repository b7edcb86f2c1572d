"""The project's FMUs as a host meets them, each as FMI 2.0, FMI 3.0 and the Python flavour:
fmpy validates them; `fmpy simulate` runs each alone with no options (logging off, its
DefaultExperiment) and with --stop-time 1; a NaN or infinite input is fmi2Error with a message
naming it, never Fatal and never a crash, with logging on and off, and fmi2Reset works after
it; calls in the wrong state are refused with a message; 100 instances run in one process; the
three flavours give the same bits. Crash-prone sequences run in child processes (fmi_child.py)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from support import fmi_child
from support.fmi_builds import MODELS, project

KINDS = ("fmi2", "fmi3", "python")
CASES = [(m, k) for m in MODELS for k in KINDS]
FIRST_INPUT = {"Plant": "tau_w_cmd", "Sensors": "w_BI_B", "AdcsFsw": "gyro_w_B"}


def child(fmu: Path, *args) -> dict:
    return fmi_child.run(fmu, *args, timeout=300)


@pytest.mark.parametrize("model,kind", CASES)
def test_fmpy_validates(model, kind):
    assert validate_fmu(str(project(model, kind))) == []


@pytest.mark.parametrize("model,kind", CASES)
@pytest.mark.parametrize("options", [[], ["--stop-time", "1"]])
def test_fmpy_simulate_runs_each_fmu_alone(model, kind, options, tmp_path):
    """fmpy's command line with its defaults: logging off; the DefaultExperiment (100 s at 0.1 s)
    or, with --stop-time 1, fmpy's own step stop / 500 = 0.002 s, which the plant takes in
    sub-steps and the sampled models between their samples."""
    r = subprocess.run([sys.executable, "-m", "fmpy.cli", "simulate", str(project(model, kind)),
                        *options, "--output-file", str(tmp_path / "out.csv")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]


@pytest.mark.parametrize("model,kind", CASES)
@pytest.mark.parametrize("value", ["nan", "inf"])
@pytest.mark.parametrize("logging", [False, True])
def test_a_non_finite_input_is_an_error_never_a_crash(model, kind, value, logging):
    out = child(project(model, kind), "bad_input", value, *(["logging"] if logging else []))
    statuses = [s for _, s in out["results"]]
    init = 3 if kind == "fmi3" else 4             # the calls up to and including the first doStep
    assert statuses == ["ok"] * init + ["ok", 3, 3, 3, "ok"] + ["ok"] * init, out["results"]
    errors = [m for s, _, m in out["messages"] if s == 3]
    assert f"input {FIRST_INPUT[model]} = {value} is invalid: must be a finite number" in errors[0]
    assert all(s != 4 for s, _, _ in out["messages"])


@pytest.mark.parametrize("model,kind", CASES)
def test_calls_in_the_wrong_state_are_refused(model, kind):
    out = child(project(model, kind), "wrong_order")
    got = dict(out["results"])
    for call in fmi_child.REFUSED:
        assert got[call] == 3, call
    assert got["reset"] == "ok"
    assert all(s == 3 for s, _, _ in out["messages"] if s >= 3)


@pytest.mark.parametrize("model", MODELS)
def test_a_hundred_instances_in_one_process(model):
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave
    path = project(model, "fmi2")
    md = read_model_description(str(path))
    unzip = extract(str(path))
    out = []
    instances = []
    for k in range(100):
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=model, instanceName=f"i{k}")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        instances.append(fmu)
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    for n in range(20):
        for fmu in instances:
            fmu.doStep(0.1 * n, 0.1)
    for fmu in instances:
        out.append(fmu.getReal(outputs))
        fmu.terminate()
        fmu.freeInstance()
    assert all(o == out[0] for o in out)   # the same start: the same bits, whatever the others did
    assert np.all(np.isfinite(out[0]))


@pytest.mark.parametrize("model", MODELS)
def test_fmi2_fmi3_and_the_python_flavour_give_the_same_bits(model):
    runs = {k: simulate_fmu(str(project(model, k)), stop_time=20.0, output_interval=0.1) for k in KINDS}
    fmi3 = runs["fmi3"]
    for k in ("fmi2", "python"):
        r = runs[k]
        assert np.array_equal(r["time"], fmi3["time"])
        for name in fmi3.dtype.names[1:]:
            a = np.asarray(fmi3[name].tolist(), float).reshape(len(fmi3), -1)
            cols = [c for c in r.dtype.names if c == name or c.startswith(name + "[")]
            b = np.column_stack([np.asarray(r[c], float) for c in cols])
            assert np.array_equal(a, b, equal_nan=False), (k, name)
