"""The SSP archive built from the FMUs: every connection's endpoints exist in the FMUs'
modelDescriptions with matching causality, type and unit; the parameter sets name real
parameters; the archive is laid out as SSP 1.0 says, byte-reproducible, and read by fmpy."""
from __future__ import annotations

import zipfile

import pytest
from fmpy import read_model_description
from fmpy.ssp.ssd import read_ssd
from lxml import etree

from orchestration.ssp import generate as ssp_gen
from orchestration.ssp.package import FMU_DIR, build_ssp

FMUS = {c.name: FMU_DIR / f"{c.model_identifier}.fmu" for c in ssp_gen.COMPONENTS}
pytestmark = pytest.mark.skipif(not all(p.exists() for p in FMUS.values()),
                                reason="build/fmus lacks an FMU: run `make build`")
NS = ssp_gen.NS


@pytest.fixture(scope="module")
def ssp(tmp_path_factory):
    return build_ssp(tmp_path_factory.mktemp("ssp") / "CubeSatADCS.ssp")


@pytest.fixture(scope="module")
def mds():
    return {name: {v.name: v for v in read_model_description(str(p)).modelVariables}
            for name, p in FMUS.items()}


def test_archive_layout(ssp):
    names = zipfile.ZipFile(ssp).namelist()
    assert sorted(names) == sorted(["SystemStructure.ssd", "CONASAT_plant.ssv", "CONASAT_sensors.ssv",
                                    "CONASAT_adcs_fsw.ssv", "Goliat_plant.ssv", "Goliat_adcs_fsw.ssv",
                                    "resources/Plant.fmu", "resources/Sensors.fmu",
                                    "resources/AdcsFsw.fmu"])
    with zipfile.ZipFile(ssp) as z:
        for c in ssp_gen.COMPONENTS:
            assert z.read(c.source) == FMUS[c.name].read_bytes()


def test_archive_is_reproducible(ssp, tmp_path):
    assert build_ssp(tmp_path / "again.ssp").read_bytes() == ssp.read_bytes()


def test_connection_endpoints_exist_with_matching_types_and_units(ssp, mds):
    with zipfile.ZipFile(ssp) as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
    connectors = {}
    for comp in root.iterfind(".//ssd:Component", NS):
        for c in comp.iterfind("ssd:Connectors/ssd:Connector", NS):
            typed = next(ch for ch in c if ch.tag.startswith("{" + NS["ssc"]))
            connectors[(comp.get("name"), c.get("name"))] = (c.get("kind"), typed.tag.split("}")[1],
                                                             typed.get("unit") or "")
    # every connector is a variable of its FMU with the declared kind, type and unit
    for (comp, name), (kind, typ, unit) in connectors.items():
        v = mds[comp].get(name)
        assert v is not None, f"{comp}.{name} not in the FMU"
        assert (v.causality, v.type, v.unit or "") == (kind, typ, unit), f"{comp}.{name}"
    conns = list(root.iterfind(".//ssd:Connection", NS))
    assert len(conns) == sum(len(l.scalars()) for l in ssp_gen.links())
    for c in conns:
        a = mds[c.get("startElement")][c.get("startConnector")]
        b = mds[c.get("endElement")][c.get("endConnector")]
        assert (a.causality, b.causality) == ("output", "input")
        assert a.type == b.type and (a.unit or "") == (b.unit or ""), c.attrib


def test_parameter_set_names_are_fmu_parameters(ssp, mds):
    s = read_ssd(str(ssp))
    for comp in s.system.elements:
        assert [b.parameterValues[0].name for b in comp.parameterBindings] == \
            ssp_gen.bound_sets(ssp_gen.BY_NAME[comp.name])
        for binding in comp.parameterBindings:
            for p in binding.parameterValues[0].parameters:  # a parameter of this component
                assert p.name in mds[comp.name], (comp.name, p.name)
                assert mds[comp.name][p.name].causality == "parameter"
                assert mds[comp.name][p.name].type == p.type, (comp.name, p.name)


def test_fmpy_reads_the_archive(ssp):
    s = read_ssd(str(ssp), validate=True)
    assert [c.name for c in s.system.elements] == ["plant", "sensors", "adcs_fsw"]
    assert [c.source for c in s.system.elements] == [f"resources/{m}.fmu" for m in ("Plant", "Sensors", "AdcsFsw")]
