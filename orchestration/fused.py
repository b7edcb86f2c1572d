"""The in-process engine's fast loop: the master's sweep run in C (fused_loop.c) over the
models' compiled steps, between the points where the master needs Python (events, progress,
the stop).

Master.run (engine "inprocess", Gauss-Seidel, every multiple 1) hands each stretch of steps
to FusedLoop.run. A model core with a compiled step has `fused(h)` -> (C function address,
context address) or None, `fused_resolve(rc, t, h, inputs)` for what its step hands back
(None: the step goes on in C; a list: the step was finished in Python, these are its outputs;
`inputs()` gives the step's inputs) and, if it keeps some bookkeeping in Python,
`fused_sync()` (that bookkeeping after C steps). A component without one is stepped by its FMU
adapter's own doStep, called from the loop (fused_python_step: a C step that hands every step
to Python). Either way each step is the very arithmetic the FMU does for it, so the
results are the bits of the master's own loop (tests/test_fused_loop.py).

Outside FusedLoop.run the adapters' value lists and the master's buses are current (each
stretch starts from them and writes its last values back), so events, the KPIs' reads and the
master's own loop see what they see after the master's loop.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import tempfile
from ctypes import POINTER, c_double, c_int64, c_void_p
from pathlib import Path

from fmpy.fmi1 import FMICallException

from .errors import FmuCallError

SOURCE = Path(__file__).resolve().parent / "fused_loop.c"
_RUN_DONE, _RUN_COMPONENT, _RUN_BAD_INPUT, _RUN_BAD_OUTPUT, _RUN_ROWS_FULL = range(5)
_PYTHON_STEP = 1           # fused_python_step's code
MAX_COMP = 8
_ADAPTER = ("values", "model", "_inputs", "_outputs", "_output_span", "_gather", "_check_outputs", "_fail")
MAX_ROWS = 256          # rows held before they go to the recorder


class _Comp(ctypes.Structure):
    _fields_ = [("step", c_void_p), ("ctx", c_void_p), ("inp", POINTER(c_double)), ("out", POINTER(c_double)),
                ("n_in", c_int64), ("n_out", c_int64), ("n_links", c_int64),
                ("link_dst", POINTER(c_int64)), ("link_src", POINTER(POINTER(c_double)))]


class _Loop(ctypes.Structure):
    _fields_ = [("comp", _Comp * MAX_COMP), ("n_comp", c_int64), ("t0", c_double), ("h", c_double),
                ("n", c_int64), ("pos", c_int64), ("every", c_int64), ("n_rec", c_int64),
                ("rec_src", POINTER(POINTER(c_double))), ("rows", POINTER(c_double)),
                ("row_step", POINTER(c_int64)), ("n_rows", c_int64), ("max_rows", c_int64), ("rc", c_int64)]


def _library():
    """fused_loop.c compiled (once per source: a cache file named by its hash), or None when
    there is no C compiler: the master's own loop then runs, with the same results."""
    global _LIB
    if _LIB is False:
        from fmus.native.loader import compiler, kernel_binary
        _LIB = None
        if compiler() is not None:
            digest = hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:16]
            path = Path(tempfile.gettempdir()) / f"adcs-fused-{os.getuid()}" / f"fused_loop-{digest}.so"
            try:
                lib = ctypes.CDLL(str(path))
            except OSError:          # not built yet (or a broken file): build it
                path.parent.mkdir(parents=True, exist_ok=True)
                part = path.with_suffix(f".{os.getpid()}.part")
                part.write_bytes(kernel_binary(SOURCE))
                part.replace(path)    # atomic: campaign workers may build it at once
                lib = ctypes.CDLL(str(path))
            lib.fused_loop_size.restype = lib.fused_comp_size.restype = c_int64
            if (lib.fused_loop_size(), lib.fused_comp_size()) != (ctypes.sizeof(_Loop), ctypes.sizeof(_Comp)):
                raise RuntimeError("fused_loop.c does not match fused.py's layout")
            lib.fused_run.argtypes, lib.fused_run.restype = (c_void_p, c_int64), ctypes.c_int
            _LIB = lib
    return _LIB


_LIB = False   # not looked for yet


def _to_python(var_type: str):
    return {"Real": float, "Integer": int, "Boolean": bool}.get(var_type)


class _Component:
    """One instance's place in the loop: its arrays, its compiled step and how to resolve it."""

    def __init__(self, inst, h: float):
        self.inst = inst
        self.adapter = adapter = inst.fmu.slave
        self.model = adapter.model
        span = adapter._output_span
        self.in_vrs = [i for _, _, sl in adapter._inputs for i in range(sl.start, sl.stop)]
        self.in_types = [_to_python(var.type) for _, var, sl in adapter._inputs for _ in range(sl.start, sl.stop)]
        self.out_span = span
        self.out_types = [_to_python(var.type) for _, var, sl in adapter._outputs for _ in range(sl.start, sl.stop)]
        self.inp = (c_double * max(len(self.in_vrs), 1))()
        self.out = (c_double * max(span.stop - span.start, 1))()
        self.h = h
        self.bind()

    def bind(self):
        """The model's compiled step, or the adapter's doStep through fused_python_step."""
        binding = getattr(self.model, "fused", None)
        binding = binding(self.h) if binding is not None else None
        if binding is None:
            self.step, self.ctx, self.python = ctypes.cast(_LIB.fused_python_step, c_void_p).value, None, True
        else:
            (self.step, self.ctx), self.python = binding, False

    def load(self):
        """The arrays from the adapter's value list (the start of a stretch)."""
        v = self.adapter.values
        self.inp[:len(self.in_vrs)] = [v[i] for i in self.in_vrs]
        self.out[:len(self.out_types)] = v[self.out_span]

    def store(self):
        """The arrays into the adapter's value list, in its types (the end of a stretch)."""
        self.store_inputs()
        self.adapter.values[self.out_span] = [conv(x) for conv, x in zip(self.out_types, self.out)]

    def store_inputs(self):
        v = self.adapter.values
        for i, conv, x in zip(self.in_vrs, self.in_types, self.inp):
            v[i] = conv(x)

    def inputs(self) -> dict:
        """The step's inputs as the model sees them (for fused_resolve, which asks only when
        it needs them)."""
        self.store_inputs()
        return self.adapter._gather()

    def resolve(self, rc: int, t: float) -> bool:
        """The step's code rc in Python: True when the step is finished (outputs in `out`),
        False when it goes on in C. Errors are the adapter's doStep errors."""
        adapter, h, n_out = self.adapter, self.h, len(self.out_types)
        if self.python:
            self.store_inputs()
            _call(self.inst, t, adapter.do_step, t, h)
            self.out[:n_out] = adapter.values[self.out_span]
            return True

        def in_model():
            flat = self.model.fused_resolve(rc, t, h, self.inputs)
            if flat is not None:
                adapter.values[self.out_span] = flat
                adapter._check_outputs(t)
            return flat
        flat = _call(self.inst, t, _as_do_step(adapter, t, in_model))
        self.bind()          # a model may have bound a new kernel
        if flat is None:
            return False
        self.out[:n_out] = flat
        return True

    def raise_bad(self, t: float, inputs: bool):
        """The adapter's own error for the non-finite inputs (its doStep) or outputs."""
        adapter = self.adapter
        if inputs:
            self.store_inputs()
            _call(self.inst, t, adapter.do_step, t, self.h)
        else:
            adapter.values[self.out_span] = self.out[:len(self.out_types)]
            _call(self.inst, t, _as_do_step(adapter, t, lambda: adapter._check_outputs(t)))
        raise AssertionError("the adapter accepted what the loop refused")   # never: both check isfinite


def _as_do_step(adapter, t, fn):
    """fn with the adapter's doStep error handling: the cause logged, an FmuError raised."""
    def run():
        try:
            return fn()
        except Exception as err:  # noqa: BLE001 - every error becomes an FMI status
            adapter._fail(err, f"doStep at t = {t!r} s")
    return run


def _call(inst, t, method, *args):
    """A doStep's work through the in-process slave's status handling; failures raised as
    the master raises them."""
    try:
        return inst.fmu._call("fmi2DoStep", method, *args)
    except FMICallException as err:
        inst.state = "fatal" if err.status >= 4 else "failed"
        raise FmuCallError(inst.name, t, err.function, err.status, list(inst.messages)) from None


class FusedLoop:
    """The C loop over one Master's instances (built after initialisation)."""

    @classmethod
    def for_master(cls, master):
        """A FusedLoop, or None where the master's own loop must run: another engine or
        algorithm, step multiples, ADCS_KERNELS=off, no C compiler, an input or output that is
        not Real, Integer or Boolean, or a linked or recorded variable that is neither an input
        nor an output."""
        if master.engine != "inprocess" or master.algorithm != "gauss-seidel" or len(master.order) < 2 \
                or len(master.order) > MAX_COMP or any(i.multiple != 1 for i in master.instances.values()):
            return None
        # our adapters (fmus/common/model_core.py) with their outputs in one run of values
        if not all(all(hasattr(i.fmu.slave, a) for a in _ADAPTER) and i.fmu.slave._output_span is not None
                   for i in master.instances.values()):
            return None
        if os.environ.get("ADCS_KERNELS", "on").lower() == "off" or _library() is None:
            return None       # off: no compiled code at all, the Python reference throughout
        loop = cls(master)
        return loop if loop.ok else None

    def __init__(self, master):
        self.master = master
        h = master.step
        self.comps = [_Component(master.instances[n], h) for n in master.order]
        by_name = {c.inst.name: c for c in self.comps}
        # Real, Integer and Boolean travel as doubles; anything else stays on the master's loop
        self.ok = all(None not in c.in_types + c.out_types for c in self.comps)
        if not self.ok:
            return
        L = self.L = _Loop()
        L.n_comp, L.t0, L.h = len(self.comps), master.start_time, h
        infos = master.system.components
        self._keep = []       # the arrays the C structure points into
        links = {c.inst.name: [] for c in self.comps}
        for con in master.system.connections:
            src, dst = by_name[con.start], by_name[con.end]
            vr_src = infos[con.start].variables[con.start_var].valueReference
            vr_dst = infos[con.end].variables[con.end_var].valueReference
            p = self._pointer(src, vr_src)
            if vr_dst not in dst.in_vrs or p is None:
                self.ok = False
                return
            links[con.end].append((dst.in_vrs.index(vr_dst), p))
        for k, c in enumerate(self.comps):
            lk = links[c.inst.name]
            dst = (c_int64 * max(len(lk), 1))(*[d for d, _ in lk])
            srcs = (POINTER(c_double) * max(len(lk), 1))(*[p for _, p in lk])
            self._keep += [dst, srcs]
            cc = L.comp[k]
            cc.inp, cc.out = ctypes.cast(c.inp, POINTER(c_double)), ctypes.cast(c.out, POINTER(c_double))
            cc.n_in, cc.n_out, cc.n_links = len(c.in_vrs), len(c.out_types), len(lk)
            cc.link_dst, cc.link_src = dst, srcs
        # the recorded columns: a pointer each; the master writes Reals with repr, the
        # Integer and Boolean columns (rec_ints) as integers
        rec = []
        self.rec_ints = []
        for k, (comp, name) in enumerate(master.record):
            sv = infos[comp].variables[name]
            p = self._pointer(by_name[comp], sv.valueReference)
            if p is None:
                self.ok = False
                return
            rec.append(p)
            if sv.type != "Real":
                self.rec_ints.append(k)
        L.n_rec = len(rec)
        self._rec_src = (POINTER(c_double) * max(len(rec), 1))(*rec)
        self._rows = (c_double * (MAX_ROWS * max(len(rec), 1)))()
        self._row_step = (c_int64 * MAX_ROWS)()
        L.rec_src, L.rows, L.row_step = self._rec_src, self._rows, self._row_step
        L.max_rows = MAX_ROWS
        L.every = master.record_every if master.recorder is not None else 0
        self._bind()

    @staticmethod
    def _pointer(comp: _Component, vr: int):
        """Pointer to the scalar vr of comp in the loop's arrays, or None (not an input or output)."""
        span = comp.out_span
        if span.start <= vr < span.stop:
            return ctypes.cast(ctypes.byref(comp.out, 8 * (vr - span.start)), POINTER(c_double))
        if vr in comp.in_vrs:
            return ctypes.cast(ctypes.byref(comp.inp, 8 * comp.in_vrs.index(vr)), POINTER(c_double))
        return None

    def _bind(self):
        for k, c in enumerate(self.comps):
            self.L.comp[k].step, self.L.comp[k].ctx = c.step, c.ctx

    def run(self, n0: int, n_end: int):
        """Steps n0 .. n_end - 1; the adapters and the master's buses are current afterwards
        (also when a step fails: what was recorded is written, the values are those at the
        failure)."""
        L, comps, master = self.L, self.comps, self.master
        for c in comps:
            c.load()
        L.n, L.pos, L.n_rows = n0, 0, 0
        run = _LIB.fused_run
        last = L.n_comp
        try:
            while (code := run(ctypes.addressof(L), n_end)) != _RUN_DONE:
                if code == _RUN_ROWS_FULL:
                    self._write_rows()
                    continue
                comp = comps[L.pos if L.pos < last - 1 else last - 1]
                t = L.t0 + L.n * L.h
                master.time = t
                if code == _RUN_COMPONENT:
                    if comp.resolve(int(L.rc), t):
                        L.pos += 1
                    k = comps.index(comp)
                    L.comp[k].step, L.comp[k].ctx = comp.step, comp.ctx
                else:
                    comp.raise_bad(t, code == _RUN_BAD_INPUT)
        finally:
            self._write_rows()
            for c in comps:
                c.store()
                sync = None if c.python else getattr(c.model, "fused_sync", None)
                if sync is not None:
                    sync()
            for inst in master.instances.values():
                master._read_outputs(inst)
            master.steps_done = L.n

    def _write_rows(self):
        """The rows taken so far to the recorder, as master._record writes them."""
        L, recorder, ints = self.L, self.master.recorder, self.rec_ints
        n_rec, rows, row_step = L.n_rec, self._rows, self._row_step
        t0, h = L.t0, L.h
        for r in range(L.n_rows):
            values = rows[r * n_rec:(r + 1) * n_rec]
            texts = list(map(repr, values))
            for k in ints:
                texts[k] = str(int(values[k]))
            recorder.write(t0 + row_step[r] * h, texts)
        L.n_rows = 0
