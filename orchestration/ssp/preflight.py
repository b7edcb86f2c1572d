"""Checks made before anything runs, so that a bad system or scenario fails with one line
naming the file, the element and the cause instead of failing (or silently aliasing) mid-run.

  * the SSD's own connector declarations: every connection joins connectors the SSD declares
    on its elements, of the same type and, where both declare one, the same unit
    (`check_ssd_connectors`); the FMUs' units are compared in `check_units`;
  * the parameter sets: every name is declared by a component bound to the set (a set is
    shared between components, each takes the names it declares, so a misspelt name would
    otherwise be dropped without a word) (`check_parameter_sets`);
  * the communication grid against the components' own clocks (`check_clocks`). The master
    learns them from the values of the known clock parameters below (parameter set, scenario,
    --set, else the modelDescription start), for the components that declare them:
      - sample periods T (a sampled sensor, a discrete flight-software cycle): a component
        stepping by H = m h holds its inputs over the step, so T must be a whole multiple of H,
        else samples fall between communication points and see inputs held from an earlier one;
      - integration sub-steps dt: H must be a whole multiple of dt (the plant refuses other
        steps at its first doStep; checked here before anything runs);
  * the recording against the free space of the output folder's file system (`check_disk`):
    a run that would fill the disk is refused before it starts, not hours into it.
"""
from __future__ import annotations

import shutil
from pathlib import Path

from lxml import etree

from orchestration.errors import ScenarioError, SspError

SAMPLE_PERIODS = ("gyro_period", "mag_period", "css_period", "gnss_period", "tach_period",
                  "st_period", "fsw_period")
SUB_STEPS = ("integrator_step",)
_NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
       "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon"}
_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")
_REL = 1e-9


def ssd_connectors(ssd_xml: bytes) -> dict[str, dict[str, tuple[str, str | None]]]:
    """element name -> connector name -> (type, unit or None), from the SSD text."""
    root = etree.fromstring(ssd_xml)
    out = {}
    for el in root.iterfind(".//ssd:Elements/*", _NS):
        conns = {}
        for c in el.iterfind("ssd:Connectors/ssd:Connector", _NS):
            typed = next((t for t in (c.find(f"ssc:{n}", _NS) for n in _TYPES) if t is not None), None)
            conns[c.get("name")] = (etree.QName(typed).localname if typed is not None else None,
                                    typed.get("unit") if typed is not None else None)
        out[el.get("name")] = conns
    return out


def check_ssd_connectors(where: str, connectors, connections) -> None:
    for c in connections:
        label = f"{where}: connection {c.start}.{c.start_var} -> {c.end}.{c.end_var}"
        ends = []
        for comp, name in ((c.start, c.start_var), (c.end, c.end_var)):
            if comp not in connectors:
                raise SspError(f"{label}: no element named {comp!r}")
            if name not in connectors[comp]:
                raise SspError(f"{label}: element {comp} declares no connector {name!r}")
            ends.append(connectors[comp][name])
        (ta, ua), (tb, ub) = ends
        if ta != tb:
            raise SspError(f"{label}: connector types differ ({ta} -> {tb})")
        if ua and ub and ua != ub:
            raise SspError(f"{label}: connector units differ ({ua} -> {ub})")


def check_units(where: str, connections, components) -> None:
    """The FMUs' own units (a replaced FMU may declare other units than the SSD)."""
    for c in connections:
        a = components[c.start].variables[c.start_var]
        b = components[c.end].variables[c.end_var]
        if a.unit and b.unit and a.unit != b.unit:
            raise SspError(f"{where}: connection {c.start}.{c.start_var} -> {c.end}.{c.end_var}: "
                           f"{components[c.start].source} gives {a.unit}, "
                           f"{components[c.end].source} expects {b.unit}")


def check_parameter_sets(where: str, sets, components) -> None:
    for set_name, bound in sets.items():
        declared = set().union(*(components[comp].variables for comp in bound))
        for comp, rows in bound.items():
            for name, _type, _text in rows:
                if name not in declared:
                    raise SspError(f"{where}: parameter set {set_name} of component {comp}: no "
                                   f"component bound to the set ({', '.join(bound)}) declares {name!r}")


def check_clocks(system, values, step: float, multiples: dict, origin) -> None:
    """`values`: [(component, scalar, value)] start values; `origin(component, scalar)` says
    where a value came from (for the message)."""
    given = {(c, n): v for c, n, v in values}
    for comp, info in system.components.items():
        m = int(multiples.get(comp, 1))
        H = m * step
        for name in (*SAMPLE_PERIODS, *SUB_STEPS):
            sv = info.variables.get(name)
            if sv is None or sv.type != "Real":
                continue
            value = given.get((comp, name), float(sv.start) if sv.start is not None else None)
            if value is None or not value > 0.0:
                continue  # the component itself refuses a non-positive period
            src = origin(comp, name)
            grid = f"the {comp} communication step {H:g} s (master step {step:g} s x {m})"
            if name in SAMPLE_PERIODS and not _whole(value, H):
                raise ScenarioError(f"{comp}.{name} = {value:g} s ({src}) is not a whole "
                                    f"multiple of {grid}: its samples would fall between "
                                    "communication points")
            if name in SUB_STEPS and not _whole(H, value):
                raise ScenarioError(f"{grid} is not a whole multiple of {comp}.{name} = "
                                    f"{value:g} s ({src})")


def _whole(a: float, b: float) -> bool:
    """a = k b for an integer k >= 1, to a relative 1e-9."""
    k = round(a / b)
    return k >= 1 and abs(a - k * b) <= _REL * abs(a)


def check_disk(out: Path, need: int, what: str) -> None:
    """Refuse to write about `need` bytes (`what`: what they are) into the folder `out`, which
    may not exist yet, when its file system has less free space."""
    probe = Path(out).absolute()
    while not probe.exists():
        probe = probe.parent
    free = shutil.disk_usage(probe).free
    if need > free:
        raise ScenarioError(f"{what} would take about {_bytes(need)}, more than the {_bytes(free)} "
                            f"free in {probe}: shorten the run or record less often "
                            "(--no-disk-check, disk_check=False in the API, runs it anyway)")


def _bytes(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if n < 1000.0 or unit == "PB":
            return f"{n:.3g} {unit}"
        n /= 1000.0
