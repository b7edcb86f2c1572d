"""Pack the SSP archive: `python -m orchestration.ssp.package` writes build/ssp/CubeSatADCS.ssp.

Layout (SSP 1.0): SystemStructure.ssd and the parameter sets at the root (the SSD refers to
them by these relative paths), the three FMUs under resources/. The committed ssp/ files are
packed as they are, after checking that they match what orchestration.ssp.folder writes now.
Same inputs, same bytes: the FMUs' reproducible zip (fmus.archive.write_zip).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fmus.archive import write_zip
from orchestration.paths import ROOT
from orchestration.ssp.folder import stale_files
from orchestration.ssp.generate import COMPONENTS, SSP_DIR

FMU_DIR = ROOT / "build" / "fmus"
SSP_FILE = ROOT / "build" / "ssp" / "CubeSatADCS.ssp"


class PackageError(Exception):
    pass


def build_ssp(target: Path = SSP_FILE, fmu_dir: Path = FMU_DIR, ssp_dir: Path = SSP_DIR) -> Path:
    stale = stale_files(ssp_dir)
    if stale:
        raise PackageError(f"{', '.join(stale)} in {ssp_dir} out of date: run "
                           "`python -m orchestration.ssp.folder`")
    entries = {p.name: p.read_bytes() for p in sorted(ssp_dir.iterdir())
               if p.suffix in (".ssd", ".ssv")}
    for comp in COMPONENTS:
        fmu = fmu_dir / f"{comp.model_identifier}.fmu"
        if not fmu.exists():
            raise PackageError(f"{fmu} is missing: build the FMUs first (`python -m fmus.build`)")
        entries[comp.source] = fmu.read_bytes()
    return write_zip(target, entries)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmus", type=Path, default=FMU_DIR, help="folder with the built FMUs")
    ap.add_argument("--out", type=Path, default=SSP_FILE)
    args = ap.parse_args(argv)
    try:
        print(build_ssp(args.out, args.fmus))
    except PackageError as err:
        print(f"adcs-cosim: error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
