"""Direct tests of the Sensors model core (no FMI): noise streams, sample clock, star
tracker noise about and across a tilted boresight."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import chi2

from fmus.sensors.interface import SENSORS
from fmus.sensors.model import SensorsModel
from fmus.sensors.noise import GaussianStream, RandomWalk
from fmus.sensors.sensor import Sensor

PARAMS = {v.name: v.start for v in SENSORS.of("parameter")}
INPUTS = {v.name: v.start for v in SENSORS.of("input")}


def gen(seed=3):
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))


@pytest.mark.parametrize("block", [1, 7, 1000])
def test_stream_rows_do_not_depend_on_block_size_or_skipped_rows(block):
    ref = gen().standard_normal((3000, 4))
    s = GaussianStream(gen(), 4, block)
    ks = [0, 1, 2, 5, 6, 999, 1000, 1001, 2047, 2999]
    assert [s.row(k) for k in ks] == ref[ks].tolist()


@pytest.mark.parametrize("block", [1, 7, 1000])
def test_random_walk_is_a_sequential_sum_whatever_the_block(block):
    sigma, x0 = 0.3, (1.0, -2.0)
    w = gen().standard_normal((2500, 2)) * sigma
    ref = [list(x0)]
    for row in w[:-1]:  # x_k = x_0 + sum_{j<k} w_j, summed one by one
        ref.append([ref[-1][0] + row[0], ref[-1][1] + row[1]])
    rw = RandomWalk(gen(), x0, sigma, block)
    assert [rw.row(k) for k in (0, 1, 3, 999, 1000, 2499)] == [ref[k] for k in (0, 1, 3, 999, 1000, 2499)]


class _Probe(Sensor):
    prefix = "gyro"
    zero = ()


@pytest.mark.parametrize("h, period", [(0.1, 0.1), (0.02, 0.1), (0.1, 1.0), (0.01, 0.03), (0.3, 0.1)])
def test_clock_takes_every_instant_once_despite_float_rounding(h, period):
    """t accumulated as the master does (t += h); instants k T in [t, t + h)."""
    clock = _Probe({"gyro_period": period, "gyro_fault_noise_factor": 1.0}, 1000.0)
    t, taken = 1000.0, 0
    for n in range(1, 20001):
        k = clock.last_sample(t + h)
        if k >= 0:
            assert k == clock.next - 1
        t += h
        taken = clock.next
        assert taken == math.floor(round(n * h / period, 6) - 1e-9) + 1  # instants < n h


def test_star_tracker_noise_across_and_about_a_tilted_boresight():
    bs = np.array([1.0, -2.0, 2.0]) / 3.0
    p = {**PARAMS, "st_on": True, "st_boresight_B": tuple(bs), "seed": 8}
    q_true = tuple(Rotation.from_rotvec([0.4, -0.1, 1.2]).as_quat())
    u = {**INPUTS, "q_BI": q_true}
    m = SensorsModel(p, 0.0, u)
    n = 10_000
    q = np.array([m.step(0.5 * k, 0.5, u)["st_q_BI"] for k in range(n)])
    th = (Rotation.from_quat(q_true).inv() * Rotation.from_quat(q)).as_rotvec()
    about = th @ bs
    across = th - np.outer(about, bs)
    arcsec = math.pi / 180 / 3600
    lo, hi = np.sqrt(chi2.ppf([0.005, 0.995], n - 1) / (n - 1))
    assert lo <= about.std(ddof=1) / (200 * arcsec) <= hi
    assert abs(about.mean()) < 2.576 * 200 * arcsec / math.sqrt(n)
    # across: two independent components, |across|^2 / sigma^2 ~ chi2(2) per sample
    r2 = np.sum(across**2, axis=1) / (20 * arcsec) ** 2
    lo2, hi2 = chi2.ppf([0.005, 0.995], 2 * n) / n  # the mean of r2 is 2
    assert lo2 <= r2.mean() <= hi2


def test_flat_step_is_step_in_interface_order():
    """step_flat (the FMU adapter's path) gives step()'s outputs as one list in table order."""
    p = dict(PARAMS, st_on=True, gyro_period=0.05)
    u = dict(INPUTS, w_BI_B=(0.01, -0.02, 0.03), w_wheel=(10.0, -20.0, 5.0, 0.0))
    a, b = SensorsModel(p, 0.0, u), SensorsModel(p, 0.0, u)
    for k in range(50):
        flat = a.step_flat(0.1 * k, 0.1, u)
        assert flat == SENSORS.flatten_outputs(b.step(0.1 * k, 0.1, u))
    assert SENSORS.group_outputs(flat) == b.outputs()
