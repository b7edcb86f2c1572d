"""Geomagnetic field: IGRF-14 spherical-harmonic synthesis and the tilted (centred) dipole.

Model (IGRF-14, Alken et al. 2025 / the IAGA V-MOD release, DOI 10.5281/zenodo.14012302;
coefficients: data/IGRF14.shc, the public table, parsed at import):

    Phi(r, theta, phi) = a sum_{n=1..N} sum_{m=0..n} (a/r)^(n+1) (g_nm cos m phi + h_nm sin m phi) P_n^m(cos theta),
    B = -grad Phi,    a = 6371.2 km,  P_n^m Schmidt semi-normalised (no Condon-Shortley phase).

Time: g, h are linear in time between the 5-year epochs of the table. The last column (2030)
is the 2025 model plus five years of its secular variation, so between 2025 and 2030 (and, by
extrapolating the last segment, after 2030) the coefficients are g(2025) + SV (t - 2025).
t is the decimal year (timescales.decimal_year); accepted range 1900 .. 2035.

Synthesis: geocentric, directly in Earth-fixed Cartesian coordinates with the Cunningham /
Montenbruck & Gill recursion (Montenbruck & Gill, Satellite Orbits, 2000, eqs. 3.29-3.33, written
there for the gravity potential, which has the same exterior-harmonic form). With
V_nm = (a/r)^(n+1) P_nm(z/r) cos m lambda, W_nm = (a/r)^(n+1) P_nm(z/r) sin m lambda and the
unnormalised P_nm (Schmidt g, h converted once: g' = S_nm g, S_nm = sqrt((2 - d_m0)(n-m)!/(n+m)!)):

    V_00 = a/r, W_00 = 0
    V_mm = (2m-1) [(x a/r^2) V_m-1,m-1 - (y a/r^2) W_m-1,m-1],  W_mm = (2m-1) [(x a/r^2) W + (y a/r^2) V]
    V_nm = [(2n-1) (z a/r^2) V_n-1,m - (n+m-1) (a/r)^2 V_n-2,m] / (n-m)   (same for W)

and B = -grad Phi from eq. 3.33 (M&G's x_nm, y_nm, z_nm with C -> g', S -> h' and GM/R^2 -> 1):

    B_x = sum  g'_n0 V_n+1,1 (m = 0);  1/2 (g' V_n+1,m+1 + h' W_n+1,m+1) - 1/2 (n-m+2)(n-m+1) (g' V_n+1,m-1 + h' W_n+1,m-1)
    B_y = sum  g'_n0 W_n+1,1 (m = 0);  1/2 (g' W_n+1,m+1 - h' V_n+1,m+1) + 1/2 (n-m+2)(n-m+1) (g' W_n+1,m-1 - h' V_n+1,m-1)
    B_z = sum  (n-m+1) (g' V_n+1,m + h' W_n+1,m)

No trigonometric function and no division by sin(theta): the recursion is regular at the poles.
The coefficients of each V_nm, W_nm in B_x, B_y, B_z are gathered once per time segment into a
6 x 2K weight matrix (rows: B_x, B_y, B_z at the segment start, then their rates; columns: the K
V_nm, then the K W_nm; every segment's, once per process and degree), so one call is the
recursion (plain floats: it is sequential) plus the six weighted sums, exact in time (no
coefficient caching).

Order of the sums: each row is summed left to right from its first product,
(weights * vw).cumsum(axis=1)[:, -1] (numpy's accumulate is sequential by definition and the
elementwise products are correctly rounded). A matrix-vector product (weights.dot) would go to
BLAS, whose summation order depends on the CPU and the library build: the last bits would then
differ between machines, and no C code could reproduce them. With a defined order the Python
and the compiled field (field_kernel.c, and the plant's grid in plant_kernel.c, both through
env_kernel.h) give the same bits everywhere. The change against BLAS is round-off (<= 2e-11 nT,
2e-15 relative); the Python's sums cost ~6 us against BLAS's 0.5 (a field_I in C: 1.8 us).

Frames: field_ecef works in the Earth-fixed frame (IGRF's geocentric frame = ITRS); field_I
rotates r_I into it with frames.eci_to_ecef (precession + GMST) and rotates B back. That frame
is off by an angle phi < 35" (measured 7-9"), which moves B by at most 4 |B| phi (direction plus
position error times the 3|B|/r gradient): < 35 nT worst case, measured 1.5 nT.

Tilted dipole (kind 1): the degree-1 IGRF, B = (3 (m.r) r / r^2 - m) / r^3 with
m = a^3 (g11, h11, g10) (units T m^3), evaluated in closed form.

Accuracy: the synthesis reproduces the IGRF definition to round-off: 2e-11 nT against ppigrf
with the same coefficients (tests/test_env_geomagnetic.py). ppigrf interpolates in elapsed time
rather than decimal year; with each package's own convention the two differ by < 0.2 nT. IGRF itself represents the main field to ~10-100 nT
at LEO; crustal and external (magnetospheric) fields, tens to hundreds of nT, are not modelled.
Timing (one call, degree 13 / 8 / dipole) is reported in docs/environment.md.

Compiled: with field_kernel.so (fmus/common/kernels.py) the IGRF kind's field_I and field_ecef
run entirely in C (env_kernel.h: time scales, frames, segment, recursion, sums), the same bits;
outside the model's years the C declines and the Python below raises its ValueError. The C gets
the tables once, as pointers into the arrays field_tables() keeps (FieldTables).
"""
from __future__ import annotations

import ctypes
import functools
import math
import numbers
import os
from ctypes import c_double, c_int, c_int32, c_void_p

import numpy as np

from . import frames, kernels, timescales

REF_RADIUS = 6371200.0                 # m, IGRF reference radius a
MAX_DEGREE = 13
YEAR_MIN, YEAR_MAX = 1900.0, 2035.0    # table start; 5 years of SV extrapolation past 2030
_SHC = os.path.join(os.path.dirname(__file__), "data", "IGRF14.shc")


def read_shc(path: str = _SHC):
    """Parse a .shc table: (epochs, {(n, m): [g per epoch]}, {(n, m): [h per epoch]}), nT."""
    with open(path, encoding="ascii") as f:
        rows = [line.split() for line in f if line.strip() and not line.startswith("#")]
    n_min, n_max, n_times = (int(v) for v in rows[0][:3])
    epochs = [float(v) for v in rows[1]]
    if n_min != 1 or n_max < MAX_DEGREE or len(epochs) != n_times:
        raise ValueError(f"{path}: unexpected header {rows[0]}")
    g, h = {}, {}
    for row in rows[2:]:
        n, m = int(row[0]), int(row[1])
        values = [float(v) for v in row[2:]]
        if len(values) != n_times:
            raise ValueError(f"{path}: row {n} {m} has {len(values)} values, expected {n_times}")
        (g if m >= 0 else h)[(n, abs(m))] = values
    for n in range(1, n_max + 1):
        h[(n, 0)] = [0.0] * n_times
    return epochs, g, h


EPOCHS, G_NT, H_NT = read_shc()


def coefficients(year: float):
    """Interpolated (g, h) dicts in nT at a decimal year (linear; SV past the last epoch)."""
    k = _segment(year)
    f = (year - EPOCHS[k]) / (EPOCHS[k + 1] - EPOCHS[k])
    return ({key: v[k] + f * (v[k + 1] - v[k]) for key, v in G_NT.items()},
            {key: v[k] + f * (v[k + 1] - v[k]) for key, v in H_NT.items()})


def _segment(year: float) -> int:
    """Index k of the table segment [EPOCHS[k], EPOCHS[k+1]] used at `year` (the last one is
    extended to YEAR_MAX); ValueError outside the accepted range."""
    if not YEAR_MIN <= year <= YEAR_MAX:
        raise ValueError(f"date {year:.3f} outside the IGRF-14 range {YEAR_MIN:.0f} .. {YEAR_MAX:.0f}")
    k = 0
    while k + 2 < len(EPOCHS) and year >= EPOCHS[k + 1]:
        k += 1
    return k


def _schmidt(n: int, m: int) -> float:
    return math.sqrt((2.0 if m else 1.0) * math.factorial(n - m) / math.factorial(n + m))


def _weights(g, h, degree: int):
    """Coefficients of V_pk and W_pk (p = 0..degree+1, k = 0..p, column-major order: k outer,
    p inner) in (B_x, B_y, B_z), from Schmidt g, h in nT; result in T."""
    gp = {(n, m): 1e-9 * _schmidt(n, m) * g[(n, m)] for n in range(1, degree + 1) for m in range(n + 1)}
    hp = {(n, m): 1e-9 * _schmidt(n, m) * h[(n, m)] for n in range(1, degree + 1) for m in range(n + 1)}
    out = [[] for _ in range(6)]           # VX, WX, VY, WY, VZ, WZ
    for k in range(degree + 2):
        for p in range(k, degree + 2):
            n = p - 1                      # V_pk enters the terms of degree n = p - 1
            vx = wx = vy = wy = vz = wz = 0.0
            if n >= 1:
                if k == 1:                 # from m = 0
                    vx += gp[(n, 0)]
                    wy += gp[(n, 0)]
                if 2 <= k <= n + 1:        # from m = k - 1 >= 1, the V_n+1,m+1 terms
                    vx += 0.5 * gp[(n, k - 1)]
                    wx += 0.5 * hp[(n, k - 1)]
                    wy += 0.5 * gp[(n, k - 1)]
                    vy -= 0.5 * hp[(n, k - 1)]
                if k + 1 <= n:             # from m = k + 1, the V_n+1,m-1 terms
                    f = 0.5 * (n - k + 1) * (n - k)
                    vx -= f * gp[(n, k + 1)]
                    wx -= f * hp[(n, k + 1)]
                    wy += f * gp[(n, k + 1)]
                    vy -= f * hp[(n, k + 1)]
                if k <= n:                 # from m = k, the V_n+1,m terms
                    vz += (n - k + 1) * gp[(n, k)]
                    wz += (n - k + 1) * hp[(n, k)]
            for lst, val in zip(out, (vx, wx, vy, wy, vz, wz)):
                lst.append(val)
    return tuple(tuple(lst) for lst in out)


def _weight_matrix(start, rate):
    """Rows B_x, B_y, B_z of the weights at the segment start, then of their rates, each over
    (V_pk ..., W_pk ...), from two _weights() results."""
    return np.array([w[i] + w[i + 1] for w in (start, rate) for i in (0, 2, 4)])


@functools.lru_cache(maxsize=None)
def _segment_table(degree: int):
    """Every table segment's synthesis data at a truncation degree, computed once per process:
    (weight matrices, shape (segments, 6, 2K), read-only, of the weights at each segment start
    and their rates per year; dipole moments at the starts; their rates)."""
    weights, m0, m1 = [], [], []
    for k in range(len(EPOCHS) - 1):
        span = EPOCHS[k + 1] - EPOCHS[k]
        g0 = {key: v[k] for key, v in G_NT.items()}
        h0 = {key: v[k] for key, v in H_NT.items()}
        gr = {key: (v[k + 1] - v[k]) / span for key, v in G_NT.items()}
        hr = {key: (v[k + 1] - v[k]) / span for key, v in H_NT.items()}
        weights.append(_weight_matrix(_weights(g0, h0, degree), _weights(gr, hr, degree)))
        m0.append(_moment(g0, h0))
        m1.append(_moment(gr, hr))
    table = np.ascontiguousarray(weights)
    table.flags.writeable = False
    return table, tuple(m0), tuple(m1)


@functools.lru_cache(maxsize=None)
def _columns(degree: int):
    """Column recursion factors: per order m = 0 .. degree + 1, (2m-1) for the diagonal, then
    for n = m+1 .. degree + 1 the pair ((2n-1)/(n-m), (n+m-1)/(n-m))."""
    n1 = degree + 1
    return tuple((2.0 * m - 1.0, tuple(((2.0 * n - 1.0) / (n - m), (n + m - 1.0) / (n - m))
                                       for n in range(m + 1, n1 + 1)))
                 for m in range(n1 + 1))


class FieldTables(ctypes.Structure):
    """env_kernel.h's env_field_tables: the IGRF tables of one degree for the C field."""
    _fields_ = [("factors", c_void_p), ("weights", c_void_p), ("epochs", c_void_p),
                ("degree", c_int32), ("n_epochs", c_int32)]


@functools.lru_cache(maxsize=None)
def field_tables(degree: int) -> FieldTables:
    """The C field's tables at a degree: pointers into arrays that this cache keeps alive for
    the process (a kernel may copy the struct: the pointers stay valid)."""
    factors = np.array([x for c_mm, col in _columns(degree) for x in (c_mm, *[c for pair in col for c in pair])])
    weights = _segment_table(degree)[0]
    epochs = np.array(EPOCHS)
    tables = FieldTables(factors.ctypes.data, weights.ctypes.data, epochs.ctypes.data, degree, len(EPOCHS))
    tables.arrays = (factors, weights, epochs)
    return tables


def _moment(g, h):
    a3 = 1e-9 * REF_RADIUS ** 3
    return (a3 * g[(1, 1)], a3 * h[(1, 1)], a3 * g[(1, 0)])


def dipole_field(m, r):
    """Centred dipole B = (3 (m.r) r / r^2 - m) / r^3 (T) for m in T m^3, any frame."""
    mx, my, mz = m
    x, y, z = r
    r2 = x * x + y * y + z * z
    inv_r3 = 1.0 / (r2 * math.sqrt(r2))
    k = 3.0 * (mx * x + my * y + mz * z) / r2
    return ((k * x - mx) * inv_r3, (k * y - my) * inv_r3, (k * z - mz) * inv_r3)


class FieldModel:
    """IGRF-14 (kind 0, truncated at `degree`) or tilted dipole (kind 1) field."""

    def __init__(self, kind: int = 0, degree: int = MAX_DEGREE):
        if kind not in (0, 1):
            raise ValueError(f"field model kind {kind!r} invalid: 0 (IGRF) or 1 (tilted dipole)")
        if kind == 0 and (not isinstance(degree, numbers.Integral) or isinstance(degree, bool)
                          or not 1 <= degree <= MAX_DEGREE):
            raise ValueError(f"IGRF degree {degree!r} invalid: integer 1 .. {MAX_DEGREE}")
        self.kind, self.degree = kind, (int(degree) if kind == 0 else 1)
        self._columns = _columns(self.degree)
        self._bind_kernel()

    # field_I and field_ecef of the IGRF kind run in field_kernel.c when it is there (the same
    # bits): each call returns 0 with B in self._B, or 1 outside the model's years.
    _C_ATTRS = ("_c_I", "_c_ecef", "_B")

    def _bind_kernel(self):
        lib = kernels.load("field_kernel") if self.kind == 0 else None
        self._c_I = self._c_ecef = None
        if lib is not None:
            self._B = (c_double * 3)()
            head = (ctypes.addressof(field_tables(self.degree)), ctypes.addressof(self._B))
            for attr, name in (("_c_I", "field_kernel_I"), ("_c_ecef", "field_kernel_ecef")):
                fn = getattr(lib, name)
                fn.argtypes, fn.restype = (c_void_p, c_void_p) + (c_double,) * 4, c_int
                setattr(self, attr, functools.partial(fn, *head))

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k not in self._C_ATTRS}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._bind_kernel()

    # ---------------------------------------------------------------- time
    def _segment_data(self, year: float):
        """The time segment of `year` in the table: (synthesis weight matrix of the weights at
        the segment start and their rates per year, dipole moment at the start, its rate,
        segment start year)."""
        k = _segment(year)
        weights, m0, m1 = _segment_table(self.degree)
        return weights[k], m0[k], m1[k], EPOCHS[k]

    def dipole_moment(self, decimal_year: float):
        """Earth-fixed dipole vector m = a^3 (g11, h11, g10) (T m^3) of the degree-1 field."""
        _, m0, m1, t0 = self._segment_data(decimal_year)
        dt = decimal_year - t0
        return (m0[0] + dt * m1[0], m0[1] + dt * m1[1], m0[2] + dt * m1[2])

    # ---------------------------------------------------------------- field
    def field_ecef(self, r_ecef, decimal_year: float):
        """B (T) in the Earth-fixed frame at the Earth-fixed position r_ecef (m)."""
        if self.kind == 1:
            return dipole_field(self.dipole_moment(decimal_year), r_ecef)
        x, y, z = r_ecef
        if self._c_ecef is not None and not self._c_ecef(x, y, z, decimal_year):
            B = self._B
            return (B[0], B[1], B[2])
        weights, _, _, t0 = self._segment_data(decimal_year)
        r2 = x * x + y * y + z * z
        k = REF_RADIUS / r2
        xa, ya, za, a2 = x * k, y * k, z * k, REF_RADIUS * k
        vs, ws = [], []
        v_put, w_put = vs.append, ws.append
        vd, wd = REF_RADIUS / math.sqrt(r2), 0.0       # V_00, W_00
        for m, (c_mm, column) in enumerate(self._columns):
            if m:
                vd, wd = c_mm * (xa * vd - ya * wd), c_mm * (xa * wd + ya * vd)
            v_put(vd)
            w_put(wd)
            v1, w1, v2, w2 = vd, wd, 0.0, 0.0
            for c1, c2 in column:
                f1, f2 = c1 * za, c2 * a2
                v1, v2 = f1 * v1 - f2 * v2, v1
                w1, w2 = f1 * w1 - f2 * w2, w1
                v_put(v1)
                w_put(w1)
        vs += ws
        return self._weighted(weights, np.fromiter(vs, float, len(vs)), decimal_year - t0)

    @staticmethod
    def _weighted(weights, vw, dt):
        """B from the harmonics (V then W) and the time since the segment start; each row
        summed in order (module doc: not weights.dot, whose order is BLAS's)."""
        bx, by, bz, rx, ry, rz = (weights * vw).cumsum(axis=1)[:, -1].tolist()
        return (bx + dt * rx, by + dt * ry, bz + dt * rz)

    def field_I(self, r_I, jd_utc: float):
        """B (T) in the inertial frame at the inertial position r_I (m), UTC Julian date."""
        x, y, z = r_I
        if self._c_I is not None and not self._c_I(x, y, z, jd_utc):
            B = self._B
            return (B[0], B[1], B[2])
        c = frames.eci_to_ecef(jd_utc)
        r_e = (c[0][0] * x + c[0][1] * y + c[0][2] * z,
               c[1][0] * x + c[1][1] * y + c[1][2] * z,
               c[2][0] * x + c[2][1] * y + c[2][2] * z)
        bx, by, bz = self.field_ecef(r_e, timescales.decimal_year(jd_utc))
        return (c[0][0] * bx + c[1][0] * by + c[2][0] * bz,
                c[0][1] * bx + c[1][1] * by + c[2][1] * bz,
                c[0][2] * bx + c[1][2] * by + c[2][2] * bz)
