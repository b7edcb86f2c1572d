"""Quaternions, direction-cosine matrices and Euler angles: the project's one rotation convention.

Convention (seed 001, Shuster): q = (e1, e2, e3, eta), scalar LAST, unit norm.
``q_BA`` is the attitude of frame B relative to frame A; its matrix C_BA = dcm(q_BA)
maps components: v_B = C_BA @ v_A (a passive, frame rotation). Seed 001 eq. 3:

    C(q) = (eta^2 - e.e) I + 2 e e^T - 2 eta [e x]

Composition follows the same order as matrices: C(qmul(q, p)) = C(q) C(p), so
q_CA = qmul(q_CB, q_BA). Kinematics (seed 001 eq. 5): q_dot = 1/2 Omega(w) q with w the
rate of B relative to A in B axes.

Euler angles: a sequence (i, j, k) of axes means C = R_k(t3) R_j(t2) R_i(t1), with R_n(t)
the elementary frame rotation about axis n. Seed 001's "1-2-3" is (1, 2, 3); seed 000's
x-y-x (A = Rx(alpha) Ry(beta) Rx(gamma), v_LVLH = A v_sat) is C_sat,LVLH = R1(gamma) R2(beta)
R1(alpha), i.e. sequence (1, 2, 1) with angles (alpha, beta, gamma).

Everything works on plain tuples of floats: these functions run inside the FMUs' per-step
hot path, where numpy's per-call overhead on 3-vectors costs more than the arithmetic.
"""
from __future__ import annotations

import math

Vec = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Mat = tuple[Vec, Vec, Vec]

IDENTITY_Q: Quat = (0.0, 0.0, 0.0, 1.0)

# Euler sequences accepted by the parameter selectors: the 12 proper and Tait-Bryan ones,
# written as three-digit integers (123 = 1-2-3) so that an FMI Integer parameter carries them.
EULER_SEQUENCES = (123, 132, 213, 231, 312, 321, 121, 131, 212, 232, 313, 323)


# ---------------------------------------------------------------- 3-vectors and 3x3 matrices
def dot(a: Vec, b: Vec) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a: Vec) -> float:
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def clamp(x: float, limit: float) -> float:
    """max(-limit, min(limit, x)), signed zeros included, without the builtins' call cost."""
    x = x if x < limit else limit
    return x if x > -limit else -limit


def unit(a: Vec) -> Vec:
    n = norm(a)
    return (a[0] / n, a[1] / n, a[2] / n)


def scale(k: float, a: Vec) -> Vec:
    return (k * a[0], k * a[1], k * a[2])


def add(a: Vec, b: Vec) -> Vec:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a: Vec, b: Vec) -> Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def mv(m: Mat, v: Vec) -> Vec:
    """m @ v."""
    return (m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2])


def mtv(m: Mat, v: Vec) -> Vec:
    """m.T @ v."""
    return (m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
            m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
            m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2])


def mm(a: Mat, b: Mat) -> Mat:
    """a @ b."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = b
    return ((a00 * b00 + a01 * b10 + a02 * b20, a00 * b01 + a01 * b11 + a02 * b21,
             a00 * b02 + a01 * b12 + a02 * b22),
            (a10 * b00 + a11 * b10 + a12 * b20, a10 * b01 + a11 * b11 + a12 * b21,
             a10 * b02 + a11 * b12 + a12 * b22),
            (a20 * b00 + a21 * b10 + a22 * b20, a20 * b01 + a21 * b11 + a22 * b21,
             a20 * b02 + a21 * b12 + a22 * b22))


def transpose(m: Mat) -> Mat:
    return ((m[0][0], m[1][0], m[2][0]), (m[0][1], m[1][1], m[2][1]), (m[0][2], m[1][2], m[2][2]))


def inv3(m: Mat) -> Mat:
    """Inverse of a 3x3 matrix by cofactors (raises ZeroDivisionError when singular)."""
    (a, b, c), (d, e, f), (g, h, i) = m
    co = ((e * i - f * h, -(d * i - f * g), d * h - e * g),
          (-(b * i - c * h), a * i - c * g, -(a * h - b * g)),
          (b * f - c * e, -(a * f - c * d), a * e - b * d))
    det = a * co[0][0] + b * co[0][1] + c * co[0][2]
    return tuple(tuple(co[j][i] / det for j in range(3)) for i in range(3))


def frame_from_rows(x: Vec, y: Vec, z: Vec) -> Mat:
    """C_FA whose rows are frame F's axes expressed in A: v_F = C_FA v_A."""
    return (x, y, z)


# ---------------------------------------------------------------- quaternions
def qnorm(q: Quat) -> float:
    return math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])


def qnormalize(q: Quat) -> Quat:
    n = qnorm(q)
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def qconj(q: Quat) -> Quat:
    """Inverse of a unit quaternion: q_AB from q_BA."""
    return (-q[0], -q[1], -q[2], q[3])


def qmul(q: Quat, p: Quat) -> Quat:
    """Shuster's product, ordered like matrices: dcm(qmul(q, p)) = dcm(q) @ dcm(p)."""
    q1, q2, q3, q4 = q
    p1, p2, p3, p4 = p
    return (q4 * p1 + p4 * q1 - (q2 * p3 - q3 * p2),
            q4 * p2 + p4 * q2 - (q3 * p1 - q1 * p3),
            q4 * p3 + p4 * q3 - (q1 * p2 - q2 * p1),
            q4 * p4 - (q1 * p1 + q2 * p2 + q3 * p3))


def qpositive(q: Quat) -> Quat:
    """The same rotation with a non-negative scalar part (q and -q are one attitude)."""
    return q if q[3] >= 0.0 else (-q[0], -q[1], -q[2], -q[3])


def dcm(q: Quat) -> Mat:
    """C(q), seed 001 eq. 3."""
    e1, e2, e3, n = q
    return ((n * n + e1 * e1 - e2 * e2 - e3 * e3, 2.0 * (e1 * e2 + n * e3), 2.0 * (e1 * e3 - n * e2)),
            (2.0 * (e1 * e2 - n * e3), n * n - e1 * e1 + e2 * e2 - e3 * e3, 2.0 * (e2 * e3 + n * e1)),
            (2.0 * (e1 * e3 + n * e2), 2.0 * (e2 * e3 - n * e1), n * n - e1 * e1 - e2 * e2 + e3 * e3))


def rotate(q: Quat, v: Vec) -> Vec:
    """dcm(q) @ v without forming the matrix: v_B from v_A for q = q_BA."""
    e1, e2, e3, n = q
    x, y, z = v
    return ((n * n + e1 * e1 - e2 * e2 - e3 * e3) * x + 2.0 * (e1 * e2 + n * e3) * y
            + 2.0 * (e1 * e3 - n * e2) * z,
            2.0 * (e1 * e2 - n * e3) * x + (n * n - e1 * e1 + e2 * e2 - e3 * e3) * y
            + 2.0 * (e2 * e3 + n * e1) * z,
            2.0 * (e1 * e3 + n * e2) * x + 2.0 * (e2 * e3 - n * e1) * y
            + (n * n - e1 * e1 - e2 * e2 + e3 * e3) * z)


def quat_from_dcm(c: Mat) -> Quat:
    """Inverse of dcm(), by Shepperd's method (numerically safe for every attitude)."""
    (c00, c01, c02), (c10, c11, c12), (c20, c21, c22) = c
    tr = c00 + c11 + c22
    # the largest of c00, c11, c22, tr (the first of equal ones) picks the component solved for
    k, big = 0, c00
    if c11 > big:
        k, big = 1, c11
    if c22 > big:
        k, big = 2, c22
    if tr > big:
        k = 3
    if k == 3:
        q4 = 0.5 * math.sqrt(max(0.0, 1.0 + tr))
        f = 0.25 / q4
        q1, q2, q3 = (c12 - c21) * f, (c20 - c02) * f, (c01 - c10) * f
    elif k == 0:
        q1 = 0.5 * math.sqrt(max(0.0, 1.0 + 2.0 * c00 - tr))
        f = 0.25 / q1
        q2, q3, q4 = (c01 + c10) * f, (c02 + c20) * f, (c12 - c21) * f
    elif k == 1:
        q2 = 0.5 * math.sqrt(max(0.0, 1.0 + 2.0 * c11 - tr))
        f = 0.25 / q2
        q1, q3, q4 = (c01 + c10) * f, (c12 + c21) * f, (c20 - c02) * f
    else:
        q3 = 0.5 * math.sqrt(max(0.0, 1.0 + 2.0 * c22 - tr))
        f = 0.25 / q3
        q1, q2, q4 = (c02 + c20) * f, (c12 + c21) * f, (c01 - c10) * f
    # qpositive(qnormalize(q)), written out
    n = math.sqrt(q1 * q1 + q2 * q2 + q3 * q3 + q4 * q4)
    q1, q2, q3, q4 = q1 / n, q2 / n, q3 / n, q4 / n
    return (q1, q2, q3, q4) if q4 >= 0.0 else (-q1, -q2, -q3, -q4)


def quat_from_axis_angle(axis: Vec, angle: float) -> Quat:
    """Frame rotation by `angle` (rad) about the unit `axis`: q = (a sin(angle/2), cos(angle/2))."""
    s = math.sin(0.5 * angle)
    a = unit(axis)
    return (a[0] * s, a[1] * s, a[2] * s, math.cos(0.5 * angle))


def rotation_angle(q: Quat) -> float:
    """Principal angle of the rotation q, in [0, pi] rad."""
    v = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2])
    return 2.0 * math.atan2(v, abs(q[3]))


def qdot(q: Quat, w: Vec) -> Quat:
    """Kinematics, seed 001 eq. 5: q_dot = 1/2 Omega(w) q, Omega = [[-[w x], w], [-w^T, 0]]."""
    e1, e2, e3, n = q
    wx, wy, wz = w
    return (0.5 * (wz * e2 - wy * e3 + wx * n),
            0.5 * (-wz * e1 + wx * e3 + wy * n),
            0.5 * (wy * e1 - wx * e2 + wz * n),
            -0.5 * (wx * e1 + wy * e2 + wz * e3))


# ---------------------------------------------------------------- Euler angles
def elementary(axis: int, angle: float) -> Mat:
    """R_axis(angle): frame rotation about body axis 1, 2 or 3."""
    c, s = math.cos(angle), math.sin(angle)
    if axis == 1:
        return ((1.0, 0.0, 0.0), (0.0, c, s), (0.0, -s, c))
    if axis == 2:
        return ((c, 0.0, -s), (0.0, 1.0, 0.0), (s, 0.0, c))
    if axis == 3:
        return ((c, s, 0.0), (-s, c, 0.0), (0.0, 0.0, 1.0))
    raise ValueError(f"axis must be 1, 2 or 3, got {axis}")


def _axes(seq: int) -> tuple[int, int, int]:
    if seq not in EULER_SEQUENCES:
        raise ValueError(f"unknown Euler sequence {seq}; valid: {', '.join(map(str, EULER_SEQUENCES))}")
    return seq // 100, (seq // 10) % 10, seq % 10


def _euler_indices(seq: int):
    """(Tait-Bryan?, a, b, c, sgn) for euler_from_dcm: a, b the first two axes (0-based); c the
    third axis (Tait-Bryan) or the one not in the sequence (proper); sgn +1 for cyclic order."""
    i, j, k = _axes(seq)
    a, b = i - 1, j - 1
    return i != k, a, b, (k - 1 if i != k else 3 - a - b), (1.0 if (b - a) % 3 == 1 else -1.0)


_EULER_INDICES = {seq: _euler_indices(seq) for seq in EULER_SEQUENCES}   # per call: hot path


def dcm_from_euler(seq: int, angles: Vec) -> Mat:
    """C = R_k(t3) R_j(t2) R_i(t1) for seq = ijk, angles (t1, t2, t3) in rad."""
    i, j, k = _axes(seq)
    return mm(elementary(k, angles[2]), mm(elementary(j, angles[1]), elementary(i, angles[0])))


def euler_from_dcm(seq: int, c: Mat) -> Vec:
    """Inverse of dcm_from_euler. Angles t1, t3 in (-pi, pi]; t2 in [-pi/2, pi/2] for
    Tait-Bryan sequences, [0, pi] for proper ones. At the singularity t3 is set to 0."""
    tait_bryan, a, b, kk, sgn = _EULER_INDICES.get(seq) or _euler_indices(seq)  # the latter raises
    # sqrt(x^2 + y^2) rather than math.hypot (Python's own algorithm): the two agree to an ulp
    # for direction cosines, and the compiled kernels (fmus/common/kernels.py) can give its bits
    if tait_bryan:  # e.g. 1-2-3; sgn = +1 for cyclic (123, 231, 312)
        x, y = c[kk][b], c[kk][kk]
        c2 = math.sqrt(x * x + y * y)  # atan2 keeps t2 exact next to the singularity
        t2 = math.atan2(sgn * c[kk][a], c2)
        if c2 > 1e-15:
            t1 = math.atan2(-sgn * c[kk][b], c[kk][kk])
            t3 = math.atan2(-sgn * c[b][a], c[a][a])
        else:  # gimbal lock: only t1 +- t3 is defined; put it all in t1
            t3 = 0.0
            t1 = math.atan2(sgn * c[b][kk], c[b][b])
        return (t1, t2, t3)
    # proper, e.g. 1-2-1 or 3-1-3: the third axis index o is the one not in the sequence
    o = kk
    x, y = c[a][b], c[a][o]
    s2 = math.sqrt(x * x + y * y)
    t2 = math.atan2(s2, c[a][a])
    if s2 > 1e-15:
        t1 = math.atan2(c[a][b], -sgn * c[a][o])
        t3 = math.atan2(c[b][a], sgn * c[o][a])
    else:
        t3 = 0.0
        t1 = math.atan2(sgn * c[b][o], c[b][b])
    return (t1, t2, t3)


def quat_from_euler(seq: int, angles: Vec) -> Quat:
    return quat_from_dcm(dcm_from_euler(seq, angles))


def euler_from_quat(seq: int, q: Quat) -> Vec:
    return euler_from_dcm(seq, dcm(q))
