"""The plant's orbit and environment on a fixed time grid, computed ahead of the attitude
integration and interpolated inside it.

Grid: t_k = t0 + k T, T = env_period = m dt (dt = integrator_step, m a whole number). The orbit
does not depend on the attitude, so it is propagated on its own: classical RK4 with step T
from grid point to grid point, r_dot = v, v_dot = a(r) (two-body + optional J2,
fmus.common.orbit). At each grid point the plant evaluates, once:
  a_k = a(r_k),  B_k = FieldModel.field_I(r_k, jd_k),  r_sun,k = sun_position_I(jd_k),
  rho_k = 1/2 rho Cd A at the point's height (aero on; environment density model),
  g_k = sqrt(3 mu / |r_k|^5) r_k  and its rate  g_dot = sqrt(3 mu / |r|^5) (v - 5/2 (r.v / r^2) r).
Between t_k and t_k+1, with u = (t - t_k) / T in [0, 1]:
  r(u), v(u), g(u)   cubic Hermite on the values and rates at both ends
                     (r with v, v with a, g with g_dot)
  B_I(u), r_sun(u), rho(u)   linear.
Errors at T = 1 s on the 630 km orbit (README; tests/test_plant_environment.py): B_I within
0.02 nT of the field evaluated at every sub-step; r, v, g at round-off level next to the RK4
propagation error (Hermite remainder T^4/384 max|x''''| ~ 2e-8 m for r).

Times are integer counts: the model asks for a point of the current interval by its index in
half sub-steps, j2 = 0 .. 2m (RK4 stages sit at whole and half sub-steps), so u = j2 / (2m) is
the same number whatever the communication step; j2 = 0 and 2m give the grid points themselves.

Compiled: with the IGRF field the plant's kernel advances the grid itself (plant_kernel.c
grid_advance, with fmus/common/env_kernel.h: the same operations in the same order as _rk4,
_point and _coefficients, so the same bits), and hands its interval back through set_interval
when the model is pickled or when the Python must do an advance (kernel.py).

What the torques need at an instant (`env`, inertial axes, 9 floats): B_I; g, so that the
gravity-gradient torque is g_B x J_B g_B (= 3 mu / |r|^5 (r_B x J_B r_B)); and
f = -rho_k |v_rel| v_rel, the aerodynamic force (v_rel = v, or v - w_E x r when co-rotating),
from the interpolated r, v and rho.
"""
from __future__ import annotations

import math

from ..common import atmosphere, orbit, sun, timescales
from ..common.interface import FmuError

_FLATTENING = 1.0 / 298.257223563  # WGS-84
_ZERO = (0.0, 0.0, 0.0)


class GridPoint:
    __slots__ = ("r", "v", "a", "B", "r_sun", "rho_k", "g", "g_dot", "env")


class EnvironmentGrid:
    def __init__(self, r0, v0, jd0: float, period: float, m: int, field, j2_on: bool,
                 gg_on: bool, aero_k: float, aero_corotating: bool):
        self.jd0, self.T, self.m, self.m2, self.field = jd0, period, m, 2 * m, field
        self.j2_on, self.gg_on, self.aero_k, self.corotating = j2_on, gg_on, aero_k, aero_corotating
        self.k = 0                  # the current interval is [t_k, t_k+1]
        self.p0 = self._point(0, r0, v0)
        self.p1 = self._point(1, *self._rk4(self.p0))
        self._coefficients()

    def advance(self):
        """Move to the next interval: propagate and evaluate one grid point ahead."""
        self.k += 1
        self.p0 = self.p1
        self.p1 = self._point(self.k + 1, *self._rk4(self.p0))
        self._coefficients()

    def set_interval(self, k: int, p0: GridPoint, p1: GridPoint):
        """Make [t_k, t_k+1], with its end points p0, p1, the current interval (the plant's
        kernel, which advances the grid in C, hands its interval back this way)."""
        self.k, self.p0, self.p1 = k, p0, p1
        self._coefficients()

    # ---------------------------------------------------------------- grid points
    def _rk4(self, p: GridPoint):
        """One classical RK4 step of length T of r_dot = v, v_dot = a(r) from the point p."""
        T, j2 = self.T, self.j2_on
        hh = 0.5 * T
        rx, ry, rz = p.r
        vx, vy, vz = p.v
        ax1, ay1, az1 = p.a
        ax2, ay2, az2 = orbit.gravity_accel((rx + hh * vx, ry + hh * vy, rz + hh * vz), j2)
        v2x, v2y, v2z = vx + hh * ax1, vy + hh * ay1, vz + hh * az1
        ax3, ay3, az3 = orbit.gravity_accel((rx + hh * v2x, ry + hh * v2y, rz + hh * v2z), j2)
        v3x, v3y, v3z = vx + hh * ax2, vy + hh * ay2, vz + hh * az2
        ax4, ay4, az4 = orbit.gravity_accel((rx + T * v3x, ry + T * v3y, rz + T * v3z), j2)
        v4x, v4y, v4z = vx + T * ax3, vy + T * ay3, vz + T * az3
        s = T / 6.0
        return ((rx + s * (vx + 2.0 * (v2x + v3x) + v4x), ry + s * (vy + 2.0 * (v2y + v3y) + v4y),
                 rz + s * (vz + 2.0 * (v2z + v3z) + v4z)),
                (vx + s * (ax1 + 2.0 * (ax2 + ax3) + ax4), vy + s * (ay1 + 2.0 * (ay2 + ay3) + ay4),
                 vz + s * (az1 + 2.0 * (az2 + az3) + az4)))

    def _point(self, k: int, r, v) -> GridPoint:
        jd = self.jd0 + k * self.T / timescales.SECONDS_PER_DAY
        p = GridPoint()
        p.r, p.v, p.a = r, v, orbit.gravity_accel(r, self.j2_on)
        try:
            p.B = self.field.field_I(r, jd)
        except ValueError as err:  # the run has left the field model's time range
            raise FmuError(f"geomagnetic field at the environment grid point t - t0 = {k} x env_period = "
                           f"{k * self.T!r} s: {err}") from None
        p.r_sun = sun.sun_position_I(jd)
        p.rho_k = self.aero_k * atmosphere.density(_altitude(r)) if self.aero_k else 0.0
        rx, ry, rz = r
        vx, vy, vz = v
        if self.gg_on:
            r2 = rx * rx + ry * ry + rz * rz
            k = math.sqrt(3.0 * orbit.MU_EARTH / (r2 * r2 * math.sqrt(r2)))
            c = 2.5 * (rx * vx + ry * vy + rz * vz) / r2
            p.g = (k * rx, k * ry, k * rz)
            p.g_dot = (k * (vx - c * rx), k * (vy - c * ry), k * (vz - c * rz))
        else:
            p.g = p.g_dot = _ZERO
        p.env = (*p.B, *p.g, *self._force(r, v, p.rho_k))
        return p

    def _force(self, r, v, rho_k):
        if not rho_k:
            return _ZERO
        vx, vy, vz = v
        if self.corotating:
            vx, vy = vx + orbit.OMEGA_EARTH * r[1], vy - orbit.OMEGA_EARTH * r[0]
        k = -rho_k * math.sqrt(vx * vx + vy * vy + vz * vz)
        return (k * vx, k * vy, k * vz)

    def _coefficients(self):
        """Hermite (r, v, g) and linear (B, r_sun, rho) coefficients of the current interval;
        `torque_coef` flattens what env() reads (B_I start and change, g's cubics) into one tuple."""
        T, p0, p1 = self.T, self.p0, self.p1
        self.cr = _hermite(p0.r, p0.v, p1.r, p1.v, T)
        self.cv = _hermite(p0.v, p0.a, p1.v, p1.a, T)
        self.cg = _hermite(p0.g, p0.g_dot, p1.g, p1.g_dot, T)
        (B0x, B0y, B0z), (B1x, B1y, B1z) = p0.B, p1.B
        self.dB = (B1x - B0x, B1y - B0y, B1z - B0z)
        (s0x, s0y, s0z), (s1x, s1y, s1z) = p0.r_sun, p1.r_sun
        self.ds = (s1x - s0x, s1y - s0y, s1z - s0z)
        self.drho = p1.rho_k - p0.rho_k
        self.torque_coef = (*p0.B, *self.dB, *self.cg[0], *self.cg[1], *self.cg[2])

    # ---------------------------------------------------------------- interpolation
    def env(self, j2: int):
        """The torques' environment at t_k + j2 T / (2m), j2 = 0 .. 2m (module doc)."""
        if j2 == 0:
            return self.p0.env
        if j2 == self.m2:
            return self.p1.env
        u = j2 / self.m2
        bx, by, bz, dx, dy, dz, a0, a1, a2, a3, b0, b1, b2, b3, c0, c1, c2, c3 = self.torque_coef
        gx = a0 + u * (a1 + u * (a2 + u * a3))
        gy = b0 + u * (b1 + u * (b2 + u * b3))
        gz = c0 + u * (c1 + u * (c2 + u * c3))
        if self.aero_k:
            fx, fy, fz = self._force(_horner(self.cr, u), _horner(self.cv, u), self.p0.rho_k + u * self.drho)
            return (bx + u * dx, by + u * dy, bz + u * dz, gx, gy, gz, fx, fy, fz)
        return (bx + u * dx, by + u * dy, bz + u * dz, gx, gy, gz, 0.0, 0.0, 0.0)

    def state(self, j2: int):
        """(r, v, B_I, r_sun) at t_k + j2 T / (2m), j2 = 0 .. 2m (for the outputs)."""
        if j2 == 0 or j2 == self.m2:
            p = self.p0 if j2 == 0 else self.p1
            return p.r, p.v, p.B, p.r_sun
        u = j2 / self.m2
        (bx, by, bz), (dx, dy, dz), (sx, sy, sz), (ex, ey, ez) = self.p0.B, self.dB, self.p0.r_sun, self.ds
        return (_horner(self.cr, u), _horner(self.cv, u),
                (bx + u * dx, by + u * dy, bz + u * dz), (sx + u * ex, sy + u * ey, sz + u * ez))


def _hermite(x0, d0, x1, d1, T):
    """Per component (c0, c1, c2, c3) of x(u) = c0 + u (c1 + u (c2 + u c3)), the cubic with
    x(0) = x0, x(1) = x1 and dx/dt = d0, d1 at the ends (t = t_k + u T)."""
    return tuple((a, T * da, 3.0 * (b - a) - T * (2.0 * da + db), 2.0 * (a - b) + T * (da + db))
                 for a, da, b, db in zip(x0, d0, x1, d1))


def _horner(c, u):
    (a0, a1, a2, a3), (b0, b1, b2, b3), (c0, c1, c2, c3) = c
    return (a0 + u * (a1 + u * (a2 + u * a3)), b0 + u * (b1 + u * (b2 + u * b3)),
            c0 + u * (c1 + u * (c2 + u * c3)))


def _altitude(r) -> float:
    """Height above the WGS-84 ellipsoid, to first order in the flattening f: |r| - R (1 - f
    sin^2 phi) with phi the geocentric latitude (error of order f^2 R ~ 100 m, i.e. ~0.1 % in
    the density at 600 km, far below the exponential model's own error)."""
    rn = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    s = r[2] / rn
    return rn - orbit.R_EARTH * (1.0 - _FLATTENING * s * s)
