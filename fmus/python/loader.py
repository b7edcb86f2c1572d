"""Build-time: compile fmi2_loader.c, the linux64 binary of the Python-flavour FMUs (see
README.md), which sits in front of pythonfmu's own binary (packed next to it as
pythonfmu-export.so). The compile is deterministic: relative source path, no debug information,
fixed flags, so one compiler gives the same bytes on every build.
"""
from __future__ import annotations

import functools
import importlib.metadata
import subprocess
import tempfile
from pathlib import Path

from ..compile import compiler

HERE = Path(__file__).resolve().parent
SOURCE = "loader.c"
PYTHONFMU_BINARY = "pythonfmu-export.so"  # the name fmi2_loader.c loads
CFLAGS = ("-std=c11", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall", "-Wextra",
          "-Werror", "-Wno-format-truncation")  # messages are cut to their buffers on purpose
LIBS = ("-ldl", "-lpthread")


@functools.lru_cache(maxsize=None)
def loader_binary() -> bytes:
    """The compiled loader (once per build process)."""
    cc = compiler("linux64")
    if cc is None:
        raise RuntimeError("building the FMUs needs a C compiler (cc, or $CC) for fmus/python/loader.c")
    with tempfile.TemporaryDirectory(prefix="adcs_loader_") as tmp:
        out = Path(tmp) / "loader.so"
        subprocess.run([cc, *CFLAGS, "-I", "../fmi/headers", "-o", str(out), SOURCE, *LIBS], cwd=HERE, check=True)
        return out.read_bytes()


def pythonfmu_package() -> Path:
    """The installed pythonfmu package (not a copy that an FMU loaded in this process put first
    on sys.path: those carry no binaries)."""
    return Path(importlib.metadata.distribution("pythonfmu").locate_file("pythonfmu"))


def pythonfmu_binary() -> bytes:
    return (pythonfmu_package() / "resources" / "binaries" / "linux64" / "libpythonfmu-export.so").read_bytes()
