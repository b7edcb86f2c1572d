"""Unit tests of a vendor's sensor-suite FMU for the `sensors` socket, written with the
adcs-cosim pytest plugin (installed with the package). Put the FMU's path in FMU and run
`pytest test_vendor_sensors.py`; the reference trace is recorded on first use."""
import pytest

from orchestration.testbench.fmu_asserts import (assert_fits_socket, assert_matches_trace,
                                       assert_nan_inputs_rejected, assert_wrong_order_refused)

FMU = "vendor/MySensors.fmu"


def test_fits_the_sensors_socket():
    assert_fits_socket("sensors", FMU)


def test_gyro_reads_the_body_rate(adcs_fmu):
    fmu = adcs_fmu(FMU, values={"w_BI_B": [0.01, -0.02, 0.03]})
    fmu.step(0.1)
    assert fmu.get("gyro_w_B") == pytest.approx([0.01, -0.02, 0.03], abs=1e-3)


def test_follows_our_reference_trace(adcs_trace):
    # flags exactly; each noisy output's error mean and sigma against the declared bias and noise
    assert_matches_trace("sensors", FMU, adcs_trace("sensors", "conasat-nominal"))


def test_nan_inputs_give_fmi2error():
    assert_nan_inputs_rejected(FMU)


def test_calls_in_the_wrong_order_are_refused():
    assert_wrong_order_refused(FMU)
