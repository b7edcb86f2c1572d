"""Shared helpers of the plant tests (no tests here): run the plant's C core (fmus.core.Core)
with prescribed inputs and record outputs; the plant's C functions for single equations
(tests/support/clib.py); rotations and references written independently of the C (the DCM, a DOP853
orbit with J2) and the environment grid's interpolation error against the exact models."""
from __future__ import annotations

import ctypes
import functools
import math
from ctypes import POINTER, c_double, c_int, c_int32

import numpy as np
from scipy.integrate import solve_ivp

from support import clib
from support.common import C as common_c
from support.cores import ModelCore

MU = 3.986004418e14
RE = 6378137.0
J2 = 1.0826261738522e-3

# Disturbances off: torque-free rigid body (plus whatever the test switches on).
QUIET = {"residual_dipole_on": False, "gravity_gradient_on": False}

VEC_OUTPUTS = ("q_BI", "w_BI_B", "r_I", "v_I", "B_B", "sun_B", "w_wheel", "h_wheel", "tau_wheel",
               "m_B", "tau_mtq_B", "tau_dist_B", "H_I", "q_BO", "euler123_BO", "w_BO_B", "q_BL",
               "euler121_BL")
SCALAR_OUTPUTS = ("illumination", "E_kin", "nadir_angle")


class Plant(ModelCore):
    """One plant core at t0 = 0 with the parameters `params` (base names, tuples for vectors
    and matrices, or FMI scalar names); `time` follows the steps."""

    def __init__(self, params: dict | None = None, inputs: dict | None = None, **kw):
        super().__init__("Plant", 0.0, [{**(params or {}), **(inputs or {})}], **kw)
        itf = self.core.interface
        self._vrs = {v.name: itf.vr_of[v.name] for v in itf.variables}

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


# ---------------------------------------------------------------- independent references
def dcm(q):
    """C(q), seed 001 eq. 3, written out independently of fmus/common/rotation.c."""
    e = np.asarray(q[:3])
    n = q[3]
    ex = np.array([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])
    return (n * n - e @ e) * np.eye(3) + 2 * np.outer(e, e) - 2 * n * ex


def dcm_T(q):
    """C(q)^T for an array of quaternions (n, 4), seed 001 eq. 3 (as dcm)."""
    e, n = q[:, :3], q[:, 3]
    ex = np.zeros((len(q), 3, 3))
    ex[:, 0, 1], ex[:, 0, 2], ex[:, 1, 2] = -e[:, 2], e[:, 1], -e[:, 0]
    ex -= ex.transpose(0, 2, 1)
    C = ((n * n - (e * e).sum(1))[:, None, None] * np.eye(3) + 2 * e[:, :, None] * e[:, None, :]
         - 2 * n[:, None, None] * ex)
    return C.transpose(0, 2, 1)


def angle_between(Ca, Cb):
    """Principal angle of Ca Cb^T (rad), robust near zero."""
    d = Ca @ Cb.T
    skew = np.array([d[1, 2] - d[2, 1], d[2, 0] - d[0, 2], d[0, 1] - d[1, 0]]) / 2
    return math.atan2(np.linalg.norm(skew), (np.trace(d) - 1) / 2)


def j2_reference(r0, v0, t):
    """The orbit from (r0, v0) at the times t, two-body + J2 integrated by scipy's DOP853."""
    def f(_, y):
        r, v = y[:3], y[3:]
        rn = np.linalg.norm(r)
        zr2 = (r[2] / rn) ** 2
        a = -MU * r / rn**3 - 1.5 * J2 * MU * RE**2 / rn**5 * r * np.array([1 - 5 * zr2, 1 - 5 * zr2, 3 - 5 * zr2])
        return np.concatenate([v, a])
    sol = solve_ivp(f, (0, t[-1]), np.concatenate([r0, v0]), method="DOP853", rtol=1e-13, atol=1e-6,
                    t_eval=t)
    return sol.y[:3].T


# ---------------------------------------------------------------- the environment tests' epoch
ENV_EPOCH = "2026-03-20T00:00:00Z"


def run_at_env_epoch(params: dict, *args, **kw) -> dict:
    """The plant at the environment tests' epoch (their expectations are computed for it)."""
    return run({"epoch_utc": ENV_EPOCH, **params}, *args, **kw)


@functools.lru_cache(maxsize=None)
def _env_jd0() -> float:
    return common_c.jd_from_iso(ENV_EPOCH)


def env_jd(t):
    """Julian date at t s after ENV_EPOCH."""
    return _env_jd0() + np.asarray(t) / 86400.0


def interpolation_errors(params, n_steps, h):
    """Outputs against the exact models evaluated at each output instant t_k = k h and the
    output position r_I: max |B_I - FieldModel(r_I, t)| (B_I = C_BI^T B_B), max angle of sun_B
    to the sun direction, max |illumination - shadow.illumination|, and max |r_I - r_ref|
    against an independent DOP853 orbit with J2 (the plant at ENV_EPOCH)."""
    C = common_c
    rec = run_at_env_epoch(params, n_steps, h, names=("q_BI", "r_I", "v_I", "B_B", "sun_B", "illumination"))
    field = C.GeoField(0, 13)
    jd = env_jd(np.arange(n_steps + 1) * h).tolist()     # plain floats: numpy scalars are slow here
    r = rec["r_I"]
    CT = dcm_T(rec["q_BI"])
    B_exact = np.array([C.field_I(field, x, d) for x, d in zip(r.tolist(), jd)])
    r_sun = np.array([C.sun_position_I(d) for d in jd])
    ill = np.array([C.illumination(x, s) for x, s in zip(r.tolist(), r_sun.tolist())])
    to_sun = (r_sun - r) / np.linalg.norm(r_sun - r, axis=1)[:, None]
    ref = j2_reference(r[0], rec["v_I"][0], np.arange(n_steps + 1) * h)
    return (np.linalg.norm(np.einsum("kij,kj->ki", CT, rec["B_B"]) - B_exact, axis=1).max(),
            np.linalg.norm(np.einsum("kij,kj->ki", CT, rec["sun_B"]) - to_sun, axis=1).max(),
            np.abs(rec["illumination"] - ill).max(), np.linalg.norm(r - ref, axis=1).max())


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
