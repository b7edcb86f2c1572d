"""The wheel FDIR of the flight software (fmus/adcs_fsw/fdir.c) against wheels simulated here
by their momentum law h' = s tau (s = 1 healthy, 0 failed, 0.3 degraded; a stuck rotor reads
zero speed) with Gaussian tachometer noise: no flag on healthy wheels over 1e5 cycles, the
latency and the cause of each fault kind, the longer window of a small command, the momentum
limit; through the core: the switch off, the telecommand's code, the parameter checks."""
from __future__ import annotations

import ctypes
import math
from ctypes import POINTER, Structure, c_double, c_int, c_int64

import numpy as np
import pytest

from support import clib
from fmus.core import Core, CoreError

JW, SIGMA, P, H_MAX = 1.88e-5, 0.1, 0.1, 0.0118
N_WIN, N_MAX, PERSIST = 20, 6000, 3          # the defaults: 2 s, 600 s, 3 windows
D = POINTER(c_double)


class WheelFdir(Structure):
    """fmus/adcs_fsw/state.h's FswWheelFdir."""
    _fields_ = [("on", c_int), ("persistence", c_int), ("n", c_int64), ("n_max", c_int64),
                ("c_min", c_double), ("sigma_d", c_double), ("ratio", c_double), ("stuck_speed", c_double),
                *[(f, c_int * 4) for f in ("health", "open", "blocked", "fails")], ("count", c_int64 * 4),
                *[(f, c_double * 4) for f in ("h0", "cmd", "speed", "rho", "d_fail")]]


@pytest.fixture(scope="module")
def fdir():
    lib = clib.model("AdcsFsw")
    init = clib.fn(lib, "fsw_wheel_fdir_init", None, POINTER(WheelFdir), c_int, c_int64, c_int64, c_int, c_double,
                   c_double, c_double, c_double)
    update = clib.fn(lib, "fsw_wheel_fdir_update", c_int, POINTER(WheelFdir), c_int, D, D, D, D, c_double)

    def make():
        f = WheelFdir()
        init(ctypes.byref(f), 1, N_WIN, N_MAX, PERSIST, JW * SIGMA, 10.0, 0.5, 1.0)
        return f

    def cycle(f, h, omega, tau_prev):
        arr = lambda x: (c_double * 4)(*x)   # noqa: E731
        return update(ctypes.byref(f), 3, arr(h), arr(omega), arr(tau_prev), arr([H_MAX] * 4), P)
    return make, cycle


def simulate(fdir, tau_of_k, n, scale_of_k=lambda k: np.ones(3), stuck_of_k=lambda k: np.zeros(3, bool), seed=1,
             h0=(2e-3, -1e-3, 4e-3)):
    """Run n cycles; the body at rest (w = 0: h = Jw Omega). Returns (cycle of each declaration or
    None, final health, the struct)."""
    make, cycle = fdir
    f, rng = make(), np.random.default_rng(seed)
    h = np.array(h0, float)
    tau_prev = np.zeros(3)
    declared = [None] * 3
    for k in range(n):
        stuck = stuck_of_k(k)
        h = np.where(stuck, 0.0, h)                       # a locked rotor: no speed relative to the body
        omega = h / JW + SIGMA * rng.standard_normal(3)
        bits = cycle(f, [*(JW * omega), 0.0], [*omega, 0.0], [*tau_prev, 0.0])
        for j in range(3):
            if bits & (1 << j):
                declared[j] = k
        tau = np.asarray(tau_of_k(k), float)
        h = np.where(stuck, 0.0, np.clip(h + scale_of_k(k) * tau * P, -H_MAX, H_MAX))
        tau_prev = tau
    return declared, list(f.health[:3]), f


def test_threshold_is_k_sigma_of_the_delivered_impulse(fdir):
    f = fdir[0]()
    assert f.c_min == pytest.approx(10.0 * math.sqrt(2.0) * JW * SIGMA, rel=1e-15)


def test_healthy_noisy_wheels_raise_no_flag_in_1e5_cycles(fdir):
    """Commands of every size and sign (large slews, holding torques of 1e-7 N.m, sign changes),
    wheels driven into their momentum limit: no declaration on any wheel."""
    rng = np.random.default_rng(7)
    levels = rng.choice([6e-4, 1e-4, 1e-5, 1e-6, 1e-7], size=(1000, 3)) * rng.choice([-1, 1], size=(1000, 3))
    declared, health, f = simulate(fdir, lambda k: levels[k // 100], 100000, seed=3)
    assert declared == [None] * 3 and health == [0, 0, 0]
    # the rho of the last tested windows: the test was exercised, near 1
    assert all(abs(f.rho[j] - 1.0) < 0.5 for j in range(3))


@pytest.mark.parametrize("kind, code", [("no torque", 1), ("stuck", 2), ("degraded 0.3", 3)])
def test_each_fault_kind_is_declared_with_its_cause_within_four_windows(fdir, kind, code):
    """1e-4 N.m on every wheel (the impulse over 2 s is 7.5 times the threshold), wheel 2
    faulty from cycle 1000: declared after the persistence of 3 windows, the one the fault began
    in counted (a locking rotor's lost momentum fails it at once), with the cause; the healthy
    wheels never."""
    k0 = 1000
    tau = lambda k: np.array([1e-4, -1e-4, 1e-4]) * (1 if (k // 500) % 2 else -1)   # noqa: E731
    faulty = lambda k: np.array([False, k >= k0, False])                           # noqa: E731
    if kind == "stuck":
        args = {"stuck_of_k": faulty}
    else:
        s = 0.0 if kind == "no torque" else 0.3
        args = {"scale_of_k": lambda k: np.where(faulty(k), s, 1.0)}
    declared, health, _ = simulate(fdir, tau, 2000, **args)
    assert health == [0, code, 0]
    latency = declared[1] - k0
    print(f"{kind}: declared {latency * P:.1f} s after the fault")
    assert (PERSIST - 1) * N_WIN <= latency <= PERSIST * N_WIN


@pytest.mark.parametrize("scale, code", [(0.3, 3), (0.0, 1)])
def test_cause_at_the_smallest_tested_command(fdir, scale, code):
    """A command whose 2 s impulse is just above the threshold (one window's rho known to 0.1):
    over 40 noise seeds a wheel delivering 30 % is declared below half its command and a dead one
    no torque, every time (the failing windows' rho together, against 3 sigma of zero)."""
    tau = 1.05 * 10.0 * math.sqrt(2.0) * JW * SIGMA / (N_WIN * P)
    for seed in range(40):
        _, health, _ = simulate(fdir, lambda k: [tau, tau, tau], 2000, seed=seed,
                                scale_of_k=lambda k: np.array([1.0, scale if k >= 500 else 1.0, 1.0]))
        assert health == [0, code, 0], seed


def test_wheel_above_half_its_command_is_not_declared(fdir):
    declared, health, _ = simulate(fdir, lambda k: [1e-4, 1e-4, 1e-4], 3000,
                                   scale_of_k=lambda k: np.array([1.0, 0.6, 1.0]))
    assert declared == [None] * 3


def test_small_holding_command_is_tested_over_a_longer_window(fdir):
    """1e-6 N.m: the commanded impulse reaches the threshold 2.66e-5 N.m.s after 26.6 s, so each
    window is 266 cycles and a failed wheel is declared after three of them (the first with
    the failure counts)."""
    declared, health, _ = simulate(fdir, lambda k: [1e-6, 1e-6, 1e-6], 2000,
                                   scale_of_k=lambda k: np.array([1.0, 0.0 if k >= 100 else 1.0, 1.0]))
    assert health == [0, 1, 0]
    n_window = math.ceil(10.0 * math.sqrt(2.0) * JW * SIGMA / (1e-6 * P))
    assert 2 * n_window <= declared[1] - 100 <= 3 * n_window


def test_no_test_at_the_momentum_limit(fdir):
    """A wheel held at h_max by a command pushing outward delivers nothing (the plant's limit):
    its windows are blocked, not failed."""
    declared, health, _ = simulate(fdir, lambda k: [6e-4, 6e-4, 6e-4], 3000, h0=(0.0, 0.0, 0.0))
    assert declared == [None] * 3


def fsw(params: dict) -> Core:
    c = Core.load("AdcsFsw")
    c.setup(0.0)
    c.enter_init()
    c.set(params)
    c.exit_init()
    return c


def test_telecommand_sets_its_own_code_and_the_switch_turns_detection_off():
    c = fsw({"wheel_failed_tc[2]": True, "fdir_wheels": False})
    c.step(0.0, 0.1)
    assert list(c.get("wheel_health")) == [0, 4, 0, 0]


@pytest.mark.parametrize("name, value, valid", [
    ("fdir_wheel_ratio", 0.0, "0 < x <= 1"),
    ("fdir_tach_sigma", 0.0, "> 0 rad/s"),
    ("fdir_wheel_window", 0.01, "fsw_period to 1e4 s"),
    ("fdir_wheel_window_max", 1.0, "fdir_wheel_window to 1e5 s"),
    ("fdir_wheel_persistence", 0, "1 to 1e6 windows"),
])
def test_bad_parameters_are_named(name, value, valid):
    with pytest.raises(CoreError, match=rf"parameter {name} = .* is invalid: valid range is {valid}"):
        fsw({name: value})
