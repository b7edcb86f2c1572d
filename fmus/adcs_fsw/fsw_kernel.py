"""ctypes binding of fsw_kernel.c, the C twin of the flight software's cycle.

An FswModel holds an FswKernel (attach) when the compiled kernel is there (fmus/common/kernels.py)
and None otherwise. The kernel works on one context of doubles, laid out as the C struct Ctx
(CTX_FIELDS, in the same order): the workspace Ws of the per-piece functions (WS_FIELDS), the
configuration and the cycle state of fsw_step (STATE_FIELDS), the MEKF's flat state
(Mekf.flat_state) inside it.

Two ways in:
  * fsw_step (step, outputs): whole doSteps of common-case cycles (NOMINAL, TRIAD with the cube
    sun sensors, the MEKF running) in one call, on the model's cycle state held in the context
    while `loaded`: from_model copies it in, to_model back into the model's Python objects
    (FswModel._sync, for every Python reader: outputs(), step(), the pickle);
  * fsw_propagate_orbit, fsw_estimate, fsw_nominal (propagate_orbit, estimate, nominal): the
    pieces of the cycles that stay Python (other modes, QUEST), their inputs written before each
    call and their results read back into the model's objects, one ctypes call per piece.
"""
from __future__ import annotations

import ctypes
import math
import struct

from ..common import geomagnetic, kernels
from .interface import ADCS_FSW, MAX_WHEELS
from .mekf import Mekf
from .modes import NOMINAL, WHEELS_3AXIS
from .sun_sensing import CUBE_NORMALS

W = MAX_WHEELS
WS_FIELDS = (
    # configuration (written here once; the wheel rows when fsw_nominal's active wheels change)
    ("P", 1), ("j2_on", 1), ("lvlh", 1), ("css_min", 1),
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
# fsw_step's context after the workspace: configuration (written once), what from_model loads
# with the state, the reference exchange (FSW_NEED_REF), the cycle state, its snapshot
CTX_FIELDS = WS_FIELDS + (
    ("t0", 1), ("jd0", 1), ("n_ref", 1), ("max_cycles", 1), ("triad_cube", 1), ("mtq", 1), ("dump_on", 1),
    ("dump_on_level", 1), ("dump_off_level", 1), ("safe_err", 1), ("sat_fraction", 1), ("diverge", 1),
    ("n_persist", 4), ("fd_dtheta", 1), ("fd_max_interval", 1), ("fix_r_min", 1), ("fix_r_max", 1),
    ("fix_v_max", 1),
    ("failed", W), ("wheels_3axis", 1), ("loaded", 1),
    ("ref_need_k", 1), ("ref_r", 3), ("ref_jd", 1), ("ref_ready", 1), ("ref_B_I", 3), ("ref_sun_I", 3),
    ("field", 4), ("field_c", 1),   # env_field_tables (3 pointers, 2 int32: 4 doubles' room)
)
N_IN, N_OUT = 33, 33        # the interface's input and output scalars
MEKF_SIZE = 62              # Mekf.flat_state
# FswModel's cycle state (C: State); has_*: the Python's None
STATE_FIELDS = (
    ("k", 1), ("r", 3), ("v", 3), ("t_orbit", 1), ("has_fix", 1), ("fix", 6),
    ("n_refs", 1), ("ref_k", 2), ("ref_B", 6), ("sun_I", 3),
    ("has_gyro_prev", 1), ("gyro_prev", 3), ("has_B_prev", 1), ("B_prev", 3),
    ("fd_has_ref", 1), ("fd_t_ref", 1), ("fd_c_ref", 9), ("fd_w", 3), ("fd_valid", 1), ("fd_interval", 1),
    ("fd_has_t_est", 1), ("fd_t_est", 1),
    ("mode", 1), ("cycles_in_mode", 1), ("n_fault", 4), ("mode_prev", 1),
    ("integral", 3), ("dumping", 1), ("ran", 1), ("out", N_OUT), ("has_mekf", 1), ("mekf", MEKF_SIZE),
)


def _offsets(fields, start=0):
    off, n = {}, start
    for name, size in fields:
        off[name], n = n, n + size
    return off, n


OFF, WS_SIZE = _offsets(WS_FIELDS)      # offsets of the fields, size of the workspace (doubles)
COFF, STATE_OFFSET = _offsets(CTX_FIELDS)
SOFF, _STATE_END = _offsets(STATE_FIELDS, STATE_OFFSET)
STATE_SIZE = _STATE_END - STATE_OFFSET
CTX_SIZE = STATE_OFFSET + 2 * STATE_SIZE
FSW_DONE, FSW_PYTHON, FSW_NEED_REF = 0, 1, 2
_D8 = ctypes.sizeof(ctypes.c_double)
assert ctypes.sizeof(geomagnetic.FieldTables) == 4 * _D8    # CTX_FIELDS' room for it
# the blocks each binding writes (struct: faster than slice assignment) and reads
_ORBIT_IN = struct.Struct(f"{OFF['css'] - OFF['t_orbit']}d")          # t_orbit .. v
_RV = struct.Struct("6d")
_EST_IN = struct.Struct(f"{OFF['q_OI'] - OFF['r']}d")                 # r .. active
_EST_OUT = struct.Struct(f"{OFF['att_err'] - OFF['q_OI']}d")          # q_OI .. frac
_NOM_IN = struct.Struct(f"{OFF['tau'] - OFF['att_err']}d")            # att_err .. integral
_NOM_OUT = struct.Struct(f"{WS_SIZE - OFF['integral']}d")             # integral .. m
_STATE = struct.Struct(f"{STATE_SIZE}d")
_ORBIT_BLOCK = struct.Struct(f"{SOFF['mode'] - SOFF['r']}d")         # r .. fd_t_est
_MODE_BLOCK = struct.Struct(f"{SOFF['mekf'] - SOFF['mode']}d")        # mode .. has_mekf
_B_ORBIT_STATE, _B_MODE = SOFF["r"] * _D8, SOFF["mode"] * _D8
# to_model reads the state by these positions
_R, _V, _T_ORBIT, _FIX, _N_REFS, _REF_B, _SUN_I, _GYRO_PREV, _B_PREV, _FD, _MODE, _S_OUT = (
    SOFF[n] - STATE_OFFSET for n in ("r", "v", "t_orbit", "fix", "n_refs", "ref_B", "sun_I", "gyro_prev",
                                     "B_prev", "fd_has_ref", "mode", "out"))
assert [SOFF[n] - SOFF["fd_has_ref"] for n in ("fd_c_ref", "fd_w", "fd_valid", "fd_t_est")] == [2, 11, 14, 17] \
    and [SOFF[n] - SOFF["mode"] for n in ("n_fault", "mode_prev", "integral", "dumping", "ran", "out")] \
    == [2, 6, 7, 10, 11, 12] and SOFF["has_mekf"] == SOFF["out"] + N_OUT
_IN = struct.Struct(f"{N_IN}d")
_OUT = struct.Struct(f"{N_OUT}d")
_REF_IN = struct.Struct("7d")                                         # ref_ready, ref_B_I, ref_sun_I
_MEKF_OUT = struct.Struct(f"{Mekf.FLAT_VARIABLE}d")
_B_ORBIT, _B_R, _B_EST, _B_NOM, _B_INT = (OFF[n] * _D8 for n in ("t_orbit", "r", "q_OI", "att_err", "integral"))
_B_STATE, _B_REF_READY = STATE_OFFSET * _D8, COFF["ref_ready"] * _D8
# FswKernel.estimate reads the outputs by these positions (from q_OI)
assert [OFF[n] - OFF["q_OI"] for n in ("q_TI", "w_OI", "s_B", "sun_valid", "meas_ok", "q_meas", "C_BO",
                                       "innovation", "bias", "w_gyro", "w_gyro_max", "att_ok", "q_att",
                                       "q_BT", "C_BT", "err_angle", "converged", "h_B", "h_k", "frac")] \
    == [4, 8, 11, 14, 17, 18, 22, 31, 32, 35, 38, 39, 40, 44, 48, 57, 58, 59, 62, 66]
# fsw_step reads the inputs and writes the outputs by the interface's positions (its I_* and O_*;
# FswKernel.step, flat_outputs and _set_outputs by these names)
assert [(v.name, v.size) for v in ADCS_FSW.of("input")] == [
    ("gyro_w_B", 3), ("mag_B_B", 3), ("css_I", 6), ("gnss_r_I", 3), ("gnss_v_I", 3), ("gnss_valid", 1),
    ("tach_w_wheel", 4), ("st_q_BI", 4), ("st_valid", 1), ("mode_request", 1), ("wheel_failed_tc", 4)]
assert [(v.name, v.size) for v in ADCS_FSW.of("output")] == [
    ("tau_w_cmd", 4), ("m_cmd_B", 3), ("mode", 1), ("q_BI_est", 4), ("w_BI_B_est", 3), ("gyro_bias_est", 3),
    ("att_err_euler123", 3), ("P_att_diag", 3), ("P_bias_diag", 3), ("sun_B_est", 3), ("sun_valid", 1),
    ("eclipse", 1), ("filter_converged", 1)] and W == 4
assert COFF["ref_B_I"] == COFF["ref_ready"] + 1 and COFF["ref_sun_I"] == COFF["ref_ready"] + 4
_ZERO3, _ZERO6, _ZERO9 = (0.0,) * 3, (0.0,) * 6, (0.0,) * 9

_P = ctypes.POINTER(ctypes.c_double)
# fsw_propagate_orbit, fsw_estimate and fsw_nominal take only pointers and are called without
# argtypes (ctypes passes the arrays, and None, as pointers itself: half the cost of the
# checked conversion); the others are for the tests
_PROTOTYPES = {
    "fsw_ws_size": ([], ctypes.c_int), "fsw_mekf_size": ([], ctypes.c_int), "fsw_ctx_size": ([], ctypes.c_int),
    "fsw_state_offset": ([], ctypes.c_int),
    "fsw_step": ([ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p], ctypes.c_int),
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
    if (lib.fsw_ws_size(), lib.fsw_mekf_size(), lib.fsw_ctx_size(), lib.fsw_state_offset()) \
            != (WS_SIZE, MEKF_SIZE, CTX_SIZE, STATE_OFFSET):
        raise RuntimeError("fsw_kernel.so does not match fsw_kernel.py's layout: rebuild it")
    return lib


def attach(model):
    """An FswKernel for the model, or None (then the model's Python runs)."""
    lib = load()
    return None if lib is None else FswKernel(lib, model)


def _pad(x, n):
    return tuple(x) + (0.0,) * (n - len(x))


def flat_outputs(o) -> list:
    """ADCS_FSW.flatten_outputs, unrolled."""
    return [*o["tau_w_cmd"], *o["m_cmd_B"], o["mode"], *o["q_BI_est"], *o["w_BI_B_est"], *o["gyro_bias_est"],
            *o["att_err_euler123"], *o["P_att_diag"], *o["P_bias_diag"], *o["sun_B_est"], o["sun_valid"],
            o["eclipse"], o["filter_converged"]]


def _set_outputs(o, x, i):
    """The outputs dict o from the flat outputs at x[i:] (group_outputs, unrolled)."""
    o["tau_w_cmd"], o["m_cmd_B"], o["mode"] = x[i:i + 4], x[i + 4:i + 7], int(x[i + 7])
    o["q_BI_est"], o["w_BI_B_est"], o["gyro_bias_est"] = x[i + 8:i + 12], x[i + 12:i + 15], x[i + 15:i + 18]
    o["att_err_euler123"], o["P_att_diag"], o["P_bias_diag"] = x[i + 18:i + 21], x[i + 21:i + 24], x[i + 24:i + 27]
    o["sun_B_est"], o["sun_valid"] = x[i + 27:i + 30], x[i + 30] != 0.0
    o["eclipse"], o["filter_converged"] = x[i + 31] != 0.0, x[i + 32] != 0.0


def _typed(o) -> list:
    """fsw_step's outputs as the Python's: the mode an int, the Booleans bool."""
    return [*o[0:7], int(o[7]), *o[8:30], o[30] != 0.0, o[31] != 0.0, o[32] != 0.0]


class FswKernel:
    """The kernel and one model's context (its workspace, configuration and cycle state)."""

    def __init__(self, lib, model):
        m = model
        self._orbit, self._estimate, self._nominal = lib.fsw_propagate_orbit, lib.fsw_estimate, lib.fsw_nominal
        self._step = lib.fsw_step
        self.ctx = ctx = (ctypes.c_double * CTX_SIZE)()
        self.ws = ctx                                   # Ws is the context's beginning
        self.mx = (ctypes.c_double * MEKF_SIZE).from_buffer(ctx, SOFF["mekf"] * _D8)
        self.inp, self.out = (ctypes.c_double * N_IN)(), (ctypes.c_double * N_OUT)()
        # what an orchestrator needs to call fsw_step(ctx, t, h, in, out) itself (FswModel.step_flat)
        self.step_address = ctypes.cast(lib.fsw_step, ctypes.c_void_p).value
        self.ctx_address = ctypes.addressof(ctx)
        self._args = (self.ctx_address, ctypes.addressof(self.inp), ctypes.addressof(self.out))
        self.mx_of = None       # the Mekf whose state mx holds
        self.rows_of = None     # the active-wheel mask whose allocation rows ws holds
        self.pad = (0.0,) * (W - m.n_w)
        self.triad_cube = m.method == 0 and m.css_normals == CUBE_NORMALS   # what fsw_estimate does
        nw = m.n_w
        cfg = (m.P, m.onboard_j2, m.target != 0, m.css_min,
               m.mag_min, m.sun_first, math.radians(m.conv_deg), nw,
               *_pad([x for a in m.axes for x in a], 3 * W), *_pad(m.wheel_J[:nw], W), *_pad(m.h_max[:nw], W),
               m.pid.kp, m.pid.ki, m.pid.kd, m.pid.i_max, *_pad(m.alloc.tmax, W), m.dump_gain, *m.m_max)
        ctx[0:len(cfg)] = cfg
        assert len(cfg) == OFF["rows"]
        from . import model as fsw_model    # its constants (model.py imports this module)
        step_cfg = (m.t0, m.jd0, m.n_ref, fsw_model.MAX_CYCLES_PER_STEP, self.triad_cube, m.mtq, m.dump_on,
                    m.dumping.on_level, m.dumping.off_level, m.safe_err, m.sat_fraction, m.diverge,
                    *[p.n for p in m.logic.faults], m.fd.dtheta, m.fd.max_interval, fsw_model.MIN_FIX_RADIUS,
                    fsw_model.MAX_FIX_RADIUS, fsw_model.MAX_FIX_SPEED)
        ctx[COFF["t0"]:COFF["failed"]] = step_cfg
        if m.field.kind == 0:   # fsw_step evaluates the references itself (env_kernel.h's IGRF)
            tables = geomagnetic.field_tables(m.field.degree)   # cached: its pointers stay valid
            ctypes.memmove(ctypes.addressof(ctx) + COFF["field"] * _D8, ctypes.addressof(tables),
                           ctypes.sizeof(tables))
            ctx[COFF["field_c"]] = 1.0

    # ---------------------------------------------------------------- fsw_step
    @property
    def loaded(self) -> bool:
        """The context holds the model's cycle state (fsw_step may run), not its Python objects."""
        return self.ctx[COFF["loaded"]] != 0.0

    def step(self, t, h, inputs) -> int:
        """fsw_step on the inputs (a dict of the interface's inputs): its return code."""
        u = inputs
        _IN.pack_into(self.inp, 0, *u["gyro_w_B"], *u["mag_B_B"], *u["css_I"], *u["gnss_r_I"], *u["gnss_v_I"],
                      u["gnss_valid"], *u["tach_w_wheel"], *u["st_q_BI"], u["st_valid"], u["mode_request"],
                      *u["wheel_failed_tc"])
        ctx, inp, out = self._args
        return self._step(ctx, t, h, inp, out)

    def again(self, t, h) -> int:
        """fsw_step once more on the same inputs."""
        ctx, inp, out = self._args
        return self._step(ctx, t, h, inp, out)

    def outputs(self) -> list:
        """The outputs of the last fsw_step that returned FSW_DONE, as step_flat's list."""
        return _typed(_OUT.unpack_from(self.out))

    def held_outputs(self) -> list:
        """The model's outputs held in the loaded state, as step_flat's list."""
        return _typed(_OUT.unpack_from(self.ctx, SOFF["out"] * _D8))

    def reference_request(self):
        """(k, r, jd) of FSW_NEED_REF: cycle k's references are wanted at r (m, inertial) and jd."""
        c = self.ctx
        return int(c[COFF["ref_need_k"]]), tuple(c[COFF["ref_r"]:COFF["ref_r"] + 3]), c[COFF["ref_jd"]]

    def set_references(self, B_I, sun_I):
        """The answer to reference_request, marked ready."""
        _REF_IN.pack_into(self.ctx, _B_REF_READY, 1.0, *B_I, *sun_I)

    def may_run(self, model) -> bool:
        """fsw_step may run the model's next cycle (its common case: NOMINAL since the last
        cycle, the filter running, TRIAD with the cube sun sensors)."""
        return (self.triad_cube and model.logic.mode == NOMINAL and model.mode_prev == NOMINAL
                and model.mekf is not None)

    def declines_next(self) -> bool:
        """may_run, false for the loaded state: fsw_step hands its next cycle to the Python."""
        c = self.ctx
        return not (self.triad_cube and c[SOFF["mode"]] == NOMINAL and c[SOFF["mode_prev"]] == NOMINAL
                    and c[SOFF["has_mekf"]])

    def from_model(self, model, failed):
        """Load the model's cycle state, and the wheel configuration of the flags `failed`
        (fsw_step runs cycles with these flags only); the state is the context's from now on.
        When fsw_step cannot run the next cycle (not NOMINAL, no filter, not TRIAD with the cube
        sensors), only what it declines it on and the outputs are loaded: it hands that cycle
        straight back, and to_model has nothing but k to copy back."""
        m, lg, mk, ctx = model, model.logic, model.mekf, self.ctx
        ctx[COFF["ref_ready"]] = 0.0
        if self.may_run(m):
            self._load_cycle_state(m, failed)
        _MODE_BLOCK.pack_into(ctx, _B_MODE, lg.mode, lg.cycles_in_mode, *[p.count for p in lg.faults], m.mode_prev,
                              *m.pid.integral, m.dumping.active, 0.0, *flat_outputs(m._out), mk is not None)
        ctx[SOFF["k"]], ctx[COFF["loaded"]] = m.k, 1.0

    def _load_cycle_state(self, m, failed):
        """from_model's part before the mode logic: orbit, references, previous readings, the
        finite-difference rate, the filter, the wheel configuration."""
        fd, mk, ctx = m.fd, m.mekf, self.ctx
        wheels, active = m._wheel_config(failed)
        three = wheels == WHEELS_3AXIS
        if three:
            self.load_rows(m, active)
        ctx[COFF["failed"]:COFF["loaded"]] = (*_pad(failed[:m.n_w], W), three)
        ctx[OFF["active"]:OFF["active"] + W] = (*active, *self.pad)
        # with TRIAD on the cube sensors the Python's cycles change the filter through
        # FswKernel.estimate only, which keeps mx the filter's (else it unbinds it)
        if self.mx_of is not mk:
            self.mx[:] = mk.flat_state()
            self.mx_of = mk
        fix, refs, c_ref = m.last_fix, m.ref_k, fd._c_ref
        gp, bp, t_est = m.gyro_prev, m.B_prev, fd.t_estimate
        n = len(refs)
        _ORBIT_BLOCK.pack_into(
            ctx, _B_ORBIT_STATE, *m.r, *m.v, m.t_orbit,
            fix is not None, *(fix[0] + fix[1] if fix is not None else _ZERO6),
            n, *[k for k, _ in refs], *_ZERO6[:2 - n], *[x for _, b in refs for x in b], *_ZERO6[:3 * (2 - n)],
            *(m.sun_I or _ZERO3),
            gp is not None, *(gp or _ZERO3), bp is not None, *(bp or _ZERO3),
            c_ref is not None, fd._t_ref or 0.0, *(c_ref[0] + c_ref[1] + c_ref[2] if c_ref else _ZERO9),
            *fd.w, fd.valid, fd.interval, t_est is not None, t_est or 0.0)

    def to_model(self, model):
        """Copy the cycle state back into the model's Python objects, which hold it from now on.
        What fsw_step's cycles leave that the context does not keep is set as the Python's
        cycles leave it: the residual-dipole estimator is reset in every NOMINAL cycle."""
        m, fd, lg, ctx = model, model.fd, model.logic, self.ctx
        ctx[COFF["loaded"]] = 0.0
        m.k = int(ctx[SOFF["k"]])
        if not ctx[SOFF["ran"]]:    # no cycle run here: the rest is the model's already
            return
        x = _STATE.unpack_from(ctx, _B_STATE)
        m.r, m.v, m.t_orbit = x[_R:_R + 3], x[_V:_V + 3], x[_T_ORBIT]
        m.last_fix = (x[_FIX:_FIX + 3], x[_FIX + 3:_FIX + 6]) if x[_FIX - 1] else None
        n = int(x[_N_REFS])
        m.ref_k = [(int(x[_N_REFS + 1 + i]), x[_REF_B + 3 * i:_REF_B + 3 * i + 3]) for i in range(n)]
        if n:
            m.sun_I = x[_SUN_I:_SUN_I + 3]
        m.gyro_prev = x[_GYRO_PREV:_GYRO_PREV + 3] if x[_GYRO_PREV - 1] else None
        m.B_prev = x[_B_PREV:_B_PREV + 3] if x[_B_PREV - 1] else None
        i = _FD
        fd._t_ref, fd._c_ref = ((x[i + 1], (x[i + 2:i + 5], x[i + 5:i + 8], x[i + 8:i + 11])) if x[i]
                                else (None, None))
        fd._w, fd.valid, fd.interval = x[i + 11:i + 14], x[i + 14] != 0.0, x[i + 15]
        fd.t_estimate = x[i + 17] if x[i + 16] else None
        i = _MODE
        lg.mode, lg.cycles_in_mode, m.mode_prev = int(x[i]), int(x[i + 1]), int(x[i + 6])
        for p, count in zip(lg.faults, x[i + 2:i + 6]):
            p.count = int(count)
        m.pid.integral, m.dumping.active = x[i + 7:i + 10], x[i + 10] != 0.0
        if m.mres is not None:
            m.mres.reset()
        _set_outputs(m._out, x, _S_OUT)
        if x[_S_OUT + N_OUT]:
            m.mekf.set_flat_state(x[_S_OUT + N_OUT + 1:_S_OUT + N_OUT + 1 + Mekf.FLAT_VARIABLE])

    def load_rows(self, model, active):
        """The allocation rows of the active wheels into the workspace (fsw_nominal's)."""
        if active is not self.rows_of:
            rows = model.alloc.rows(active)
            self.ws[OFF["rows"]:OFF["t_orbit"]] = _pad([x for r in rows for x in r], 3 * W)
            self.rows_of = active

    # ---------------------------------------------------------------- the pieces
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
        self.load_rows(model, active)
        _NOM_IN.pack_into(ws, _B_NOM, *att_err, dump, *q_att, *w_gyro, *w_OI_I, *h_B, *B_B, *model.pid.integral)
        self._nominal(ws)
        o = _NOM_OUT.unpack_from(ws, _B_INT)
        model.pid.integral = o[0:3]
        return o[3:3 + W], o[3 + W:6 + W]
