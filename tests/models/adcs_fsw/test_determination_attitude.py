"""TRIAD and QUEST (fmus/adcs_fsw/attitude.c) against exact attitudes and against the analytic
error covariances of Shuster & Oh (1981) for noisy vectors."""
import math

import numpy as np
import pytest

from support.adcs_fsw import (dcm, qconj, qmul, qpositive, quat_from_axis_angle, quat_from_dcm, quest,
                              rotation_angle, triad, triad_frame, unit)

DEG = math.pi / 180.0


def _rand_q(rng):
    return qpositive(unit(rng.normal(size=4)))


def _rand_unit(rng):
    return unit(rng.normal(size=3))


def _vector_at(rng, v, angle):
    """A unit vector at `angle` from v, in a random direction."""
    axis = unit(np.cross(v, _rand_unit(rng)))
    return dcm(quat_from_axis_angle(axis, angle)) @ v


def _err_angle(q_est, q_true):
    return rotation_angle(qmul(q_est, qconj(q_true)))


def _err_vector(q_est, q_true):
    """Small-angle error dtheta with C_est = exp(-[dtheta x]) C_true (body axes)."""
    return 2.0 * qpositive(qmul(q_est, qconj(q_true)))[:3]


def _attitudes(rng, n):
    """Random attitudes, plus ones at and within 1e-6 rad of 180 deg."""
    qs = [_rand_q(rng) for _ in range(n)]
    for axis in ((1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 1), (1, -2, 0.5)):
        qs.append(quat_from_axis_angle(axis, math.pi))
    for _ in range(20):
        qs.append(quat_from_axis_angle(_rand_unit(rng), math.pi - 1e-6 * rng.random()))
    return qs


@pytest.mark.parametrize("sep_deg", [90.0, 30.0, 5.0, 1.0])
def test_noise_free_vectors_give_the_exact_attitude(sep_deg):
    """Measured worst errors (rad): TRIAD 1e-14, QUEST 6e-12 with 2 vectors 1 deg apart
    (its eigenvalue gap shrinks as sin^2 of the separation); 1e-9 leaves room for neither."""
    rng = np.random.default_rng(11)
    worst_triad = worst_quest2 = worst_quest3 = 0.0
    for q in _attitudes(rng, 300):
        c = dcm(q)
        r1 = _rand_unit(rng)
        r2 = _vector_at(rng, r1, sep_deg * DEG)
        r3 = _rand_unit(rng)
        b1, b2, b3 = (c @ r for r in (r1, r2, r3))
        worst_triad = max(worst_triad, _err_angle(quat_from_dcm(triad(b1, b2, r1, r2)), q))
        w = (0.2 + rng.random(), 0.2 + rng.random(), 0.2 + rng.random())
        worst_quest2 = max(worst_quest2, _err_angle(quest([b1, b2], [r1, r2], w[:2]), q))
        worst_quest3 = max(worst_quest3, _err_angle(quest([b1, b2, b3], [r1, r2, r3], w), q))
    assert worst_triad < 1e-9
    assert worst_quest2 < 1e-9
    assert worst_quest3 < 1e-9


def test_quest_returns_unit_positive_quaternion_and_triad_an_orthonormal_matrix():
    rng = np.random.default_rng(12)
    for q in _attitudes(rng, 50):
        c = dcm(q)
        r = [_rand_unit(rng) for _ in range(3)]
        b = [c @ x for x in r]
        qe = quest(b, r, (1.0, 2.0, 0.5))
        assert abs(np.linalg.norm(qe) - 1.0) < 1e-14 and qe[3] >= 0.0
        m = triad(b[0], b[1], r[0], r[1])
        assert np.abs(m @ m.T - np.eye(3)).max() < 1e-14
        assert abs(np.linalg.det(m) - 1.0) < 1e-14


def test_triad_reproduces_the_primary_pair_exactly():
    """With noisy vectors, C_BR r1 = b1 still holds (to round-off: the trusted vector)."""
    rng = np.random.default_rng(13)
    for _ in range(100):
        b1, b2, r1, r2 = (_rand_unit(rng) for _ in range(4))
        c = triad(b1, b2, r1, r2)
        assert np.abs(c @ r1 - b1).max() < 1e-15
        # the secondary is only reproduced within the plane of the pair
        n_b = unit(np.cross(b1, b2))
        assert abs(np.dot(c @ unit(np.cross(r1, r2)), n_b) - 1.0) < 1e-14


def test_triad_matches_seed_eq26_composition():
    """C_bo = C_BSb^T C_BSi C_io (eq. 26) equals triad() in the orbit frame."""
    rng = np.random.default_rng(14)
    q_bi, q_oi = _rand_q(rng), _rand_q(rng)
    c_bi, c_io = dcm(q_bi), dcm(q_oi).T
    s_i, m_i = _rand_unit(rng), _rand_unit(rng)
    s_b, m_b = c_bi @ s_i, c_bi @ m_i
    c_bo = triad_frame(s_b, m_b).T @ triad_frame(s_i, m_i) @ c_io
    s_o, m_o = c_io.T @ s_i, c_io.T @ m_i
    assert np.abs(c_bo - triad(s_b, m_b, s_o, m_o)).max() < 1e-14
    assert np.abs(c_bo - c_bi @ c_io).max() < 1e-14


def test_degenerate_geometry_is_rejected():
    x = (1.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        triad(x, (2.0, 0.0, 0.0), x, (0.0, 1.0, 0.0))
    with pytest.raises(ValueError):
        quest([x], [(0.0, 1.0, 0.0)], [1.0])
    with pytest.raises(ValueError):
        quest([x, (-1.0, 0.0, 0.0)], [x, (-1.0, 0.0, 0.0)], [1.0, 1.0])
    with pytest.raises(ValueError):
        quest([x, (0.0, 1.0, 0.0)], [x, (0.0, 1.0, 0.0)], [0.0, 0.0])
    with pytest.raises(ValueError):
        triad((0.0, 0.0, 0.0), x, x, (0.0, 1.0, 0.0))
    with pytest.raises(ValueError):
        quest([x, (0.0, 0.0, 0.0)], [x, (0.0, 1.0, 0.0)], [1.0, 1.0])
    with pytest.raises(ValueError):
        quest([], [], [])


# ---------------------------------------------------------------- noisy vectors
def _perturb(rng, v, sigma):
    """v turned by a small random rotation: error perpendicular to v, sigma (rad) per axis."""
    return unit(v + sigma * np.cross(rng.normal(size=3), v))


def _sample_cov(errors):
    e = np.array(errors)
    return e.T @ e / len(e)


def _ratio_eigs(sample, analytic):
    """Eigenvalues of analytic^-1/2 sample analytic^-1/2 (all 1 when they agree)."""
    w, v = np.linalg.eigh(analytic)
    t = v @ np.diag(w ** -0.5) @ v.T
    return np.linalg.eigvalsh(t @ sample @ t)


@pytest.mark.parametrize("sigmas_deg", [(1.0, 2.0), (0.5, 1.0, 3.0)])
def test_quest_error_covariance_matches_the_qmethod_bound(sigmas_deg):
    """Shuster's QUEST covariance P = (sum_i w_i (I - b_i b_i^T))^-1 with w_i = 1/sigma_i^2;
    2000 trials, every eigenvalue of the normalised sample covariance within 20 % (the
    sampling scatter of a variance from 2000 draws is ~3 %; measured 0.88 to 1.05)."""
    rng = np.random.default_rng(21)
    q = _rand_q(rng)
    c = dcm(q)
    r = [_rand_unit(rng)]
    r.append(_vector_at(rng, r[0], 60.0 * DEG))
    if len(sigmas_deg) == 3:
        r.append(_rand_unit(rng))
    b_true = [c @ x for x in r]
    sig = [s * DEG for s in sigmas_deg]
    w = [1.0 / s ** 2 for s in sig]
    analytic = np.linalg.inv(sum(wi * (np.eye(3) - np.outer(bi, bi)) for wi, bi in zip(w, b_true)))
    errors = []
    for _ in range(2000):
        b = [_perturb(rng, bi, si) for bi, si in zip(b_true, sig)]
        errors.append(_err_vector(quest(b, r, w), q))
    ratios = _ratio_eigs(_sample_cov(errors), analytic)
    assert ratios.min() > 0.8 and ratios.max() < 1.2, ratios


def _triad_cov_s_basis(s1, s2, phi):
    """TRIAD error covariance (Shuster & Oh 1981), derived for this module's convention in the
    triad frame s1 = b1, s2 = unit(b1 x b2), s3 = s1 x s2 (see fmus/adcs_fsw/README.md)."""
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[(s2 ** 2 + c * c * s1 ** 2) / s ** 2, 0.0, -c / s * s1 ** 2],
                     [0.0, s1 ** 2, 0.0],
                     [-c / s * s1 ** 2, 0.0, s1 ** 2]])


@pytest.mark.parametrize("sigma2_deg", [2.0, 10.0])
def test_triad_error_covariance_and_primary_dominance(sigma2_deg):
    """TRIAD error covariance within 20 % of the analytic one; the two error components
    perpendicular to the primary vector have the primary's variance whatever sigma2 is."""
    rng = np.random.default_rng(22)
    q = _rand_q(rng)
    c = dcm(q)
    phi = 50.0 * DEG
    r1 = _rand_unit(rng)
    r2 = _vector_at(rng, r1, phi)
    b1, b2 = c @ r1, c @ r2
    sig1, sig2 = 1.0 * DEG, sigma2_deg * DEG
    frame = triad_frame(b1, b2)  # rows s1, s2, s3 in body axes
    errors = []
    for _ in range(2000):
        m = triad(_perturb(rng, b1, sig1), _perturb(rng, b2, sig2), r1, r2)
        errors.append(frame @ _err_vector(quat_from_dcm(m), q))
    sample = _sample_cov(errors)
    ratios = _ratio_eigs(sample, _triad_cov_s_basis(sig1, sig2, phi))
    assert ratios.min() > 0.8 and ratios.max() < 1.2, ratios
    # perpendicular to b1: sigma1^2, within the 2000-sample scatter (std of a variance ~3 %)
    assert sample[1, 1] == pytest.approx(sig1 ** 2, rel=0.1)
    assert sample[2, 2] == pytest.approx(sig1 ** 2, rel=0.1)
