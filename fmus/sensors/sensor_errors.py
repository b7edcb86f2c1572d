"""Deterministic sensor errors shared by the vector sensors: scale factor, misalignment,
saturation, quantisation."""
from __future__ import annotations

import math

from ..common import rotation as rot
from ..common.interface import ParameterError
from . import checks

_I3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def measurement_matrix(p: dict, prefix: str):
    """M = diag(1 + s) C_SB(delta): the sensor axes S are the body axes turned by the
    rotation vector delta (`*_misalignment`, rad; C_SB = I - [delta x] to first order) and
    each axis reads (1 + s_i) times the true component. None when M is the identity."""
    s = checks.vector(p, f"{prefix}_scale_factor", lambda x: x > -1.0, "> -1")
    d = checks.vector(p, f"{prefix}_misalignment")
    angle = rot.norm(d)
    if angle > math.pi:
        raise ParameterError(f"{prefix}_misalignment", d, "a rotation vector of norm <= pi rad")
    if angle == 0.0 and s == (0.0, 0.0, 0.0):
        return None
    c = rot.dcm(rot.quat_from_axis_angle(d, angle)) if angle > 0.0 else _I3
    return tuple(tuple((1.0 + s[i]) * c[i][j] for j in range(3)) for i in range(3))


def clip(x: float, limit: float) -> float:
    return limit if x > limit else (-limit if x < -limit else x)


def quantise(x: float, q: float) -> float:
    """Round to the nearest multiple of q (ties upwards); q = 0 leaves x unchanged, and so
    does a q below the float resolution of x (|x / q| >= 2^52, where x / q may even overflow:
    x is then within one ulp of a multiple of q)."""
    if q > 0.0:
        n = x / q
        if abs(n) < 4503599627370496.0:
            return q * math.floor(n + 0.5)
    return x
