"""The modelDescription.xml of each FMU, FMI 2.0 and FMI 3.0, and the FMI 3.0
buildDescription.xml, written from the interface tables.

FMI 2.0 value references are the interface's scalars numbered from 0 (structured names
`w_BI_B[1]`); FMI 3.0 ones are 0 for `time` and k for the k-th variable, an array where the
table has a vector or matrix (fmus/fmi/fmi3.c). Both describe the same connectors in the same
units, so a host may use either.
"""
from __future__ import annotations

from xml.dom.minidom import parseString
from xml.etree.ElementTree import Element, SubElement, tostring

from .common.interface import Interface, Var
from .common.units import BASE_ORDER, UNITS

GENERATION_TOOL = "cubesat-adcs-fmus"
DATE = "1970-01-01T00:00:00Z"  # fixed: the same sources give the same bytes
VERSION = "0.2.0"
# what `fmpy simulate X.fmu` does with no options: 100 s at the step the models are tuned for
DEFAULT_EXPERIMENT = {"startTime": "0.0", "stopTime": "100.0", "stepSize": "0.1"}
LOG_CATEGORIES = {
    "logStatusError": "Errors: invalid parameters and inputs, refused calls (always logged)",
    "logStatusWarning": "Warnings",
    "logEvents": "Model events: mode changes and what caused them",
    "logCalls": "Every FMI call of the life cycle and doStep, with its arguments (off unless asked for "
                "by fmi2SetDebugLogging: loggingOn at instantiation leaves it off)",
}
_TYPES3 = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}


def _num(x) -> str:
    return repr(float(x)) if isinstance(x, float) else str(x)


def _start(var: Var, x) -> str:
    if var.type == "Boolean":
        return str(bool(x)).lower()
    if var.type == "Real":
        return repr(float(x))
    return str(x) if var.type == "String" else str(int(x))


def _units(root: Element, names: list[str], model_name: str):
    units = SubElement(root, "UnitDefinitions")
    for name in sorted(names):
        if name not in UNITS:
            raise ValueError(f"{model_name}: unit {name!r} missing from fmus.common.units.UNITS")
        base = UNITS[name]
        u = SubElement(units, "Unit", {"name": name})
        # FMI exponents are integers: a unit such as rad/sqrt(s) is declared by name only
        if all(float(base[k]).is_integer() for k in base if k not in ("factor", "offset")):
            SubElement(u, "BaseUnit", {k: _num(base[k]) for k in BASE_ORDER if k in base})


def _log_categories(root: Element):
    cats = SubElement(root, "LogCategories")
    for name, text in LOG_CATEGORIES.items():
        SubElement(cats, "Category", {"name": name, "description": text})


def _attrs(var: Var) -> dict:
    attrs = {"causality": var.causality, "variability": var.variability}
    if var.causality == "output":
        attrs["initial"] = "calculated"
    elif var.causality == "parameter":
        attrs["initial"] = "exact"
    return attrs


def fmi2(itf: Interface, model_identifier: str, guid: str, sources: list[str],
         needs_execution_tool: bool = False, generation_tool: str = GENERATION_TOOL) -> Element:
    root = Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": itf.model_name, "guid": guid, "description": itf.description,
        "version": VERSION, "generationTool": generation_tool, "generationDateAndTime": DATE,
        "variableNamingConvention": "structured", "numberOfEventIndicators": "0"})
    cs = SubElement(root, "CoSimulation", {
        "modelIdentifier": model_identifier,
        "needsExecutionTool": str(needs_execution_tool).lower(),
        "canHandleVariableCommunicationStepSize": "true",
        "canInterpolateInputs": "false",
        "maxOutputDerivativeOrder": "0",
        "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "true",
        "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true",
        "providesDirectionalDerivative": "false"})
    if sources:
        files = SubElement(cs, "SourceFiles")
        for name in sources:
            SubElement(files, "File", {"name": name})
    _units(root, itf.units(), itf.model_name)
    _log_categories(root)
    SubElement(root, "DefaultExperiment", DEFAULT_EXPERIMENT)
    variables = SubElement(root, "ModelVariables")
    outputs = []
    for vr, (name, var, k) in enumerate(itf.scalars):
        sv = SubElement(variables, "ScalarVariable", {"name": name, "valueReference": str(vr),
                                                      "description": var.description, **_attrs(var)})
        typed = {}
        if var.causality == "output":
            outputs.append(vr + 1)
        else:
            typed["start"] = _start(var, var.flat_start()[k])
        if var.type == "Real" and var.unit:
            typed["unit"] = var.unit
        SubElement(sv, var.type, typed)
    structure = SubElement(root, "ModelStructure")
    for tag in ("Outputs", "InitialUnknowns"):
        node = SubElement(structure, tag)
        for index in outputs:
            SubElement(node, "Unknown", {"index": str(index)})
    return root


def fmi3(itf: Interface, model_identifier: str, token: str) -> Element:
    root = Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": itf.model_name, "instantiationToken": token,
        "description": itf.description, "version": VERSION, "generationTool": GENERATION_TOOL,
        "generationDateAndTime": DATE, "variableNamingConvention": "structured"})
    SubElement(root, "CoSimulation", {
        "modelIdentifier": model_identifier,
        "needsExecutionTool": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canGetAndSetFMUState": "true",
        "canSerializeFMUState": "true",
        "providesDirectionalDerivatives": "false",
        "providesAdjointDerivatives": "false",
        "canHandleVariableCommunicationStepSize": "true",
        "maxOutputDerivativeOrder": "0",
        "providesIntermediateUpdate": "false",
        "mightReturnEarlyFromDoStep": "false",
        "hasEventMode": "false"})
    _units(root, {*itf.units(), "s"}, itf.model_name)   # "s": the unit of time
    _log_categories(root)
    SubElement(root, "DefaultExperiment", DEFAULT_EXPERIMENT)
    variables = SubElement(root, "ModelVariables")
    SubElement(variables, "Float64", {"name": "time", "valueReference": "0", "causality": "independent",
                                      "variability": "continuous", "description": "Simulation time",
                                      "unit": "s"})
    outputs = []
    for vr, var in enumerate(itf.variables, start=1):
        attrs = {"name": var.name, "valueReference": str(vr), "description": var.description, **_attrs(var)}
        if var.causality == "output":
            outputs.append(vr)
        elif var.type != "String":
            attrs["start"] = " ".join(_start(var, x) for x in var.flat_start())
        if var.type == "Real" and var.unit:
            attrs["unit"] = var.unit
        node = SubElement(variables, _TYPES3[var.type], attrs)
        if var.type == "String" and var.causality != "output":
            SubElement(node, "Start", {"value": var.start})
        for n in var.shape:
            SubElement(node, "Dimension", {"start": str(n)})
    structure = SubElement(root, "ModelStructure")
    for vr in outputs:
        SubElement(structure, "Output", {"valueReference": str(vr)})
    for vr in outputs:
        SubElement(structure, "InitialUnknown", {"valueReference": str(vr)})
    return root


def build_description(model_identifier: str, sources: list[str]) -> Element:
    """sources/buildDescription.xml: every file in sources/ (one folder) compiled as C11."""
    root = Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = SubElement(root, "BuildConfiguration", {"modelIdentifier": model_identifier})
    files = SubElement(config, "SourceFileSet", {"language": "C11", "compilerOptions": "-ffp-contract=off"})
    for name in sources:
        SubElement(files, "SourceFile", {"name": name})
    return root


def to_bytes(root: Element) -> bytes:
    return parseString(tostring(root, "UTF-8")).toprettyxml(indent="  ", encoding="UTF-8")
