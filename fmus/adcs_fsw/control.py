"""Control laws of the flight software (seed 001 §4 and §6) and the wheel-torque allocation.

Conventions: body torque u_B is the torque the controller wants on the spacecraft body;
a wheel's motor torque tau_k (dh_k/dt = tau_k) acts on the body as -tau_k a_k, so the body
torque of the wheel set is -A tau with A = [a_1 ... a_n] (3 x n). The magnetorquer torque
on the body is m x B. Everything is plain floats and tuples (hot path, see rotation.py).

Laws (equation numbers of seed 001):
- B-dot, eqs. 31-32: Bdot ~ (B(t) - B(t - dt)) / dt, m = -kd Bdot / |B|. Bdot/|B| has the
  unit 1/s, so kd is in A.m2.s (seed value 5).
- Magnetic PD, eq. 30 with the PD of eq. 25: u = -kp theta - kd w, then the dipole whose
  torque m x B is the part of u perpendicular to B, m = B x u / |B|^2 ((B x u) x B = |B|^2 u
  - (u.B) B). The seed prints m = B x u / |B| (its torque is |B| u_perp): kept as an option.
  Off inside a dead zone on the principal error angle (seed: 5 deg).
- Safe-mode pointing (not in the seed): the same eq. 30 dipole on the quaternion error
  theta = 2 sign(eta) eps (attitude_error) with small gains (wn below the orbit rate, see the
  README), and the residual dipole estimated from the gyro (ResidualDipoleEstimator) and
  cancelled.
- Wheel PID, eq. 25: u_k = -kp theta_k - ki sum_{i<=k} theta_i dt - kd w_k, with
  conditional-integration anti-windup and a clamped integral.
- Momentum dumping (not in the seed): m = k (h x B) / |B|^2 gives m x B = -k h_perp, a torque
  that removes the stored wheel momentum h while the PID holds the attitude (the wheels take
  up the magnetic torque, dh/dt = -k h_perp). Note the order h x B: B x h would pump momentum.
Every dipole is limited per axis by scaling the whole vector (its direction is kept); B-dot
and the magnetic PD may instead clip each axis on its own (seed 001: -m_max < m_i < m_max),
which keeps every component's sign, so -m.Bdot (the rate of kinetic-energy loss of B-dot) is
larger: saturated, it is the bang-bang B-dot, the largest loss the per-axis limits allow.
"""
from __future__ import annotations

import math

import numpy as np

from ..common import rotation as rot

ZERO3 = (0.0, 0.0, 0.0)


def clip_vector(v, limits):
    """v scaled by the largest factor <= 1 that puts every |v_i| within limits_i."""
    s = 1.0
    for x, lim in zip(v, limits):
        ax = x if x >= 0.0 else -x
        if ax > lim and lim / ax < s:
            s = lim / ax
    return v if s == 1.0 else tuple([s * x for x in v])


def clip_axes(v, limits):
    """Each component of v clipped to +-limits_i on its own (the direction may change)."""
    return tuple(lim if x > lim else -lim if x < -lim else x for x, lim in zip(v, limits))


def bdot_dipole(B, B_prev, dt, gain, m_max, per_axis=False, bias=ZERO3):
    """Eqs. 31-32: m = -kd (B - B_prev) / (dt |B|) plus a constant dipole `bias` (e.g. the
    one cancelling the residual dipole), clipped (per axis if per_axis, else scaled). B in T,
    dt in s, m in A.m2."""
    nb = rot.norm(B)
    if nb == 0.0 or dt <= 0.0:
        return clip_axes(bias, m_max) if per_axis else clip_vector(bias, m_max)
    k = -gain / (dt * nb)
    m = ((B[0] - B_prev[0]) * k + bias[0], (B[1] - B_prev[1]) * k + bias[1],
         (B[2] - B_prev[2]) * k + bias[2])
    return clip_axes(m, m_max) if per_axis else clip_vector(m, m_max)


def torque_to_dipole(u, B, projection, m_max, per_axis=False):
    """Dipole producing the part of u perpendicular to B: B x u / |B|^2 (projection 0) or the
    seed's B x u / |B| (projection 1), clipped (per axis if per_axis, else scaled)."""
    b2 = rot.dot(B, B)
    if b2 == 0.0:
        return ZERO3
    d = b2 if projection == 0 else math.sqrt(b2)
    c = rot.cross(B, u)
    m = (c[0] / d, c[1] / d, c[2] / d)
    return clip_axes(m, m_max) if per_axis else clip_vector(m, m_max)


def mag_pd_dipole(theta, error_angle, w, B, kp, kd, deadzone, projection, m_max, per_axis=False,
                  bias=ZERO3):
    """Safe/acquisition pointing (eq. 30): u = -kp theta - kd w turned into a dipole, plus a
    constant dipole `bias` (the integral compensating the residual dipole, DipoleIntegral),
    clipped; u is zero while the principal error angle is inside the dead zone. Returns
    (m, unclipped PD dipole)."""
    if error_angle < deadzone:
        u = ZERO3
    else:
        u = (-kp * theta[0] - kd * w[0], -kp * theta[1] - kd * w[1], -kp * theta[2] - kd * w[2])
    m_pd = torque_to_dipole(u, B, projection, _NO_LIMIT)
    m = (m_pd[0] + bias[0], m_pd[1] + bias[1], m_pd[2] + bias[2])
    return (clip_axes(m, m_max) if per_axis else clip_vector(m, m_max)), m_pd


_NO_LIMIT = (math.inf,) * 3


def attitude_error(q):
    """theta = 2 sign(eta) eps of the error quaternion q: the rotation vector to first order
    and, unlike Euler angles, continuous up to 180 deg (the PD of Lovera and Astolfi)."""
    s = 2.0 if q[3] >= 0.0 else -2.0
    return (s * q[0], s * q[1], s * q[2])


class ResidualDipoleEstimator:
    """Least squares of the spacecraft's residual dipole m_res (constant in body axes) from the
    gyro. Over a block of n cycles Euler's equation (seed eq. 7, wheels not driven in
    ACQUISITION) integrates to
        J (w_end - w_start) - sum_i (m_i x B_i - w_i x (J w_i + h_i)) P = m_res x S,  S = sum_i B_i P
    (m_i, B_i, h_i: dipole commanded, field measured and wheel momentum on cycle i, held to the
    next), i.e. y = -[S x] m_res, whose normal equations accumulate M += |S|^2 I - S S^T and
    c += S x y, both first multiplied by `forget` per block (old blocks fade). A block with a
    rate component above `rate_max` is dropped: there the gyroscopic term and a gyro-bias
    estimate still converging outweigh the residual torque (5e-7 N.m). The part of m_res along
    a field direction that never turns is unobservable and harmless; a small ridge keeps it at
    zero. A block of 60 s makes the gyro's endpoint noise (5 deg/h) 1/14 of the residual
    torque's impulse."""

    def __init__(self, J, period, block_cycles, min_blocks, forget, rate_max):
        self.J, self.P, self.n, self.min_blocks, self.forget = J, period, block_cycles, min_blocks, forget
        self.rate_max = rate_max
        self.M = [[0.0] * 3 for _ in range(3)]
        self.c = [0.0] * 3
        self.blocks = 0
        self.estimate = ZERO3
        self.reset()

    def reset(self):
        """Start a new block on the next sample (the rate history was interrupted): update()
        then sets the block's start, count and sums afresh. Cheap, as the flight software calls
        it on every cycle it does not feed the estimator."""
        self.w0 = None

    def update(self, w, m, B, h):
        """w: rate measured this cycle; m, B, h: dipole commanded, field measured and wheel
        momentum (body axes) this cycle."""
        if self.w0 is not None and self.count == self.n:
            if self.calm:
                self._accumulate(rot.sub(rot.mv(self.J, rot.sub(w, self.w0)), self.tau), self.S)
            self.w0 = None
        if self.w0 is None:
            self.w0, self.count, self.tau, self.S, self.calm = w, 0, ZERO3, ZERO3, True
        self.calm = self.calm and max(abs(w[0]), abs(w[1]), abs(w[2])) <= self.rate_max
        P = self.P
        g = rot.sub(rot.cross(m, B), rot.cross(w, rot.add(rot.mv(self.J, w), h)))
        self.tau = (self.tau[0] + g[0] * P, self.tau[1] + g[1] * P, self.tau[2] + g[2] * P)
        self.S = (self.S[0] + B[0] * P, self.S[1] + B[1] * P, self.S[2] + B[2] * P)
        self.count += 1
        return self.estimate

    def _accumulate(self, y, S):
        s2 = rot.dot(S, S)
        M, c, f = self.M, self.c, self.forget
        for i in range(3):
            for j in range(3):
                M[i][j] = f * M[i][j] + (s2 if i == j else 0.0) - S[i] * S[j]
        sy = rot.cross(S, y)
        for i in range(3):
            c[i] = f * c[i] + sy[i]
        self.blocks += 1
        if self.blocks >= self.min_blocks:
            ridge = 1e-4 * (M[0][0] + M[1][1] + M[2][2]) / 3.0
            A = tuple(tuple(M[i][j] + (ridge if i == j else 0.0) for j in range(3)) for i in range(3))
            self.estimate = rot.mv(rot.inv3(A), tuple(c))


class DipoleIntegral:
    """Integral action of the magnetic PD in dipole space: b <- b + k dt m_pd, each axis
    clamped to +-limit. A residual dipole m_res (constant in body axes) makes the torque
    m_res x B, which a PD alone holds only with a standing error (kp theta ~ |m_res| |B|);
    the PD dipole needed to cancel it is -m_res projected normal to B, and as B turns in the
    body over an orbit those projections span 3-D, so b converges to -m_res and the PD
    error to zero (rate k, 1/s)."""

    def __init__(self, gain: float, limits):
        self.k = gain
        self.lim = tuple(limits)
        self.b = ZERO3

    def update(self, m_pd, dt):
        k = self.k * dt
        self.b = tuple(max(-l, min(l, x + k * y)) for x, y, l in zip(self.b, m_pd, self.lim))
        return self.b


def dump_dipole(h_B, B, gain, m_max):
    """m = k (h x B) / |B|^2: its torque m x B = -k h_perp unloads the wheels."""
    (hx, hy, hz), (bx, by, bz) = h_B, B
    b2 = bx * bx + by * by + bz * bz
    if b2 == 0.0:
        return ZERO3
    k = gain / b2
    return clip_vector(((hy * bz - hz * by) * k, (hz * bx - hx * bz) * k, (hx * by - hy * bx) * k), m_max)


class MomentumDumping:
    """Hysteresis on the largest wheel-momentum fraction |h_k| / h_max_k: dumping starts above
    `threshold` and stops below threshold / 2."""

    def __init__(self, threshold: float):
        self.on_level = threshold
        self.off_level = 0.5 * threshold
        self.active = False

    def reset(self):
        self.active = False

    def update(self, fraction: float) -> bool:
        if self.active:
            self.active = fraction >= self.off_level
        else:
            self.active = fraction > self.on_level
        return self.active


class Pid:
    """Eq. 25 per axis, u_k = -kp theta_k - ki I_k - kd w_k with I_k = I_(k-1) + theta_k dt.

    Anti-windup: while the command saturates an actuator, an axis integrates only if that
    reduces |I| (conditional integration); I is clamped to |ki I_j| <= u_int_max, so the
    integral alone never asks for more than the actuator limit.
    """

    def __init__(self, kp: float, ki: float, kd: float, u_int_max: float):
        self.kp, self.ki, self.kd = kp, ki, kd
        self.i_max = u_int_max / ki if ki > 0.0 else 0.0
        self.integral = ZERO3

    def reset(self):
        self.integral = ZERO3

    def _law(self, theta, w, i):
        kp, ki, kd = self.kp, self.ki, self.kd
        return (-kp * theta[0] - ki * i[0] - kd * w[0],
                -kp * theta[1] - ki * i[1] - kd * w[1],
                -kp * theta[2] - ki * i[2] - kd * w[2])

    def command(self, theta, w, dt, saturates=None):
        """u_k for the error theta (rad) and rate w (rad/s); `saturates(u) -> bool` tells
        whether the actuators can deliver u (None: never saturated)."""
        old = self.integral
        lim = self.i_max
        clamp = rot.clamp
        new = (clamp(old[0] + theta[0] * dt, lim), clamp(old[1] + theta[1] * dt, lim),
               clamp(old[2] + theta[2] * dt, lim))
        u = self._law(theta, w, new)
        if saturates is not None and saturates(u):
            new = tuple([n if abs(n) < abs(o) else o for n, o in zip(new, old)])
            u = self._law(theta, w, new)
        self.integral = new
        return u


class WheelAllocator:
    """Body torque -> wheel motor torques, tau = -pinv(A_active) u, scaled down as a whole so
    that every |tau_k| <= tau_max_k (the delivered torque keeps the commanded direction).
    With three orthogonal wheels on the body axes this is tau = -u projected on the axes."""

    def __init__(self, axes, torque_max, n_wheels: int, n_slots: int):
        self.axes = [tuple(a) for a in axes[:n_wheels]]
        self.tmax = tuple(torque_max[:n_wheels])
        self.n, self.slots = n_wheels, n_slots
        self._cache: dict[tuple[bool, ...], tuple] = {}
        self._last = (None, None, ())   # (u, active, raw(u, active))

    def rows(self, active: tuple[bool, ...]):
        """Rows of -pinv(A) for the active wheels (zero rows for the others), cached."""
        rows = self._cache.get(active)
        if rows is None:
            idx = [k for k in range(self.n) if active[k]]
            rows = [ZERO3] * self.n
            if idx:
                a = np.array([self.axes[k] for k in idx], dtype=float).T  # 3 x m
                p = -np.linalg.pinv(a)  # m x 3
                for r, k in enumerate(idx):
                    rows[k] = tuple(float(x) for x in p[r])
            rows = tuple(rows)
            self._cache[active] = rows
        return rows

    def rank(self, active: tuple[bool, ...]) -> int:
        idx = [k for k in range(self.n) if active[k]]
        if not idx:
            return 0
        return int(np.linalg.matrix_rank(np.array([self.axes[k] for k in idx], dtype=float)))

    def raw(self, u, active):
        """-pinv(A_active) u; the last result is kept, as allocate() usually asks for the u
        that saturates() has just been asked about."""
        if u is self._last[0] and active is self._last[1]:
            return self._last[2]
        ux, uy, uz = u
        tau = tuple([r[0] * ux + r[1] * uy + r[2] * uz for r in self.rows(active)])
        self._last = (u, active, tau)
        return tau

    def saturates(self, u, active) -> bool:
        for t, m in zip(self.raw(u, active), self.tmax):
            if abs(t) > m:
                return True
        return False

    def allocate(self, u, active):
        """(tau for all slots, saturated flag)."""
        tau = self.raw(u, active)
        saturated = self.saturates(u, active)
        if saturated:
            tau = clip_vector(tau, self.tmax)
        return tuple(tau) + (0.0,) * (self.slots - self.n), saturated

    def body_torque(self, tau):
        """Torque the wheel motor torques put on the body, -A tau."""
        t = ZERO3
        for a, x in zip(self.axes, tau):
            t = (t[0] - a[0] * x, t[1] - a[1] * x, t[2] - a[2] * x)
        return t


def wheel_momentum(axes, wheel_J, w_wheel, n_wheels: int):
    """(h_B = sum_k a_k J_k w_k, [h_k = J_k w_k]) from the tachometer speeds."""
    hx = hy = hz = 0.0
    hk = []
    for k in range(n_wheels):
        h = wheel_J[k] * w_wheel[k]
        a = axes[k]
        hx += a[0] * h
        hy += a[1] * h
        hz += a[2] * h
        hk.append(h)
    return (hx, hy, hz), hk
