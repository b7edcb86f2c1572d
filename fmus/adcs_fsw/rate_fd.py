"""Safe-mode body rate without gyros: finite difference of the attitude matrix (seed 001 sec. 6,
eqs. 27-29).

For C = C_bo (body relative to the orbit frame, from TRIAD, eq. 26) the kinematics are
[w x] = -C_dot C^T (eq. 27), w the rate of b relative to o in body axes. Over an interval dt
with w constant, C_k = exp(-[w x] dt) C_(k-1), so the rotation vector of
dC = C_k C_(k-1)^T is exactly w dt. That is what is used here; the seed's difference quotient
(eq. 28), -(C_k - C_(k-1)) C_k^T / dt, agrees with it to first order (its skew part is
sin(th)/th w, 2e-5 low at th = 0.6 deg) but is not exact.

Interval (eq. 29): a new estimate is formed only when dt_k > dtheta / |w_(k-1)|, i.e. when the
attitude has turned by about dtheta since the reference sample, trading noise (short dt) against
the change of w within dt (long dt); between estimates the last one is held. The first estimate
uses the shortest interval (the next sample after the reference), and `max_interval` bounds the
wait when the rate is near zero.
"""
from __future__ import annotations

import math

from ..common import rotation as rot


class FiniteDifferenceRate:
    def __init__(self, dtheta_rad: float = math.radians(0.6), max_interval: float = 60.0):
        if not dtheta_rad > 0.0:
            raise ValueError(f"dtheta_rad must be > 0, got {dtheta_rad!r}")
        if not max_interval > 0.0:
            raise ValueError(f"max_interval must be > 0, got {max_interval!r}")
        self.dtheta = float(dtheta_rad)
        self.max_interval = float(max_interval)
        self.reset()

    def reset(self) -> None:
        """Forget the reference sample and the estimate (e.g. after the attitude was lost)."""
        self._t_ref = None
        self._c_ref = None
        self._w = (0.0, 0.0, 0.0)
        self.valid = False
        self.interval = 0.0  # dt of the current estimate
        self.t_estimate = None  # time of the sample that produced it

    @property
    def w(self):
        return self._w

    def required_interval(self) -> float:
        """dtheta / |w_(k-1)| (eq. 29), capped at max_interval; 0 before the first estimate."""
        if not self.valid:
            return 0.0
        wn = rot.norm(self._w)
        return self.max_interval if wn * self.max_interval <= self.dtheta else self.dtheta / wn

    def update(self, t: float, c):
        """Take the attitude C_bo at time t; return the rate estimate (rad/s, body axes)."""
        if self._t_ref is None:
            self._t_ref, self._c_ref = t, c
            return self._w
        dt = t - self._t_ref
        if dt <= 0.0:
            if dt < 0.0:
                raise ValueError(f"time went backwards: {t!r} < {self._t_ref!r}")
            return self._w
        need = self.required_interval()
        if dt > need or dt >= self.max_interval:
            dq = rot.quat_from_dcm(rot.mm(c, rot.transpose(self._c_ref)))  # scalar >= 0
            v = math.sqrt(dq[0] * dq[0] + dq[1] * dq[1] + dq[2] * dq[2])
            # rotation vector = angle * axis, angle = 2 atan2(|v|, eta) in [0, pi]
            f = 2.0 * math.atan2(v, dq[3]) / v / dt if v > 0.0 else 2.0 / dt
            self._w = (f * dq[0], f * dq[1], f * dq[2])
            self.valid = True
            self.interval = dt
            self.t_estimate = t
            self._t_ref, self._c_ref = t, c
        return self._w
