"""The system as the master sees it, read from the SSP archive with fmpy's SSD reader:
components (FMU, modelDescription variables), scalar connections, and the parameter sets
bound to each component.

Names are checked against the FMUs' modelDescriptions, not against our interface tables, so
a vendor FMU with the same connectors can be dropped into the archive.
"""
from __future__ import annotations

import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import read_model_description
from fmpy.ssp.ssd import Component as SsdComponent
from fmpy.ssp.ssd import read_ssd

from . import preflight
from .errors import SspError
from .safe_archive import safe_extract
from .ssp_package import SSP_FILE


@dataclass
class ComponentInfo:
    name: str
    source: str                   # path inside the SSP
    fmu_path: Path                # the FMU file, extracted from the SSP
    unzip_dir: Path               # the FMU extracted
    model_description: object     # fmpy ModelDescription
    variables: dict = field(default_factory=dict)   # scalar name -> fmpy ScalarVariable

    @property
    def model_identifier(self) -> str:
        return self.model_description.coSimulation.modelIdentifier


@dataclass(frozen=True)
class Connection:
    start: str            # component name
    start_var: str        # scalar variable name
    end: str
    end_var: str


@dataclass
class System:
    ssp_path: Path
    components: dict[str, ComponentInfo]
    connections: list[Connection]
    # set name -> component name -> [(scalar name, type, text value)]
    parameter_sets: dict[str, dict[str, list[tuple[str, str, str]]]]
    _tmp: tempfile.TemporaryDirectory | None = None
    # component -> contract report of the FMU swapped in for ours (orchestration.swap)
    replaced: dict[str, object] = field(default_factory=dict)

    def close(self):
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def connected_inputs(self) -> set[tuple[str, str]]:
        return {(c.end, c.end_var) for c in self.connections}


def load_system(ssp_path: Path = SSP_FILE) -> System:
    """Read the SSP (validating the SSD and SSVs against the SSP 1.0 schemas), extract its
    FMUs to a temporary folder and check every connection against the modelDescriptions."""
    ssp_path = Path(ssp_path)
    if not ssp_path.exists():
        raise SspError(f"{ssp_path} is missing: run `adcs-cosim build` (or `make build`)")
    ssd = _read_ssd(ssp_path)
    tmp = tempfile.TemporaryDirectory(prefix="adcs_cosim_")
    try:
        safe_extract(ssp_path, tmp.name)
        components = {}
        sets: dict[str, dict[str, list]] = {}
        for element in ssd.system.elements:
            if not isinstance(element, SsdComponent):
                raise SspError(f"{ssp_path}: element {element.name} is not a component "
                                   "(nested systems are not supported)")
            fmu_path = Path(tmp.name) / element.source
            if not fmu_path.exists():
                raise SspError(f"{ssp_path}: component {element.name} refers to missing {element.source}")
            try:
                md = read_model_description(str(fmu_path), validate=False)
            except Exception as err:  # noqa: BLE001 - fmpy raises bare Exceptions for broken FMUs
                raise SspError(f"{ssp_path}: component {element.name}: {element.source} has no "
                               f"readable modelDescription ({_one_line(err)})") from None
            if md.coSimulation is None:
                raise SspError(f"{ssp_path}: component {element.name}: {element.source} does not "
                               "support co-simulation")
            unzip = safe_extract(fmu_path, Path(tmp.name) / "fmus" / element.name)
            info = ComponentInfo(element.name, element.source, fmu_path, unzip, md,
                                 {v.name: v for v in md.modelVariables})
            components[element.name] = info
            for binding in element.parameterBindings:
                for pset in binding.parameterValues:
                    rows = [(p.name, p.type, p.value) for p in pset.parameters]
                    sets.setdefault(pset.name, {})[element.name] = rows
        connections = [Connection(c.startElement, c.startConnector, c.endElement, c.endConnector)
                       for c in ssd.system.connections]
        where = f"{ssp_path}: SystemStructure.ssd"
        with zipfile.ZipFile(ssp_path) as z:
            preflight.check_ssd_connectors(where, preflight.ssd_connectors(z.read("SystemStructure.ssd")),
                                           connections)
        _check_connections(connections, components, where)
        preflight.check_units(where, connections, components)
        preflight.check_parameter_sets(str(ssp_path), sets, components)
        return System(ssp_path, components, connections, sets, tmp)
    except BaseException:
        tmp.cleanup()
        raise


def _read_ssd(ssp_path: Path):
    """fmpy's SSD reader, its errors (not a zip, no SSD, XML or schema errors, which fmpy
    reports over several lines) as one SspError line."""
    try:
        return read_ssd(str(ssp_path), validate=True)
    except Exception as err:  # noqa: BLE001 - zipfile, lxml and fmpy's bare Exception
        raise SspError(f"{ssp_path}: cannot read SystemStructure.ssd: {_one_line(err)}") from None


def _one_line(err: Exception) -> str:
    return "; ".join(line.strip().rstrip(":") for line in str(err).splitlines() if line.strip()) \
        or type(err).__name__


def _check_connections(connections, components, where: str):
    fed = {}
    for c in connections:
        label = f"{where}: connection {c.start}.{c.start_var} -> {c.end}.{c.end_var}"
        for comp in (c.start, c.end):
            if comp not in components:
                raise SspError(f"{label}: no component named {comp!r}")
        a, b = components[c.start], components[c.end]
        for info, name in ((a, c.start_var), (b, c.end_var)):
            if name not in info.variables:
                raise SspError(f"{label}: {info.source} has no variable {name!r}")
        a, b = a.variables[c.start_var], b.variables[c.end_var]
        if a.causality != "output" or b.causality != "input":
            raise SspError(f"{label} must run output -> input (is {a.causality} -> {b.causality})")
        if a.type != b.type:
            raise SspError(f"{label}: type {a.type} -> {b.type}")
        key = (c.end, c.end_var)
        if key in fed:
            raise SspError(f"{label}: {c.end}.{c.end_var} is fed twice")
        fed[key] = c
