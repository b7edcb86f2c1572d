"""Helpers for the AdcsFsw FMU tests (no tests here): the FMU with batched vector input and
output, a truth world (circular orbit, IGRF-13 field, sun, cylindrical shadow) and ideal
sensors computed from truth, and a rigid-body + wheels plant for closed-loop tests.

The truth world is independent of the FSW's onboard models where it matters: the orbit is
analytic (Keplerian circle, no J2; the FSW propagates GNSS fixes with RK4 and J2), the field is
IGRF degree 13 (the FSW uses degree 8), the shadow is a cylinder.
"""
from __future__ import annotations

import math

from fmpy.fmi1 import FMICallException

from fmu_harness import FmuRunner, flat
from fmus.common import geomagnetic, orbit, sun, timescales
from fmus.common import rotation as rot

EPOCH = "2026-03-20T00:00:00Z"
JD0 = timescales.jd_from_iso(EPOCH)
A_ORBIT = orbit.R_EARTH + 630e3
INC = math.radians(25.0)
N_ORBIT = math.sqrt(orbit.MU_EARTH / A_ORBIT ** 3)
NORMALS = ((1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0),
           (0.0, -1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, -1.0))
RPM = 2.0 * math.pi / 60.0
INPUT_VECTORS = ("gyro_w_B", "mag_B_B", "css_I", "gnss_r_I", "gnss_v_I", "tach_w_wheel")



class FswFmu(FmuRunner):
    """AdcsFsw through fmpy; `put(inputs)` sets the Real vector inputs in one call."""

    def __init__(self, params=None, inputs=None, **kw):
        self.failed = 0
        try:
            # the truth world's epoch (the FSW default is CONASAT's, 2026-04-15)
            super().__init__("AdcsFsw", flat({"epoch_utc": EPOCH, **(params or {})}),
                             inputs=flat(inputs or {}), **kw)
        except FMICallException as err:
            self.failed = err.status
            raise
        self._vr = {b: [self.vars[f"{b}[{i}]"].valueReference for i in range(1, 7)
                        if f"{b}[{i}]" in self.vars] for b in INPUT_VECTORS}
        self._out_vr = {}

    def put(self, inputs: dict):
        vrs, vals = [], []
        for name, v in inputs.items():
            if name in self._vr:
                vrs += self._vr[name]
                vals += [float(x) for x in v]
            else:
                self.set(flat({name: v}))
        if vrs:
            self.slave.setReal(vrs, vals)

    def vec(self, base: str):
        vrs = self._out_vr.get(base)
        if vrs is None:
            names = [n for n in self.vars if n.startswith(base + "[")]
            vrs = self._out_vr[base] = [self.vars[f"{base}[{i}]"].valueReference
                                        for i in range(1, len(names) + 1)]
        t = self.vars[f"{base}[1]"].type
        get = self.slave.getReal if t == "Real" else self.slave.getBoolean
        return tuple(get(vrs))

    def step(self, h: float):
        try:
            super().step(h)
        except FMICallException as err:
            self.failed = err.status
            raise

    def close(self):
        # after fmi2Fatal no further call is allowed (pythonfmu 0.7.0 crashes on freeInstance)
        if self.failed == 4:
            return
        if self.failed:
            self.slave.freeInstance()
        else:
            super().close()


def init_failure(params: dict):
    """Instantiate with bad parameters: (the exception, the log messages)."""
    holder = {}

    class Probe(FswFmu):
        def __init__(self):
            try:
                super().__init__(params)
            finally:
                holder["messages"] = getattr(self, "messages", [])

    try:
        Probe()
    except FMICallException as err:
        return err, holder["messages"]
    raise AssertionError(f"no error for {params}")


# ---------------------------------------------------------------- truth world
class World:
    """Circular 630 km, 25 deg orbit (RAAN 0, starting at the ascending node), IGRF-13."""

    def __init__(self):
        self.field = geomagnetic.FieldModel(0, 13)

    def rv(self, t):
        return orbit.elements_to_rv(A_ORBIT, 0.0, INC, 0.0, 0.0, N_ORBIT * t)

    def C_OI(self, t):
        r, v = self.rv(t)
        x = rot.unit(r)
        z = rot.unit(rot.cross(r, v))
        return (x, rot.cross(z, x), z)

    def q_OI(self, t):
        return rot.quat_from_dcm(self.C_OI(t))

    def env(self, t):
        """(r, v, B_I, s_I, lit) at time t."""
        r, v = self.rv(t)
        jd = JD0 + t / 86400.0
        s_I = sun.sun_direction_I(jd)
        rs = rot.dot(r, s_I)
        lit = rs > 0.0 or rot.norm(rot.sub(r, rot.scale(rs, s_I))) > orbit.R_EARTH
        return r, v, self.field.field_I(r, jd), s_I, lit

    def sensors(self, t, q_BI, w_BI_B, w_wheel=(0.0,) * 4, env=None):
        """Ideal measurements: no noise, no bias."""
        r, v, B_I, s_I, lit = env or self.env(t)
        s_B = rot.rotate(q_BI, s_I)
        css = tuple(max(0.0, rot.dot(n, s_B)) if lit else 0.0 for n in NORMALS)
        return {"gyro_w_B": w_BI_B, "mag_B_B": rot.rotate(q_BI, B_I), "css_I": css,
                "gnss_r_I": r, "gnss_v_I": v, "tach_w_wheel": tuple(w_wheel)}


# ---------------------------------------------------------------- plant for closed loops
class RigidBodyWithWheels:
    """J w' = -A tau + m x B - w x (J w + A h), h' = tau (seed 001 eq. 7 with the project's
    sign convention: the wheel motor torque tau spins the wheel up and the body feels -tau),
    q' = 1/2 Omega(w) q (eq. 5). Three wheels on the body axes, J_B includes the rotors."""

    J = ((0.0547, 0.0, 0.0), (0.0, 0.0519, 0.0), (0.0, 0.0, 0.0574))
    J_W = 1.88e-5
    TAU_MAX, H_MAX = 0.625e-3, 0.0118

    def __init__(self, q, w, h=(0.0, 0.0, 0.0)):
        self.q, self.w, self.h = q, w, h
        self.Jinv = rot.inv3(self.J)

    def step(self, dt, tau, m_B, B_I, m_res=(0.0, 0.0, 0.0), n_sub=2):
        tau = tuple(max(-self.TAU_MAX, min(self.TAU_MAX, x)) for x in tau[:3])
        m = rot.add(m_B, m_res)

        def f(q, w, h):
            B_B = rot.rotate(q, B_I)
            g = rot.add(rot.scale(-1.0, tau), rot.cross(m, B_B))
            wd = rot.mv(self.Jinv, rot.sub(g, rot.cross(w, rot.add(rot.mv(self.J, w), h))))
            return rot.qdot(q, w), wd, tau

        q, w, h = self.q, self.w, self.h
        s = dt / n_sub
        for _ in range(n_sub):
            k1 = f(q, w, h)
            k2 = f(tuple(q[i] + 0.5 * s * k1[0][i] for i in range(4)), rot.add(w, rot.scale(0.5 * s, k1[1])),
                   rot.add(h, rot.scale(0.5 * s, k1[2])))
            k3 = f(tuple(q[i] + 0.5 * s * k2[0][i] for i in range(4)), rot.add(w, rot.scale(0.5 * s, k2[1])),
                   rot.add(h, rot.scale(0.5 * s, k2[2])))
            k4 = f(tuple(q[i] + s * k3[0][i] for i in range(4)), rot.add(w, rot.scale(s, k3[1])),
                   rot.add(h, rot.scale(s, k3[2])))
            q = rot.qnormalize(tuple(q[i] + s / 6 * (k1[0][i] + 2 * k2[0][i] + 2 * k3[0][i] + k4[0][i])
                                     for i in range(4)))
            w = tuple(w[i] + s / 6 * (k1[1][i] + 2 * k2[1][i] + 2 * k3[1][i] + k4[1][i]) for i in range(3))
            h = tuple(h[i] + s / 6 * (k1[2][i] + 2 * k2[2][i] + 2 * k3[2][i] + k4[2][i]) for i in range(3))
        self.q, self.w, self.h = q, w, h

    @property
    def w_wheel(self):
        """Wheel speed relative to the body: h = J_w (w_wheel + a.w) ~ J_w w_wheel; the
        tachometer model here takes h / J_w."""
        return tuple(x / self.J_W for x in self.h) + (0.0,)


# ---------------------------------------------------------------- closed loop
CLOSED_LOOP_COLUMNS = ("t", "mode", "err_true_deg", "est_err_deg", "w_true_deg_s", "h_wheels",
                       "tau_w_cmd_1", "tau_w_cmd_2", "tau_w_cmd_3", "m_cmd_1", "m_cmd_2", "m_cmd_3",
                       "filter_converged")


def closed_loop(t_end, q_BO0, w0_rpm, params, h0=(0.0, 0.0, 0.0), m_res=(0.0, 0.0, 0.0), h=0.1):
    """Run FSW FMU + ideal plant; one row (CLOSED_LOOP_COLUMNS) per communication step:
    truth error angle of q_BO at t, the FSW's estimation error at t, the commands of the
    cycle at t, the truth rate norm and the wheel momentum norm at t."""
    world = World()
    plant = RigidBodyWithWheels(rot.qmul(q_BO0, world.q_OI(0.0)), tuple(x * RPM for x in w0_rpm), h0)
    rows = []
    env = world.env(0.0)
    with FswFmu(params, inputs=world.sensors(0.0, plant.q, plant.w, plant.w_wheel, env)) as fsw:
        for k in range(round(t_end / h)):
            t = k * h
            env = world.env(t)
            fsw.put(world.sensors(t, plant.q, plant.w, plant.w_wheel, env))
            fsw.step(h)
            tau, m = fsw.vec("tau_w_cmd"), fsw.vec("m_cmd_B")
            q_est = fsw.vec("q_BI_est")
            q_BO = rot.qmul(plant.q, rot.qconj(world.q_OI(t)))
            rows.append((t, fsw.get("mode"), math.degrees(rot.rotation_angle(q_BO)),
                         math.degrees(rot.rotation_angle(rot.qmul(q_est, rot.qconj(plant.q)))),
                         math.degrees(rot.norm(plant.w)), rot.norm(plant.h),
                         *tau[:3], *m, float(fsw.get("filter_converged"))))
            plant.step(h, tau, m, env[2], m_res)
    return rows
