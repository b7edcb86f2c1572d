"""The ADCS flight-software model core: onboard reference models, attitude determination,
operating modes and control, run as a discrete cycle every `fsw_period` seconds.

Per cycle at t_k = t0 + k fsw_period (integer k; commands are held between cycles):
 1. orbit: the latest GNSS fix (r, v), propagated on board with RK4 on orbit.gravity_accel
    from the cycle it arrived (between fixes and through an outage); frames C_OI, C_LI and the
    orbit-frame rate w_OI_I = (r x v) / |r|^2;
 2. references: sun direction (sun.sun_direction_I) and field (geomagnetic.FieldModel) in I at
    epoch_utc + t_k, evaluated every `ref_model_period`; the field is linearly extrapolated
    from the last two evaluations in between (error ~ (2 n T)^2 |B|, 5e-6 |B| at T = 1 s);
 3. measurements: sun vector and eclipse from the six currents, field from the
    magnetometer; single-frame attitude C_BI by TRIAD or QUEST when the sun is valid;
 4. modes (modes.py) from rates, filter state, faults and telecommands;
 5. the MEKF (mekf.py), started in the background once rates are low in ACQUISITION (or on
    entry to a wheel mode), propagated every cycle with the previous cycle's gyro reading and
    updated with the star-tracker quaternion when valid, else the single-frame quaternion
    when the sun is valid (no update in eclipse);
 6. control of the mode: STANDBY none; ACQUISITION magnetic PD on the TRIAD attitude w.r.t.
    the target frame with the finite-difference rate (eqs. 26-30) in sunlight, B-dot
    (eqs. 31-32) otherwise, and once the MEKF runs (`acq_point_mekf`) the safe-mode pointing
    PD on its attitude and the gyro, in sunlight and eclipse, with the residual dipole
    estimated and cancelled (control.ResidualDipoleEstimator); NOMINAL wheel PID (eq. 25) with momentum dumping; TWO_AXIS the
    wheels on x and y with magnetic help on z (two_axis.magnetic_assist_dipole), or, without
    magnetorquers, the slew planner of two_axis.py.

The C twin, fsw_kernel.c (bound by fsw_kernel.py), is used when it is compiled: same bits, and
this Python is its reference and what runs without it. step_flat (the FMU adapter's step) runs
whole doSteps of the common cycle in it (fsw_step: NOMINAL with TRIAD on the cube sun sensors and
the MEKF running), with the cycle state held in the kernel meanwhile (every Python reader takes
it back first: _sync); the other cycles run here, their _propagate_orbit, _estimate (steps 1, 3
and 4) and _nominal (NOMINAL's control) in the kernel's pieces.
"""
from __future__ import annotations

import math

from ..common import frames, geomagnetic, orbit, sun, timescales
from ..common import rotation as rot
from ..common.interface import FmuError, InputError, ParameterError
from . import attitude, control, fsw_kernel, modes, sun_sensing
from .interface import ADCS_FSW, MAX_WHEELS
from .mekf import Mekf
from .rate_fd import FiniteDifferenceRate
from .two_axis import TwoAxisController, fine_pointing_xy, fine_pointing_z, magnetic_assist_dipole

DEG = math.pi / 180.0
RPM = 2.0 * math.pi / 60.0
SECONDS_PER_DAY = 86400.0
ZERO3 = (0.0, 0.0, 0.0)
# a GNSS position closer to the centre than this is not a fix (sensor start-up zeros)
MIN_FIX_RADIUS = 0.5 * orbit.R_EARTH
MAX_FIX_RADIUS = 1e9      # m, beyond the Moon's orbit
MAX_FIX_SPEED = 2e4       # m/s, above the escape speed at the Earth's surface (11.2 km/s)
_E_X, _E_Y = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)
# Cycles one doStep may run (10 to 30 s of computing): beyond, the host asked for an absurd
# step (h = 1e300) and gets an error instead of a hang.
MAX_CYCLES_PER_STEP = 100_000
# residual-dipole estimator: 60 s blocks, those with a rate above 0.01 rad/s (~9 times the
# orbit rate) dropped, an estimate once 10 blocks are in, old blocks forgotten with a time
# constant of 100 blocks (about one orbit)
MRES_BLOCK_S = 60.0
MRES_RATE_MAX = 0.01
MRES_MIN_BLOCKS = 10
MRES_FORGET = 0.99


def _check(params, name, ok, valid):
    if not ok(params[name]):
        raise ParameterError(name, params[name], valid)
    return params[name]


class FswModel:
    def __init__(self, params: dict, t0: float, inputs: dict):
        p = params
        nonneg = lambda x: x >= 0.0  # noqa: E731
        pos = lambda x: x > 0.0  # noqa: E731
        try:
            self.jd0 = timescales.jd_from_iso(p["epoch_utc"])
        except ValueError:
            raise ParameterError("epoch_utc", p["epoch_utc"],
                                 "an ISO 8601 UTC time 'YYYY-MM-DDTHH:MM:SS[.fff]Z'") from None
        if not geomagnetic.YEAR_MIN <= timescales.decimal_year(self.jd0) <= geomagnetic.YEAR_MAX:
            raise ParameterError("epoch_utc", p["epoch_utc"], f"a date within the onboard field model's range "
                                 f"{geomagnetic.YEAR_MIN:.0f} to {geomagnetic.YEAR_MAX:.0f}")
        # a microsecond at least: the cycle counts (ref_model_period / P, ...) stay finite integers
        self.P = P = _check(p, "fsw_period", lambda x: 1e-6 <= x <= 10.0, "1e-6 s <= fsw_period <= 10 s")
        # ---- spacecraft knowledge
        J = p["J_B"]
        if not (all(abs(J[i][j] - J[j][i]) <= 1e-12 * abs(J[i][i]) for i in range(3) for j in range(3))
                and J[0][0] > 0.0 and J[0][0] * J[1][1] - J[0][1] ** 2 > 0.0
                and _det3(J) > 0.0):
            raise ParameterError("J_B", J, "a symmetric positive-definite matrix")
        self.J = J
        self.n_w = nw = _check(p, "n_wheels", lambda x: 0 <= x <= MAX_WHEELS, f"0 .. {MAX_WHEELS}")
        axes = []
        for k in range(nw):
            a = p["wheel_axis_B"][k]
            n = rot.norm(a)
            if not n > 1e-6:
                raise ParameterError("wheel_axis_B", p["wheel_axis_B"], f"non-zero axes for the {nw} fitted wheels")
            axes.append(rot.scale(1.0 / n, a))
        self.axes = axes
        for name in ("wheel_J", "wheel_torque_max", "wheel_h_max"):
            if not all(x > 0.0 for x in p[name][:nw]):
                raise ParameterError(name, p[name], "positive values")
        self.wheel_J, self.h_max = p["wheel_J"], p["wheel_h_max"]
        self.m_max = m_max = tuple(p["mtq_dipole_max"])
        if not (all(x > 0.0 for x in m_max) or all(x == 0.0 for x in m_max)):
            raise ParameterError("mtq_dipole_max", m_max, "three positive values, or three zeros "
                                 "(no magnetorquers fitted)")
        self.mtq = m_max[0] > 0.0
        # ---- reference models and determination
        _check(p, "field_model", lambda x: x in (0, 1), "0 (IGRF) or 1 (tilted dipole)")
        _check(p, "igrf_degree", lambda x: 1 <= x <= geomagnetic.MAX_DEGREE, f"1 .. {geomagnetic.MAX_DEGREE}")
        self.field = geomagnetic.FieldModel(p["field_model"], p["igrf_degree"])
        self.n_ref = max(1, round(_check(p, "ref_model_period", lambda x: 0.0 <= x <= 86400.0, "0 to 86400 s") / P))
        self.onboard_j2 = bool(p["onboard_j2"])
        self.method = _check(p, "attitude_method", lambda x: x in (0, 1), "0 (TRIAD) or 1 (QUEST)")
        self.sun_first = _check(p, "triad_primary", lambda x: x in (0, 1), "0 (sun) or 1 (magnetic field)") == 0
        sigma_ok = lambda x: 1e-6 <= x <= 180.0  # noqa: E731 - 1/sigma^2 neither overflows nor underflows
        ws = 1.0 / (_check(p, "quest_sigma_sun_deg", sigma_ok, "1e-6 to 180 deg") * DEG) ** 2
        wm = 1.0 / (_check(p, "quest_sigma_mag_deg", sigma_ok, "1e-6 to 180 deg") * DEG) ** 2
        self.quest_w = (ws / (ws + wm), wm / (ws + wm))
        self.css_min = _check(p, "css_min_current", nonneg, ">= 0")
        self.css_normals = tuple(tuple(n) for n in p["css_normals_B"])
        if not all(abs(rot.norm(n) - 1.0) < 1e-6 for n in self.css_normals):
            raise ParameterError("css_normals_B", p["css_normals_B"], "six unit vectors")
        if self.css_normals == sun_sensing.CUBE_NORMALS:
            self.css_normals = sun_sensing.CUBE_NORMALS   # sun_vector's fast path tests identity
        for name in ("mekf_R", "mekf_P0_q", "mekf_P0_b"):
            _check(p, name, pos, "> 0")
        for name in ("mekf_Q_q", "mekf_Q_b"):
            _check(p, name, nonneg, ">= 0")
        self.mekf_args = (p["mekf_P0_q"], p["mekf_P0_b"], p["mekf_Q_q"], p["mekf_Q_b"], p["mekf_R"])
        self.conv_deg = _check(p, "mekf_converged_deg", pos, "> 0 deg")
        self.diverge = _check(p, "mekf_diverge_deg", lambda x: 0.0 < x <= 180.0, "0 < x <= 180 deg") * DEG
        # > 0 once in radians (a subnormal number of degrees is 0 rad)
        self.fd = FiniteDifferenceRate(_check(p, "fd_dtheta_deg", lambda x: x * DEG > 0.0, "> 0 deg") * DEG)
        self.mag_min = _check(p, "mag_min_field", nonneg, ">= 0 T")
        # ---- control laws
        for name in ("bdot_gain", "mag_kp", "mag_kd", "pid_kp", "pid_kd", "pid_ki", "dump_gain"):
            _check(p, name, nonneg, ">= 0 (a gain)")
        self.bdot_gain, self.mag_kp, self.mag_kd = p["bdot_gain"], p["mag_kp"], p["mag_kd"]
        self.deadzone = _check(p, "mag_deadzone_deg", lambda x: 0.0 <= x < 180.0, "0 <= x < 180 deg") * DEG
        self.projection = _check(p, "mag_projection", lambda x: x in (0, 1), "0 (B x u / |B|^2) or 1 (B x u / |B|)")
        self.clip_axes = _check(p, "mag_clip", lambda x: x in (0, 1), "0 (scale the dipole) or 1 (clip each axis)") == 1
        # B-dot also in sunlight while the finite-difference rate is high (hysteresis 1 : 2)
        self.bdot_rate = _check(p, "acq_bdot_rate_rpm", nonneg, ">= 0 rpm (0: never in sunlight)") * RPM
        self.acq_bdot = self.bdot_rate > 0.0
        self.m_comp = tuple(-x for x in p["m_residual_comp_B"])   # the dipole that cancels it
        if not all(abs(x) <= lim for x, lim in zip(self.m_comp, m_max)):
            raise ParameterError("m_residual_comp_B", p["m_residual_comp_B"],
                                 "|m_i| <= mtq_dipole_max_i (the coils must be able to cancel it)")
        # eclipse: B-dot only while the gyro rate is high (hysteresis 1 : 2)
        self.ecl_rate = _check(p, "acq_eclipse_bdot_rpm", nonneg, ">= 0 rpm (0: B-dot throughout)") * RPM
        self.ecl_bdot = True
        self.ecl_mekf_pd = bool(p["acq_eclipse_mekf_pd"])
        # pointing once the MEKF runs: gyro-aided PD in sunlight and eclipse, its own gains
        self.point_mekf = bool(p["acq_point_mekf"])
        self.point_kp = _check(p, "acq_point_kp", nonneg, ">= 0 (a gain)")
        self.point_kd = _check(p, "acq_point_kd", nonneg, ">= 0 (a gain)")
        self.mres = (control.ResidualDipoleEstimator(J, P, max(1, round(MRES_BLOCK_S / P)), MRES_MIN_BLOCKS,
                                                     MRES_FORGET, MRES_RATE_MAX)
                     if p["acq_mres_estimate"] else None)
        self.dipole_int = control.DipoleIntegral(_check(p, "mag_ki_dipole", nonneg, ">= 0 1/s (a gain)"),
                                                 tuple(0.5 * x for x in self.m_max))
        self.alloc = control.WheelAllocator(axes, p["wheel_torque_max"], nw, MAX_WHEELS)
        self.pid = control.Pid(p["pid_kp"], p["pid_ki"], p["pid_kd"],
                               _check(p, "pid_int_torque_max", nonneg, ">= 0 N.m"))
        self.dump_on = bool(p["dump_on"])
        self.dumping = control.MomentumDumping(_check(p, "dump_threshold", lambda x: 0.0 < x <= 1.0, "0 < x <= 1"))
        self.dump_gain = p["dump_gain"]
        self.target = _check(p, "target_frame", lambda x: x in (0, 2), "0 (orbit frame) or 2 (LVLH)")
        self.sat_fraction = _check(p, "wheel_sat_fraction", lambda x: 0.0 < x <= 1.0, "0 < x <= 1")
        self.kp_z = _check(p, "two_axis_kp_z", nonneg, ">= 0 (a gain)")
        self.kd_z = _check(p, "two_axis_kd_z", nonneg, ">= 0 (a gain)")
        self.xy_kp = (p["pid_kp"],) * 2
        self.xy_kd = (p["pid_kd"],) * 2
        self.xy_tmax = tuple(p["wheel_torque_max"][:2])
        self.two_axis = None  # needs principal body axes and the x and y wheels (1 and 2)
        # x-y fine pointing with magnetic z help when magnetorquers are fitted, else the planner
        self.xy_ok = nw >= 2 and all(J[i][j] == 0.0 for i in range(3) for j in range(3) if i != j)
        if self.xy_ok and not self.mtq:
            rate_max = 0.8 * min(p["wheel_h_max"][0] / J[0][0], p["wheel_h_max"][1] / J[1][1])
            self.two_axis = TwoAxisController(J, tuple(p["wheel_torque_max"][:2]), P, rate_max=rate_max,
                                              bandwidth=min(1.5, 0.3 / P),
                                              replan_deg=_check(p, "two_axis_replan_deg", pos, "> 0 deg"))
        self.two_axis_fresh = True
        # ---- modes
        mode0 = _check(p, "mode_initial", lambda x: 0 <= x <= 3, "0 .. 3 (STANDBY, ACQUISITION, NOMINAL, TWO_AXIS)")
        for name in ("separation_delay", "acq_persistence", "safe_persistence"):  # counted in cycles
            _check(p, name, lambda x: 0.0 <= x <= 1e9, "0 to 1e9 s")
        self.rate_thr = _check(p, "acq_rate_threshold_rpm", pos, "> 0 rpm") * RPM
        self.safe_err = _check(p, "safe_error_deg", lambda x: 0.0 < x <= 180.0, "0 < x <= 180 deg") * DEG
        self.safe_err_2ax = _check(p, "two_axis_safe_error_deg", lambda x: 0.0 < x <= 180.0,
                                   "0 < x <= 180 deg") * DEG
        _check(p, "two_axis_safe_persistence", lambda x: 0.0 <= x <= 1e9, "0 to 1e9 s")
        self.logic = modes.ModeLogic(P, mode0, p["separation_delay"], p["acq_persistence"],
                                     p["safe_persistence"], p["two_axis_safe_persistence"])
        self._wheel_cfg_cache: dict = {}
        # ---- state
        self.t0 = float(t0)
        self.k = 0                    # index of the next cycle
        self.r = self.v = None        # onboard orbit state at self.t_orbit
        self.t_orbit = self.t0
        self.last_fix = None
        self.ref_k = []               # [(k, B_I)] of the last two field evaluations
        self.sun_I = None
        self.mekf = None
        self.gyro_prev = None
        self.B_prev = None
        self.mode_prev = mode0
        self._check_inputs(inputs)
        self._take_fix(dict(inputs, gnss_valid=True), self.t0)   # the start values are a state
        if self.r is None:
            raise InputError("gnss_r_I", inputs["gnss_r_I"], f"a position farther than {MIN_FIX_RADIUS:.0f} m "
                             "from the Earth's centre at initialisation (the onboard orbit needs a start)")
        self._out = {
            "tau_w_cmd": (0.0,) * MAX_WHEELS, "m_cmd_B": ZERO3, "mode": mode0,
            "q_BI_est": rot.IDENTITY_Q, "w_BI_B_est": ZERO3, "gyro_bias_est": ZERO3,
            "att_err_euler123": ZERO3, "P_att_diag": ZERO3, "P_bias_diag": ZERO3,
            "sun_B_est": ZERO3, "sun_valid": False, "eclipse": False, "filter_converged": False,
        }
        self._kern = fsw_kernel.attach(self)   # the C twin of the hot path, or None

    # the pickle (FMU states) is the Python state, taken back from the kernel first: a state saved
    # with the kernel restores without it and the other way round (attached again on restore)
    def __getstate__(self):
        self._sync()
        state = self.__dict__.copy()
        del state["_kern"]
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        if self.css_normals == sun_sensing.CUBE_NORMALS:
            self.css_normals = sun_sensing.CUBE_NORMALS   # the identity sun_vector tests
        self._kern = fsw_kernel.attach(self)

    def _sync(self):
        """The cycle state back from the kernel into the Python objects, if it is there."""
        if self._kern is not None and self._kern.loaded:
            self._kern.to_model(self)

    # ------------------------------------------------------------------ contract
    def outputs(self) -> dict:
        if self._kern is not None and self._kern.loaded:
            return ADCS_FSW.group_outputs(self._kern.held_outputs())
        return dict(self._out)

    def step(self, t: float, h: float, inputs: dict) -> dict:
        self._sync()
        k, k_end = self._cycle_range(t, h, inputs)
        while k < k_end:
            self._cycle(k, self.t0 + k * self.P, inputs)
            k += 1
        self.k = k
        return dict(self._out)

    def step_flat(self, t: float, h: float, inputs: dict) -> list:
        """ADCS_FSW.flatten_outputs(step(t, h, inputs)), the FMU adapter's step: with the kernel,
        its fsw_step runs the doStep when it may run the next cycle, handing the cycles it does
        not do back to kernel_resolve; otherwise step() does. (The in-process engine's C loop
        calls fsw_step itself: fused, fused_resolve.)"""
        kern = self._kern
        if kern is None or not (kern.loaded or kern.may_run(self)):
            return fsw_kernel.flat_outputs(self.step(t, h, inputs))
        rc = kern.step(t, h, inputs)
        while rc:
            self.kernel_resolve(rc, t, h, inputs)
            rc = kern.again(t, h)
        flat = kern.outputs()
        if kern.declines_next():    # the Python's cycles follow: the state to it, until may_run
            kern.to_model(self)
        return flat

    def kernel_resolve(self, rc: int, t: float, h: float, inputs: dict):
        """Do what fsw_step's return code rc asks for the doStep (t, h, inputs): FSW_NEED_REF, the
        field and sun references of its cycle; FSW_PYTHON, load the state into the kernel when it
        is not there, else its next cycle here (and raise what step() raises)."""
        kern = self._kern
        if rc == fsw_kernel.FSW_NEED_REF:
            k, r, jd = kern.reference_request()
            kern.set_references(*self._references(k, r, jd))
            return
        if kern.loaded:
            kern.to_model(self)
            k, _ = self._cycle_range(t, h, inputs)
            self._cycle(k, self.t0 + k * self.P, inputs)
            self.k = k + 1
        kern.from_model(self, inputs["wheel_failed_tc"])

    # the fused loop (orchestration/fused_loop.c) calls fsw_step itself
    def fused(self, h: float):
        """(fsw_step's address, its context's), or None without the kernel."""
        kern = self._kern
        return None if kern is None else (kern.step_address, kern.ctx_address)

    def fused_resolve(self, rc: int, t: float, h: float, inputs):
        """fsw_step's rc: the references (None: go on in C), or the rest of the step in Python
        (its outputs, as step_flat's), the state loaded back into the kernel when fsw_step may
        run the next cycle; `inputs()` gives the step's inputs."""
        if rc == fsw_kernel.FSW_NEED_REF:
            self.kernel_resolve(rc, t, h, None)
            return None
        u = inputs()
        flat = fsw_kernel.flat_outputs(self.step(t, h, u))
        if self._kern.may_run(self):
            self._kern.from_model(self, u["wheel_failed_tc"])
        return flat

    def _cycle_range(self, t, h, inputs):
        """(first, end) of the cycles at instants in [t, t + h); raises for a bad telecommand or
        a step of too many cycles."""
        self._check_inputs(inputs)
        P, t0 = self.P, self.t0
        eps = 1e-9
        x_end = (t + h - t0) / P - eps
        if x_end - self.k > MAX_CYCLES_PER_STEP:
            raise FmuError(f"communication step size {h!r} s must be at most {MAX_CYCLES_PER_STEP} x "
                           f"fsw_period = {P!r} s (cycles one doStep may run)")
        return max(self.k, math.ceil((t - t0) / P - eps)), math.ceil(x_end)

    @staticmethod
    def _check_inputs(u):
        if not -1 <= u["mode_request"] <= 3:
            raise InputError("mode_request", u["mode_request"], "-1 (automatic) or a mode 0 .. 3")

    # ------------------------------------------------------------------ orbit and references
    def _take_fix(self, u, tc):
        """Restart the onboard orbit from a new GNSS fix; False when there is none."""
        if not u["gnss_valid"]:
            return False
        fix = (u["gnss_r_I"], u["gnss_v_I"])
        if fix == self.last_fix or rot.norm(fix[0]) < MIN_FIX_RADIUS:
            return False
        # a fix far outside any Earth orbit would overflow the onboard orbit and frames
        if rot.norm(fix[0]) > MAX_FIX_RADIUS:
            raise InputError("gnss_r_I", fix[0], f"a position within {MAX_FIX_RADIUS:g} m of the Earth's centre")
        if rot.norm(fix[1]) > MAX_FIX_SPEED:
            raise InputError("gnss_v_I", fix[1], f"a velocity below {MAX_FIX_SPEED:g} m/s")
        if rot.norm(rot.cross(fix[0], fix[1])) <= 1e-9 * rot.norm(fix[0]) * rot.norm(fix[1]):
            raise InputError("gnss_v_I", fix[1], "a velocity not parallel to gnss_r_I (the orbit frame "
                             "needs the orbit normal r x v)")
        self.last_fix = fix
        self.r, self.v, self.t_orbit = tuple(fix[0]), tuple(fix[1]), tc
        return True

    def _propagate_orbit(self, tc):
        """RK4 on r'' = gravity_accel(r) from t_orbit to tc, in steps of at most fsw_period
        (C twin: fsw_propagate_orbit)."""
        if self._kern is not None and self._kern.propagate_orbit(self, tc):
            return
        n = math.ceil((tc - self.t_orbit) / self.P - 1e-9)
        if n <= 0:
            return
        dt = (tc - self.t_orbit) / n
        hd, sd = 0.5 * dt, dt / 6.0
        (x, y, z), (vx, vy, vz) = self.r, self.v
        j2, g = self.onboard_j2, orbit.gravity_accel
        for _ in range(n):
            a1x, a1y, a1z = g((x, y, z), j2)
            v2x, v2y, v2z = vx + hd * a1x, vy + hd * a1y, vz + hd * a1z
            a2x, a2y, a2z = g((x + hd * vx, y + hd * vy, z + hd * vz), j2)
            v3x, v3y, v3z = vx + hd * a2x, vy + hd * a2y, vz + hd * a2z
            a3x, a3y, a3z = g((x + hd * v2x, y + hd * v2y, z + hd * v2z), j2)
            v4x, v4y, v4z = vx + dt * a3x, vy + dt * a3y, vz + dt * a3z
            a4x, a4y, a4z = g((x + dt * v3x, y + dt * v3y, z + dt * v3z), j2)
            x += sd * (vx + 2.0 * (v2x + v3x) + v4x)
            y += sd * (vy + 2.0 * (v2y + v3y) + v4y)
            z += sd * (vz + 2.0 * (v2z + v3z) + v4z)
            vx += sd * (a1x + 2.0 * (a2x + a3x) + a4x)
            vy += sd * (a1y + 2.0 * (a2y + a3y) + a4y)
            vz += sd * (a1z + 2.0 * (a2z + a3z) + a4z)
        self.r, self.v, self.t_orbit = (x, y, z), (vx, vy, vz), tc

    def _field_I(self, k, jd):
        refs = self.ref_k
        if not refs or k - refs[-1][0] >= self.n_ref or k < refs[-1][0]:
            B_I, self.sun_I = self._references(k, self.r, jd)
            refs.append((k, B_I))
            if len(refs) > 2:
                del refs[0]
            return B_I
        kb, bb = refs[-1]
        if len(refs) == 1:
            return bb
        ka, ba = refs[0]
        f = (k - kb) / (kb - ka)
        return (bb[0] + f * (bb[0] - ba[0]), bb[1] + f * (bb[1] - ba[1]), bb[2] + f * (bb[2] - ba[2]))

    def _references(self, k, r, jd):
        """(B_I, sun_I) of cycle k from the models at the position r and Julian date jd."""
        try:
            B_I = self.field.field_I(r, jd)
        except ValueError as err:  # the run has left the field model's time range
            raise FmuError(f"onboard geomagnetic field at epoch_utc + {k * self.P!r} s: {err}") from None
        return B_I, sun.sun_direction_I(jd)

    # ------------------------------------------------------------------ determination
    def _single_frame(self, s_B, B_B, s_I, B_I):
        """C_BI from the sun and field pairs by TRIAD or QUEST; None if they are parallel."""
        try:
            if self.method == 0:
                if self.sun_first:
                    return attitude.triad(s_B, B_B, s_I, B_I)
                return attitude.triad(B_B, s_B, B_I, s_I)
            return rot.dcm(attitude.quest((s_B, B_B), (s_I, B_I), self.quest_w))
        except ValueError:
            return None

    def _wheel_config(self, failed):
        """(configuration for modes.py, active mask) for the wheel-failure telecommands."""
        key = tuple(failed[:self.n_w])
        cfg = self._wheel_cfg_cache.get(key)
        if cfg is None:
            active = tuple(not f for f in key)
            if self.alloc.rank(active) == 3:
                cfg = (modes.WHEELS_3AXIS, active)
            else:
                # x and y must both be in the span of the remaining axes
                rows = self.alloc.rows(active)
                def reach(e):  # noqa: E306 - body torque delivered for a request along e
                    tau = tuple(rot.dot(r, e) for r in rows)
                    return rot.dot(self.alloc.body_torque(tau), e) > 1.0 - 1e-9
                xy = self.xy_ok and any(active) and reach(_E_X) and reach(_E_Y)
                cfg = (modes.WHEELS_XY if xy else modes.WHEELS_NONE, active)
            self._wheel_cfg_cache[key] = cfg
        return cfg

    # ------------------------------------------------------------------ one FSW cycle
    def _estimate(self, u, B_I, active):
        """Steps 1 (frames), 3 and 4 of the cycle and what modes and control take from them:
        (q_OI, q_TI, w_OI_I, s_B, sun_valid, eclipse, mag_valid, q_meas, C_BO = C(q_meas q_OI^-1),
        innovation, bias, w_gyro, max |w_gyro_i|, q_att (the MEKF's, else q_meas),
        q_BT = q_att q_TI^-1, C(q_BT), angle of q_BT, converged, h_B, h_k, the largest
        |h_k| / h_max_k of the active wheels); q_meas and C_BO are None without a single-frame
        attitude, q_att, q_BT and C(q_BT) without any. Propagates and updates the MEKF.
        C twin: fsw_estimate (TRIAD and the cube sun sensors only)."""
        if self._kern is not None:
            est = self._kern.estimate(self, u, B_I, active)
            if est is not None:       # None: QUEST, other sun sensors, or a step to redo here
                return est
        qmul, qconj = rot.qmul, rot.qconj
        # frames (quaternions: cheaper than 3x3 products in Python)
        r, v = self.r, self.v
        q_OI = rot.quat_from_dcm(frames.orbit_frame(r, v))
        q_TI = q_OI if self.target == 0 else rot.quat_from_dcm(frames.lvlh_frame(r, v))
        # rate of O (and L) w.r.t. I: (r x v) / |r|^2
        (x, y, z), (vx, vy, vz) = r, v
        f = 1.0 / (x * x + y * y + z * z)
        w_OI_I = (f * (y * vz - z * vy), f * (z * vx - x * vz), f * (x * vy - y * vx))
        # measurements and single-frame attitude
        css = u["css_I"]
        s_B, sun_valid = sun_sensing.sun_vector(css, self.css_normals, self.css_min)
        ecl = sun_sensing.eclipse(css, self.css_min)
        B_B = u["mag_B_B"]
        mag_valid = rot.norm(B_B) > self.mag_min
        C_meas = self._single_frame(s_B, B_B, self.sun_I, B_I) if sun_valid and mag_valid else None
        q_meas = rot.quat_from_dcm(C_meas) if C_meas is not None else None
        gyro = u["gyro_w_B"]
        # MEKF: propagate with the previous reading, update when a measurement exists
        mekf = self.mekf
        innovation = 0.0
        if mekf is not None:
            if self.gyro_prev is not None:
                mekf.propagate(self.gyro_prev, self.P)
            q_upd = rot.qnormalize(u["st_q_BI"]) if u["st_valid"] else q_meas
            if q_upd is not None:
                innovation = rot.rotation_angle(qmul(q_upd, qconj(mekf.q)))
                mekf.update(q_upd)
        bias = mekf.bias if mekf is not None else ZERO3
        w_gyro = (gyro[0] - bias[0], gyro[1] - bias[1], gyro[2] - bias[2])
        w_gyro_max = max(abs(w_gyro[0]), abs(w_gyro[1]), abs(w_gyro[2]))
        # attitude w.r.t. the orbit frame (finite-difference rate) and the target frame
        C_BO = rot.dcm(qmul(q_meas, qconj(q_OI))) if q_meas is not None else None
        q_att = mekf.q if mekf is not None else q_meas     # never a stale attitude
        q_BT = C_BT = None
        angle = 0.0
        if q_att is not None:
            q_BT = qmul(q_att, qconj(q_TI))
            C_BT = rot.dcm(q_BT)
            angle = rot.rotation_angle(q_BT)
        converged = mekf is not None and mekf.converged(self.conv_deg)
        h_B, h_k = control.wheel_momentum(self.axes, self.wheel_J, u["tach_w_wheel"], self.n_w)
        frac, h_max = 0.0, self.h_max
        for i in range(self.n_w):
            if active[i]:
                f_i = abs(h_k[i]) / h_max[i]
                if f_i > frac:
                    frac = f_i
        return (q_OI, q_TI, w_OI_I, s_B, sun_valid, ecl, mag_valid, q_meas, C_BO, innovation, bias,
                w_gyro, w_gyro_max, q_att, q_BT, C_BT, angle, converged, h_B, h_k, frac)

    def _cycle(self, k, tc, u):
        P = self.P
        qmul, qconj = rot.qmul, rot.qconj
        # 1. onboard orbit
        if not self._take_fix(u, tc):
            self._propagate_orbit(tc)
        # 2. references
        B_I = self._field_I(k, self.jd0 + tc / SECONDS_PER_DAY)
        # 1, 3, 4: frames, measurements, single-frame attitude, MEKF; wheel momentum
        wheels, active = self._wheel_config(u["wheel_failed_tc"])
        (q_OI, q_TI, w_OI_I, s_B, sun_valid, ecl, mag_valid, q_meas, C_BO, innovation, bias, w_gyro,
         w_gyro_max, q_att, q_BT, C_BT, angle_BT, converged, h_B, h_k, frac) = self._estimate(u, B_I, active)
        mekf = self.mekf
        self.gyro_prev = u["gyro_w_B"]
        B_B = u["mag_B_B"]
        use_mtq = mag_valid and self.mtq
        # finite-difference rate of the body w.r.t. the orbit frame (eqs. 26-29)
        w_fd = None
        if q_meas is not None:
            w_fd = self.fd.update(tc, C_BO)
            if not self.fd.valid:
                w_fd = None
        else:
            self.fd.reset()
        # 5. modes
        thr = self.rate_thr
        rates_low = w_gyro_max < thr and (
            w_fd is None or max(abs(w_fd[0]), abs(w_fd[1]), abs(w_fd[2])) < thr)
        att_err = rot.euler_from_dcm(123, C_BT) if q_BT is not None else None
        mode = self.logic.update(
            u["mode_request"], rates_low, converged, wheels,
            pointing_fault=q_BT is not None and angle_BT > (
                self.safe_err_2ax if self.logic.mode == modes.TWO_AXIS else self.safe_err),
            wheel_saturation=frac >= self.sat_fraction,
            filter_fault=innovation > self.diverge,
            sensor_fault=not mag_valid)
        entered = mode != self.mode_prev
        if entered:
            if "filter" in self.logic.last_faults:
                self.mekf = mekf = None           # a diverged filter restarts from scratch
            self.pid.reset()
            self.dumping.reset()
            self.two_axis_fresh = True
            self.acq_bdot = self.bdot_rate > 0.0
            self.ecl_bdot = True
        self.mode_prev = mode
        if mekf is None and q_meas is not None and (mode in (modes.NOMINAL, modes.TWO_AXIS)
                                                    or (mode == modes.ACQUISITION and rates_low)):
            self.mekf = Mekf(q_meas, ZERO3, *self.mekf_args)   # first update on the next cycle
        # 6. control
        tau, m = (0.0,) * MAX_WHEELS, ZERO3
        w_est = w_gyro
        mres_fed = False
        if mode == modes.ACQUISITION and use_mtq:
            if w_fd is not None and self.bdot_rate > 0.0:
                w_max = max(abs(w_fd[0]), abs(w_fd[1]), abs(w_fd[2]))
                self.acq_bdot = w_max > (self.bdot_rate if self.acq_bdot else 2.0 * self.bdot_rate)
            if w_fd is not None:
                w_est = rot.add(w_fd, rot.rotate(q_meas, w_OI_I))
            bias_m = rot.add(self.dipole_int.b, self.m_comp)
            if q_meas is None and self.ecl_rate > 0.0:
                self.ecl_bdot = w_gyro_max > (self.ecl_rate if self.ecl_bdot else 2.0 * self.ecl_rate)
            if self.point_mekf and mekf is not None:
                if self.mres is not None:
                    bias_m = rot.sub(bias_m, self.mres.estimate)
                m, m_pd = self._mekf_mag_pd(control.attitude_error(q_BT), q_BT, w_gyro, w_OI_I, B_B,
                                            self.point_kp, self.point_kd, bias_m)
                self.dipole_int.update(m_pd, P)
                if self.mres is not None:   # it estimates what the calibration leaves over
                    self.mres.update(w_gyro, rot.sub(m, self.m_comp), B_B, h_B)
                    mres_fed = True
            elif q_meas is not None and not self.acq_bdot:
                q_BT_meas = qmul(q_meas, qconj(q_TI))
                w_BO = w_fd if w_fd is not None else ZERO3
                m, m_pd = control.mag_pd_dipole(rot.euler_from_quat(123, q_BT_meas),
                                                rot.rotation_angle(q_BT_meas), w_BO, B_B,
                                                self.mag_kp, self.mag_kd, self.deadzone,
                                                self.projection, self.m_max, self.clip_axes,
                                                bias_m)
                if w_fd is not None:
                    self.dipole_int.update(m_pd, P)
            elif q_meas is None and not self.ecl_bdot:
                # eclipse at low rates: keep the attitude instead of B-dot's spin-up to ~2n
                if self.ecl_mekf_pd and mekf is not None:
                    m, _ = self._mekf_mag_pd(rot.euler_from_quat(123, q_BT), q_BT, w_gyro, w_OI_I, B_B,
                                             self.mag_kp, self.mag_kd, bias_m)
                else:
                    m = control.clip_axes(bias_m, self.m_max)
            elif self.B_prev is not None:
                m = control.bdot_dipole(B_B, self.B_prev, P, self.bdot_gain, self.m_max, self.clip_axes,
                                        bias_m)
        elif mode == modes.NOMINAL and q_BT is not None:
            dump = self.dump_on and use_mtq and self.dumping.update(frac)
            tau, m = self._nominal(att_err, q_att, w_gyro, w_OI_I, active, dump, h_B, B_B)
        elif mode == modes.TWO_AXIS and q_BT is not None:
            w_BT = rot.sub(w_gyro, rot.rotate(q_att, w_OI_I))
            tau, m = self._two_axis(tc, q_BT, w_BT, B_B if use_mtq else None, active, h_k)
        if self.mres is not None and not mres_fed:
            self.mres.reset()          # a block must not span cycles it did not see
        self.B_prev = B_B if mag_valid else None
        # 7. outputs
        o = self._out
        if q_att is not None:
            o["q_BI_est"] = q_att
            o["att_err_euler123"] = att_err
        o["tau_w_cmd"] = tau
        o["m_cmd_B"] = m
        o["mode"] = mode
        o["w_BI_B_est"] = w_est
        o["gyro_bias_est"] = bias
        if mekf is not None:
            o["P_att_diag"] = mekf.P_att_diag()
            o["P_bias_diag"] = mekf.P_bias_diag()
        o["sun_B_est"] = s_B
        o["sun_valid"] = sun_valid
        o["eclipse"] = ecl
        o["filter_converged"] = converged

    def _nominal(self, att_err, q_att, w_gyro, w_OI_I, active, dump, h_B, B_B):
        """NOMINAL: wheel PID (eq. 25) on att_err, its derivative term on the rate w.r.t. the
        target frame (zero when pointing steadily), allocated to the active wheels; the
        momentum-dumping dipole when `dump`. (tau, m); C twin: fsw_nominal."""
        if self._kern is not None:
            return self._kern.nominal(self, att_err, q_att, w_gyro, w_OI_I, active, dump, h_B, B_B)
        w_BT = rot.sub(w_gyro, rot.rotate(q_att, w_OI_I))
        alloc = self.alloc
        torque = self.pid.command(att_err, w_BT, self.P, lambda x: alloc.saturates(x, active))
        tau, _ = alloc.allocate(torque, active)
        m = control.dump_dipole(h_B, B_B, self.dump_gain, self.m_max) if dump else ZERO3
        return tau, m

    def _mekf_mag_pd(self, theta, q_BT, w_gyro, w_OI_I, B_B, kp, kd, bias_m):
        """Magnetic PD (eq. 30) on the attitude error theta from the MEKF's q_BT and the gyro
        rate relative to the target frame: (m, unclipped PD dipole)."""
        w_BT = rot.sub(w_gyro, rot.rotate(self.mekf.q, w_OI_I))
        return control.mag_pd_dipole(theta, rot.rotation_angle(q_BT), w_BT, B_B,
                                     kp, kd, self.deadzone, self.projection, self.m_max, self.clip_axes,
                                     bias_m)

    def _two_axis(self, tc, q_BT, w_BT, B_B, active, h_k):
        """Wheel torques and dipole of TWO_AXIS (B_B None: no usable magnetorquer).

        With magnetorquers: PD on x and y (wheels, the NOMINAL gains), PD on z made by the
        coils, and the x-y wheel momentum dumped through the coils along the one direction
        normal to B and z (magnetic_assist_dipole); the wheels cancel the dipole's x-y
        torque, so that torque goes into their momentum, not into the attitude. Steady
        pointing with stored momentum needs exactly this: a momentum component along the
        orbit normal (the failed wheel's, say) is inertially fixed and compatible with it,
        while the x-y wheels carry the rest as it turns in the body at the orbit rate.
        Without magnetorquers: the slew planner of two_axis.py (Goliat)."""
        if self.mtq:
            tx, ty = fine_pointing_xy(q_BT, w_BT, self.xy_kp, self.xy_kd, self.xy_tmax)
            m = ZERO3
            if B_B is not None:
                u_z = fine_pointing_z(q_BT, w_BT, self.kp_z, self.kd_z)
                d = ZERO3
                if self.dump_on:
                    hx = hy = 0.0
                    for k in range(self.n_w):
                        if active[k]:
                            hx += self.axes[k][0] * h_k[k]
                            hy += self.axes[k][1] * h_k[k]
                    d = (-self.dump_gain * hx, -self.dump_gain * hy)
                m = magnetic_assist_dipole(u_z, d, B_B, self.m_max)
                leak = rot.cross(m, B_B)
                tx, ty = tx - leak[0], ty - leak[1]
        else:
            ctl = self.two_axis
            if self.two_axis_fresh:
                ctl.reset(tc, q_BT, w_BT)
                self.two_axis_fresh = False
            tx, ty = ctl.command(tc, q_BT, w_BT)
            m = ZERO3
        tau, _ = self.alloc.allocate((tx, ty, 0.0), active)
        return tau, m


def _det3(m) -> float:
    (a, b, c), (d, e, f), (g, h, i) = m
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
