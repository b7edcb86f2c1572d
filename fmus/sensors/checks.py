"""Parameter validation: each check raises ParameterError naming the FMI variable, its
value and the valid range, and returns the value as a float (or a tuple of floats)."""
from __future__ import annotations

import math

from ..common.interface import ParameterError

UNIT_TOL = 1e-6  # allowed | |n| - 1 | of a unit-vector parameter or input


def positive(p: dict, name: str) -> float:
    x = float(p[name])
    if not x > 0.0:
        raise ParameterError(name, x, "> 0")
    return x


def non_negative(p: dict, name: str) -> float:
    x = float(p[name])
    if not x >= 0.0:
        raise ParameterError(name, x, ">= 0")
    return x


def vector(p: dict, name: str, ok=None, valid: str = "") -> tuple:
    """A vector parameter whose every element satisfies ok(x) (named `name[i]` if not)."""
    v = tuple(float(x) for x in p[name])
    if ok is not None:
        for i, x in enumerate(v, 1):
            if not ok(x):
                raise ParameterError(f"{name}[{i}]", x, valid)
    return v


def unit_vector(name: str, v) -> tuple:
    v = tuple(float(x) for x in v)
    if abs(math.sqrt(sum(x * x for x in v)) - 1.0) > UNIT_TOL:
        raise ParameterError(name, v, f"a unit vector (| |n| - 1 | <= {UNIT_TOL:g})")
    return v


def seed(p: dict, name: str = "seed") -> int:
    s = p[name]
    if not 0 <= s <= 2**31 - 1:
        raise ParameterError(name, s, "0 to 2147483647")
    return int(s)
