"""The committed ssp/ folder: `python -m orchestration.ssp.folder [--check]` writes (or checks)
ssp/SystemStructure.ssd, one parameter file per set and component (ssp/CONASAT_plant.ssv, ...)
and ssp/README.md, as orchestration.ssp.generate and orchestration.ssp.readme make them.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from orchestration.ssp.generate import (
    COMPONENTS,
    SSP_DIR,
    bound_sets,
    ssd_tree,
    ssv_name,
    ssv_tree,
    xml_bytes,
)
from orchestration.ssp.readme import render


def generated_files() -> dict[str, bytes]:
    files = {"SystemStructure.ssd": xml_bytes(ssd_tree())}
    for comp in COMPONENTS:
        for set_name in bound_sets(comp):
            files[ssv_name(set_name, comp)] = xml_bytes(ssv_tree(set_name, comp))
    files["README.md"] = render().encode()
    return files


def _extra_files(out_dir: Path, generated) -> list[Path]:
    """SSP files in out_dir the generator no longer writes (the archive would pack them)."""
    return [p for p in sorted(out_dir.glob("*.ss[dv]")) if p.name not in generated] if out_dir.exists() else []


def stale_files(out_dir: Path = SSP_DIR) -> list[str]:
    """Files in out_dir that differ from what the generator writes now, or that it no longer
    writes."""
    generated = generated_files()
    return [name for name, data in generated.items()
            if not (out_dir / name).exists() or (out_dir / name).read_bytes() != data] + \
        [p.name for p in _extra_files(out_dir, generated)]


def write(out_dir: Path = SSP_DIR) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    generated = generated_files()
    for path in _extra_files(out_dir, generated):
        path.unlink()
    written = []
    for name, data in generated.items():
        path = out_dir / name
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_bytes(data)
        tmp.replace(path)
        written.append(path)
    return written


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if ssp/ is not up to date")
    ap.add_argument("--out", type=Path, default=SSP_DIR)
    args = ap.parse_args(argv)
    if args.check:
        stale = stale_files(args.out)
        for name in stale:
            print(f"{args.out / name} is out of date: run `python -m orchestration.ssp.folder`")
        return 1 if stale else 0
    for path in write(args.out):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
