"""A vendor model swaps in (issue 7, item 3): IdealSensors, an FMI 2.0 FMU written in C
against the standard headers and compiled with the system cc, exposes exactly our Sensors
FMU's connectors, and alone through fmpy its outputs are the truth passed through:
gyro_w_B = w_BI_B, mag_B_B = B_B, css_I[k] = max(0, n_k . sun_B) illumination (n_k = +-x,
+-y, +-z), gnss_r_I = r_I, gnss_v_I = v_I, gnss_valid = not gnss_outage,
tach_w_wheel = w_wheel, st_q_BI = q_BI, st_valid = false.
"""
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from lxml import etree

from fmus.sensors.interface import SENSORS
from support.fmu_harness import FmuRunner
from support.vendor_fmu import load_vendor_tool

NORMALS = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))


@pytest.fixture(scope="module")
def vendor(ideal_sensors):
    return ideal_sensors


def _connectors(path):
    md = read_model_description(str(path))
    return {(v.name, v.type, v.unit or "", v.causality) for v in md.modelVariables
            if v.causality in ("input", "output")}, md


def test_validates_with_fmpy_and_the_fmi2_schema(vendor):
    assert validate_fmu(str(vendor)) == []
    schema = etree.XMLSchema(etree.parse(str(Path(fmpy.__file__).parent / "schema" / "fmi2"
                                             / "fmi2ModelDescription.xsd")))
    with zipfile.ZipFile(vendor) as z:
        assert schema.validate(etree.fromstring(z.read("modelDescription.xml")))
        assert "binaries/linux64/IdealSensors.so" in z.namelist()
        assert not any(n.startswith("resources/") for n in z.namelist())   # no Python inside


def test_exposes_exactly_our_sensors_connectors_and_no_parameter(vendor):
    theirs, md = _connectors(vendor)
    ours = {(n, v.type, v.unit, v.causality) for n, v, _ in SENSORS.scalars
            if v.causality in ("input", "output")}
    assert theirs == ours
    assert [v.name for v in md.modelVariables if v.causality == "parameter"] == []
    assert md.coSimulation.needsExecutionTool is False


def test_build_is_reproducible(vendor, tmp_path):
    again = load_vendor_tool().build_vendor_fmu(tmp_path, "ideal")
    assert again.read_bytes() == vendor.read_bytes()


def test_outputs_are_the_truth_passed_through(vendor):
    rng = np.random.default_rng(11)
    with FmuRunner(vendor) as fmu:
        for k in range(20):
            w, B = rng.normal(0, 0.1, 3), rng.normal(0, 3e-5, 3)
            s = rng.normal(size=3)
            s /= np.linalg.norm(s)
            illum = float(rng.uniform(0, 1)) if k % 3 else 0.0
            r, v = rng.normal(0, 7e6, 3), rng.normal(0, 7e3, 3)
            q = rng.normal(size=4)
            q /= np.linalg.norm(q)
            ww = rng.normal(0, 300, 4)
            outage = bool(k % 2)
            for base, x in (("w_BI_B", w), ("B_B", B), ("sun_B", s), ("r_I", r), ("v_I", v),
                            ("q_BI", q), ("w_wheel", ww), ("m_cmd_B", rng.normal(size=3))):
                fmu.set_vec(base, x)
            fmu.set({"illumination": illum, "gnss_outage": outage, "gyro_fault": 3, "mag_fault": 4})
            fmu.step(0.1 if k % 4 else 0.25)     # variable communication step
            assert fmu.get_vec("gyro_w_B") == list(w)
            assert fmu.get_vec("mag_B_B") == list(B)
            assert fmu.get_vec("gnss_r_I") == list(r)
            assert fmu.get_vec("gnss_v_I") == list(v)
            assert fmu.get_vec("tach_w_wheel") == list(ww)
            assert fmu.get_vec("st_q_BI") == list(q)
            assert fmu.get_vec("css_I") == [max(0.0, float(np.dot(n, s))) * illum for n in NORMALS]
            assert bool(fmu.get("gnss_valid")) is (not outage)
            assert bool(fmu.get("st_valid")) is False


def test_simulate_fmu_with_start_values(vendor):
    res = simulate_fmu(str(vendor), stop_time=1.0, output_interval=0.1,
                       start_values={"sun_B[1]": 0.6, "sun_B[2]": -0.8, "sun_B[3]": 0.0,
                                     "illumination": 0.5, "w_BI_B[2]": 0.1, "gnss_outage": True})
    last = res[-1]
    assert last["time"] == pytest.approx(1.0)
    assert [last[f"css_I[{k}]"] for k in range(1, 7)] == [0.3, 0.0, 0.0, 0.4, 0.0, 0.0]
    assert last["gyro_w_B[2]"] == 0.1 and not last["gnss_valid"]


def test_state_round_trip(vendor):
    with FmuRunner(vendor) as fmu:
        fmu.set_vec("w_BI_B", (1.0, 2.0, 3.0))
        fmu.step(0.1)
        blob = fmu.slave.serializeFMUstate(fmu.slave.getFMUstate())
        fmu.set_vec("w_BI_B", (4.0, 5.0, 6.0))
        fmu.step(0.1)
        assert fmu.get_vec("gyro_w_B") == [4.0, 5.0, 6.0]
        fmu.slave.setFMUstate(fmu.slave.deSerializeFMUstate(blob))
        assert fmu.get_vec("gyro_w_B") == [1.0, 2.0, 3.0]
        assert fmu.get_vec("w_BI_B") == [1.0, 2.0, 3.0]
