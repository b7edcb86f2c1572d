"""Names and values as people write them, resolved against a system's FMU variables.

`plant.J_B[1,1] = 0.06` names one scalar; `plant.att0_euler_deg = [10, 20, 30]` a whole
vector (or matrix, as a list of rows), expanded to the FMI structured names. Values are
checked against the variable's type: a Real takes a number, an Integer an integer, a Boolean
true/false, a String text. From the command line, text is parsed by the variable's type.
"""
from __future__ import annotations

import math
import re

from fmus.common.interface import flatten
from orchestration.errors import ScenarioError

_INDEX = re.compile(r"^(?P<base>[^\[]+)\[(?P<idx>[0-9, ]+)\]$")


def variable_unit(sv) -> str:
    """A modelDescription variable's unit, its own or its declared type's ("" if none)."""
    return sv.unit or (sv.declaredType.unit if sv.declaredType is not None else None) or ""


def split_name(qualified: str, components) -> tuple[str, str]:
    comp, sep, var = qualified.partition(".")
    if not sep or not var:
        raise ScenarioError(f"{qualified!r}: expected component.variable "
                          f"(component one of {', '.join(components)})")
    if comp not in components:
        raise ScenarioError(f"unknown component {comp!r} in {qualified!r} "
                          f"(components: {', '.join(components)})")
    return comp, var


def scalar_names(info, var: str) -> list[str]:
    """The FMI scalar names `var` denotes in a component: itself, or the elements of a vector
    or matrix in index order."""
    if var in info.variables:
        return [var]
    elems = []
    for name in info.variables:
        m = _INDEX.match(name)
        if m and m.group("base") == var:
            elems.append((tuple(int(i) for i in m.group("idx").split(",")), name))
    if not elems:
        raise ScenarioError(f"unknown variable {info.name}.{var}: {info.source} has no variable "
                          f"{var!r}")
    return [n for _, n in sorted(elems)]


def _a(word: str) -> str:
    return ("an " if word[0] in "aeiou" else "a ") + word



def coerce(qualified: str, sv, value):
    """`value` as the Python value an FMI setter of the variable's type takes."""
    t = sv.type
    if isinstance(value, str) and t != "String":
        value = parse_text(qualified, sv, value)
    if t == "Real":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ScenarioError(f"{qualified} is Real: {value!r} is not a finite number")
        return float(value)
    if t in ("Integer", "Enumeration"):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                or value != int(value):
            raise ScenarioError(f"{qualified} is Integer: {value!r} is not an integer")
        return int(value)
    if t == "Boolean":
        if not isinstance(value, bool):
            raise ScenarioError(f"{qualified} is Boolean: {value!r} is not true or false")
        return value
    return str(value)


def parse_text(qualified: str, sv, text: str):
    text = text.strip()
    try:
        if sv.type == "Real":
            return float(text)
        if sv.type in ("Integer", "Enumeration"):
            return int(text)
        if sv.type == "Boolean":
            low = text.lower()
            if low in ("true", "1"):
                return True
            if low in ("false", "0"):
                return False
            raise ValueError(text)
    except ValueError:
        raise ScenarioError(f"{qualified} is {sv.type}: cannot read {text!r}") from None
    return text


def resolve(system, qualified: str, value, causalities=("parameter", "input")) -> list[tuple[str, str, object]]:
    """[(component, scalar name, coerced value)] for `component.variable = value`."""
    comp, var = split_name(qualified, system.components)
    info = system.components[comp]
    names = scalar_names(info, var)
    if len(names) == 1 and names[0] == var:
        values = [value]
    else:
        if isinstance(value, str):
            value = [v for v in value.split(",")]
        values = list(flatten(value)) if isinstance(value, (list, tuple)) else [value]
        if len(values) != len(names):
            raise ScenarioError(f"{qualified} has {len(names)} elements; got {len(values)} value(s)")
    out = []
    for name, v in zip(names, values):
        sv = info.variables[name]
        if sv.causality not in causalities:
            raise ScenarioError(f"{comp}.{name} is {_a(sv.causality)}; expected "
                              f"{' or '.join(causalities)}")
        out.append((comp, name, coerce(f"{comp}.{name}", sv, v)))
    return out


def signal_names(system, qualified: str) -> list[tuple[str, str]]:
    """[(component, scalar name)] of a recorded signal (an output, scalar or vector)."""
    comp, var = split_name(qualified, system.components)
    info = system.components[comp]
    names = scalar_names(info, var)
    for n in names:
        if info.variables[n].causality != "output":
            raise ScenarioError(f"{comp}.{n} is {_a(info.variables[n].causality)}: record the "
                              "output that feeds it instead")
    return [(comp, n) for n in names]
