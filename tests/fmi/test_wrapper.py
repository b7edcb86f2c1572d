"""The FMI wrapper (fmus/fmi) on the test model (tests/support/fmi_model), as FMI 2.0, FMI 3.0 and the
Python flavour: what every FMU of the project must do whatever its model. The project's own
FMUs go through the same checks in tests/fmi/test_compliance.py."""
from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from fmus import build
from fmus.python.build import python_fmu
from support import fmi_builds, fmi_child

KINDS = ("fmi2", "fmi3", "python")
U = [1.0, 2.0, 3.0]


@pytest.fixture(scope="module")
def fmus():
    return fmi_builds.counter()


def child(fmu: Path, *args) -> dict:
    return fmi_child.run(fmu, *args, timeout=120)


def start_values(kind: str) -> dict:
    return {"u": U} if kind == "fmi3" else {f"u[{i + 1}]": x for i, x in enumerate(U)}


@pytest.mark.parametrize("kind", KINDS)
def test_validates(fmus, kind):
    # validate_fmu reads the modelDescription against the FMI 2.0 / 3.0 XSD first
    assert validate_fmu(str(fmus[kind])) == []


@pytest.mark.parametrize("kind", KINDS)
def test_host_defaults_give_the_analytic_integral(fmus, kind):
    """fmpy's defaults (logging off, the DefaultExperiment: 100 s at 0.1 s): x = gain u t."""
    r = simulate_fmu(str(fmus[kind]), start_values=start_values(kind))
    assert r["time"][-1] == 100.0 and len(r) == 1001
    x = np.array(r["x"][-1]) if kind == "fmi3" else np.array([r[f"x[{i}]"][-1] for i in (1, 2, 3)])
    np.testing.assert_allclose(x, 2.0 * np.array(U) * 100.0, rtol=1e-12)
    assert r["count"][-1] == 1000


def test_the_three_flavours_give_the_same_bits(fmus):
    runs = {k: simulate_fmu(str(fmus[k]), start_values=start_values(k), stop_time=7.3, output_interval=0.1)
            for k in KINDS}
    fmi3 = np.array(runs["fmi3"]["x"].tolist())
    for k in ("fmi2", "python"):
        x = np.column_stack([runs[k][f"x[{i}]"] for i in (1, 2, 3)])
        assert np.array_equal(x, fmi3)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
@pytest.mark.parametrize("logging", [False, True])
def test_a_non_finite_input_is_an_error_never_a_crash(fmus, kind, value, logging):
    out = child(fmus[kind], "bad_input", value, *(["logging"] if logging else []))
    statuses = [s for _, s in out["results"]]
    assert statuses == ["ok"] * (3 if kind == "fmi3" else 4) + ["ok", 3, 3, 3, "ok"] + ["ok"] * (
        3 if kind == "fmi3" else 4)
    errors = [m for s, _, m in out["messages"] if s == 3]
    assert f"input u = {value} is invalid: must be a finite number" in errors[0]
    assert all(s != 4 for s, _, _ in out["messages"])


@pytest.mark.parametrize("kind", KINDS)
def test_calls_in_the_wrong_state_are_refused_with_a_message(fmus, kind):
    out = child(fmus[kind], "wrong_order")
    got = dict(out["results"])
    for call in fmi_child.REFUSED:
        assert got[call] == 3, call
    assert got["reset"] == "ok"
    text = " | ".join(m for _, _, m in out["messages"])
    if kind != "python":   # pythonfmu retires an instance after any error: the loader says so instead
        for phrase in ("doStep is not allowed in instantiated", "parameter gain is fixed", "x[1] is an output",
                       "value reference 1000000 does not exist", "step size -0.1 s must be a finite number > 0",
                       "doStep at t = 5.0 s but the instance is at t = 0.0 s", "not allowed in terminated"):
            assert phrase in text, phrase


def _open(path: Path, name: str = "x"):
    md = read_model_description(str(path))
    unzip = extract(str(path))
    cls = FMU3Slave if md.fmiVersion == "3.0" else FMU2Slave
    fmu = cls(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    fmu.instantiate()
    if md.fmiVersion == "3.0":
        fmu.enterInitializationMode(startTime=0.0)
    else:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return md, fmu, vr


def _set_u(md, fmu, vr, u):
    if md.fmiVersion == "3.0":
        fmu.setFloat64([vr["u"]], list(u))
    else:
        fmu.setReal([vr[f"u[{i}]"] for i in (1, 2, 3)], list(u))


def _x(md, fmu, vr):
    if md.fmiVersion == "3.0":
        return fmu.getFloat64([vr["x"]], nValues=3)
    return fmu.getReal([vr[f"x[{i}]"] for i in (1, 2, 3)])


@pytest.mark.parametrize("kind", KINDS)
def test_fmu_state_round_trip_and_serialisation(fmus, kind):
    md, a, vr = _open(fmus[kind], "a")
    _set_u(md, a, vr, U)
    a.exitInitializationMode()
    t = 0.0
    for _ in range(5):
        a.doStep(t, 0.1)
        t += 0.1
    state = a.getFMUState() if kind == "fmi3" else a.getFMUstate()
    ser = a.serializeFMUState(state) if kind == "fmi3" else a.serializeFMUstate(state)
    t0 = t

    def run(fmu, t):
        _set_u(md, fmu, vr, [0.5, -1.0, 4.0])
        out = []
        for _ in range(5):
            fmu.doStep(t, 0.1)
            t += 0.1
            out.append(_x(md, fmu, vr))
        return out

    first = run(a, t0)
    (a.setFMUState if kind == "fmi3" else a.setFMUstate)(state)
    assert run(a, t0) == first
    _, b, _ = _open(fmus[kind], "b")
    restored = b.deserializeFMUState(ser) if kind == "fmi3" else b.deSerializeFMUstate(ser)
    (b.setFMUState if kind == "fmi3" else b.setFMUstate)(restored)
    assert run(b, t0) == first
    for fmu in (a, b):
        fmu.terminate()
        fmu.freeInstance()


@pytest.mark.parametrize("kind", ["fmi2", "fmi3"])
def test_a_foreign_or_cut_state_is_refused_and_what_fmi3_leaves_out_is_an_error(fmus, kind):
    out = child(fmus[kind], "bad_state")
    got = dict(out["results"])
    assert got["deserialize cut short"] == 3 and got["deserialize another build"] == 3
    assert got["doStep"] == got["restore"] == got["doStep after restore"] == "ok"
    errors = [m for s, _, m in out["messages"] if s == 3]
    assert any("state" in m for m in errors), errors
    if kind == "fmi3":
        assert got["enterEventMode"] == 3 and got["getDirectionalDerivative"] == 3
        assert any("event mode is not provided" in m for m in errors), errors
        assert any("fmi3GetDirectionalDerivative is not provided" in m for m in errors), errors


@pytest.mark.parametrize("kind", ["fmi2", "fmi3"])
def test_a_hundred_instances_in_one_process(fmus, kind):
    instances = []
    for k in range(100):
        md, fmu, vr = _open(fmus[kind], f"i{k}")
        _set_u(md, fmu, vr, [k, -k, 0.5 * k])
        fmu.exitInitializationMode()
        instances.append((md, fmu, vr))
    for n in range(10):
        for _, fmu, _ in instances:
            fmu.doStep(0.1 * n, 0.1)
    for k, (md, fmu, vr) in enumerate(instances):
        np.testing.assert_allclose(_x(md, fmu, vr), [2.0 * k, -2.0 * k, 1.0 * k], rtol=1e-12)
        fmu.freeInstance()


@pytest.mark.parametrize("kind", ["fmi2", "python"])
def test_events_are_logged_only_when_asked_for(fmus, kind):
    """x_1 = 2 u_1 t passes the limit 1 once, at t = 0.6 s (a child process: fmpy keeps one logger
    per process, which a test must not replace)."""
    def events(logging):
        out = child(fmus[kind], "steps", "10", "u[1]=1.0", "limit=1", *(["logging"] if logging else []))
        assert [s for _, s in out["results"]] == ["ok"] * 13
        return [m for _, c, m in out["messages"] if c == "logEvents"]
    assert events(True) == ["child: x exceeds the limit 1 at t = 0.6 s"]
    assert events(False) == []


def test_a_parameter_out_of_range_is_named_at_initialisation(fmus):
    with pytest.raises(FMICallException) as err:
        simulate_fmu(str(fmus["fmi2"]), start_values={"K[1,2]": 0.5}, stop_time=1.0)
    assert err.value.status == 3


def test_the_build_is_reproducible(tmp_path):
    a = build.native_fmu(fmi_builds.COUNTER, 2, tmp_path / "a")
    b = build.native_fmu(fmi_builds.COUNTER, 2, tmp_path / "b")
    assert a.read_bytes() == b.read_bytes()
    c = python_fmu(fmi_builds.COUNTER, tmp_path / "c")
    d = python_fmu(fmi_builds.COUNTER, tmp_path / "d")
    assert c.read_bytes() == d.read_bytes()


def test_native_fmus_carry_both_platforms_and_their_sources(fmus):
    with zipfile.ZipFile(fmus["fmi2"]) as z:
        names = set(z.namelist())
    assert {"binaries/linux64/Counter.so", "binaries/win64/Counter.dll", "sources/fmi2.c", "sources/vars.c",
            "sources/counter.c", "sources/model.h", "modelDescription.xml", "documentation/index.html"} <= names
    with zipfile.ZipFile(fmus["fmi3"]) as z:
        names = set(z.namelist())
    assert {"binaries/x86_64-linux/Counter.so", "binaries/x86_64-windows/Counter.dll",
            "sources/buildDescription.xml"} <= names
