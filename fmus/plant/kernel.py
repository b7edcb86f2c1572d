"""The plant's compiled kernel (plant_kernel.c) behind PlantModel: its workspace, and the copies
between the Python model and it.

The workspace holds the constants, the current environment-grid interval, the state (y, N, e)
and the step's inputs and outputs. While the kernel runs, the state lives there: the model
copies it back (`to_model`) only when it is pickled, so a saved FMU state is the same with
and without the kernel, and restores into either.
"""
from __future__ import annotations

import ctypes
from ctypes import c_double, c_int, c_int32, c_int64, c_void_p

from ..common import kernels
from .interface import MAX_WHEELS

NAME = "plant_kernel"
_N_BASE = 7
_W = MAX_WHEELS


def _d(n):
    return c_double * n


class Workspace(ctypes.Structure):
    """plant_kernel.c's plant_ws, field for field."""
    _fields_ = [
        ("J", _d(9)), ("Jp", _d(9)), ("Jpi", _d(9)), ("gg_diag", _d(3)), ("cp", _d(3)),
        ("m_res", _d(3)), ("nadir", _d(3)), ("q_OL", _d(4)),
        ("ax", _d(_W)), ("ay", _d(_W)), ("az", _d(_W)), ("jw", _d(_W)), ("visc", _d(_W)),
        ("tau_max", _d(_W)), ("h_max", _d(_W)), ("coulomb", _d(_W)), ("stick", _d(_W)),
        ("dt", c_double), ("aero_k", c_double),
        *[(name, c_int32) for name in ("n", "m", "J_diag", "Jp_diag", "gg_on", "viscous",
                                       "has_coulomb", "has_friction", "corotating", "j2_on")],
        ("k", c_int64),
        ("env0", _d(9)), ("env1", _d(9)), ("tc", _d(18)), ("cr", _d(12)), ("cv", _d(12)),
        ("rho0", c_double), ("drho", c_double),
        *[(name, _d(3)) for name in ("r0", "v0", "B0", "s0", "r1", "v1", "B1", "s1", "dB", "ds")],
        ("N", c_int64), ("y", _d(_N_BASE + _W)), ("e", _d(9)),
        ("m_B", _d(3)), ("cmd", _d(_W)), ("failed", c_int32 * _W), ("sub", c_int32), ("constant", c_int32),
        ("m_tot", _d(3)), ("tau", _d(_W)), ("acc", _d(_W)), ("tau_avg", _d(_W)),
        ("out", _d(63)),
        ("mtq_max", _d(3)), ("fused_n_sub", c_int32), ("fused_pad", c_int32),
    ]


class PlantKernel:
    """The kernel bound to one model: load() gives None when there is no kernel to run."""

    @classmethod
    def load(cls, model, q_OL):
        lib = kernels.load(NAME)
        return None if lib is None else cls(lib, model, q_OL)

    def __init__(self, lib, model, q_OL):
        lib.plant_ws_size.restype = c_int64
        if lib.plant_ws_size() != ctypes.sizeof(Workspace):
            raise RuntimeError(f"{NAME}: workspace of {lib.plant_ws_size()} bytes, kernel.py "
                               f"expects {ctypes.sizeof(Workspace)} (a stale binary?)")
        self._run = lib.plant_run
        self._run.argtypes, self._run.restype = (c_void_p, c_int), c_int
        self._outputs = lib.plant_outputs
        self._outputs.argtypes, self._outputs.restype = (c_void_p,), None
        self._fused_step = ctypes.cast(lib.plant_fused_step, c_void_p).value
        self.ws = w = Workspace()
        self._addr = ctypes.addressof(w)
        # views into the workspace, made once (each field access builds a new one)
        self._m_B, self._cmd, self._failed, self._out = w.m_B, w.cmd, w.failed, w.out
        cfg, n = model.cfg, model.n
        w.J[:], w.Jp[:], w.Jpi[:] = cfg.J, cfg.Jp, cfg.Jpi
        w.gg_diag[:], w.cp[:], w.m_res[:], w.nadir[:], w.q_OL[:] = cfg.gg_diag, cfg.cp_B, model.m_res, model.nadir_axis, q_OL
        for i, (ax, ay, az, jw, visc) in enumerate(cfg.wheels):
            w.ax[i], w.ay[i], w.az[i], w.jw[i], w.visc[i] = ax, ay, az, jw, visc
            w.tau_max[i], w.h_max[i], w.coulomb[i], w.stick[i] = (
                model.tau_max[i], model.h_max[i], model.coulomb[i], model.stick[i])
        w.dt, w.aero_k, w.n, w.m = model.dt, model.grid.aero_k, n, model.m
        w.mtq_max[:] = model.mtq_max
        w.J_diag, w.Jp_diag, w.gg_on, w.viscous = cfg.J_diag, cfg.Jp_diag, cfg.gg_on, cfg.viscous
        w.has_coulomb, w.has_friction = model.has_coulomb, model.has_friction
        w.corotating, w.j2_on = model.grid.corotating, model.j2_on
        self.load_interval(model.grid)
        w.N, w.e[:] = model.N, model.e
        w.y[:n + _N_BASE] = model.y
        w.m_B[:] = model.m_B
        w.tau_avg[:n] = model.tau_avg
        self._outputs(self._addr)

    def load_interval(self, grid):
        """The grid's current interval (after construction and after each advance)."""
        w, p0, p1 = self.ws, grid.p0, grid.p1
        w.k = grid.k
        w.env0[:], w.env1[:], w.tc[:] = p0.env, p1.env, grid.torque_coef
        w.cr[:] = [x for row in grid.cr for x in row]
        w.cv[:] = [x for row in grid.cv for x in row]
        w.rho0, w.drho = p0.rho_k, grid.drho
        w.r0[:], w.v0[:], w.B0[:], w.s0[:] = p0.r, p0.v, p0.B, p0.r_sun
        w.r1[:], w.v1[:], w.B1[:], w.s1[:] = p1.r, p1.v, p1.B, p1.r_sun
        w.dB[:], w.ds[:] = grid.dB, grid.ds

    def step(self, grid, m_B, cmd, failed, n_sub: int) -> tuple[bool, int]:
        """One communication step of n_sub sub-steps: (state finite?, sub-steps done since t0)."""
        self._m_B[:] = m_B
        self._cmd[:len(cmd)] = cmd
        self._failed[:len(failed)] = failed
        while (rc := self._run(self._addr, n_sub)) == 0:
            grid.advance()
            self.load_interval(grid)
        return rc > 0, self.ws.N

    def fused(self, n_sub: int) -> tuple[int, int]:
        """(plant_fused_step's address, the workspace's) for orchestration/fused_loop.c, its
        steps of n_sub sub-steps."""
        self.ws.fused_n_sub = n_sub
        return self._fused_step, self._addr

    def outputs(self) -> list[float]:
        """Every output scalar, in the interface's order."""
        return self._out[:]

    def to_model(self, model):
        """Copy the state back into the Python model."""
        w, n = self.ws, model.n
        model.y = w.y[:n + _N_BASE]
        model.N, model.e = w.N, tuple(w.e)
        model.tau_avg = tuple(w.tau_avg[:n])
