"""Point built Python-flavour FMUs at a Python interpreter for non-Python hosts on this machine:
`python -m fmus.python.deploy build/fmus/python/*.fmu [--python PATH]`.

Writes resources/python_host.txt (the interpreter's absolute path, default: the one running
this command) into each FMU in place. The loader tries it after ADCS_FMU_PYTHON. The build
itself records no path, so that its bytes do not depend on the machine.
"""
from __future__ import annotations

import argparse
import os
import sys
import zipfile
from pathlib import Path

from fmus.archive import write_zip

ENTRY = "resources/python_host.txt"


def deploy(fmu: Path, python: str) -> None:
    with zipfile.ZipFile(fmu) as z:
        entries = {name: z.read(name) for name in z.namelist()}
    entries[ENTRY] = (os.path.abspath(python) + "\n").encode()
    write_zip(Path(fmu), entries)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fmus", nargs="+", type=Path)
    ap.add_argument("--python", default=sys.executable,
                    help="python executable or venv directory (default: this interpreter)")
    args = ap.parse_args(argv)
    for fmu in args.fmus:
        deploy(fmu, args.python)
        print(f"{fmu}: {ENTRY} -> {os.path.abspath(args.python)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
