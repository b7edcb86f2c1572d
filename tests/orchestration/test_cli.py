"""The adcs-cosim command line: its commands and its one-line error messages."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from orchestration import cli

from orchestration.ssp import generate as ssp_gen
from orchestration.ssp.package import FMU_DIR, build_ssp
from support.builds import needs_fmus

FAULTS = [f"conasat-{s}-{k}" for s in ("css", "gyro", "mag") for k in ("bias", "noise", "stuck", "zero")]
SCENARIOS = ["conasat-acquisition", *FAULTS, "conasat-nominal", "conasat-wheel-degraded", "conasat-wheel-failure-tc",
             "conasat-wheel-failure", "conasat-wheel-stuck", "goliat-case1", "goliat-case2"]


@pytest.fixture(scope="module")
def ssp(tmp_path_factory):
    return build_ssp(tmp_path_factory.mktemp("ssp") / "CubeSatADCS.ssp")


def _run(capsys, *argv):
    rc = cli.main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def _one_line_error(rc, err, *words):
    assert rc == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("adcs-cosim: error: "), err
    for w in words:
        assert w in lines[0], (w, lines[0])


def test_list(capsys):
    rc, out, _ = _run(capsys, "list")
    assert rc == 0
    rows = [line.split()[0] for line in out.splitlines()[2:]]
    assert rows == SCENARIOS
    assert "Goliat" in out and "36000 s" in out


def test_the_console_script_is_installed():
    exe = Path(sys.executable).with_name("adcs-cosim")
    res = subprocess.run([str(exe), "list"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and "conasat-nominal" in res.stdout
    res = subprocess.run([str(exe), "run"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and "scenario" in res.stderr   # argparse usage error


def test_unknown_scenario(capsys):
    rc, _, err = _run(capsys, "run", "no-such-scenario")
    _one_line_error(rc, err, "unknown scenario 'no-such-scenario'", "conasat-nominal")


def test_malformed_set(capsys):
    rc, _, err = _run(capsys, "run", "goliat-case1", "--set", "plant.n_wheels")
    _one_line_error(rc, err, "expected component.variable=value")


def test_inspect_errors(capsys, tmp_path):
    rc, _, err = _run(capsys, "inspect", str(tmp_path / "missing.fmu"))
    _one_line_error(rc, err, "does not exist")
    (tmp_path / "notes.txt").write_text("x")
    rc, _, err = _run(capsys, "inspect", str(tmp_path / "notes.txt"))
    _one_line_error(rc, err, "expected an .fmu or .ssp file")
    (tmp_path / "broken.fmu").write_text("not a zip")
    rc, _, err = _run(capsys, "inspect", str(tmp_path / "broken.fmu"))
    _one_line_error(rc, err, "cannot read the modelDescription")


@needs_fmus
def test_inspect_fmu(capsys):
    rc, out, _ = _run(capsys, "inspect", str(FMU_DIR / "Plant.fmu"))
    assert rc == 0
    assert out.startswith("Plant: FMI 2.0 co-simulation")
    rows = {line.split()[0]: line.split()[1:4] for line in out.splitlines()[3:] if line.strip()}
    assert rows["w_BI_B[1..3]"] == ["output", "Real", "rad/s"]
    assert rows["J_B[1..3,1..3]"] == ["parameter", "Real", "kg.m2"]
    assert rows["wheel_failed[1..4]"][:2] == ["input", "Boolean"]


@needs_fmus
def test_inspect_ssp(capsys, ssp):
    rc, out, _ = _run(capsys, "inspect", str(ssp))
    assert rc == 0
    assert "component plant: resources/Plant.fmu" in out
    assert f"{sum(len(l.scalars()) for l in ssp_gen.links())} connections:" in out
    assert any(line.split() == ["plant", "q_BI[1..4]", "->", "sensors", "q_BI[1..4]"]
               for line in out.splitlines())
    assert "parameter sets: CONASAT" in out and "Goliat" in out


@needs_fmus
@pytest.mark.parametrize("setting, words", [
    ("adcs_fsw.no_such=1", ["unknown variable adcs_fsw.no_such", "AdcsFsw.fmu"]),
    ("rocket.x=1", ["unknown component 'rocket'"]),
    ("plant.n_wheels=2.5", ["plant.n_wheels is Integer", "2.5"]),
    ("plant.j2_on=maybe", ["plant.j2_on is Boolean", "maybe"]),
    ("plant.att0_euler_deg=1,2", ["has 3 elements; got 2"]),
    ("plant.tau_w_cmd[1]=0.001", ["plant.tau_w_cmd[1] is fed by a connection"]),
    ("plant.w_BI_B[1]=0", ["plant.w_BI_B[1] is an output"]),
    ("plant.orbit_e=1.5", ["plant failed at t = 0 s", "fmi2ExitInitializationMode", "orbit_e = 1.5"]),
])
def test_bad_set(capsys, ssp, tmp_path, setting, words):
    rc, _, err = _run(capsys, "run", "goliat-case1", "--ssp", str(ssp), "--out", str(tmp_path),
                      "--set", setting, "--quiet")
    _one_line_error(rc, err, *words)


@needs_fmus
def test_unknown_parameter_set(capsys, ssp, tmp_path):
    rc, _, err = _run(capsys, "run", "goliat-case1", "--ssp", str(ssp), "--parameter-set", "Sputnik",
                      "--out", str(tmp_path), "--quiet")
    _one_line_error(rc, err, "unknown parameter set 'Sputnik'", "CONASAT, Goliat")


@needs_fmus
def test_run(capsys, ssp, tmp_path):
    rc, out, err = _run(capsys, "run", "goliat-case1", "--ssp", str(ssp), "--stop", "2",
                        "--set", "plant.att0_euler_deg=-10,20,5", "--set", "adcs_fsw.pid_kp=0.01",
                        "--out", str(tmp_path), "--no-plots", "--quiet")
    assert rc == 0, err
    assert f"results: {tmp_path}" in out and "us/step" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["complete"] and summary["stop_time"] == 2.0 and summary["parameter_set"] == "Goliat"
    assert summary["overrides"]["adcs_fsw.pid_kp"] == 0.01
    assert [summary["overrides"][f"plant.att0_euler_deg[{k}]"] for k in (1, 2, 3)] == [-10.0, 20.0, 5.0]
    lines = (tmp_path / "signals.csv").read_text().splitlines()
    assert len(lines) == 1 + 20 and lines[0].startswith("time,")


@needs_fmus
def test_fmu_failure_mid_run(capsys, ssp, tmp_path):
    scenario = tmp_path / "bad-telecommand.toml"
    scenario.write_text('\n'.join([
        'name = "bad-telecommand"', 'parameter_set = "CONASAT"', "stop_time = 3.0",
        '[parameters]', '"adcs_fsw.mode_initial" = 2',
        "[[events]]", "time = 1.0", 'set = { "adcs_fsw.mode_request" = 7 }']))
    out_dir = tmp_path / "out"
    rc, _, err = _run(capsys, "run", str(scenario), "--ssp", str(ssp), "--out", str(out_dir), "--quiet")
    _one_line_error(rc, err, "adcs_fsw failed at t = 1 s", "fmi2DoStep", "mode_request = 7")
    summary = json.loads((out_dir / "summary.json").read_text())
    assert summary["complete"] is False and summary["reached_time"] == 1.0
    assert (out_dir / "report.html").exists()      # what was recorded is still reported


def test_build(monkeypatch, tmp_path, capsys):
    """`adcs-cosim build` builds every model's FMUs (here: copies of build/fmus, the build itself is
    fmus/build.py's, tested in tests/fmi/test_wrapper.py) into the SSP package's FMU folder and packs the SSP."""
    import shutil

    import fmus.build
    from orchestration.ssp import package as ssp_package
    monkeypatch.setattr(ssp_package, "FMU_DIR", tmp_path / "fmus")
    monkeypatch.setattr(ssp_package, "SSP_FILE", tmp_path / "ssp" / "CubeSatADCS.ssp")
    built = []

    def fake_build(name, out_dir):
        built.append(name)
        out_dir.mkdir(parents=True, exist_ok=True)
        return [Path(shutil.copyfile(FMU_DIR / f"{name}.fmu", out_dir / f"{name}.fmu"))]
    monkeypatch.setattr(fmus.build, "build", fake_build)
    rc, out, err = _run(capsys, "build")
    assert rc == 0, err
    assert built == ["Plant", "Sensors", "AdcsFsw"]
    assert (tmp_path / "ssp" / "CubeSatADCS.ssp").exists()
    assert sorted(p.name for p in (tmp_path / "fmus").iterdir()) == ["AdcsFsw.fmu", "Plant.fmu", "Sensors.fmu"]


# ---------------------------------------------------------------------------- component names
# The flight software is `adcs_fsw` everywhere; its old name `fsw` is accepted for one release,
# each place it is typed warned about in one line (orchestration/names.py).
def _deprecated(err: str) -> list[str]:
    return [line for line in err.splitlines() if "deprecated" in line]


def _warned(err: str, *places: str) -> None:
    lines = _deprecated(err)
    assert len(lines) == len(places), err
    for line, place in zip(lines, places):
        assert line == f"adcs-cosim: warning: {place}: component name 'fsw' is deprecated, use 'adcs_fsw'"


@needs_fmus
def test_the_old_name_on_the_run_command_line_works_and_warns(capsys, ssp, tmp_path):
    rc, _, err = _run(capsys, "run", "goliat-case1", "--ssp", str(ssp), "--stop", "0.5",
                      "--set", "fsw.pid_kp=0.01", "--replace", f"fsw={FMU_DIR / 'AdcsFsw.fmu'}",
                      "--record-socket", "fsw", "--out", str(tmp_path), "--no-plots", "--quiet")
    assert rc == 0, err
    _warned(err, "--set fsw.pid_kp=0.01", f"--replace fsw={FMU_DIR / 'AdcsFsw.fmu'}", "--record-socket fsw")
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["overrides"]["adcs_fsw.pid_kp"] == 0.01 and list(summary["replaced"]) == ["adcs_fsw"]
    assert "trace_adcs_fsw.parquet" in summary["files"] and (tmp_path / "trace_adcs_fsw.parquet").exists()


@needs_fmus
def test_the_new_name_does_not_warn(capsys, ssp, tmp_path):
    rc, _, err = _run(capsys, "run", "goliat-case1", "--ssp", str(ssp), "--stop", "0.5",
                      "--set", "adcs_fsw.pid_kp=0.01", "--record-socket", "adcs_fsw",
                      "--out", str(tmp_path), "--no-plots", "--quiet")
    assert rc == 0 and _deprecated(err) == [], err
    rc, out, err = _run(capsys, "check-contract", "adcs_fsw", str(FMU_DIR / "AdcsFsw.fmu"), "--no-smoke")
    assert rc == 0 and _deprecated(err) == [] and "adcs_fsw socket" in out, err


@needs_fmus
def test_a_scenario_file_with_the_old_name_works_and_warns_once(capsys, ssp, tmp_path):
    scenario = tmp_path / "old-names.toml"
    scenario.write_text('\n'.join([
        'name = "old-names"', 'parameter_set = "Goliat"', "stop_time = 0.5",
        "[master]", "multiples = { sensors = 1, fsw = 1, plant = 1 }",
        "[parameters]", '"fsw.pid_kp" = 0.01',
        "[inputs]", '"fsw.mode_request" = -1',
        "[[events]]", "time = 0.2", 'set = { "fsw.wheel_failed_tc[1]" = true }',
        "[record]", 'signals = ["fsw.mode"]']))
    rc, _, err = _run(capsys, "run", str(scenario), "--ssp", str(ssp), "--out", str(tmp_path / "out"),
                      "--no-plots", "--quiet")
    assert rc == 0, err
    _warned(err, str(scenario))
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["overrides"]["adcs_fsw.pid_kp"] == 0.01 and summary["multiples"]["adcs_fsw"] == 1
    assert "fsw" not in summary["multiples"] and "adcs_fsw.mode" in [c["name"] for c in summary["columns"]]


@needs_fmus
def test_check_contract_and_test_fmu_take_the_old_name_with_a_warning(capsys, tmp_path):
    rc, out, err = _run(capsys, "check-contract", "fsw", str(FMU_DIR / "AdcsFsw.fmu"), "--no-smoke")
    assert rc == 0 and "adcs_fsw socket" in out, err
    _warned(err, "check-contract")
    rc, _, err = _run(capsys, "test-fmu", "fsw", str(tmp_path / "missing.fmu"))
    _warned(err, "test-fmu")
    assert rc == 1 and f"{tmp_path / 'missing.fmu'} is not a file" in err


@needs_fmus
@pytest.mark.parametrize("argv, words", [
    (["--set", "rocket.x=1"], ["unknown component 'rocket'", "plant, sensors, adcs_fsw"]),
    (["--replace", "rocket=x.fmu"], ["no component 'rocket' to replace", "plant, sensors, adcs_fsw"]),
    (["--record-socket", "rocket"], ["--record-socket rocket: no such component", "plant, sensors, adcs_fsw"]),
])
def test_an_unknown_component_is_still_a_clear_error(capsys, ssp, tmp_path, argv, words):
    rc, _, err = _run(capsys, "run", "goliat-case1", "--ssp", str(ssp), "--out", str(tmp_path), "--quiet", *argv)
    _one_line_error(rc, err, *words)


@pytest.mark.parametrize("command", ["check-contract", "test-fmu"])
def test_an_unknown_component_is_refused_by_the_parser(capsys, command):
    with pytest.raises(SystemExit) as exc:
        cli.main([command, "rocket", "x.fmu"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "invalid choice: 'rocket'" in err and "'adcs_fsw'" in err
    assert _deprecated(err) == []


@needs_fmus
def test_the_python_api_and_the_testbench_take_the_old_name_with_a_warning(capsys, ssp, tmp_path):
    from orchestration.api import run_scenario
    from orchestration.testbench.fmu_asserts import assert_fits_socket
    r = run_scenario("goliat-case1", stop_time=0.2, ssp=ssp, out_dir=tmp_path, plots=False,
                     overrides={"fsw.pid_kp": 0.01})
    assert r.summary["overrides"]["adcs_fsw.pid_kp"] == 0.01
    _warned(capsys.readouterr().err, "run_scenario(overrides=...)")
    assert assert_fits_socket("fsw", FMU_DIR / "AdcsFsw.fmu").component == "adcs_fsw"
    _warned(capsys.readouterr().err, "assert_fits_socket")
    assert assert_fits_socket("adcs_fsw", FMU_DIR / "AdcsFsw.fmu").ok
    assert _deprecated(capsys.readouterr().err) == []
