"""Timed events: scenario events resolved to FMU scalars and placed on the communication grid.

An event at time t_e acts at the first communication point t_n >= t_e (within 1e-9 of a step):
its inputs are set before any component steps at t_n, so a plant failure acts over the plant
step from t_n and a telecommand is seen by the flight software's step at t_n. An event with a
`duration` is followed by a restore at t_e + duration that sets the same inputs back to the
values they had before the event. Only scenario-driven inputs (inputs no connection feeds) can
be set: a connected input is overwritten by its source every step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from orchestration.engine.values import resolve
from orchestration.errors import ScenarioError


@dataclass(frozen=True)
class Action:
    step: int                 # index n of the communication point t_n = t0 + n h
    time: float               # the requested time
    label: str
    sets: tuple[tuple[str, str, object], ...]   # (component, scalar name, value)


def grid_index(t: float, start_time: float, step: float) -> int:
    return max(0, math.ceil((t - start_time) / step - 1e-9))


def schedule(events, system, start_time: float, step: float, initial: dict) -> list[Action]:
    """Actions in the order they apply. `initial` maps (component, scalar) -> the input's value
    at the start (scenario `[inputs]` over the modelDescription start)."""
    connected = system.connected_inputs()
    timeline = []
    for k, ev in enumerate(events):
        sets = []
        for name, value in ev.values.items():
            for comp, scalar, v in resolve(system, name, value, causalities=("input",)):
                if (comp, scalar) in connected:
                    raise ScenarioError(f"event at t = {ev.time:g} s sets {comp}.{scalar}, which a "
                                        "connection feeds; only scenario-driven inputs can be set")
                sets.append((comp, scalar, v))
        label = ev.label or ", ".join(f"{c}.{s} = {v}" for c, s, v in sets)
        timeline.append((ev.time, k, 0, label, sets, ev.duration))
    timeline.sort(key=lambda e: (e[0], e[1], e[2]))
    current = dict(initial)
    actions = []
    pending = list(timeline)
    while pending:
        t, k, kind, label, sets, duration = pending.pop(0)
        before = [(c, s, current.get((c, s))) for c, s, _ in sets]
        for c, s, v in sets:
            current[(c, s)] = v
        actions.append(Action(grid_index(t, start_time, step), t, label, tuple(sets)))
        if duration is not None:
            if duration <= 0.0:
                raise ScenarioError(f"event at t = {t:g} s: duration must be positive")
            pending.append((t + duration, k, 1, f"end of: {label}", before, None))
            pending.sort(key=lambda e: (e[0], e[1], e[2]))
    actions.sort(key=lambda a: a.step)  # stable: same-step actions keep their time order
    return actions
