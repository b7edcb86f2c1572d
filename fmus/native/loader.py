"""Build-time: compile fmi2_loader.c into the linux64 binary of our FMUs (see README.md).

The loader becomes binaries/linux64/<modelIdentifier>.so and pythonfmu's own binary sits
next to it as pythonfmu-export.so. The compile is deterministic: relative source path, no
debug information, fixed flags, so one compiler gives the same bytes on every build.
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


def pythonfmu_binary() -> bytes:
    import pythonfmu
    return (Path(pythonfmu.__file__).parent / "resources" / "binaries" / "linux64"
            / "libpythonfmu-export.so").read_bytes()


def linux64_binaries(model_identifier: str) -> dict[str, bytes]:
    """The FMU's binaries/linux64 entries: our loader under the model identifier."""
    return {f"binaries/linux64/{model_identifier}.so": loader_binary(),
            f"binaries/linux64/{PYTHONFMU_BINARY}": pythonfmu_binary()}
