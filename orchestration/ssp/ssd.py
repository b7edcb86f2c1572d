"""SystemStructure.ssd of an SSP, read with lxml and validated, with the SSVs it binds,
against the SSP 1.0 schemas (fmpy's copies): its components (FMU file, parameter sets) and
connections, for orchestration.ssp.system.

Every file reference (the schema's anyURI attributes: `source` of a component, a parameter
binding, a parameter mapping or a signal dictionary, and an icon's `iconSource`; SSV and SSM
files hold none) must resolve inside the extracted archive (safe_archive.resolve_reference),
or the SSP is refused with one line naming the element and the reference. With
`allow_outside` the outside ones are loaded instead, and listed in `Ssd.outside`.

Refused as well, rather than read and ignored: nested systems and other non-FMU elements,
parameter mappings, parameter bindings of the system itself or with sourceBase="component"
(the orchestrator applies none of them).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path

import fmpy.ssp
from lxml import etree

from orchestration.engine.safe_archive import Reference, resolve_reference
from orchestration.errors import SspError

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
_SCHEMAS = Path(fmpy.ssp.__file__).parent / "schema"
_FMU_TYPE = "application/x-fmu-sharedlibrary"
_VALUE_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")
_URI_ATTRIBUTES = ("source", "iconSource")


@dataclass(frozen=True)
class Connection:
    start: str            # component name
    start_var: str        # scalar variable name
    end: str
    end_var: str


@dataclass
class SsdComponent:
    name: str
    source: Reference
    # set name -> [(scalar name, type, text value)]
    parameter_sets: dict[str, list[tuple[str, str, str]]] = field(default_factory=dict)


@dataclass
class Ssd:
    components: list[SsdComponent]
    connections: list[Connection]
    outside: list[tuple[str, Reference]]    # (element, reference) loaded from outside the archive


class OutsideReferenceError(SspError):
    """A file reference that leaves the archive, without allow_outside."""


@functools.cache
def _schema(name: str) -> etree.XMLSchema:
    return etree.XMLSchema(file=str(_SCHEMAS / name))


def parse(xml: bytes, schema: str, label: str) -> etree._Element:
    """The XML root, valid against `schema`; errors as one SspError line prefixed by `label`."""
    try:
        root = etree.fromstring(xml)
    except etree.XMLSyntaxError as err:
        raise SspError(f"{label}: {err}") from None
    validator = _schema(schema)
    if not validator.validate(root):
        errors = [f"line {e.line}: {e.message}" for e in validator.error_log]
        more = f" ({len(errors) - 3} more)" if len(errors) > 3 else ""
        raise SspError(f"{label}: not valid against {schema}: {'; '.join(errors[:3])}{more}")
    return root


def read_ssd(xml: bytes, root: Path, ssp_path: Path, allow_outside: bool = False) -> Ssd:
    """The SSD text `xml` of the archive `ssp_path`, extracted to `root`."""
    label = f"{ssp_path}: cannot read SystemStructure.ssd"
    doc = parse(xml, "SystemStructureDescription.xsd", label)
    refs = _references(doc, root, ssp_path, allow_outside)
    system = doc.find("ssd:System", NS)
    if system.find("ssd:ParameterBindings", NS) is not None:
        raise SspError(f"{ssp_path}: system {system.get('name')}: parameter bindings of the system "
                       "itself are not supported (bind them to its components)")
    components = []
    for el in system.iterfind("ssd:Elements/*", NS):
        kind = etree.QName(el).localname
        if kind != "Component" or el.get("type", _FMU_TYPE) != _FMU_TYPE:
            raise SspError(f"{ssp_path}: element {el.get('name')} is not an FMU component "
                           f"({kind}, type {el.get('type', _FMU_TYPE)}): nested systems are not supported")
        components.append(_component(el, refs, ssp_path))
    connections = [Connection(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
                              c.get("endConnector"))
                   for c in system.iterfind("ssd:Connections/ssd:Connection", NS)]
    outside = [(owner, ref) for (el, _attr), (owner, ref) in refs.items() if ref.outside]
    return Ssd(components, connections, outside)


def _owner(el) -> str:
    """How a message names the element holding a reference: its component, and what it is."""
    comp = next((a for a in el.iterancestors() if etree.QName(a).localname == "Component"), None)
    kind = etree.QName(el).localname
    if kind == "Component":
        return f"component {el.get('name')}"
    what = {"ParameterBinding": "parameter binding", "ParameterMapping": "parameter mapping",
            "SignalDictionary": f"signal dictionary {el.get('name')}", "ElementGeometry": "icon"}.get(kind, kind)
    return f"component {comp.get('name')}: {what}" if comp is not None else what


def _references(doc, root: Path, ssp_path: Path, allow_outside: bool) -> dict:
    """(element, attribute) -> (owner, Reference) for every file reference, checked."""
    out = {}
    for el in doc.iter(etree.Element):
        for attr in _URI_ATTRIBUTES:
            uri = el.get(attr)
            if uri is None or etree.QName(el).namespace != NS["ssd"]:
                continue
            owner = _owner(el)
            try:
                ref = resolve_reference(uri, root, ssp_path)
            except ValueError as err:
                raise SspError(f"{ssp_path}: {owner}: {attr} {uri!r} {err}") from None
            if ref.outside and not allow_outside:
                raise OutsideReferenceError(
                    f"{ssp_path}: {owner}: {attr} {uri!r} {ref.outside}: it names {ref.path}, outside "
                    "the SSP (--allow-outside-sources, allow_outside_sources=True in the API, loads it)")
            out[(el, attr)] = (owner, ref)
    return out


def _component(el, refs, ssp_path: Path) -> SsdComponent:
    name = el.get("name")
    comp = SsdComponent(name, refs[(el, "source")][1])
    for b in el.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        where = f"{ssp_path}: component {name}"
        if b.find("ssd:ParameterMapping", NS) is not None:
            raise SspError(f"{where}: parameter mappings are not supported (name the parameters as "
                           "the FMU does)")
        if b.get("sourceBase", "SSD") != "SSD":
            raise SspError(f"{where}: a parameter binding with sourceBase=\"component\" (a file "
                           "inside the FMU) is not supported")
        if b.get("source") is not None:
            ref = refs[(b, "source")][1]
            if not ref.path.is_file():
                raise SspError(f"{where}: parameter binding refers to missing {ref.uri}")
            sets = [parse(ref.path.read_bytes(), "SystemStructureParameterValues.xsd",
                          f"{where}: cannot read {ref.uri}")]
        else:
            sets = b.findall("ssd:ParameterValues/ssv:ParameterSet", NS)
        for s in sets:
            comp.parameter_sets[s.get("name")] = _parameters(s)
    return comp


def _parameters(pset) -> list[tuple[str, str, str]]:
    rows = []
    for p in pset.iterfind("ssv:Parameters/ssv:Parameter", NS):
        typed = next(c for c in p if etree.QName(c).localname in _VALUE_TYPES)  # the schema wants one
        rows.append((p.get("name"), etree.QName(typed).localname, typed.get("value")))
    return rows
