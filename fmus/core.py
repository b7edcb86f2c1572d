"""A model's C core from Python, through its library's adcs_* API (fmus/fmi/instance.h).

    core = Core.load("Plant")                    # compiled on first use (fmus/compile.py)
    core.set({"J_B[1,1]": 0.06, "n_wheels": 3})  # FMI names, or base names with tuples
    core.initialize(start_time=0.0)
    core.step(0.0, 0.1)
    w = core.get("w_BI_B")                       # (w1, w2, w3)

The Python flavour of each FMU (pythonfmu), the in-process engine and the tests call the
cores this way: the same binary, the same bits as the FMUs. Errors raise CoreError with the
message the instance logged.
"""
from __future__ import annotations

import ctypes
from ctypes import POINTER, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path

from .common.interface import Interface

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
LOGGER = ctypes.CFUNCTYPE(None, c_void_p, c_int, c_char_p, c_char_p)


class CoreError(Exception):
    """A call the core refused or that failed; `status` is its FMI status, the message its log."""

    def __init__(self, call: str, status: int, message: str):
        self.call, self.status, self.message = call, status, message
        super().__init__(message or f"{call} returned status {status}")


def _declare(lib: ctypes.CDLL) -> ctypes.CDLL:
    inst = c_void_p
    sig = {
        "adcs_new": (inst, [c_char_p, LOGGER, c_void_p, c_int]),
        "adcs_free": (None, [inst]),
        "adcs_set_logging": (c_int, [inst, c_int, c_size_t, POINTER(c_char_p)]),
        "adcs_reset": (c_int, [inst]),
        "adcs_setup": (c_int, [inst, c_double]),
        "adcs_enter_init": (c_int, [inst]),
        "adcs_exit_init": (c_int, [inst]),
        "adcs_do_step": (c_int, [inst, c_double, c_double]),
        "adcs_terminate": (c_int, [inst]),
        "adcs_get_real": (c_int, [inst, POINTER(c_uint), c_size_t, POINTER(c_double)]),
        "adcs_set_real": (c_int, [inst, POINTER(c_uint), c_size_t, POINTER(c_double)]),
        "adcs_get_integer": (c_int, [inst, POINTER(c_uint), c_size_t, POINTER(c_int)]),
        "adcs_set_integer": (c_int, [inst, POINTER(c_uint), c_size_t, POINTER(c_int)]),
        "adcs_get_boolean": (c_int, [inst, POINTER(c_uint), c_size_t, POINTER(c_int)]),
        "adcs_set_boolean": (c_int, [inst, POINTER(c_uint), c_size_t, POINTER(c_int)]),
        "adcs_get_string": (c_int, [inst, POINTER(c_uint), c_size_t, POINTER(c_char_p)]),
        "adcs_set_string": (c_int, [inst, POINTER(c_uint), c_size_t, POINTER(c_char_p)]),
        "adcs_state_size": (c_size_t, []),
        "adcs_get_state": (c_int, [inst, c_void_p]),
        "adcs_set_state": (c_int, [inst, c_void_p]),
        "adcs_check_state": (c_int, [inst, c_void_p, c_size_t]),
        "adcs_values": (POINTER(c_double), [inst]),
        "adcs_time": (c_double, [inst]),
    }
    for name, (res, args) in sig.items():
        f = getattr(lib, name)
        f.restype, f.argtypes = res, args
    return lib


_libraries: dict[str, ctypes.CDLL] = {}


def library(path: Path) -> ctypes.CDLL:
    """A core library, loaded once per path; OSError if it is not one (no adcs_* API)."""
    key = str(Path(path).resolve())
    if key not in _libraries:
        lib = ctypes.CDLL(key)
        if not hasattr(lib, "adcs_do_step"):
            raise OSError(f"{path} has no adcs_* functions: not a model core of this project")
        _libraries[key] = _declare(lib)
    return _libraries[key]


class Core:
    """One instance of a model's C core."""

    def __init__(self, lib_path: Path, itf: Interface | None, name: str = "core", logging_on: bool = False,
                 logger=None):
        """`itf` gives the names of the variables (None: by value reference only, get_vr/set_vr);
        `logger(status, category, text)` sees every message as it is logged."""
        self.lib = library(lib_path)
        self.interface = itf
        self.messages: list[tuple[int, str, str]] = []  # (status, category, text) of every log call
        self._user_logger = logger

        def log(env, status, category, message):
            text = message.decode(errors="replace")
            self.messages.append((status, category.decode(), text))
            if status >= ERROR:
                self._error = text
            if self._user_logger is not None:
                self._user_logger(status, category.decode(), text)

        self._error = ""
        self._logger = LOGGER(log)   # kept alive as long as the instance
        self.handle = self.lib.adcs_new(name.encode(), self._logger, None, int(logging_on))
        if not self.handle:
            raise MemoryError("adcs_new failed")
        self._vr = {n: (itf.vr_of[var.name].start + k, var.type) for n, var, k in itf.scalars} if itf else {}

    @classmethod
    def load(cls, model, **kwargs) -> "Core":
        """An instance of a model (an identifier, or a fmus.compile.Model) compiled from this
        tree into build/lib/linux64."""
        from .compile import HERE, write_binary
        from .compile import model as spec
        m = spec(model)
        return cls(write_binary(m, HERE.parent / "build" / "lib" / "linux64"), m.interface, **kwargs)

    def __del__(self):
        handle, self.handle = getattr(self, "handle", None), None
        if handle:
            self.lib.adcs_free(handle)

    # ---------------------------------------------------------------- calls
    def _check(self, call: str, status: int) -> int:
        """Raise for a failed call, with the error it logged (_error is cleared after each)."""
        error, self._error = self._error, ""
        if status > WARNING:
            raise CoreError(call, status, error)
        return status

    def setup(self, start_time: float = 0.0):
        self._check("setup", self.lib.adcs_setup(self.handle, start_time))

    def enter_init(self):
        self._check("enter_init", self.lib.adcs_enter_init(self.handle))

    def exit_init(self):
        self._check("exit_init", self.lib.adcs_exit_init(self.handle))

    def initialize(self, start_time: float = 0.0, values: dict | None = None):
        """setup, enter, set `values`, exit."""
        self.setup(start_time)
        self.enter_init()
        if values:
            self.set(values)
        self.exit_init()

    def step(self, t: float, h: float):
        self._check("do_step", self.lib.adcs_do_step(self.handle, t, h))

    def reset(self):
        self._check("reset", self.lib.adcs_reset(self.handle))

    def terminate(self):
        self._check("terminate", self.lib.adcs_terminate(self.handle))

    def set_logging(self, on: bool, categories=()):
        arr = (c_char_p * max(1, len(categories)))(*[c.encode() for c in categories])
        self._check("set_logging", self.lib.adcs_set_logging(self.handle, int(on), len(categories), arr))

    # ---------------------------------------------------------------- values
    def _scalars(self, values: dict) -> list[tuple[str, object]]:
        out = []
        for name, value in values.items():
            if name in self._vr:
                out.append((name, value))
                continue
            var = self.interface.by_name.get(name)
            if var is None:
                raise KeyError(f"{self.interface.model_name} has no variable {name}")
            flat = [value] if not var.shape else [x for row in value for x in (row if isinstance(row, (tuple, list)) else [row])]
            if len(flat) != var.size:
                raise ValueError(f"{name}: {len(flat)} values for {var.size} scalars")
            out += list(zip(var.scalar_names(), flat))
        return out

    def set(self, values: dict):
        """Set scalars by FMI name, or whole variables by base name."""
        by_type: dict[str, list] = {}
        for name, value in self._scalars(values):
            vr, typ = self._vr[name]
            by_type.setdefault(typ, []).append((vr, value))
        for typ, items in by_type.items():
            self.set_vr(typ, [vr for vr, _ in items], [x for _, x in items])

    # ---------------------------------------------------------------- by value reference
    def get_vr(self, typ: str, vrs: list[int]) -> list:
        """The values of scalars of one type by value reference (an FMI getter's list)."""
        n = len(vrs)
        refs = (c_uint * n)(*vrs)
        if typ == "Real":
            out = (c_double * n)()
            self._check("get_real", self.lib.adcs_get_real(self.handle, refs, n, out))
            return list(out)
        if typ == "String":
            out = (c_char_p * n)()
            self._check("get_string", self.lib.adcs_get_string(self.handle, refs, n, out))
            return [x.decode() for x in out]
        out = (c_int * n)()
        f = self.lib.adcs_get_integer if typ == "Integer" else self.lib.adcs_get_boolean
        self._check(f"get_{typ.lower()}", f(self.handle, refs, n, out))
        return list(out) if typ == "Integer" else [bool(x) for x in out]

    def set_vr(self, typ: str, vrs: list[int], values: list):
        n = len(vrs)
        refs = (c_uint * n)(*vrs)
        if typ == "Real":
            vals = (c_double * n)(*values)
            self._check("set_real", self.lib.adcs_set_real(self.handle, refs, n, vals))
        elif typ == "String":
            vals = (c_char_p * n)(*[str(x).encode() for x in values])
            self._check("set_string", self.lib.adcs_set_string(self.handle, refs, n, vals))
        else:
            vals = (c_int * n)(*[int(x) for x in values])
            f = self.lib.adcs_set_integer if typ == "Integer" else self.lib.adcs_set_boolean
            self._check(f"set_{typ.lower()}", f(self.handle, refs, n, vals))

    def get_scalar(self, name: str):
        vr, typ = self._vr[name]
        return self.get_vr(typ, [vr])[0]

    def get(self, name: str):
        """A scalar by FMI name, or a whole variable by base name (a tuple, tuple of rows)."""
        if name in self._vr:
            return self.get_scalar(name)
        var = self.interface.by_name[name]
        return var.group([self.get_scalar(n) for n in var.scalar_names()])

    def outputs(self) -> dict:
        return {v.name: self.get(v.name) for v in self.interface.of("output")}

    # ---------------------------------------------------------------- FMU state
    def get_state(self) -> bytes:
        buf = ctypes.create_string_buffer(self.lib.adcs_state_size())
        self._check("get_state", self.lib.adcs_get_state(self.handle, buf))
        return buf.raw

    def set_state(self, state: bytes):
        buf = ctypes.create_string_buffer(bytes(state), len(state))
        self._check("check_state", self.lib.adcs_check_state(self.handle, buf, len(state)))
        self._check("set_state", self.lib.adcs_set_state(self.handle, buf))
