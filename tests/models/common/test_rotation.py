"""Quaternions, DCMs and Euler angles (fmus/common/rotation.c) against numpy written from seed
001's equations and scipy's Rotation (an independent implementation): the convention (passive,
scalar last), composition, the inverses, all 12 Euler sequences, kinematics."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from support.common import C

SEQUENCES = (123, 132, 213, 231, 312, 321, 121, 131, 212, 232, 313, 323)
rng = np.random.default_rng(2024)


def random_q(n=50):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1)[:, None]


def dcm_eq3(q):
    """C(q) = (eta^2 - e.e) I + 2 e e^T - 2 eta [e x], seed 001 eq. 3."""
    e, n = np.asarray(q[:3]), q[3]
    ex = np.array([[0, -e[2], e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])
    return (n * n - e @ e) * np.eye(3) + 2 * np.outer(e, e) - 2 * n * ex


def test_dcm_is_seed_001_eq_3_and_a_passive_rotation():
    for q in random_q():
        c = np.array(C.dcm(q))
        np.testing.assert_allclose(c, dcm_eq3(q), rtol=0, atol=1e-15)
        # passive: the frame turns by +angle about the axis, so components turn by -angle
        np.testing.assert_allclose(c, Rotation.from_quat(q).as_matrix().T, rtol=0, atol=1e-15)
        v = rng.normal(size=3)
        np.testing.assert_allclose(C.rotate(q, v), c @ v, rtol=0, atol=1e-15 * np.linalg.norm(v))


def test_products_compose_like_matrices():
    for q, p in zip(random_q(), random_q()):
        np.testing.assert_allclose(C.dcm(C.qmul(q, p)), np.array(C.dcm(q)) @ np.array(C.dcm(p)), atol=1e-15)
        np.testing.assert_allclose(C.qmul(q, C.qconj(q)), (0, 0, 0, 1), atol=1e-15)


def test_quat_from_dcm_inverts_dcm_with_a_positive_scalar():
    qs = np.vstack([random_q(200), np.eye(4), -np.eye(4)])      # includes each Shepperd branch
    for q in qs:
        back = np.array(C.quat_from_dcm(C.dcm(q)))
        assert back[3] >= 0.0 and abs(np.linalg.norm(back) - 1.0) < 1e-15
        # q and -q are one attitude (at eta = 0 either sign is the positive one)
        assert min(np.abs(back - q).max(), np.abs(back + q).max()) < 2e-15
        np.testing.assert_allclose(C.qpositive(q), q if q[3] >= 0 else -q, atol=0)


def test_axis_angle_and_rotation_angle():
    for _ in range(50):
        axis, angle = rng.normal(size=3), rng.uniform(-2 * math.pi, 2 * math.pi)
        q = C.quat_from_axis_angle(axis, angle)
        rv = axis / np.linalg.norm(axis) * angle
        np.testing.assert_allclose(C.dcm(q), Rotation.from_rotvec(rv).as_matrix().T, atol=1e-15)
        assert C.rotation_angle(q) == pytest.approx(Rotation.from_rotvec(rv).magnitude(), abs=1e-14)


@pytest.mark.parametrize("seq", SEQUENCES)
def test_euler_sequences_match_scipy_and_round_trip(seq):
    """C = R_k(t3) R_j(t2) R_i(t1) with frame rotations R_n: the transpose of scipy's intrinsic
    (upper-case) active rotation by the same angles about the same axes."""
    axes = "".join("XYZ"[int(d) - 1] for d in str(seq))
    proper = str(seq)[0] == str(seq)[2]
    for _ in range(40):
        t = rng.uniform(-math.pi, math.pi, 3)
        t[1] = rng.uniform(0, math.pi) if proper else rng.uniform(-math.pi / 2, math.pi / 2)
        c = np.array(C.dcm_from_euler(seq, t))
        np.testing.assert_allclose(c, Rotation.from_euler(axes, t).as_matrix().T, atol=1e-15)
        np.testing.assert_allclose(C.euler_from_dcm(seq, c), t, atol=1e-12)
        q = C.quat_from_euler(seq, t)
        np.testing.assert_allclose(C.dcm(q), c, atol=1e-15)
        np.testing.assert_allclose(C.euler_from_quat(seq, q), t, atol=1e-12)


@pytest.mark.parametrize("seq", [123, 321, 121, 313])
def test_euler_gimbal_lock_puts_the_whole_angle_in_t1(seq):
    proper = str(seq)[0] == str(seq)[2]
    for t2 in ((0.0, math.pi) if proper else (math.pi / 2, -math.pi / 2)):
        c = C.dcm_from_euler(seq, (0.4, t2, 0.3))
        t = C.euler_from_dcm(seq, c)
        assert t[2] == 0.0 and t[1] == pytest.approx(t2, abs=1e-7)
        np.testing.assert_allclose(C.dcm_from_euler(seq, t), c, atol=1e-7)   # the same attitude


def test_bad_sequence_and_axis_are_refused():
    for seq in (0, 124, 111, 12, 1234, -123):
        assert not C.euler_valid(seq)
        with pytest.raises(ValueError):
            C.dcm_from_euler(seq, (0.1, 0.2, 0.3))
    assert all(C.euler_valid(s) for s in SEQUENCES)
    with pytest.raises(ValueError):
        C.elementary(4, 0.1)


def test_kinematics_rotate_the_frame_at_w():
    """q_dot = 1/2 Omega(w) q (seed 001 eq. 5) gives C_dot = -[w x] C for the body rate w."""
    for q in random_q(20):
        w = rng.normal(size=3) * 0.1
        dq = np.array(C.qdot(q, w))
        h = 1e-6
        c_dot = (dcm_eq3(q + h * dq) - dcm_eq3(q - h * dq)) / (2 * h)
        wx = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        np.testing.assert_allclose(c_dot, -wx @ dcm_eq3(q), atol=1e-10)
        assert abs(np.dot(dq, q)) < 1e-16          # keeps the norm


def test_vector_and_matrix_helpers():
    a, b = rng.normal(size=3), rng.normal(size=3)
    m, n = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    np.testing.assert_allclose(C.cross(a, b), np.cross(a, b), atol=1e-15)
    assert C.dot(a, b) == pytest.approx(a @ b, abs=1e-15)
    np.testing.assert_allclose(C.unit(a), a / np.linalg.norm(a), atol=1e-16)
    np.testing.assert_allclose(C.mv(m, a), m @ a, atol=1e-15)
    np.testing.assert_allclose(C.mtv(m, a), m.T @ a, atol=1e-15)
    np.testing.assert_allclose(C.mm(m, n), m @ n, atol=1e-15)
    np.testing.assert_allclose(C.transpose(m), m.T, atol=0)
    np.testing.assert_allclose(C.inv3(m), np.linalg.inv(m), rtol=1e-12)
    with pytest.raises(ZeroDivisionError):
        C.inv3(((1, 2, 3), (2, 4, 6), (0, 0, 1)))
    assert C.clamp(2.0, 1.0) == 1.0 and C.clamp(-2.0, 1.0) == -1.0 and C.clamp(0.5, 1.0) == 0.5
