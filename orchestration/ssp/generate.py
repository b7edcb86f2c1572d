"""The SSP system description, generated from the FMUs' interface tables: the SSD's tree and one
parameter file's tree per set and component (written to ssp/ by orchestration.ssp.folder).

The wiring rule is the project's contract: an input of one component is connected to the
output of the same name of another component. Inputs with no such output (failures, faults,
telecommands) are not SSP connectors: scenarios drive them by name.

Written for SSP 1.0 and for the readers that use it:
- every element carries the literal prefixes ssd:, ssc:, ssv: (libcosim 0.0.6 matches the
  prefixes, not the namespaces);
- every connector has a type element, Real connectors their unit; no Enumeration connectors,
  no nested systems and no system-level connectors; every connection runs output -> input;
- the DefaultExperiment carries the OSP FixedStepAlgorithm step (libcosim needs a step);
- CONASAT is the first parameter binding of every component (libcosim applies the first one
  by default) and parameter names are bare variable names;
- a component's binding holds only that component's parameters (`<set>_<component>.ssv`, the
  ParameterSet named after the set): libcosim warns about every name a component lacks;
- unconnected inputs are left out of the connector lists, so fmpy's own `get_connections`
  (which assumes every input connector is connected) also reads the system.
"""
from __future__ import annotations

from dataclasses import dataclass

from lxml import etree

from fmus.adcs_fsw.interface import ADCS_FSW
from fmus.common.interface import Interface, Var, flatten
from fmus.common.units import UNITS
from fmus.plant.interface import PLANT
from fmus.sensors.interface import SENSORS
from orchestration.paths import ROOT
from orchestration.ssp.parameter_sets import PARAMETER_SETS

SSP_DIR = ROOT / "ssp"
SYSTEM_NAME = "CubeSatADCS"
GENERATION_TOOL = "cubesat-adcs-fmus orchestration.ssp.generate"
BASE_STEP = 0.1            # s, the communication step the FMUs are designed for
DEFAULT_STOP = 18000.0     # s, the CONASAT nominal run of Carrara et al.

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
_BASE_ATTRS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad", "factor", "offset")


@dataclass(frozen=True)
class Component:
    name: str                  # element name in the SSD and in `--set component.variable`
    interface: Interface
    model_identifier: str      # build/fmus/<model_identifier>.fmu

    @property
    def source(self) -> str:
        return f"resources/{self.model_identifier}.fmu"


# Gauss-Seidel order of the master: sensors, flight software, plant (orchestration.engine.master).
COMPONENTS = (
    Component("plant", PLANT, "Plant"),
    Component("sensors", SENSORS, "Sensors"),
    Component("adcs_fsw", ADCS_FSW, "AdcsFsw"),
)
BY_NAME = {c.name: c for c in COMPONENTS}


@dataclass(frozen=True)
class Link:
    """A variable-level connection: start (output) -> end (input)."""
    start: Component
    start_var: Var
    end: Component
    end_var: Var

    def scalars(self) -> list[tuple[str, str]]:
        return list(zip(self.start_var.scalar_names(), self.end_var.scalar_names()))


def links() -> list[Link]:
    """Every connection of the system, by the same-name rule; checks type, shape and unit."""
    result = []
    for end in COMPONENTS:
        for var in end.interface.of("input"):
            sources = [(c, c.interface.by_name[var.name]) for c in COMPONENTS
                       if c is not end and var.name in c.interface.by_name
                       and c.interface.by_name[var.name].causality == "output"]
            if len(sources) > 1:
                raise ValueError(f"{end.name}.{var.name}: outputs of the same name in "
                                 f"{[c.name for c, _ in sources]}")
            if not sources:
                continue
            start, svar = sources[0]
            if (svar.type, svar.shape, svar.unit) != (var.type, var.shape, var.unit):
                raise ValueError(
                    f"{start.name}.{svar.name} ({svar.type}{list(svar.shape)} [{svar.unit}]) -> "
                    f"{end.name}.{var.name} ({var.type}{list(var.shape)} [{var.unit}]): mismatch")
            result.append(Link(start, svar, end, var))
    return result


def scenario_inputs() -> dict[str, list[Var]]:
    """Inputs of each component that no output feeds: driven by scenario events."""
    connected = {(l.end.name, l.end_var.name) for l in links()}
    return {c.name: [v for v in c.interface.of("input") if (c.name, v.name) not in connected]
            for c in COMPONENTS}


def connector_vars(component: Component) -> list[Var]:
    """The component's SSP connectors: its connected inputs, then all its outputs."""
    connected = {l.end_var.name for l in links() if l.end is component}
    return ([v for v in component.interface.of("input") if v.name in connected]
            + component.interface.of("output"))


# ---------------------------------------------------------------------------- values
def _text(var: Var, value) -> str:
    if var.type == "Real":
        return repr(float(value))
    if var.type == "Integer":
        if isinstance(value, bool) or int(value) != value:
            raise ValueError(f"{var.name}: {value!r} is not an integer")
        return str(int(value))
    if var.type == "Boolean":
        if not isinstance(value, bool):
            raise ValueError(f"{var.name}: {value!r} is not a boolean")
        return "true" if value else "false"
    return str(value)


def parameter_owners(set_name: str) -> dict[str, list[Component]]:
    """name -> the components that declare it as a parameter; checks every name is known and
    that its type and shape agree wherever it is declared."""
    owners = {}
    for name, value in PARAMETER_SETS[set_name].items():
        comps = [c for c in COMPONENTS if name in c.interface.by_name
                 and c.interface.by_name[name].causality == "parameter"]
        if not comps:
            raise ValueError(f"parameter set {set_name}: {name} is a parameter of no component")
        decl = {(c.interface.by_name[name].type, c.interface.by_name[name].shape) for c in comps}
        if len(decl) > 1:
            raise ValueError(f"parameter set {set_name}: {name} declared differently: {decl}")
        var = comps[0].interface.by_name[name]
        flat = list(flatten(value))
        if len(flat) != var.size:
            raise ValueError(f"parameter set {set_name}: {name} has {len(flat)} values, needs {var.size}")
        owners[name] = comps
    return owners


def scalar_parameters(set_name: str, component: Component | None = None) -> list[tuple[str, Var, object]]:
    """(FMI scalar name, variable, value) of every parameter in the set (of those `component`
    declares, if given), in set order."""
    owners = parameter_owners(set_name)
    rows = []
    for name, value in PARAMETER_SETS[set_name].items():
        if component is not None and not any(c is component for c in owners[name]):
            continue
        var = (component or owners[name][0]).interface.by_name[name]
        rows += list(zip(var.scalar_names(), [var] * var.size, flatten(value)))
    return rows


def ssv_name(set_name: str, component: Component) -> str:
    return f"{set_name}_{component.name}.ssv"


def bound_sets(component: Component) -> list[str]:
    """The sets with a parameter of `component`, CONASAT first (libcosim's default)."""
    return [s for s in PARAMETER_SETS if scalar_parameters(s, component)]



# ---------------------------------------------------------------------------- XML
def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _sub(parent, prefix: str, tag: str, **attrs):
    return etree.SubElement(parent, _q(prefix, tag), {k: str(v) for k, v in attrs.items()})


def _units(parent, prefix: str, names):
    units = _sub(parent, prefix, "Units")
    for name in sorted(names):
        u = _sub(units, "ssc", "Unit", name=name)
        base = UNITS[name]
        _sub(u, "ssc", "BaseUnit", **{k: (repr(float(base[k])) if k in ("factor", "offset")
                                          else str(int(base[k])))
                                      for k in _BASE_ATTRS if k in base})


# Diagram: the loop sensors -> adcs_fsw -> plant -> sensors, left to right (SSD coordinates).
_GEOMETRY = {"sensors": (0.0, 0.0, 60.0, 120.0), "adcs_fsw": (120.0, 0.0, 180.0, 120.0),
             "plant": (240.0, 0.0, 300.0, 120.0)}


def ssd_tree() -> etree._Element:
    root = etree.Element(_q("ssd", "SystemStructureDescription"),
                         {"version": "1.0", "name": SYSTEM_NAME, "generationTool": GENERATION_TOOL},
                         nsmap={**NS, "osp": OSP_NS})
    system = _sub(root, "ssd", "System", name=SYSTEM_NAME, description=(
        "CubeSat ADCS closed loop: the plant's truth feeds the sensors, the sensors' "
        "measurements feed the flight software, its commands drive the plant"))
    elements = _sub(system, "ssd", "Elements")
    used_units = set()
    for comp in COMPONENTS:
        el = _sub(elements, "ssd", "Component", name=comp.name,
                  type="application/x-fmu-sharedlibrary", source=comp.source,
                  description=comp.interface.description)
        conns = _sub(el, "ssd", "Connectors")
        scalars = [(n, v) for v in connector_vars(comp) for n in v.scalar_names()]
        n_in = sum(1 for _, v in scalars if v.causality == "input")
        n_out = len(scalars) - n_in
        k_in = k_out = 0
        for name, var in scalars:
            c = _sub(conns, "ssd", "Connector", name=name, kind=var.causality,
                     description=var.description)
            typed = _sub(c, "ssc", var.type)
            if var.type == "Real" and var.unit:
                typed.set("unit", var.unit)
                used_units.add(var.unit)
            if var.causality == "input":  # inputs on the left edge, outputs on the right
                k_in += 1
                _sub(c, "ssd", "ConnectorGeometry", x="0.0", y=repr(1.0 - k_in / (n_in + 1)))
            else:
                k_out += 1
                _sub(c, "ssd", "ConnectorGeometry", x="1.0", y=repr(1.0 - k_out / (n_out + 1)))
        x1, y1, x2, y2 = _GEOMETRY[comp.name]
        _sub(el, "ssd", "ElementGeometry", x1=x1, y1=y1, x2=x2, y2=y2)
        bindings = _sub(el, "ssd", "ParameterBindings")
        for set_name in bound_sets(comp):
            _sub(bindings, "ssd", "ParameterBinding", source=ssv_name(set_name, comp))
    connections = _sub(system, "ssd", "Connections")
    for link in links():
        for s, e in link.scalars():
            _sub(connections, "ssd", "Connection", startElement=link.start.name,
                 startConnector=s, endElement=link.end.name, endConnector=e)
    _sub(system, "ssd", "SystemGeometry", x1=-20.0, y1=-20.0, x2=320.0, y2=140.0)
    _units(root, "ssd", used_units)
    exp = _sub(root, "ssd", "DefaultExperiment", startTime=0.0, stopTime=DEFAULT_STOP)
    ann = _sub(_sub(exp, "ssd", "Annotations"), "ssc", "Annotation", type="com.opensimulationplatform")
    algo = etree.SubElement(ann, f"{{{OSP_NS}}}Algorithm")
    etree.SubElement(algo, f"{{{OSP_NS}}}FixedStepAlgorithm", baseStepSize=repr(BASE_STEP))
    return root


def ssv_tree(set_name: str, component: Component) -> etree._Element:
    root = etree.Element(_q("ssv", "ParameterSet"),
                         {"version": "1.0", "name": set_name, "generationTool": GENERATION_TOOL},
                         nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]})
    params = _sub(root, "ssv", "Parameters")
    used_units = set()
    for name, var, value in scalar_parameters(set_name, component):
        p = _sub(params, "ssv", "Parameter", name=name)
        typed = _sub(p, "ssv", var.type, value=_text(var, value))
        if var.type == "Real" and var.unit:
            typed.set("unit", var.unit)
            used_units.add(var.unit)
    _units(root, "ssv", used_units)
    return root


def xml_bytes(root) -> bytes:
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)
