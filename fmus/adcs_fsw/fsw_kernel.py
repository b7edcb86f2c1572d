"""ctypes binding of fsw_kernel.c, the C twin of the flight software's per-cycle arithmetic.

An FswModel holds an FswKernel (attach) when the compiled kernel is there (fmus/common/kernels.py)
and None otherwise; its methods _propagate_orbit, _estimate and _nominal hand their work to it.
The kernel works on a workspace of doubles laid out as the C struct Ws (WS_FIELDS, in the same
order) and on the MEKF's flat state (Mekf.flat_state). Each call's inputs are written before it
and its results read back into the model's Python objects, so the model's state, and its
pickle, stay the Python ones. One ctypes call per piece and cycle (the call costs ~0.1 us, the
packing and unpacking around it a few tenths).
"""
from __future__ import annotations

import ctypes
import math
import struct

from ..common import kernels, orbit
from .interface import MAX_WHEELS
from .mekf import Mekf
from .sun_sensing import CUBE_NORMALS

W = MAX_WHEELS
WS_FIELDS = (
    # configuration (written here once; the wheel rows when fsw_nominal's active wheels change)
    ("P", 1), ("j2_on", 1), ("mu", 1), ("j2", 1), ("r_earth", 1), ("lvlh", 1), ("css_min", 1),
    ("mag_min", 1), ("sun_first", 1), ("conv_rad", 1), ("n_w", 1),
    ("axes", 3 * W), ("wheel_J", W), ("h_max", W),
    ("kp", 1), ("ki", 1), ("kd", 1), ("i_max", 1), ("t_max", W), ("dump_gain", 1), ("m_max", 3),
    ("rows", 3 * W),
    # orbit: fsw_propagate_orbit
    ("t_orbit", 1), ("tc", 1), ("r", 3), ("v", 3),
    # fsw_estimate: inputs (r, v above), outputs
    ("css", 6), ("B_B", 3), ("sun_I", 3), ("B_I", 3), ("gyro", 3), ("gyro_prev", 3), ("has_prev", 1),
    ("st_valid", 1), ("st_q", 4), ("tach", W), ("active", W),
    ("q_OI", 4), ("q_TI", 4), ("w_OI", 3), ("s_B", 3), ("sun_valid", 1), ("ecl", 1), ("mag_valid", 1),
    ("meas_ok", 1), ("q_meas", 4), ("C_BO", 9), ("innovation", 1), ("bias", 3), ("w_gyro", 3),
    ("w_gyro_max", 1), ("att_ok", 1), ("q_att", 4), ("q_BT", 4), ("C_BT", 9), ("err_angle", 1),
    ("converged", 1), ("h_B", 3), ("h_k", W), ("frac", 1),
    # fsw_nominal: inputs, the PID integral (in and out), outputs
    ("att_err", 3), ("dump", 1), ("n_q_att", 4), ("n_w_gyro", 3), ("n_w_OI", 3), ("n_h_B", 3),
    ("n_B_B", 3), ("integral", 3), ("tau", W), ("m", 3),
)
OFF, WS_SIZE = {}, 0       # offsets of the fields, size of the workspace (doubles)
for _name, _size in WS_FIELDS:
    OFF[_name], WS_SIZE = WS_SIZE, WS_SIZE + _size
MEKF_SIZE = 62              # Mekf.flat_state
_D8 = ctypes.sizeof(ctypes.c_double)
# the blocks each binding writes (struct: faster than slice assignment) and reads
_ORBIT_IN = struct.Struct(f"{OFF['css'] - OFF['t_orbit']}d")          # t_orbit .. v
_RV = struct.Struct("6d")
_EST_IN = struct.Struct(f"{OFF['q_OI'] - OFF['r']}d")                 # r .. active
_EST_OUT = struct.Struct(f"{OFF['att_err'] - OFF['q_OI']}d")          # q_OI .. frac
_NOM_IN = struct.Struct(f"{OFF['tau'] - OFF['att_err']}d")            # att_err .. integral
_NOM_OUT = struct.Struct(f"{WS_SIZE - OFF['integral']}d")             # integral .. m
_MEKF_OUT = struct.Struct(f"{Mekf.FLAT_VARIABLE}d")
_B_ORBIT, _B_R, _B_EST, _B_NOM, _B_INT = (OFF[n] * _D8 for n in ("t_orbit", "r", "q_OI", "att_err", "integral"))
# FswKernel.estimate reads the outputs by these positions (from q_OI)
assert [OFF[n] - OFF["q_OI"] for n in ("q_TI", "w_OI", "s_B", "sun_valid", "meas_ok", "q_meas", "C_BO",
                                       "innovation", "bias", "w_gyro", "w_gyro_max", "att_ok", "q_att",
                                       "q_BT", "C_BT", "err_angle", "converged", "h_B", "h_k", "frac")] \
    == [4, 8, 11, 14, 17, 18, 22, 31, 32, 35, 38, 39, 40, 44, 48, 57, 58, 59, 62, 66]
_ZERO3 = (0.0, 0.0, 0.0)

_P = ctypes.POINTER(ctypes.c_double)
# fsw_propagate_orbit, fsw_estimate and fsw_nominal take only pointers and are called without
# argtypes (ctypes passes the arrays, and None, as pointers itself: half the cost of the
# checked conversion); the others are for the tests
_PROTOTYPES = {
    "fsw_ws_size": ([], ctypes.c_int), "fsw_mekf_size": ([], ctypes.c_int),
    "fsw_propagate_orbit": (None, ctypes.c_long), "fsw_estimate": (None, ctypes.c_int),
    "fsw_nominal": (None, None), "fsw_quat_from_dcm": ([_P, _P], None), "fsw_triad": ([_P, _P], ctypes.c_int),
    "fsw_mekf_propagate": ([_P, _P, ctypes.c_double], None), "fsw_mekf_update": ([_P, _P, _P], None),
}


def load():
    """The kernel library with its prototypes set, or None (absent, or ADCS_KERNELS=off)."""
    lib = kernels.load("fsw_kernel")
    if lib is None:
        return None
    for name, (args, res) in _PROTOTYPES.items():
        f = getattr(lib, name)
        if args is not None:
            f.argtypes = args
        f.restype = res
    if (lib.fsw_ws_size(), lib.fsw_mekf_size()) != (WS_SIZE, MEKF_SIZE):
        raise RuntimeError("fsw_kernel.so does not match fsw_kernel.py's layout: rebuild it")
    return lib


def attach(model):
    """An FswKernel for the model, or None (then the model's Python runs)."""
    lib = load()
    return None if lib is None else FswKernel(lib, model)


def _pad(x, n):
    return tuple(x) + (0.0,) * (n - len(x))


class FswKernel:
    """The kernel, one model's workspace and a buffer for its MEKF's state."""

    def __init__(self, lib, model):
        m = model
        self._orbit, self._estimate, self._nominal = lib.fsw_propagate_orbit, lib.fsw_estimate, lib.fsw_nominal
        self.ws = ws = (ctypes.c_double * WS_SIZE)()
        self.mx = (ctypes.c_double * MEKF_SIZE)()
        self.mx_of = None       # the Mekf whose state mx holds
        self.rows_of = None     # the active-wheel mask whose allocation rows ws holds
        self.pad = (0.0,) * (W - m.n_w)
        self.triad_cube = m.method == 0 and m.css_normals == CUBE_NORMALS   # what fsw_estimate does
        nw = m.n_w
        cfg = (m.P, m.onboard_j2, orbit.MU_EARTH, orbit.J2, orbit.R_EARTH, m.target != 0, m.css_min,
               m.mag_min, m.sun_first, math.radians(m.conv_deg), nw,
               *_pad([x for a in m.axes for x in a], 3 * W), *_pad(m.wheel_J[:nw], W), *_pad(m.h_max[:nw], W),
               m.pid.kp, m.pid.ki, m.pid.kd, m.pid.i_max, *_pad(m.alloc.tmax, W), m.dump_gain, *m.m_max)
        ws[0:len(cfg)] = cfg
        assert len(cfg) == OFF["rows"]

    def propagate_orbit(self, model, tc) -> bool:
        """FswModel._propagate_orbit; False when the result is not finite (the Python redoes it)."""
        ws = self.ws
        _ORBIT_IN.pack_into(ws, _B_ORBIT, model.t_orbit, tc, *model.r, *model.v)
        n = self._orbit(ws)
        if n > 0:
            x = _RV.unpack_from(ws, _B_R)
            model.r, model.v, model.t_orbit = x[0:3], x[3:6], tc
        return n >= 0

    def estimate(self, model, u, B_I, active):
        """FswModel._estimate's tuple, or None: not TRIAD with the cube sun sensors, or a result
        that is not finite (the Python redoes the step from the unchanged model, and raises
        where it raises)."""
        if not self.triad_cube:
            return None
        ws, mekf = self.ws, model.mekf
        gp = model.gyro_prev
        _EST_IN.pack_into(ws, _B_R, *model.r, *model.v, *u["css_I"], *u["mag_B_B"], *model.sun_I, *B_I,
                          *u["gyro_w_B"], *(gp or _ZERO3), gp is not None, u["st_valid"], *u["st_q_BI"],
                          *u["tach_w_wheel"], *active, *self.pad)
        mx = None
        if mekf is not None:
            mx = self.mx
            if self.mx_of is not mekf:
                mx[:] = mekf.flat_state()
                self.mx_of = mekf
        if self._estimate(ws, mx):
            self.mx_of = None
            return None
        if mekf is not None:
            mekf.set_flat_state(_MEKF_OUT.unpack_from(mx))
        o = _EST_OUT.unpack_from(ws, _B_EST)
        meas, att = o[17] > 0.0, o[39] > 0.0
        return (o[0:4], o[4:8], o[8:11], o[11:14], o[14] > 0.0, o[15] > 0.0, o[16] > 0.0,
                o[18:22] if meas else None, (o[22:25], o[25:28], o[28:31]) if meas else None,
                o[31], o[32:35], o[35:38], o[38], o[40:44] if att else None, o[44:48] if att else None,
                (o[48:51], o[51:54], o[54:57]) if att else None, o[57], o[58] > 0.0,
                o[59:62], o[62:62 + model.n_w], o[66])

    def nominal(self, model, att_err, q_att, w_gyro, w_OI_I, active, dump, h_B, B_B):
        """FswModel._nominal: (tau, m); the PID integral is the model's."""
        ws = self.ws
        if active is not self.rows_of:
            rows = model.alloc.rows(active)
            ws[OFF["rows"]:OFF["t_orbit"]] = _pad([x for r in rows for x in r], 3 * W)
            self.rows_of = active
        _NOM_IN.pack_into(ws, _B_NOM, *att_err, dump, *q_att, *w_gyro, *w_OI_I, *h_B, *B_B, *model.pid.integral)
        self._nominal(ws)
        o = _NOM_OUT.unpack_from(ws, _B_INT)
        model.pid.integral = o[0:3]
        return o[3:3 + W], o[3 + W:6 + W]
