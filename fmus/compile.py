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
from pathlib import Path

HERE = Path(__file__).resolve().parent
FMI = HERE / "fmi"
COMMON = HERE / "common"

# FMU model identifier -> source folder under fmus/, interface module, table name
MODELS = {
    "Plant": ("plant", "PLANT"),
    "Sensors": ("sensors", "SENSORS"),
    "AdcsFsw": ("adcs_fsw", "ADCS_FSW"),
}

PLATFORMS = {
    # platform: (compiler, extension, flags of its own, libraries)
    "linux64": ("cc", ".so", ("-fPIC", "-fvisibility=hidden"), ("-lm",)),
    "win64": ("x86_64-w64-mingw32-gcc", ".dll",
              # mingw's own C99 printf: the same number formatting as glibc's, and %zu
              ("-D__USE_MINGW_ANSI_STDIO=1", "-static-libgcc"), ()),
}
CFLAGS = ("-std=c11", "-O2", "-shared", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror")

_FMI_SOURCES = ("instance.c", "messages.c", "fmi2.c", "fmi3.c")


def folder(model_identifier: str) -> Path:
    return HERE / MODELS[model_identifier][0]


def interface(model_identifier: str):
    name, table = MODELS[model_identifier]
    return getattr(importlib.import_module(f"fmus.{name}.interface"), table)


def _model_c(directory: Path) -> list[Path]:
    return sorted(p for p in directory.glob("*.c") if not p.name.endswith("_kernel.c"))


def sources(model_identifier: str) -> list[Path]:
    """The hand-written C sources, wrapper first (vars.c comes from codegen)."""
    return [FMI / n for n in _FMI_SOURCES if (FMI / n).exists()] + _model_c(COMMON) + _model_c(folder(model_identifier))


def headers(model_identifier: str) -> list[Path]:
    return (sorted(FMI.glob("*.h")) + sorted((FMI / "headers").glob("*.h")) + sorted(COMMON.glob("*.h"))
            + sorted(folder(model_identifier).glob("*.h")))


def guid(model_identifier: str) -> str:
    """From the hash of everything that makes the binary: the C, the interface tables and
    the generator."""
    h = hashlib.sha256()
    files = sources(model_identifier) + headers(model_identifier) + [
        folder(model_identifier) / "interface.py", COMMON / "interface.py", HERE / "codegen.py"]
    for p in files:
        h.update(p.relative_to(HERE).as_posix().encode() + b"\0" + p.read_bytes() + b"\0")
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"cubesat-adcs/{model_identifier}/{h.hexdigest()}")) + "}"


def generated(model_identifier: str) -> dict[str, str]:
    """vars.h and vars.c of a model."""
    from .codegen import vars_header, vars_source
    itf = interface(model_identifier)
    return {"vars.h": vars_header(itf, model_identifier, guid(model_identifier)),
            "vars.c": vars_source(itf, model_identifier)}


def compiler(platform: str) -> str | None:
    cc = PLATFORMS[platform][0]
    if platform == "linux64":
        cc = os.environ.get("CC", cc)
    return shutil.which(cc)


@functools.lru_cache(maxsize=None)
def _compile(model_identifier: str, platform: str, digest: str) -> bytes:
    cc = compiler(platform)
    if cc is None:
        raise RuntimeError(f"compiling {model_identifier} for {platform} needs {PLATFORMS[platform][0]}"
                           + (" (Debian: apt-get install gcc-mingw-w64-x86-64)" if platform == "win64" else ""))
    _, ext, own, libs = PLATFORMS[platform]
    with tempfile.TemporaryDirectory(prefix="adcs_cc_") as tmp:
        gen = Path(tmp) / "gen"
        gen.mkdir()
        for name, text in generated(model_identifier).items():
            (gen / name).write_text(text)
        srcs = [os.path.relpath(p, HERE) for p in sources(model_identifier)] + [str(gen / "vars.c")]
        includes = ["-I", str(gen), "-I", "fmi", "-I", "fmi/headers", "-I", "common",
                    "-I", MODELS[model_identifier][0]]
        out = Path(tmp) / f"{model_identifier}{ext}"
        subprocess.run([cc, *CFLAGS, *own, *includes, "-o", str(out), *srcs, *libs], cwd=HERE, check=True)
        return out.read_bytes()


def binary(model_identifier: str, platform: str = "linux64") -> bytes:
    """The compiled library (once per process and source state)."""
    return _compile(model_identifier, platform, guid(model_identifier))


def write_binary(model_identifier: str, out_dir: Path, platform: str = "linux64") -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{model_identifier}{PLATFORMS[platform][1]}"
    data = binary(model_identifier, platform)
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
