"""FMI 2.0 compliance of the built FMUs (issue 7, item 1) and their capability flags (item 7).

Independent checks: fmpy's validator, the FMI 2.0 XML schema shipped with fmpy (through
lxml, not fmpy's reader), unit definitions against constants written here, and the
variable tables: every variable described, every dimensioned Real with a unit.
"""
import math
import zipfile
from pathlib import Path

import fmpy
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu
from lxml import etree

from support.fmu_harness import fmu_path

FMUS = ["Plant", "Sensors", "AdcsFsw"]
SCHEMA = Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"

# Real variables that are dimensionless by nature (base names). Everything else that is Real
# has a physical dimension and must carry a unit.
DIMENSIONLESS = {
    "Plant": {
        "wheel_axis_B", "nadir_axis_B", "sun_B",         # unit vectors
        "q0", "q_BI", "q_BO", "q_BL",                     # quaternions
        "orbit_e", "aero_cd", "illumination",             # eccentricity, drag coeff., fraction
        "wheel_torque_scale",                             # fraction of the torque delivered
    },
    "Sensors": {
        "css_normals_B", "st_boresight_B", "sun_B", "q_BI", "st_q_BI",
        "gyro_scale_factor", "mag_scale_factor",          # relative errors
        "gyro_fault_noise_factor", "mag_fault_noise_factor", "css_fault_noise_factor",
        "gnss_fault_noise_factor", "tach_fault_noise_factor", "st_fault_noise_factor",
        "css_noise", "css_fault_bias", "css_I", "illumination",  # normalised currents
    },
    "AdcsFsw": {
        "wheel_axis_B", "css_normals_B", "sun_B_est", "st_q_BI", "q_BI_est",
        "css_min_current", "spec_css_noise", "css_I", "dump_threshold", "wheel_sat_fraction",
        "mekf_R", "mekf_P0_q",                            # variances of a quaternion component
        "fdir_wheel_k_sigma", "fdir_wheel_ratio", "fdir_noise_ratio",   # ratios
        "spec_innovation_gate",                           # a normalised innovation squared
        "spec_field_model_damping",                       # a damping ratio
        "fdir_css_sigma", "fdir_css_pair_tol",            # relative current, normalised current
        "acq_lqr_zeta",                                   # a damping ratio
    },
}

# Expected base-unit definitions, from first principles (not from fmus.common.fmi.UNITS).
DEG = math.pi / 180.0
EXPECTED_UNITS = {
    "rad/s": ({"rad": 1, "s": -1}, 1.0), "deg": ({"rad": 1}, DEG),
    "deg/h": ({"rad": 1, "s": -1}, DEG / 3600.0), "rpm": ({"rad": 1, "s": -1}, 2 * math.pi / 60.0),
    "nT": ({"kg": 1, "s": -2, "A": -1}, 1e-9), "T": ({"kg": 1, "s": -2, "A": -1}, 1.0),
    "N.m": ({"kg": 1, "m": 2, "s": -2}, 1.0), "N.m.s": ({"kg": 1, "m": 2, "s": -1}, 1.0),
    "A.m2": ({"A": 1, "m": 2}, 1.0), "kg.m2": ({"kg": 1, "m": 2}, 1.0),
    "arcsec": ({"rad": 1}, DEG / 3600.0), "J": ({"kg": 1, "m": 2, "s": -2}, 1.0),
    "m/s": ({"m": 1, "s": -1}, 1.0), "m": ({"m": 1}, 1.0), "s": ({"s": 1}, 1.0),
}
_BASES = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def _xml(name):
    with zipfile.ZipFile(fmu_path(name)) as z:
        return z.read("modelDescription.xml"), z.namelist(), z


@pytest.mark.parametrize("name", FMUS)
def test_fmpy_validate_finds_no_problem(name):
    assert validate_fmu(str(fmu_path(name))) == []


@pytest.mark.parametrize("name", FMUS)
def test_model_description_validates_against_fmi2_schema(name):
    schema = etree.XMLSchema(etree.parse(str(SCHEMA)))
    doc = etree.fromstring(_xml(name)[0])
    assert schema.validate(doc), [str(e) for e in schema.error_log]


@pytest.mark.parametrize("name", FMUS)
def test_every_variable_has_a_description(name):
    md = read_model_description(str(fmu_path(name)))
    assert md.description
    missing = [v.name for v in md.modelVariables if not (v.description or "").strip()]
    assert missing == []


@pytest.mark.parametrize("name", ["Plant", "Sensors", "AdcsFsw"])
def test_every_dimensioned_real_has_a_unit(name):
    md = read_model_description(str(fmu_path(name)))
    no_unit = {v.name.split("[")[0] for v in md.modelVariables
               if v.type == "Real" and not v.unit}
    assert no_unit - DIMENSIONLESS[name] == set()
    # and the allow-list names only variables that exist and really lack a unit
    assert DIMENSIONLESS[name] <= no_unit


@pytest.mark.parametrize("name", FMUS)
def test_unit_definitions_are_complete_and_correct(name):
    md = read_model_description(str(fmu_path(name)))
    defined = {u.name: u.baseUnit for u in md.unitDefinitions}
    used = {v.unit for v in md.modelVariables if v.type == "Real" and v.unit}
    assert used <= set(defined)
    checked = 0
    for unit, (exps, factor) in EXPECTED_UNITS.items():
        if unit not in defined:
            continue
        bu = defined[unit]
        assert {b: getattr(bu, b) for b in _BASES if getattr(bu, b)} == exps, unit
        assert bu.factor == pytest.approx(factor, rel=1e-15), unit
        assert bu.offset == 0.0
        checked += 1
    assert checked >= 5


@pytest.mark.parametrize("name", FMUS)
def test_documentation_ships_and_lists_every_variable(name):
    _, names, z = _xml(name)
    assert "documentation/index.html" in names
    with zipfile.ZipFile(fmu_path(name)) as z:
        doc = z.read("documentation/index.html").decode()
    md = read_model_description(str(fmu_path(name)))
    assert doc.lstrip().lower().startswith("<!doctype html>")
    absent = [v.name for v in md.modelVariables if f"<code>{v.name}</code>" not in doc]
    assert absent == []


# ---------------------------------------------------------------- capability flags (item 7)
# The truthful values, each backed by a test: state (test_state.py), several
# instances and builds in one process (test_isolation.py, test_compliance.py),
# variable steps (below), the clean host (tests/system/test_clean_host.py: nothing is needed).
FLAGS = {
    "needsExecutionTool": False,
    "canHandleVariableCommunicationStepSize": True,
    "canInterpolateInputs": False,
    "canBeInstantiatedOnlyOncePerProcess": False,
    "canNotUseMemoryManagementFunctions": True,
    "canGetAndSetFMUstate": True,
    "canSerializeFMUstate": True,
}


@pytest.mark.parametrize("name", FMUS)
def test_capability_flags(name):
    cs = read_model_description(str(fmu_path(name))).coSimulation
    assert {k: getattr(cs, k) for k in FLAGS} == FLAGS
    assert cs.modelIdentifier == name


def _after(name, steps):
    from support.fmu_harness import FmuRunner
    with FmuRunner(name) as r:
        for h in steps:
            r.step(h)
        outs = [v for v in r.md.modelVariables if v.causality == "output" and v.type == "Real"]
        return r.slave.getReal([v.valueReference for v in outs])


@pytest.mark.parametrize("name", FMUS)
def test_variable_communication_step_size(name):
    """canHandleVariableCommunicationStepSize: steps 0.1, 0.3, 0.2, 0.4 reach t = 1 s with the
    outputs of ten 0.1 s steps, bit for bit: sensors and flight software sample on their own
    instants, the plant integrates and samples its environment on a fixed internal grid."""
    assert _after(name, [0.1, 0.3, 0.2, 0.4]) == _after(name, [0.1] * 10)
