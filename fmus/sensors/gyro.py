"""Three-axis rate gyro, seed 001 eqs. 6 and 24 extended with the usual MEMS errors.

    w~_k = Q( sat( M w_BI_B(t_k) + b_k + sigma_w n_k ) ),   n_k ~ N(0, I3)
    sigma_w^2 = sigma_v^2 + N^2 / T            (white noise per sample + angle random walk)
    b_k = b_0 + sum_{j<k} K sqrt(T) m_j,  m_j ~ N(0, I3)     (rate random walk of the bias)

b_0 = `gyro_bias_deg_h` (seed: 50 deg/h per axis), sigma_v = `gyro_noise_deg_h` (seed:
5 deg/h), N = `gyro_arw` (rad/sqrt(s)), K = `gyro_rrw` (rad/s/sqrt(s)), T = `gyro_period`.
The ARW density N is the white rate noise of a gyro that averages the rate over T, hence
N / sqrt(T) per sample. M = diag(1 + s) C_SB(delta) (sensor_errors.py), sat clips each axis
to +-`gyro_range`, Q rounds to `gyro_quantum`.
"""
from __future__ import annotations

import math

from ..common import rotation as rot
from . import checks
from .noise import GaussianStream, RandomWalk
from .sensor import BIAS_JUMP, NOISE_INCREASE, Sensor
from .sensor_errors import clip, measurement_matrix, quantise

DEG_H = math.pi / 180.0 / 3600.0  # rad/s per deg/h


class Gyro(Sensor):
    prefix = "gyro"
    zero = (0.0, 0.0, 0.0)

    def __init__(self, p: dict, t0: float, gens: dict):
        super().__init__(p, t0)
        sigma_v = checks.non_negative(p, "gyro_noise_deg_h") * DEG_H
        arw = checks.non_negative(p, "gyro_arw")
        rrw = checks.non_negative(p, "gyro_rrw")
        self.sigma = math.sqrt(sigma_v * sigma_v + arw * arw / self.period)
        self.bias0 = rot.scale(DEG_H, checks.vector(p, "gyro_bias_deg_h"))
        self.range = checks.positive(p, "gyro_range")
        self.quantum = checks.non_negative(p, "gyro_quantum")
        self.fault_bias = checks.vector(p, "gyro_fault_bias")
        self.matrix = measurement_matrix(p, "gyro")
        self.white = GaussianStream(gens["gyro_white"], 3)
        # rrw = 0: the walk would add exact zeros, so leave it out (same values, faster)
        self.walk = RandomWalk(gens["gyro_rrw"], self.bias0, rrw * math.sqrt(self.period)) if rrw > 0.0 else None

    def measure(self, k: int, u: dict, code: int):
        w = u["w_BI_B"]
        if self.matrix is not None:
            w = rot.mv(self.matrix, w)
        b = self.walk.row(k) if self.walk is not None else self.bias0
        if code == BIAS_JUMP:
            fb = self.fault_bias
            b = (b[0] + fb[0], b[1] + fb[1], b[2] + fb[2])
        s = self.sigma * self.noise_factor if code == NOISE_INCREASE else self.sigma
        n = self.white.row(k)
        r, q = self.range, self.quantum
        return (quantise(clip(w[0] + b[0] + s * n[0], r), q),
                quantise(clip(w[1] + b[1] + s * n[1], r), q),
                quantise(clip(w[2] + b[2] + s * n[2], r), q))
