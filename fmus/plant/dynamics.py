"""Equations of motion of the plant: attitude (body + reaction wheels) and orbit, with a
fixed-step RK4 sub-step. Plain floats only: this is the per-step hot path.

State y (a list): q_BI (4, scalar last), w_BI_B (3), r_I (3), v_I (3), h (n wheels).

Momentum bookkeeping (README, "Euler's equation with wheels"):
  J_B    total inertia of the spacecraft with the wheel rotors as if locked (the parameter);
  J_p    = J_B - sum_i Jw_i a_i a_i^T, seed 001's J "excluding the flywheel inertias around
         their axes";
  h_i    = Jw_i (Omega_i + a_i . w), the wheel's ABSOLUTE spin momentum (Omega_i relative);
  H_B    = J_p w + sum_i a_i h_i, the total angular momentum.
Equations (seed 001 eq. 7 with the conserving sign):
  J_p w_dot = g - w x (J_p w + sum a_i h_i) - sum a_i tau_i,     h_i_dot = tau_i,
where tau_i is the total axial torque on rotor i from the body (motor + friction) and g the
external torque. Then d/dt (C_IB H_B) = C_IB (H_B_dot + w x H_B) = C_IB g exactly.
Kinematics: q_dot = 1/2 Omega(w) q (seed 001 eq. 5). Orbit: r_dot = v, v_dot = gravity (two-body
+ optional J2, fmus.common.orbit).

External torque g (body axes), evaluated at every RK4 stage with the stage's attitude and
position (B_I and the air density are held over the communication step):
  magnetic      (m_mtq + m_residual) x B_B,  B_B = C(q) B_I
  gravity grad. 3 mu / |r|^5 (r_B x J_B r_B),  r_B = C(q) r_I
  aerodynamic   c_p x F_B,  F_B = -1/2 rho Cd A |v_rel| v_rel_B,  v_rel = v - w_E x r (optional)
"""
from __future__ import annotations

import math

from ..common.orbit import MU_EARTH, OMEGA_EARTH, gravity_accel
from ..common.rotation import inv3

N_BASE = 13  # q (4), w (3), r (3), v (3); the wheel momenta follow


class Config:
    """Constant mass properties and switches used by the derivative (picklable)."""

    def __init__(self, J, Jp, wheels, gg_on, aero_on, aero_corotating, cp_B, j2_on):
        self.J = tuple(x for row in J for x in row)                 # 9, row-major
        self.Jp = tuple(x for row in Jp for x in row)
        self.Jpi = tuple(x for row in inv3(Jp) for x in row)
        # per wheel: (ax, ay, az, Jw, viscous)
        self.wheels = tuple((a[0], a[1], a[2], jw, c) for a, jw, c in wheels)
        self.gg_on, self.aero_on, self.aero_corotating = gg_on, aero_on, aero_corotating
        self.cp_B = tuple(cp_B)
        self.j2_on = j2_on


class Held:
    """Inputs held over one RK4 sub-step."""
    __slots__ = ("B_I", "m_B", "rho_k", "tau_w")

    def __init__(self, B_I, m_B, rho_k, tau_w):
        self.B_I = B_I        # geomagnetic field, inertial (T), held over the communication step
        self.m_B = m_B        # total magnetic dipole: magnetorquers + residual (A.m2)
        self.rho_k = rho_k    # 1/2 rho Cd A (kg/m), held over the communication step
        self.tau_w = tau_w    # per wheel: motor torque + frozen Coulomb friction (N.m)


def dcm_rows(q1, q2, q3, q4):
    """C(q) of seed 001 eq. 3 as nine floats (row-major)."""
    return (q4 * q4 + q1 * q1 - q2 * q2 - q3 * q3, 2.0 * (q1 * q2 + q4 * q3), 2.0 * (q1 * q3 - q4 * q2),
            2.0 * (q1 * q2 - q4 * q3), q4 * q4 - q1 * q1 + q2 * q2 - q3 * q3, 2.0 * (q2 * q3 + q4 * q1),
            2.0 * (q1 * q3 + q4 * q2), 2.0 * (q2 * q3 - q4 * q1), q4 * q4 - q1 * q1 - q2 * q2 + q3 * q3)


def external_torque(c, r, v, p: Config, B_I, m_B, rho_k):
    """Magnetic torque of the dipole m_B plus the switched-on gravity-gradient and aerodynamic
    torques (body axes), for the attitude matrix c (9 floats, row-major) and the inertial
    position r and velocity v."""
    c0, c1, c2, c3, c4, c5, c6, c7, c8 = c
    gx = gy = gz = 0.0
    mx, my, mz = m_B
    if mx or my or mz:
        bx, by, bz = B_I
        Bx = c0 * bx + c1 * by + c2 * bz
        By = c3 * bx + c4 * by + c5 * bz
        Bz = c6 * bx + c7 * by + c8 * bz
        gx, gy, gz = my * Bz - mz * By, mz * Bx - mx * Bz, mx * By - my * Bx
    rx, ry, rz = r
    if p.gg_on:
        r2 = rx * rx + ry * ry + rz * rz
        k = 3.0 * MU_EARTH / (r2 * r2 * math.sqrt(r2))
        ux = c0 * rx + c1 * ry + c2 * rz
        uy = c3 * rx + c4 * ry + c5 * rz
        uz = c6 * rx + c7 * ry + c8 * rz
        J = p.J
        jx = J[0] * ux + J[1] * uy + J[2] * uz
        jy = J[3] * ux + J[4] * uy + J[5] * uz
        jz = J[6] * ux + J[7] * uy + J[8] * uz
        gx += k * (uy * jz - uz * jy)
        gy += k * (uz * jx - ux * jz)
        gz += k * (ux * jy - uy * jx)
    if p.aero_on and rho_k:
        vx, vy, vz = v
        if p.aero_corotating:
            vx, vy = vx + OMEGA_EARTH * ry, vy - OMEGA_EARTH * rx
        wx = c0 * vx + c1 * vy + c2 * vz
        wy = c3 * vx + c4 * vy + c5 * vz
        wz = c6 * vx + c7 * vy + c8 * vz
        k = -rho_k * math.sqrt(wx * wx + wy * wy + wz * wz)
        fx, fy, fz = k * wx, k * wy, k * wz
        px, py, pz = p.cp_B
        gx += py * fz - pz * fy
        gy += pz * fx - px * fz
        gz += px * fy - py * fx
    return gx, gy, gz


def derivative(y, p: Config, u: Held):
    q1, q2, q3, q4, w1, w2, w3, rx, ry, rz, vx, vy, vz = y[:N_BASE]
    r = (rx, ry, rz)
    gx, gy, gz = external_torque(dcm_rows(q1, q2, q3, q4), r, (vx, vy, vz), p, u.B_I, u.m_B, u.rho_k)
    Jp = p.Jp
    Hx = Jp[0] * w1 + Jp[1] * w2 + Jp[2] * w3
    Hy = Jp[3] * w1 + Jp[4] * w2 + Jp[5] * w3
    Hz = Jp[6] * w1 + Jp[7] * w2 + Jp[8] * w3
    hdot = []
    tau_w = u.tau_w
    for i, (ax, ay, az, jw, visc) in enumerate(p.wheels):
        h = y[N_BASE + i]
        tau = tau_w[i]
        if visc:
            tau -= visc * (h / jw - (ax * w1 + ay * w2 + az * w3))
        hdot.append(tau)
        Hx += ax * h
        Hy += ay * h
        Hz += az * h
        gx -= ax * tau
        gy -= ay * tau
        gz -= az * tau
    # J_p w_dot = g - w x H - sum a_i tau_i   (g already holds the reaction of the wheels)
    tx = gx - (w2 * Hz - w3 * Hy)
    ty = gy - (w3 * Hx - w1 * Hz)
    tz = gz - (w1 * Hy - w2 * Hx)
    Ji = p.Jpi
    ax_, ay_, az_ = gravity_accel(r, p.j2_on)
    return [0.5 * (w3 * q2 - w2 * q3 + w1 * q4),
            0.5 * (-w3 * q1 + w1 * q3 + w2 * q4),
            0.5 * (w2 * q1 - w1 * q2 + w3 * q4),
            -0.5 * (w1 * q1 + w2 * q2 + w3 * q3),
            Ji[0] * tx + Ji[1] * ty + Ji[2] * tz,
            Ji[3] * tx + Ji[4] * ty + Ji[5] * tz,
            Ji[6] * tx + Ji[7] * ty + Ji[8] * tz,
            vx, vy, vz, ax_, ay_, az_, *hdot]


def rk4(y, dt, p: Config, u: Held):
    """One classical RK4 step of length dt; the quaternion is renormalised afterwards."""
    k1 = derivative(y, p, u)
    hh = 0.5 * dt
    k2 = derivative([a + hh * b for a, b in zip(y, k1)], p, u)
    k3 = derivative([a + hh * b for a, b in zip(y, k2)], p, u)
    k4 = derivative([a + dt * b for a, b in zip(y, k3)], p, u)
    s = dt / 6.0
    out = [a + s * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4)]
    n = math.sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3])
    out[0] /= n
    out[1] /= n
    out[2] /= n
    out[3] /= n
    return out


def momentum_B(y, p: Config):
    """Total angular momentum H_B = J_p w + sum a_i h_i (body axes)."""
    w1, w2, w3 = y[4], y[5], y[6]
    Jp = p.Jp
    H = [Jp[0] * w1 + Jp[1] * w2 + Jp[2] * w3,
         Jp[3] * w1 + Jp[4] * w2 + Jp[5] * w3,
         Jp[6] * w1 + Jp[7] * w2 + Jp[8] * w3]
    for i, (ax, ay, az, _, _) in enumerate(p.wheels):
        h = y[N_BASE + i]
        H[0] += ax * h
        H[1] += ay * h
        H[2] += az * h
    return tuple(H)


def kinetic_energy(y, p: Config):
    """E = 1/2 w^T J_p w + sum h_i^2 / (2 Jw_i): body with locked-rotor transverse inertia plus
    each rotor's spin energy 1/2 Jw (Omega + a.w)^2."""
    w1, w2, w3 = y[4], y[5], y[6]
    Jp = p.Jp
    e = 0.5 * (w1 * (Jp[0] * w1 + Jp[1] * w2 + Jp[2] * w3)
               + w2 * (Jp[3] * w1 + Jp[4] * w2 + Jp[5] * w3)
               + w3 * (Jp[6] * w1 + Jp[7] * w2 + Jp[8] * w3))
    for i, (_, _, _, jw, _) in enumerate(p.wheels):
        h = y[N_BASE + i]
        e += 0.5 * h * h / jw
    return e


def wheel_speed(y, p: Config, i: int) -> float:
    """Omega_i = h_i / Jw_i - a_i . w, the rotor speed relative to the body."""
    ax, ay, az, jw, _ = p.wheels[i]
    return y[N_BASE + i] / jw - (ax * y[4] + ay * y[5] + az * y[6])
