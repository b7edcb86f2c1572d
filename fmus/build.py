"""Build the FMUs reproducibly: `python -m fmus.build [--out build/fmus] [names...]`.

For each model (fmus/compile.py MODELS):
  build/fmus/<Model>.fmu          native FMI 2.0: binaries/linux64 and win64, sources/
  build/fmus/fmi3/<Model>.fmu     native FMI 3.0: binaries/x86_64-linux and x86_64-windows,
                                  sources/ with buildDescription.xml
  build/fmus/python/<Model>.fmu   the Python flavour: pythonfmu over the same C core
                                  (fmus/python), for Python hosts and as the template for a
                                  component prototyped in Python
The native FMUs need nothing on the host. One compiled library per platform serves all three
(it exports the FMI 2.0, FMI 3.0 and adcs_* functions), so they give the same bits. The same
sources give the same bytes: the GUID comes from the sources' hash, the compile is
deterministic, zip entries are sorted with a fixed date and fixed permissions.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import compile as cc
from . import model_description as md
from .archive import documentation, write_zip

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
DEFAULT_OUT = ROOT / "build" / "fmus"
PLATFORMS3 = {"linux64": "x86_64-linux", "win64": "x86_64-windows"}


def source_files(m: cc.Model) -> dict[str, bytes]:
    """sources/ of the FMUs, flat: every C file and header the binary is compiled from, with the
    generated vars.h / vars.c and the FMI headers."""
    files: dict[str, bytes] = {}
    for p in cc.sources(m) + cc.headers(m):
        if p.name in files:
            raise RuntimeError(f"{m.identifier}: two sources named {p.name}: sources/ is one folder")
        files[p.name] = p.read_bytes()
    for name, text in cc.generated(m).items():
        files[name] = text.encode()
    return dict(sorted(files.items()))


def native_fmu(m: "str | cc.Model", fmi_version: int, out_dir: Path = DEFAULT_OUT) -> Path:
    m = cc.model(m)
    guid = cc.guid(m)
    sources = source_files(m)
    compiled = [n for n in sources if n.endswith(".c")]
    entries = {f"sources/{n}": data for n, data in sources.items()}
    entries["documentation/index.html"] = documentation(m)
    for platform, (_, ext, _, _) in cc.PLATFORMS.items():
        folder = platform if fmi_version == 2 else PLATFORMS3[platform]
        entries[f"binaries/{folder}/{m.identifier}{ext}"] = cc.binary(m, platform)
    if fmi_version == 2:
        root = md.fmi2(m.interface, m.identifier, guid, compiled)
        target = out_dir / f"{m.identifier}.fmu"
    else:
        root = md.fmi3(m.interface, m.identifier, guid)
        entries["sources/buildDescription.xml"] = md.to_bytes(md.build_description(m.identifier, compiled))
        target = out_dir / "fmi3" / f"{m.identifier}.fmu"
    entries["modelDescription.xml"] = md.to_bytes(root)
    return write_zip(target, entries)


def build(m: "str | cc.Model", out_dir: Path = DEFAULT_OUT) -> list[Path]:
    from .python.build import python_fmu
    return [native_fmu(m, 2, out_dir), native_fmu(m, 3, out_dir), python_fmu(m, out_dir / "python")]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", choices=[*cc.MODELS, []], help="FMUs to build (default: all)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args(argv)
    for name in args.names or cc.MODELS:
        for path in build(name, args.out):
            print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
