"""Unit tests of a flight-software FMU for the `adcs_fsw` socket, written with the adcs-cosim
pytest plugin (installed with the package). Put the FMU's path in FMU and run
`pytest test_flight_software.py`; the reference trace is recorded on first use."""
import pytest

from orchestration.testbench.fmu_asserts import (assert_fits_socket, assert_matches_trace,
                                       assert_nan_inputs_rejected, assert_requirements_met,
                                       assert_wrong_order_refused)

FMU = "build/MyAdcsFsw.fmu"


def test_fits_the_adcs_fsw_socket():
    assert_fits_socket("adcs_fsw", FMU)


def test_standby_commands_nothing(adcs_fmu):
    fmu = adcs_fmu(FMU, values={"mode_request": 0})
    for _ in range(3):
        fmu.step(0.1)
    assert fmu.get("mode") == 0
    assert fmu.get("tau_w_cmd") == [0.0] * 4 and fmu.get("m_cmd_B") == [0.0] * 3


def test_sun_vector_from_the_cells(adcs_fmu):
    fmu = adcs_fmu(FMU, values={"css_I": [0.6, 0.0, 0.8, 0.0, 0.0, 0.0]})
    fmu.step(0.1)
    assert fmu.get("sun_valid")
    assert fmu.get("sun_B_est") == pytest.approx([0.6, 0.8, 0.0], abs=1e-9)


def test_follows_our_reference_trace(adcs_trace):
    # commands and estimates within 1e-9 relative of ours, modes and flags exactly
    assert_matches_trace("adcs_fsw", FMU, adcs_trace("adcs_fsw", "conasat-nominal"))


def test_nan_inputs_give_fmi2error():
    assert_nan_inputs_rejected(FMU)


def test_calls_in_the_wrong_order_are_refused():
    assert_wrong_order_refused(FMU)


def test_goliat_manoeuvre_meets_its_requirements(tmp_path):
    assert_requirements_met("adcs_fsw", FMU, "goliat-case1", out_dir=tmp_path)
