"""Attitude equations of motion of the plant (body + reaction wheels) and their fixed-step RK4
sub-step. Plain floats only: this is the per-step hot path.

State y (a list): q_BI (4, scalar last), H_B (3), h (n wheels). The orbit is not part of it: it
does not depend on the attitude and is propagated ahead on the environment grid
(environment_grid.py), which also supplies the field and the gravity-gradient and drag terms
at each RK4 stage.

Momentum bookkeeping (README, "Euler's equation with wheels"):
  J_B    total inertia of the spacecraft with the wheel rotors as if locked (the parameter);
  J_p    = J_B - sum_i Jw_i a_i a_i^T, seed 001's J "excluding the flywheel inertias around
         their axes";
  h_i    = Jw_i (Omega_i + a_i . w), the wheel's ABSOLUTE spin momentum (Omega_i relative);
  H_B    = J_p w + sum_i a_i h_i, the total angular momentum.
Equations (seed 001 eq. 7 with the conserving sign, J_p w_dot = g - w x H_B - sum a_i tau_i,
written for H_B, of which it is the time derivative in body axes):
  H_B_dot = g - w x H_B,    w = J_p^-1 (H_B - sum a_i h_i),    h_i_dot = tau_i,
where tau_i is the total axial torque on rotor i from the body (motor + friction), internal to
H_B, and g the external torque. Then d/dt (C_IB H_B) = C_IB (H_B_dot + w x H_B) = C_IB g exactly.
Kinematics: q_dot = 1/2 Omega(w) q (seed 001 eq. 5).

External torque g (body axes), evaluated at every RK4 stage with the stage's attitude C = C(q)
and the stage's environment e = (B_I, g_I, f_I) (environment_grid.py):
  magnetic      m x B_B,           B_B = C B_I,  m = m_mtq + m_residual
  gravity grad. g_B x J_B g_B,     g_B = C g_I,  g_I = sqrt(3 mu / |r|^5) r_I
                                   (= 3 mu / |r|^5 (r_B x J_B r_B))
  aerodynamic   c_p x F_B,         F_B = C f_I,  f_I = -1/2 rho Cd A |v_rel| v_rel
"""
from __future__ import annotations

import math

from ..common.rotation import inv3

N_BASE = 7  # q (4), H_B (3); the wheel momenta follow


class Config:
    """Constant mass properties and switches used by the derivative (picklable)."""

    def __init__(self, J, Jp, wheels, gg_on, aero_on, cp_B):
        self.J = tuple(x for row in J for x in row)                 # 9, row-major
        self.Jp = tuple(x for row in Jp for x in row)
        self.Jpi = tuple(x for row in inv3(Jp) for x in row)
        # per wheel: (ax, ay, az, Jw, viscous)
        self.wheels = tuple((a[0], a[1], a[2], jw, c) for a, jw, c in wheels)
        self.viscous = any(c for _, _, c in wheels)
        # diagonal J_B, J_p (principal body axes, wheels along them): the stages skip the zeros
        self.J_diag = not any(self.J[i] for i in (1, 2, 3, 5, 6, 7))
        self.Jp_diag = not any(self.Jpi[i] for i in (1, 2, 3, 5, 6, 7))
        # for a diagonal J_B: u x J_B u = (K1 u_y u_z, K2 u_z u_x, K3 u_x u_y)
        self.gg_diag = (self.J[8] - self.J[4], self.J[0] - self.J[8], self.J[4] - self.J[0])
        self.gg_on, self.aero_on = gg_on, aero_on
        self.cp_B = tuple(cp_B)


def dcm_rows(q1, q2, q3, q4):
    """C(q) of seed 001 eq. 3 as nine floats (row-major)."""
    xx, yy, zz, ww = q1 * q1, q2 * q2, q3 * q3, q4 * q4
    xy, xz, yz, xw, yw, zw = q1 * q2, q1 * q3, q2 * q3, q4 * q1, q4 * q2, q4 * q3
    return (ww + xx - yy - zz, 2.0 * (xy + zw), 2.0 * (xz - yw),
            2.0 * (xy - zw), ww - xx + yy - zz, 2.0 * (yz + xw),
            2.0 * (xz + yw), 2.0 * (yz - xw), ww - xx - yy + zz)


def to_body(c, v):
    """C v for the attitude matrix c (9 floats, row-major)."""
    c0, c1, c2, c3, c4, c5, c6, c7, c8 = c
    x, y, z = v
    return (c0 * x + c1 * y + c2 * z, c3 * x + c4 * y + c5 * z, c6 * x + c7 * y + c8 * z)


def to_inertial(c, v):
    """C^T v for the attitude matrix c (9 floats, row-major)."""
    c0, c1, c2, c3, c4, c5, c6, c7, c8 = c
    x, y, z = v
    return (c0 * x + c3 * y + c6 * z, c1 * x + c4 * y + c7 * z, c2 * x + c5 * y + c8 * z)


def external_torque(c, e, m, p: Config):
    """Magnetic torque of the dipole m plus the switched-on gravity-gradient and aerodynamic
    torques (body axes) for the attitude matrix c (9 floats, row-major) and the environment e."""
    c0, c1, c2, c3, c4, c5, c6, c7, c8 = c
    bx, by, bz, sx, sy, sz, fx, fy, fz = e
    mx, my, mz = m
    gx = gy = gz = 0.0
    if mx or my or mz:
        Bx = c0 * bx + c1 * by + c2 * bz
        By = c3 * bx + c4 * by + c5 * bz
        Bz = c6 * bx + c7 * by + c8 * bz
        gx, gy, gz = my * Bz - mz * By, mz * Bx - mx * Bz, mx * By - my * Bx
    if p.gg_on:
        ux = c0 * sx + c1 * sy + c2 * sz
        uy = c3 * sx + c4 * sy + c5 * sz
        uz = c6 * sx + c7 * sy + c8 * sz
        J = p.J
        jx = J[0] * ux + J[1] * uy + J[2] * uz
        jy = J[3] * ux + J[4] * uy + J[5] * uz
        jz = J[6] * ux + J[7] * uy + J[8] * uz
        gx += uy * jz - uz * jy
        gy += uz * jx - ux * jz
        gz += ux * jy - uy * jx
    if p.aero_on:
        Fx = c0 * fx + c1 * fy + c2 * fz
        Fy = c3 * fx + c4 * fy + c5 * fz
        Fz = c6 * fx + c7 * fy + c8 * fz
        px, py, pz = p.cp_B
        gx += py * Fz - pz * Fy
        gy += pz * Fx - px * Fz
        gz += px * Fy - py * Fx
    return gx, gy, gz


def rk4(y, dt, p: Config, tau_w, m, e0, e1, e2):
    """One classical RK4 sub-step of length dt from the state y, with the wheel torques tau_w
    (motor + Coulomb, held) and the dipole m held, e0, e1, e2 the environment at the sub-step's
    start, middle and end. The quaternion is renormalised afterwards. Returns the new state.

    The external torque is external_torque() written out in place (this loop is the plant's
    hot path; tests/test_plant_dynamics.py checks that the two agree). No comprehensions in
    here: they would turn the loop's variables into closure cells (slower to read)."""
    q1, q2, q3, q4, H1, H2, H3 = y[:N_BASE]
    hs = y[N_BASE:]
    nw = len(hs)
    wheels = p.wheels
    J0, J1, J2, J3, J4, J5, J6, J7, J8 = p.J
    K1, K2, K3 = p.gg_diag
    I0, I1, I2, I3, I4, I5, I6, I7, I8 = p.Jpi
    J_diag, Jp_diag = p.J_diag, p.Jp_diag
    mx, my, mz = m
    mag, gg, aero, visc = bool(mx or my or mz), p.gg_on, p.aero_on, p.viscous
    px, py, pz = p.cp_B
    # Without viscous friction the rotor torques are constant over the sub-step, so
    # sum a_i h_i is linear in time: Hw + c Tw at the stage time c.
    Hwx = Hwy = Hwz = Twx = Twy = Twz = 0.0
    if visc:
        dh = [0.0] * nw
        sh = [0.0] * nw
        stage_h = [0.0] * nw
    else:
        for (ax, ay, az, _, _), h, tau in zip(wheels, hs, tau_w):
            Hwx += ax * h
            Hwy += ay * h
            Hwz += az * h
            Twx += ax * tau
            Twy += ay * tau
            Twz += az * tau
    # d: the previous stage's derivative, with 2 q_dot in d1..d4 (the 1/2 goes into ch)
    d1 = d2 = d3 = d4 = d5 = d6 = d7 = 0.0
    s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    hh = 0.5 * dt
    for c, ch, wt, e in ((0.0, 0.0, 1.0, e0), (hh, 0.5 * hh, 2.0, e1), (hh, 0.5 * hh, 2.0, e1),
                         (dt, hh, 1.0, e2)):
        a1, a2, a3, a4 = q1 + ch * d1, q2 + ch * d2, q3 + ch * d3, q4 + ch * d4
        G1, G2, G3 = H1 + c * d5, H2 + c * d6, H3 + c * d7
        if visc:
            Hx = Hy = Hz = 0.0
            for i in range(nw):
                ax, ay, az, _, _ = wheels[i]
                h = stage_h[i] = hs[i] + c * dh[i]
                Hx += ax * h
                Hy += ay * h
                Hz += az * h
        else:
            Hx, Hy, Hz = Hwx + c * Twx, Hwy + c * Twy, Hwz + c * Twz
        Gx, Gy, Gz = G1 - Hx, G2 - Hy, G3 - Hz
        if Jp_diag:
            b1, b2, b3 = I0 * Gx, I4 * Gy, I8 * Gz
        else:
            b1 = I0 * Gx + I1 * Gy + I2 * Gz
            b2 = I3 * Gx + I4 * Gy + I5 * Gz
            b3 = I6 * Gx + I7 * Gy + I8 * Gz
        if visc:
            for i in range(nw):
                ax, ay, az, jw, cv = wheels[i]
                tau = tau_w[i] - cv * (stage_h[i] / jw - (ax * b1 + ay * b2 + az * b3)) if cv else tau_w[i]
                dh[i] = tau
                sh[i] += wt * tau
        # C(a), seed 001 eq. 3 (dcm_rows), from shared products; the doubled ones (xy2 = 2 a1 a2
        # ...) are exact, so c1 = xy2 + zw2 has the bits of 2 (xy + zw)
        xx, yy, zz, ww = a1 * a1, a2 * a2, a3 * a3, a4 * a4
        t1, t2, t3 = 2.0 * a1, 2.0 * a2, 2.0 * a3
        xy2, xz2, xw2, yz2, yw2, zw2 = t1 * a2, t1 * a3, t1 * a4, t2 * a3, t2 * a4, t3 * a4
        c0, c4, c8 = ww + xx - yy - zz, ww - xx + yy - zz, ww - xx - yy + zz
        c1, c2, c3 = xy2 + zw2, xz2 - yw2, xy2 - zw2
        c5, c6, c7 = yz2 + xw2, xz2 + yw2, yz2 - xw2
        ex, ey, ez, ux, uy, uz, fx, fy, fz = e
        if mag:
            Bx = c0 * ex + c1 * ey + c2 * ez
            By = c3 * ex + c4 * ey + c5 * ez
            Bz = c6 * ex + c7 * ey + c8 * ez
            gx, gy, gz = my * Bz - mz * By, mz * Bx - mx * Bz, mx * By - my * Bx
        else:
            gx = gy = gz = 0.0
        if gg:
            ux, uy, uz = c0 * ux + c1 * uy + c2 * uz, c3 * ux + c4 * uy + c5 * uz, c6 * ux + c7 * uy + c8 * uz
            if J_diag:  # gg_diag
                gx += K1 * uy * uz
                gy += K2 * uz * ux
                gz += K3 * ux * uy
            else:
                jx = J0 * ux + J1 * uy + J2 * uz
                jy = J3 * ux + J4 * uy + J5 * uz
                jz = J6 * ux + J7 * uy + J8 * uz
                gx += uy * jz - uz * jy
                gy += uz * jx - ux * jz
                gz += ux * jy - uy * jx
        if aero:
            fx, fy, fz = c0 * fx + c1 * fy + c2 * fz, c3 * fx + c4 * fy + c5 * fz, c6 * fx + c7 * fy + c8 * fz
            gx += py * fz - pz * fy
            gy += pz * fx - px * fz
            gz += px * fy - py * fx
        d1 = b3 * a2 - b2 * a3 + b1 * a4
        d2 = b1 * a3 - b3 * a1 + b2 * a4
        d3 = b2 * a1 - b1 * a2 + b3 * a4
        d4 = -(b1 * a1 + b2 * a2 + b3 * a3)
        d5 = gx - (b2 * G3 - b3 * G2)
        d6 = gy - (b3 * G1 - b1 * G3)
        d7 = gz - (b1 * G2 - b2 * G1)
        s1 += wt * d1
        s2 += wt * d2
        s3 += wt * d3
        s4 += wt * d4
        s5 += wt * d5
        s6 += wt * d6
        s7 += wt * d7
    k = dt / 6.0
    kh = 0.5 * k
    q1, q2, q3, q4 = q1 + kh * s1, q2 + kh * s2, q3 + kh * s3, q4 + kh * s4
    n = math.sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4)
    out = [q1 / n, q2 / n, q3 / n, q4 / n, H1 + k * s5, H2 + k * s6, H3 + k * s7]
    if visc:
        for h, x in zip(hs, sh):
            out.append(h + k * x)
    else:
        for h, tau in zip(hs, tau_w):
            out.append(h + dt * tau)
    return out


def initial_state(q, w, hs, p: Config):
    """y from the attitude, the body rate and the wheel momenta."""
    w1, w2, w3 = w
    Jp = p.Jp
    H = [Jp[0] * w1 + Jp[1] * w2 + Jp[2] * w3, Jp[3] * w1 + Jp[4] * w2 + Jp[5] * w3,
         Jp[6] * w1 + Jp[7] * w2 + Jp[8] * w3]
    for (ax, ay, az, _, _), h in zip(p.wheels, hs):
        H[0] += ax * h
        H[1] += ay * h
        H[2] += az * h
    return [*q, *H, *hs]


def body_rate(y, p: Config):
    """w_BI_B = J_p^-1 (H_B - sum a_i h_i)."""
    Hx, Hy, Hz = y[4], y[5], y[6]
    for (ax, ay, az, _, _), h in zip(p.wheels, y[N_BASE:]):
        Hx -= ax * h
        Hy -= ay * h
        Hz -= az * h
    Ji = p.Jpi
    return (Ji[0] * Hx + Ji[1] * Hy + Ji[2] * Hz, Ji[3] * Hx + Ji[4] * Hy + Ji[5] * Hz,
            Ji[6] * Hx + Ji[7] * Hy + Ji[8] * Hz)


def wheel_speeds(y, w, p: Config):
    """Omega_i = h_i / Jw_i - a_i . w, the rotor speeds relative to the body."""
    w1, w2, w3 = w
    return [h / jw - (ax * w1 + ay * w2 + az * w3) for (ax, ay, az, jw, _), h in zip(p.wheels, y[N_BASE:])]


def kinetic_energy(y, w, p: Config):
    """E = 1/2 w^T J_p w + sum h_i^2 / (2 Jw_i): body with locked-rotor transverse inertia plus
    each rotor's spin energy 1/2 Jw (Omega + a.w)^2."""
    w1, w2, w3 = w
    Jp = p.Jp
    e = 0.5 * (w1 * (Jp[0] * w1 + Jp[1] * w2 + Jp[2] * w3)
               + w2 * (Jp[3] * w1 + Jp[4] * w2 + Jp[5] * w3)
               + w3 * (Jp[6] * w1 + Jp[7] * w2 + Jp[8] * w3))
    for (_, _, _, jw, _), h in zip(p.wheels, y[N_BASE:]):
        e += 0.5 * h * h / jw
    return e
