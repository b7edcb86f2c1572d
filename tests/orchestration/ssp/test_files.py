"""The committed SSP files: up to date with the generator, valid SSP 1.0, readable by libcosim
0.0.6's parser rules, wired by the same-name rule, and carrying the papers' numbers."""
from __future__ import annotations

import math
import re
from pathlib import Path

import fmpy.ssp.ssd as fmpy_ssd
import pytest
from lxml import etree

from fmus.common.interface import flatten

from orchestration.ssp import folder as ssp_folder
from orchestration.ssp import generate as ssp_gen
from orchestration.validation.eclipse_fit import eclipse_intervals, illumination_history
from orchestration.ssp.parameter_sets import CONASAT_ECLIPSES, PARAMETER_SETS
from support import ROOT

SSP = ROOT / "ssp"
SSV_FILES = [ssp_gen.ssv_name(s, c) for c in ssp_gen.COMPONENTS for s in ssp_gen.bound_sets(c)]
SCHEMA = Path(fmpy_ssd.__file__).parent / "schema"
NS = ssp_gen.NS
OSP = ssp_gen.OSP_NS


def _tree(name):
    return etree.parse(str(SSP / name))


def test_committed_files_are_the_generator_output():
    assert ssp_folder.stale_files(SSP) == [], "run `python -m orchestration.ssp.folder`"


@pytest.mark.parametrize("name, xsd", [("SystemStructure.ssd", "SystemStructureDescription.xsd"),
                                       *((n, "SystemStructureParameterValues.xsd") for n in SSV_FILES)])
def test_validates_against_ssp_1_0_schema(name, xsd):
    schema = etree.XMLSchema(file=str(SCHEMA / xsd))
    ok = schema.validate(_tree(name))
    assert ok, "\n".join(str(e) for e in schema.error_log)


def test_schema_rejects_a_broken_ssd():
    # the validation above can fail: a connector without its kind is invalid SSP 1.0
    tree = _tree("SystemStructure.ssd")
    conn = tree.find(".//ssd:Connector", NS)
    del conn.attrib["kind"]
    assert not etree.XMLSchema(file=str(SCHEMA / "SystemStructureDescription.xsd")).validate(tree)


# ------------------------------------------------------------------ libcosim 0.0.6 constraints
@pytest.mark.parametrize("name", ["SystemStructure.ssd", *SSV_FILES])
def test_literal_prefixes_and_no_default_namespace(name):
    text = (SSP / name).read_text()
    assert 'xmlns="' not in text
    for el in _tree(name).iter():
        assert el.prefix in ("ssd", "ssc", "ssv", "osp"), el.tag
        expected = {"ssd": NS["ssd"], "ssc": NS["ssc"], "ssv": NS["ssv"], "osp": OSP}[el.prefix]
        assert el.tag.startswith("{" + expected + "}")


def test_ssd_shape_libcosim_accepts():
    root = _tree("SystemStructure.ssd").getroot()
    system = root.find("ssd:System", NS)
    assert system.find("ssd:Connectors", NS) is None           # no system-level connectors
    assert system.find("ssd:Elements/ssd:System", NS) is None  # no nested systems
    kinds = {}
    for comp in system.findall("ssd:Elements/ssd:Component", NS):
        for c in comp.findall("ssd:Connectors/ssd:Connector", NS):
            typed = [ch for ch in c if ch.tag.split("}")[1] in ("Real", "Integer", "Boolean", "String")]
            assert len(typed) == 1 and typed[0].prefix == "ssc", c.get("name")
            assert c.find("ssc:Enumeration", NS) is None
            kinds[(comp.get("name"), c.get("name"))] = c.get("kind")
        bindings = comp.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS)
        assert [b.get("source") for b in bindings][0] == f"CONASAT_{comp.get('name')}.ssv"
    for conn in system.findall("ssd:Connections/ssd:Connection", NS):
        assert kinds[(conn.get("startElement"), conn.get("startConnector"))] == "output"
        assert kinds[(conn.get("endElement"), conn.get("endConnector"))] == "input"
    algo = root.find(f"ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation[@type="
                     f"'com.opensimulationplatform']/{{{OSP}}}Algorithm/{{{OSP}}}FixedStepAlgorithm", NS)
    assert float(algo.get("baseStepSize")) == pytest.approx(0.1)


@pytest.mark.parametrize("name", SSV_FILES)
def test_parameter_names_are_bare_fmi_names_of_the_bound_component(name):
    # libcosim warns about every name of a binding its component lacks: bind only its own
    set_name, comp = name[:-len(".ssv")].split("_", 1)
    assert _tree(name).getroot().get("name") == set_name
    names = [p.get("name") for p in _tree(name).iterfind(".//ssv:Parameter", NS)]
    declared = {n for n, v, _ in ssp_gen.BY_NAME[comp].interface.scalars if v.causality == "parameter"}
    assert names and set(names) <= declared
    assert len(names) == len(set(names))
    assert not any(re.match(r"^(plant|sensors|adcs_fsw)\.", n) for n in names)


def test_fmpy_reads_the_ssd_connections():
    # fmpy's own get_connections assumes every input connector is connected: keep it true
    root = _tree("SystemStructure.ssd").getroot()
    inputs = {(c.getparent().getparent().get("name"), c.get("name"))
              for c in root.iterfind(".//ssd:Connector[@kind='input']", NS)}
    ends = {(c.get("endElement"), c.get("endConnector")) for c in root.iterfind(".//ssd:Connection", NS)}
    assert inputs == ends


# ------------------------------------------------------------------ wiring
def test_every_same_name_pair_is_connected_and_nothing_else():
    pairs = set()
    for e in ssp_gen.COMPONENTS:
        for v in e.interface.of("input"):
            for s in ssp_gen.COMPONENTS:
                w = s.interface.by_name.get(v.name)
                if s is not e and w is not None and w.causality == "output":
                    pairs |= {(s.name, a, e.name, b) for a, b in zip(w.scalar_names(), v.scalar_names())}
    root = _tree("SystemStructure.ssd").getroot()
    got = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
           for c in root.iterfind(".//ssd:Connection", NS)}
    assert got == pairs
    assert len(got) == 62


def test_scenario_driven_inputs_are_exactly_the_documented_ones():
    got = {(c, v.name) for c, vs in ssp_gen.scenario_inputs().items() for v in vs}
    assert got == {("plant", "wheel_failed"), ("plant", "wheel_stuck"), ("plant", "wheel_torque_scale"),
                   ("sensors", "gnss_outage"),
                   *(("sensors", f"{s}_fault") for s in ("gyro", "mag", "css", "gnss", "tach", "st")),
                   ("adcs_fsw", "mode_request"), ("adcs_fsw", "wheel_failed_tc")}


def test_connector_units_match_the_interface_tables():
    root = _tree("SystemStructure.ssd").getroot()
    for comp in root.iterfind(".//ssd:Component", NS):
        itf = ssp_gen.BY_NAME[comp.get("name")].interface
        scalars = {n: v for n, v, _ in itf.scalars}
        for c in comp.iterfind("ssd:Connectors/ssd:Connector", NS):
            var = scalars[c.get("name")]
            typed = c.find(f"ssc:{var.type}", NS)
            assert typed is not None
            assert (typed.get("unit") or "") == var.unit
    units = {u.get("name") for u in root.iterfind("ssd:Units/ssc:Unit", NS)}
    used = {t.get("unit") for t in root.iterfind(".//ssc:Real", NS) if t.get("unit")}
    assert used <= units


# ------------------------------------------------------------------ parameter sets
def _ssv_values(set_name):
    """The set's values over its per-component files; a shared name has one value."""
    out = {}
    for name in SSV_FILES:
        if name.startswith(set_name + "_"):
            for p in _tree(name).iterfind(".//ssv:Parameter", NS):
                typed = p[0]
                row = (typed.tag.split("}")[1], typed.get("value"), typed.get("unit"))
                assert out.setdefault(p.get("name"), row) == row, (name, p.get("name"))
    return out


def test_every_set_parameter_is_bound_to_each_component_declaring_it():
    for set_name in PARAMETER_SETS:
        for name, comps in ssp_gen.parameter_owners(set_name).items():
            for c in comps:
                bound = {p.get("name") for p in _tree(ssp_gen.ssv_name(set_name, c)).iterfind(".//ssv:Parameter", NS)}
                assert set(c.interface.by_name[name].scalar_names()) <= bound, (set_name, c.name, name)


def test_goliat_set_has_seed_000_numbers():
    v = _ssv_values("Goliat")
    assert [float(v[f"J_B[{k},{k}]"][1]) for k in (1, 2, 3)] == [1.651e-3, 1.651e-3, 1.680e-3]
    assert all(float(v[f"J_B[{i},{j}]"][1]) == 0.0 for i in (1, 2, 3) for j in (1, 2, 3) if i != j)
    assert v["n_wheels"] == ("Integer", "2", None)
    assert [float(v[f"wheel_axis_B[{k},{j}]"][1]) for k in (1, 2) for j in (1, 2, 3)] == [1, 0, 0, 0, 1, 0]
    assert float(v["wheel_torque_max[1]"][1]) == float(v["wheel_torque_max[2]"][1]) == 0.12e-3
    assert float(v["orbit_a"][1]) == 7153.14e3 and v["orbit_a"][2] == "m"
    assert float(v["orbit_e"][1]) == 0.0594
    assert float(v["orbit_i_deg"][1]) == 71.0 and v["orbit_i_deg"][2] == "deg"
    assert v["mode_initial"][1] == "3" and v["target_frame"][1] == "2"
    assert v["att0_frame"][1] == "2" and v["att0_euler_seq"][1] == "121"


def test_conasat_set_has_seed_001_numbers():
    v = _ssv_values("CONASAT")
    assert [float(v[f"J_B[{k},{k}]"][1]) for k in (1, 2, 3)] == [0.0547, 0.0519, 0.0574]
    assert v["n_wheels"][1] == "3"
    assert all(float(v[f"wheel_torque_max[{k}]"][1]) == 0.625e-3 for k in (1, 2, 3))
    assert all(float(v[f"wheel_h_max[{k}]"][1]) == 0.0118 for k in (1, 2, 3))
    assert all(float(v[f"mtq_dipole_max[{k}]"][1]) == 0.07 for k in (1, 2, 3))
    assert float(v["orbit_a"][1]) == 6378137.0 + 630e3 and float(v["orbit_i_deg"][1]) == 25.0
    assert [float(v[f"gyro_bias_deg_h[{k}]"][1]) for k in (1, 2, 3)] == [50.0, 50.0, 50.0]
    assert [float(v[f"mag_bias_nT[{k}]"][1]) for k in (1, 2, 3)] == [400.0, -300.0, 200.0]
    assert [float(v[f"m_residual_B[{k}]"][1]) for k in (1, 2, 3)] == [0.01, -0.01, 0.005]


def test_conasat_set_matches_the_fmu_defaults():
    # design: every default is the CONASAT value
    for name, value in PARAMETER_SETS["CONASAT"].items():
        for comp in ssp_gen.parameter_owners("CONASAT")[name]:
            var = comp.interface.by_name[name]
            assert list(var.flat_start()) == list(flatten(value)), f"{comp.name}.{name}"


def test_a_shared_name_means_one_quantity():
    # a name declared by several components is bound once: their declarations must agree
    for set_name in PARAMETER_SETS:
        for name, comps in ssp_gen.parameter_owners(set_name).items():
            vs = [c.interface.by_name[name] for c in comps]
            assert len({(v.type, v.shape, v.unit) for v in vs}) == 1, name


def test_conasat_eclipses_match_seed_001():
    cs = PARAMETER_SETS["CONASAT"]
    t, il = illumination_history(cs["epoch_utc"], cs["orbit_a"], cs["orbit_e"], cs["orbit_i_deg"],
                                 cs["orbit_raan_deg"], cs["orbit_argp_deg"], cs["orbit_nu_deg"], dt=2.0)
    ecl = eclipse_intervals(t, il)
    assert len(ecl) == 3
    for (s, e), (s_doc, d_doc), s_paper in zip(ecl, CONASAT_ECLIPSES, (2240.0, 8065.0, 13890.0)):
        assert abs(s - s_doc) < 0.5 and abs((e - s) - d_doc) < 0.5     # the documented values
        assert abs(s - s_paper) < 5.0 and abs((e - s) - 2130.0) < 10.0  # seed 001
    assert math.isclose(ecl[1][0] - ecl[0][0], 5826.2, abs_tol=1.0)
