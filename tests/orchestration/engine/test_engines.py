"""One model, two bindings: the master runs the same system through the FMUs (fmpy, FMI 2.0)
or in-process (each FMU's model core called directly through its adcs_* functions). The loop,
the buses and the sweep order are shared, and the values cross both bindings with the same
conversions, so every recorded output must be bit-identical, and failures must read the same."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from orchestration import cli

from orchestration.api import run_scenario
from orchestration.errors import FmuCallError, ScenarioError
from orchestration.engine.inprocess import InProcessSlave
from orchestration.engine.master import Master
from orchestration.scenario.definition import SWEEP_ORDER, Event, load_scenario
from orchestration.ssp.package import FMU_DIR, build_ssp
from orchestration.ssp.system import ComponentInfo, load_system
from support.builds import needs_fmus

pytestmark = needs_fmus

ENGINES = ("fmi", "inprocess")


@pytest.fixture(scope="module")
def ssp(tmp_path_factory):
    return build_ssp(tmp_path_factory.mktemp("ssp") / "CubeSatADCS.ssp")


@pytest.fixture(scope="module")
def all_outputs(ssp):
    """Every output scalar of every component (Real, Integer and Boolean), by qualified name."""
    with load_system(ssp) as system:
        return [f"{comp}.{name}" for comp, info in system.components.items()
                for name, sv in info.variables.items() if sv.causality == "output"]


def _both(scenario, tmp_path, **kw):
    return {e: run_scenario(scenario, plots=False, out_dir=tmp_path / e, engine=e, **kw) for e in ENGINES}


def _assert_bit_identical(runs):
    fmi, inproc = runs["fmi"], runs["inprocess"]
    assert fmi.complete and inproc.complete
    assert fmi.summary["engine"] == "fmi" and inproc.summary["engine"] == "inprocess"
    # the CSV holds repr() of each double: equal bytes are equal bits, column by column
    assert (fmi.out_dir / "signals.csv").read_bytes() == (inproc.out_dir / "signals.csv").read_bytes()
    a, b = fmi.signals, inproc.signals
    assert a.dtype.names == b.dtype.names
    for name in a.dtype.names:
        assert np.array_equal(a[name], b[name], equal_nan=True), name
    assert fmi.kpis == inproc.kpis


def test_conasat_nominal_600_s_is_bit_identical(ssp, all_outputs, tmp_path):
    """600 s of conasat-nominal, every output of the three FMUs recorded each second, with a
    Boolean event on two components (wheel 3 fails at 300 s) and a sensor outage."""
    sc = load_scenario("conasat-nominal")
    sc.record_signals = all_outputs
    sc.events = [Event(300.0, {"plant.wheel_failed[3]": True, "adcs_fsw.wheel_failed_tc[3]": True}),
                 Event(100.0, {"sensors.gnss_outage": True}, duration=50.0)]
    runs = _both(sc, tmp_path, stop_time=600.0, ssp=ssp)
    _assert_bit_identical(runs)
    s = runs["fmi"].signals
    assert len(s) == 600 and len(s.dtype.names) == 1 + len(all_outputs)
    t = s["time"]  # the events acted: GNSS invalid in its outage only, wheel 3 unpowered after 300 s
    assert np.all(s["sensors.gnss_valid"][(t >= 101) & (t < 150)] == 0) and np.all(s["sensors.gnss_valid"][t < 99] == 1)
    assert np.all(s["plant.tau_wheel[3]"][t > 300.5] == 0.0) and np.any(s["plant.tau_wheel[3]"][t < 300] != 0.0)
    assert [e["applied_at"] for e in runs["inprocess"].summary["events"]] == \
        [e["applied_at"] for e in runs["fmi"].summary["events"]]


def test_goliat_case1_is_bit_identical_at_every_step(ssp, all_outputs, tmp_path):
    sc = load_scenario("goliat-case1")
    sc.record_interval = 0.1
    sc.record_signals = all_outputs
    runs = _both(sc, tmp_path, ssp=ssp)
    _assert_bit_identical(runs)
    assert len(runs["fmi"].signals) == 1000


def test_multi_rate_run_is_bit_identical(ssp, tmp_path):
    """Flight software every 10th step by 1 s: the in-process binding steps it the same way."""
    sc = dataclasses.replace(load_scenario("conasat-nominal"), record_interval=0.1,
                             multiples={"sensors": 1, "adcs_fsw": 10, "plant": 1},
                             record_signals=["adcs_fsw.tau_w_cmd", "adcs_fsw.mode", "plant.w_BI_B"])
    _assert_bit_identical(_both(sc, tmp_path, stop_time=20.0, ssp=ssp, overrides={"adcs_fsw.fsw_period": 1.0}))


def test_jacobi_run_is_bit_identical(ssp, tmp_path):
    sc = dataclasses.replace(load_scenario("goliat-case2"), algorithm="jacobi", kpis={},
                             record_signals=["adcs_fsw.tau_w_cmd", "plant.w_BI_B", "sensors.gyro_w_B"])
    runs = _both(sc, tmp_path, stop_time=20.0, ssp=ssp)
    _assert_bit_identical(runs)
    assert runs["inprocess"].summary["algorithm"] == "jacobi"


def test_a_failure_mid_run_reads_the_same(ssp, tmp_path):
    """An invalid telecommand at 5 s: same component, time, function, status and cause, and
    the same rows kept."""
    sc = load_scenario("conasat-nominal")
    sc.record_signals, sc.kpis = ["adcs_fsw.mode"], {}
    sc.events = [Event(5.0, {"adcs_fsw.mode_request": 9})]
    errors = {}
    for e in ENGINES:
        with pytest.raises(FmuCallError) as info:
            run_scenario(sc, stop_time=10.0, ssp=ssp, plots=False, out_dir=tmp_path / e, engine=e)
        errors[e] = info.value
    a, b = errors["fmi"], errors["inprocess"]
    assert (a.component, a.time, a.function, a.status) == (b.component, b.time, b.function, b.status)
    assert b.status == 3 and str(a) == str(b) and "mode_request" in str(b)
    assert a.messages[0] == b.messages[0]
    assert (tmp_path / "fmi" / "signals.csv").read_bytes() == (tmp_path / "inprocess" / "signals.csv").read_bytes()


def test_a_bad_parameter_reads_the_same(ssp, tmp_path):
    errors = {}
    for e in ENGINES:
        with pytest.raises(FmuCallError) as info:
            run_scenario("goliat-case1", stop_time=1.0, ssp=ssp, plots=False, out_dir=tmp_path / e,
                         engine=e, overrides={"plant.integrator_step": -0.1})
        errors[e] = info.value
    a, b = errors["fmi"], errors["inprocess"]
    assert str(a) == str(b)
    assert b.component == "plant" and b.status == 3 and "fmi2ExitInitializationMode" in b.function
    assert "integrator_step" in str(b) and "-0.1" in str(b) and "> 0 s" in str(b)


def test_values_cross_the_binding_as_through_fmi(ssp):
    """The list calls and the loop's low-level calls (the core's adcs_* functions, with the FMI
    2.0 signatures, on ctypes arrays) read and write the same values: Booleans as 0/1,
    Integers as int, Reals as float."""
    import ctypes
    with load_system(ssp) as system:
        info = system.components["sensors"]
        names = ("gnss_outage", "seed", "gyro_noise_deg_h", "mag_noise_nT")
        vr = [info.variables[n].valueReference for n in names]
        slave = InProcessSlave(info)
        slave.instantiate(lambda status, text: None)
        slave.setBoolean(vr[:1], [1])
        slave.setInteger(vr[1:2], [7])
        slave.setReal(vr[2:], [2, 3.5])
        assert (slave.getBoolean(vr[:1]), slave.getInteger(vr[1:2]), slave.getReal(vr[2:])) == ([1], [7], [2.0, 3.5])
        assert [type(x) for x in slave.getInteger(vr[1:2]) + slave.getReal(vr[2:])] == [int, float, float]
        c, dll = slave.component, slave.dll
        for v, ct, x, set_, get in ((vr[:1], ctypes.c_int, [0], dll.fmi2SetBoolean, dll.fmi2GetBoolean),
                                    (vr[1:2], ctypes.c_int, [9], dll.fmi2SetInteger, dll.fmi2GetInteger),
                                    (vr[2:], ctypes.c_double, [4.0, 5.5], dll.fmi2SetReal, dll.fmi2GetReal)):
            refs = (ctypes.c_uint * len(v))(*v)
            assert set_(c, refs, len(v), (ct * len(v))(*x)) == 0
            out = (ct * len(v))()
            assert get(c, refs, len(v), out) == 0 and list(out) == x
        assert slave.getBoolean(vr[:1]) == [0] and slave.getInteger(vr[1:2]) == [9]


def test_an_fmu_without_a_model_core_cannot_run_in_process(tmp_path):
    """The Python flavour's binary is pythonfmu's (behind our loader): no adcs_* functions."""
    from fmpy import extract, read_model_description
    path = FMU_DIR / "python" / "Sensors.fmu"
    info = ComponentInfo("sensors", "resources/Sensors.fmu", path, extract(str(path), str(tmp_path)),
                         read_model_description(str(path)))
    with pytest.raises(ScenarioError, match="not one of this project's native FMUs.*engine 'fmi'"):
        InProcessSlave(info)


def test_unknown_engine(ssp):
    with load_system(ssp) as system, pytest.raises(ScenarioError, match="unknown engine 'jit'"):
        Master(system, step=0.1, start_time=0.0, stop_time=1.0, order=SWEEP_ORDER, engine="jit")


def test_command_line_engine(capsys, ssp, tmp_path):
    rc = cli.main(["run", "goliat-case1", "--ssp", str(ssp), "--stop", "1", "--engine", "inprocess",
                   "--out", str(tmp_path), "--no-plots", "--quiet"])
    assert rc == 0, capsys.readouterr().err
    assert json.loads((tmp_path / "summary.json").read_text())["engine"] == "inprocess"
