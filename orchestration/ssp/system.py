"""The system as the master sees it, read from the SSP archive (orchestration.ssp.ssd):
components (FMU, modelDescription variables), scalar connections, and the parameter sets
bound to each component.

Names are checked against the FMUs' modelDescriptions, not against our interface tables, so
a vendor FMU with the same connectors can be dropped into the archive. Every file the SSD
refers to must lie inside the archive unless `allow_outside_sources` (then System.outside
lists them).
"""
from __future__ import annotations

import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import read_model_description

from orchestration.engine.safe_archive import Reference, safe_extract
from orchestration.errors import SspError
from orchestration.ssp import preflight
from orchestration.ssp.package import SSP_FILE
from orchestration.ssp.ssd import Connection, read_ssd


@dataclass
class ComponentInfo:
    name: str
    source: str                   # the SSD's reference (a path inside the SSP), or the replacement's file
    fmu_path: Path                # the FMU file, extracted from the SSP
    unzip_dir: Path               # the FMU extracted
    model_description: object     # fmpy ModelDescription
    variables: dict = field(default_factory=dict)   # scalar name -> fmpy ScalarVariable

    @property
    def model_identifier(self) -> str:
        return self.model_description.coSimulation.modelIdentifier


@dataclass
class System:
    ssp_path: Path
    components: dict[str, ComponentInfo]
    connections: list[Connection]
    # set name -> component name -> [(scalar name, type, text value)]
    parameter_sets: dict[str, dict[str, list[tuple[str, str, str]]]]
    root: Path | None = None      # the folder the archive and its FMUs are extracted to
    # component -> contract report of the FMU swapped in for ours (orchestration.ssp.swap)
    replaced: dict[str, object] = field(default_factory=dict)
    # (element, reference) of the files loaded from outside the archive (allow_outside_sources)
    outside: list[tuple[str, Reference]] = field(default_factory=list)
    _scratch: tempfile.TemporaryDirectory | None = None

    def scratch(self) -> Path:
        """A folder of this system's own (for the FMUs swapped in), removed by close()."""
        if self._scratch is None:
            self._scratch = tempfile.TemporaryDirectory(prefix="adcs_cosim_")
        return Path(self._scratch.name)

    def close(self):
        if self._scratch is not None:
            self._scratch.cleanup()
            self._scratch = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def connected_inputs(self) -> set[tuple[str, str]]:
        return {(c.end, c.end_var) for c in self.connections}


# The archives extracted in this process, kept until it exits: a campaign's worker runs many runs
# of one SSP, and its extraction (the archive and its three FMUs) was 0.15 s of a 0.35 s run.
# Keyed by the file's path, size and modification time, so a changed SSP is extracted again.
_EXTRACTED: dict[tuple, tempfile.TemporaryDirectory] = {}


def load_system(ssp_path: Path = SSP_FILE, *, allow_outside_sources: bool = False) -> System:
    """Read the SSP (validating the SSD and SSVs against the SSP 1.0 schemas), extract it and
    its FMUs to a temporary folder (once per process and version of the file) and check every
    connection against the modelDescriptions. A file reference outside the archive is refused
    unless `allow_outside_sources` (whose files are extracted anew each time)."""
    ssp_path = Path(ssp_path)
    if not ssp_path.exists():
        raise SspError(f"{ssp_path} is missing: run `adcs-cosim build` (or `make build`)")
    xml = _ssd_text(ssp_path)
    st = ssp_path.stat()
    key = (str(ssp_path.resolve()), st.st_size, st.st_mtime_ns)
    cached = None if allow_outside_sources else _EXTRACTED.get(key)
    tmp = cached or tempfile.TemporaryDirectory(prefix="adcs_cosim_")
    try:
        root = Path(tmp.name) / "ssp"
        if cached is None:
            safe_extract(ssp_path, root)
        ssd = read_ssd(xml, root, ssp_path, allow_outside_sources)
        components = {}
        sets: dict[str, dict[str, list]] = {}
        for k, element in enumerate(ssd.components):
            fmu_path = element.source.path
            if not fmu_path.is_file():
                raise SspError(f"{ssp_path}: component {element.name} refers to missing {element.source.uri}")
            source = element.source.uri
            try:
                md = read_model_description(str(fmu_path), validate=False)
            except Exception as err:  # noqa: BLE001 - fmpy raises bare Exceptions for broken FMUs
                raise SspError(f"{ssp_path}: component {element.name}: {source} has no "
                               f"readable modelDescription ({_one_line(err)})") from None
            if md.coSimulation is None:
                raise SspError(f"{ssp_path}: component {element.name}: {source} does not "
                               "support co-simulation")
            # numbered, not named: a component's name is the SSD's text, not a safe path
            unzip = Path(tmp.name) / "fmus" / str(k)
            if cached is None:
                safe_extract(fmu_path, unzip)
            components[element.name] = ComponentInfo(element.name, source, fmu_path, unzip, md,
                                                     {v.name: v for v in md.modelVariables})
            for set_name, rows in element.parameter_sets.items():
                sets.setdefault(set_name, {})[element.name] = rows
        connections = ssd.connections
        where = f"{ssp_path}: SystemStructure.ssd"
        preflight.check_ssd_connectors(where, preflight.ssd_connectors(xml), connections)
        _check_connections(connections, components, where)
        preflight.check_units(where, connections, components)
        preflight.check_parameter_sets(str(ssp_path), sets, components)
        if allow_outside_sources:    # this system's own: close() removes it
            return System(ssp_path, components, connections, sets, Path(tmp.name), outside=ssd.outside,
                          _scratch=tmp)
        _EXTRACTED[key] = tmp
        return System(ssp_path, components, connections, sets, Path(tmp.name))
    except BaseException:
        if cached is None:
            tmp.cleanup()
        raise


def _ssd_text(ssp_path: Path) -> bytes:
    """SystemStructure.ssd's bytes; a file that is not a zip or has no SSD as one SspError line."""
    try:
        with zipfile.ZipFile(ssp_path) as z:
            return z.read("SystemStructure.ssd")
    except KeyError:
        raise SspError(f"{ssp_path}: cannot read SystemStructure.ssd: the archive has none") from None
    except (zipfile.BadZipFile, OSError) as err:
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
