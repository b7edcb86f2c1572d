"""Reaction-wheel torque laws, applied once per RK4 sub-step (held constant over it).

Momentum is the rotor's absolute spin momentum h = Jw (Omega + a . w) (dynamics.py); the
limits act on it:
  * motor torque: a failed wheel gives 0; otherwise the command clipped to +-tau_max, and no
    torque that would carry |h| beyond h_max in the saturating direction: the torque is cut to
    (h_max - h) / dt so that h lands on the limit at the end of the sub-step;
  * Coulomb friction -tau_c sign(Omega), with the sign of Omega taken at the start of the
    sub-step; a wheel at rest relative to the body (|Omega| <= OMEGA_REST) sticks while
    |tau_motor| <= tau_c. When Omega changes sign during a sub-step and the motor cannot break
    it loose, the rotor is stopped (Omega = 0) at the end of the sub-step by an impulsive
    exchange of momentum with the body (`stick`), which keeps the total momentum H exact.
  * viscous friction -c Omega is evaluated inside the RK4 derivative (dynamics.rk4).
"""
from __future__ import annotations

OMEGA_REST = 1e-9  # rad/s: a relative wheel speed this small counts as "at rest"


def motor_torque(cmd: float, failed: bool, tau_max: float, h: float, h_max: float, dt: float) -> float:
    if failed:
        return 0.0
    tau = tau_max if cmd > tau_max else -tau_max if cmd < -tau_max else cmd
    if tau > 0.0:
        room = (h_max - h) / dt
        return tau if tau <= room else max(room, 0.0)
    if tau < 0.0:
        room = (-h_max - h) / dt
        return tau if tau >= room else min(room, 0.0)
    return tau


def coulomb_torque(omega: float, tau_motor: float, tau_c: float) -> float:
    """Coulomb friction on the rotor for one sub-step (sign frozen at its start)."""
    if omega > OMEGA_REST:
        return -tau_c
    if omega < -OMEGA_REST:
        return tau_c
    if -tau_c <= tau_motor <= tau_c:  # static friction holds the rotor
        return -tau_motor
    return -tau_c if tau_motor > 0.0 else tau_c


def sticks(omega_start: float, omega_end: float, tau_motor: float, tau_c: float) -> bool:
    """True when the rotor stops during the sub-step and the motor cannot break it loose."""
    if abs(tau_motor) > tau_c:
        return False
    return abs(omega_start) <= OMEGA_REST or (omega_start > 0.0) != (omega_end > 0.0)


def stick(y, i: int, n_base: int, omega: float, s: float):
    """Bring rotor i to rest relative to the body by an internal impulse, which leaves the
    total momentum H_B (state y[4:7]) unchanged.

    An impulse dh on the rotor changes w = J_p^-1 (H_B - sum a h) by -J_p^-1 a dh; Omega' =
    Omega + dh (1/Jw + a^T J_p^-1 a) = 0 gives dh = -s Omega with s = 1 / (1/Jw + a^T J_p^-1 a)."""
    y[n_base + i] -= s * omega
