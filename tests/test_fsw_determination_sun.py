"""Sun vector from coarse-sun-sensor currents (fmus/adcs_fsw/sun_sensing.py) against the
cosine law they invert."""
import math

import numpy as np
import pytest

from fmus.adcs_fsw import sun_sensing as ss
from fmus.common import rotation as rot


def _currents(s, normals):
    """Cosine law: I_k = max(0, n_k . s), 1 at normal incidence."""
    return tuple(max(0.0, rot.dot(n, s)) for n in normals)


def _directions(rng, n):
    """Random directions plus the special ones: along axes, on edges and on cube diagonals."""
    dirs = [rot.unit(tuple(rng.normal(size=3))) for _ in range(n)]
    for v in ((1, 0, 0), (0, -1, 0), (0, 0, 1), (1, 1, 0), (0, -1, 1), (-1, 0, -1), (1, 1, 1), (-1, 1, -1)):
        dirs.append(rot.unit(tuple(float(x) for x in v)))
    return dirs


def test_exact_for_noise_free_currents_with_the_cube_normals():
    rng = np.random.default_rng(31)
    for s in _directions(rng, 2000):
        s_b, valid = ss.sun_vector(_currents(s, ss.CUBE_NORMALS), ss.CUBE_NORMALS, 0.1)
        assert valid
        assert np.abs(np.array(s_b) - s).max() < 1e-15


def test_cube_formula_is_the_difference_of_opposite_faces():
    cur = (0.3, 0.0, 0.0, 0.5, 0.8, 0.0)
    s_b, valid = ss.sun_vector(cur, ss.CUBE_NORMALS, 0.1)
    expected = np.array([0.3, -0.5, 0.8]) / math.sqrt(0.3 ** 2 + 0.5 ** 2 + 0.8 ** 2)
    assert valid and np.abs(np.array(s_b) - expected).max() < 1e-15


def test_relative_current_noise_gives_proportionally_small_errors():
    """Seed eq. 21-like relative noise tau (1 %): the direction error stays of order tau."""
    rng = np.random.default_rng(32)
    errs = []
    for s in _directions(rng, 2000):
        cur = tuple(c * (1.0 + 0.01 * rng.normal()) for c in _currents(s, ss.CUBE_NORMALS))
        s_b, _ = ss.sun_vector(cur, ss.CUBE_NORMALS, 0.1)
        errs.append(math.acos(min(1.0, rot.dot(s_b, s))))
    # an error of tau in each component of a unit vector turns it by at most ~tau rad
    assert np.sqrt(np.mean(np.square(errs))) < 0.01
    assert max(errs) < 0.05


def test_general_normals_least_squares():
    """A non-cube arrangement: exact when the lit normals span 3-D, invalid otherwise."""
    rng = np.random.default_rng(33)
    normals = tuple(rot.unit(tuple(rng.normal(size=3))) for _ in range(6))
    n_valid = n_invalid = 0
    for s in _directions(rng, 2000):
        cur = _currents(s, normals)
        s_b, valid = ss.sun_vector(cur, normals, 0.01)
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
    assert ss.sun_vector((0.0,) * 6, ss.CUBE_NORMALS, 0.1) == ((0.0, 0.0, 0.0), False)
    assert ss.eclipse((0.0,) * 6, 0.1)
    dim = (0.04, 0.0, 0.05, 0.0, 0.0, 0.0)  # sum 0.09: penumbra / albedo level
    assert ss.eclipse(dim, 0.1)
    assert ss.sun_vector(dim, ss.CUBE_NORMALS, 0.1) == ((0.0, 0.0, 0.0), False)
    assert not ss.eclipse(dim, 0.05)
    s_b, valid = ss.sun_vector(dim, ss.CUBE_NORMALS, 0.05)
    assert valid and s_b == pytest.approx((0.04 / math.hypot(0.04, 0.05), 0.05 / math.hypot(0.04, 0.05), 0.0))


def test_full_sun_is_never_eclipse():
    """In full sun the cube currents sum to |s_x| + |s_y| + |s_z| >= 1."""
    rng = np.random.default_rng(34)
    for s in _directions(rng, 500):
        cur = _currents(s, ss.CUBE_NORMALS)
        assert sum(cur) >= 1.0 - 1e-15
        assert not ss.eclipse(cur, 0.1)
