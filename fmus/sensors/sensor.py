"""What every sensor shares: the sample clock, the sample-and-hold output and the faults.

Sample instants are t_k = t0 + k T (k = 0, 1, ...). A step from t to t + h takes every
instant in [t, t + h), found with an integer counter and a tolerance of 1e-6 T for the
rounding of t + h, never by comparing float times. Inputs are held over a step, so all
instants of one step see the same truth and the same fault code: only the last of them
decides the held output. The noise of the others is never converted to floats, but the
noise of sample k stays row k of the sensor's stream (noise.py), so nothing depends on h.
"""
from __future__ import annotations

import math

from ..common.interface import FmuError, InputError
from . import checks

NOMINAL, STUCK, ZERO, BIAS_JUMP, NOISE_INCREASE = 0, 1, 2, 3, 4
FAULT_CODES = frozenset((NOMINAL, STUCK, ZERO, BIAS_JUMP, NOISE_INCREASE))
FAULT_RANGE = "0 (nominal), 1 (stuck), 2 (zero output), 3 (bias jump) or 4 (noise increase)"
_TOL = 1e-6  # in sample periods
# Samples one doStep may span (skipping them costs ~20 ns each): beyond, the host asked for an
# absurd step or period (h = 1e300, period = 1e-300) and gets an error instead of a hang.
MAX_SAMPLES_PER_STEP = 10_000_000


def check_fault(name: str, code) -> int:
    if code not in FAULT_CODES:
        raise InputError(name, code, FAULT_RANGE)
    return code


class Sensor:
    """A sampled sensor. Subclasses set `prefix` (parameter and fault-input names), `zero`
    (the output of the zero fault) and `measure(k, inputs, code)` for codes 0, 3 and 4."""

    prefix: str
    zero: tuple

    def __init__(self, p: dict, t0: float):
        self.period = checks.positive(p, f"{self.prefix}_period")
        self.noise_factor = checks.non_negative(p, f"{self.prefix}_fault_noise_factor")
        self.fault_input = f"{self.prefix}_fault"
        self.t0 = t0
        self.next = 0  # index of the next sample instant not yet taken
        self.out = self.zero

    def last_sample(self, t_end: float) -> int:
        """Take the instants before t_end: the index of the last one, or -1 if none is new."""
        x = (t_end - self.t0) / self.period - _TOL
        if x - self.next > MAX_SAMPLES_PER_STEP:
            raise FmuError(f"communication step size must be at most {MAX_SAMPLES_PER_STEP} x "
                           f"{self.prefix}_period = {self.period!r} s: the step ending at t = {t_end!r} s "
                           f"spans {x - self.next:.3g} samples")
        k_end = math.ceil(x)
        if k_end <= self.next:
            return -1
        self.next = k_end
        return k_end - 1

    def update(self, k: int, u: dict, code: int):
        """Sample k: the output held until the next sample."""
        if code == STUCK:
            return
        self.out = self.zero if code == ZERO else self.measure(k, u, code)

    def measure(self, k: int, u: dict, code: int):
        raise NotImplementedError
