"""A model's C core (fmus.core.Core) as the model tests run it, directly, without FMI and
without the SSP: one instance with its own clock (ModelCore, which the plant's, the sensors'
and the flight software's helpers extend), started with its interface's start values, which
are CONASAT's by design (tests/orchestration/ssp/test_files.py checks them against the SSP's
parameter set), and the test's own values on top."""
from __future__ import annotations

from fmus.core import Core


def core_values(interface, kind: str, overrides=()) -> dict:
    """A model core's values of `kind` ("parameter", "input"): the interface's start values,
    then `overrides`."""
    values = {v.name: v.start for v in interface.of(kind)}
    values.update(overrides)
    return values


class ModelCore:
    """One instance of `model`'s core, initialised at `start_time` with each dict of `values` in
    turn (base names, vectors as tuples, or FMI scalar names); `step(h)` advances from the
    current time. `load` goes to Core.load (name, logging_on)."""

    def __init__(self, model: str, start_time: float = 0.0, values=(), **load):
        self.core = Core.load(model, **load)
        self.time = start_time
        self.core.setup(start_time)
        self.core.enter_init()
        for v in values:
            self.core.set(v)
        self.core.exit_init()

    def set(self, values: dict):
        self.core.set(values)

    def step(self, h: float):
        self.core.step(self.time, h)
        self.time += h

    @property
    def messages(self) -> list[str]:
        return [m for _, _, m in self.core.messages]
