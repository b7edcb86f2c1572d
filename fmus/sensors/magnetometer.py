"""Three-axis magnetometer, seed 001 eq. 23 extended with scale factor, misalignment,
quantisation and the magnetorquers' interference.

    m_k = Q( M B_B(t_k) + K m_cmd_B(t_k) + b_m + sigma_m n_k ),   n_k ~ N(0, I3)

b_m = `mag_bias_nT` (seed: (400, -300, 200) nT), sigma_m = `mag_noise_nT` (seed: 100 nT),
K = `mag_mtq_coupling` (T per A.m2, rows in sensor axes; default zero), M = diag(1 + s)
C_SB(delta) (sensor_errors.py), Q rounds to `mag_quantum`.
"""
from __future__ import annotations

from ..common import rotation as rot
from . import checks
from .noise import GaussianStream
from .sensor import BIAS_JUMP, NOISE_INCREASE, Sensor
from .sensor_errors import measurement_matrix, quantise

NT = 1e-9  # T per nT


class Magnetometer(Sensor):
    prefix = "mag"
    zero = (0.0, 0.0, 0.0)

    def __init__(self, p: dict, t0: float, gens: dict):
        super().__init__(p, t0)
        self.sigma = checks.non_negative(p, "mag_noise_nT") * NT
        self.bias = rot.scale(NT, checks.vector(p, "mag_bias_nT"))
        self.quantum = checks.non_negative(p, "mag_quantum")
        self.fault_bias = checks.vector(p, "mag_fault_bias")
        self.matrix = measurement_matrix(p, "mag")
        k = tuple(tuple(float(x) for x in row) for row in p["mag_mtq_coupling"])
        self.coupling = None if all(x == 0.0 for row in k for x in row) else k
        self.white = GaussianStream(gens["mag"], 3)

    def measure(self, k: int, u: dict, code: int):
        m = u["B_B"]
        if self.matrix is not None:
            m = rot.mv(self.matrix, m)
        if self.coupling is not None:
            m = rot.add(m, rot.mv(self.coupling, u["m_cmd_B"]))
        b = self.bias
        if code == BIAS_JUMP:
            b = rot.add(b, self.fault_bias)
        s = self.sigma * self.noise_factor if code == NOISE_INCREASE else self.sigma
        n = self.white.row(k)
        q = self.quantum
        return (quantise(m[0] + b[0] + s * n[0], q),
                quantise(m[1] + b[1] + s * n[1], q),
                quantise(m[2] + b[2] + s * n[2], q))
