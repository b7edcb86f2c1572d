"""A vendor model swaps in (issue 7): `adcs-cosim run SCENARIO --replace sensors=Vendor.fmu`,
a scenario's `[replace]` table or `run_scenario(replace=...)` puts IdealSensors (the C FMU of
tests/support/vendor/ideal_sensors, built here with tools/build_vendor_fmu.py) into the sensors socket
of the SSP's system, with no change to the plant or the flight software. The contract checker
runs first and refuses a misfit with its report; the parameter set's and the scenario's
values for variables IdealSensors lacks are skipped with one warning line each.

With ideal sensors the conasat-nominal loop points better than with ours (no gyro bias, no
magnetometer bias or noise): after 300 s, measured max 0.25 deg (ours: mean 0.70, max 0.78).
"""
from __future__ import annotations

import dataclasses
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from orchestration.api import run_scenario
from orchestration.errors import ScenarioError, SspError
from orchestration.scenario.definition import load_scenario
from orchestration.ssp.package import SSP_FILE
from orchestration.ssp.swap import ContractRefused
from support import ROOT
from support.vendor_fmu import load_vendor_tool

STOP = 450.0       # s: the slew is over by 65 s, the window is 300 s to the end
SENSOR_SET_NAMES = ("gyro_bias_deg_h", "gyro_noise_deg_h", "mag_bias_nT", "mag_noise_nT")

pytestmark = pytest.mark.skipif(not SSP_FILE.exists(), reason="build/ssp/CubeSatADCS.ssp not built")


@pytest.fixture(scope="module")
def vendor_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("vendor")
    tool = load_vendor_tool()
    tool.build_vendor_fmu(out, "ideal")
    tool.build_vendor_fmu(out, "mismatched")
    return out


@pytest.fixture(scope="module")
def ideal(vendor_dir) -> Path:
    return vendor_dir / "IdealSensors.fmu"


def _scenario():
    sc = dataclasses.replace(load_scenario("conasat-nominal"))
    sc.record_signals = [*sc.record_signals, "sensors.gyro_w_B", "sensors.gnss_r_I", "plant.r_I"]
    sc.kpis = {"pointing": {"threshold_deg": 2.0, "after": 300.0}}
    return sc


@pytest.fixture(scope="module")
def runs(ideal, tmp_path_factory):
    out = {}
    for label, replace in (("ours", {}), ("ideal", {"sensors": ideal})):
        # the paper's determination: our sensors' bias then shows (calibrated, ours point as well)
        out[label] = run_scenario(_scenario(), stop_time=STOP, plots=False, replace=replace,
                                  overrides={"adcs_fsw.mag_cal_on": False, "adcs_fsw.mekf_tuning": 0},
                                  out_dir=tmp_path_factory.mktemp(label))
    return out


def test_closed_loop_runs_with_the_vendor_sensors(runs, ideal):
    r = runs["ideal"]
    assert r.complete and r.summary["reached_time"] == pytest.approx(STOP)
    assert r.summary["replaced"] == {"sensors": {"fmu": str(ideal), "model": "IdealSensors",
                                                 "guid": r.summary["replaced"]["sensors"]["guid"]}}
    assert runs["ours"].summary["replaced"] == {} and runs["ours"].summary["warnings"] == []
    s = r.signals
    # the vendor FMU is in the loop: its outputs are the plant's truth at the same instant
    for k in (1, 2, 3):
        assert np.array_equal(s[f"sensors.gyro_w_B[{k}]"], s[f"plant.w_BI_B[{k}]"])
        assert np.array_equal(s[f"sensors.gnss_r_I[{k}]"], s[f"plant.r_I[{k}]"])
    assert not np.array_equal(runs["ours"].signals["sensors.gyro_w_B[1]"],
                              runs["ours"].signals["plant.w_BI_B[1]"])


def test_skipped_parameters_are_one_warning_line(runs):
    (line,) = runs["ideal"].summary["warnings"]
    assert line.startswith("sensors (") and "parameter set CONASAT" in line and "skipped" in line
    assert [n for n in SENSOR_SET_NAMES if n in line] == list(SENSOR_SET_NAMES)
    assert "8 value(s)" in line  # 3 + 1 + 3 + 1 scalars


def test_ideal_sensors_point_better_than_ours(runs):
    ideal, ours = runs["ideal"].kpis["pointing"], runs["ours"].kpis["pointing"]
    for p in (ideal, ours):
        assert p["initial_deg"] > 80.0 and p["max_deg"] < 2.0 and p["samples"] == 150
    assert ideal["max_deg"] < 0.5 * ours["mean_deg"]   # measured 0.25 deg vs 0.70 deg


def test_other_components_are_untouched(runs):
    # the same plant and flight software FMUs from the SSP; only the sensors socket changed
    from orchestration.ssp.system import load_system
    with load_system(SSP_FILE) as system:
        guids = {c: i.model_description.guid for c, i in system.components.items()}
    assert runs["ideal"].summary["replaced"]["sensors"]["guid"] != guids["sensors"]
    assert runs["ideal"].summary["parameter_set"] == runs["ours"].summary["parameter_set"] == "CONASAT"


def test_scenario_value_for_a_missing_variable_is_skipped_with_a_warning(ideal, tmp_path):
    r = run_scenario(_scenario(), stop_time=2.0, plots=False, out_dir=tmp_path, replace={"sensors": ideal},
                     overrides={"sensors.gyro_noise_deg_h": 1.0, "plant.J_B[1,1]": 0.06})
    assert r.complete
    assert r.summary["overrides"]["plant.J_B[1,1]"] == 0.06
    assert not any(k.startswith("sensors.") for k in r.summary["overrides"])
    assert any(w.startswith("--set sensors.gyro_noise_deg_h=1.0: ") and "skipped" in w
               for w in r.summary["warnings"])
    with pytest.raises(ScenarioError, match="gyro_noise_deg_x"):  # ours: a typo is still an error
        run_scenario(_scenario(), stop_time=2.0, plots=False, out_dir=tmp_path,
                     overrides={"sensors.gyro_noise_deg_x": 1.0})


def test_scenario_replace_table_resolves_relative_to_the_file(ideal, tmp_path):
    shutil.copy(ideal, tmp_path / "IdealSensors.fmu")
    text = (ROOT / "scenarios" / "conasat-nominal.toml").read_text()
    path = tmp_path / "ideal.toml"
    path.write_text(text + '\n[replace]\nsensors = "IdealSensors.fmu"\n')
    sc = load_scenario(path)
    assert sc.replace == {"sensors": tmp_path / "IdealSensors.fmu"}
    r = run_scenario(sc, stop_time=2.0, plots=False, out_dir=tmp_path / "out")
    assert r.complete and r.summary["replaced"]["sensors"]["model"] == "IdealSensors"


def test_a_misfit_is_refused_with_the_contract_report(vendor_dir, tmp_path):
    out = tmp_path / "never"
    with pytest.raises(ContractRefused) as exc:
        run_scenario("conasat-nominal", stop_time=2.0, plots=False, out_dir=out,
                     replace={"sensors": vendor_dir / "IdealSensorsMismatched.fmu"})
    text = str(exc.value)
    assert "DOES NOT FIT" in text and not exc.value.report.ok
    for name in ("st_valid: missing", "gyro_fault: type is Real", "illumination: causality is parameter"):
        assert name in text, name
    assert not out.exists()  # refused before anything was written


def _convertible_only(ideal: Path, target: Path) -> Path:
    """IdealSensors with gyro_w_B declared in deg/s: convertible, so the contract passes."""
    with zipfile.ZipFile(ideal) as z:
        entries = {n: z.read(n) for n in z.namelist()}
    md = entries["modelDescription.xml"].decode()
    md = md.replace('<Unit name="m">', '<Unit name="deg/s"><BaseUnit s="-1" rad="1" '
                    'factor="0.017453292519943295"/></Unit>\n    <Unit name="m">', 1)
    md, n = re.subn(r'(name="gyro_w_B\[\d\]"[^\n]*?)unit="rad/s"', r'\1unit="deg/s"', md)
    assert n == 3
    entries["modelDescription.xml"] = md.encode()
    with zipfile.ZipFile(target, "w") as z:
        for name, data in entries.items():
            z.writestr(name, data)
    return target


def test_a_unit_conversion_is_refused(ideal, tmp_path):
    fmu = _convertible_only(ideal, tmp_path / "DegSensors.fmu")
    with pytest.raises(ContractRefused, match="unit conversions") as exc:
        run_scenario("conasat-nominal", stop_time=2.0, plots=False, out_dir=tmp_path / "x",
                     replace={"sensors": fmu})
    assert exc.value.report.ok and [c.name for c in exc.value.report.conversions] == \
        [f"gyro_w_B[{k}]" for k in (1, 2, 3)]


def test_unknown_component_or_file(ideal, tmp_path):
    with pytest.raises(SspError, match="no component 'wheels'"):
        run_scenario("conasat-nominal", stop_time=2.0, plots=False, out_dir=tmp_path, replace={"wheels": ideal})
    with pytest.raises(SspError, match="is not a file"):
        run_scenario("conasat-nominal", stop_time=2.0, plots=False, out_dir=tmp_path,
                     replace={"sensors": tmp_path / "none.fmu"})


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "orchestration.cli", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def test_command_line(ideal, vendor_dir, tmp_path):
    p = _cli("run", "conasat-nominal", "--stop", 2, "--no-plots", "--quiet", "--out", tmp_path / "ok",
             "--replace", f"sensors={ideal}")
    assert p.returncode == 0, p.stderr
    (warning,) = [ln for ln in p.stderr.splitlines() if ln.startswith("adcs-cosim: warning: ")]
    assert "gyro_bias_deg_h" in warning
    p = _cli("run", "conasat-nominal", "--stop", 2, "--no-plots", "--quiet", "--out", tmp_path / "no",
             "--replace", f"sensors={vendor_dir / 'IdealSensorsMismatched.fmu'}")
    assert p.returncode == 1 and p.stderr.startswith("adcs-cosim: error: ") and "DOES NOT FIT" in p.stderr
    p = _cli("run", "conasat-nominal", "--replace", "sensors")
    assert p.returncode == 1 and "expected component=FILE.fmu" in p.stderr
