"""The plant's model core: parameters -> state; step(t, h, inputs) -> outputs (no FMI here).

Equations: dynamics.py (attitude, wheels, torques), wheels.py (wheel torque laws),
environment_grid.py (orbit, field, sun and shadow on a fixed grid, interpolated); frames,
orbit, field and sun models come from fmus.common. See README.md for the full statement.

Time is counted in whole RK4 sub-steps from t0: t = t0 + N dt, dt = integrator_step. A
communication step h must be a whole number n of sub-steps; inputs are held over it. The
environment lives on its own grid of period env_period = m dt, computed ahead of the attitude.
Nothing depends on how the master groups the sub-steps into communication steps, so any
communication step that is a multiple of dt gives the same trajectory, bit for bit.
The sub-step loop, the outputs and (IGRF field) the grid's advance run in the compiled kernel
plant_kernel.c when it is there (kernel.py; the same bits as the Python below and of
environment_grid.py, which run otherwise).
Per sub-step:
  * wheel motor torques and Coulomb friction are set at its start;
  * the attitude takes one RK4 step, with the field, gravity-gradient and drag terms
    interpolated from the grid at the stage times (start, middle, end).
"""
from __future__ import annotations

import math

from ..common import frames, geomagnetic, kernels, orbit, shadow, timescales
from ..common import rotation as rot
from ..common.interface import FmuError, InputError, ParameterError
from . import dynamics as dyn
from . import wheels as whl
from .environment_grid import EnvironmentGrid
from .interface import MAX_WHEELS, PLANT
from .kernel import PlantKernel

_DEG = math.pi / 180.0
# the Earth's Hill sphere, a (m_E / 3 m_S)^(1/3) with a = 1 AU: 1.5e9 m
_HILL_RADIUS = 1.5e9
_RPM = 2.0 * math.pi / 60.0
_FRAMES = (0, 1, 2)  # orbit frame, inertial, LVLH
_MULTIPLE = 1e-9     # relative tolerance on "h is a whole number of sub-steps" (float rounding)
MAX_SUBSTEPS = 1_000_000  # per doStep: a bound on the work one call may do
# the grid's orbit RK4 step and interpolation interval: B_I is off by 1.9 nT at 10 s (T^2), the
# orbit by metres; beyond a minute the grid means nothing (and at 1e300 s it overflows)
_ENV_PERIOD_MAX = 60.0
# LVLH relative to the orbit frame is a fixed relabelling (frames.py): x_L = y_O, y_L = -z_O,
# z_L = -x_O; q_BL = q_BO (x) q_OL.
_Q_OL = rot.qconj(rot.quat_from_dcm(((0.0, 1.0, 0.0), (0.0, 0.0, -1.0), (-1.0, 0.0, 0.0))))


class PlantModel(kernels.KernelState):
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
        dt = p["integrator_step"]
        if not dt > 0.0:
            raise ParameterError("integrator_step", dt, "> 0 s")
        m = _whole_multiple(p["env_period"], dt) if p["env_period"] <= _ENV_PERIOD_MAX else None
        if m is None:
            raise ParameterError("env_period", p["env_period"],
                                 f"a whole multiple (1, 2, ...) of integrator_step = {dt:g} s, at most "
                                 f"{_ENV_PERIOD_MAX:g} s (the orbit's RK4 step and the interpolation interval)")
        self.dt, self.m = dt, m
        if rot.norm(p["nadir_axis_B"]) == 0.0:
            raise ParameterError("nadir_axis_B", p["nadir_axis_B"], "a non-zero vector")
        self.nadir_axis = rot.unit(p["nadir_axis_B"])

        jd0 = _epoch(p["epoch_utc"])
        r0, v0 = _initial_orbit(p)
        field = _field_model(p["field_model"], p["igrf_degree"])
        q_BI = _initial_attitude(p, r0, v0)

        self.m_res = tuple(p["m_residual_B"]) if p["residual_dipole_on"] else (0.0, 0.0, 0.0)
        aero_k = 0.5 * p["aero_cd"] * p["aero_area"] if p["aero_on"] else 0.0
        self.j2_on = bool(p["j2_on"])
        self.cfg = dyn.Config(J, Jp, list(zip(axes, self.wJ, p["wheel_viscous"][:n])),
                              bool(p["gravity_gradient_on"]), bool(aero_k), p["aero_cp_B"])
        self.grid = EnvironmentGrid(r0, v0, jd0, m * dt, m, field, self.j2_on, self.cfg.gg_on, aero_k,
                                    bool(p["aero_corotating"]))
        # impulse response of each rotor for the Coulomb stick (wheels.stick)
        Jpi = rot.inv3(Jp)
        self.stick = tuple(1.0 / (1.0 / jw + rot.dot(a, rot.mv(Jpi, a))) for a, jw in zip(axes, self.wJ))
        self.has_coulomb = any(self.coulomb)
        self.has_friction = self.has_coulomb or self.cfg.viscous

        w0 = tuple(x * _RPM for x in p["w0_BI_B_rpm"])
        self.y = dyn.initial_state(q_BI, w0, [float(x) for x in p["wheel_h0"][:n]], self.cfg)
        self.t0 = self.t = float(t0)
        self.N = 0                    # sub-steps done: t = t0 + N dt
        self.e = self.grid.p0.env     # the torques' environment at t
        self.n = n
        self.pad = (0.0,) * (MAX_WHEELS - n)     # the unused wheels' outputs
        self.tau_avg = tuple(whl.motor_torque(inputs["tau_w_cmd"][i], inputs["wheel_failed"][i], self.tau_max[i],
                                              self.y[dyn.N_BASE + i], self.h_max[i], dt) for i in range(n))
        self.m_B = self._dipole(inputs["m_cmd_B"])
        self.kernel = self._bind_kernel()

    def _bind_kernel(self):
        return PlantKernel.load(self, _Q_OL)

    # ---------------------------------------------------------------- stepping
    def step(self, t: float, h: float, inputs: dict) -> dict:
        self.step_state(t, h, inputs)
        return self.outputs()

    def step_state(self, t: float, h: float, inputs: dict):
        """Advance the state from t to t + h with the inputs held."""
        if abs(t - self.t) > 1e-9 * max(1.0, abs(t)):
            raise FmuError(f"doStep at t = {t!r} s but the plant's state is at t = {self.t!r} s")
        dt = self.dt
        n_sub = _whole_multiple(h, dt)
        if n_sub is None or n_sub > MAX_SUBSTEPS:
            raise InputError("communication step size", h, f"a whole multiple (1 to {MAX_SUBSTEPS}) of the "
                             f"RK4 sub-step integrator_step = {dt:g} s")
        self.m_B = m_B = self._dipole(inputs["m_cmd_B"])
        if self.kernel is not None:
            finite, self.N = self.kernel.step(self.grid, m_B, inputs["tau_w_cmd"], inputs["wheel_failed"], n_sub)
            if not finite:
                self._diverged(t)
            self.t = self.t0 + self.N * dt
            return
        mr = self.m_res
        m_tot = (m_B[0] + mr[0], m_B[1] + mr[1], m_B[2] + mr[2])
        cfg, n, grid, m, has_coulomb = self.cfg, self.n, self.grid, self.m, self.has_coulomb
        y, N, e = self.y, self.N, self.e
        cmd, failed = inputs["tau_w_cmd"], inputs["wheel_failed"]
        tau = self._motor_torques(y, cmd, failed)
        # Without friction a rotor's momentum changes by its motor torque alone; when no limit is
        # reached within the step, motor_torque gives the same torque at every sub-step.
        constant = not self.has_friction and self._within_limits(y, tau, n_sub * dt)
        acc = [0.0] * n
        tau_w = tau
        for _ in range(n_sub):
            j = N - grid.k * m
            if j == m:
                grid.advance()
                j = 0
            if not constant:
                tau = self._motor_torques(y, cmd, failed)
                for i in range(n):
                    acc[i] += tau[i]
                if has_coulomb:  # friction sign frozen at the sub-step's start
                    om0 = dyn.wheel_speeds(y, dyn.body_rate(y, cfg), cfg)
                    tau_w = [x + whl.coulomb_torque(o, x, c) for x, o, c in zip(tau, om0, self.coulomb)]
                else:
                    tau_w = tau
            e2 = grid.env(2 * j + 2)
            y = dyn.rk4(y, dt, cfg, tau_w, m_tot, e, grid.env(2 * j + 1), e2)
            e = e2
            N += 1
            if has_coulomb:
                self._stick(y, om0, tau)
        if not math.isfinite(sum(y)):  # diverged (e.g. a stiff friction or absurd rate): say so
            self._diverged(t)
        self.y, self.N, self.e = y, N, e
        self.tau_avg = tuple(tau) if constant else tuple([a / n_sub for a in acc])
        self.t = self.t0 + N * dt

    def _diverged(self, t):
        raise FmuError(f"parameter integrator_step = {self.dt!r} s is too large for this motion: the "
                       f"attitude integration diverged in the step from t = {t!r} s (reduce it, the "
                       "wheel friction wheel_viscous / wheel_coulomb or the initial rate w0_BI_B_rpm)")

    def _motor_torques(self, y, cmd, failed):
        """wheels.motor_torque of each wheel for the commands cmd at the state y."""
        dt, law = self.dt, whl.motor_torque
        return [law(c, f, tm, h, hm, dt)
                for c, f, tm, h, hm in zip(cmd, failed, self.tau_max, y[dyn.N_BASE:], self.h_max)]

    def _within_limits(self, y, tau, span):
        """True when the torques tau, held for `span` seconds, keep every |h| below h_max."""
        h_max = self.h_max
        for i in range(self.n):
            if not abs(y[dyn.N_BASE + i] + span * tau[i]) < h_max[i] * (1.0 - 1e-9):
                return False
        return True

    def _stick(self, y, om0, tau_m):
        """Stop the rotors that Coulomb friction brought to rest during the sub-step."""
        om1 = dyn.wheel_speeds(y, dyn.body_rate(y, self.cfg), self.cfg)
        for i, c in enumerate(self.coulomb):
            if c and whl.sticks(om0[i], om1[i], tau_m[i], c):
                whl.stick(y, i, dyn.N_BASE, om1[i], self.stick[i])

    def _dipole(self, m_cmd):
        (x, y, z), (mx, my, mz) = m_cmd, self.mtq_max
        return (rot.clamp(x, mx), rot.clamp(y, my), rot.clamp(z, mz))

    # ---------------------------------------------------------------- outputs
    def step_flat(self, t: float, h: float, inputs: dict) -> list:
        """step() with every output scalar in one list, in the interface's order: the FMU
        adapter's fast path (model_core.ModelCore._step)."""
        if self.kernel is None:
            return PLANT.flatten_outputs(self.step(t, h, inputs))
        self.step_state(t, h, inputs)
        return self.kernel.outputs()

    # ---------------------------------------------------------------- the fused loop
    # orchestration/fused_loop.c steps the kernel itself (plant_fused_step): these give it the
    # step, resolve what the step hands back, and bring the Python's bookkeeping up to date.
    def fused(self, h: float):
        """(C step, its context) for steps of h, or None (no kernel; a step step_state rejects)."""
        n_sub = _whole_multiple(h, self.dt)
        if self.kernel is None or n_sub is None or n_sub > MAX_SUBSTEPS:
            return None
        return self.kernel.fused(n_sub)

    def fused_resolve(self, rc: int, t: float, h: float, inputs):
        """plant_fused_step's rc 1: the grid's next interval (None: go on in C); rc 2: the
        divergence error of step_state. (`inputs()` would give the step's inputs.)"""
        if rc == 1:
            self.kernel.advance(self.grid)
            return None
        self.fused_sync()
        self._diverged(t)

    def fused_sync(self):
        """What step_state keeps in Python, after steps of the fused loop."""
        w = self.kernel.ws
        self.N, self.m_B = w.N, tuple(w.m_B)
        self.t = self.t0 + self.N * self.dt

    def outputs(self) -> dict:
        if self.kernel is not None:
            return PLANT.group_outputs(self.kernel.outputs())
        y, cfg, pad = self.y, self.cfg, self.pad
        r, v, B_I, r_sun = self.grid.state(2 * (self.N - self.grid.k * self.m))
        q = (y[0], y[1], y[2], y[3])
        w = dyn.body_rate(y, cfg)
        c = dyn.dcm_rows(*q)
        B_B = dyn.to_body(c, B_I)
        # C_BO = C_BI C_OI^T (9 floats): row i holds C_BI's row i in O axes
        C_OI = frames.orbit_frame(r, v)
        bo = _times_transpose(c, C_OI)
        a1, a2, a3, b1, b2, b3, c1, c2, c3 = bo
        C_BO = ((a1, a2, a3), (b1, b2, b3), (c1, c2, c3))
        q_BO = rot.quat_from_dcm(C_BO)
        # nadir angle of the axis a: nadir = -x_O, and x_O in B (z) is C_BO's first column
        ax, ay, az = self.nadir_axis
        zx, zy, zz = bo[0], bo[3], bo[6]
        nx, ny, nz = ay * zz - az * zy, az * zx - ax * zz, ax * zy - ay * zx      # a x z
        sx, sy, sz = r_sun[0] - r[0], r_sun[1] - r[1], r_sun[2] - r[2]
        s = math.sqrt(sx * sx + sy * sy + sz * sz)
        m_B = self.m_B
        return {
            "q_BI": q, "w_BI_B": w, "r_I": r, "v_I": v, "B_B": B_B,
            "sun_B": dyn.to_body(c, (sx / s, sy / s, sz / s)), "illumination": shadow.illumination(r, r_sun),
            "w_wheel": (*dyn.wheel_speeds(y, w, cfg), *pad), "h_wheel": (*y[dyn.N_BASE:], *pad),
            "tau_wheel": self.tau_avg + pad,
            "m_B": m_B, "tau_mtq_B": rot.cross(m_B, B_B),
            "tau_dist_B": dyn.external_torque(c, self.e, self.m_res, cfg),
            "H_I": dyn.to_inertial(c, (y[4], y[5], y[6])), "E_kin": dyn.kinetic_energy(y, w, cfg),
            "q_BO": q_BO, "euler123_BO": rot.euler_from_dcm(123, C_BO),
            "w_BO_B": rot.sub(w, dyn.to_body(bo, _orbit_frame_rate(r, v, C_OI, self.j2_on))),
            "q_BL": rot.qpositive(rot.qmul(q_BO, _Q_OL)),
            # C_BL = C_BO C_LO^T relabels the columns (x_L = y_O, y_L = -z_O, z_L = -x_O)
            "euler121_BL": rot.euler_from_dcm(121, ((a2, -a3, -a1), (b2, -b3, -b1), (c2, -c3, -c1))),
            "nadir_angle": math.atan2(math.sqrt(nx * nx + ny * ny + nz * nz), -(ax * zx + ay * zy + az * zz)),
        }


def _times_transpose(c, f):
    """C_BF = C_BI C_FI^T (9 floats, row-major) from C_BI (9 floats) and the rows of C_FI."""
    c0, c1, c2, c3, c4, c5, c6, c7, c8 = c
    (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = f
    return (x0 * c0 + x1 * c1 + x2 * c2, y0 * c0 + y1 * c1 + y2 * c2, z0 * c0 + z1 * c1 + z2 * c2,
            x0 * c3 + x1 * c4 + x2 * c5, y0 * c3 + y1 * c4 + y2 * c5, z0 * c3 + z1 * c4 + z2 * c5,
            x0 * c6 + x1 * c7 + x2 * c8, y0 * c6 + y1 * c7 + y2 * c8, z0 * c6 + z1 * c7 + z2 * c8)


def _whole_multiple(x: float, unit: float):
    """n >= 1 with x = n unit (to the relative tolerance _MULTIPLE), else None."""
    ratio = x / unit
    if not x > 0.0 or not math.isfinite(ratio):
        return None
    n = round(ratio)
    return n if n >= 1 and abs(x - n * unit) <= _MULTIPLE * x else None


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
    if a * (1.0 + e) >= _HILL_RADIUS:
        raise ParameterError("orbit_a", a, f"a (1 + e) < {_HILL_RADIUS:.3g} m (apogee inside the Earth's "
                             f"Hill sphere, where a two-body + J2 orbit means something; e = {e:g})")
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


def _orbit_frame_rate(r, v, C_OI, j2_on):
    """w_OI_O, the rate of seed 001's orbit frame C_OI = (x, y, z) (x = r/|r|, z = h/|h|) in O
    axes: (|r| (a . z) / |h|, 0, |h| / |r|^2), with a the gravitational acceleration (J2 tilts
    the orbit plane about x); from the frame, |h| = |r| (v . y) (y = z x x = (h x r) / (|h| |r|))."""
    _, (yx, yy, yz), (zx, zy, zz) = C_OI
    ax, ay, az = orbit.gravity_accel(r, j2_on)
    rn = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    vy = v[0] * yx + v[1] * yy + v[2] * yz               # |h| / |r|
    return ((ax * zx + ay * zy + az * zz) / vy, 0.0, vy / rn)


def _inertia(J):
    J = tuple(tuple(float(x) for x in row) for row in J)
    scale = max(abs(J[i][j]) for i in range(3) for j in range(3))
    if any(abs(J[i][j] - J[j][i]) > 1e-12 * scale for i in range(3) for j in range(3)):
        raise ParameterError("J_B", J, "a symmetric matrix (J_B[i,j] = J_B[j,i])")
    if not _positive_definite(J):
        raise ParameterError("J_B", J, "a positive-definite matrix (all leading minors > 0)")
    # a rigid body's principal moments obey the triangle inequality J1 <= J2 + J3, i.e. the
    # second-moment matrix M = tr(J)/2 I - J = integral of r r^T dm is positive semi-definite
    tr = J[0][0] + J[1][1] + J[2][2]
    M = tuple(tuple((0.5 * tr if i == j else 0.0) - J[i][j] for j in range(3)) for i in range(3))
    tol = 1e-9 * tr
    minors2 = [M[i][i] * M[j][j] - M[i][j] * M[j][i] for i, j in ((0, 1), (0, 2), (1, 2))]
    if min(M[i][i] for i in range(3)) < -tol or min(minors2) < -tol * tr or _det3(M) < -tol * tr * tr:
        raise ParameterError("J_B", J, "a rigid body's inertia: each principal moment <= the sum of the other two")
    return J


def _det3(M) -> float:
    return (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1])
            - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0])
            + M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]))


def _positive_definite(J) -> bool:
    """Sylvester's criterion on a symmetric 3x3 matrix."""
    m1 = J[0][0]
    m2 = J[0][0] * J[1][1] - J[0][1] * J[1][0]
    m3 = _det3(J)
    return m1 > 0.0 and m2 > 0.0 and m3 > 0.0
