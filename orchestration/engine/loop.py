"""The master's loop in C (loop.c): Master.run hands it each stretch of steps between the
points where Python is needed (events, progress, the stop). It makes the same calls in the same
order on the same buses as the Python loop (master.py), so the results are the same bits; the
Python loop runs instead where no C compiler is found.

The calls are each instance's own: the FMU's fmi2Get*/fmi2Set*/fmi2DoStep (the functions fmpy
loaded, engine "fmi") or the core's adcs_* of the same signatures (engine "inprocess"), so any
FMU, ours or a vendor's, runs in it.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
import tempfile
from ctypes import POINTER, c_double, c_int64, c_void_p
from pathlib import Path

import numpy as np

from orchestration.errors import FmuCallError

SOURCE = Path(__file__).resolve().parent / "loop.c"
MAX_COMP = 8
MAX_ROWS = 256   # rows held before they go to the recorder
_DONE, _ROWS_FULL, _FAILED = range(3)
_DO_STEP = 100
_FLAGS = ("-std=c11", "-O2", "-shared", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra")


class _Xfer(ctypes.Structure):
    _fields_ = [("fn", c_void_p), ("vr", c_void_p), ("n", c_int64), ("ptr", c_void_p), ("idx", c_void_p),
                ("bus", c_void_p), ("is_int", c_int64), ("call", c_int64)]


class _Comp(ctypes.Structure):
    _fields_ = [("c", c_void_p), ("step4", c_void_p), ("step3", c_void_p), ("multiple", c_int64),
                ("sets", POINTER(_Xfer)), ("gets", POINTER(_Xfer)), ("rec_gets", POINTER(_Xfer)),
                ("n_sets", c_int64), ("n_gets", c_int64), ("n_rec_gets", c_int64),
                ("step_s", c_double), ("exchange_s", c_double)]


class _Loop(ctypes.Structure):
    _fields_ = [("comp", _Comp * MAX_COMP), ("n_comp", c_int64), ("jacobi", c_int64), ("n_steps", c_int64),
                ("t0", c_double), ("h", c_double), ("n", c_int64), ("every", c_int64), ("n_rec", c_int64),
                ("rec_idx", c_void_p), ("rec_is_int", c_void_p), ("real_bus", c_void_p), ("int_bus", c_void_p),
                ("rows", POINTER(c_double)), ("row_step", POINTER(c_int64)), ("n_rows", c_int64),
                ("max_rows", c_int64), ("fail_comp", c_int64), ("fail_call", c_int64), ("fail_status", c_int64),
                ("clock", c_double)]


_LIB = False   # not looked for yet


def _library():
    """loop.c compiled once per source (a cache file named by its hash), or None without a C
    compiler: the master's Python loop then runs, with the same results."""
    global _LIB
    if _LIB is False:
        from fmus.compile import compiler
        _LIB = None
        cc = compiler("linux64")
        if cc is not None:
            digest = hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:16]
            path = Path(tempfile.gettempdir()) / f"adcs-loop-{os.getuid()}" / f"loop-{digest}.so"
            if not path.exists():
                path.parent.mkdir(parents=True, exist_ok=True)
                part = path.with_suffix(f".{os.getpid()}.part")
                subprocess.run([cc, *_FLAGS, "-o", str(part), str(SOURCE)], check=True)
                part.replace(path)    # atomic: campaign workers may build it at once
            lib = ctypes.CDLL(str(path))
            for name, struct in (("loop_size", _Loop), ("comp_size", _Comp), ("xfer_size", _Xfer)):
                fn = getattr(lib, name)
                fn.restype = c_int64
                if fn() != ctypes.sizeof(struct):
                    raise RuntimeError(f"loop.c does not match loop.py's layout ({name})")
            lib.loop_run.argtypes, lib.loop_run.restype = (c_void_p, c_int64), ctypes.c_int
            _LIB = lib
    return _LIB


def _address(fn) -> int:
    return ctypes.cast(fn, c_void_p).value


class CLoop:
    """The C loop over one Master's instances (built after initialisation, from the master's
    exchange plan)."""

    @classmethod
    def for_master(cls, master):
        """A CLoop, or None where the Python loop must run: no C compiler, too many components,
        or a call that is not a C function (a Python wrapper around a doStep, such as the socket
        recorder's, orchestration/engine/socket_trace.py)."""
        calls = [c for inst in master.instances.values()
                 for c in (getattr(inst.fmu, "core_step", None) or inst.do_step,
                           *(x[0] for x in inst.gets + inst.rec_gets + inst.sets))]
        if len(master.order) > MAX_COMP or not all(isinstance(c, ctypes._CFuncPtr) for c in calls) \
                or _library() is None:
            return None
        return cls(master)

    def __init__(self, master):
        self.master = master
        L = self.L = _Loop()
        sweep = [master.instances[n] for n in master.order]
        L.n_comp, L.jacobi, L.n_steps = len(sweep), master.algorithm == "jacobi", master.n_steps
        L.t0, L.h = master.start_time, master.step
        self._keep = []          # everything the C structure points into
        self.calls: list[str] = []   # the FMI name of each transfer, for a failure's message
        for k, inst in enumerate(sweep):
            c = L.comp[k]
            c.c = inst.fmu.component
            step3 = getattr(inst.fmu, "core_step", None)
            c.step4, c.step3 = (None, _address(step3)) if step3 is not None else (_address(inst.do_step), None)
            c.multiple = inst.multiple
            c.sets, c.n_sets = self._xfers([(s, vr, n, ptr, idx, bus) for s, vr, n, vals, bus, idx, ptr in inst.sets])
            c.gets, c.n_gets = self._xfers([(g, vr, n, ptr, None, None) for g, vr, n, ptr in inst.gets])
            c.rec_gets, c.n_rec_gets = self._xfers([(g, vr, n, ptr, None, None) for g, vr, n, ptr in inst.rec_gets])
        # the recorded columns in the requested order: (bus, index) as master._record takes them
        kinds = [master.pos[k] for k in master.record]
        rec_idx = (c_int64 * max(len(kinds), 1))(*[i for _, i in kinds])
        rec_int = (c_int64 * max(len(kinds), 1))(*[b == "int" for b, _ in kinds])
        self._rows = (c_double * (MAX_ROWS * max(len(kinds), 1)))()
        self._row_step = (c_int64 * MAX_ROWS)()
        self._keep += [rec_idx, rec_int]
        L.n_rec, L.rec_idx, L.rec_is_int = len(kinds), ctypes.addressof(rec_idx), ctypes.addressof(rec_int)
        L.real_bus, L.int_bus = master.buses["real"].ctypes.data, master.buses["int"].ctypes.data
        L.rows, L.row_step, L.max_rows = self._rows, self._row_step, MAX_ROWS
        L.every = master.record_every if master.recorder is not None else 0

    def _xfers(self, items):
        arr = (_Xfer * max(len(items), 1))()
        for x, (fn, vr, n, ptr, idx, bus) in zip(arr, items):
            x.fn, x.vr, x.n = _address(fn), ctypes.addressof(vr), n
            x.ptr = ctypes.cast(ptr, c_void_p).value
            if idx is not None:
                idx64 = idx.astype("int64")
                self._keep.append(idx64)
                x.idx, x.bus = idx64.ctypes.data, bus.ctypes.data
            x.is_int = "Real" not in fn.__name__ and "real" not in fn.__name__
            x.call = len(self.calls)
            self.calls.append(_FMI_NAME.get(fn.__name__, fn.__name__))
        self._keep.append(arr)
        return arr, len(items)

    def run(self, n0: int, n_end: int):
        """Steps n0 .. n_end - 1. Afterwards the buses and the instances are as after the
        Python loop (also after a failure: what was recorded is written first)."""
        L, master = self.L, self.master
        L.n, L.n_rows = n0, 0
        try:
            while (code := _LIB.loop_run(ctypes.addressof(L), n_end)) != _DONE:
                if code == _ROWS_FULL:
                    self._write_rows()
                    continue
                inst = master.instances[master.order[L.fail_comp]]
                t = L.t0 + L.n * L.h
                master.time = t
                inst.state = "fatal" if L.fail_status >= 4 else "failed"
                call = "fmi2DoStep" if L.fail_call == _DO_STEP else self.calls[L.fail_call]
                raise FmuCallError(inst.name, t, call, int(L.fail_status), list(inst.messages))
        finally:
            self._write_rows()
            master.steps_done = L.n
            for k, name in enumerate(master.order):
                inst, c = master.instances[name], L.comp[k]
                inst.step_time, inst.exchange_time = c.step_s, c.exchange_s

    def _write_rows(self):
        """The rows taken so far, as master._record writes them."""
        L = self.L
        if L.n_rows:
            steps = np.ctypeslib.as_array(self._row_step)[:L.n_rows]
            rows = np.ctypeslib.as_array(self._rows)[:L.n_rows * L.n_rec].reshape(L.n_rows, L.n_rec)
            self.master.recorder.write(L.t0 + steps * L.h, rows)
        L.n_rows = 0


# the in-process binding's functions under the FMI names they stand for
_FMI_NAME = {f"adcs_{a}_{b}": f"fmi2{a.title()}{b.title()}" for a in ("get", "set")
             for b in ("real", "integer", "boolean")}
