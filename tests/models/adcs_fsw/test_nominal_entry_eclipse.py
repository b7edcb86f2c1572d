"""ACQUISITION -> NOMINAL looks at the coming eclipse (`acq_eclipse_margin`, fmus/adcs_fsw/fsw.c
and modes.c): the entry waits while the onboard orbit and sun predict an eclipse within the
margin, without restarting the rate persistence.

The AdcsFsw core (CONASAT set) is driven with consistent ideal inputs: the body fixed in the
orbit frame of a circular 630 km, 25 deg orbit (so every rate is the orbit rate, far below
1 rpm), a noise-free star tracker for the filter (valid in eclipse too, so the filter stays
converged and the eclipse alone holds the entry back), sun sensors from the sun direction and
a cylindrical shadow, all computed in tests/models/adcs_fsw/fsw_truth.py, not with the flight
software's models. The orbit is phased so that its eclipse begins T_ECL = 700 s after the
start; the rates are low from t = 0, so with acq_persistence 60 s the entry is due at 60 s,
640 s before the eclipse. The onboard prediction (RK4 with 10 s steps, the conical shadow)
must put the eclipse within 30 s of the reference's.
"""
from __future__ import annotations

import math
from datetime import datetime

import numpy as np
import pytest

from fmus.common.conasat import CONASAT
from fmus.core import CoreError
from support.fsw_truth import R_EARTH, CircularOrbit, css_currents, dcm, field_I, fsw_core, in_shadow, quat, sun_direction_I

EPOCH = "2026-04-15T00:00:00Z"
JD0 = datetime.fromisoformat(EPOCH.replace("Z", "+00:00")).timestamp() / 86400.0 + 2440587.5
A = R_EARTH + 630e3
INC = math.radians(25.0)
T_ECL = 700.0
T_READY = 60.0           # acq_persistence from t = 0
H = 0.5                  # five flight-software cycles a step


def _crossing(orbit, t0, t1, shadow_at_t1):
    """Bisection for the shadow boundary between t0 and t1 (1 ms)."""
    s = sun_direction_I(JD0)
    while t1 - t0 > 1e-3:
        tm = 0.5 * (t0 + t1)
        if in_shadow(orbit.rv(tm)[0], s) == shadow_at_t1:
            t1 = tm
        else:
            t0 = tm
    return t1


def phased_orbit():
    """The orbit whose eclipse starts at T_ECL, and that eclipse's (start, end) in the
    cylindrical shadow (the sun fixed at the epoch: it moves 0.04 deg an hour)."""
    base = CircularOrbit(A, INC, 0.0, 0.0)
    s = sun_direction_I(JD0)
    ts = np.arange(0.0, 6000.0, 1.0)
    dark = np.array([in_shadow(base.rv(t)[0], s) for t in ts])
    k = int(np.argmax(dark[1:] & ~dark[:-1])) + 1        # first sunlit -> shadow step
    t_in = _crossing(base, ts[k - 1], ts[k], True)
    orbit = CircularOrbit(A, INC, 0.0, base.n * (t_in - T_ECL))
    t_out = _crossing(orbit, T_ECL + 1500.0, T_ECL + 3000.0, False)
    assert abs(_crossing(orbit, T_ECL - 1.0, T_ECL + 1.0, True) - T_ECL) < 0.01
    return orbit, (T_ECL, t_out)


@pytest.fixture(scope="module")
def geometry():
    return phased_orbit()


def run(orbit, margin, t_end, coarse=()):
    """[(t, mode, filter_converged)] after each step from t: steps of H, of 10 H within the
    interval `coarse` (the middle of the eclipse, where nothing is due)."""
    B_I = field_I(orbit.rv(0.0)[0], JD0)     # held: TRIAD only starts the filter, the tracker runs it
    w_B = np.array([0.0, 0.0, orbit.n])       # body = orbit frame: it turns at n about z

    def inputs(t):
        r, v = orbit.rv(t)
        q = quat(orbit.C_OI(t))
        s_I = sun_direction_I(JD0 + t / 86400.0)
        return {"gyro_w_B": tuple(w_B), "mag_B_B": tuple(dcm(q) @ B_I),
                "css_I": css_currents(dcm(q) @ s_I, not in_shadow(r, s_I)),
                "gnss_r_I": tuple(r), "gnss_v_I": tuple(v), "st_q_BI": tuple(q), "st_valid": True}

    # the tracker's sample, held over the step's five cycles, taken on each of them (the body
    # turns 0.03 deg in 0.5 s): the filter is then converged on every cycle, not on one in five
    fsw = fsw_core(CONASAT, {"mode_initial": 1, "epoch_utc": EPOCH, "acq_persistence": T_READY,
                               "onboard_j2": False, "acq_eclipse_margin": margin, "st_new_samples_only": False},
                   inputs(0.0))
    rows, t = [], 0.0
    while t < t_end - 1e-9:
        h = 10 * H if coarse and coarse[0] <= t < coarse[1] else H
        fsw.set(inputs(t))
        fsw.step(t, h)
        rows.append((t, fsw.get("mode"), fsw.get("filter_converged")))
        t = round(t + h, 9)
    return rows


def nominal_at(rows):
    return next((t for t, mode, _ in rows if mode == 2), None)


@pytest.mark.parametrize("margin", [0.0, T_ECL - T_READY - 30.0])
def test_entry_when_the_eclipse_is_beyond_the_margin(geometry, margin):
    """No margin (Carrara et al.'s entry) or one 30 s short of the time left: NOMINAL at 60 s."""
    rows = run(geometry[0], margin, 80.0)
    assert all(c for t, _, c in rows if t >= 10.0)        # the filter converged long before
    assert nominal_at(rows) == T_READY


def test_entry_waits_for_the_end_of_the_eclipse(geometry):
    """A margin 30 s beyond the time left: no NOMINAL before the eclipse nor in it (the filter
    stays converged on the star tracker), and NOMINAL as the eclipse ends, the 60 s persistence
    held all along."""
    orbit, (t_in, t_out) = geometry
    rows = run(orbit, T_ECL - T_READY + 30.0, t_out + 30.0, coarse=(t_in + 30.0, t_out - 60.0))
    assert all(c for t, _, c in rows if t >= 10.0)
    t_nom = nominal_at(rows)
    assert t_nom is not None and abs(t_nom - t_out) <= 10.0, (t_nom, t_out)
    assert {m for t, m, _ in rows if t < t_nom} == {1}


def test_margin_beyond_the_sunlit_arc_is_a_parameter_error(geometry):
    """630 km: period 5839 s, longest eclipse 2125 s (cylindrical shadow, beta = 0): the sunlit
    arcs are never shorter than 3713 s, and a margin of 3720 s is never met."""
    with pytest.raises(CoreError, match=r"parameter acq_eclipse_margin = 3720 is invalid: valid range is "
                                        r"0 <= x < 3713 s, the orbit's shortest sunlit arc"):
        run(geometry[0], 3720.0, 1.0)
    assert nominal_at(run(geometry[0], 3700.0, 62.0)) is None   # accepted (and waiting)
