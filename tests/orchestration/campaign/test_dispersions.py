"""Monte Carlo dispersions (orchestration/campaign/dispersions.py): the distributions drawn, their
reproducibility from (campaign seed, run index), and their independence of run order and of
the other dispersions.

Uniform on SO(3): the rotation angle of a Haar-distributed rotation has density
(1 - cos t)/pi on [0, pi], CDF (t - sin t)/pi (Miles 1965); Haar measure is also invariant
under composition with a fixed rotation, so the angle of q_fix (x) q has the same law. Both
are checked with Kolmogorov-Smirnov tests (angles computed by scipy's Rotation, an
independent implementation), and each test is shown to reject a sampler that is wrong in
the way it guards against. Seeds are fixed: the tests are deterministic, p > 0.01 is the
acceptance level for a correct sampler, p < 1e-6 the rejection a wrong one must show.
"""
from __future__ import annotations

import math
import zlib

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import kstest

from orchestration.campaign import dispersions as disp
from orchestration.errors import ScenarioError
from orchestration.campaign.montecarlo import apply_event_overrides
from orchestration.scenario.definition import Event, Scenario

N_RUNS = 4000


def so3_angle_cdf(t):
    return (t - np.sin(t)) / math.pi


def angles(q) -> np.ndarray:
    return Rotation.from_quat(np.asarray(q)).magnitude()  # scipy: scalar-last, like ours


def parse(table, n_events=0):
    return disp.parse_dispersions(table, "test.toml", n_events)


def draws(table, seed, runs, nominal=None, n_events=0):
    ds = parse(table, n_events)
    return [disp.draw(ds, seed, k, nominal) for k in runs]


# ---------------------------------------------------------------------------- SO(3)
def test_uniform_so3_over_runs_has_the_haar_angle_law():
    out = draws({"att": {"kind": "uniform_so3"}}, 2026, range(N_RUNS))
    q = np.array([ov["plant.q0"] for ov, _ in out])
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0, rtol=0, atol=1e-15)
    assert np.all(q[:, 3] >= 0.0)
    assert all(ov["plant.att0_euler_seq"] == 0 for ov, _ in out)   # selects q0 in the plant
    theta = angles(q)
    assert kstest(theta, so3_angle_cdf).pvalue > 0.01
    assert np.allclose([dr["att.angle_deg"] for _, dr in out], np.degrees(theta), rtol=0, atol=1e-9)
    # invariance: composed with a fixed rotation the law is unchanged
    fixed = Rotation.from_rotvec([0.3, -1.1, 0.7])
    assert kstest((fixed * Rotation.from_quat(q)).magnitude(), so3_angle_cdf).pvalue > 0.01


def test_uniform_so3_matches_an_independent_sampler_and_the_tests_have_power():
    rng = np.random.default_rng(5)
    q = disp.uniform_so3(rng, 50_000)
    theta = angles(q)
    assert kstest(theta, so3_angle_cdf).pvalue > 0.01
    assert kstest(theta, Rotation.random(50_000, random_state=6).magnitude()).pvalue > 0.01
    c = Rotation.from_quat(q).as_matrix()                      # E[C] = 0, E[C_ij^2] = 1/3
    assert np.max(np.abs(c.mean(axis=0))) < 4.0 * math.sqrt(1.0 / 3.0 / len(q))
    assert np.max(np.abs((c ** 2).mean(axis=0) - 1.0 / 3.0)) < 0.01
    # uniform Euler angles are not uniform on SO(3): the angle test rejects them
    e = np.column_stack([rng.uniform(-np.pi, np.pi, 50_000), rng.uniform(-np.pi / 2, np.pi / 2, 50_000),
                         rng.uniform(-np.pi, np.pi, 50_000)])
    assert kstest(Rotation.from_euler("XYZ", e).magnitude(), so3_angle_cdf).pvalue < 1e-6
    # the right angle law about one fixed axis: only the invariance test sees it
    wrong = Rotation.from_rotvec(np.outer(theta, [0.0, 0.0, 1.0]))
    assert kstest(wrong.magnitude(), so3_angle_cdf).pvalue > 0.01
    assert kstest((Rotation.from_rotvec([1.2, 0, 0]) * wrong).magnitude(), so3_angle_cdf).pvalue < 1e-6


def test_unit_vectors_are_uniform_on_the_sphere():
    v = disp.unit_vectors(np.random.default_rng(8), 20_000)
    assert np.allclose(np.linalg.norm(v, axis=1), 1.0, rtol=0, atol=1e-15)
    # Archimedes: each coordinate is uniform on [-1, 1]; the azimuth is uniform
    for k in range(3):
        assert kstest(v[:, k], "uniform", args=(-1.0, 2.0)).pvalue > 0.01
    assert kstest(np.arctan2(v[:, 1], v[:, 0]), "uniform", args=(-np.pi, 2 * np.pi)).pvalue > 0.01


# ---------------------------------------------------------------------------- reproducibility
TABLE = {
    "att": {"kind": "uniform_so3"},
    "rate": {"kind": "rate", "magnitude": {"uniform": [0.5, 2.0]}},
    "noise": {"kind": "uniform", "target": "sensors.gyro_noise_deg_h", "low": 2.0, "high": 8.0},
    "seed": {"kind": "seed"},
}


def test_draws_follow_the_documented_recipe():
    """Run k of dispersion `name` draws from PCG64(SeedSequence([seed, k, crc32(name)])):
    anyone can recompute a run's draws from (seed, k) alone."""
    (ov, _), = draws({"att": {"kind": "uniform_so3"}}, 17, [42])
    g = np.random.Generator(np.random.PCG64(np.random.SeedSequence([17, 42, zlib.crc32(b"att")])))
    n = g.standard_normal(4)
    n /= np.linalg.norm(n)
    assert ov["plant.q0"] == (n if n[3] >= 0 else -n).tolist()


def test_draws_do_not_depend_on_run_order_or_on_other_dispersions():
    forward = draws(TABLE, 99, range(50))
    order = np.random.default_rng(1).permutation(50)
    shuffled = dict(zip(order, draws(TABLE, 99, order)))
    assert all(shuffled[k] == forward[k] for k in range(50))
    assert draws(TABLE, 99, range(50)) == forward                     # and again, identical
    alone = draws({"rate": TABLE["rate"]}, 99, range(50))
    assert all(a[0]["plant.w0_BI_B_rpm"] == f[0]["plant.w0_BI_B_rpm"] for a, f in zip(alone, forward))
    # different runs and different campaign seeds draw differently
    assert len({tuple(ov["plant.q0"]) for ov, _ in forward}) == 50
    other = draws(TABLE, 100, range(50))
    assert all(o[0]["plant.q0"] != f[0]["plant.q0"] for o, f in zip(other, forward))


def test_negative_seed_or_index_is_rejected():
    ds = parse(TABLE)
    with pytest.raises(ScenarioError):
        disp.draw(ds, -1, 0)
    with pytest.raises(ScenarioError):
        disp.draw(ds, 0, -3)


# ---------------------------------------------------------------------------- each kind
def test_rate_magnitude_and_axis():
    out = draws({"rate": TABLE["rate"]}, 3, range(N_RUNS))
    w = np.array([ov["plant.w0_BI_B_rpm"] for ov, _ in out])
    mag = np.array([dr["rate.magnitude"] for _, dr in out])
    assert np.allclose(np.linalg.norm(w, axis=1), mag, rtol=1e-15, atol=0)
    assert kstest(mag, "uniform", args=(0.5, 1.5)).pvalue > 0.01
    assert kstest(w[:, 2] / mag, "uniform", args=(-1.0, 2.0)).pvalue > 0.01
    (ov, _), = draws({"r": {"kind": "rate", "magnitude": {"normal": [1.0, 0.1]}, "axis": [0, 3, 4]}}, 3, [0])
    w = np.array(ov["plant.w0_BI_B_rpm"])
    assert np.allclose(w / np.linalg.norm(w) * np.sign(w[1]), [0.0, 0.6, 0.8], rtol=0, atol=1e-15)


def test_scale_of_an_inertia_matrix_keeps_it_symmetric_positive_definite():
    j_diag = [[0.0547, 0.0, 0.0], [0.0, 0.0519, 0.0], [0.0, 0.0, 0.0574]]
    spec = {"J": {"kind": "scale", "target": "plant.J_B", "factor": {"normal": [1.0, [0.05, 0.05, 0.1]]}}}
    (ov, dr), = draws(spec, 4, [0], nominal={"plant.J_B": j_diag}.__getitem__)
    s = np.array([dr[f"J.factor[{k}]"] for k in (1, 2, 3)])
    assert np.allclose(np.diag(ov["plant.J_B"]), np.diag(j_diag) * s, rtol=1e-15, atol=0)  # principal moments
    assert np.count_nonzero(np.array(ov["plant.J_B"]) - np.diag(np.diag(ov["plant.J_B"]))) == 0
    j_full = np.array([[0.06, 0.004, -0.002], [0.004, 0.05, 0.001], [-0.002, 0.001, 0.055]])
    (ov, dr), = draws(spec, 4, [0], nominal={"plant.J_B": j_full.tolist()}.__getitem__)
    j = np.array(ov["plant.J_B"])
    d = np.diag(np.sqrt(s))
    assert np.allclose(j, d @ j_full @ d, rtol=1e-15, atol=0)
    assert np.array_equal(j, j.T) and np.all(np.linalg.eigvalsh(j) > 0.0)
    # a vector scales element-wise, a scalar by one factor
    (ov, dr), = draws({"t": {"kind": "scale", "target": "plant.wheel_torque_max",
                              "factor": {"uniform": [0.8, 1.0]}}}, 4, [1],
                      nominal={"plant.wheel_torque_max": [1e-3] * 4}.__getitem__)
    assert ov["plant.wheel_torque_max"] == [1e-3 * dr[f"t.factor[{k}]"] for k in range(1, 5)]
    (ov, dr), = draws({"a": {"kind": "scale", "target": "plant.aero_cd", "factor": {"uniform": [0.5, 1.5]}}},
                      4, [2], nominal={"plant.aero_cd": 2.2}.__getitem__)
    assert ov["plant.aero_cd"] == 2.2 * dr["a.factor"]


def test_normal_defaults_its_mean_to_the_nominal_and_broadcasts_sigma():
    spec = {"b": {"kind": "normal", "target": "sensors.gyro_bias_deg_h", "sigma": 10.0}}
    out = draws(spec, 6, range(N_RUNS), nominal={"sensors.gyro_bias_deg_h": [50.0, -20.0, 5.0]}.__getitem__)
    b = np.array([ov["sensors.gyro_bias_deg_h"] for ov, _ in out])
    half = 2.576 * 10.0 / math.sqrt(N_RUNS)                           # 99 % interval of the mean
    assert np.all(np.abs(b.mean(axis=0) - [50.0, -20.0, 5.0]) < half)
    assert np.all(np.abs(b.std(axis=0, ddof=1) / 10.0 - 1.0) < 0.04)  # 99 %: 2.576/sqrt(2N) = 0.029
    assert abs(np.corrcoef(b.T)[0, 1]) < 2.576 / math.sqrt(N_RUNS)    # independent elements
    (ov, _), = draws({"n": {"kind": "normal", "target": "x.y", "mean": [1.0, 2.0], "sigma": [0.0, 0.0]}}, 6, [0])
    assert ov["x.y"] == [1.0, 2.0]


def test_seed_is_an_fmi_integer():
    seeds = [ov["sensors.seed"] for ov, _ in draws({"s": {"kind": "seed"}}, 8, range(2000))]
    assert all(isinstance(s, int) and 0 <= s <= 2**31 - 1 for s in seeds)
    assert len(set(seeds)) == 2000


def test_event_time_and_probability_applied_to_the_scenario():
    spec = {"fail": {"kind": "event_time", "event": 2, "time": {"uniform": [100.0, 200.0]},
                     "probability": 0.25}}
    out = draws(spec, 9, range(N_RUNS), n_events=2)
    enabled = np.array([ov["events[2].enabled"] for ov, _ in out])
    times = np.array([ov["events[2].time"] for ov, _ in out])
    sigma = math.sqrt(0.25 * 0.75 / N_RUNS)
    assert abs(enabled.mean() - 0.25) < 4.0 * sigma
    assert kstest(times, "uniform", args=(100.0, 100.0)).pvalue > 0.01
    assert all((dr["fail.time_s"] is None) == (not ov["events[2].enabled"]) for ov, dr in out)

    sc = Scenario("s", "", "CONASAT", 1000.0,
                  events=[Event(10.0, {"plant.x": 1}), Event(20.0, {"plant.y": 2}, label="b")])
    moved, rest = apply_event_overrides(sc, {"events[2].time": 150.0, "plant.q0": [0, 0, 0, 1]})
    assert [e.time for e in moved.events] == [10.0, 150.0] and moved.events[1].label == "b"
    assert rest == {"plant.q0": [0, 0, 0, 1]}
    assert [e.time for e in sc.events] == [10.0, 20.0]            # the original is untouched
    dropped, _ = apply_event_overrides(sc, {"events[1].time": 5.0, "events[1].enabled": False})
    assert [e.time for e in dropped.events] == [20.0]
    with pytest.raises(ScenarioError, match="events"):
        apply_event_overrides(sc, {"events[3].time": 1.0})
    # probability 1 (the default) always keeps the event and says nothing about it
    (ov, _), = draws({"f": {"kind": "event_time", "event": 1, "time": {"normal": [50.0, 1.0]}}}, 9, [0], n_events=1)
    assert set(ov) == {"events[1].time"}


@pytest.mark.parametrize("table, match", [
    ({"a": {"kind": "gaussian"}}, "unknown kind"),
    ({"a": {"target": "plant.q0"}}, "kind"),
    ({"a": {"kind": "uniform_so3", "sigma": 1.0}}, "unknown keys"),
    ({"a": {"kind": "rate"}}, "missing 'magnitude'"),
    ({"a": {"kind": "rate", "magnitude": {"uniform": [2.0, 1.0]}}}, "high >= low"),
    ({"a": {"kind": "rate", "magnitude": {"poisson": [1.0, 2.0]}}}, "expected"),
    ({"a": {"kind": "rate", "magnitude": {"uniform": [0.0, 1.0]}, "axis": [0, 0, 0]}}, "axis"),
    ({"a": {"kind": "normal", "target": "sensors.gyro_noise_deg_h", "sigma": -1.0}}, "sigma"),
    ({"a": {"kind": "uniform", "target": "plant_q0", "low": 0.0, "high": 1.0}}, "component.variable"),
    ({"a": {"kind": "event_time", "event": 3, "time": {"uniform": [0.0, 1.0]}}}, "event must be 1 to 2"),
    ({"a": {"kind": "event_time", "event": 1, "time": {"uniform": [0.0, 1.0]}, "probability": 1.5}}, "probability"),
])
def test_malformed_dispersions_are_rejected_with_their_name(table, match):
    with pytest.raises(ScenarioError, match=match) as info:
        parse(table, n_events=2)
    assert "montecarlo.dispersions.a" in str(info.value)


def test_a_target_set_twice_is_rejected():
    ds = parse({"a": {"kind": "uniform_so3"}, "b": {"kind": "normal", "target": "plant.q0", "mean": [0, 0, 0, 1],
                                                    "sigma": 0.1}})
    with pytest.raises(ScenarioError, match="twice"):
        disp.draw(ds, 1, 0)
