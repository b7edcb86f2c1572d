"""Build-time: compile fmi2_loader.c into the linux64 binary of our FMUs (see README.md), and
each model's compiled kernels (fmus/common/kernels.py) next to it.

The loader becomes binaries/linux64/<modelIdentifier>.so and pythonfmu's own binary sits
next to it as pythonfmu-export.so; a kernel fmus/<model>/<name>.c or fmus/common/<name>.c
becomes binaries/linux64/<name>.so. The compile is deterministic: relative source path, no debug
information, fixed flags, so one compiler gives the same bytes on every build.
"""
from __future__ import annotations

import functools
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCE = "fmi2_loader.c"
PYTHONFMU_BINARY = "pythonfmu-export.so"  # the name fmi2_loader.c loads
CFLAGS = ("-std=c11", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall", "-Wextra",
          "-Werror", "-Wno-format-truncation")  # messages are cut to their buffers on purpose
LIBS = ("-ldl", "-lpthread")
# kernels: the same flags; ISO C already forbids contracting a*b+c into an FMA, said again here
# because the kernels' results must be the bits of the Python they replace
KERNEL_CFLAGS = (*CFLAGS, "-ffp-contract=off")
KERNEL_LIBS = ("-lm",)


def compiler() -> str | None:
    return shutil.which(os.environ.get("CC", "cc"))


@functools.lru_cache(maxsize=None)
def loader_binary() -> bytes:
    """The compiled loader (once per build process)."""
    cc = compiler()
    if cc is None:
        raise RuntimeError("building the FMUs needs a C compiler (cc, or $CC) for fmus/native/fmi2_loader.c")
    with tempfile.TemporaryDirectory(prefix="adcs_loader_") as tmp:
        out = Path(tmp) / "loader.so"
        subprocess.run([cc, *CFLAGS, "-o", str(out), SOURCE, *LIBS], cwd=HERE, check=True)
        return out.read_bytes()


@functools.lru_cache(maxsize=None)
def kernel_binary(source: Path) -> bytes:
    """A compiled kernel (once per build process and source)."""
    cc = compiler()
    if cc is None:
        raise RuntimeError(f"building the FMUs needs a C compiler (cc, or $CC) for {source.name}")
    with tempfile.TemporaryDirectory(prefix="adcs_kernel_") as tmp:
        out = Path(tmp) / "kernel.so"
        # fmus/common's headers (rotation_kernel.h) hold what several kernels share
        subprocess.run([cc, *KERNEL_CFLAGS, "-I", str(HERE.parent / "common"), "-o", str(out), source.name,
                        *KERNEL_LIBS], cwd=source.parent, check=True)
        return out.read_bytes()


def kernel_sources(folder: Path) -> list[Path]:
    """A model's kernels: every C file of fmus/common and of its source folder."""
    return sorted((folder.parent / "common").glob("*.c")) + sorted(folder.glob("*.c"))


def build_kernels(folder: Path, out_dir: Path) -> list[Path]:
    """Compile a model's kernels into out_dir (for the tests: kernels.py finds them through
    $ADCS_KERNEL_DIR)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for src in kernel_sources(folder):
        path = out_dir / f"{src.stem}.so"
        path.write_bytes(kernel_binary(src))
        paths.append(path)
    return paths


def pythonfmu_binary() -> bytes:
    import pythonfmu
    return (Path(pythonfmu.__file__).parent / "resources" / "binaries" / "linux64"
            / "libpythonfmu-export.so").read_bytes()


def linux64_binaries(model_identifier: str, folder: Path) -> dict[str, bytes]:
    """The FMU's binaries/linux64 entries: our loader under the model identifier, and the
    kernels of the model's source folder."""
    return {f"binaries/linux64/{model_identifier}.so": loader_binary(),
            f"binaries/linux64/{PYTHONFMU_BINARY}": pythonfmu_binary(),
            **{f"binaries/linux64/{src.stem}.so": kernel_binary(src) for src in kernel_sources(folder)}}
