"""Star tracker (fitted when `st_on`): the true attitude turned by a small random rotation.

    theta_k = sigma_c (n1 e1 + n2 e2) + sigma_a n3 e3,   n ~ N(0, I3)
    q~_k = dq(theta_k) (x) q_BI(t_k),   dq(theta) = (sin(|theta|/2) theta/|theta|, cos(|theta|/2))

e3 = `st_boresight_B`, (e1, e2, e3) a right-handed orthonormal body triad, sigma_c =
`st_noise_cross_arcsec` (20"), sigma_a = `st_noise_about_arcsec` (200"). So C(q~) =
C(dq) C(q_BI): the measured body frame is the true one turned by the rotation vector theta
(body axes), and qmul(q~, qconj(q_BI)) = dq. `st_valid` is true whenever the tracker is
fitted (faults do not touch it). The bias-jump fault adds the rotation vector
(b, b, b) body axes, b = `st_fault_bias`; the zero fault outputs the identity quaternion
(zero rotation), so the output stays a unit quaternion.
"""
from __future__ import annotations

import math

from ..common import rotation as rot
from . import checks
from .noise import GaussianStream
from .sensor import BIAS_JUMP, NOISE_INCREASE, Sensor

ARCSEC = math.pi / 180.0 / 3600.0


def boresight_triad(e3):
    """(e1, e2, e3) right-handed and orthonormal, e1 across e3 from the body axis least
    aligned with it."""
    axis = min(range(3), key=lambda i: abs(e3[i]))
    a = tuple(1.0 if i == axis else 0.0 for i in range(3))
    e1 = rot.unit(rot.cross(e3, a))
    return e1, rot.cross(e3, e1), e3


class StarTracker(Sensor):
    prefix = "st"
    zero = rot.IDENTITY_Q

    def __init__(self, p: dict, t0: float, gens: dict):
        super().__init__(p, t0)
        self.on = bool(p["st_on"])
        self.valid = self.on
        bs = checks.unit_vector("st_boresight_B", p["st_boresight_B"])
        self.triad = boresight_triad(rot.unit(bs))
        self.sigma_cross = checks.non_negative(p, "st_noise_cross_arcsec") * ARCSEC
        self.sigma_about = checks.non_negative(p, "st_noise_about_arcsec") * ARCSEC
        self.fault_bias = float(p["st_fault_bias"])
        self.white = GaussianStream(gens["st"], 3)

    def measure(self, k: int, u: dict, code: int):
        f = self.noise_factor if code == NOISE_INCREASE else 1.0
        n = self.white.row(k)
        a, b = self.sigma_cross * f * n[0], self.sigma_cross * f * n[1]
        c = self.sigma_about * f * n[2]
        e1, e2, e3 = self.triad
        th = (a * e1[0] + b * e2[0] + c * e3[0], a * e1[1] + b * e2[1] + c * e3[1],
              a * e1[2] + b * e2[2] + c * e3[2])
        if code == BIAS_JUMP:
            fb = self.fault_bias
            th = (th[0] + fb, th[1] + fb, th[2] + fb)
        angle = rot.norm(th)
        dq = rot.quat_from_axis_angle(th, angle) if angle > 0.0 else rot.IDENTITY_Q
        return rot.qmul(dq, u["q_BI"])
