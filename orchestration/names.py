"""The components' names: one each, the same in the SSP element, the result columns
(`adcs_fsw.mode`), the command line, the scenario files and the Python package fmus/<name>/.

    plant      fmus/plant/      build/fmus/Plant.fmu
    sensors    fmus/sensors/    build/fmus/Sensors.fmu
    adcs_fsw   fmus/adcs_fsw/   build/fmus/AdcsFsw.fmu

The flight software was called `fsw` in the SSP, the scenarios and most of the command line
until this release. That spelling is still accepted wherever a user types a component name
(`--set`, `--replace`, `--record-socket`, `test-fmu`, `check-contract`, a scenario file,
run_scenario's arguments, the testbench's assertions) for one release, each time with a
one-line warning on stderr; this module is the one place that knows it.
"""
from __future__ import annotations

import sys

COMPONENTS = ("plant", "sensors", "adcs_fsw")
DEPRECATED = {"fsw": "adcs_fsw"}   # old spelling -> the component's name


class Spelling:
    """Maps the names typed in one place (`where`: a file, a command-line option) to the
    components' names, warning once per old spelling found there."""

    def __init__(self, where: str):
        self.where = where
        self.warned: set[str] = set()

    def component(self, name):
        """`name`, or the component's name if `name` is an old spelling (with a warning)."""
        new = DEPRECATED.get(name) if isinstance(name, str) else None
        if new is None:
            return name
        if name not in self.warned:
            self.warned.add(name)
            warn(f"{self.where}: component name {name!r} is deprecated, use {new!r}")
        return new

    def qualified(self, name):
        """`component.variable` with the component's name: `fsw.mode` -> `adcs_fsw.mode`."""
        if not isinstance(name, str):
            return name
        comp, dot, rest = name.partition(".")
        return self.component(comp) + dot + rest if dot else name

    def keys(self, table: dict, qualified: bool = True) -> dict:
        """`table` with each key mapped (`component.variable` keys, or component keys)."""
        rename = self.qualified if qualified else self.component
        return {rename(k): v for k, v in table.items()}


def component(name, where: str):
    """The component's name for `name` typed at `where` (an old spelling warns)."""
    return Spelling(where).component(name)


def qualified(name, where: str):
    """`component.variable` typed at `where`, with the component's name."""
    return Spelling(where).qualified(name)


def warn(message: str) -> None:
    print(f"adcs-cosim: warning: {message}", file=sys.stderr)
