"""Communication steps that are not whole multiples of integrator_step (plant.c, "Time"): any
h > 0 runs ceil(h / integrator_step) equal sub-steps and reads the environment grid's
interpolants at the stages' own times. Whole multiples keep the sub-step lattice and its bits
whatever the grouping (test_dynamics.py); these tests check the other steps: against the
lattice run (the difference is the 0.05 s run's RK4 error), the interpolation at arbitrary
times against the exact models, and the lattice taken up again."""
from __future__ import annotations

import numpy as np
import pytest

from support.plant import Plant, interpolation_errors, record, run

NAMES = ("q_BI", "w_BI_B", "r_I", "v_I", "B_B", "sun_B", "h_wheel", "w_wheel", "H_I", "E_kin", "tau_dist_B")
# wheels torqued with viscous friction, magnetorquers in the field, drag: no Coulomb friction,
# whose sign frozen per sub-step is a first-order law in the sub-step (a different h changes
# where a rotor's sign change falls)
BUSY = {"aero_on": True, "n_wheels": 4, "wheel_viscous": (1e-8, 0.0, 2e-8, 0.0),
        "wheel_h0": (0.001, 0.002, -0.001, 0.0)}
BUSY_INPUTS = {"tau_w_cmd": (1e-4, -5e-5, 2e-5, 3e-5), "m_cmd_B": (0.02, -0.05, 0.01)}


@pytest.mark.parametrize("h", [0.002, 0.025, 0.07, 0.1 + 1e-6, 1e-7, 0.30000001])
def test_any_step_size_is_accepted(h):
    p = Plant()
    for _ in range(5):
        p.step(h)
    assert np.all(np.isfinite(p.get("q_BI"))) and abs(np.linalg.norm(p.get("q_BI")) - 1.0) < 1e-15


def _at_common_times(params, inputs, h_a, every_a, h_b, every_b, n_samples):
    a = record(Plant(params, inputs), n_samples * every_a, h_a, names=NAMES, every=every_a)
    b = record(Plant(params, inputs), n_samples * every_b, h_b, names=NAMES, every=every_b)
    assert np.allclose(a["t"], b["t"], rtol=0, atol=1e-9)
    return {n: np.abs(a[n] - b[n]).max() for n in NAMES}


@pytest.mark.parametrize("params, inputs", [({}, None), (BUSY, BUSY_INPUTS)], ids=["defaults", "busy"])
@pytest.mark.parametrize("h, every", [(0.002, 25), (0.07, 5)])
def test_steps_off_the_lattice_agree_with_whole_sub_steps(params, inputs, h, every):
    """fmpy's default step for a 1 s run (0.002 s, 1 sub-step each) and 0.07 s (2 sub-steps of
    0.035 s) against 0.05 s steps, over 20 s (0.002 s) or 35 s (0.07 s), at common times.
    Measured: attitude 2.5e-14 .. 6e-14 rad, body rates 8e-17 .. 2.4e-15 rad/s, wheel speeds
    3.9e-12 rad/s (of ~100, busy), E_kin 7.4e-15 J (of 0.3), the orbit exactly (the grid does
    not depend on the step), B_B 3e-18 T. That is the RK4 truncation error of the 0.05 s run
    (fourth order; the finer run's is 25^4 or 2^4 times smaller): the environment interpolants
    are the same functions at any time. Tolerances: about 100x the measured, relative errors
    of 1e-12 or less."""
    n = 20 if h == 0.002 else 7
    d = _at_common_times(params, inputs, 0.05, int(round(every * h / 0.05)), h, every, n)
    print({k: f"{v:.1e}" for k, v in d.items()})
    assert d["q_BI"] < 1e-11 and d["sun_B"] < 2e-11
    assert d["w_BI_B"] < 1e-13 and d["H_I"] < 1e-14 and d["E_kin"] < 1e-12
    assert d["r_I"] < 1e-6 and d["v_I"] < 1e-9 and d["B_B"] < 1e-15
    assert d["h_wheel"] < 1e-14 and d["w_wheel"] < 1e-9


def test_interpolation_at_arbitrary_times_against_the_exact_models():
    """Outputs every 0.07 s (between the grid points and off the sub-step lattice) against the
    field, sun and shadow models evaluated at each output instant and position and a DOP853
    orbit: within the bounds of the lattice outputs (test_environment.py), B_I 0.03 nT."""
    d_B, d_sun, d_ill, d_r = interpolation_errors({}, 2000, 0.07)
    print(f"every 0.07 s: B_I {d_B * 1e9:.4f} nT, sun {d_sun:.1e} rad, illumination {d_ill:.1e}, r {d_r:.1e} m")
    assert d_B < 0.03e-9 and d_sun < 1e-11 and d_ill < 1e-8 and d_r < 2e-5


def test_the_lattice_is_taken_up_again():
    """25 steps of 0.002 s end on the sub-step lattice (t = 0.05 s within rounding): from
    there, steps of 0.1, 0.2 and 1 s give the same bits again, as from t0."""
    names = ("q_BI", "w_BI_B", "r_I", "B_B", "h_wheel", "tau_dist_B")
    runs = []
    for h in (0.1, 0.2, 1.0):
        p = Plant(BUSY, BUSY_INPUTS)
        for _ in range(25):
            p.step(0.002)
        p.step(0.95)                        # on to t = 1 s: whole sub-steps again
        runs.append(record(p, int(round(20 / h)), h, names=names, every=int(round(1 / h))))
    for other in runs[1:]:
        for n in names:
            assert np.array_equal(runs[0][n], other[n]), n


def test_whole_sub_steps_pass_float_rounding():
    """0.3 / 0.05 = 5.999999999999999 in floats: six sub-steps, the lattice's bits (the same
    trajectory as 0.1 s steps)."""
    a = run({}, 10, 0.3, names=("q_BI", "r_I"))
    b = run({}, 30, 0.1, names=("q_BI", "r_I"), every=3)
    assert np.array_equal(a["q_BI"], b["q_BI"]) and np.array_equal(a["r_I"], b["r_I"])
