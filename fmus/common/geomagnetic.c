/* geomagnetic.c: the geomagnetic field, IGRF-14 spherical-harmonic synthesis and the tilted
   (centred) dipole.

   Model (IGRF-14, Alken et al. 2025 / the IAGA V-MOD release, DOI 10.5281/zenodo.14012302;
   coefficients: igrf14_table.h, generated from data/IGRF14.shc, the public table):

       Phi(r, theta, phi) = a sum_{n=1..N} sum_{m=0..n} (a/r)^(n+1) (g_nm cos m phi + h_nm sin m phi) P_n^m(cos theta),
       B = -grad Phi,    a = 6371.2 km,  P_n^m Schmidt semi-normalised (no Condon-Shortley phase).

   Time: g, h are linear in time between the 5-year epochs of the table. The last column (2030)
   is the 2025 model plus five years of its secular variation, so between 2025 and 2030 (and, by
   extrapolating the last segment, after 2030) the coefficients are g(2025) + SV (t - 2025).
   t is the decimal year (ts_decimal_year); accepted range 1900 .. 2035.

   Synthesis: geocentric, directly in Earth-fixed Cartesian coordinates with the Cunningham /
   Montenbruck & Gill recursion (Montenbruck & Gill, Satellite Orbits, 2000, eqs. 3.29-3.33,
   written there for the gravity potential, which has the same exterior-harmonic form). With
   V_nm = (a/r)^(n+1) P_nm(z/r) cos m lambda, W_nm = (a/r)^(n+1) P_nm(z/r) sin m lambda and the
   unnormalised P_nm (Schmidt g, h converted: g' = S_nm g, S_nm = sqrt((2 - d_m0)(n-m)!/(n+m)!)):

       V_00 = a/r, W_00 = 0
       V_mm = (2m-1) [(x a/r^2) V_m-1,m-1 - (y a/r^2) W_m-1,m-1],  W_mm = (2m-1) [(x a/r^2) W + (y a/r^2) V]
       V_nm = [(2n-1) (z a/r^2) V_n-1,m - (n+m-1) (a/r)^2 V_n-2,m] / (n-m)   (same for W)

   and B = -grad Phi from eq. 3.33 (M&G's x_nm, y_nm, z_nm with C -> g', S -> h', GM/R^2 -> 1):

       B_x = sum  g'_n0 V_n+1,1 (m = 0);  1/2 (g' V_n+1,m+1 + h' W_n+1,m+1) - 1/2 (n-m+2)(n-m+1) (g' V_n+1,m-1 + h' W_n+1,m-1)
       B_y = sum  g'_n0 W_n+1,1 (m = 0);  1/2 (g' W_n+1,m+1 - h' V_n+1,m+1) + 1/2 (n-m+2)(n-m+1) (g' W_n+1,m-1 - h' V_n+1,m-1)
       B_z = sum  (n-m+1) (g' V_n+1,m + h' W_n+1,m)

   No trigonometric function and no division by sin(theta): the recursion is regular at the
   poles. The coefficients of each V_nm, W_nm in B_x, B_y, B_z are gathered into a 6 x 2L weight
   matrix per time segment (rows: B_x, B_y, B_z at the segment start, then their rates; columns:
   the L V_nm, then the L W_nm). A GeoField holds the matrix of the segment it last worked in and
   rebuilds it when a date falls in another (the Python builds every segment's once per
   process: the same numbers), so one call is the recursion plus six weighted sums, exact in
   time. Each row is summed left to right from its first product (numpy's cumsum in the Python,
   sequential by definition), so the bits do not depend on a BLAS.

   Frames: geo_field_ecef works in the Earth-fixed frame (IGRF's geocentric frame = ITRS);
   geo_field_I rotates r_I into it with frames_eci_to_ecef (precession + GMST) and rotates B
   back. That frame is off by an angle phi < 35" (measured 7-9"), which moves B by at most
   4 |B| phi (direction plus position error times the 3|B|/r gradient): < 35 nT worst case,
   measured 1.5 nT.

   Tilted dipole (GEO_DIPOLE): the degree-1 IGRF, B = (3 (m.r) r / r^2 - m) / r^3 with
   m = a^3 (g11, h11, g10) (T m^3), evaluated in closed form.

   Accuracy: the synthesis reproduces the IGRF definition to round-off: 2e-11 nT against ppigrf
   with the same coefficients (tests/models/common/test_geomagnetic.py). ppigrf interpolates in elapsed
   time rather than decimal year; with each package's own convention the two differ by < 0.2 nT.
   IGRF itself represents the main field to ~10-100 nT at LEO; crustal and external
   (magnetospheric) fields, tens to hundreds of nT, are not modelled. */
#include <math.h>

#include "frames.h"
#include "geomagnetic.h"
#include "igrf14_table.h"
#include "rotation.h"
#include "timescales.h"

int geo_init(GeoField *f, int kind, int degree)
{
    if (kind != GEO_IGRF && kind != GEO_DIPOLE) return 1;
    if (kind == GEO_IGRF && !(1 <= degree && degree <= GEO_MAX_DEGREE)) return 1;
    f->kind = kind;
    f->degree = kind == GEO_IGRF ? degree : 1;
    f->segment = -1;
    const int n1 = f->degree + 1;
    f->n_harmonics = (n1 + 1) * (n1 + 2) / 2;
    /* per order m: (2m-1), then for n = m+1 .. degree+1 the pair ((2n-1)/(n-m), (n+m-1)/(n-m)) */
    double *c = f->factors;
    for (int m = 0; m <= n1; m++) {
        *c++ = 2.0 * m - 1.0;
        for (int n = m + 1; n <= n1; n++) {
            *c++ = (2.0 * n - 1.0) / (n - m);
            *c++ = ((double)(n + m) - 1.0) / (n - m);
        }
    }
    return 0;
}

int geo_segment(double year)
{
    if (!(GEO_YEAR_MIN <= year && year <= GEO_YEAR_MAX)) return -1;
    int k = 0;
    while (k + 2 < IGRF_N_EPOCHS && year >= IGRF_EPOCHS[k + 1]) k++;
    return k;
}

/* the coefficient row (n, m) at the start of segment k (rate 0) or its rate per year (rate 1) */
static double coefficient(const double table[IGRF_N_ROWS][IGRF_N_EPOCHS], int n, int m, int k, int rate)
{
    const double *v = table[IGRF_ROW(n, m)];
    return rate ? (v[k + 1] - v[k]) / (IGRF_EPOCHS[k + 1] - IGRF_EPOCHS[k]) : v[k];
}

/* The weights of segment k (geomagnetic._weights and _weight_matrix): of V_pk and W_pk
   (column-major order: k outer, p = k .. degree + 1 inner) in B_x, B_y, B_z, from the
   unnormalised g', h' in T. */
static void segment_weights(GeoField *f, int seg)
{
    const int deg = f->degree, L = f->n_harmonics;
    for (int rate = 0; rate < 2; rate++) {
        double gp[IGRF_N_ROWS], hp[IGRF_N_ROWS];
        for (int n = 1; n <= deg; n++)
            for (int m = 0; m <= n; m++) {
                const int i = IGRF_ROW(n, m);
                gp[i] = 1e-9 * IGRF_SCHMIDT[i] * coefficient(IGRF_G, n, m, seg, rate);
                hp[i] = 1e-9 * IGRF_SCHMIDT[i] * coefficient(IGRF_H, n, m, seg, rate);
            }
#define GP(n, m) gp[IGRF_ROW(n, m)]
#define HP(n, m) hp[IGRF_ROW(n, m)]
        double *bx = f->weights[3 * rate], *by = f->weights[3 * rate + 1], *bz = f->weights[3 * rate + 2];
        int col = 0;
        for (int k = 0; k <= deg + 1; k++)
            for (int p = k; p <= deg + 1; p++, col++) {
                const int n = p - 1;   /* V_pk enters the terms of degree n = p - 1 */
                double vx = 0.0, wx = 0.0, vy = 0.0, wy = 0.0, vz = 0.0, wz = 0.0;
                if (n >= 1) {
                    if (k == 1) {          /* from m = 0 */
                        vx += GP(n, 0);
                        wy += GP(n, 0);
                    }
                    if (2 <= k && k <= n + 1) {   /* from m = k - 1 >= 1, the V_n+1,m+1 terms */
                        vx += 0.5 * GP(n, k - 1);
                        wx += 0.5 * HP(n, k - 1);
                        wy += 0.5 * GP(n, k - 1);
                        vy -= 0.5 * HP(n, k - 1);
                    }
                    if (k + 1 <= n) {      /* from m = k + 1, the V_n+1,m-1 terms */
                        const double c = 0.5 * (n - k + 1) * (n - k);
                        vx -= c * GP(n, k + 1);
                        wx -= c * HP(n, k + 1);
                        wy += c * GP(n, k + 1);
                        vy -= c * HP(n, k + 1);
                    }
                    if (k <= n) {          /* from m = k, the V_n+1,m terms */
                        vz += (n - k + 1) * GP(n, k);
                        wz += (n - k + 1) * HP(n, k);
                    }
                }
                bx[col] = vx;
                bx[L + col] = wx;
                by[col] = vy;
                by[L + col] = wy;
                bz[col] = vz;
                bz[L + col] = wz;
            }
#undef GP
#undef HP
    }
    f->segment = seg;
}

/* The harmonics V_pk then W_pk (L each) at the Earth-fixed position r by their column
   recursions, in the order of the weights' columns. */
static void harmonics(const GeoField *f, const double r[3], double *out)
{
    const int n1 = f->degree + 1, L = f->n_harmonics;
    const double *c = f->factors;
    const double x = r[0], y = r[1], z = r[2];
    const double r2 = x * x + y * y + z * z, k = GEO_REF_RADIUS / r2;
    const double xa = x * k, ya = y * k, za = z * k, a2 = GEO_REF_RADIUS * k;
    double vd = GEO_REF_RADIUS / sqrt(r2), wd = 0.0;   /* V_00, W_00 */
    int i = 0;
    for (int m = 0; m <= n1; m++) {
        const double c_mm = *c++;
        if (m) {
            const double v = c_mm * (xa * vd - ya * wd), w = c_mm * (xa * wd + ya * vd);
            vd = v;
            wd = w;
        }
        out[i] = vd;
        out[L + i] = wd;
        i++;
        double v1 = vd, w1 = wd, v2 = 0.0, w2 = 0.0;
        for (int n = m + 1; n <= n1; n++) {
            const double f1 = c[0] * za, f2 = c[1] * a2;
            c += 2;
            const double v = f1 * v1 - f2 * v2, w = f1 * w1 - f2 * w2;
            v2 = v1;
            v1 = v;
            w2 = w1;
            w1 = w;
            out[i] = v1;
            out[L + i] = w1;
            i++;
        }
    }
}

int geo_dipole_moment(double year, double m[3])
{
    const int k = geo_segment(year);
    if (k < 0) return 1;
    const double dt = year - IGRF_EPOCHS[k], a3 = IGRF_DIPOLE_SCALE;
    const double m0[3] = {a3 * coefficient(IGRF_G, 1, 1, k, 0), a3 * coefficient(IGRF_H, 1, 1, k, 0),
                          a3 * coefficient(IGRF_G, 1, 0, k, 0)};
    const double m1[3] = {a3 * coefficient(IGRF_G, 1, 1, k, 1), a3 * coefficient(IGRF_H, 1, 1, k, 1),
                          a3 * coefficient(IGRF_G, 1, 0, k, 1)};
    for (int i = 0; i < 3; i++) m[i] = m0[i] + dt * m1[i];
    return 0;
}

void geo_dipole_field(const double m[3], const double r[3], double B[3])
{
    const double mx = m[0], my = m[1], mz = m[2], x = r[0], y = r[1], z = r[2];
    const double r2 = x * x + y * y + z * z;
    const double inv_r3 = 1.0 / (r2 * sqrt(r2));
    const double k = 3.0 * (mx * x + my * y + mz * z) / r2;
    B[0] = (k * x - mx) * inv_r3;
    B[1] = (k * y - my) * inv_r3;
    B[2] = (k * z - mz) * inv_r3;
}

int geo_field_ecef(GeoField *f, const double r_ecef[3], double year, double B[3])
{
    if (f->kind == GEO_DIPOLE) {
        double m[3];
        if (geo_dipole_moment(year, m)) return 1;
        geo_dipole_field(m, r_ecef, B);
        return 0;
    }
    const int k = geo_segment(year);
    if (k < 0) return 1;
    if (k != f->segment) segment_weights(f, k);
    const int n = 2 * f->n_harmonics;
    double vw[2 * GEO_MAX_HARMONICS], s[6];
    harmonics(f, r_ecef, vw);
    for (int i = 0; i < 6; i++) {
        const double *row = f->weights[i];
        double acc = row[0] * vw[0];
        for (int j = 1; j < n; j++) acc = acc + row[j] * vw[j];
        s[i] = acc;
    }
    const double dt = year - IGRF_EPOCHS[k];
    B[0] = s[0] + dt * s[3];
    B[1] = s[1] + dt * s[4];
    B[2] = s[2] + dt * s[5];
    return 0;
}

int geo_field_I(GeoField *f, const double r_I[3], double jd_utc, double B[3])
{
    if (!(fabs(jd_utc) < TS_JD_LIMIT)) return 1;   /* far outside the years; the day numbers fit */
    double c[9], r_e[3], b[3];
    frames_eci_to_ecef(jd_utc, c);
    rot_mv(c, r_I, r_e);
    if (geo_field_ecef(f, r_e, ts_decimal_year(jd_utc), b)) return 1;
    rot_mtv(c, b, B);
    return 0;
}
