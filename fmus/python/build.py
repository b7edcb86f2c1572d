"""Pack pythonfmu FMUs: our models' Python flavour, and a component prototyped in Python.

    python -m fmus.python.build SCRIPT.py [--out DIR]     # a Prototype subclass in SCRIPT.py

The archive is pythonfmu's layout, written directly (reproducibly): resources/ holds the slave
script, the Python modules it needs and `slavemodule.txt` naming the script's module;
binaries/win64/<id>.dll is pythonfmu's binary and binaries/linux64/<id>.so our loader in front
of it (loader.c: it reports a rejected call as fmi2Error, never crashes after one, and
starts CPython when the host has none); pythonfmu's own Python package travels in resources/.
Our models' flavour also carries the model's compiled core in resources/core/<platform>/, which
fmus.python.slave.CoreSlave calls. A host needs CPython >= 3.11 (built as a shared library for a
C host) and nothing else.
"""
from __future__ import annotations

import argparse
import importlib.util
import inspect
import sys
import uuid
from pathlib import Path

from .. import compile as cc
from .. import model_description as md
from ..archive import documentation, write_zip
from .loader import PYTHONFMU_BINARY, loader_binary, pythonfmu_binary, pythonfmu_package

HERE = Path(__file__).resolve().parent
FMUS = HERE.parent
GENERATION_TOOL = "cubesat-adcs-fmus (pythonfmu 0.7.0)"

# the Python modules a slave imports: the slave, the core binding and the interface tables
_MODULES = ("__init__.py", "core.py", "common/__init__.py", "common/conasat.py", "common/interface.py",
            "python/__init__.py", "python/slave.py")


def _pythonfmu(model_identifier: str) -> dict[str, bytes]:
    """pythonfmu's binaries, and its Python package in resources/ (as its own builder embeds it:
    the host needs no pythonfmu)."""
    here = pythonfmu_package()
    win = here / "resources" / "binaries" / "win64" / "pythonfmu-export.dll"
    files = {f"resources/pythonfmu/{p.name}": p.read_bytes() for p in sorted(here.glob("*.py"))}
    return {**files, f"binaries/linux64/{model_identifier}.so": loader_binary(),
            f"binaries/linux64/{PYTHONFMU_BINARY}": pythonfmu_binary(),
            f"binaries/win64/{model_identifier}.dll": win.read_bytes()}


def _package(prefix: str, folders: list[str]) -> dict[str, bytes]:
    """resources/<prefix>fmus/...: the modules every slave needs and the given model folders'
    interface tables (empty __init__ files: the package's own would import more)."""
    files = {}
    for rel in _MODULES + tuple(f for d in folders for f in (f"{d}/__init__.py", f"{d}/interface.py")):
        path = FMUS / rel
        files[f"resources/{prefix}fmus/{rel}"] = b"" if path.name == "__init__.py" else path.read_bytes()
    if prefix:
        files[f"resources/{prefix.rstrip('/')}/__init__.py"] = b""
    return files


def _table(itf) -> bytes:
    """The interface table as a module of its own, written from the table object (wherever its
    source module lives and however it imports)."""
    rows = "".join(f"    {v!r},\n" for v in itf.variables)
    return (f"from .common.interface import Interface, Var\n\n"
            f"TABLE = Interface({itf.model_name!r}, {itf.description!r}, [\n{rows}])\n").encode()


def python_fmu(m: "str | cc.Model", out_dir: Path) -> Path:
    """Our model's Python flavour: build/fmus/python/<Model>.fmu."""
    m = cc.model(m)
    model_identifier = m.identifier
    guid = cc.guid(m)
    # a package named by the model and its hash: two FMUs (or two builds) in one process share
    # no module
    pkg = f"adcs_{model_identifier.lower()}_{uuid.UUID(guid.strip('{}')).hex[:12]}"
    script = (f"from {pkg}.fmus.python.slave import CoreSlave\n"
              f"from {pkg}.fmus.table import TABLE\n\n\n"
              f"class {model_identifier}(CoreSlave):\n"
              f"    interface = TABLE\n"
              f"    model_identifier = {model_identifier!r}\n\n"
              # pythonfmu 0.7.0's binary mishandles an inherited __init__: keep this shape
              f"    def __init__(self, **kwargs):\n"
              f"        super().__init__(**kwargs)\n")
    entries = _package(f"{pkg}/", [])
    entries[f"resources/{pkg}/fmus/table.py"] = _table(m.interface)
    entries[f"resources/{pkg}_slave.py"] = script.encode()
    entries["resources/slavemodule.txt"] = f"{pkg}_slave".encode()
    for platform, (_, ext, _, _) in cc.PLATFORMS.items():
        entries[f"resources/core/{platform}/{model_identifier}{ext}"] = cc.binary(m, platform)
    entries.update(_pythonfmu(model_identifier))
    entries["documentation/index.html"] = documentation(m)
    flavour_guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"cubesat-adcs/python/{guid}")) + "}"
    root = md.fmi2(m.interface, model_identifier, flavour_guid, [],
                   needs_execution_tool=True, generation_tool=GENERATION_TOOL)
    entries["modelDescription.xml"] = md.to_bytes(root)
    return write_zip(out_dir / f"{model_identifier}.fmu", entries)


def prototype_fmu(script: Path, out_dir: Path) -> Path:
    """An FMU of the Prototype subclass defined in `script` (its class name is the model
    identifier; the interface tables it uses travel with it)."""
    from .slave import Prototype
    spec = importlib.util.spec_from_file_location(script.stem, script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    classes = [c for _, c in inspect.getmembers(module, inspect.isclass)
               if issubclass(c, Prototype) and c is not Prototype and c.__module__ == module.__name__]
    if len(classes) != 1:
        raise ValueError(f"{script}: defines {len(classes)} Prototype subclasses; one is needed")
    cls = classes[0]
    folders = sorted({m.folder.name for m in cc.MODELS.values() if m.interface_module in script.read_text()})
    entries = _package("", folders)
    entries[f"resources/{script.name}"] = script.read_bytes()
    entries["resources/slavemodule.txt"] = script.stem.encode()
    entries.update(_pythonfmu(cls.__name__))
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"cubesat-adcs/prototype/{cls.__name__}/"
                                 f"{script.read_text()}")) + "}"
    root = md.fmi2(cls.interface, cls.__name__, guid, [], needs_execution_tool=True,
                   generation_tool=GENERATION_TOOL)
    root.set("description", (cls.__doc__ or cls.interface.description).strip().splitlines()[0])
    entries["modelDescription.xml"] = md.to_bytes(root)
    return write_zip(out_dir / f"{cls.__name__}.fmu", entries)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Pack a component prototyped in Python as an FMU")
    ap.add_argument("script", type=Path, help="a Python file defining one fmus.python.slave.Prototype subclass")
    ap.add_argument("--out", type=Path, default=FMUS.parent / "build" / "fmus" / "prototypes")
    args = ap.parse_args(argv)
    print(prototype_fmu(args.script, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
