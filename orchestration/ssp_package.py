"""Pack the SSP archive: `python -m orchestration.ssp_package` writes build/ssp/CubeSatADCS.ssp.

Layout (SSP 1.0): SystemStructure.ssd and the parameter sets at the root (the SSD refers to
them by these relative paths), the three FMUs under resources/. The committed ssp/ files are
packed as they are, after checking that they match what orchestration.ssp_gen generates now.
Same inputs, same bytes: sorted entries, a fixed date, fixed permissions.
"""
from __future__ import annotations

import argparse
import io
import sys
import zipfile
from pathlib import Path

from .ssp_gen import COMPONENTS, ROOT, SSP_DIR, stale_files

FMU_DIR = ROOT / "build" / "fmus"
SSP_FILE = ROOT / "build" / "ssp" / "CubeSatADCS.ssp"
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


class PackageError(Exception):
    pass


def build_ssp(target: Path = SSP_FILE, fmu_dir: Path = FMU_DIR, ssp_dir: Path = SSP_DIR) -> Path:
    stale = stale_files(ssp_dir)
    if stale:
        raise PackageError(f"{', '.join(stale)} in {ssp_dir} out of date: run "
                           "`python -m orchestration.ssp_gen`")
    entries = {p.name: p.read_bytes() for p in sorted(ssp_dir.iterdir())
               if p.suffix in (".ssd", ".ssv")}
    for comp in COMPONENTS:
        fmu = fmu_dir / f"{comp.model_identifier}.fmu"
        if not fmu.exists():
            raise PackageError(f"{fmu} is missing: build the FMUs first (`python -m fmus.build`)")
        entries[comp.source] = fmu.read_bytes()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, _ZIP_DATE)
            info.external_attr = 0o644 << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, entries[name])
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(target.name + ".tmp")
    tmp.write_bytes(buf.getvalue())
    tmp.replace(target)
    return target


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
