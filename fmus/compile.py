"""Compile a model's C core with the FMI wrapper into one shared library per platform.

    python -m fmus.compile Plant [--platform linux64|win64] [--out DIR]

The library exports the FMI 2.0 and FMI 3.0 co-simulation functions and the wrapper's own
adcs_* API (fmus/fmi/instance.h), so one binary serves the FMI 2.0 FMU, the FMI 3.0 FMU, the
Python flavour and the in-process engine, and they all give the same bits. Its sources: the
wrapper (fmus/fmi), the shared numerical code (fmus/common/*.c), the model (fmus/<folder>/*.c)
and vars.c / vars.h generated from the interface table (fmus/codegen.py).

The compile is deterministic: fixed flags, sources by relative path in a fixed order, no debug
information, so one compiler gives the same bytes on every build. ISO C11 without contraction
of a*b + c into a fused multiply-add, so linux64 and win64 differ only where their libm does.
"""
from __future__ import annotations

import argparse
import functools
import hashlib
import importlib
import os
import shutil
import subprocess
import sys
import tempfile
import uuid
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
FMI = HERE / "fmi"
COMMON = HERE / "common"



@dataclass(frozen=True)
class Model:
    """A model: its FMU model identifier, its source folder and its interface table."""
    identifier: str
    folder: Path
    interface_module: str
    table: str

    @property
    def interface(self):
        return getattr(importlib.import_module(self.interface_module), self.table)


MODELS = {m.identifier: m for m in (
    Model("Plant", HERE / "plant", "fmus.plant.interface", "PLANT"),
    Model("Sensors", HERE / "sensors", "fmus.sensors.interface", "SENSORS"),
    Model("AdcsFsw", HERE / "adcs_fsw", "fmus.adcs_fsw.interface", "ADCS_FSW"),
)}

PLATFORMS = {
    # platform: (compiler, extension, flags of its own, libraries)
    "linux64": ("cc", ".so", ("-fPIC", "-fvisibility=hidden"), ("-lm",)),
    "win64": ("x86_64-w64-mingw32-gcc", ".dll",
              # mingw's own C99 printf: the same number formatting as glibc's, and %zu; no link
              # time stamp and no image base hashed from the (temporary) output path: the same
              # sources give the same bytes
              ("-D__USE_MINGW_ANSI_STDIO=1", "-static-libgcc", "-Wl,--no-insert-timestamp",
               "-Wl,--disable-auto-image-base"), ()),
}
# -O3: a fifth less CPU per step than -O2 in the closed loop, and the same bits (GCC reorders no
# floating-point arithmetic without -ffast-math)
CFLAGS = ("-std=c11", "-O3", "-shared", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror")

_FMI_SOURCES = ("instance.c", "messages.c", "fmi2.c", "fmi3.c")


def model(m: "str | Model") -> Model:
    return MODELS[m] if isinstance(m, str) else m


def _model_c(directory: Path) -> list[Path]:
    return sorted(p for p in directory.glob("*.c") if not p.name.endswith("_kernel.c"))


def sources(m: "str | Model") -> list[Path]:
    """The hand-written C sources, wrapper first (vars.c comes from codegen)."""
    return [FMI / n for n in _FMI_SOURCES] + _model_c(COMMON) + _model_c(model(m).folder)


def headers(m: "str | Model") -> list[Path]:
    return (sorted(FMI.glob("*.h")) + sorted((FMI / "headers").glob("*.h")) + sorted(COMMON.glob("*.h"))
            + sorted(model(m).folder.glob("*.h")))


def guid(m: "str | Model") -> str:
    """From the hash of everything that makes the binary: the C, the interface tables and
    the generator."""
    m = model(m)
    h = hashlib.sha256()
    files = sources(m) + headers(m) + [m.folder / "interface.py", COMMON / "interface.py", HERE / "codegen.py"]
    for p in files:
        h.update(p.name.encode() + b"\0" + p.read_bytes() + b"\0")
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"cubesat-adcs/{m.identifier}/{h.hexdigest()}")) + "}"


def generated(m: "str | Model") -> dict[str, str]:
    """vars.h and vars.c of a model."""
    from .codegen import vars_header, vars_source
    m = model(m)
    return {"vars.h": vars_header(m.interface, m.identifier, guid(m)),
            "vars.c": vars_source(m.interface, m.identifier)}


def compiler(platform: str) -> str | None:
    cc = PLATFORMS[platform][0]
    if platform == "linux64":
        cc = os.environ.get("CC", cc)
    return shutil.which(cc)


@functools.lru_cache(maxsize=None)
def _compile(m: Model, platform: str, digest: str) -> bytes:
    cc = compiler(platform)
    if cc is None:
        raise RuntimeError(f"compiling {m.identifier} for {platform} needs {PLATFORMS[platform][0]}"
                           + (" (Debian: apt-get install gcc-mingw-w64-x86-64)" if platform == "win64" else ""))
    _, ext, own, libs = PLATFORMS[platform]
    with tempfile.TemporaryDirectory(prefix="adcs_cc_") as tmp:
        gen = Path(tmp) / "gen"
        gen.mkdir()
        for name, text in generated(m).items():
            (gen / name).write_text(text)
        # relative paths where they can be: the binary's bytes do not depend on the checkout's place
        srcs = [os.path.relpath(p, HERE) for p in sources(m)] + [str(gen / "vars.c")]
        includes = [x for d in (gen, FMI, FMI / "headers", COMMON, m.folder) for x in ("-I", os.path.relpath(d, HERE))]
        out = Path(tmp) / f"{m.identifier}{ext}"
        subprocess.run([cc, *CFLAGS, *own, *includes, "-o", str(out), *srcs, *libs], cwd=HERE, check=True)
        return out.read_bytes()


def binary(m: "str | Model", platform: str = "linux64") -> bytes:
    """The compiled library (once per process and source state)."""
    m = model(m)
    return _compile(m, platform, guid(m))


def write_binary(m: "str | Model", out_dir: Path, platform: str = "linux64") -> Path:
    m = model(m)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{m.identifier}{PLATFORMS[platform][1]}"
    data = binary(m, platform)
    if not path.exists() or path.read_bytes() != data:
        tmp = path.with_suffix(path.suffix + ".tmp")
        tmp.write_bytes(data)
        tmp.replace(path)
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("models", nargs="*", choices=[*MODELS, []])
    ap.add_argument("--platform", choices=PLATFORMS, default="linux64")
    ap.add_argument("--out", type=Path, default=HERE.parent / "build" / "lib")
    args = ap.parse_args(argv)
    for m in args.models or MODELS:
        print(write_binary(m, args.out / args.platform, args.platform))
    return 0


if __name__ == "__main__":
    sys.exit(main())
