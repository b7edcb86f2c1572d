"""The plant's compiled kernel (plant_kernel.c) behind PlantModel: its workspace, and the copies
between the Python model and it.

The workspace holds the constants, the current environment-grid interval, the state (y, N, e)
and the step's inputs and outputs. While the kernel runs, the state lives there, and with the
IGRF field so does the grid, which the kernel advances itself: the model's EnvironmentGrid
stays at the interval it last loaded. The model copies both back (`to_model`) only when it is
pickled, so a saved FMU state is the same with and without the kernel, and restores into
either; and the grid when the kernel hands an advance back to the Python (`advance`).
"""
from __future__ import annotations

import ctypes
from ctypes import c_double, c_int, c_int32, c_int64, c_void_p

from ..common import geomagnetic, kernels
from .environment_grid import GridPoint
from .interface import MAX_WHEELS

NAME = "plant_kernel"
_N_BASE = 7
_W = MAX_WHEELS


def _d(n):
    return c_double * n


class Point(ctypes.Structure):
    """plant_kernel.c's grid_point: an environment_grid.GridPoint."""
    _VECTORS = ("r", "v", "a", "B", "r_sun", "g", "g_dot")
    _fields_ = [*[(name, _d(3)) for name in _VECTORS], ("env", _d(9)), ("rho_k", c_double)]

    def load(self, p: GridPoint):
        self.r[:], self.v[:], self.a[:], self.B[:], self.r_sun[:] = p.r, p.v, p.a, p.B, p.r_sun
        self.g[:], self.g_dot[:], self.env[:], self.rho_k = p.g, p.g_dot, p.env, p.rho_k

    def grid_point(self) -> GridPoint:
        p = GridPoint()
        for name in (*self._VECTORS, "env"):
            setattr(p, name, tuple(getattr(self, name)))
        p.rho_k = self.rho_k
        return p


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
        ("jd0", c_double), ("T", c_double), ("field", geomagnetic.FieldTables),
        ("grid_c", c_int32), ("grid_pad", c_int32),
        ("k", c_int64), ("p0", Point), ("p1", Point),
        ("tc", _d(18)), ("cr", _d(12)), ("cv", _d(12)), ("drho", c_double), ("dB", _d(3)), ("ds", _d(3)),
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
        grid, field = model.grid, model.grid.field
        w.jd0, w.T = grid.jd0, grid.T
        if field.kind == 0:  # the kernel advances the grid (env_kernel.h has the IGRF field)
            w.field, w.grid_c = geomagnetic.field_tables(field.degree), 1
        self.load_interval(grid)
        w.N, w.e[:] = model.N, model.e
        w.y[:n + _N_BASE] = model.y
        w.m_B[:] = model.m_B
        w.tau_avg[:n] = model.tau_avg
        self._outputs(self._addr)

    def load_interval(self, grid):
        """The Python grid's current interval (after construction and after its advances)."""
        w = self.ws
        w.k = grid.k
        w.p0.load(grid.p0)
        w.p1.load(grid.p1)
        w.tc[:] = grid.torque_coef
        w.cr[:] = [x for row in grid.cr for x in row]
        w.cv[:] = [x for row in grid.cv for x in row]
        w.drho, w.dB[:], w.ds[:] = grid.drho, grid.dB, grid.ds

    def advance(self, grid):
        """The grid's next interval, where the kernel hands it back (plant_run's 0): the
        Python grid catches up with the kernel's, advances (raising its error, if any) and is
        loaded."""
        if self.ws.grid_c:
            self._grid_to_model(grid)
        grid.advance()
        self.load_interval(grid)

    def _grid_to_model(self, grid):
        w = self.ws
        grid.set_interval(w.k, w.p0.grid_point(), w.p1.grid_point())

    def step(self, grid, m_B, cmd, failed, n_sub: int) -> tuple[bool, int]:
        """One communication step of n_sub sub-steps: (state finite?, sub-steps done since t0)."""
        self._m_B[:] = m_B
        self._cmd[:len(cmd)] = cmd
        self._failed[:len(failed)] = failed
        while (rc := self._run(self._addr, n_sub)) == 0:
            self.advance(grid)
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
        """Copy the state (and the grid, when the kernel advances it) back into the Python model."""
        w, n = self.ws, model.n
        if w.grid_c:
            self._grid_to_model(model.grid)
        model.y = w.y[:n + _N_BASE]
        model.N, model.e = w.N, tuple(w.e)
        model.tau_avg = tuple(w.tau_avg[:n])
