"""Operating-mode state machine (seed 001 §1 and §6), counted in FSW cycles.

Modes: 0 STANDBY (no control), 1 ACQUISITION = SAFE (magnetic only), 2 NOMINAL (MEKF, wheel
PID, momentum dumping), 3 TWO_AXIS (wheels on body x and y only).

Transitions (automatic logic, `request` = -1):
  STANDBY     -> ACQUISITION  after separation_delay in STANDBY
  ACQUISITION -> NOMINAL      rates low for acq_persistence AND filter converged
                              (-> TWO_AXIS instead if only the x and y wheels remain)
  NOMINAL/TWO_AXIS -> ACQUISITION  one fault (pointing error, wheel saturation, filter
                              divergence, invalid sensors) held for safe_persistence, or no
                              usable wheel configuration left; in TWO_AXIS the pointing fault
                              has its own persistence (two_axis_persistence, and the model a
                              larger threshold): the underactuated z axis recovers slowly, and
                              SAFE (magnetic only) could not do better than TWO_AXIS
  NOMINAL <-> TWO_AXIS        the wheel-failure telecommand leaves x and y only / is cleared
A request >= 0 forces that mode. Persistence: a condition first seen at cycle k0 fires at
cycle k0 + n, n = ceil(persistence / period), i.e. once it has held for `persistence`
seconds; it restarts from zero whenever the condition is false on a cycle. Every transition
restarts every counter, so a spacecraft sent back to SAFE waits the full persistence again.
"""
from __future__ import annotations

import math

STANDBY, ACQUISITION, NOMINAL, TWO_AXIS = 0, 1, 2, 3
MODE_NAMES = ("STANDBY", "ACQUISITION", "NOMINAL", "TWO_AXIS")

# Wheel configurations the model reports each cycle
WHEELS_3AXIS, WHEELS_XY, WHEELS_NONE = 0, 1, 2
# Faults of NOMINAL and TWO_AXIS, in the order of ModeLogic.update's arguments
FAULTS = ("pointing", "wheel_saturation", "filter", "sensors")


def cycles(persistence: float, period: float) -> int:
    """Number of cycles spanning `persistence` seconds (exact for multiples of period)."""
    return max(0, math.ceil(persistence / period - 1e-9))


class Persistence:
    """Fires once a condition has held on consecutive cycles for n cycles after the first."""

    __slots__ = ("n", "count")

    def __init__(self, n: int):
        self.n = n
        self.count = 0

    def reset(self):
        self.count = 0

    def update(self, condition: bool) -> bool:
        self.count = self.count + 1 if condition else 0
        return self.count > self.n


class ModeLogic:
    def __init__(self, period: float, mode_initial: int, separation_delay: float,
                 acq_persistence: float, safe_persistence: float,
                 two_axis_persistence: float | None = None):
        self.mode = mode_initial
        self.n_sep = cycles(separation_delay, period)
        self.rates_low = Persistence(cycles(acq_persistence, period))
        n_safe = cycles(safe_persistence, period)
        self.faults = tuple(Persistence(n_safe) for _ in FAULTS)   # in FAULTS order
        self.two_axis_pointing = Persistence(cycles(safe_persistence if two_axis_persistence is None
                                                    else two_axis_persistence, period))
        self.faults_two_axis = (self.two_axis_pointing,) + self.faults[1:]
        self.cycles_in_mode = 0
        self.last_reason = "initial"
        self.last_faults: tuple[str, ...] = ()   # faults behind the latest transition

    def _enter(self, mode: int, reason: str, faults: tuple[str, ...] = ()):
        if mode != self.mode:
            self.mode = mode
            self.last_reason = reason
            self.last_faults = faults
        self.cycles_in_mode = 0
        self.rates_low.reset()
        for p in self.faults:
            p.reset()
        self.two_axis_pointing.reset()

    def update(self, request: int, rates_low: bool, filter_converged: bool, wheels: int,
               pointing_fault: bool, wheel_saturation: bool, filter_fault: bool,
               sensor_fault: bool) -> int:
        """One cycle of the logic; returns the mode for this cycle."""
        self._decide(request, rates_low, filter_converged, wheels, pointing_fault,
                     wheel_saturation, filter_fault, sensor_fault)
        self.cycles_in_mode += 1
        return self.mode

    def _decide(self, request, rates_low, filter_converged, wheels, pointing_fault,
                wheel_saturation, filter_fault, sensor_fault):
        if request >= 0:
            if request != self.mode:
                self._enter(request, "telecommand")
            return
        mode = self.mode
        if mode == STANDBY:
            if self.cycles_in_mode >= self.n_sep:
                self._enter(ACQUISITION, "separation delay elapsed")
        elif mode == ACQUISITION:
            held = self.rates_low.update(rates_low)
            if held and filter_converged and wheels != WHEELS_NONE:
                self._enter(NOMINAL if wheels == WHEELS_3AXIS else TWO_AXIS,
                            "rates low and filter converged")
        elif wheels == WHEELS_NONE:  # NOMINAL or TWO_AXIS from here on
            self._enter(ACQUISITION, "no usable wheel configuration")
        elif (NOMINAL if wheels == WHEELS_3AXIS else TWO_AXIS) != mode:
            self._enter(NOMINAL if wheels == WHEELS_3AXIS else TWO_AXIS, "wheel configuration changed")
        else:
            pointing, saturation, filter_, sensors = self.faults_two_axis if mode == TWO_AXIS else self.faults
            # update every counter on every cycle (no short-circuit)
            fired = (pointing.update(pointing_fault), saturation.update(wheel_saturation),
                     filter_.update(filter_fault), sensors.update(sensor_fault))
            if True in fired:
                names = tuple(name for name, f in zip(FAULTS, fired) if f)
                self._enter(ACQUISITION, "persistent fault: " + ", ".join(names), names)
