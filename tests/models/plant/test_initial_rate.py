"""w0_relative_to_att0_frame: the initial rate relative to the att0_frame frame,
w_BI = w_BA + C_BA w_AI with w_AI the frame's rate at t0, against hand calculations."""
from __future__ import annotations

import math

import numpy as np
import pytest

from support.plant import QUIET, Plant, dcm, run

MU, RE, J2 = 3.986004418e14, 6378137.0, 1.0826261738522e-3
A = RE + 630e3
N = math.sqrt(MU / A**3)               # the mean motion of the circular orbit
CIRCULAR = {**QUIET, "j2_on": False, "orbit_a": A, "orbit_e": 0.0}


def R1(t):
    """frame rotation about x"""
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])


@pytest.mark.parametrize("frame, w_expected", [(0, (0.0, 0.0, N)), (2, (0.0, -N, 0.0)), (1, (0.0, 0.0, 0.0))])
def test_at_rest_in_the_frame_on_a_circular_orbit(frame, w_expected):
    """Aligned with the frame and at rest in it: the orbit frame turns at n about z_O (the
    orbit normal), LVLH at n about -y_L, the inertial frame not at all."""
    p = Plant({**CIRCULAR, "att0_frame": frame, "att0_euler_deg": (0.0, 0.0, 0.0), "w0_BI_B_rpm": (0.0, 0.0, 0.0),
               "w0_relative_to_att0_frame": True})
    assert np.allclose(p.get("w_BI_B"), w_expected, rtol=0, atol=1e-18)


def test_a_turned_body_and_a_rate_of_its_own():
    """1-2-3 (90, 0, 0) deg from the orbit frame, and 0.6 rpm about x_B relative to it:
    w_BI = (0.6 rpm, 0, 0) + R1(90 deg) (0, 0, n) = (0.6 rpm, n, 0)."""
    rpm = math.pi / 30
    p = Plant({**CIRCULAR, "att0_euler_deg": (90.0, 0.0, 0.0), "w0_BI_B_rpm": (0.6, 0.0, 0.0),
               "w0_relative_to_att0_frame": True})
    expected = np.array([0.6 * rpm, 0.0, 0.0]) + R1(math.pi / 2) @ np.array([0.0, 0.0, N])
    assert np.allclose(p.get("w_BI_B"), expected, rtol=0, atol=1e-18)
    assert np.allclose(p.get("w_BO_B"), (0.6 * rpm, 0.0, 0.0), rtol=0, atol=1e-17)


def test_orbit_frame_rate_with_j2_is_the_hand_formula():
    """With J2 the orbit plane turns about x_O: w_OI_O = (|r| (a . h_hat) / |h|, 0, |h| / |r|^2)
    with a the two-body + J2 acceleration written out here (Vallado eq. 8-30)."""
    p = Plant({"orbit_nu_deg": 70.0, "att0_euler_deg": (0.0, 0.0, 0.0), "w0_BI_B_rpm": (0.0, 0.0, 0.0),
               "w0_relative_to_att0_frame": True})
    r, v = p.get("r_I"), p.get("v_I")
    rn, h = np.linalg.norm(r), np.cross(r, v)
    z2 = 5 * r[2] ** 2 / rn**2
    acc = -MU * r / rn**3 - 1.5 * J2 * MU * RE**2 / rn**5 * r * np.array([1 - z2, 1 - z2, 3 - z2])
    w_O = np.array([rn * acc @ h / np.linalg.norm(h) ** 2, 0.0, np.linalg.norm(h) / rn**2])
    assert abs(w_O[0]) > 1e-7                              # J2 does turn the plane here
    assert np.allclose(p.get("w_BI_B"), w_O, rtol=1e-12, atol=0)
    assert np.abs(p.get("w_BO_B")).max() < 1e-18


def test_dispersed_attitudes_start_at_rest_in_lvlh():
    """Goliat's scenarios start at rest in LVLH with a dispersed attitude: for any attitude,
    w_BO_B (= w_BL_B: LVLH is fixed in the orbit frame) is zero at t0, and w_BI = C_BL w_LI."""
    rng = np.random.default_rng(5)
    for _ in range(10):
        angles = rng.uniform(-180.0, 180.0, 3)
        p = Plant({"att0_frame": 2, "att0_euler_seq": 121, "att0_euler_deg": tuple(angles),
                   "w0_BI_B_rpm": (0.0, 0.0, 0.0), "w0_relative_to_att0_frame": True})
        assert np.abs(p.get("w_BO_B")).max() < 1e-18
        w_L = np.array([0.0, -1.0, 0.0]) * np.linalg.norm(np.cross(p.get("r_I"), p.get("v_I"))) / np.linalg.norm(p.get("r_I")) ** 2
        C_BL = dcm(p.get("q_BL"))
        assert np.allclose(p.get("w_BI_B"), C_BL @ w_L, rtol=0, atol=1e-11 * np.linalg.norm(w_L))


def test_a_body_on_a_principal_axis_stays_at_rest_in_the_orbit_frame():
    """Torque-free, circular two-body orbit, aligned with O and at rest in it: it turns at n
    about z_B = its principal axis and stays aligned (q_BO = identity, w_BO_B = 0)."""
    rec = run({**CIRCULAR, "att0_euler_deg": (0.0, 0.0, 0.0), "w0_BI_B_rpm": (0.0, 0.0, 0.0),
               "w0_relative_to_att0_frame": True}, 60, 10.0, names=("euler123_BO", "w_BO_B"))
    assert np.abs(rec["euler123_BO"]).max() < 1e-9 and np.abs(rec["w_BO_B"]).max() < 1e-14


def test_off_by_default_the_rate_is_relative_to_inertial():
    p = Plant({"att0_frame": 2, "w0_BI_B_rpm": (0.6, 0.3, 0.9)})
    assert np.allclose(p.get("w_BI_B"), np.array([0.6, 0.3, 0.9]) * math.pi / 30, rtol=1e-15)


def R3(t):
    """frame rotation about z"""
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])


def test_the_attitude_offset_turns_the_initial_body_frame():
    """att0_offset_deg: C_BA = C(offset) C_BA0, here 30 deg about z_B after 1-2-3 (90, 0, 0)
    from inertial: C_BI = R3(30 deg) R1(90 deg); and no offset is no change at all."""
    base = {**CIRCULAR, "att0_frame": 1, "att0_euler_deg": (90.0, 0.0, 0.0)}
    p = Plant({**base, "att0_offset_deg": (0.0, 0.0, 30.0)})
    assert np.allclose(dcm(p.get("q_BI")), R3(math.radians(30.0)) @ R1(math.pi / 2), rtol=0, atol=1e-15)
    assert np.array_equal(Plant({**base, "att0_offset_deg": (0.0, 0.0, 0.0)}).get("q_BI"), Plant(base).get("q_BI"))


def test_an_offset_attitude_at_rest_in_lvlh_stays_at_rest():
    """Goliat's campaigns disperse the attitude with the offset while the rate stays 'at rest
    relative to LVLH': w_BO = 0 at t0 for any offset."""
    p = Plant({**CIRCULAR, "att0_frame": 2, "att0_euler_deg": (-117.74, 172.71, -82.29), "att0_euler_seq": 121,
               "att0_offset_deg": (3.0, -4.0, 5.0), "w0_BI_B_rpm": (0.0, 0.0, 0.0), "w0_relative_to_att0_frame": True})
    assert np.linalg.norm(p.get("w_BO_B")) < 1e-18
