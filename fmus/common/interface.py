"""Declarative component interfaces: one table per FMU, read by the FMI adapter, the
modelDescription writer, the SSP generator, the in-process binding and the docs.

A `Var` is a named signal or parameter; a vector or matrix expands to FMI structured
names (`w_BI_B[1]`, `J_B[2,3]`). Model cores receive parameters and inputs as dicts keyed
by the base name (a float, int, bool or str for scalars, a tuple for vectors, a tuple of
rows for matrices) and return outputs the same way.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

CAUSALITIES = ("parameter", "input", "output")
TYPES = ("Real", "Integer", "Boolean", "String")


class FmuError(Exception):
    """An error the FMU reports to its host as fmi2Error with this message."""


class ParameterError(FmuError):
    """A parameter value outside its valid range, detected at initialisation."""

    def __init__(self, name: str, value, valid: str):
        self.name, self.value, self.valid = name, value, valid
        super().__init__(f"parameter {name} = {_fmt(value)} is invalid: valid range is {valid}")


class InputError(FmuError):
    """An input value that the model cannot use (NaN, infinite, out of domain)."""

    def __init__(self, name: str, value, valid: str = "a finite number"):
        self.name, self.value = name, value
        super().__init__(f"input {name} = {_fmt(value)} is invalid: must be {valid}")


def _fmt(value) -> str:
    if isinstance(value, tuple):
        return "(" + ", ".join(_fmt(v) for v in value) + ")"
    if isinstance(value, float):
        return f"{value:.9g}"
    return repr(value) if isinstance(value, str) else str(value)


@dataclass(frozen=True)
class Var:
    name: str
    causality: str
    start: object
    unit: str = ""
    description: str = ""
    type: str = "Real"
    shape: tuple[int, ...] = ()
    variability: str = ""  # derived from causality and type when empty

    def __post_init__(self):
        if self.causality not in CAUSALITIES:
            raise ValueError(f"{self.name}: causality {self.causality!r}")
        if self.type not in TYPES:
            raise ValueError(f"{self.name}: type {self.type!r}")
        if not self.variability:
            if self.causality == "parameter":
                v = "fixed"
            else:
                v = "continuous" if self.type == "Real" else "discrete"
            object.__setattr__(self, "variability", v)

    @property
    def size(self) -> int:
        return math.prod(self.shape) if self.shape else 1

    def scalar_names(self) -> list[str]:
        if not self.shape:
            return [self.name]
        idx = itertools.product(*(range(1, n + 1) for n in self.shape))
        return [f"{self.name}[{','.join(map(str, i))}]" for i in idx]

    def flat_start(self) -> list:
        if not self.shape:
            return [self.start]
        return list(flatten(self.start))

    def group(self, flat: list):
        """Flat scalars -> the value a model core sees (scalar, tuple or tuple of rows)."""
        if not self.shape:
            return flat[0]
        if len(self.shape) == 1:
            return tuple(flat)
        rows, cols = self.shape
        return tuple(tuple(flat[r * cols:(r + 1) * cols]) for r in range(rows))


def flatten(x):
    """The scalars of a nested tuple, list or numpy array, row by row (a scalar: itself)."""
    if hasattr(x, "tolist"):   # numpy arrays and scalars, as Python values
        x = x.tolist()
    if isinstance(x, (tuple, list)):
        for e in x:
            yield from flatten(e)
    else:
        yield x


def param(name, start, unit="", description="", type="Real", shape=None):
    return Var(name, "parameter", start, unit, description, type, _shape(start, shape))


def inp(name, start, unit="", description="", type="Real", shape=None):
    return Var(name, "input", start, unit, description, type, _shape(start, shape))


def out(name, start, unit="", description="", type="Real", shape=None):
    return Var(name, "output", start, unit, description, type, _shape(start, shape))


def _shape(start, shape):
    if shape is not None:
        return tuple(shape)
    if isinstance(start, (tuple, list)):
        if start and isinstance(start[0], (tuple, list)):
            return (len(start), len(start[0]))
        return (len(start),)
    return ()


@dataclass
class Interface:
    """The connectors and parameters of one component, in value-reference order."""
    model_name: str
    description: str
    variables: list[Var]
    scalars: list[tuple[str, Var, int]] = field(init=False)  # (fmi name, var, offset in var)

    def __post_init__(self):
        names = [v.name for v in self.variables]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ValueError(f"{self.model_name}: duplicate variables {sorted(dup)}")
        self.scalars = [(n, v, k) for v in self.variables for k, n in enumerate(v.scalar_names())]
        self.by_name = {v.name: v for v in self.variables}
        # value references of each variable's scalars, contiguous
        self.vr_of: dict[str, range] = {}
        vr = 0
        for v in self.variables:
            self.vr_of[v.name] = range(vr, vr + v.size)
            vr += v.size

    def group_outputs(self, flat: list) -> dict:
        """Every output scalar in table order -> the outputs as a model core returns them."""
        outs, k = {}, 0
        for v in self.of("output"):
            outs[v.name] = v.group(flat[k:k + v.size])
            k += v.size
        return outs

    def flatten_outputs(self, outputs: dict) -> list:
        """The inverse of group_outputs."""
        flat = []
        for v in self.of("output"):
            x = outputs[v.name]
            if not v.shape:
                flat.append(x)
            elif len(v.shape) == 1:
                flat += x
            else:
                for row in x:
                    flat += row
        return flat

    def socket(self, model_name: str, description: str, parameters: list[Var] = ()) -> "Interface":
        """Another component for the same socket: these inputs and outputs, its own parameters
        (a replacement written in Python, fmus.python.slave.Prototype)."""
        return Interface(model_name, description, [*parameters, *self.of("input"), *self.of("output")])

    def of(self, causality: str) -> list[Var]:
        return [v for v in self.variables if v.causality == causality]

    def start_values(self) -> list:
        cast = {"Real": float, "Integer": int, "Boolean": bool, "String": str}
        return [cast[v.type](x) for v in self.variables for x in v.flat_start()]

    def units(self) -> list[str]:
        return sorted({v.unit for v in self.variables if v.unit})

    def compile(self, causality: str):
        """(names, slices) for grouping a flat value list by variable, precomputed once."""
        vs = self.of(causality)
        return [(v.name, v, slice(self.vr_of[v.name].start, self.vr_of[v.name].stop)) for v in vs]
