"""IGRF-14 synthesis and tilted dipole (fmus/common/geomagnetic.c) against ppigrf (an independent
implementation of the same public coefficient table) and the closed-form dipole."""
import datetime as dt
import math
import warnings

import numpy as np
import pytest

ppigrf = pytest.importorskip("ppigrf")

from support import ROOT  # noqa: E402
from support.common import C  # noqa: E402

frames = ts = C
SHC = ROOT / "fmus" / "common" / "data" / "IGRF14.shc"

WGS84_A, WGS84_E2 = 6378137.0, 0.00669437999014   # ppigrf's ellipsoid

# (geocentric colatitude deg, east longitude deg, altitude above the reference sphere km, UTC)
POINTS_GC = [
    (40.0, 30.0, 500.0, "2025-06-01T00:00:00"),
    (100.0, 200.0, 630.0, "2027-01-01T12:00:00"),
    (10.0, -60.0, 0.0, "2029-03-03T00:00:00"),
    (170.0, 120.0, 1000.0, "2026-07-15T06:00:00"),
    (65.0, 315.0, 250.0, "2028-02-29T18:30:00"),   # near the South Atlantic anomaly
    (90.0, 0.0, 779.0, "2025-01-01T00:00:00"),     # on a table epoch
    (0.5, 45.0, 400.0, "2026-11-30T23:00:00"),     # half a degree from the pole
]
# (geodetic latitude deg, longitude deg, height above the ellipsoid km, UTC)
POINTS_GD = [
    (-23.2, -45.9, 630.0, "2026-03-20T00:00:00"),
    (71.0, 10.0, 800.0, "2027-09-09T09:09:09"),
    (-89.0, 77.0, 0.0, "2025-02-02T02:02:02"),
    (5.0, 180.0, 1000.0, "2029-12-01T00:00:00"),
    (45.0, -120.0, 120.0, "2028-06-06T06:06:06"),
    (-60.0, 300.0, 350.0, "2025-10-10T10:10:10"),
]


def _ppigrf_gc(r_km, theta, phi, iso, max_degree=13):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = ppigrf.igrf_gc(r_km, theta, phi, dt.datetime.fromisoformat(iso), max_degree=max_degree)
    return [float(np.ravel(c)[0]) for c in out]           # Br, Btheta, Bphi (nT)


def _spherical_basis(theta, phi):
    st, ct, sp, cp = math.sin(theta), math.cos(theta), math.sin(phi), math.cos(phi)
    return (np.array([st * cp, st * sp, ct]), np.array([ct * cp, ct * sp, -st]), np.array([-sp, cp, 0.0]))


def ppigrf_year(iso):
    """The decimal year at which our model uses the coefficients ppigrf uses at `iso`.

    ppigrf interpolates linearly in elapsed time between the table's Jan-1 epochs (pandas
    'time' interpolation); IGRF's convention, used here, is linear in decimal year. The two
    differ by up to ~1 day in a 1826-day segment, i.e. up to ~0.4 nT where the secular
    variation is strongest; comparing at the same coefficients isolates the synthesis."""
    t = dt.datetime.fromisoformat(iso)
    y0 = 5 * (t.year // 5)
    start, end = dt.datetime(y0, 1, 1), dt.datetime(y0 + 5, 1, 1)
    return y0 + 5.0 * (t - start) / (end - start)


def _ours_gc(model, r_km, theta_deg, phi_deg, iso):
    th, ph = math.radians(theta_deg), math.radians(phi_deg)
    e_r, e_t, e_p = _spherical_basis(th, ph)
    b = np.array(C.field_ecef(model, tuple(r_km * 1e3 * e_r), ppigrf_year(iso))) * 1e9
    return [b @ e_r, b @ e_t, b @ e_p]


TOL_NT = 1e-6    # same coefficients, two syntheses: round-off level (measured 2e-11 nT)


@pytest.mark.parametrize("theta,phi,alt,iso", POINTS_GC)
def test_igrf_geocentric_matches_ppigrf(theta, phi, alt, iso):
    r_km = 6371.2 + alt
    ref = _ppigrf_gc(r_km, theta, phi, iso)
    ours = _ours_gc(C.GeoField(0, 13), r_km, theta, phi, iso)
    assert np.max(np.abs(np.subtract(ours, ref))) < TOL_NT


def test_igrf_on_a_table_epoch_is_round_off_exact():
    ref = _ppigrf_gc(7000.0, 33.0, 44.0, "2025-01-01T00:00:00")
    ours = _ours_gc(C.GeoField(0, 13), 7000.0, 33.0, 44.0, "2025-01-01T00:00:00")
    assert np.max(np.abs(np.subtract(ours, ref))) < 1e-6


@pytest.mark.parametrize("degree", [1, 2, 5, 8, 12])
def test_igrf_truncation_degree_matches_ppigrf(degree):
    ref = _ppigrf_gc(6371.2 + 630.0, 70.0, 250.0, "2026-03-20T00:00:00", max_degree=degree)
    ours = _ours_gc(C.GeoField(0, degree), 6371.2 + 630.0, 70.0, 250.0, "2026-03-20T00:00:00")
    assert np.max(np.abs(np.subtract(ours, ref))) < TOL_NT


def _geodetic_to_ecef(lat, lon, h):
    n = WGS84_A / math.sqrt(1.0 - WGS84_E2 * math.sin(lat) ** 2)
    return np.array([(n + h) * math.cos(lat) * math.cos(lon), (n + h) * math.cos(lat) * math.sin(lon),
                     (n * (1.0 - WGS84_E2) + h) * math.sin(lat)])


@pytest.mark.parametrize("lat,lon,h,iso", POINTS_GD)
def test_igrf_geodetic_matches_ppigrf(lat, lon, h, iso):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        be, bn, bu = (float(np.ravel(c)[0]) for c in
                      ppigrf.igrf(lon, lat, h, dt.datetime.fromisoformat(iso)))
    la, lo = math.radians(lat), math.radians(lon)
    east = np.array([-math.sin(lo), math.cos(lo), 0.0])
    north = np.array([-math.sin(la) * math.cos(lo), -math.sin(la) * math.sin(lo), math.cos(la)])
    up = np.array([math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la)])
    ref = be * east + bn * north + bu * up
    r = _geodetic_to_ecef(la, lo, h * 1e3)
    ours = np.array(C.field_ecef(C.GeoField(), tuple(r), ppigrf_year(iso))) * 1e9
    # ppigrf's geocentric <-> geodetic conversions are series (Olsen); measured 3e-4 nT
    assert np.max(np.abs(ours - ref)) < 2e-3


def test_decimal_year_convention_differs_from_ppigrf_by_under_half_a_nT():
    """The brief's 10 nT requirement, with our own (IGRF) time convention."""
    model = C.GeoField()
    worst = 0.0
    for theta, phi, alt, iso in POINTS_GC:
        r_km = 6371.2 + alt
        th, ph = math.radians(theta), math.radians(phi)
        e_r, e_t, e_p = _spherical_basis(th, ph)
        b = np.array(C.field_ecef(model, tuple(r_km * 1e3 * e_r), ts.decimal_year(ts.jd_from_iso(iso + "Z")))) * 1e9
        worst = max(worst, np.max(np.abs(np.array([b @ e_r, b @ e_t, b @ e_p]) - _ppigrf_gc(r_km, theta, phi, iso))))
    assert worst < 0.5


def test_igrf_regular_at_the_poles():
    model, year = C.GeoField(), ppigrf_year("2026-01-01T00:00:00")
    for z in (7e6, -7e6):
        b = np.array(C.field_ecef(model, (0.0, 0.0, z), year)) * 1e9
        assert np.all(np.isfinite(b))
        # continuity: 1 mm off the axis (the physical gradient is ~0.02 nT/m)
        b_off = np.array(C.field_ecef(model, (1e-3, 0.0, z), year)) * 1e9
        assert np.max(np.abs(b - b_off)) < 1e-4
        ref = _ppigrf_gc(7000.0, 0.0 if z > 0 else 180.0, 0.0, "2026-01-01T00:00:00")
        # at the pole, theta and phi unit vectors at phi = 0 are (+-x, y)
        e_r = np.array([0.0, 0.0, math.copysign(1.0, z)])
        e_t = np.array([math.copysign(1.0, z), 0.0, 0.0])
        assert abs(b @ e_r - ref[0]) < TOL_NT and abs(b @ e_t - ref[1]) < TOL_NT


def test_secular_variation_extrapolates_past_2030_linearly():
    model, r = C.GeoField(), (3e6, -4e6, 5e6)
    b25, b30, b33 = (np.array(C.field_ecef(model, r, y)) for y in (2025.0, 2030.0, 2033.0))
    np.testing.assert_allclose(b33 - b30, 0.6 * (b30 - b25), rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="1900 .. 2035"):
        C.field_ecef(model, r, 2036.0)


def _degree_one(year):
    """(g10, g11, h11) in nT at a decimal year, linear between the .shc's epochs, read here
    independently of the C's generated table."""
    rows = [line.split() for line in SHC.read_text().splitlines() if line.strip() and not line.startswith("#")]
    epochs = [float(x) for x in rows[1]]
    coef = {(int(r[0]), int(r[1])): [float(x) for x in r[2:]] for r in rows[2:5]}
    return [np.interp(year, epochs, coef[key]) for key in ((1, 0), (1, 1), (1, -1))]


def test_tilted_dipole_is_the_closed_form_dipole_and_igrf_degree_1():
    year = 2026.2
    g10, g11, h11 = _degree_one(year)
    m = 1e-9 * 6371200.0 ** 3 * np.array([g11, h11, g10])
    np.testing.assert_allclose(C.dipole_moment(year), m, rtol=1e-14, atol=0)
    dip, deg1 = C.GeoField(1), C.GeoField(0, 1)
    rng = np.random.default_rng(7)
    for _ in range(20):
        u = rng.normal(size=3)
        r = u / np.linalg.norm(u) * rng.uniform(6.4e6, 7.5e6)
        rn = np.linalg.norm(r)
        analytic = (3.0 * (m @ r) * r / rn ** 2 - m) / rn ** 3
        np.testing.assert_allclose(C.field_ecef(dip, tuple(r), year), analytic, rtol=0, atol=1e-16)
        np.testing.assert_allclose(C.field_ecef(deg1, tuple(r), year), analytic, rtol=0, atol=1e-15)
    # magnitude sanity: |m| = a^3 sqrt(g10^2 + g11^2 + h11^2) ~ 7.7e22 A m2 * mu0/4pi
    assert 7.6e15 < np.linalg.norm(m) < 7.8e15


def test_segment_weights_rebuilt_on_a_segment_change():
    """A GeoField keeps the synthesis weights of one 5-year segment: used across 2025.0 and
    back, and copied byte for byte, it gives the bits of a fresh one in each segment."""
    r = (3e6, -4e6, 5e6)
    years = (2024.9, 2025.1, 2024.9, 2031.0, 1901.0, 2024.9)
    used = C.GeoField()
    for year in years:
        assert C.field_ecef(used, r, year) == C.field_ecef(C.GeoField(), r, year)
    assert C.segment(2024.9) == 24 and C.segment(2025.0) == 25 and C.segment(2035.0) == 25
    assert C.segment(1900.0) == 0 and C.segment(1899.9) == -1 and C.segment(float("nan")) == -1
    copy = type(used).from_buffer_copy(bytes(used))
    assert C.field_ecef(copy, r, 2024.9) == C.field_ecef(used, r, 2024.9)


def test_field_inertial_is_the_rotated_earth_fixed_field():
    model = C.GeoField()
    jd = ts.jd_from_iso("2026-03-20T03:00:00Z")
    c = np.array(frames.eci_to_ecef(jd))
    r_i = np.array([1.2e6, -6.1e6, 3.3e6])
    b_e = np.array(C.field_ecef(model, tuple(c @ r_i), ts.decimal_year(jd)))
    np.testing.assert_allclose(C.field_I(model, tuple(r_i), jd), c.T @ b_e, rtol=0, atol=1e-18)


def test_bad_kind_or_degree_rejected():
    for kind, degree in ((2, 13), (-1, 13), (0, 0), (0, 14)):
        with pytest.raises(ValueError):
            C.GeoField(kind, degree)
    assert C.GeoField(1, 0).degree == 1     # the dipole is degree 1, whatever is asked


def test_field_inertial_end_to_end_against_astropy_and_ppigrf():
    """r_I -> ITRS with astropy (nutation, UT1, polar motion included) -> ppigrf -> back to
    GCRS. Our frame chain differs from astropy's by a rotation of angle phi (< 35", see
    test_frames.py); for a dipole-like field that moves B by at most |B| phi (direction) +
    3 |B| phi (the position error r phi times the gradient 3 |B| / r)."""
    pytest.importorskip("astropy")
    from astropy.utils import iers
    iers.conf.auto_download = False
    iers.conf.auto_max_age = None
    import astropy.units as u
    from astropy.coordinates import GCRS, ITRS, CartesianRepresentation
    from astropy.time import Time

    iso = "2025-05-05T05:05:05"
    t = Time(iso, scale="utc")
    jd = ts.jd_from_iso(iso + "Z")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = np.array([GCRS(CartesianRepresentation(e * 7e6 * u.m), obstime=t).transform_to(ITRS(obstime=t))
                      .cartesian.xyz.to_value(u.m) / 7e6 for e in np.eye(3)]).T      # C_EI (astropy)
    c = np.array(frames.eci_to_ecef(jd))
    phi = math.acos(min(1.0, (np.trace(c @ m.T) - 1.0) / 2.0))
    model = C.GeoField()
    for r_i in ([6.9e6, 1.2e6, 0.8e6], [-2.0e6, 3.0e6, -6.0e6], [0.5e6, -1.0e6, 7.2e6]):
        r_e = m @ np.array(r_i)
        rn = np.linalg.norm(r_e)
        theta, lon = math.acos(r_e[2] / rn), math.atan2(r_e[1], r_e[0])
        br, bt, bp = _ppigrf_gc(rn / 1e3, math.degrees(theta), math.degrees(lon), iso)
        e_r, e_t, e_p = _spherical_basis(theta, lon)
        ref = m.T @ (br * e_r + bt * e_t + bp * e_p)
        ours = np.array(C.field_I(model, tuple(r_i), jd)) * 1e9
        # plus 0.5 nT for the decimal-year vs elapsed-time interpolation
        assert np.linalg.norm(ours - ref) < 4.0 * np.linalg.norm(ref) * phi + 0.5
