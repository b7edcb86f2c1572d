"""GNSS receiver: position and velocity fixes with white noise, and an availability flag.

    r~_k = r_I(t_k) + sigma_r n_k,   v~_k = v_I(t_k) + sigma_v n'_k,   (n, n') ~ N(0, I6)

sigma_r = `gnss_pos_noise` (10 m), sigma_v = `gnss_vel_noise` (0.1 m/s) per inertial axis.
While `gnss_outage` is true at a fix instant there is no fix: `gnss_valid` is false and the
last fix is held. Faults do not touch the flag (a faulty receiver still claims a fix); the
bias-jump fault adds `gnss_fault_bias` to each position axis, not to the velocity.
"""
from __future__ import annotations

from . import checks
from .noise import GaussianStream
from .sensor import BIAS_JUMP, NOISE_INCREASE, Sensor

_ZERO3 = (0.0, 0.0, 0.0)


class Gnss(Sensor):
    prefix = "gnss"
    zero = (_ZERO3, _ZERO3)

    def __init__(self, p: dict, t0: float, gens: dict):
        super().__init__(p, t0)
        self.sigma_r = checks.non_negative(p, "gnss_pos_noise")
        self.sigma_v = checks.non_negative(p, "gnss_vel_noise")
        self.fault_bias = float(p["gnss_fault_bias"])
        self.white = GaussianStream(gens["gnss"], 6)
        self.valid = False

    def update(self, k: int, u: dict, code: int):
        self.valid = not u["gnss_outage"]
        if self.valid:
            super().update(k, u, code)

    def measure(self, k: int, u: dict, code: int):
        r, v = u["r_I"], u["v_I"]
        f = self.noise_factor if code == NOISE_INCREASE else 1.0
        sr, sv = self.sigma_r * f, self.sigma_v * f
        b = self.fault_bias if code == BIAS_JUMP else 0.0
        n = self.white.row(k)
        return ((r[0] + sr * n[0] + b, r[1] + sr * n[1] + b, r[2] + sr * n[2] + b),
                (v[0] + sv * n[3], v[1] + sv * n[4], v[2] + sv * n[5]))
