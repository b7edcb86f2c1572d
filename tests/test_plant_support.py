"""Shared helpers of the plant tests (no tests here): run the plant's C core (fmus.core.Core)
with prescribed inputs and record outputs; the plant's C functions for single equations
(tests/clib.py)."""
from __future__ import annotations

import ctypes
import functools
from ctypes import POINTER, c_double, c_int, c_int32

import numpy as np

import clib
from fmus.core import Core

# Disturbances off: torque-free rigid body (plus whatever the test switches on).
QUIET = {"residual_dipole_on": False, "gravity_gradient_on": False}

VEC_OUTPUTS = ("q_BI", "w_BI_B", "r_I", "v_I", "B_B", "sun_B", "w_wheel", "h_wheel", "tau_wheel",
               "m_B", "tau_mtq_B", "tau_dist_B", "H_I", "q_BO", "euler123_BO", "w_BO_B", "q_BL",
               "euler121_BL")
SCALAR_OUTPUTS = ("illumination", "E_kin", "nadir_angle")


class Plant:
    """One plant core at t0 = 0 with the parameters `params` (base names, tuples for vectors
    and matrices, or FMI scalar names); `time` follows the steps."""

    def __init__(self, params: dict | None = None, inputs: dict | None = None, **kw):
        self.core = Core.load("Plant", **kw)
        self.core.setup(0.0)
        self.core.enter_init()
        self.core.set({**(params or {}), **(inputs or {})})
        self.core.exit_init()
        self.time = 0.0
        itf = self.core.interface
        self._vrs = {v.name: itf.vr_of[v.name] for v in itf.variables}

    def set(self, values: dict):
        self.core.set(values)

    def step(self, h: float):
        self.core.step(self.time, h)
        self.time += h

    def get(self, name: str):
        """A variable as a float or a numpy array (from the value array: no per-scalar calls)."""
        v = self.core.lib.adcs_values(self.core.handle)
        r = self._vrs[name]
        x = np.array([v[i] for i in r])
        return x if len(r) > 1 else x[0]


def record(plant: Plant, n_steps: int, h: float, names=VEC_OUTPUTS + SCALAR_OUTPUTS, inputs=None,
           every: int = 1) -> dict:
    """Step n_steps of size h (inputs: dict set before every step, or a callable t -> dict);
    return {'t': times, name: array} sampled at t0 and every `every` steps."""
    rec = {n: [] for n in ["t", *names]}

    def sample():
        rec["t"].append(plant.time)
        for n in names:
            rec[n].append(plant.get(n))

    sample()
    for k in range(n_steps):
        if inputs is not None:
            plant.set(inputs(plant.time) if callable(inputs) else inputs)
        plant.step(h)
        if (k + 1) % every == 0:
            sample()
    return {n: np.asarray(v) for n, v in rec.items()}


def run(params: dict, n_steps: int, h: float, **kw) -> dict:
    return record(Plant(params), n_steps, h, **kw)


# ---------------------------------------------------------------- single equations in C
MAX_WHEELS, NB = 4, 7
D = POINTER(c_double)


class PlantConfig(ctypes.Structure):
    """dynamics.h's PlantConfig."""
    _fields_ = [("J", c_double * 9), ("Jp", c_double * 9), ("Jpi", c_double * 9), ("gg_diag", c_double * 3),
                ("cp", c_double * 3), ("ax", c_double * 4), ("ay", c_double * 4), ("az", c_double * 4),
                ("jw", c_double * 4), ("visc", c_double * 4),
                *[(n, c_int32) for n in ("n", "J_diag", "Jp_diag", "viscous", "gg_on", "aero_on")]]


def config(J, wheels=(), gg_on=True, aero_on=True, cp=(0.0, 0.0, 0.0)) -> PlantConfig:
    """A PlantConfig as the plant builds it: wheels = [(axis, Jw, viscous), ...]."""
    J = np.asarray(J, dtype=float)
    Jp = J - sum((jw * np.outer(a, a) for a, jw, _ in wheels), np.zeros((3, 3)))
    Jpi = np.linalg.inv(Jp)
    c = PlantConfig()
    c.J[:], c.Jp[:], c.Jpi[:] = J.ravel(), Jp.ravel(), Jpi.ravel()
    c.gg_diag[:] = (J[2, 2] - J[1, 1], J[0, 0] - J[2, 2], J[1, 1] - J[0, 0])
    c.cp[:] = cp
    for i, (a, jw, visc) in enumerate(wheels):
        c.ax[i], c.ay[i], c.az[i], c.jw[i], c.visc[i] = *a, jw, visc
    c.n = len(wheels)
    off = [1, 2, 3, 5, 6, 7]
    c.J_diag = int(not J.ravel()[off].any())
    c.Jp_diag = int(not Jpi.ravel()[off].any())
    c.viscous = int(any(v for _, _, v in wheels))
    c.gg_on, c.aero_on = int(gg_on), int(aero_on)
    return c


@functools.lru_cache(maxsize=None)
def lib():
    """The plant's C (and fmus/common's) with every function visible."""
    C = POINTER(PlantConfig)
    return clib.functions(clib.model("Plant"), {
        "plant_rk4": (None, C, D, c_double, D, D, D, D, D),
        "plant_external_torque": (None, C, D, D, D, D),
        "plant_body_rate": (None, C, D, D),
        "plant_motor_torque": (c_double, c_double, c_int, c_double, c_double, c_double, c_double),
        "plant_coulomb_torque": (c_double, c_double, c_double, c_double),
        "plant_sticks": (c_int, c_double, c_double, c_double, c_double),
        "plant_orbit_frame_rate": (None, D, D, D, c_int, D),
    })
