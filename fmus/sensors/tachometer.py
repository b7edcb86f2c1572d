"""Wheel tachometers: w~_j,k = Q( w_wheel_j(t_k) + sigma n_j,k ), n ~ N(0, I4), for all
MAX_WHEELS channels (an unused channel reads noise about zero). sigma = `tach_noise`,
Q rounds to `tach_quantum`; the bias-jump fault adds `tach_fault_bias` to every channel."""
from __future__ import annotations

from . import checks
from .interface import MAX_WHEELS
from .noise import GaussianStream
from .sensor import BIAS_JUMP, NOISE_INCREASE, Sensor
from .sensor_errors import quantise


class Tachometers(Sensor):
    prefix = "tach"
    zero = (0.0,) * MAX_WHEELS

    def __init__(self, p: dict, t0: float, gens: dict):
        super().__init__(p, t0)
        self.sigma = checks.non_negative(p, "tach_noise")
        self.quantum = checks.non_negative(p, "tach_quantum")
        self.fault_bias = float(p["tach_fault_bias"])
        self.white = GaussianStream(gens["tach"], MAX_WHEELS)

    def measure(self, k: int, u: dict, code: int):
        s = self.sigma * self.noise_factor if code == NOISE_INCREASE else self.sigma
        b = self.fault_bias if code == BIAS_JUMP else 0.0
        q = self.quantum
        n = self.white.row(k)
        return tuple(quantise(w + s * n[j] + b, q) for j, w in enumerate(u["w_wheel"]))
