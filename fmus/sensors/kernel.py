"""The sensor suite's compiled kernel (sensors_kernel.c) behind SensorsModel: its workspace, and
the copies between the Python sensors and it.

One ctypes call per communication step does the input checks, the sample clocks, the faults
and the measurements of every sensor (sens_run). It returns to Python only when a noise stream
needs its next block (drawn by the stream's numpy Generator exactly as the Python path draws
it; the kernel reads the array's float64 buffer, no tolist) and for anything rare: an input or
a step the Python rejects, where the model's Python code then runs the step and raises its own
error (`None` from step()).

While the kernel runs, the clocks, the held outputs and the GNSS flag live in the workspace:
to_model copies them back into the Python sensors (pickling, outputs(), the fallback), and
SensorsKernel(model) starts from the Python sensors' state, so a state saved with the kernel
restores without it and the other way round.
"""
from __future__ import annotations

import ctypes
import struct
from ctypes import c_double, c_int32, c_int64, c_void_p

import numpy as np

from ..common import kernels
from .interface import MAX_WHEELS
from .sun_sensors import N_CSS

NAME = "sensors_kernel"
N_SENSORS, N_STREAMS, N_IN = 6, 7, 36
FALLBACK, PY_REST, NEED_RV = -1, -2, 100  # sens_run's SENS_FALLBACK, SENS_PY_REST, SENS_NEED_RV


def _d(n):
    return c_double * n


class Workspace(ctypes.Structure):
    """sensors_kernel.c's sens_ws, field for field."""
    _fields_ = [
        ("inp", _d(N_IN)), ("out", ctypes.c_ubyte * 224),
        ("rows", c_void_p * N_STREAMS), ("base", c_int64 * N_STREAMS), ("end", c_int64 * N_STREAMS),
        ("dim", c_int64 * N_STREAMS), ("need_k", c_int64),
        ("t0", c_double), ("period", _d(N_SENSORS)), ("noise_factor", _d(N_SENSORS)),
        ("next", c_int64 * N_SENSORS), ("k", c_int64 * N_SENSORS),
        *[(name, c_int32) for name in ("n_sensors", "phase", "cur", "has_walk", "gyro_has_matrix",
                                       "mag_has_matrix", "mag_has_coupling", "gnss_valid")],
        ("gyro_sigma", c_double), ("gyro_bias0", _d(3)), ("gyro_range", c_double), ("gyro_quantum", c_double),
        ("gyro_fault_bias", _d(3)), ("gyro_M", _d(9)),
        ("mag_sigma", c_double), ("mag_bias", _d(3)), ("mag_quantum", c_double), ("mag_fault_bias", _d(3)),
        ("mag_M", _d(9)), ("mag_K", _d(9)),
        ("css_normals", _d(3 * N_CSS)), ("css_sigma", c_double), ("css_cos_fov", c_double),
        ("css_fault_bias", c_double),
        ("gnss_sigma_r", c_double), ("gnss_sigma_v", c_double), ("gnss_fault_bias", c_double),
        ("tach_sigma", c_double), ("tach_quantum", c_double), ("tach_fault_bias", c_double),
        ("st_triad", _d(9)), ("st_sigma_cross", c_double), ("st_sigma_about", c_double),
        ("st_fault_bias", c_double), ("st_on", c_int32), ("spare", c_int32),
        ("gyro_out", _d(3)), ("mag_out", _d(3)), ("css_out", _d(N_CSS)), ("gnss_r", _d(3)),
        ("gnss_v", _d(3)), ("tach_out", _d(MAX_WHEELS)), ("st_out", _d(4)),
    ]


# The inputs at sensors_kernel.c's I_* offsets: every step t_end, w_BI_B, B_B, sun_B,
# illumination, w_wheel, gnss_outage and the six fault codes (_IN) and q_BI right after them
# when the star tracker is fitted (_IN_Q); m_cmd_B when the magnetometer has a coupling; r_I and
# v_I (and the flag that they are there) when a GNSS fix asks for them (at 1 Hz: one step in
# ten at h = 0.1 s).
# The outputs in the interface's order, the two Booleans as bytes so that unpacking gives
# Python bools: step_flat's list in one call.
# Native struct codes ("@": memcpy of C doubles, a little faster than the standard sizes).
_IN = struct.Struct("@22d")
_IN_Q = struct.Struct("@26d")
_RV, _RV_AT = struct.Struct("@7d"), 26 * 8
_MCMD, _MCMD_AT = struct.Struct("@3d"), 33 * 8
_OUT = struct.Struct(f"@18d?{MAX_WHEELS}d4d?")  # sens_pack's layout: bools at bytes 144 and 216
_OUT_AT = Workspace.out.offset
assert Workspace.inp.offset == 0 and _OUT.size == 217 and MAX_WHEELS == 4


def _flat(m) -> list[float]:
    return [x for row in m for x in row]


def attach(model):
    """A SensorsKernel for the model, or None (no kernel, ADCS_KERNELS=off, or a Python state
    the kernel cannot hold): then the model's Python code runs."""
    lib = kernels.load(NAME)
    if lib is None:
        return None
    try:
        return SensorsKernel(lib, model)
    except (TypeError, ValueError, IndexError):  # e.g. outputs of odd lengths after a fallback
        return None


class SensorsKernel:
    """The kernel bound to one SensorsModel."""

    def __init__(self, lib, model):
        lib.sens_ws_size.restype = c_int64
        if lib.sens_ws_size() != ctypes.sizeof(Workspace):
            raise RuntimeError(f"{NAME}: workspace of {lib.sens_ws_size()} bytes, kernel.py "
                               f"expects {ctypes.sizeof(Workspace)} (a stale binary?)")
        # called without argtypes on a pointer object made once (cheaper than a checked c_void_p)
        self._run, self._pack = lib.sens_run, lib.sens_pack
        self._fused_step = ctypes.cast(lib.sens_fused_step, c_void_p).value
        self.ws = w = Workspace()
        self._ptr = ctypes.pointer(w)
        self._rows, self._base, self._end = w.rows, w.base, w.end  # views, made once
        m = model
        g, mag, css, gnss, tach, st = m.gyro, m.mag, m.css, m.gnss, m.tach, m.st
        self._sensors = (g, mag, css, gnss, tach, st)
        self._streams = (g.white, g.walk, mag.white, css.white, gnss.white, tach.white, st.white)
        self._arrays = [None] * N_STREAMS  # the blocks the kernel reads (kept alive here)
        w.dim[:] = (3, 3, 3, N_CSS, 6, MAX_WHEELS, 3)
        w.t0 = g.t0
        w.period[:] = [s.period for s in self._sensors]
        w.noise_factor[:] = [s.noise_factor for s in self._sensors]
        w.n_sensors = len(m.sensors)
        w.has_walk = g.walk is not None
        w.gyro_sigma, w.gyro_bias0[:], w.gyro_range, w.gyro_quantum = g.sigma, g.bias0, g.range, g.quantum
        w.gyro_fault_bias[:] = g.fault_bias
        if g.matrix is not None:
            w.gyro_has_matrix, w.gyro_M[:] = 1, _flat(g.matrix)
        w.mag_sigma, w.mag_bias[:], w.mag_quantum = mag.sigma, mag.bias, mag.quantum
        w.mag_fault_bias[:] = mag.fault_bias
        if mag.matrix is not None:
            w.mag_has_matrix, w.mag_M[:] = 1, _flat(mag.matrix)
        if mag.coupling is not None:
            w.mag_has_coupling, w.mag_K[:] = 1, _flat(mag.coupling)
        w.css_normals[:] = _flat(css.normals)
        w.css_sigma, w.css_cos_fov, w.css_fault_bias = css.sigma, css.cos_fov, css.fault_bias
        w.gnss_sigma_r, w.gnss_sigma_v, w.gnss_fault_bias = gnss.sigma_r, gnss.sigma_v, gnss.fault_bias
        w.tach_sigma, w.tach_quantum, w.tach_fault_bias = tach.sigma, tach.quantum, tach.fault_bias
        w.st_triad[:] = _flat(st.triad)
        w.st_sigma_cross, w.st_sigma_about, w.st_fault_bias = st.sigma_cross, st.sigma_about, st.fault_bias
        w.st_on = st.on
        self._st_on, self._coupling = st.on, mag.coupling is not None
        # the state
        w.next[:len(m.sensors)] = [s.next for s in m.sensors]
        w.gyro_out[:], w.mag_out[:], w.css_out[:] = g.out, mag.out, css.out
        w.gnss_r[:], w.gnss_v[:] = gnss.out
        w.gnss_valid = gnss.valid
        w.tach_out[:], w.st_out[:] = tach.out, st.out
        for s, stream in enumerate(self._streams):
            if stream is not None:
                rows = stream._rows
                if not isinstance(rows, np.ndarray):
                    rows = np.array(rows, dtype=float).reshape(-1, w.dim[s])
                stream._rows = rows
                self._use(s, rows, stream)
        self._pack(self._ptr)
        self.handback = 0

    def _use(self, s: int, rows: np.ndarray, stream):
        if rows.dtype != np.float64 or not rows.flags.c_contiguous or rows.shape[1:] != (self.ws.dim[s],):
            raise ValueError(f"noise stream {s}: rows of {rows.dtype} {rows.shape}")
        self._arrays[s] = rows
        self._rows[s] = rows.ctypes.data if rows.size else None
        self._base[s], self._end[s] = stream._base, stream._end

    def step(self, t_end: float, u: dict):
        """The model's _sample(t_end, u) with step_flat's list as the result, or None when the
        Python must take over (`handback`: FALLBACK, run the whole step, nothing was changed;
        PY_REST, run the updates of sensors ws.cur.. with the samples ws.k)."""
        try:
            if self._st_on:
                _IN_Q.pack_into(self.ws, 0, t_end, *u["w_BI_B"], *u["B_B"], *u["sun_B"], u["illumination"],
                                *u["w_wheel"], u["gnss_outage"], u["gyro_fault"], u["mag_fault"], u["css_fault"],
                                u["gnss_fault"], u["tach_fault"], u["st_fault"], *u["q_BI"])
            else:
                _IN.pack_into(self.ws, 0, t_end, *u["w_BI_B"], *u["B_B"], *u["sun_B"], u["illumination"],
                              *u["w_wheel"], u["gnss_outage"], u["gyro_fault"], u["mag_fault"], u["css_fault"],
                              u["gnss_fault"], u["tach_fault"], u["st_fault"])
            if self._coupling:
                _MCMD.pack_into(self.ws, _MCMD_AT, *u["m_cmd_B"])
        except Exception:  # a missing input, a tuple of another length, a value that is no number
            self.handback = FALLBACK
            return None
        rc = self._run(self._ptr)
        if rc:
            rc = self._more(rc, u)
            if rc:
                self.handback = rc
                return None
        return list(_OUT.unpack_from(self.ws, _OUT_AT))

    def _more(self, rc: int, u: dict) -> int:
        """What sens_run asks for (noise blocks, r_I and v_I) until it is done or hands the step
        back (the code it ends with)."""
        w = self.ws
        try:
            while rc > 0:
                if rc == NEED_RV:
                    try:
                        _RV.pack_into(w, _RV_AT, *u["r_I"], *u["v_I"], 1.0)
                    except Exception:  # the GNSS measurement in Python raises what it raises
                        w.phase = 0
                        return PY_REST
                else:
                    self.refill(rc)
                rc = self._run(self._ptr)
        except BaseException:
            w.phase = 0
            raise
        return rc

    def refill(self, rc: int):
        """sens_run's rc = s + 1: noise stream s's block holding sample ws.need_k."""
        s = rc - 1
        stream = self._streams[s]
        self._use(s, stream.block(self.ws.need_k), stream)

    def fused(self) -> tuple[int, int]:
        """(sens_fused_step's address, the workspace's) for orchestration/fused_loop.c."""
        return self._fused_step, ctypes.addressof(self.ws)

    def outputs(self) -> list:
        """step_flat's list of the held outputs."""
        return list(_OUT.unpack_from(self.ws, _OUT_AT))

    def to_model(self, model, lists: bool = False):
        """Copy the clocks, the held outputs and the GNSS flag into the Python sensors; with
        `lists`, also turn the streams' blocks into lists (for the Python's own row())."""
        w = self.ws
        for i, s in enumerate(model.sensors):
            s.next = w.next[i]
        g, mag, css, gnss, tach, st = self._sensors
        g.out, mag.out, css.out = tuple(w.gyro_out), tuple(w.mag_out), tuple(w.css_out)
        gnss.out, gnss.valid = (tuple(w.gnss_r), tuple(w.gnss_v)), bool(w.gnss_valid)
        tach.out, st.out = tuple(w.tach_out), tuple(w.st_out)
        if lists:
            for stream in self._streams:
                if stream is not None and isinstance(stream._rows, np.ndarray):
                    stream._rows = stream._rows.tolist()
