/* orbit.c: Keplerian elements <-> inertial state, two-body + J2 gravity, period, J2 nodal rate.

   Frame: the inertial frame I (GCRF, treated as J2000; frames.h). Units m, m/s, rad.

   Elements -> state (Vallado 4th ed., Alg. 10 "COE2RV"): with p = a (1 - e^2),

       r_PQW = p / (1 + e cos nu) (cos nu, sin nu, 0),  v_PQW = sqrt(mu / p) (-sin nu, e + cos nu, 0),
       r_I = R3(-raan) R1(-i) R3(-argp) r_PQW  (same for v).

   State -> elements (Vallado Alg. 9 "RV2COE"), with the usual conventions at the singular
   geometries so that the round trip r, v -> elements -> r, v is exact (no NaN):
     * circular (e < 1e-11): argp = 0 and nu is the argument of latitude u;
     * equatorial (sin i < 1e-11): raan = 0 and argp is the longitude of periapsis;
     * circular equatorial: raan = argp = 0 and nu is the true longitude.
   All angles in [0, 2 pi), i in [0, pi]. Elliptic orbits only (0 <= e < 1).

   Gravity (Vallado eq. 8-30 for the zonal J2 term; Montenbruck & Gill eq. 3.33 give the same):

       a = -mu r / |r|^3 - (3/2) J2 mu R^2 / |r|^5 ((1 - 5 z^2/r^2) x, (1 - 5 z^2/r^2) y, (3 - 5 z^2/r^2) z)

   written in I, i.e. with the Earth's figure axis taken as the I z axis: precession since J2000
   tilts the true pole by about 0.006 deg per decade, a relative error of order 1e-4 in the J2
   term itself.

   Secular nodal regression (Vallado eq. 9-41): raan_dot = -(3/2) n J2 (R/p)^2 cos i,
   n = sqrt(mu/a^3).

   RK4 step (the plant's environment grid and the flight software's onboard propagator):
   k1 = (v, a(r)), k2 = (v + dt/2 a1, a(r + dt/2 v)), k3 = (v + dt/2 a2, a(r + dt/2 v2)),
   k4 = (v + dt a3, a(r + dt v3)); r += dt/6 (v + 2 (v2 + v3) + v4), v += dt/6 (a1 + 2 (a2 + a3) + a4). */
#include <math.h>

#include "orbit.h"
#include "pyfloat.h"

#define TWO_PI (2.0 * 3.141592653589793)
#define SMALL 1e-11

double orbit_period(double a, double mu)
{
    return TWO_PI * sqrt(a * a * a / mu);
}

double orbit_raan_rate_j2(double a, double e, double i)
{
    const double p = a * (1.0 - e * e);
    const double n = sqrt(MU_EARTH / (a * a * a));
    return -1.5 * n * J2 * py_pow(R_EARTH / p, 2.0) * cos(i);
}

void orbit_elements_to_rv(double a, double e, double i, double raan, double argp, double nu, double mu,
                          double r[3], double v[3])
{
    const double p = a * (1.0 - e * e);
    const double cn = cos(nu), sn = sin(nu);
    const double rr = p / (1.0 + e * cn);
    const double vk = sqrt(mu / p);
    const double rp = rr * cn, rq = rr * sn, vp = -vk * sn, vq = vk * (e + cn);
    const double cO = cos(raan), sO = sin(raan), cw = cos(argp), sw = sin(argp), ci = cos(i), si = sin(i);
    /* columns P and Q of R3(-raan) R1(-i) R3(-argp) */
    const double px = cO * cw - sO * sw * ci, py = sO * cw + cO * sw * ci, pz = sw * si;
    const double qx = -cO * sw - sO * cw * ci, qy = -sO * sw + cO * cw * ci, qz = cw * si;
    r[0] = px * rp + qx * rq;
    r[1] = py * rp + qy * rq;
    r[2] = pz * rp + qz * rq;
    v[0] = px * vp + qx * vq;
    v[1] = py * vp + qy * vq;
    v[2] = pz * vp + qz * vq;
}

/* acos clipped to [-1, 1] (Python's max(-1.0, min(1.0, x))), mirrored to (pi, 2 pi) when
   sin_sign < 0 */
static double angle(double cos_value, double sin_sign)
{
    double c = cos_value < 1.0 ? cos_value : 1.0;
    c = c > -1.0 ? c : -1.0;
    const double ang = acos(c);
    return sin_sign < 0.0 ? TWO_PI - ang : ang;
}

void orbit_rv_to_elements(const double r[3], const double v[3], double mu, double el[6])
{
    const double rx = r[0], ry = r[1], rz = r[2], vx = v[0], vy = v[1], vz = v[2];
    const double rn = sqrt(rx * rx + ry * ry + rz * rz);
    const double v2 = vx * vx + vy * vy + vz * vz;
    const double hx = ry * vz - rz * vy, hy = rz * vx - rx * vz, hz = rx * vy - ry * vx;
    const double hn = sqrt(hx * hx + hy * hy + hz * hz);
    const double rv = rx * vx + ry * vy + rz * vz;
    /* eccentricity vector e = ((v^2 - mu/r) r - (r.v) v) / mu */
    const double k = v2 - mu / rn;
    const double ex = (k * rx - rv * vx) / mu, ey = (k * ry - rv * vy) / mu, ez = (k * rz - rv * vz) / mu;
    const double e = sqrt(ex * ex + ey * ey + ez * ez);
    const double a = 1.0 / (2.0 / rn - v2 / mu);
    double ci = hz / hn;
    ci = ci < 1.0 ? ci : 1.0;
    const double i = acos(ci > -1.0 ? ci : -1.0);
    double nx = -hy, ny = hx;              /* node vector z x h */
    double nn = py_hypot(nx, ny);
    const int equatorial = nn < SMALL * hn, circular = e < SMALL;
    double raan, argp, ref[3];
    if (equatorial) {
        raan = 0.0;
        nx = 1.0; ny = 0.0; nn = 1.0;      /* measure from the I x axis */
    } else {
        raan = angle(nx / nn, ny);
    }
    /* in-plane reference direction of the angles below */
    const double retro = hz >= 0.0 ? 1.0 : -1.0;
    if (circular) {
        argp = 0.0;
        ref[0] = nx / nn; ref[1] = ny / nn; ref[2] = 0.0;
    } else {
        const double nd = (nx * ex + ny * ey) / (nn * e);
        argp = equatorial ? angle(nd, retro * ey) : angle(nd, ez);   /* longitude of periapsis when equatorial */
        ref[0] = ex / e; ref[1] = ey / e; ref[2] = ez / e;
    }
    /* true anomaly measured from ref in the sense of motion: sin from (ref x r).h */
    const double c = (ref[0] * rx + ref[1] * ry + ref[2] * rz) / rn;
    const double sx = ref[1] * rz - ref[2] * ry, sy = ref[2] * rx - ref[0] * rz, sz = ref[0] * ry - ref[1] * rx;
    el[0] = a;
    el[1] = e;
    el[2] = i;
    el[3] = raan;
    el[4] = argp;
    el[5] = angle(c, sx * hx + sy * hy + sz * hz);
}

void orbit_gravity_accel(const double r[3], int j2_on, double a[3])
{
    const double x = r[0], y = r[1], z = r[2];
    const double r2 = x * x + y * y + z * z, rn = sqrt(r2), k = -MU_EARTH / (r2 * rn);
    if (!j2_on) {
        a[0] = k * x;
        a[1] = k * y;
        a[2] = k * z;
        return;
    }
    const double z2 = 5.0 * z * z / r2;
    const double kj = 1.5 * J2 * R_EARTH * R_EARTH / r2 * k;    /* k < 0 carries the minus sign */
    a[0] = k * x + kj * (1.0 - z2) * x;
    a[1] = k * y + kj * (1.0 - z2) * y;
    a[2] = k * z + kj * (3.0 - z2) * z;
}

void orbit_rk4_step(const double r[3], const double v[3], double dt, int j2_on, double r_out[3],
                    double v_out[3])
{
    const double hh = 0.5 * dt;
    double x[3], a1[3], a2[3], a3[3], a4[3], v2[3], v3[3], v4[3];
    orbit_gravity_accel(r, j2_on, a1);
    for (int k = 0; k < 3; k++) x[k] = r[k] + hh * v[k];
    orbit_gravity_accel(x, j2_on, a2);
    for (int k = 0; k < 3; k++) v2[k] = v[k] + hh * a1[k];
    for (int k = 0; k < 3; k++) x[k] = r[k] + hh * v2[k];
    orbit_gravity_accel(x, j2_on, a3);
    for (int k = 0; k < 3; k++) v3[k] = v[k] + hh * a2[k];
    for (int k = 0; k < 3; k++) x[k] = r[k] + dt * v3[k];
    orbit_gravity_accel(x, j2_on, a4);
    for (int k = 0; k < 3; k++) v4[k] = v[k] + dt * a3[k];
    const double s = dt / 6.0;
    for (int k = 0; k < 3; k++) {
        const double rk = r[k] + s * (v[k] + 2.0 * (v2[k] + v3[k]) + v4[k]);
        const double vk = v[k] + s * (a1[k] + 2.0 * (a2[k] + a3[k]) + a4[k]);
        r_out[k] = rk;
        v_out[k] = vk;
    }
}
