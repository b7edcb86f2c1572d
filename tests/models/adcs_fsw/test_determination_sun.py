"""Sun vector from coarse-sun-sensor currents (fmus/adcs_fsw/sun_sensing.c) against the cosine
law they invert."""
import math

import numpy as np
import pytest

from support.adcs_fsw import NORMALS, eclipse, sun_vector, unit


def _currents(s, normals):
    """Cosine law: I_k = max(0, n_k . s), 1 at normal incidence."""
    return tuple(max(0.0, float(np.dot(n, s))) for n in normals)


def _directions(rng, n):
    """Random directions plus the special ones: along axes, on edges and on cube diagonals."""
    dirs = [unit(rng.normal(size=3)) for _ in range(n)]
    for v in ((1, 0, 0), (0, -1, 0), (0, 0, 1), (1, 1, 0), (0, -1, 1), (-1, 0, -1), (1, 1, 1), (-1, 1, -1)):
        dirs.append(unit(v))
    return dirs


def test_exact_for_noise_free_currents_with_the_cube_normals():
    rng = np.random.default_rng(31)
    for s in _directions(rng, 2000):
        s_b, valid = sun_vector(_currents(s, NORMALS), NORMALS, 0.1)
        assert valid
        assert np.abs(np.array(s_b) - s).max() < 1e-15


def test_cube_formula_is_the_difference_of_opposite_faces():
    cur = (0.3, 0.0, 0.0, 0.5, 0.8, 0.0)
    s_b, valid = sun_vector(cur, NORMALS, 0.1)
    expected = np.array([0.3, -0.5, 0.8]) / math.sqrt(0.3 ** 2 + 0.5 ** 2 + 0.8 ** 2)
    assert valid and np.abs(np.array(s_b) - expected).max() < 1e-15
    # the cube's normals with signed zeros are the cube's (compared by value)
    signed = tuple(tuple(-0.0 if x == 0.0 else x for x in n) for n in NORMALS)
    assert sun_vector(cur, signed, 0.1) == (s_b, True)


def test_relative_current_noise_gives_proportionally_small_errors():
    """Seed eq. 21-like relative noise tau (1 %): the direction error stays of order tau."""
    rng = np.random.default_rng(32)
    errs = []
    for s in _directions(rng, 2000):
        cur = tuple(c * (1.0 + 0.01 * rng.normal()) for c in _currents(s, NORMALS))
        s_b, _ = sun_vector(cur, NORMALS, 0.1)
        errs.append(math.acos(min(1.0, float(np.dot(s_b, s)))))
    # an error of tau in each component of a unit vector turns it by at most ~tau rad
    assert np.sqrt(np.mean(np.square(errs))) < 0.01
    assert max(errs) < 0.05


def test_general_normals_least_squares():
    """A non-cube arrangement: exact when the lit normals span 3-D, invalid otherwise."""
    rng = np.random.default_rng(33)
    normals = tuple(tuple(unit(rng.normal(size=3))) for _ in range(6))
    n_valid = n_invalid = 0
    for s in _directions(rng, 2000):
        cur = _currents(s, normals)
        s_b, valid = sun_vector(cur, normals, 0.01)
        lit = np.array([n for n, c in zip(normals, cur) if c > 0.0]).reshape(-1, 3)
        spans = len(lit) >= 3 and np.linalg.det(lit.T @ lit) >= 1e-6
        assert valid == (spans and sum(cur) >= 0.01)
        if valid:
            n_valid += 1
            assert np.abs(np.array(s_b) - s).max() < 1e-12
        else:
            n_invalid += 1
            assert s_b == (0.0, 0.0, 0.0)
    assert n_valid > 100 and n_invalid > 10  # both branches exercised


def test_eclipse_gives_invalid_zero_vector():
    assert sun_vector((0.0,) * 6, NORMALS, 0.1) == ((0.0, 0.0, 0.0), False)
    assert eclipse((0.0,) * 6, 0.1)
    dim = (0.04, 0.0, 0.05, 0.0, 0.0, 0.0)  # sum 0.09: penumbra / albedo level
    assert eclipse(dim, 0.1)
    assert sun_vector(dim, NORMALS, 0.1) == ((0.0, 0.0, 0.0), False)
    assert not eclipse(dim, 0.05)
    s_b, valid = sun_vector(dim, NORMALS, 0.05)
    assert valid and s_b == pytest.approx((0.04 / math.hypot(0.04, 0.05), 0.05 / math.hypot(0.04, 0.05), 0.0))


def test_full_sun_is_never_eclipse():
    """In full sun the cube currents sum to |s_x| + |s_y| + |s_z| >= 1."""
    rng = np.random.default_rng(34)
    for s in _directions(rng, 500):
        cur = _currents(s, NORMALS)
        assert sum(cur) >= 1.0 - 1e-15
        assert not eclipse(cur, 0.1)
