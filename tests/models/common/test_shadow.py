"""Conical Earth shadow (fmus/common/shadow.c): limits, penumbra against a direct numerical
integration over the solar disc (exact spherical geometry), and eclipse fractions of circular
orbits against closed forms."""
import math

import numpy as np
import pytest

from support.common import C

orbit = shadow = sun = C

R_E, AU = orbit.R_EARTH, sun.AU
SUN_X = (AU, 0.0, 0.0)                     # sun along +x
A_630 = R_E + 630e3


def test_full_sun_and_deep_umbra():
    assert shadow.illumination((A_630, 0.0, 0.0), SUN_X) == 1.0              # noon
    assert shadow.illumination((0.0, A_630, 0.0), SUN_X) == 1.0              # terminator, 90 deg
    assert shadow.illumination((-A_630, 0.0, 0.0), SUN_X) == 0.0             # midnight
    assert shadow.illumination((-A_630, 0.5 * R_E, 0.0), SUN_X) == 0.0
    # beyond the umbra tip (1.38e9 m behind the Earth) the Earth is a dark spot on the sun
    far = 3e9
    annular = 1.0 - (math.asin(R_E / far) / math.asin(sun.R_SUN / (AU + far))) ** 2
    assert shadow.illumination((-far, 0.0, 0.0), SUN_X) == pytest.approx(annular, rel=1e-12)
    assert 0.75 < annular < 0.8


def _direct_fraction(r, r_sun, n=801):
    """Visible fraction of the solar disc by brute force: a grid of rays over the disc (small
    angle tangent plane around the sun centre), each tested exactly against the Earth sphere."""
    r, r_sun = np.asarray(r, float), np.asarray(r_sun, float)
    d = r_sun - r
    dist = np.linalg.norm(d)
    s = d / dist
    e1 = np.cross(s, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(s, e1)
    a = math.asin(sun.R_SUN / dist)
    g = np.linspace(-a, a, n)
    x, y = np.meshgrid(g, g)
    inside = x ** 2 + y ** 2 <= a * a
    rays = s[None, :] + np.tan(x[inside])[:, None] * e1 + np.tan(y[inside])[:, None] * e2
    rays /= np.linalg.norm(rays, axis=1)[:, None]
    # a ray from r along u hits the Earth if its closest approach < R_E and it points towards it
    tca = -(rays @ r)
    miss = (tca < 0.0) | (np.dot(r, r) - tca ** 2 > R_E ** 2)
    return miss.mean()


def _shadow_positions(n):
    """Positions crossing the shadow boundary at beta = 0, 630 km: angle u from midnight."""
    b = math.asin(R_E / A_630)
    a = math.asin(sun.R_SUN / AU)
    u = np.linspace(b - 2 * a, b + 2 * a, n)
    return u, [(-A_630 * math.cos(x), A_630 * math.sin(x), 0.0) for x in u]


def test_penumbra_is_monotonic_bounded_and_matches_direct_integration():
    u, pos = _shadow_positions(201)
    f = np.array([shadow.illumination(p, SUN_X) for p in pos])
    assert f[0] == 0.0 and f[-1] == 1.0
    assert np.all((f >= 0.0) & (f <= 1.0))
    assert np.all(np.diff(f) >= 0.0)
    assert np.sum((f > 0.0) & (f < 1.0)) > 90          # the penumbra spans the middle half
    for k in (60, 80, 100, 120, 140):
        # planar overlap vs exact sphere: the limb-curvature error is < 1e-3; grid error ~1e-3
        assert f[k] == pytest.approx(_direct_fraction(pos[k], SUN_X), abs=2e-3)


def _fractions(beta, n=20000):
    """(mean darkness, umbra fraction, any-shadow fraction) over one circular 630 km orbit whose
    plane makes the angle beta with the sun direction."""
    s = (AU * math.cos(beta), 0.0, AU * math.sin(beta))
    u = np.arange(n) * 2 * math.pi / n
    f = np.array([shadow.illumination((A_630 * math.cos(x), A_630 * math.sin(x), 0.0), s) for x in u])
    return 1.0 - f.mean(), np.mean(f == 0.0), np.mean(f < 1.0)


def test_eclipse_fraction_beta_zero_seed_001():
    dark, umbra, any_shadow = _fractions(0.0)
    b, a = math.asin(R_E / A_630), math.asin(sun.R_SUN / AU)
    # closed forms: at beta = 0 the angle between the Earth and sun centres seen from the
    # spacecraft is the orbit angle from midnight (to the 5e-5-rad solar parallax), so
    assert umbra == pytest.approx((b - a) / math.pi, abs=2e-4)         # umbra half-angle b - a
    assert any_shadow == pytest.approx((b + a) / math.pi, abs=2e-4)    # penumbra edge b + a
    assert dark == pytest.approx(b / math.pi, abs=2e-4)                # = cylindrical model
    period = orbit.period(A_630)
    # seed 001: eclipses ~2130 s long, every ~5825 s (its period includes J2; ours is 5838.7 s)
    assert dark == pytest.approx(0.3642, abs=1e-3)
    assert dark * period == pytest.approx(2130.0, abs=10.0)


def test_eclipse_fraction_with_beta_angle():
    beta = 30.0 * math.pi / 180.0
    dark, _, _ = _fractions(beta)
    # cylindrical closed form: cos(u_half) = sqrt(1 - (R/a)^2) / cos(beta)
    u_half = math.acos(math.sqrt(1.0 - (R_E / A_630) ** 2) / math.cos(beta))
    assert dark == pytest.approx(u_half / math.pi, abs=1e-3)
    beta_star = math.asin(R_E / A_630)                     # no eclipse above this beta
    assert _fractions(beta_star + 0.01, 2000)[0] == 0.0


def test_eclipse_repeat_period_with_j2_matches_seed_001():
    """Seed 001's eclipses begin near 2240, 8065 and 13890 s: every 5825 s, 14 s less than the
    two-body period of its 630 km, 25 deg orbit. J2 explains it: the argument of latitude
    advances faster than the two-body mean motion and the node regresses by 6.5 deg/day, so the
    anti-sun geometry comes round ~14 s sooner."""
    from scipy.integrate import solve_ivp
    ts = C

    jd0 = ts.jd_from_iso("2026-03-20T00:00:00Z")
    r, v = orbit.elements_to_rv(A_630, 0.0, 25.0 * math.pi / 180.0, 3.0, 0.0, 0.0)

    def entry(t, y):
        return shadow.illumination(tuple(y[:3]), sun.sun_position_I(jd0 + t / 86400.0)) - 0.5
    entry.direction = -1.0
    sol = solve_ivp(lambda t, y: [*y[3:], *orbit.gravity_accel(tuple(y[:3]), True)], (0.0, 3.0 * 5840.0),
                    [*r, *v], method="DOP853", rtol=1e-10, atol=1e-4, events=entry)
    spacing = np.diff(sol.t_events[0])
    assert len(spacing) == 2
    assert spacing == pytest.approx([5825.0, 5825.0], abs=3.0)


def test_full_sun_exactly_where_the_discs_do_not_overlap():
    """The sunward fast path (no trigonometry) and the angle formulas agree with the geometry:
    full sun exactly when the angle c between the Earth's and the sun's centres, seen from r,
    is at least the sum of their angular radii a + b (computed here independently in numpy).
    100 000 random LEO-to-GEO positions, sun at 1 AU in random directions."""
    rng = np.random.default_rng(11)
    n = 100_000
    dirs = rng.standard_normal((n, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    r = dirs * rng.uniform(R_E + 200e3, 42_200e3, n)[:, None]
    sun_dir = rng.standard_normal((n, 3))
    r_sun = sun_dir / np.linalg.norm(sun_dir, axis=1)[:, None] * AU
    d = r_sun - r
    dn, rn = np.linalg.norm(d, axis=1), np.linalg.norm(r, axis=1)
    c = np.arccos(np.clip(np.einsum("ij,ij->i", -r, d) / (rn * dn), -1.0, 1.0))
    margin = c - (np.arcsin(sun.R_SUN / dn) + np.arcsin(R_E / rn))
    got = np.array([shadow.illumination(tuple(p), tuple(s)) for p, s in zip(r.tolist(), r_sun.tolist())])
    clear = np.abs(margin) > 1e-9                     # away from the rim, where rounding decides
    assert clear.mean() > 0.999
    assert np.array_equal(got[clear] == 1.0, margin[clear] > 0.0)
    assert (got[margin > 1e-9] == 1.0).all() and (got[margin < -1e-9] < 1.0).all()
