"""The contract check for replacements (issue 7, item 4): orchestration.ssp.contract tells
whether an FMU fits a component's socket, before a swap."""
import math
from types import SimpleNamespace

import pytest

from orchestration.ssp.contract import (Mismatch, UnitConversion, _compare_units, check_contract,
                                    main_check_contract, socket)
from support.fmu_harness import fmu_path
from support.vendor_fmu import load_vendor_tool

OURS = {"plant": "Plant", "sensors": "Sensors", "adcs_fsw": "AdcsFsw"}


@pytest.fixture(scope="module")
def vendor_fmus(tmp_path_factory):
    tool, out = load_vendor_tool(), tmp_path_factory.mktemp("vendor")
    return {v: tool.build_vendor_fmu(out, v) for v in ("ideal", "mismatched")}


@pytest.mark.parametrize("component", list(OURS))
def test_our_fmus_fit_their_own_sockets(component):
    r = check_contract(component, fmu_path(OURS[component]))
    assert r.ok, r.format()
    assert (r.problems, r.mismatches, r.conversions, r.extra_connectors,
            r.missing_parameters, r.extra_parameters) == ([], [], [], [], [], [])
    assert r.smoke.ok and r.smoke.steps == 10
    n_out = sum(v.size for v in socket(component).of("output"))
    assert len(r.smoke.outputs) == n_out


def test_vendor_fits_the_sensors_socket(vendor_fmus):
    r = check_contract("sensors", vendor_fmus["ideal"])
    assert r.ok, r.format()
    assert r.mismatches == [] and r.conversions == [] and r.extra_connectors == []
    assert r.missing_parameters == [v.name for v in socket("sensors").of("parameter")]
    # nominal inputs: sun on +x, full illumination, still body, orbit start state
    out = r.smoke.outputs
    assert [out[f"css_I[{k}]"] for k in range(1, 7)] == [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    assert [out[f"gnss_r_I[{k}]"] for k in range(1, 4)] == [7008137.0, 0.0, 0.0]
    assert out["gnss_valid"] and not out["st_valid"]
    assert "FITS" in r.format()


def test_mismatched_vendor_fails_naming_each_mismatch(vendor_fmus):
    r = check_contract("sensors", vendor_fmus["mismatched"])
    assert not r.ok
    assert set(r.mismatches) == {
        Mismatch("st_valid", "missing", "output Boolean", ""),
        Mismatch("gyro_fault", "type", "Integer", "Real"),
        Mismatch("illumination", "causality", "input", "parameter"),
    }
    # deg/s is convertible: reported with its SSP conversion, not rejected
    assert [c.name for c in r.conversions] == [f"gyro_w_B[{k}]" for k in (1, 2, 3)]
    assert all(c.factor == pytest.approx(math.pi / 180.0, rel=1e-15) and c.offset == 0.0
               for c in r.conversions)
    assert r.smoke.ok            # what does match runs: the swap fails on the contract alone
    text = r.format()
    for name in ("st_valid", "gyro_fault", "illumination", "gyro_w_B[1..3]", "DOES NOT FIT"):
        assert name in text


def test_wrong_socket_fails(vendor_fmus):
    r = check_contract("plant", vendor_fmus["ideal"])
    assert not r.ok
    kinds = {(m.name, m.kind) for m in r.mismatches}
    assert ("tau_w_cmd[1]", "missing") in kinds and ("q_BI[1]", "causality") in kinds
    assert "gyro_w_B[1] (output Real)" in r.extra_connectors


def test_not_an_fmu(tmp_path):
    bad = tmp_path / "x.fmu"
    bad.write_bytes(b"not a zip")
    r = check_contract("sensors", bad)
    assert not r.ok and r.problems and r.smoke is None


def test_unit_comparison():
    base = SimpleNamespace(kg=0, m=0, s=0, A=0, K=0, mol=0, cd=0, rad=0, factor=1.0, offset=0.0)
    assert _compare_units("x", "rad/s", "rad/s", {}) is None
    assert _compare_units("x", "", "1", {}) is None
    rpm = _compare_units("x", "rad/s", "rpm", {})
    assert isinstance(rpm, UnitConversion) and rpm.factor == pytest.approx(2 * math.pi / 60, rel=1e-15)
    assert _compare_units("x", "rad/s", "m/s", {}).kind == "unit"
    assert "unknown" in _compare_units("x", "T", "gauss", {}).found
    # the FMU's own definition wins over the name: a 'mT' it defines as 1e-3 T
    mT = SimpleNamespace(**{**vars(base), "kg": 1, "s": -2, "A": -1, "factor": 1e-3})
    c = _compare_units("x", "T", "mT", {"mT": mT})
    assert c.factor == pytest.approx(1e-3, rel=1e-15)
    # and an FMU that defines 'T' oddly is caught even though the name matches
    odd = SimpleNamespace(**{**vars(base), "kg": 1, "s": -2, "A": -1, "factor": 1e-4})
    assert _compare_units("x", "T", "T", {"T": odd}).factor == pytest.approx(1e-4)


def test_command_line(vendor_fmus, capsys):
    assert main_check_contract(["sensors", str(vendor_fmus["ideal"])]) == 0
    assert "FITS" in capsys.readouterr().out
    assert main_check_contract(["sensors", str(vendor_fmus["mismatched"]), "--no-smoke"]) == 1
    assert "st_valid: missing" in capsys.readouterr().out
