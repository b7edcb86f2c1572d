"""Faults during a run, through the command line: an FMU that fails mid-run, Ctrl-C, and a
crash of the run process (kill -9).

  * An FMU failing mid-run (a value it refuses, or a model that overflows), through either
    engine: status 1, one line naming the component, the simulation time and the FMU's own
    log message; summary.json with
    complete: false, the error and the FMU's log; signals.csv with every row recorded before
    the failure, each row whole.
  * Ctrl-C (SIGINT to the run process): status 130, the same incomplete summary, the signals
    up to the step where the run stopped. (The run must not report an FMU failure: pythonfmu
    runs the FMUs' Python in the host's interpreter, where a KeyboardInterrupt raised inside a
    doStep came back as that FMU's fmi2Fatal.)
  * kill -9 mid-run: summary.json (written first, renamed into place) says complete: false;
    the streamed signals are under signals.csv.part, and no signals.csv or report.html of an
    earlier run is left in the folder.
"""
from __future__ import annotations

import json
import signal

import pytest

from support.reliability_system import (SSP, cli, needs_ssp, one_error_line, read_rows,
                                             scenario_text, start_cli, summary, wait_for_rows)

pytestmark = needs_ssp
RECORD = ["[record]", "interval = 0.1"]

# id -> (scenario lines, extra arguments, failure time, words of the error line)
FAULTS = {
    "sensor output overflows (noise increase x 1e307)": (
        ['[parameters]', '"adcs_fsw.mode_initial" = 2', '"sensors.tach_noise" = 1e3',
         '"sensors.tach_fault_noise_factor" = 1e307',
         '[[events]]', 'time = 5.0', 'set = { "sensors.tach_fault" = 4 }', *RECORD], [], 5.0,
        ["sensors failed at t = 5 s", "fmi2DoStep", "output tach_w_wheel = ", "inf is not finite"]),
    "flight software refuses a GNSS fix 1e12 m away": (
        ['[parameters]', '"adcs_fsw.mode_initial" = 2', '"sensors.gnss_fault_bias" = 1e12',
         '[[events]]', 'time = 5.0', 'set = { "sensors.gnss_fault" = 3 }', *RECORD], [], 5.0,
        ["adcs_fsw failed at t = 5 s", "fmi2DoStep", "input gnss_r_I", "within 1e+09 m"]),
    "flight software refuses telecommand 7": (
        ['[[events]]', 'time = 3.0', 'set = { "adcs_fsw.mode_request" = 7 }', *RECORD], [], 3.0,
        ["adcs_fsw failed at t = 3 s", "fmi2DoStep", "mode_request = 7"]),
    "plant diverges (RK4 past its stability limit at 1700-5100 rpm)": (
        ['[parameters]', '"adcs_fsw.mode_initial" = 0', '"plant.w0_BI_B_rpm" = [1700.0, 3400.0, 5100.0]',
         '[inputs]', '"adcs_fsw.mode_request" = 0', *RECORD], [], 0.1,
        ["plant failed at t = 0.1 s", "fmi2DoStep", "diverged"]),
}


@pytest.mark.parametrize("engine", ("fmi", "inprocess"))   # in-process: the C loop's hand-backs
@pytest.mark.parametrize("case", list(FAULTS))
def test_fmu_failing_mid_run(case, engine, capsys, tmp_path):
    lines, args, t_fail, words = FAULTS[case]
    scenario = tmp_path / "fault.toml"
    scenario.write_text(scenario_text(*lines, stop_time=10.0) + "\n")
    out = tmp_path / "out"
    rc, stdout, err = cli(capsys, "run", scenario, "--ssp", SSP, "--out", out, "--quiet", "--no-plots",
                          "--engine", engine, *args)
    line = one_error_line(rc, err, *words)
    assert stdout == ""
    s = summary(out)
    assert s["complete"] is False and s["error"] == line
    assert s["reached_time"] == pytest.approx(t_fail, abs=1e-9)
    assert s["error_log"] and words[-1] in s["error_log"][0]     # the FMU's own message, kept
    header, rows = read_rows(out / "signals.csv")
    assert not (out / "signals.csv.part").exists()
    times = [float(r[0]) for r in rows]
    # the row of t_n is taken after the sensors and the flight software stepped at t_n, before the plant
    last = t_fail if words[0].startswith("plant") else t_fail - 0.1
    assert len(times) == round(last / 0.1) + 1 and times[-1] == pytest.approx(last, abs=1e-9)


def _long_scenario(tmp_path):
    # long enough (about 15 s alone) that the interrupt still comes mid-run on a loaded machine
    path = tmp_path / "long.toml"
    path.write_text(scenario_text('[parameters]', '"adcs_fsw.mode_initial" = 2', *RECORD, stop_time=200000.0) + "\n")
    return path


def test_ctrl_c_keeps_the_results_and_exits_130(tmp_path):
    out = tmp_path / "out"
    proc = start_cli("run", _long_scenario(tmp_path), "--ssp", SSP, "--out", out, "--quiet", "--no-plots")
    try:
        wait_for_rows(out / "signals.csv.part", 1001, proc)     # a flush of 1000 rows on disk
        proc.send_signal(signal.SIGINT)
        stdout, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert err.strip().splitlines() == ["adcs-cosim: interrupted"] and stdout == ""
    s = summary(out)
    t = s["reached_time"]
    assert s["complete"] is False and s["error"] == f"interrupted at t = {t:g} s" and 100.0 <= t < 3000.0
    _, rows = read_rows(out / "signals.csv")
    assert not (out / "signals.csv.part").exists()
    assert len(rows) == round(t / 0.1) + 1 and float(rows[-1][0]) == pytest.approx(t, abs=1e-9)


def _kill_mid_run(tmp_path, out):
    proc = start_cli("run", _long_scenario(tmp_path), "--ssp", SSP, "--out", out, "--quiet", "--no-plots")
    try:
        wait_for_rows(out / "signals.csv.part", 1001, proc)
    finally:
        proc.kill()   # SIGKILL: no handler, no cleanup
        proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL


def _check_killed(out):
    s = summary(out)     # whole JSON: it was written to a temporary name and renamed
    assert s["complete"] is False and "has not finished" in s["error"]
    assert not (out / "signals.csv").exists() and not (out / "report.html").exists()
    lines = (out / "signals.csv.part").read_text().split("\n")
    header = lines[0].split(",")
    whole = [ln for ln in lines[1:-1]]     # the text after the last newline may be cut anywhere
    assert len(whole) >= 1000 and all(len(ln.split(",")) == len(header) for ln in whole)


def test_kill_9_leaves_an_incomplete_summary(tmp_path):
    out = tmp_path / "out"
    _kill_mid_run(tmp_path, out)
    _check_killed(out)


def test_kill_9_after_a_complete_run_leaves_nothing_that_looks_complete(capsys, tmp_path):
    out = tmp_path / "out"
    rc, _, err = cli(capsys, "run", "conasat-nominal", "--stop", "3", "--ssp", SSP, "--out", out, "--quiet")
    assert rc == 0, err
    before = summary(out)
    assert before["complete"] is True and (out / "signals.csv").exists() and (out / "report.html").exists()
    _kill_mid_run(tmp_path, out)
    _check_killed(out)
    assert json.loads((out / "summary.json").read_text())["scenario"] == "reliability-test"
