"""Quaternion and gyro-bias Kalman filter with reduced 6x6 covariance (seed 001 sec. 3, eqs. 8-20,
after Lefferts, Markley & Shuster 1982).

State x = (q, b): q = q_BI (scalar last), b the gyro bias (rad/s); the gyro reads
w~ = w + b + v (eq. 6) and the rate estimate is w^ = w~ - b^ (eq. 13).

Propagation over dt with w^ held (eqs. 10-11): q- = Phi_q(w^) q^ with
    Phi_q = cos(|w|dt/2) I4 + sin(|w|dt/2)/|w| Omega(w),  Omega = [[-[w x], w], [-w^T, 0]],
which equals phi (x) q^ with phi = (sin(|w|dt/2) w/|w|, cos(|w|dt/2)); b- = b^.

Reduced covariance (eqs. 14-16). The 7x7 covariance is replaced by P^r = S^T P S with
S = blockdiag(Xi(q), I3) and
    Xi(q) = [[eta I3 + [e x]], [-e^T]]          (4x3; the last row is (-e1, -e2, -e3)),
the standard form. The seed prints the last row as (e1, -e2, -e3), a sign misprint: only the
standard form satisfies Xi^T q = 0 and Xi^T Xi = I3, which eqs. 14-20 rely on.
Xi(q) a = (a, 0) (x) q, so the reduced attitude state is the vector part de of the body-frame
error quaternion dq = q_true (x) q^-1 (small-angle error dtheta = 2 de). This module keeps
P^r in the seed's units (quaternion components) as three 3x3 blocks
    P^r = [[A, B], [B^T, D]],  A = cov(de), B = cov(de, db), D = cov(db).

Covariance propagation (eqs. 17-19). For unit quaternions Lambda = Xi^T(q-) Phi_q Xi(q^) is the
rotation C(phi) = exp(-[w x] dt), and
    K* = -1/2 int_0^dt Lambda = -1/2 [dt I - (1 - cos th)/|w|^2 [w x] + (th - sin th)/|w|^3 [w x]^2],
th = |w| dt (closed form; series for small th). These follow from the error dynamics
de_dot = -[w^ x] de - db/2 - v/2. The seed's Q is a spectral density (per second), diagonal
Q_q on the four quaternion components and Q_b on the bias; reduced, Q^r = S^T Q S =
blockdiag(Q_q I3, Q_b I3), and the integral of eq. 17 is (to first order in th for the tiny
bias-noise cross terms)
    Qd = [[(Q_q dt + Q_b dt^3/12) I, -Q_b dt^2/4 I], [-Q_b dt^2/4 I, Q_b dt I]].

Measurement update (eqs. 12, 20) with a TRIAD/QUEST quaternion q~, H = [I4 0], R = r I4.
Because [Xi(q-), q-] is an orthogonal 4x4 matrix, the 4-dimensional update with
H~ = H S(q-) = [Xi(q-), 0] and an isotropic R is exactly the 3-dimensional update with
    z = Xi^T(q-) q~ = vector part of q~ (x) q-^-1,   H3 = [I3 0],   R3 = r I3:
    W = (A + R3)^-1,  de^ = A W z,  db^ = B^T W z,
    A+ = R3 W A,  B+ = R3 W B,  D+ = D - B^T W B        (= (I - K H) P, cancellation-free).
The state update of eq. 12, q^ = q- + Xi(q-) de^, is exactly (de^, 1) (x) q-: renormalised, it is
the multiplicative (reset) update used here; b^ = b- + db^. q~ and -q~ are one attitude: the
sign giving a non-negative scalar part of q~ (x) q-^-1 is used.

Units: a quaternion-component variance s maps to an attitude-angle variance 4 s (dtheta = 2 de):
seed P0 = 0.0025 is a 1-sigma error of 0.1 rad (5.7 deg) per axis, R = 1e-4 one of 0.02 rad
(1.15 deg), Q_q = 1e-4 /s an angle random walk of 0.02 rad/sqrt(s). A gyro with white noise
sigma_v per sample at period T corresponds to Q_q = sigma_v^2 T / 4.

Everything per step is plain Python floats (3x3 blocks as flat row-major 9-tuples). The flight
software runs the C twins of propagate and update (fsw_kernel.c, on flat_state) when its kernel
is compiled; this code is their reference.
"""
from __future__ import annotations

import math

_SERIES_TH = 0.1  # below this th = |w| dt the (th - sin th) term uses its Taylor series


def _diag3(x, name):
    """Flat 3x3 diagonal from a scalar or a 3-sequence of variances (all >= 0)."""
    v = (float(x),) * 3 if isinstance(x, (int, float)) else tuple(float(e) for e in x)
    if len(v) != 3 or not all(e >= 0.0 and math.isfinite(e) for e in v):
        raise ValueError(f"{name} must be a non-negative variance or three of them, got {x!r}")
    return (v[0], 0.0, 0.0, 0.0, v[1], 0.0, 0.0, 0.0, v[2])


def _propagated_blocks(lam, kst, a, b, d, qd):
    """(A-, B-, D-) of P- = Phi~ P^ Phi~^T + Qd (eq. 17), Phi~ = [[Lambda, K*], [0, I]]:
    G = Lambda B, B- = G + K* D, A- = Lambda A Lambda^T + G K*^T + K* B-^T (symmetric: the
    upper triangle, mirrored), D- = D; then Qd's diagonals qd = (A's, B's, D's) are added.
    Written out on flat 3x3s: function calls and tuples cost more than the arithmetic here."""
    l0, l1, l2, l3, l4, l5, l6, l7, l8 = lam
    k0, k1, k2, k3, k4, k5, k6, k7, k8 = kst
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = a
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = b
    d0, d1, d2, d3, d4, d5, d6, d7, d8 = d
    na0, na1, na2, nb0, nb1, nb2, nd0, nd1, nd2 = qd
    # G = Lambda B
    g0 = l0 * b0 + l1 * b3 + l2 * b6
    g1 = l0 * b1 + l1 * b4 + l2 * b7
    g2 = l0 * b2 + l1 * b5 + l2 * b8
    g3 = l3 * b0 + l4 * b3 + l5 * b6
    g4 = l3 * b1 + l4 * b4 + l5 * b7
    g5 = l3 * b2 + l4 * b5 + l5 * b8
    g6 = l6 * b0 + l7 * b3 + l8 * b6
    g7 = l6 * b1 + l7 * b4 + l8 * b7
    g8 = l6 * b2 + l7 * b5 + l8 * b8
    # B- = G + K* D (before Qd)
    m0 = g0 + (k0 * d0 + k1 * d3 + k2 * d6)
    m1 = g1 + (k0 * d1 + k1 * d4 + k2 * d7)
    m2 = g2 + (k0 * d2 + k1 * d5 + k2 * d8)
    m3 = g3 + (k3 * d0 + k4 * d3 + k5 * d6)
    m4 = g4 + (k3 * d1 + k4 * d4 + k5 * d7)
    m5 = g5 + (k3 * d2 + k4 * d5 + k5 * d8)
    m6 = g6 + (k6 * d0 + k7 * d3 + k8 * d6)
    m7 = g7 + (k6 * d1 + k7 * d4 + k8 * d7)
    m8 = g8 + (k6 * d2 + k7 * d5 + k8 * d8)
    # C = Lambda A
    c0 = l0 * a0 + l1 * a3 + l2 * a6
    c1 = l0 * a1 + l1 * a4 + l2 * a7
    c2 = l0 * a2 + l1 * a5 + l2 * a8
    c3 = l3 * a0 + l4 * a3 + l5 * a6
    c4 = l3 * a1 + l4 * a4 + l5 * a7
    c5 = l3 * a2 + l4 * a5 + l5 * a8
    c6 = l6 * a0 + l7 * a3 + l8 * a6
    c7 = l6 * a1 + l7 * a4 + l8 * a7
    c8 = l6 * a2 + l7 * a5 + l8 * a8
    # A- = C Lambda^T + (G K*^T + K* B-^T)
    x01 = (c0 * l3 + c1 * l4 + c2 * l5) + (g0 * k3 + g1 * k4 + g2 * k5 + k0 * m3 + k1 * m4 + k2 * m5)
    x02 = (c0 * l6 + c1 * l7 + c2 * l8) + (g0 * k6 + g1 * k7 + g2 * k8 + k0 * m6 + k1 * m7 + k2 * m8)
    x12 = (c3 * l6 + c4 * l7 + c5 * l8) + (g3 * k6 + g4 * k7 + g5 * k8 + k3 * m6 + k4 * m7 + k5 * m8)
    a_new = ((c0 * l0 + c1 * l1 + c2 * l2) + (g0 * k0 + g1 * k1 + g2 * k2 + k0 * m0 + k1 * m1 + k2 * m2) + na0,
             x01, x02, x01,
             (c3 * l3 + c4 * l4 + c5 * l5) + (g3 * k3 + g4 * k4 + g5 * k5 + k3 * m3 + k4 * m4 + k5 * m5) + na1,
             x12, x02, x12,
             (c6 * l6 + c7 * l7 + c8 * l8) + (g6 * k6 + g7 * k7 + g8 * k8 + k6 * m6 + k7 * m7 + k8 * m8) + na2)
    b_new = (m0 + nb0, m1, m2, m3, m4 + nb1, m5, m6, m7, m8 + nb2)
    d_new = (d0 + nd0, d1, d2, d3, d4 + nd1, d5, d6, d7, d8 + nd2)
    return a_new, b_new, d_new


def _updated_blocks(a, b, d, r, bias, z1, z2, z3):
    """The 3-dimensional update (eq. 20 reduced, module doc) on flat 3x3s, written out:
    W = (A + R3)^-1 (symmetric, by cofactors), the corrections de = (W A)^T z, db = (W B)^T z,
    and A+ = R3 W A, B+ = R3 W B, D+ = D - B^T W B (A+, D+ symmetrised).
    Returns (de, bias + db, A+, B+, D+)."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = a
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = b
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = r
    # W = (A + R3)^-1 (A + R3 symmetric positive definite)
    s0, s1, s2, s4, s5, s8 = a0 + r0, a1 + r1, a2 + r2, a4 + r4, a5 + r5, a8 + r8
    c0 = s4 * s8 - s5 * s5
    c1 = s2 * s5 - s1 * s8
    c2 = s1 * s5 - s2 * s4
    f = 1.0 / (s0 * c0 + s1 * c1 + s2 * c2)
    w0, w1, w2 = c0 * f, c1 * f, c2 * f
    w4, w5, w8 = (s0 * s8 - s2 * s2) * f, (s1 * s2 - s0 * s5) * f, (s0 * s4 - s1 * s1) * f
    # W A = (A W)^T and W B = (B^T W)^T, the gains transposed
    wa0 = w0 * a0 + w1 * a3 + w2 * a6
    wa1 = w0 * a1 + w1 * a4 + w2 * a7
    wa2 = w0 * a2 + w1 * a5 + w2 * a8
    wa3 = w1 * a0 + w4 * a3 + w5 * a6
    wa4 = w1 * a1 + w4 * a4 + w5 * a7
    wa5 = w1 * a2 + w4 * a5 + w5 * a8
    wa6 = w2 * a0 + w5 * a3 + w8 * a6
    wa7 = w2 * a1 + w5 * a4 + w8 * a7
    wa8 = w2 * a2 + w5 * a5 + w8 * a8
    wb0 = w0 * b0 + w1 * b3 + w2 * b6
    wb1 = w0 * b1 + w1 * b4 + w2 * b7
    wb2 = w0 * b2 + w1 * b5 + w2 * b8
    wb3 = w1 * b0 + w4 * b3 + w5 * b6
    wb4 = w1 * b1 + w4 * b4 + w5 * b7
    wb5 = w1 * b2 + w4 * b5 + w5 * b8
    wb6 = w2 * b0 + w5 * b3 + w8 * b6
    wb7 = w2 * b1 + w5 * b4 + w8 * b7
    wb8 = w2 * b2 + w5 * b5 + w8 * b8
    de = (wa0 * z1 + wa3 * z2 + wa6 * z3, wa1 * z1 + wa4 * z2 + wa7 * z3, wa2 * z1 + wa5 * z2 + wa8 * z3)
    bx, by, bz = bias
    bias = (bx + wb0 * z1 + wb3 * z2 + wb6 * z3, by + wb1 * z1 + wb4 * z2 + wb7 * z3,
            bz + wb2 * z1 + wb5 * z2 + wb8 * z3)
    # A+ = R3 W A, symmetrised
    x01 = 0.5 * ((r0 * wa1 + r1 * wa4 + r2 * wa7) + (r3 * wa0 + r4 * wa3 + r5 * wa6))
    x02 = 0.5 * ((r0 * wa2 + r1 * wa5 + r2 * wa8) + (r6 * wa0 + r7 * wa3 + r8 * wa6))
    x12 = 0.5 * ((r3 * wa2 + r4 * wa5 + r5 * wa8) + (r6 * wa1 + r7 * wa4 + r8 * wa7))
    a_new = (r0 * wa0 + r1 * wa3 + r2 * wa6, x01, x02,
             x01, r3 * wa1 + r4 * wa4 + r5 * wa7, x12,
             x02, x12, r6 * wa2 + r7 * wa5 + r8 * wa8)
    b_new = (r0 * wb0 + r1 * wb3 + r2 * wb6, r0 * wb1 + r1 * wb4 + r2 * wb7, r0 * wb2 + r1 * wb5 + r2 * wb8,
             r3 * wb0 + r4 * wb3 + r5 * wb6, r3 * wb1 + r4 * wb4 + r5 * wb7, r3 * wb2 + r4 * wb5 + r5 * wb8,
             r6 * wb0 + r7 * wb3 + r8 * wb6, r6 * wb1 + r7 * wb4 + r8 * wb7, r6 * wb2 + r7 * wb5 + r8 * wb8)
    # D+ = D - B^T W B, symmetrised
    d0, d1, d2, d3, d4, d5, d6, d7, d8 = d
    x01 = 0.5 * ((d1 - (b0 * wb1 + b3 * wb4 + b6 * wb7)) + (d3 - (b1 * wb0 + b4 * wb3 + b7 * wb6)))
    x02 = 0.5 * ((d2 - (b0 * wb2 + b3 * wb5 + b6 * wb8)) + (d6 - (b2 * wb0 + b5 * wb3 + b8 * wb6)))
    x12 = 0.5 * ((d5 - (b1 * wb2 + b4 * wb5 + b7 * wb8)) + (d7 - (b2 * wb1 + b5 * wb4 + b8 * wb7)))
    d_new = (d0 - (b0 * wb0 + b3 * wb3 + b6 * wb6), x01, x02,
             x01, d4 - (b1 * wb1 + b4 * wb4 + b7 * wb7), x12,
             x02, x12, d8 - (b2 * wb2 + b5 * wb5 + b8 * wb8))
    return de, bias, a_new, b_new, d_new


def _sym(a):
    """(a + a^T) / 2, flat 3x3."""
    x01 = 0.5 * (a[1] + a[3])
    x02 = 0.5 * (a[2] + a[6])
    x12 = 0.5 * (a[5] + a[7])
    return (a[0], x01, x02, x01, a[4], x12, x02, x12, a[8])


class Mekf:
    """Seed-001 attitude and gyro-bias filter; defaults are the seed's tuning (sec. 3.3).

    q0: initial q_BI (scalar last); bias0: initial bias (rad/s). P0_q, Q_q, R: variances of a
    quaternion component (Q_q per second); P0_b (rad/s)^2, Q_b (rad/s)^2/s. Each is a scalar
    or three per-axis values.
    """

    def __init__(self, q0=(0.0, 0.0, 0.0, 1.0), bias0=(0.0, 0.0, 0.0), P0_q=0.0025, P0_b=0.001,
                 Q_q=1e-4, Q_b=1e-10, R=1e-4):
        n = math.sqrt(sum(x * x for x in q0))
        if not (n > 0.0 and math.isfinite(n)):
            raise ValueError(f"q0 must be a non-zero finite quaternion, got {q0!r}")
        self._q = tuple(float(x) / n for x in q0)
        self._b = tuple(float(x) for x in bias0)
        self._A = _diag3(P0_q, "P0_q")
        self._B = (0.0,) * 9
        self._D = _diag3(P0_b, "P0_b")
        qq = _diag3(Q_q, "Q_q")
        qb = _diag3(Q_b, "Q_b")
        self._qq = (qq[0], qq[4], qq[8])
        self._qb = (qb[0], qb[4], qb[8])
        self._R = _diag3(R, "R")
        self._w_meas = (0.0, 0.0, 0.0)
        self._qd_dt, self._qd = 0.0, (0.0,) * 9    # Qd of step _qd_dt (none yet: dt > 0)

    # ------------------------------------------------------------------ propagation
    def propagate(self, w_meas, dt: float) -> None:
        """Advance q, b and P^r over dt with the gyro reading w_meas (rad/s) held (eqs. 10-19)."""
        if not dt > 0.0:
            raise ValueError(f"dt must be > 0, got {dt!r}")
        mx, my, mz = float(w_meas[0]), float(w_meas[1]), float(w_meas[2])
        self._w_meas = (mx, my, mz)
        bx, by, bz = self._b
        wx, wy, wz = mx - bx, my - by, mz - bz
        wn2 = wx * wx + wy * wy + wz * wz
        wn = math.sqrt(wn2)
        th = wn * dt
        half = 0.5 * th
        k = math.sin(half) / wn if wn > 0.0 else 0.5 * dt
        c = math.cos(half)
        # increment phi = (k w, c); q- = phi (x) q^ = Phi_q(w) q^ (eq. 11)
        p1, p2, p3 = k * wx, k * wy, k * wz
        e1, e2, e3, eta = self._q
        q1 = c * e1 + eta * p1 - (p2 * e3 - p3 * e2)
        q2 = c * e2 + eta * p2 - (p3 * e1 - p1 * e3)
        q3 = c * e3 + eta * p3 - (p1 * e2 - p2 * e1)
        q4 = c * eta - (p1 * e1 + p2 * e2 + p3 * e3)
        n = 1.0 / math.sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4)
        self._q = (q1 * n, q2 * n, q3 * n, q4 * n)
        # Lambda = C(phi) = exp(-[w x] dt)
        cc = c * c
        lam = (cc + p1 * p1 - p2 * p2 - p3 * p3, 2.0 * (p1 * p2 + c * p3), 2.0 * (p1 * p3 - c * p2),
               2.0 * (p1 * p2 - c * p3), cc - p1 * p1 + p2 * p2 - p3 * p3, 2.0 * (p2 * p3 + c * p1),
               2.0 * (p1 * p3 + c * p2), 2.0 * (p2 * p3 - c * p1), cc - p1 * p1 - p2 * p2 + p3 * p3)
        # K* = -1/2 [(dt - beta |w|^2) I + beta w w^T - alpha [w x]] (eq. 19, closed form)
        alpha = 2.0 * k * k  # (1 - cos th) / |w|^2
        if th < _SERIES_TH:
            t2 = th * th
            beta = dt * dt * dt / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0))
        else:
            beta = (th - math.sin(th)) / (wn2 * wn)
        d0 = dt - beta * wn2
        bxy, bxz, byz = beta * wx * wy, beta * wx * wz, beta * wy * wz
        ax, ay, az = alpha * wx, alpha * wy, alpha * wz
        kst = (-0.5 * (d0 + beta * wx * wx), -0.5 * (bxy + az), -0.5 * (bxz - ay),
               -0.5 * (bxy - az), -0.5 * (d0 + beta * wy * wy), -0.5 * (byz + ax),
               -0.5 * (bxz + ay), -0.5 * (byz - ax), -0.5 * (d0 + beta * wz * wz))
        # P- = Phi~ P^ Phi~^T + Qd (eq. 17), blockwise
        if dt != self._qd_dt:
            self._qd_dt, self._qd = dt, self._noise(dt)
        self._A, self._B, self._D = _propagated_blocks(lam, kst, self._A, self._B, self._D, self._qd)

    def _noise(self, dt):
        """Diagonals of Qd's blocks (module doc) for step dt: A's, B's, D's."""
        qq, qb = self._qq, self._qb
        dt2 = dt * dt
        return (tuple(qq[i] * dt + qb[i] * dt2 * dt / 12.0 for i in range(3))
                + tuple(-0.25 * qb[i] * dt2 for i in range(3))
                + tuple(qb[i] * dt for i in range(3)))

    # ------------------------------------------------------------------ measurement update
    def update(self, q_meas, R=None) -> None:
        """Process a measured q_BI (TRIAD/QUEST) (eqs. 12, 20). R: optional 3x3 covariance of
        the error-quaternion vector part (rows; quaternion units) replacing the constant R."""
        e1, e2, e3, eta = self._q
        m1, m2, m3, m4 = q_meas
        # z = Xi^T(q-) q~ = vector part of q~ (x) q-^-1; sign from its scalar part
        z1 = eta * m1 - m4 * e1 + (m2 * e3 - m3 * e2)
        z2 = eta * m2 - m4 * e2 + (m3 * e1 - m1 * e3)
        z3 = eta * m3 - m4 * e3 + (m1 * e2 - m2 * e1)
        if m4 * eta + m1 * e1 + m2 * e2 + m3 * e3 < 0.0:
            z1, z2, z3 = -z1, -z2, -z3
        r = self._R if R is None else _sym(tuple(float(x) for row in R for x in row))
        (d1, d2, d3), self._b, self._A, self._B, self._D = _updated_blocks(
            self._A, self._B, self._D, r, self._b, z1, z2, z3)
        # q^ = normalised (de, 1) (x) q- = q- + Xi(q-) de (eq. 12)
        q1 = e1 + eta * d1 + (e2 * d3 - e3 * d2)
        q2 = e2 + eta * d2 + (e3 * d1 - e1 * d3)
        q3 = e3 + eta * d3 + (e1 * d2 - e2 * d1)
        q4 = eta - (e1 * d1 + e2 * d2 + e3 * d3)
        n = 1.0 / math.sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4)
        self._q = (q1 * n, q2 * n, q3 * n, q4 * n)

    # ------------------------------------------------------------------ flat state
    FLAT_VARIABLE = 47      # the floats of flat_state that propagate and update change

    def flat_state(self) -> tuple:
        """The state as one tuple of floats, laid out as the Mekf struct of fsw_kernel.c, whose
        twins of propagate and update work on it: q, b, A, B, D, Qd, Qd's dt, w_meas (what they
        change), then the constants R, Q_q, Q_b."""
        return (*self._q, *self._b, *self._A, *self._B, *self._D, *self._qd, self._qd_dt, *self._w_meas,
                *self._R, *self._qq, *self._qb)

    def set_flat_state(self, x: tuple) -> None:
        """Take the state back from a tuple of flat_state's first FLAT_VARIABLE floats."""
        self._q, self._b, self._A, self._B, self._D = x[0:4], x[4:7], x[7:16], x[16:25], x[25:34]
        self._qd, self._qd_dt, self._w_meas = x[34:43], x[43], x[44:47]

    # ------------------------------------------------------------------ outputs
    @property
    def q(self):
        """Estimated q_BI, unit norm, scalar last."""
        return self._q

    @property
    def bias(self):
        """Estimated gyro bias (rad/s)."""
        return self._b

    @property
    def w(self):
        """Rate estimate w~ - b^ (eq. 13): the last propagate's gyro reading minus the current bias."""
        w, b = self._w_meas, self._b
        return (w[0] - b[0], w[1] - b[1], w[2] - b[2])

    @property
    def P_reduced(self):
        """P^r as 6 rows of 6 (quaternion-component and (rad/s) units), for tests and telemetry."""
        a, b, d = self._A, self._B, self._D
        top = [tuple(a[3 * i:3 * i + 3]) + tuple(b[3 * i:3 * i + 3]) for i in range(3)]
        bot = [tuple(b[j * 3 + i] for j in range(3)) + tuple(d[3 * i:3 * i + 3]) for i in range(3)]
        return tuple(top + bot)

    def P_att_diag(self):
        """Attitude-error variances (rad^2) about the body axes: 4 x the quaternion-vector ones."""
        a = self._A
        return (4.0 * a[0], 4.0 * a[4], 4.0 * a[8])

    def P_bias_diag(self):
        """Gyro-bias error variances ((rad/s)^2)."""
        d = self._D
        return (d[0], d[4], d[8])

    def converged(self, sigma3_deg: float) -> bool:
        """True when the 3-sigma attitude uncertainty of every axis is below sigma3_deg."""
        a = self._A
        return 3.0 * math.sqrt(max(4.0 * a[0], 4.0 * a[4], 4.0 * a[8])) < math.radians(sigma3_deg)
