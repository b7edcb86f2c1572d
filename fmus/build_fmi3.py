"""Build FMI 3.0 versions of the FMUs: `python -m fmus.build_fmi3 [--out build/fmus3] [names...]`.

Same model cores and interface tables as the FMI 2.0 build (fmus/build.py), wrapped by
fmus/common/fmi3.py and packed with pythonfmu3 (a development dependency, not needed by
the FMI 2.0 FMUs). Vectors and matrices become FMI 3.0 arrays (`w_BI_B` with
<Dimension start="3"/>) instead of FMI 2.0's structured scalars (`w_BI_B[1]`). The package
name inside resources/ is `adcs_<name>3_<source hash>`, so an FMI 2.0 and an FMI 3.0 build
of one model load side by side. Reproducible like the FMI 2.0 build (fixed GUID from the
sources' hash, sorted zip entries, fixed dates).

pythonfmu3 0.3.4 ships only its own binary (binaries/x86_64-linux, x86_64-windows): it
resolves CPython from the host process, so these FMUs load into Python hosts (fmpy) only;
fmus/native's loader exists for FMI 2.0 only.
"""
from __future__ import annotations

import argparse
import importlib
import shutil
import sys
import tempfile
import uuid
from pathlib import Path
from xml.dom.minidom import parseString
from xml.etree.ElementTree import Element, SubElement, tostring

from .build import FMUS, HERE, ROOT, _documentation, _rewrite, _sources, package_name, source_hash

DEFAULT_OUT = ROOT / "build" / "fmus3"
_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}


def _start_text(var) -> str:
    flat = var.flat_start()
    if var.type == "Boolean":
        return " ".join(str(bool(x)).lower() for x in flat)
    if var.type == "Real":
        return " ".join(repr(float(x)) for x in flat)
    return " ".join(str(int(x)) for x in flat)


def model_description3(interface, model_identifier: str, token: str, version: str) -> Element:
    """The FMI 3.0 modelDescription for `interface` (value references as fmus/common/fmi3.py)."""
    from .common.fmi import model_description
    fmi2 = model_description(interface, model_identifier, token, "1970-01-01T00:00:00Z", version)
    root = Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": interface.model_name, "instantiationToken": token,
        "description": interface.description, "version": version,
        "generationTool": "cubesat-adcs-fmus (pythonfmu3 0.3.4)",
        "generationDateAndTime": "1970-01-01T00:00:00Z", "variableNamingConvention": "structured"})
    SubElement(root, "CoSimulation", {
        "modelIdentifier": model_identifier,
        "needsExecutionTool": "true",  # a CPython with numpy in the host process
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canGetAndSetFMUState": "true",
        "canSerializeFMUState": "true",
        "providesDirectionalDerivatives": "false",
        "canHandleVariableCommunicationStepSize": "true",
        "hasEventMode": "false",
        "providesIntermediateUpdate": "false"})
    root.append(fmi2.find("UnitDefinitions"))  # same unit table, same XML in FMI 3.0
    root.append(fmi2.find("LogCategories"))
    variables = SubElement(root, "ModelVariables")
    SubElement(variables, "Float64", {"name": "time", "valueReference": "0", "causality": "independent",
                                      "variability": "continuous", "description": "Simulation time",
                                      "unit": "s"})
    outputs = []
    for vr, var in enumerate(interface.variables, start=1):
        attrs = {"name": var.name, "valueReference": str(vr), "description": var.description,
                 "causality": var.causality, "variability": var.variability}
        if var.causality == "output":
            attrs["initial"] = "calculated"
            outputs.append(vr)
        else:
            if var.causality == "parameter":
                attrs["initial"] = "exact"
            if var.type != "String":
                attrs["start"] = _start_text(var)
        if var.type == "Real" and var.unit:
            attrs["unit"] = var.unit
        node = SubElement(variables, _TYPES[var.type], attrs)
        for n in var.shape:
            SubElement(node, "Dimension", {"start": str(n)})
        if var.type == "String" and var.causality != "output":
            SubElement(node, "Start", {"value": str(var.start)})
    structure = SubElement(root, "ModelStructure")
    for tag in ("Output", "InitialUnknown"):
        for vr in outputs:
            SubElement(structure, tag, {"valueReference": str(vr)})
    return root


def _slave_names(folder: str) -> tuple[str, str, type]:
    """(interface constant name, model class name, FMI 2.0 slave class) of fmus/<folder>/fmu.py."""
    fmu = importlib.import_module(f"fmus.{folder}.fmu")
    slave = next(c for c in vars(fmu).values() if isinstance(c, type) and hasattr(c, "model_class")
                 and c.__module__ == fmu.__name__)
    itf_mod = importlib.import_module(f"fmus.{folder}.interface")
    itf_name = next(n for n, v in vars(itf_mod).items() if v is slave.interface)
    return itf_name, slave.model_class.__name__, slave


def build_fmu3(model_identifier: str, out_dir: Path = DEFAULT_OUT) -> Path:
    from pythonfmu3.builder import FmuBuilder

    folder = FMUS[model_identifier]
    digest = source_hash(folder)
    itf_name, model_name, slave = _slave_names(folder)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{model_identifier}.fmu"
    with tempfile.TemporaryDirectory(prefix="adcs_build3_") as tmp:
        stage = Path(tmp) / "stage"
        pkg = stage / package_name(f"{model_identifier}3", digest)
        for p in _sources(folder):
            dst = pkg / p.relative_to(HERE)
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(p, dst)
        for d in [pkg, *[x for x in pkg.rglob("*") if x.is_dir()]]:
            (d / "__init__.py").touch()
        script = stage / f"{pkg.name}_slave.py"
        # pythonfmu3 finds the class by a regex that wants "Fmi3Slave" among its bases
        script.write_text(
            "from pythonfmu3 import Fmi3Slave\n"
            f"from {pkg.name}.common.fmi3 import AdcsSlave3\n"
            f"from {pkg.name}.{folder}.interface import {itf_name}\n"
            f"from {pkg.name}.{folder}.model import {model_name}\n\n\n"
            f"class {model_identifier}(AdcsSlave3, Fmi3Slave):\n"
            f"    interface = {itf_name}\n"
            f"    model_class = {model_name}\n\n"
            f"    def __init__(self, **kwargs):\n"
            f"        super().__init__(**kwargs)\n")
        raw_dir = Path(tmp) / "raw"
        raw = FmuBuilder.build_FMU(script, dest=raw_dir, project_files=[pkg])
        token = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"cubesat-adcs/fmi3/{model_identifier}/{digest}")) + "}"
        md = model_description3(slave.interface, model_identifier, token, slave.fmu_version)
        md_bytes = parseString(tostring(md, "UTF-8")).toprettyxml(indent="  ", encoding="UTF-8")
        doc = _documentation(model_identifier, folder, slave.interface).encode()
        _rewrite(raw, target, {"modelDescription.xml": md_bytes, "documentation/index.html": doc})
    return target


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", choices=[*FMUS, []], help="FMUs to build (default: all)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args(argv)
    for name in args.names or [n for n in FMUS if (HERE / FMUS[n] / "model.py").exists()]:
        print(build_fmu3(name, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
