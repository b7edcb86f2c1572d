"""Attitude control of a spacecraft with reaction wheels on body x and y only (seed 000's
Goliat; CONASAT after a z-wheel failure): large manoeuvres by principal-axis slews, then
fine pointing.

Frames: T is the target frame (LVLH for Goliat), possibly rotating; q_BT, w_BT_B are the
body attitude and rate relative to it. Output: the torque wanted ON THE BODY about body x
and y, (Tx, Ty), each within +-torque_max (the assembler commands tau_w = -T).

Method. Seed 000 eq. 2 writes the attitude as C_BT = R1(gamma) R2(beta) R1(alpha) (x-y-x,
sequence 121). Left-multiplying by a rotation about a BODY axis peels one factor off:
R1(-gamma) C_BT = R2(beta) R1(alpha), then R2(-beta), then R1(-alpha) gives C_BT = 1. So
three rest-to-rest slews, x by -gamma, y by -beta, x by -alpha, take any attitude to the
target. The y-x-y decomposition C_BT = R2(c) R1(b) R2(a) works the same way with the axes
swapped, and each proper-Euler sequence has two branches, (t1, t2, t3) and
(t1 + pi, -t2, t3 + pi). A small error mostly about z (which no single actuated axis
reaches) has a cheaper plan, the commutator loop x s, y r, x -s, y -r (net rotation
~ -+ s r about z, s ~ sqrt(psi)), closed by two small x, y slews. The planner takes the
quickest candidate. The decomposition is read from the DCM (rotation.euler_from_dcm),
never from the Euler-angle rates, so beta = 0 or pi is harmless: there the whole rotation
is one x slew (beta = 0) or a y slew of pi plus one x slew (beta = pi).

Why it converges. (1) A slew about x (or y) is a rotation about a principal axis (J_B must
be diagonal): with no gyroscopic coupling the motion stays single-axis, so the actuated
axis alone carries it. (2) Gyroscopic coupling needs stored momentum: at rest relative to
the target the total momentum is H = J w_TI, and the target (LVLH) turns about its own y
axis, which is fixed in inertial space, so H stays consistent with the target motion;
only the inertia asymmetry leaves a part of H off that axis, which makes a body z rate
relative to the target of at most (Jz - Jx) / (2 Jz) * n (Goliat: 0.9 % of the orbit rate,
5e-4 deg/s). (3) Each slew is a discrete-time bang-(coast)-bang profile: the acceleration
is constant over whole control periods, so under zero-order hold it is exactly realisable,
and it uses accel_fraction of the torque limit, leaving the rest for feedback. (4) A PD on
the x and y components of the error w.r.t. the moving reference attitude, plus the
profile's mean acceleration over the period as feedforward, tracks the profile; the
unactuated z component is only fed by products of small tracking errors and the slew rate.
(5) After the slews a PD holds x and y on the target; there the z error has no restoring
torque and drifts only at the rate of (2); once settled, an error above replan_deg gets a
new plan (for a z error, the commutator loop: 0.2 deg takes ~8 s with 3.4 deg excursions).
A slew whose tracking error exceeds abort_deg (an unmodelled disturbance) falls back to
rate damping and a new plan. Time budget (Goliat, accel_fraction 0.8): a slew of pi about
x takes 2 sqrt(pi Jx / (0.8 Tmax)) = 14.7 s (14.8 s in whole periods), so no plan exceeds
45 s; the seed-000 Table 1 cases take 24.5 and 27.1 s.

What the wheels cannot do: remove a total momentum component along the target z axis
(it forces a body z rate at the target). That needs an external torque; fine_pointing_z
gives the z torque demand for magnetorquers (CONASAT) and magnetic_z_leak_xy the x-y torque
their dipole also makes, for the wheels to cancel.

Every per-call path uses plain floats (see rotation.py); planning (rare) may cost more.
"""
from __future__ import annotations

import math

from ..common import rotation as rot
from ..common.interface import ParameterError

DAMP, SLEW, FINE = 0, 1, 2
PHASE_NAMES = ("DAMP", "SLEW", "FINE")
_AXIS_SEQ = {0: 121, 1: 212}  # decomposition -> Euler sequence; slew axes x,y,x or y,x,y
_MIN_SLEW = 1e-6  # rad: a smaller slew is skipped (it would only cost control periods)


def slew_profile(angle: float, accel_max: float, rate_max: float, h: float):
    """Discrete-time rest-to-rest profile for a rotation `angle` (rad): constant
    acceleration for n_acc periods of h, coast n_coast periods, constant deceleration
    n_acc periods. Returns (n_acc, n_coast, accel) with |accel| <= accel_max and peak rate
    <= rate_max; the signed accel carries the direction."""
    th = abs(angle)
    n_acc = max(1, math.ceil(math.sqrt(th / accel_max) / h - 1e-9))
    n_coast = 0
    if th / (n_acc * h) > rate_max:  # the peak rate a * n_acc * h would exceed rate_max
        n_acc = max(1, math.ceil(rate_max / (accel_max * h) - 1e-9))
        n_coast = max(0, math.ceil(th / (rate_max * h) - n_acc - 1e-9))
    a = th / (n_acc * (n_acc + n_coast) * h * h)
    return n_acc, n_coast, math.copysign(a, angle)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _elementary_q(axis: int, angle: float):
    s, c = math.sin(0.5 * angle), math.cos(0.5 * angle)
    return (s, 0.0, 0.0, c) if axis == 0 else (0.0, s, 0.0, c)


def _apply(slews, q_BT):
    """q_BT after the body slews [(axis, angle)] in order: C <- R_axis(angle) C each."""
    for axis, angle in slews:
        q_BT = rot.qmul(_elementary_q(axis, angle), q_BT)
    return q_BT


def fine_pointing_xy(q_BT, w_BT_B, kp_xy, kd_xy, torque_max_xy):
    """Steady-state PD on body x and y (wheels): T_i = -kp_i dtheta_i - kd_i w_i, with
    dtheta = 2 sign(eta) eps the small error rotation of B w.r.t. T, clipped per axis."""
    s = 2.0 if q_BT[3] >= 0.0 else -2.0
    tx = -kp_xy[0] * s * q_BT[0] - kd_xy[0] * w_BT_B[0]
    ty = -kp_xy[1] * s * q_BT[1] - kd_xy[1] * w_BT_B[1]
    mx, my = torque_max_xy
    return (mx if tx > mx else -mx if tx < -mx else tx,
            my if ty > my else -my if ty < -my else ty)


def fine_pointing_z(q_BT, w_BT_B, kp_z, kd_z):
    """Desired body z torque for a magnetically assisted third axis (CONASAT with its z
    wheel failed): u_z = -kp_z dtheta_z - kd_z w_z. The assembler makes it with
    m = B x u / |B|^2, u = (0, 0, u_z): only the part of u normal to B is produced, so the
    axis is controllable on average over an orbit as B turns, not at every instant."""
    s = 2.0 if q_BT[3] >= 0.0 else -2.0
    return -kp_z * s * q_BT[2] - kd_z * w_BT_B[2]


def magnetic_z_leak_xy(u_z: float, B_B):
    """x and y torque of the dipole m = B x (0, 0, u_z) / |B|^2: m x B = u - (u.b) b with
    b = B/|B|, so the leak is -u_z b_z (b_x, b_y); the wheels should subtract it."""
    b2 = B_B[0] * B_B[0] + B_B[1] * B_B[1] + B_B[2] * B_B[2]
    k = -u_z * B_B[2] / b2
    return (k * B_B[0], k * B_B[1])


def magnetic_assist_dipole(u_z: float, d_xy, B_B, m_max):
    """Dipole for the magnetically assisted third axis (wheels on x and y only), z first.

    Torque m x B is any vector normal to B (m = B x T / |B|^2 gives exactly T for T . B = 0).
    With b = B/|B|: the z demand u_z is projected on that plane, T_z = u_z (e_z - b_z b)
    (its z part u_z (1 - b_z^2): z is controllable on average as B turns); the x-y demand
    d_xy (wheel-momentum dumping, made by the wheels' cancelling the magnetic x-y torque) is
    projected on v = b x e_z = (b_y, -b_x, 0), the one direction normal to both B and z, so
    dumping never disturbs z. Limits: the z dipole is scaled into m_max (direction kept),
    then the largest share alpha <= 1 of the dumping dipole that still fits is added.
    Returns the dipole (A.m2); its torque is rotation.cross(m, B_B)."""
    bx, by, bz = B_B
    b2 = bx * bx + by * by + bz * bz
    if b2 == 0.0:
        return (0.0, 0.0, 0.0)
    # z part: m_z = B x (0, 0, u_z) / |B|^2
    k = u_z / b2
    m1 = (by * k, -bx * k, 0.0)
    s = 1.0
    for x, lim in zip(m1, m_max):
        if abs(x) * s > lim:
            s = lim / abs(x)
    m1 = (m1[0] * s, m1[1] * s, 0.0)
    # dumping part: T_d = (d . v) v / |v|^2 with v = (b_y, -b_x, 0) |B|; m_d = B x T_d / |B|^2
    v2 = bx * bx + by * by
    if v2 <= 1e-12 * b2:
        return m1
    c = (d_xy[0] * by - d_xy[1] * bx) / (v2 * b2)       # T_d = c (b_y, -b_x, 0) |B|^2 / |B|^2
    m2 = (bz * bx * c, bz * by * c, -v2 * c)           # B x (c B_y, -c B_x, 0) / |B|^2
    alpha = 1.0
    for a, d, lim in zip(m1, m2, m_max):
        if d > 0.0:
            alpha = min(alpha, (lim - a) / d)
        elif d < 0.0:
            alpha = min(alpha, (-lim - a) / d)
    alpha = max(alpha, 0.0)
    return (m1[0] + alpha * m2[0], m1[1] + alpha * m2[1], m1[2] + alpha * m2[2])


class TwoAxisController:
    """Slew planner + tracking PD + fine pointing for wheels on body x and y.

    J_B: inertia (3x3, principal axes = body axes); torque_max_xy: body torque limit on x
    and y (scalar or pair, N.m); dt: control period (s), the zero-order-hold interval the
    profiles are built on. bandwidth (rad/s) and damping set the PD (kp = J wn^2,
    kd = 2 zeta J wn); accel_fraction of the torque limit is given to the profiles;
    rate_max caps slew rates (e.g. wheel momentum limit / J); replan_deg: total error above
    which a settled FINE phase plans a correction; settle_time: time in FINE before that
    check; abort_deg: slew tracking error that triggers DAMP + replan; rest_rate (rad/s):
    x-y rate below which DAMP hands over to planning.
    """

    def __init__(self, J_B, torque_max_xy, dt: float = 0.1, *, accel_fraction: float = 0.8,
                 rate_max: float = math.inf, bandwidth: float = 1.5, damping: float = 0.9,
                 replan_deg: float = 0.2, settle_time: float = 3.0, abort_deg: float = 10.0,
                 rest_rate: float = 1e-3):
        J = tuple(tuple(float(x) for x in row) for row in J_B)
        diag = (J[0][0], J[1][1], J[2][2])
        off = max(abs(J[i][j]) for i in range(3) for j in range(3) if i != j)
        if min(diag) <= 0.0 or off > 1e-9 * max(diag):
            raise ParameterError("J_B", J, "diagonal (body axes principal) with positive diagonal")
        tm = (float(torque_max_xy),) * 2 if isinstance(torque_max_xy, (int, float)) \
            else tuple(float(x) for x in torque_max_xy)
        if len(tm) != 2 or min(tm) <= 0.0:
            raise ParameterError("torque_max_xy", tm, "> 0 N.m (scalar or pair)")
        if not dt > 0.0:
            raise ParameterError("dt", dt, "> 0 s")
        for name, v, ok, rng in (
                ("accel_fraction", accel_fraction, 0.0 < accel_fraction < 1.0, "(0, 1)"),
                ("rate_max", rate_max, rate_max > 0.0, "> 0 rad/s"),
                ("bandwidth", bandwidth, 0.0 < bandwidth * dt < 0.5, f"(0, {0.5 / dt:g}) rad/s"),
                ("damping", damping, 0.3 <= damping <= 2.0, "[0.3, 2]"),
                ("replan_deg", replan_deg, replan_deg > 0.0, "> 0 deg"),
                ("settle_time", settle_time, settle_time >= 0.0, ">= 0 s"),
                ("abort_deg", abort_deg, 0.0 < abort_deg <= 90.0, "(0, 90] deg"),
                ("rest_rate", rest_rate, rest_rate > 0.0, "> 0 rad/s")):
            if not ok:
                raise ParameterError(name, v, rng)
        self.J = diag
        self.torque_max = tm
        self.h = float(dt)
        self.accel_max = (accel_fraction * tm[0] / diag[0], accel_fraction * tm[1] / diag[1])
        self.rate_max = float(rate_max)
        self.kp = (diag[0] * bandwidth ** 2, diag[1] * bandwidth ** 2)
        self.kd = (2.0 * damping * bandwidth * diag[0], 2.0 * damping * bandwidth * diag[1])
        self._wn2, self._2zwn = bandwidth ** 2, 2.0 * damping * bandwidth
        self.replan = math.radians(replan_deg)
        self.settle_time = float(settle_time)
        self._abort2 = (2.0 * math.sin(0.5 * math.radians(abort_deg))) ** 2  # on |2 eps|^2
        self.rest_rate = float(rest_rate)
        self.phase = DAMP
        self.plans = 0  # plans made since reset (1 = no correction needed)
        self.plan: list = []  # [(axis, angle, t_start, n_acc, n_coast, accel, q_start)]
        self.plan_end = 0.0  # time the current plan's last slew ends

    # ------------------------------------------------------------------ planning
    def _slew_time(self, axis: int, angle: float) -> float:
        if abs(angle) < _MIN_SLEW:
            return 0.0
        n_acc, n_coast, _ = slew_profile(angle, self.accel_max[axis], self.rate_max, self.h)
        return (2 * n_acc + n_coast) * self.h

    def decompose(self, q_BT):
        """The quickest slew sequence to the target: [(axis, angle)], axis 0 = x, 1 = y.
        Candidates: the four three-slew Euler decompositions and, for an error that is
        mostly about z, the four-slew loop of _z_loop."""
        c = rot.dcm(q_BT)
        candidates = []
        for first in (0, 1):
            t1, t2, t3 = rot.euler_from_dcm(_AXIS_SEQ[first], c)
            other = 1 - first
            for a1, a2, a3 in ((t1, t2, t3), (_wrap(t1 + math.pi), -t2, _wrap(t3 + math.pi))):
                # C = R_f(a3) R_o(a2) R_f(a1): undo a3 about f, then a2 about o, then a1 about f
                candidates.append([(first, -a3), (other, -a2), (first, -a1)])
        q = rot.qpositive(q_BT)
        if math.hypot(q[0], q[1]) < 0.25 * abs(q[2]) and abs(q[2]) < 0.5:
            loop = self._z_loop(2.0 * q[2])
            r = rot.qpositive(_apply(loop, q))  # third-order x, y remainder: two more slews
            candidates.append(loop + [(0, -2.0 * r[0]), (1, -2.0 * r[1])])
        # euler_from_dcm sets t3 = 0 within ~1e-6 rad of its singularity, leaving up to
        # ~1e-6 rad undone; the z loop leaves ~psi^3: rank by time among those leaving
        # < 1e-3 rad (then cleared by the fine PD or the next correction)
        def rank(seq):
            left = rot.rotation_angle(_apply(seq, q))
            return (left > 1e-3, sum(self._slew_time(ax, an) for ax, an in seq))

        best = min(candidates, key=rank)
        return [(ax, an) for ax, an in best if abs(an) >= _MIN_SLEW]

    @staticmethod
    def _z_loop(dz: float):
        """Slews x by s, y by r, x by -s, y by -r: their product is a rotation of about
        -+ s r about z (the commutator of two principal-axis rotations; the x and y parts
        are third order, the z error left is fourth order). |s| = |r| is solved so that
        the z rotation is -dz, undoing a z error dz that no single axis can reach."""
        def rot_z(s, r):
            m = _apply(((0, s), (1, r), (0, -s), (1, -r)), rot.IDENTITY_Q)
            return 2.0 * m[2] / m[3]  # ~ the z rotation angle (small)

        s = math.sqrt(abs(dz))
        r = s if rot_z(s, s) * dz < 0.0 else -s
        for _ in range(2):  # rot_z ~ s r: rescale both to hit -dz
            k = math.sqrt(abs(dz / rot_z(s, r)))
            s, r = k * s, k * r
        return [(0, s), (1, r), (0, -s), (1, -r)]

    def _make_plan(self, t: float, q_BT) -> None:
        plan, tk, q = [], t, rot.qpositive(q_BT)
        for axis, angle in self.decompose(q):
            n_acc, n_coast, a = slew_profile(angle, self.accel_max[axis], self.rate_max, self.h)
            plan.append((axis, angle, tk, n_acc, n_coast, a, q))
            tk += (2 * n_acc + n_coast) * self.h
            q = rot.qmul(_elementary_q(axis, angle), q)
        self.plan = plan
        self.plans += 1
        self.plan_end = tk
        if plan:
            self._enter_slew(0)
        else:
            self._enter_fine(t)

    def _enter_slew(self, k: int) -> None:
        self.phase = SLEW
        self._k = k
        axis, _, t0, n_acc, n_coast, a, q = self.plan[k]
        self._axis, self._t0, self._a, self._q0 = axis, t0, a, q
        self._T1 = n_acc * self.h
        self._T2 = (n_acc + n_coast) * self.h
        self._Tf = (2 * n_acc + n_coast) * self.h
        self._wc = a * self._T1
        self._thf = a * self._T1 * self._T2  # = the slew angle

    def _enter_fine(self, t: float) -> None:
        self.phase = FINE
        self._t_fine = t

    # ------------------------------------------------------------------ public
    def reset(self, t: float, q_BT, w_BT_B) -> None:
        """Start a manoeuvre from the current state: plan at once if at rest, else damp."""
        self.plans = 0
        self.plan = []
        if math.hypot(w_BT_B[0], w_BT_B[1]) < self.rest_rate:
            self._make_plan(t, q_BT)
        else:
            self.phase = DAMP

    def _profile(self, tau: float):
        """(angle, rate) of the current slew profile at time tau after its start."""
        a = self._a
        if tau <= 0.0:
            return 0.0, 0.0
        if tau < self._T1:
            return 0.5 * a * tau * tau, a * tau
        if tau < self._T2:
            return self._wc * (tau - 0.5 * self._T1), self._wc
        if tau < self._Tf:
            d = self._Tf - tau
            return self._thf - 0.5 * a * d * d, a * d
        return self._thf, 0.0

    def command(self, t: float, q_BT, w_BT_B):
        """Body torque (Tx, Ty) in N.m for the period starting at t."""
        if self.phase == SLEW:
            tau = t - self._t0
            if tau >= self._Tf - 0.5 * self.h:
                if self._k + 1 < len(self.plan):
                    self._enter_slew(self._k + 1)
                    tau = t - self._t0
                else:
                    self._enter_fine(t)
                    return self._fine(t, q_BT, w_BT_B)
            return self._track(tau, q_BT, w_BT_B)
        if self.phase == FINE:
            return self._fine(t, q_BT, w_BT_B)
        # DAMP: null the x-y rate, then plan from wherever the body is
        if math.hypot(w_BT_B[0], w_BT_B[1]) < self.rest_rate:
            self._make_plan(t, q_BT)
            return self.command(t, q_BT, w_BT_B)
        return self._clip(-self.kd[0] * w_BT_B[0], -self.kd[1] * w_BT_B[1])

    def _clip(self, tx: float, ty: float):
        mx, my = self.torque_max
        return (mx if tx > mx else -mx if tx < -mx else tx,
                my if ty > my else -my if ty < -my else ty)

    def _fine(self, t: float, q_BT, w_BT_B):
        if t - self._t_fine >= self.settle_time \
                and w_BT_B[0] * w_BT_B[0] + w_BT_B[1] * w_BT_B[1] + w_BT_B[2] * w_BT_B[2] \
                < self.rest_rate * self.rest_rate \
                and rot.rotation_angle(q_BT) > self.replan:
            self._make_plan(t, q_BT)
            if self.phase == SLEW:
                return self._track(0.0, q_BT, w_BT_B)
        return fine_pointing_xy(q_BT, w_BT_B, self.kp, self.kd, self.torque_max)

    def _track(self, tau: float, q_BT, w_BT_B):
        """Feedforward of the profile's mean acceleration over [tau, tau + h) plus a PD on
        the x, y error of the body w.r.t. the reference attitude R(tau) = R_axis(theta) Q0."""
        h = self.h
        th, w = self._profile(tau)
        _, w1 = self._profile(tau + h)
        ff = (w1 - w) / h
        s, c = math.sin(0.5 * th), math.cos(0.5 * th)
        p1, p2, p3, p4 = self._q0
        # q_RT = e (x) q0 with e = (s, 0, 0, c) or (0, s, 0, c): Shuster's product, sparse
        if self._axis == 0:
            r1, r2, r3, r4 = c * p1 + p4 * s, c * p2 + s * p3, c * p3 - s * p2, c * p4 - s * p1
        else:
            r1, r2, r3, r4 = c * p1 - s * p3, c * p2 + p4 * s, c * p3 + s * p1, c * p4 - s * p2
        # q_BR = q_BT (x) conj(q_RT): error rotation of the body w.r.t. the reference
        q1, q2, q3, q4 = q_BT
        e1 = -q4 * r1 + r4 * q1 + (q2 * r3 - q3 * r2)
        e2 = -q4 * r2 + r4 * q2 + (q3 * r1 - q1 * r3)
        e3 = -q4 * r3 + r4 * q3 + (q1 * r2 - q2 * r1)
        e4 = q4 * r4 + (q1 * r1 + q2 * r2 + q3 * r3)
        sg = 2.0 if e4 >= 0.0 else -2.0
        d1, d2, d3 = sg * e1, sg * e2, sg * e3
        if d1 * d1 + d2 * d2 + d3 * d3 > self._abort2:
            self.phase = DAMP
            return self._clip(-self.kd[0] * w_BT_B[0], -self.kd[1] * w_BT_B[1])
        # w_BR = w_BT - C_BR w e_axis, C_BR ~ 1 - [d x]
        wn2, zw = self._wn2, self._2zwn
        if self._axis == 0:
            ex = w_BT_B[0] - w
            ey = w_BT_B[1] + d3 * w
            tx = self.J[0] * (ff - wn2 * d1 - zw * ex)
            ty = self.J[1] * (-wn2 * d2 - zw * ey)
        else:
            ex = w_BT_B[0] - d3 * w
            ey = w_BT_B[1] - w
            tx = self.J[0] * (-wn2 * d1 - zw * ex)
            ty = self.J[1] * (ff - wn2 * d2 - zw * ey)
        return self._clip(tx, ty)
