"""The C sources compiled for unit tests, with every function visible (the FMU binaries hide
all but the FMI and adcs_* functions), so a test calls an equation's C function directly:

    lib = clib.common()                     # fmus/common/*.c
    lib = clib.model("AdcsFsw")             # the wrapper, fmus/common and the model
    f = clib.fn(lib, "rot_qmul", None, clib.D4, clib.D4, clib.D4)
    q = clib.zeros(4); f(clib.arr(0, 0, 0, 1), clib.arr(0, 0, 0, 1), q)
    L = clib.functions(lib, {"rot_qmul": (None, clib.D4, clib.D4, clib.D4)})   # L.rot_qmul(...)

Each library is built once per source state, in a temporary folder of the session.
"""
from __future__ import annotations

import ctypes
import functools
import hashlib
import subprocess
import tempfile
from ctypes import POINTER, c_double
from pathlib import Path

from fmus import compile as cc

D = POINTER(c_double)
D3 = D4 = D9 = D    # documentation only: the length a function expects
_DIR = Path(tempfile.mkdtemp(prefix="adcs_clib_"))
_FLAGS = tuple(f for f in cc.CFLAGS) + ("-fPIC", "-g0")


def _build(name: str, sources: list[Path], generated: dict[str, str], includes: list[Path]) -> ctypes.CDLL:
    h = hashlib.sha256()
    for p in sources:
        h.update(p.read_bytes())
    for text in generated.values():
        h.update(text.encode())
    out = _DIR / f"{name}_{h.hexdigest()[:12]}.so"
    if not out.exists():
        gen = _DIR / f"gen_{name}"
        gen.mkdir(exist_ok=True)
        for fname, text in generated.items():
            (gen / fname).write_text(text)
        extra = [str(gen / "vars.c")] if generated else []
        inc = [x for d in [gen, *includes] for x in ("-I", str(d))]
        subprocess.run([cc.compiler("linux64") or "cc", *_FLAGS, *inc, "-o", str(out),
                        *map(str, sources), *extra, "-lm"], check=True)
    return ctypes.CDLL(str(out))


@functools.lru_cache(maxsize=None)
def common() -> ctypes.CDLL:
    return _build("common", cc._model_c(cc.COMMON), {}, [cc.COMMON])


@functools.lru_cache(maxsize=None)
def model(m) -> ctypes.CDLL:
    """A model (identifier or fmus.compile.Model) with the wrapper, every function visible."""
    m = cc.model(m)
    return _build(m.identifier, cc.sources(m), cc.generated(m), [cc.FMI, cc.FMI / "headers", cc.COMMON, m.folder])


def fn(lib: ctypes.CDLL, name: str, restype, *argtypes):
    """The C function `name` with these types: a function object of its own (lib[name] is a new
    one each time), so that two tests declaring one function with their own ctypes structs do
    not change each other's (getattr would hand both the library's one cached object)."""
    f = lib[name]
    f.restype, f.argtypes = restype, list(argtypes)
    return f


class functions:
    """The library's functions named in `signatures` (name -> (restype, *argtypes)) as
    attributes, each a function object of its own (fn); any other name is the library's."""

    def __init__(self, lib: ctypes.CDLL, signatures: dict[str, tuple]):
        self._lib = lib
        for name, (restype, *argtypes) in signatures.items():
            setattr(self, name, fn(lib, name, restype, *argtypes))

    def __getattr__(self, name):
        return getattr(self._lib, name)


def zeros(n: int):
    """A C double array of n zeros (for a function's output)."""
    return (c_double * n)()


def arr(*values):
    """A C double array of the values (numbers, or sequences of them, flattened)."""
    flat = [float(x) for v in values for x in (v if hasattr(v, "__len__") else [v])]
    return (c_double * len(flat))(*flat)
