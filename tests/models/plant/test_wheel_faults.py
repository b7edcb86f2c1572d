"""The plant's wheel fault kinds (fmus/plant/plant.c, wheels.c): a degraded wheel
(`wheel_torque_scale`) against the exact momentum law h = s tau t, a stuck wheel
(`wheel_stuck`: rotor locked to the body) against momentum conservation and, as the rigid
body it forms with the body, scipy's DOP853 of Euler's equation."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fmus.core import Core, CoreError

JW = 1.88e-5
J_B = np.diag([0.0547, 0.0519, 0.0574])
JP = J_B - JW * np.eye(3)                      # the body without the three rotors' spin inertia
QUIET = {"residual_dipole_on": False, "gravity_gradient_on": False}
NAMES = ("w_BI_B", "h_wheel", "w_wheel", "tau_wheel", "H_I", "E_kin")


def plant(params: dict, inputs: dict | None = None) -> Core:
    c = Core.load("Plant")
    c.setup(0.0)
    c.enter_init()
    c.set({**QUIET, **params, **(inputs or {})})
    c.exit_init()
    return c


def run(c: Core, n: int, h: float, inputs=None, t0: float = 0.0) -> dict:
    """n steps of h from t0 (inputs: a dict set before the first step, or t -> dict before each)."""
    rec = {k: [] for k in ("t", *NAMES)}
    t = t0
    for i in range(n):
        if callable(inputs):
            c.set(inputs(t))
        elif inputs and i == 0:
            c.set(inputs)
        c.step(t, h)
        t += h
        rec["t"].append(t)
        for k in NAMES:
            rec[k].append(np.atleast_1d(np.asarray(c.get(k), float)))
    return {k: np.array(v) for k, v in rec.items()}


def test_degraded_wheel_delivers_its_fraction_of_the_clipped_command():
    """From rest with zero momentum: h = s clip(tau) t exactly, w = -J_p^-1 h, H_I = 0; wheel 2's
    command beyond the 0.625 mN.m limit gives s times the limit."""
    s = np.array([0.4, 0.25, 1.0])
    tau = np.array([2e-4, -1e-3, 3e-4])
    c = plant({"w0_BI_B_rpm": (0.0, 0.0, 0.0)}, {"wheel_torque_scale": (*s, 1.0)})
    rec = run(c, 200, 0.1, {"tau_w_cmd": (*tau, 0.0)})
    delivered = s * np.clip(tau, -0.625e-3, 0.625e-3)
    h = rec["h_wheel"][:, :3]
    assert np.allclose(h, delivered * rec["t"][:, None], rtol=1e-13, atol=0)
    assert np.abs(rec["tau_wheel"][:, :3] - delivered).max() == 0.0
    assert np.allclose(rec["w_BI_B"], -np.linalg.solve(JP, h.T).T, rtol=1e-12, atol=1e-18)
    assert np.abs(rec["H_I"]).max() < 1e-16


def test_torque_scale_outside_0_1_is_a_named_input_error():
    c = plant({"w0_BI_B_rpm": (0.0, 0.0, 0.0)})
    c.set({"wheel_torque_scale": (1.0, 1.5, 1.0, 1.0)})
    with pytest.raises(CoreError, match=r"input wheel_torque_scale = .* is invalid: must be 0 to 1"):
        c.step(0.0, 0.1)


def test_locking_a_spinning_rotor_conserves_momentum_and_leaves_a_rigid_body_of_inertia_J_B():
    """The z rotor spins at h0 = 2 mN.m.s with the body at rest; at the lock the total momentum
    H_B = (0, 0, h0) is kept and the body with its locked rotor turns at w = J_B^-1 H_B, the
    rotor's relative speed zero, the energy the rigid body's 1/2 H^T J_B^-1 H."""
    h0 = 2e-3
    c = plant({"w0_BI_B_rpm": (0.0, 0.0, 0.0), "wheel_h0": (0.0, 0.0, h0, 0.0), "att0_frame": 1,
               "att0_euler_deg": (0.0, 0.0, 0.0)})
    rec = run(c, 1, 0.1, {"wheel_stuck": (False, False, True, False)})
    H = np.array([0.0, 0.0, h0])
    w = np.linalg.solve(J_B, H)
    assert np.allclose(rec["w_BI_B"][-1], w, rtol=1e-14, atol=1e-20)
    assert abs(rec["w_wheel"][-1, 2]) < 1e-12
    assert np.allclose(rec["H_I"][-1], H, rtol=1e-14, atol=1e-20)   # B = I at t0, turning about z
    assert rec["E_kin"][-1] == pytest.approx(0.5 * H @ w, rel=1e-13)
    # the lock's impulse over the step: -(h0 - Jw w_z) / 0.1 s
    assert rec["tau_wheel"][-1, 2] == pytest.approx(-(h0 - JW * w[2]) / 0.1, rel=1e-12)


def test_stuck_rotor_tumbles_with_the_body_as_euler_equation_for_J_B_says():
    """Tumbling, the z rotor locked from the start, x and y idle (h = 0, no torque: they add
    nothing to H): the body with the locked rotor is a rigid body of inertia
    J = J_p + Jw e_z e_z^T; 600 s against DOP853 of J w' = -w x J w. |H| and E are conserved."""
    w0 = np.array([0.6, 0.3, 0.9]) * 2 * np.pi / 60
    c = plant({"w0_BI_B_rpm": (0.6, 0.3, 0.9)}, {"wheel_stuck": (False, False, True, False)})
    rec = run(c, 6000, 0.1)
    assert np.abs(rec["w_wheel"][:, 2]).max() < 1e-12
    # the rotor starts with h = 0, i.e. turning at -w_z relative to the body: the lock at t0 makes
    # the rigid body of momentum H_B = J_p w0, rate J^-1 H_B
    J = JP + np.diag([0.0, 0.0, JW])
    w_lock = np.linalg.solve(J, JP @ w0)
    ref = solve_ivp(lambda t, w: np.linalg.solve(J, -np.cross(w, J @ w)), (0.0, rec["t"][-1]), w_lock,
                    method="DOP853", rtol=1e-12, atol=1e-15, t_eval=rec["t"])
    err = np.abs(rec["w_BI_B"] - ref.y.T).max() / np.linalg.norm(w0)
    H = np.linalg.norm(rec["H_I"], axis=1)
    dE = np.abs(rec["E_kin"] / rec["E_kin"][0] - 1).max()
    print(f"stuck z rotor, 600 s tumbling: |w - DOP853| / |w0| = {err:.1e}, |H| drift {np.ptp(H) / H[0]:.1e}, "
          f"energy drift {dE:.1e}")
    assert err < 2e-7      # the lock is re-applied after each 0.05 s sub-step: a first-order splitting
    assert np.ptp(H) / H[0] < 1e-12
    assert dE < 1e-8


def test_stuck_rotor_takes_no_motor_torque():
    """A command on the stuck wheel changes nothing: the same bits as without it."""
    base = {"w0_BI_B_rpm": (0.2, -0.1, 0.3), "wheel_h0": (1e-3, 0.0, -2e-3, 0.0)}
    stuck = {"wheel_stuck": (True, False, False, False)}
    a = run(plant(base, stuck), 300, 0.1, {"tau_w_cmd": (5e-4, 1e-4, 0.0, 0.0)})
    b = run(plant(base, stuck), 300, 0.1, {"tau_w_cmd": (0.0, 1e-4, 0.0, 0.0)})
    for k in ("w_BI_B", "h_wheel", "H_I"):
        assert np.array_equal(a[k], b[k])
    assert np.abs(a["w_wheel"][:, 0]).max() < 1e-12
