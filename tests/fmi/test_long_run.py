"""Long runs of the plant alone, disturbance-free (residual dipole and gravity gradient off, no
drag, no commands): a torque-free gyrostat, so the total angular momentum H_I is constant.

Run in a child process (support.reliability.long_run) at a 10 s communication step with
the default integrator_step of 0.05 s (200 RK4 sub-steps per step: the sub-step the closed
loop uses), the seed-001 tumble w0 = (0.6, 0.3, 0.9) rpm, J2 and the IGRF-13 field on.
Checked over the whole run:
  * | |q_BI| - 1 | <= 1e-12 (the quaternion is renormalised after every sub-step);
  * max |H_I(t) - H_I(0)| / |H_I(0)| <= 1e-12 per orbit: RK4's truncation error at 0.05 s
    plus round-off (measured 2.2e-13 after one orbit; the truncation part scales as dt^4:
    3.7e-12 at 0.1 s; 1.2e-12 after ten orbits);
  * resident memory (VmRSS of the child) grows by less than 5 MB between 10 % and 100 % of
    the run, also sampled at 50 %.
One orbit (584 steps, ~5 s) runs by default; ten orbits (5839 steps, ~40 s) under -m slow.
"""
from __future__ import annotations

import math

import pytest

from support.reliability import ChildFailure, run_one

MU = 3.986004418e14
A = 6378137.0 + 630e3
ORBIT = 2.0 * math.pi * math.sqrt(A ** 3 / MU)   # 5838.7 s
H = 10.0
QUIET = {"residual_dipole_on": False, "gravity_gradient_on": False}
RSS_GROWTH_KIB = 5 * 1024


def _long_run(orbits: int) -> dict:
    n = math.ceil(orbits * ORBIT / H)
    r = run_one({"fmu": "Plant", "long_run": {"params": QUIET, "n_steps": n, "h": H, "rss_at": [0.1, 0.5, 1.0]}},
                timeout=60.0 + 0.03 * n)
    assert not isinstance(r, ChildFailure) and "driver_error" not in r, r
    print(f"\n{orbits} orbit(s), {n} steps of {H} s in {r['wall_s']:.1f} s: | |q| - 1 | <= {r['q_err']:.2e}, "
          f"|dH|/|H| <= {r['dH'] / r['H0']:.2e}, RSS (KiB) {r['rss_kib']}")
    return r


def _check(r: dict, orbits: int):
    assert r["q_err"] <= 1e-12
    assert r["dH"] <= 1e-12 * orbits * r["H0"]
    rss = r["rss_kib"]
    assert rss["1.0"] - rss["0.1"] < RSS_GROWTH_KIB and rss["0.5"] - rss["0.1"] < RSS_GROWTH_KIB


def test_one_orbit_keeps_the_quaternion_unit_momentum_and_memory():
    _check(_long_run(1), 1)


@pytest.mark.slow
def test_ten_orbits_keep_the_quaternion_unit_momentum_and_memory():
    _check(_long_run(10), 10)
