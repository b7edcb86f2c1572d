"""Single-frame attitude from vector pairs: TRIAD and QUEST (seed 001 sec. 3.3 and eq. 26).

Notation: b_i are unit vectors measured in body axes B, r_i the same directions computed in a
reference frame R (inertial from the onboard models, or the orbit frame); the attitude C_BR
maps b_i = C_BR r_i for noise-free data.

TRIAD (Shuster & Oh 1981). Each pair (v1, v2) defines an orthonormal triad S,
s1 = v1, s2 = (v1 x v2)/|v1 x v2|, s3 = s1 x s2, and the matrix C_S,F whose rows are s1, s2, s3
in the frame F of the vectors. With C_SB from the body pair and C_SR from the reference pair,

    C_BR = C_SB^T C_SR                                          (seed eq. 26: C_bo = C_BSb^T C_BSi C_io)

The first pair is reproduced exactly (C_BR r1 = b1): give it the more accurate vector.

QUEST (Shuster & Oh 1981). Wahba's problem, maximise sum w_i b_i . C r_i, becomes the largest
eigenvalue of Davenport's 4x4 matrix (scalar-last quaternion q = (e, eta)):

    B = sum w_i b_i r_i^T,  S = B + B^T,  sigma = tr B,  z = sum w_i b_i x r_i,
    K = [[S - sigma I, z], [z^T, sigma]],   K q = lambda_max q.

lambda_max is the root of Shuster's characteristic equation
    lambda^4 - (a + b) lambda^2 - c lambda + (a b + c sigma - d) = 0,
    a = sigma^2 - kappa, b = sigma^2 + z.z, c = det S + z.S z, d = z.S^2 z, kappa = tr adj S,
found by Newton-Raphson from lambda_0 = sum w_i (exact for noise-free data). The eigenvector
is a column of adj(lambda I - K) = prod_(j != max)(lambda - lambda_j) q q^T: column 4 is Shuster's
classic (x, gamma) = ((alpha I + beta S + S^2) z, det((lambda + sigma) I - S)) formula, which
vanishes at 180 deg. We take the column with the largest diagonal entry (proportional to
q_k^2), which is exactly Shuster's method of sequential rotations (re-solving in a reference
frame rotated by 180 deg about axis k) written without re-solving: it is well conditioned at
every attitude, 180 deg included, and needs no numpy. Two Rayleigh-quotient refinements of
lambda (lambda = q^T K q, then the column again) remove the Newton root's rounding error,
which matters for nearly parallel vectors (small eigenvalue gap).
"""
from __future__ import annotations

import math

from ..common import rotation as rot

# |v1 x v2| below this: the two directions do not determine an attitude
MIN_CROSS = 1e-9
_NEWTON_MAX_ITER = 30
_RAYLEIGH_STEPS = 2
# relative size of the largest adjugate diagonal below which lambda_max counts as double
_MIN_ADJ = 1e-13


def _unit(v):
    n = rot.norm(v)
    if not n > 0.0:
        raise ValueError(f"attitude: zero vector {v!r}")
    return (v[0] / n, v[1] / n, v[2] / n)


def triad_frame(v1, v2):
    """C_S,F: rows s1 = v1/|v1|, s2 = unit(v1 x v2), s3 = s1 x s2 (components in v's frame F)."""
    x1, y1, z1 = _unit(v1)
    x2, y2, z2 = v2
    cx, cy, cz = y1 * z2 - z1 * y2, z1 * x2 - x1 * z2, x1 * y2 - y1 * x2   # s1 x v2
    n = math.sqrt(cx * cx + cy * cy + cz * cz)
    if n < MIN_CROSS * math.sqrt(x2 * x2 + y2 * y2 + z2 * z2):
        raise ValueError("TRIAD: the two vectors are parallel (no attitude from them)")
    cx, cy, cz = cx / n, cy / n, cz / n
    return ((x1, y1, z1), (cx, cy, cz), (y1 * cz - z1 * cy, z1 * cx - x1 * cz, x1 * cy - y1 * cx))


def triad(b1, b2, r1, r2):
    """C_BR with b_i = C_BR r_i; the pair (b1, r1) is reproduced exactly (the trusted one)."""
    return rot.mm(rot.transpose(triad_frame(b1, b2)), triad_frame(r1, r2))   # C_SB^T C_SR


def davenport_k(b_list, r_list, weights):
    """Davenport's K as (S, z, sigma): K = [[S - sigma I, z], [z^T, sigma]]."""
    s00 = s01 = s02 = s10 = s11 = s12 = s20 = s21 = s22 = 0.0
    z0 = z1 = z2 = 0.0
    for b, r, w in zip(b_list, r_list, weights):
        b0, b1, b2 = _unit(b)
        r0, r1, r2 = _unit(r)
        s00 += w * b0 * r0; s01 += w * b0 * r1; s02 += w * b0 * r2
        s10 += w * b1 * r0; s11 += w * b1 * r1; s12 += w * b1 * r2
        s20 += w * b2 * r0; s21 += w * b2 * r1; s22 += w * b2 * r2
        z0 += w * (b1 * r2 - b2 * r1); z1 += w * (b2 * r0 - b0 * r2); z2 += w * (b0 * r1 - b1 * r0)
    sigma = s00 + s11 + s22
    s = ((2.0 * s00, s01 + s10, s02 + s20), (s01 + s10, 2.0 * s11, s12 + s21),
         (s02 + s20, s12 + s21, 2.0 * s22))
    return s, (z0, z1, z2), sigma


def _det3(m):
    (a, b, c), (d, e, f), (g, h, i) = m
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def _lambda_max(s, z, sigma, lam):
    """Newton-Raphson on Shuster's characteristic equation, from lam (= sum of weights)."""
    adj_trace = (s[1][1] * s[2][2] - s[1][2] * s[2][1] + s[0][0] * s[2][2] - s[0][2] * s[2][0]
                 + s[0][0] * s[1][1] - s[0][1] * s[1][0])
    sz = rot.mv(s, z)
    a = sigma * sigma - adj_trace
    b = sigma * sigma + rot.dot(z, z)
    c = _det3(s) + rot.dot(z, sz)
    d = rot.dot(sz, sz)
    e = a * b + c * sigma - d
    for _ in range(_NEWTON_MAX_ITER):
        l2 = lam * lam
        f = (l2 - (a + b)) * l2 - c * lam + e
        df = 4.0 * l2 * lam - 2.0 * (a + b) * lam - c
        if df == 0.0:  # double root (degenerate geometry): _eigvec rejects it
            break
        step = f / df
        lam -= step
        if abs(step) <= 1e-15 * abs(lam):
            break
    return lam


def _eigvec(s, z, sigma, lam, scale):
    """Unit column of adj(lam I - K) with the largest diagonal entry (sequential rotations).

    The adjugate of the symmetric M = lam I - K by Laplace expansion over 2x2 minors of rows
    (0, 1) and (2, 3); the column is then the matching row."""
    a00, a01, a02, a03 = lam + sigma - s[0][0], -s[0][1], -s[0][2], -z[0]
    a11, a12, a13 = lam + sigma - s[1][1], -s[1][2], -z[1]
    a22, a23 = lam + sigma - s[2][2], -z[2]
    a33 = lam - sigma
    s0 = a00 * a11 - a01 * a01
    s1 = a00 * a12 - a01 * a02
    s2 = a00 * a13 - a01 * a03
    s3 = a01 * a12 - a11 * a02
    s4 = a01 * a13 - a11 * a03
    s5 = a02 * a13 - a12 * a03
    c0 = a02 * a13 - a03 * a12
    c1 = a02 * a23 - a03 * a22
    c2 = a02 * a33 - a03 * a23
    c3 = a12 * a23 - a13 * a22
    c4 = a12 * a33 - a13 * a23
    c5 = a22 * a33 - a23 * a23
    d = (a11 * c5 - a12 * c4 + a13 * c3, a00 * c5 - a02 * c2 + a03 * c1,
         a03 * s4 - a13 * s2 + a33 * s0, a02 * s3 - a12 * s1 + a22 * s0)
    k = max(range(4), key=d.__getitem__)
    # d[k] = prod_(j != max)(lam - lam_j) q_k^2 >= (eigenvalue gaps) / 4: near zero when
    # lambda_max is (nearly) double, i.e. the vectors are (nearly) parallel or only one is given
    if not d[k] > _MIN_ADJ * scale * scale * scale:
        raise ValueError("QUEST: the vectors do not determine an attitude")
    if k == 0:
        col = (d[0], -a01 * c5 + a02 * c4 - a03 * c3, a13 * s5 - a23 * s4 + a33 * s3,
               -a12 * s5 + a22 * s4 - a23 * s3)
    elif k == 1:
        col = (-a01 * c5 + a12 * c2 - a13 * c1, d[1], -a03 * s5 + a23 * s2 - a33 * s1,
               a02 * s5 - a22 * s2 + a23 * s1)
    elif k == 2:
        col = (a01 * c4 - a11 * c2 + a13 * c0, -a00 * c4 + a01 * c2 - a03 * c0, d[2],
               -a02 * s4 + a12 * s2 - a23 * s0)
    else:
        col = (-a01 * c3 + a11 * c1 - a12 * c0, a00 * c3 - a01 * c1 + a02 * c0,
               -a03 * s3 + a13 * s1 - a23 * s0, d[3])
    n = math.sqrt(col[0] * col[0] + col[1] * col[1] + col[2] * col[2] + col[3] * col[3])
    return (col[0] / n, col[1] / n, col[2] / n, col[3] / n)


def _rayleigh(s, z, sigma, q):
    """q^T K q."""
    e = q[:3]
    return rot.dot(e, rot.mv(s, e)) + sigma * (q[3] * q[3] - rot.dot(e, e)) + 2.0 * q[3] * rot.dot(z, e)


def quest(b_list, r_list, weights):
    """q_BR (scalar last, eta >= 0) minimising Wahba's loss sum w_i |b_i - C(q) r_i|^2 / 2."""
    s, z, sigma = davenport_k(b_list, r_list, weights)
    w_sum = float(sum(weights))
    if not w_sum > 0.0:
        raise ValueError(f"QUEST: the weights must have a positive sum, got {weights!r}")
    lam = _lambda_max(s, z, sigma, w_sum)
    q = _eigvec(s, z, sigma, lam, w_sum)
    # Rayleigh quotients: each squares the relative eigenvector error (lambda error / gap)
    for _ in range(_RAYLEIGH_STEPS):
        q = _eigvec(s, z, sigma, _rayleigh(s, z, sigma, q), w_sum)
    return rot.qpositive(q)
