"""Compiled kernels: C versions of a model's hot path, loaded with ctypes when their shared
library is there, the Python code running otherwise.

A kernel does the same arithmetic as the Python it stands in for, in the same order, so the
two give the same bits: ISO C (`-std=c11`, so no contraction of a*b+c into a fused
multiply-add), no -ffast-math, and the libm that Python's `math` module calls. Tests run both
on the same inputs and compare them bit for bit (tests/test_kernels.py).

Where a kernel is looked for:
  * `$ADCS_KERNEL_DIR/<name>.so` when that variable is set (the tests build them there);
  * inside an FMU, `binaries/linux64/<name>.so` next to `resources/` (the build compiles
    `fmus/<model>/<name>.c` and `fmus/common/<name>.c` there; fmus/native/loader.py).
`ADCS_KERNELS=off` makes every model use its Python code (both are the product: the Python
is what runs on a platform without the binary).
"""
from __future__ import annotations

import ctypes
import functools
import os
import sys
from pathlib import Path


_LINUX64 = sys.platform.startswith("linux") and sys.maxsize > 2 ** 32
_instances: list[Path] = []    # binaries/linux64 of the FMU instances made in this process


def add_instance(resources) -> None:
    """An FMU instance's binaries/linux64 (beside its resources folder) is searched too. An
    FMU's package is imported once per process, from the first instance's unzip directory,
    which its host may delete before it makes the next instance: the kernels are then found in
    the folder of an instance that is still there."""
    if resources and _LINUX64:
        d = Path(resources).resolve().parent / "binaries" / "linux64"
        if d not in _instances:
            _instances.insert(0, d)


def _dirs() -> list[Path]:
    dirs = []
    if os.environ.get("ADCS_KERNEL_DIR"):
        dirs.append(Path(os.environ["ADCS_KERNEL_DIR"]))
    here = Path(__file__).resolve().parents
    # resources/<package>/common/kernels.py inside an unzipped FMU
    if len(here) > 3 and here[2].name == "resources" and _LINUX64:
        dirs.append(here[3] / "binaries" / "linux64")
    return dirs + _instances


def load(name: str):
    """The kernel `name` (a ctypes.CDLL), or None when it is switched off or absent."""
    for d in _dirs():
        path = d / f"{name}.so"
        if path.is_file():
            try:
                _loaded[name] = _open(str(path))
            except OSError:  # a binary this host cannot load (e.g. an older C library): the
                pass         # Python code gives the same bits, only slower
            break
    # The package's name is unique to its sources (fmus/build.py), so any instance's kernel
    # is the same binary (deterministic build); once loaded it stays, whatever is deleted, and
    # it is loaded even when switched off, so that an instance made with ADCS_KERNELS=off does
    # not leave the later ones without it.
    if os.environ.get("ADCS_KERNELS", "on").lower() == "off":
        return None
    return _loaded.get(name)


_loaded: dict[str, ctypes.CDLL] = {}


@functools.lru_cache(maxsize=None)
def _open(path: str):
    return ctypes.CDLL(path)


class KernelState:
    """Mixin of a model core whose state lives in its kernel while it runs (`self.kernel`, None
    without one; the kernel's `to_model(model)` copies the state back). The pickle (an FMU
    state) is the Python model's, and restoring binds a kernel again (`_bind_kernel()`), so a
    state saved with the kernel restores without it, and the other way round."""

    kernel = None

    def _bind_kernel(self):
        raise NotImplementedError

    def __getstate__(self):
        if self.kernel is not None:
            self.kernel.to_model(self)
        return {k: v for k, v in self.__dict__.items() if k != "kernel"}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self.kernel = self._bind_kernel()
