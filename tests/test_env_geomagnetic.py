"""IGRF-14 synthesis and tilted dipole against ppigrf (an independent implementation of the
same public coefficient table) and the closed-form dipole."""
import datetime as dt
import math
import warnings

import numpy as np
import pytest

ppigrf = pytest.importorskip("ppigrf")

from fmus.common import frames, geomagnetic as gm, timescales as ts  # noqa: E402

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
    b = np.array(model.field_ecef(tuple(r_km * 1e3 * e_r), ppigrf_year(iso))) * 1e9
    return [b @ e_r, b @ e_t, b @ e_p]


TOL_NT = 1e-6    # same coefficients, two syntheses: round-off level (measured 2e-11 nT)


@pytest.mark.parametrize("theta,phi,alt,iso", POINTS_GC)
def test_igrf_geocentric_matches_ppigrf(theta, phi, alt, iso):
    r_km = 6371.2 + alt
    ref = _ppigrf_gc(r_km, theta, phi, iso)
    ours = _ours_gc(gm.FieldModel(0, 13), r_km, theta, phi, iso)
    assert np.max(np.abs(np.subtract(ours, ref))) < TOL_NT


def test_igrf_on_a_table_epoch_is_round_off_exact():
    ref = _ppigrf_gc(7000.0, 33.0, 44.0, "2025-01-01T00:00:00")
    ours = _ours_gc(gm.FieldModel(0, 13), 7000.0, 33.0, 44.0, "2025-01-01T00:00:00")
    assert np.max(np.abs(np.subtract(ours, ref))) < 1e-6


@pytest.mark.parametrize("degree", [1, 2, 5, 8, 12])
def test_igrf_truncation_degree_matches_ppigrf(degree):
    ref = _ppigrf_gc(6371.2 + 630.0, 70.0, 250.0, "2026-03-20T00:00:00", max_degree=degree)
    ours = _ours_gc(gm.FieldModel(0, degree), 6371.2 + 630.0, 70.0, 250.0, "2026-03-20T00:00:00")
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
    ours = np.array(gm.FieldModel().field_ecef(tuple(r), ppigrf_year(iso))) * 1e9
    # ppigrf's geocentric <-> geodetic conversions are series (Olsen); measured 3e-4 nT
    assert np.max(np.abs(ours - ref)) < 2e-3


def test_decimal_year_convention_differs_from_ppigrf_by_under_half_a_nT():
    """The brief's 10 nT requirement, with our own (IGRF) time convention."""
    model = gm.FieldModel()
    worst = 0.0
    for theta, phi, alt, iso in POINTS_GC:
        r_km = 6371.2 + alt
        th, ph = math.radians(theta), math.radians(phi)
        e_r, e_t, e_p = _spherical_basis(th, ph)
        b = np.array(model.field_ecef(tuple(r_km * 1e3 * e_r), ts.decimal_year(ts.jd_from_iso(iso + "Z")))) * 1e9
        worst = max(worst, np.max(np.abs(np.array([b @ e_r, b @ e_t, b @ e_p]) - _ppigrf_gc(r_km, theta, phi, iso))))
    assert worst < 0.5


def test_igrf_regular_at_the_poles():
    model, year = gm.FieldModel(), ppigrf_year("2026-01-01T00:00:00")
    for z in (7e6, -7e6):
        b = np.array(model.field_ecef((0.0, 0.0, z), year)) * 1e9
        assert np.all(np.isfinite(b))
        # continuity: 1 mm off the axis (the physical gradient is ~0.02 nT/m)
        b_off = np.array(model.field_ecef((1e-3, 0.0, z), year)) * 1e9
        assert np.max(np.abs(b - b_off)) < 1e-4
        ref = _ppigrf_gc(7000.0, 0.0 if z > 0 else 180.0, 0.0, "2026-01-01T00:00:00")
        # at the pole, theta and phi unit vectors at phi = 0 are (+-x, y)
        e_r = np.array([0.0, 0.0, math.copysign(1.0, z)])
        e_t = np.array([math.copysign(1.0, z), 0.0, 0.0])
        assert abs(b @ e_r - ref[0]) < TOL_NT and abs(b @ e_t - ref[1]) < TOL_NT


def test_secular_variation_extrapolates_past_2030_linearly():
    model, r = gm.FieldModel(), (3e6, -4e6, 5e6)
    b25, b30, b33 = (np.array(model.field_ecef(r, y)) for y in (2025.0, 2030.0, 2033.0))
    np.testing.assert_allclose(b33 - b30, 0.6 * (b30 - b25), rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="1900 .. 2035"):
        model.field_ecef(r, 2036.0)


def test_tilted_dipole_is_the_closed_form_dipole_and_igrf_degree_1():
    year = 2026.2
    g, h = gm.coefficients(year)
    a = gm.REF_RADIUS
    m = 1e-9 * a ** 3 * np.array([g[(1, 1)], h[(1, 1)], g[(1, 0)]])
    dip, deg1 = gm.FieldModel(1), gm.FieldModel(0, 1)
    rng = np.random.default_rng(7)
    for _ in range(20):
        u = rng.normal(size=3)
        r = u / np.linalg.norm(u) * rng.uniform(6.4e6, 7.5e6)
        rn = np.linalg.norm(r)
        analytic = (3.0 * (m @ r) * r / rn ** 2 - m) / rn ** 3
        np.testing.assert_allclose(dip.field_ecef(tuple(r), year), analytic, rtol=0, atol=1e-16)
        np.testing.assert_allclose(deg1.field_ecef(tuple(r), year), analytic, rtol=0, atol=1e-15)
    # magnitude sanity: |m| = a^3 sqrt(g10^2 + g11^2 + h11^2) ~ 7.7e22 A m2 * mu0/4pi
    assert 7.6e15 < np.linalg.norm(m) < 7.8e15


def test_field_inertial_is_the_rotated_earth_fixed_field():
    model = gm.FieldModel()
    jd = ts.jd_from_iso("2026-03-20T03:00:00Z")
    c = np.array(frames.eci_to_ecef(jd))
    r_i = np.array([1.2e6, -6.1e6, 3.3e6])
    b_e = np.array(model.field_ecef(tuple(c @ r_i), ts.decimal_year(jd)))
    np.testing.assert_allclose(model.field_I(tuple(r_i), jd), c.T @ b_e, rtol=0, atol=1e-18)


def test_bad_kind_or_degree_rejected():
    for kind, degree in ((2, 13), (-1, 13), (0, 0), (0, 14), (0, 8.0), (0, True)):
        with pytest.raises(ValueError):
            gm.FieldModel(kind, degree)



def test_field_inertial_end_to_end_against_astropy_and_ppigrf():
    """r_I -> ITRS with astropy (nutation, UT1, polar motion included) -> ppigrf -> back to
    GCRS. Our frame chain differs from astropy's by a rotation of angle phi (< 35", see
    test_env_frames); for a dipole-like field that moves B by at most |B| phi (direction) +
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
    model = gm.FieldModel()
    for r_i in ([6.9e6, 1.2e6, 0.8e6], [-2.0e6, 3.0e6, -6.0e6], [0.5e6, -1.0e6, 7.2e6]):
        r_e = m @ np.array(r_i)
        rn = np.linalg.norm(r_e)
        theta, lon = math.acos(r_e[2] / rn), math.atan2(r_e[1], r_e[0])
        br, bt, bp = _ppigrf_gc(rn / 1e3, math.degrees(theta), math.degrees(lon), iso)
        e_r, e_t, e_p = _spherical_basis(theta, lon)
        ref = m.T @ (br * e_r + bt * e_t + bp * e_p)
        ours = np.array(model.field_I(tuple(r_i), jd)) * 1e9
        # plus 0.5 nT for the decimal-year vs elapsed-time interpolation
        assert np.linalg.norm(ours - ref) < 4.0 * np.linalg.norm(ref) * phi + 0.5
