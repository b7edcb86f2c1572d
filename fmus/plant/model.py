"""The plant's model core: parameters -> state; step(t, h, inputs) -> outputs (no FMI here).

Equations: dynamics.py (attitude, wheels, orbit, torques) and wheels.py (wheel torque laws);
frames, orbit, field and sun come from fmus.common. See README.md for the full statement.

Per communication step [t, t + h] (inputs held):
  * the step is cut into n = ceil(h / integrator_step) equal RK4 sub-steps;
  * wheel motor torques and Coulomb friction are set at the start of each sub-step;
  * B_I, the sun, the illumination and the air density are evaluated once, at the step's
    end (for the outputs) and held, in inertial axes, over the next step; attitude-dependent
    torques rotate the held B_I with the attitude of each RK4 stage.
"""
from __future__ import annotations

import math

from ..common import atmosphere, frames, geomagnetic, orbit, shadow, sun, timescales
from ..common import rotation as rot
from ..common.interface import FmuError, ParameterError
from . import dynamics as dyn
from . import wheels as whl
from .interface import MAX_WHEELS

_DEG = math.pi / 180.0
_RPM = 2.0 * math.pi / 60.0
_FRAMES = (0, 1, 2)  # orbit frame, inertial, LVLH
_FLATTENING = 1.0 / 298.257223563  # WGS-84
# LVLH relative to the orbit frame is a fixed relabelling (frames.py): x_L = y_O, y_L = -z_O,
# z_L = -x_O; q_BL = q_BO (x) q_OL.
_Q_OL = rot.qconj(rot.quat_from_dcm(((0.0, 1.0, 0.0), (0.0, 0.0, -1.0), (-1.0, 0.0, 0.0))))


class PlantModel:
    def __init__(self, params: dict, t0: float, inputs: dict):
        p = params
        J = _inertia(p["J_B"])
        n, axes = _wheel_axes(p)
        for name, strict in (("wheel_J", True), ("wheel_torque_max", False), ("wheel_h_max", True),
                             ("wheel_viscous", False), ("wheel_coulomb", False)):
            if any(x < 0.0 or (strict and x == 0.0) for x in p[name][:n]):
                raise ParameterError(name, p[name], f"{'>' if strict else '>='} 0 for each of the first {n} wheels")
        self.wJ = tuple(p["wheel_J"][:n])
        self.tau_max = tuple(p["wheel_torque_max"][:n])
        self.h_max = tuple(p["wheel_h_max"][:n])
        self.coulomb = tuple(p["wheel_coulomb"][:n])
        if any(abs(h0) > hm for h0, hm in zip(p["wheel_h0"], self.h_max)):
            raise ParameterError("wheel_h0", p["wheel_h0"], "|h0| <= wheel_h_max for each wheel")
        Jp = tuple(tuple(J[r][c] - sum(jw * a[r] * a[c] for a, jw in zip(axes, self.wJ)) for c in range(3))
                   for r in range(3))
        if not _positive_definite(Jp):
            raise ParameterError("wheel_J", p["wheel_J"], "small enough that J_B - sum Jw a a^T "
                                 "(the body without the rotors' spin inertia) stays positive definite")
        if any(x < 0.0 for x in p["mtq_dipole_max"]):
            raise ParameterError("mtq_dipole_max", p["mtq_dipole_max"], ">= 0 per axis")
        self.mtq_max = tuple(p["mtq_dipole_max"])
        for name in ("aero_area", "aero_cd"):
            if p[name] < 0.0:
                raise ParameterError(name, p[name], ">= 0")
        if not p["integrator_step"] > 0.0:
            raise ParameterError("integrator_step", p["integrator_step"], "> 0 s")
        self.dt_max = p["integrator_step"]
        if rot.norm(p["nadir_axis_B"]) == 0.0:
            raise ParameterError("nadir_axis_B", p["nadir_axis_B"], "a non-zero vector")
        self.nadir_axis = rot.unit(p["nadir_axis_B"])

        self.jd0 = _epoch(p["epoch_utc"])
        r0, v0 = _initial_orbit(p)
        self.field = _field_model(p["field_model"], p["igrf_degree"])
        q_BI = _initial_attitude(p, r0, v0)

        self.m_res = tuple(p["m_residual_B"]) if p["residual_dipole_on"] else (0.0, 0.0, 0.0)
        self.aero_k = 0.5 * p["aero_cd"] * p["aero_area"] if p["aero_on"] else 0.0
        self.cfg = dyn.Config(J, Jp, list(zip(axes, self.wJ, p["wheel_viscous"][:n])),
                              bool(p["gravity_gradient_on"]), bool(p["aero_on"]),
                              bool(p["aero_corotating"]), p["aero_cp_B"], bool(p["j2_on"]))
        # impulse response of each rotor for the Coulomb stick (wheels.stick)
        Jpi = rot.inv3(Jp)
        self.stick = tuple((rot.mv(Jpi, a), 1.0 / (1.0 / jw + rot.dot(a, rot.mv(Jpi, a))))
                           for a, jw in zip(axes, self.wJ))
        self.has_coulomb = any(self.coulomb)

        w0 = tuple(x * _RPM for x in p["w0_BI_B_rpm"])
        self.y = [*q_BI, *w0, *r0, *v0, *(float(x) for x in p["wheel_h0"][:n])]
        self.t0 = self.t = float(t0)
        self.n = n
        self.tau_avg = tuple(whl.motor_torque(inputs["tau_w_cmd"][i], inputs["wheel_failed"][i], self.tau_max[i],
                                              self.y[dyn.N_BASE + i], self.h_max[i], self.dt_max) for i in range(n))
        self._environment()
        self.m_B = self._dipole(inputs["m_cmd_B"])

    # ---------------------------------------------------------------- stepping
    def step(self, t: float, h: float, inputs: dict) -> dict:
        if abs(t - self.t) > 1e-9 * max(1.0, abs(t)):
            raise FmuError(f"doStep at t = {t!r} s but the plant's state is at t = {self.t!r} s")
        if not h > 0.0:
            raise FmuError(f"communication step size {h!r} s must be > 0")
        n_sub = max(1, math.ceil(h / self.dt_max - 1e-9))
        dt = h / n_sub
        self.m_B = m_B = self._dipole(inputs["m_cmd_B"])
        mr = self.m_res
        m_tot = (m_B[0] + mr[0], m_B[1] + mr[1], m_B[2] + mr[2])
        cfg, n = self.cfg, self.n
        acc = [0.0] * n
        y = self.y
        cmd, failed = inputs["tau_w_cmd"], inputs["wheel_failed"]
        limits = tuple(zip(range(dyn.N_BASE, dyn.N_BASE + n), cmd, failed, self.tau_max, self.h_max))
        for _ in range(n_sub):
            tau_m = [whl.motor_torque(c, f, tm, y[k], hm, dt) for k, c, f, tm, hm in limits]
            if self.has_coulomb:
                om0 = [dyn.wheel_speed(y, cfg, i) for i in range(n)]
                tau_w = [tm + whl.coulomb_torque(o, tm, c) for tm, o, c in zip(tau_m, om0, self.coulomb)]
            else:
                tau_w = tau_m
            y = dyn.rk4(y, dt, cfg, dyn.Held(self.B_I, m_tot, self.rho_k, tau_w))
            if self.has_coulomb:
                for i in range(n):
                    c = self.coulomb[i]
                    if c:
                        om1 = dyn.wheel_speed(y, cfg, i)
                        if whl.sticks(om0[i], om1, tau_m[i], c):
                            whl.stick(y, i, dyn.N_BASE, om1, *self.stick[i])
            for i in range(n):
                acc[i] += tau_m[i]
        self.y = y
        self.tau_avg = tuple(a / n_sub for a in acc)
        self.t = t + h
        self._environment()
        return self.outputs()

    def _dipole(self, m_cmd):
        return tuple(max(-mx, min(mx, m)) for m, mx in zip(m_cmd, self.mtq_max))

    def _environment(self):
        """Field, sun, shadow and density at the current time and position (held over the
        next step)."""
        jd = self.jd0 + (self.t - self.t0) / timescales.SECONDS_PER_DAY
        r = tuple(self.y[7:10])
        try:
            self.B_I = self.field.field_I(r, jd)
        except ValueError as err:  # the run has left the field model's time range
            raise FmuError(f"geomagnetic field at t = {self.t!r} s: {err}") from None
        r_sun = sun.sun_position_I(jd)
        self.sun_I = rot.unit(rot.sub(r_sun, r))
        self.illum = shadow.illumination(r, r_sun)
        self.rho_k = self.aero_k * atmosphere.density(_altitude(r)) if self.aero_k else 0.0

    # ---------------------------------------------------------------- outputs
    def outputs(self) -> dict:
        y, cfg, n = self.y, self.cfg, self.n
        q = tuple(y[0:4])
        w = tuple(y[4:7])
        r = tuple(y[7:10])
        v = tuple(y[10:13])
        C = rot.dcm(q)
        B_B = rot.mv(C, self.B_I)
        pad = (0.0,) * (MAX_WHEELS - n)
        H_B = dyn.momentum_B(y, cfg)
        q_BO = rot.qpositive(rot.qmul(q, rot.qconj(rot.quat_from_dcm(frames.orbit_frame(r, v)))))
        q_BL = rot.qpositive(rot.qmul(q_BO, _Q_OL))
        w_OI_O = _orbit_frame_rate(r, v, cfg.j2_on)
        nadir_B = rot.scale(-1.0, rot.mv(C, rot.unit(r)))
        a = self.nadir_axis
        return {
            "q_BI": q, "w_BI_B": w, "r_I": r, "v_I": v, "B_B": B_B,
            "sun_B": rot.mv(C, self.sun_I), "illumination": self.illum,
            "w_wheel": tuple(dyn.wheel_speed(y, cfg, i) for i in range(n)) + pad,
            "h_wheel": tuple(y[dyn.N_BASE:dyn.N_BASE + n]) + pad,
            "tau_wheel": self.tau_avg + pad,
            "m_B": self.m_B, "tau_mtq_B": rot.cross(self.m_B, B_B),
            "tau_dist_B": dyn.external_torque(tuple(x for row in C for x in row), r, v, cfg,
                                              self.B_I, self.m_res, self.rho_k),
            "H_I": rot.mtv(C, H_B), "E_kin": dyn.kinetic_energy(y, cfg),
            "q_BO": q_BO, "euler123_BO": rot.euler_from_quat(123, q_BO),
            "w_BO_B": rot.sub(w, rot.rotate(q_BO, w_OI_O)),
            "q_BL": q_BL, "euler121_BL": rot.euler_from_quat(121, q_BL),
            "nadir_angle": math.atan2(rot.norm(rot.cross(a, nadir_B)), rot.dot(a, nadir_B)),
        }


def _wheel_axes(p):
    n = p["n_wheels"]
    if not 0 <= n <= MAX_WHEELS:
        raise ParameterError("n_wheels", n, f"0 to {MAX_WHEELS}")
    rows = p["wheel_axis_B"][:n]
    if any(rot.norm(a) == 0.0 for a in rows):
        raise ParameterError("wheel_axis_B", p["wheel_axis_B"], f"a non-zero axis in each of the first {n} rows")
    return n, [rot.unit(a) for a in rows]


def _epoch(text):
    try:
        jd = timescales.jd_from_iso(text)
    except (ValueError, TypeError):
        raise ParameterError("epoch_utc", text, "an ISO 8601 UTC time 'YYYY-MM-DDTHH:MM:SS[.fff]Z'") from None
    if not geomagnetic.YEAR_MIN <= timescales.decimal_year(jd) <= geomagnetic.YEAR_MAX:
        raise ParameterError("epoch_utc", text, f"a date within the geomagnetic model's range "
                             f"{geomagnetic.YEAR_MIN:.0f} to {geomagnetic.YEAR_MAX:.0f}")
    return jd


def _initial_orbit(p):
    a, e, inc = p["orbit_a"], p["orbit_e"], p["orbit_i_deg"]
    if not 0.0 <= e < 1.0:
        raise ParameterError("orbit_e", e, "0 <= e < 1")
    if a <= 0.0 or a * (1.0 - e) <= orbit.R_EARTH:
        raise ParameterError("orbit_a", a, f"a (1 - e) > R_EARTH = {orbit.R_EARTH:.0f} m "
                             f"(perigee above the Earth's surface; e = {e:g})")
    if not 0.0 <= inc <= 180.0:
        raise ParameterError("orbit_i_deg", inc, "0 to 180 deg")
    return orbit.elements_to_rv(a, e, inc * _DEG, p["orbit_raan_deg"] * _DEG,
                                p["orbit_argp_deg"] * _DEG, p["orbit_nu_deg"] * _DEG)


def _field_model(kind, degree):
    if kind not in (0, 1):
        raise ParameterError("field_model", kind, "0 (IGRF) or 1 (tilted dipole)")
    if not 1 <= degree <= geomagnetic.MAX_DEGREE:
        raise ParameterError("igrf_degree", degree, f"1 to {geomagnetic.MAX_DEGREE}")
    return geomagnetic.FieldModel(kind, degree)


def _initial_attitude(p, r0, v0):
    """q_BI from att0_frame, att0_euler_seq and att0_euler_deg (or q0) at the initial orbit state."""
    frame = p["att0_frame"]
    if frame not in _FRAMES:
        raise ParameterError("att0_frame", frame, "0 (orbit frame), 1 (inertial) or 2 (LVLH)")
    seq = p["att0_euler_seq"]
    if seq == 0:
        q0 = tuple(p["q0"])
        if rot.qnorm(q0) == 0.0:
            raise ParameterError("q0", q0, "a non-zero quaternion (it is normalised)")
        q_BA = rot.qnormalize(q0)
    elif seq in rot.EULER_SEQUENCES:
        q_BA = rot.quat_from_euler(seq, tuple(x * _DEG for x in p["att0_euler_deg"]))
    else:
        raise ParameterError("att0_euler_seq", seq, "0 (use q0) or one of " + ", ".join(map(str, rot.EULER_SEQUENCES)))
    if frame == 1:
        return q_BA
    C_AI = frames.orbit_frame(r0, v0) if frame == 0 else frames.lvlh_frame(r0, v0)
    return rot.qmul(q_BA, rot.quat_from_dcm(C_AI))


def _orbit_frame_rate(r, v, j2_on):
    """w_OI_O, the rate of seed 001's orbit frame (x = r/|r|, z = h/|h|) in O axes:
    (|r| (a . z) / |h|, 0, |h| / |r|^2), with a the gravitational acceleration (J2 tilts the
    orbit plane about x)."""
    h = rot.cross(r, v)
    hn = rot.norm(h)
    rn = rot.norm(r)
    acc = orbit.gravity_accel(r, j2_on)
    return (rn * rot.dot(acc, h) / (hn * hn), 0.0, hn / (rn * rn))


def _altitude(r) -> float:
    """Height above the WGS-84 ellipsoid, to first order in the flattening f: |r| - R (1 - f
    sin^2 phi) with phi the geocentric latitude (error of order f^2 R ~ 100 m, i.e. ~0.1 % in
    the density at 600 km, far below the exponential model's own error)."""
    rn = rot.norm(r)
    s = r[2] / rn
    return rn - orbit.R_EARTH * (1.0 - _FLATTENING * s * s)


def _inertia(J):
    J = tuple(tuple(float(x) for x in row) for row in J)
    scale = max(abs(J[i][j]) for i in range(3) for j in range(3))
    if any(abs(J[i][j] - J[j][i]) > 1e-12 * scale for i in range(3) for j in range(3)):
        raise ParameterError("J_B", J, "a symmetric matrix (J_B[i,j] = J_B[j,i])")
    if not _positive_definite(J):
        raise ParameterError("J_B", J, "a positive-definite matrix (all leading minors > 0)")
    return J


def _positive_definite(J) -> bool:
    """Sylvester's criterion on a symmetric 3x3 matrix."""
    m1 = J[0][0]
    m2 = J[0][0] * J[1][1] - J[0][1] * J[1][0]
    m3 = (J[0][0] * (J[1][1] * J[2][2] - J[1][2] * J[2][1])
          - J[0][1] * (J[1][0] * J[2][2] - J[1][2] * J[2][0])
          + J[0][2] * (J[1][0] * J[2][1] - J[1][1] * J[2][0]))
    return m1 > 0.0 and m2 > 0.0 and m3 > 0.0
