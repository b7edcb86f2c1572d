"""Bad SSP and scenario input through the command line: each gives status 1 and ONE stderr
line that names the file (or --set / --stop), the element and what is wrong, and leaves no
output folder (everything is checked before the folder is touched).

The SSP cases alter a copy of build/ssp/CubeSatADCS.ssp (tests/support/reliability_system.py);
the scenario cases write a small CONASAT scenario. An FMU that refuses a value only at
initialisation is the one case that gets an output folder: its summary.json says complete: false.
"""
from __future__ import annotations

import zipfile
from types import SimpleNamespace

import pytest

from support.reliability_system import (SSP, altered_fmu, altered_ssp, cli, in_component,
                                             needs_ssp, one_error_line, replace_once,
                                             scenario_text, summary)

pytestmark = needs_ssp

GYRO_LINK = '<ssd:Connection startElement="sensors" startConnector="gyro_w_B[1]" endElement="adcs_fsw" endConnector="gyro_w_B[1]"/>'
FIELD_LINK = '<ssd:Connection startElement="plant" startConnector="B_B[1]" endElement="sensors" endConnector="B_B[1]"/>'
MODE_REQUEST = '<ssd:Connector name="mode_request" kind="input"><ssc:{type}/></ssd:Connector>'
W_TO_MODE = '<ssd:Connection startElement="plant" startConnector="w_BI_B[1]" endElement="adcs_fsw" endConnector="mode_request"/>'


def _rate_to_mode_request(connector_type):
    """plant.w_BI_B[1] (Real) wired to adcs_fsw.mode_request (an Integer in the FMU), the SSD
    declaring the fsw connector as `connector_type`."""
    def edit(text):
        text = in_component(text, "adcs_fsw", "<ssd:Connectors>",
                            "<ssd:Connectors>" + MODE_REQUEST.format(type=connector_type))
        return replace_once(text, "</ssd:Connections>", W_TO_MODE + "</ssd:Connections>")
    return edit


def _gyro_in_deg_per_s(fmu: bytes) -> bytes:
    """Sensors.fmu declaring its gyro output in deg/s (a replaced vendor FMU, say)."""
    def md(text):
        head, tail = text.split('<ScalarVariable name="gyro_w_B[1]"', 1)
        return head + '<ScalarVariable name="gyro_w_B[1]"' + tail.replace('unit="rad/s"', 'unit="deg/s"', 1)
    return altered_fmu(fmu, md)


def _ssv_with(extra: str):
    return lambda data: replace_once(data.decode(), "</ssv:Parameters>", extra + "</ssv:Parameters>").encode()


# id -> (altered_ssp keyword arguments, words the error line must contain; {ssp} = its path)
SSP_CASES = {
    "missing FMU": (dict(drop=("resources/Sensors.fmu",)),
                    ["{ssp}", "component sensors", "missing resources/Sensors.fmu"]),
    "connection to an undeclared connector": (
        dict(ssd=lambda t: replace_once(t, GYRO_LINK, GYRO_LINK.replace('endConnector="gyro_w_B[1]"',
                                                                        'endConnector="gyro_w_Bx[1]"'))),
        ["{ssp}: SystemStructure.ssd", "connection sensors.gyro_w_B[1] -> adcs_fsw.gyro_w_Bx[1]",
         "element adcs_fsw declares no connector 'gyro_w_Bx[1]'"]),
    "connector the FMU does not have": (
        dict(ssd=lambda t: replace_once(
            in_component(t, "adcs_fsw", 'name="gyro_w_B[1]"', 'name="gyro_w_Bx[1]"'), GYRO_LINK,
            GYRO_LINK.replace('endConnector="gyro_w_B[1]"', 'endConnector="gyro_w_Bx[1]"'))),
        ["{ssp}: SystemStructure.ssd", "adcs_fsw.gyro_w_Bx[1]", "resources/AdcsFsw.fmu has no variable 'gyro_w_Bx[1]'"]),
    "connector types differ": (dict(ssd=_rate_to_mode_request("Integer")),
                               ["{ssp}: SystemStructure.ssd", "plant.w_BI_B[1] -> adcs_fsw.mode_request",
                                "connector types differ (Real -> Integer)"]),
    "FMU variable types differ": (dict(ssd=_rate_to_mode_request("Real")),
                                  ["{ssp}: SystemStructure.ssd", "plant.w_BI_B[1] -> adcs_fsw.mode_request",
                                   "type Real -> Integer"]),
    "connector units differ": (
        dict(ssd=lambda t: replace_once(t, FIELD_LINK, FIELD_LINK.replace('startConnector="B_B[1]"',
                                                                          'startConnector="w_BI_B[1]"'))),
        ["{ssp}: SystemStructure.ssd", "plant.w_BI_B[1] -> sensors.B_B[1]", "connector units differ (rad/s -> T)"]),
    "FMU units differ": (dict(files={"resources/Sensors.fmu": _gyro_in_deg_per_s}),
                         ["{ssp}: SystemStructure.ssd", "sensors.gyro_w_B[1] -> adcs_fsw.gyro_w_B[1]",
                          "resources/Sensors.fmu gives deg/s", "resources/AdcsFsw.fmu expects rad/s"]),
    "truncated SSD": (dict(ssd=lambda t: t[:len(t) // 2]),
                      ["{ssp}: cannot read SystemStructure.ssd", "line"]),
    "SSD against the schema": (dict(ssd=lambda t: replace_once(t, "<ssd:Connections>", "<ssd:Connections><ssd:Bogus/>")),
                               ["{ssp}: cannot read SystemStructure.ssd", "Bogus", "not expected"]),
    "misspelt parameter in a parameter set": (
        dict(files={"CONASAT_sensors.ssv": _ssv_with('<ssv:Parameter name="gyro_perid"><ssv:Real value="0.1"/></ssv:Parameter>')}),
        ["{ssp}", "parameter set CONASAT of component sensors", "declares 'gyro_perid'"]),
    "parameter-set value against the schema": (
        dict(files={"CONASAT_sensors.ssv": lambda d: replace_once(d.decode(), '<ssv:Real value="5.0" unit="deg/h"/>',
                                                                  '<ssv:Real value="five" unit="deg/h"/>').encode()}),
        ["{ssp}: component sensors: cannot read CONASAT_sensors.ssv", "not valid against SystemStructureParameterValues.xsd",
         "'five' is not a valid value"]),
    "parameter-set value of another type than the FMU's": (
        dict(files={"CONASAT_plant.ssv": lambda d: replace_once(
            d.decode(), '<ssv:Parameter name="n_wheels">\n      <ssv:Integer value="3"/>',
            '<ssv:Parameter name="n_wheels">\n      <ssv:Real value="2.5"/>').encode()}),
        ["{ssp}: parameter set CONASAT", "n_wheels is Integer: cannot read '2.5'"]),
    "parameter mapping": (dict(ssd=lambda t: replace_once(t, '<ssd:ParameterBinding source="CONASAT_plant.ssv"/>',
                                                          '<ssd:ParameterBinding source="CONASAT_plant.ssv">'
                                                          '<ssd:ParameterMapping source="map.ssm"/></ssd:ParameterBinding>')),
                          ["{ssp}: component plant: parameter mappings are not supported"]),
    "parameter binding of the system": (
        dict(ssd=lambda t: replace_once(t, "<ssd:Elements>", '<ssd:ParameterBindings><ssd:ParameterBinding '
                                        'source="CONASAT_plant.ssv"/></ssd:ParameterBindings><ssd:Elements>')),
        ["{ssp}: system CubeSatADCS: parameter bindings of the system itself are not supported"]),
    "FMU that is not a zip": (dict(files={"resources/Sensors.fmu": lambda _: b"not a zip"}),
                              ["{ssp}: component sensors", "resources/Sensors.fmu has no readable modelDescription"]),
    "entry escaping the extraction folder": (dict(), ["unsafe archive {ssp}", "entry '../escaped.txt'", "escapes"]),
    "not a zip": (None, ["{ssp}: cannot read SystemStructure.ssd"]),
    "no such file": (None, ["{ssp} is missing"]),
}


@pytest.fixture(scope="module")
def bad_ssps(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bad_ssp")
    out = {}
    for k, (case, (kwargs, _)) in enumerate(SSP_CASES.items()):
        if kwargs is not None:
            out[case] = altered_ssp(folder / f"case{k}.ssp", **kwargs)
    with zipfile.ZipFile(out["entry escaping the extraction folder"], "a") as z:
        z.writestr("../escaped.txt", "x")
    out["not a zip"] = folder / "not_a_zip.ssp"
    out["not a zip"].write_text("SystemStructure.ssd is not in here")
    out["no such file"] = folder / "missing.ssp"
    return out


@pytest.mark.parametrize("case", list(SSP_CASES))
def test_bad_ssp(case, bad_ssps, capsys, tmp_path):
    ssp = bad_ssps[case]
    out = tmp_path / "out"
    rc, _, err = cli(capsys, "run", "conasat-nominal", "--stop", "1", "--ssp", ssp, "--out", out,
                     "--quiet", "--no-plots")
    one_error_line(rc, err, *(w.format(ssp=ssp) for w in SSP_CASES[case][1]))
    assert not out.exists()
    assert not (tmp_path.parent / "escaped.txt").exists()


def test_the_unaltered_copy_runs(capsys, tmp_path):
    """The alterations above are the only difference: the plain copy runs."""
    ssp = altered_ssp(tmp_path / "same.ssp")
    rc, _, err = cli(capsys, "run", "conasat-nominal", "--stop", "1", "--ssp", ssp, "--out",
                     tmp_path / "out", "--quiet", "--no-plots")
    assert rc == 0, err
    assert summary(tmp_path / "out")["complete"] is True


# id -> (scenario TOML lines or a scenario name, extra arguments, words; {file} = the TOML path)
SCENARIO_CASES = {
    "unknown scenario name": ("no-such-scenario", [], ["unknown scenario 'no-such-scenario'", "conasat-nominal"]),
    "malformed TOML": (["[master", "step = 0.1"], [], ["{file}", "line 4"]),
    "unknown top-level key": (["stop = 3.0"], [], ["{file}", "unknown keys ['stop']"]),
    "unknown parameter in the scenario": (['[parameters]', '"plant.no_such" = 1.0'], [],
                                          ["{file}: [parameters] plant.no_such", "unknown variable plant.no_such",
                                           "resources/Plant.fmu has no variable 'no_such'"]),
    "unknown component in the scenario": (['[parameters]', '"rocket.thrust" = 1.0'], [],
                                          ["{file}: [parameters] rocket.thrust", "unknown component 'rocket'"]),
    "unknown variable in --set": ([], ["--set", "adcs_fsw.no_such=1"],
                                  ["--set adcs_fsw.no_such=1", "unknown variable adcs_fsw.no_such", "resources/AdcsFsw.fmu"]),
    "output in --set": ([], ["--set", "plant.w_BI_B[1]=0"], ["--set plant.w_BI_B[1]=0", "is an output"]),
    "wrong vector length": (['[parameters]', '"plant.att0_euler_deg" = [1.0, 2.0]'], [],
                            ["{file}: [parameters] plant.att0_euler_deg", "has 3 elements; got 2"]),
    "Real where an Integer goes": (['[parameters]', '"plant.n_wheels" = 2.5'], [],
                                   ["{file}: [parameters] plant.n_wheels", "is Integer: 2.5"]),
    "NaN parameter": (['[parameters]', '"plant.orbit_e" = nan'], [],
                      ["{file}: [parameters] plant.orbit_e", "is Real: nan is not a finite number"]),
    "NaN in an event": (['[[events]]', 'time = 1.0', 'set = { "sensors.gyro_fault" = nan }'], [],
                        ["{file}: [[events]]", "sensors.gyro_fault is Integer: nan is not an integer"]),
    "event on a connected input": (['[[events]]', 'time = 1.0', 'set = { "plant.tau_w_cmd[1]" = 0.0 }'], [],
                                   ["{file}: [[events]]", "plant.tau_w_cmd[1]", "which a connection feeds"]),
    "zero step": (["[master]", "step = 0.0"], [], ["{file}", "master.step = 0.0 s: the step must be positive"]),
    "negative step": (["[master]", "step = -0.1"], [], ["{file}", "master.step = -0.1 s: the step must be positive"]),
    "NaN step": (["[master]", "step = nan"], [], ["{file}", "master.step = nan s: the step must be positive and finite"]),
    "NaN start time": (["start_time = nan"], [], ["{file}: stop_time = 2.0", "the start time nan s is not a finite number"]),
    "step as text": (["[master]", 'step = "fast"'], [], ["{file}", "could not convert string to float: 'fast'"]),
    "stop before start": (["start_time = 10.0"], [], ["{file}: stop_time = 2.0", "the stop time is not after the start time 10 s"]),
    "--stop before start": ([], ["--stop", "-5"], ["{file}: --stop -5", "the stop time is not after the start time 0 s"]),
    "--stop 0": ([], ["--stop", "0"], ["{file}: --stop 0", "the stop time is not after the start time 0 s"]),
    "--stop inf": ([], ["--stop", "inf"], ["{file}: --stop inf", "the stop time must be a finite number of seconds"]),
    "--stop=-inf": ([], ["--stop=-inf"], ["{file}: --stop -inf", "must be a finite number"]),
    "--stop nan": ([], ["--stop", "nan"], ["{file}: --stop nan", "must be a finite number"]),
    "--stop beyond 2^53 steps": ([], ["--stop", "1e300"], ["{file}: --stop 1e+300", "1e+301 steps of 0.1 s, more than 2^53"]),
    "stop not on the step grid": ([], ["--stop", "1.05"], ["{file}", "is not a whole number of 0.1 s steps"]),
    "gyro period between steps": (["[master]", "step = 0.3"], ["--stop", "3"],
                                  ["{file}", "sensors.gyro_period = 0.1 s (the FMU's default)",
                                   "not a whole multiple of the sensors communication step 0.3 s (master step 0.3 s x 1)"]),
    "flight-software period between its steps": (
        ["[master]", "multiples = { adcs_fsw = 3 }"], ["--stop", "3"],
        ["{file}", "adcs_fsw.fsw_period = 0.1 s", "adcs_fsw communication step 0.3 s (master step 0.1 s x 3)"]),
    "period set by --set": ([], ["--set", "adcs_fsw.fsw_period=0.25"],
                            ["{file}", "adcs_fsw.fsw_period = 0.25 s (set by the scenario or --set)", "0.1 s"]),
    "step shorter than the plant's sub-step": (
        ["[master]", "step = 0.025"], [],
        ["{file}", "the plant communication step 0.025 s", "whole multiple of plant.integrator_step = 0.05 s"]),
    "infinite record interval": (["[record]", "interval = inf"], [], ["{file}", "record.interval = inf s", "positive and finite"]),
    "record interval off the step": (["[record]", "interval = 0.25"], [],
                                     ["{file}", "record interval 0.25 s is not a multiple of the step 0.1 s"]),
    "unknown record signal": (["[record]", 'signals = ["plant.no_signal"]'], [],
                              ["{file}", "unknown variable plant.no_signal"]),
    "unknown KPI": (["[kpis.happiness]"], [], ["{file}", "unknown KPI 'happiness'"]),
    "unknown parameter set": ([], ["--parameter-set", "Sputnik"],
                              ["{file}", "unknown parameter set 'Sputnik'", "binds CONASAT, Goliat"]),
}


@pytest.mark.parametrize("case", list(SCENARIO_CASES))
def test_bad_scenario(case, capsys, tmp_path):
    lines, args, words = SCENARIO_CASES[case]
    if isinstance(lines, str):
        scenario = lines
    else:
        scenario = tmp_path / "scenario.toml"
        scenario.write_text(scenario_text(*lines) + "\n")
    out = tmp_path / "out"
    rc, _, err = cli(capsys, "run", scenario, "--ssp", SSP, "--out", out, "--quiet", "--no-plots", *args)
    one_error_line(rc, err, *(w.format(file=scenario) for w in words))
    assert not out.exists()


@pytest.mark.parametrize("stop", ["inf", "nan", "-inf"])
def test_non_finite_stop_time_in_the_file(stop, capsys, tmp_path):
    scenario = tmp_path / "scenario.toml"
    scenario.write_text(scenario_text().replace("stop_time = 2.0", f"stop_time = {stop}") + "\n")
    rc, _, err = cli(capsys, "run", scenario, "--ssp", SSP, "--out", tmp_path / "out", "--quiet")
    one_error_line(rc, err, f"{scenario}: stop_time = {stop}", "must be a finite number of seconds")
    assert not (tmp_path / "out").exists()


def _free_space(monkeypatch, free: int):
    from orchestration.ssp import preflight
    monkeypatch.setattr(preflight.shutil, "disk_usage",
                        lambda path: SimpleNamespace(total=10**12, used=10**12 - free, free=free))


def test_a_recording_that_would_not_fit_on_the_disk_is_refused_before_the_run(monkeypatch, capsys, tmp_path):
    """18000 rows of 90 columns at ~1.4 kB a row: about 26 MB, more than 10 MB free. The message
    gives the estimate; the folder is not touched (an earlier run's files stay)."""
    _free_space(monkeypatch, 10_000_000)
    out = tmp_path / "out"
    out.mkdir()
    (out / "signals.csv").write_text("an earlier run\n")
    rc, _, err = cli(capsys, "run", "conasat-nominal", "--stop", "18000", "--ssp", SSP, "--out", out, "--quiet")
    line = one_error_line(rc, err, "conasat-nominal.toml: --stop 18000", "signals.csv (18000 rows of 90 columns)",
                          "would take about 2", " MB, more than the 10 MB free in", str(out), "--no-disk-check")
    estimate = float(line.split("would take about ")[1].split(" MB")[0])
    assert 23.0 < estimate < 29.0, line
    assert (out / "signals.csv").read_text() == "an earlier run\n" and not (out / "summary.json").exists()


def test_no_disk_check_runs_anyway(monkeypatch, capsys, tmp_path):
    _free_space(monkeypatch, 100)
    args = ("run", "conasat-nominal", "--stop", "2", "--ssp", SSP, "--quiet", "--no-plots")
    rc, _, err = cli(capsys, *args, "--out", tmp_path / "refused")
    one_error_line(rc, err, "signals.csv (2 rows of 90 columns)", "more than the 100 B free")
    rc, _, err = cli(capsys, *args, "--out", tmp_path / "out", "--no-disk-check")
    assert rc == 0, err
    assert summary(tmp_path / "out")["complete"] is True


def test_output_folder_that_is_a_file(capsys, tmp_path):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    rc, _, err = cli(capsys, "run", "conasat-nominal", "--stop", "1", "--ssp", SSP, "--out", target,
                     "--quiet", "--no-plots")
    one_error_line(rc, err, "File exists", str(target))
    assert target.read_text() == "not a folder"


def test_value_an_fmu_refuses_at_initialisation(capsys, tmp_path):
    """orbit_e = 1.5 is a finite Real, so only the plant can refuse it: the run has begun, and its
    folder holds an incomplete summary, nothing that looks complete."""
    out = tmp_path / "out"
    rc, _, err = cli(capsys, "run", "conasat-nominal", "--ssp", SSP, "--out", out, "--quiet",
                     "--set", "plant.orbit_e=1.5")
    one_error_line(rc, err, "plant failed at t = 0 s", "fmi2ExitInitializationMode", "orbit_e = 1.5")
    s = summary(out)
    assert s["complete"] is False and "orbit_e = 1.5" in s["error"] and s["reached_time"] == 0.0
    assert (out / "signals.csv").read_text().count("\n") == 1   # the header only
