"""Several spacecraft in one orchestrator process (issue 7; the basis of formation scenarios):
three complete systems, each its own three FMU instances, run side by side with their steps
interleaved (step A, step B, step C, ...): CONASAT nominal, CONASAT from another initial
attitude and rate, and Goliat case 1 (another parameter set, the two-axis mode, the star
tracker). Each must give the same bits as when it runs alone, in every output of every
component at every step.

What could make them interfere: pythonfmu runs every instance in this one interpreter, and
instances of one build share its Python package in sys.modules (module-level state would be
shared); the instances of a system sharing one System also share one loaded FMU binary each.
The systems below do both: B shares A's System (same unzipped FMUs, same shared libraries),
C loads its own.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from orchestration import api
from orchestration.engine.events import schedule
from orchestration.engine.master import Master
from orchestration.scenario.definition import SWEEP_ORDER, load_scenario
from orchestration.ssp.package import SSP_FILE
from orchestration.ssp.system import load_system

STOP = 100.0  # s: 1000 steps of 0.1 s each

pytestmark = pytest.mark.skipif(not SSP_FILE.exists(), reason="build/ssp/CubeSatADCS.ssp not built")


class Rows:
    """A recorder that keeps the rows, as bytes (equal bytes, equal bits)."""

    def __init__(self):
        self.rows = []

    def write(self, times, values):
        self.rows += [(np.float64(t).tobytes(), row.tobytes()) for t, row in zip(times, np.asarray(values))]


def _scenarios():
    a = load_scenario("conasat-nominal")
    b = dataclasses.replace(a, name="conasat-other-attitude", parameters={
        **a.parameters, "plant.att0_euler_deg": [-20.0, 45.0, 170.0], "plant.w0_BI_B_rpm": [-0.3, 0.5, 0.2]})
    return {"A": a, "B": b, "C": load_scenario("goliat-case1")}


def _master(system, sc) -> Master:
    values, _named = api.start_values(system, sc, {})
    outputs = [(c, n) for c in SWEEP_ORDER for n, v in system.components[c].variables.items()
               if v.causality == "output"]
    initial = {(c, n): v for c, n, v in values}
    actions = schedule(sc.events, system, sc.start_time, sc.step, initial)
    m = Master(system, step=sc.step, start_time=sc.start_time, stop_time=STOP, multiples=sc.multiples,
               order=SWEEP_ORDER, start_values=values, actions=actions, record=outputs, record_every=1)
    m.recorder = Rows()
    return m


@pytest.fixture(scope="module")
def alone() -> dict[str, list]:
    out = {}
    for key, sc in _scenarios().items():
        with load_system(SSP_FILE) as system:
            m = _master(system, sc)
            try:
                m.initialize()
                m.run()
            finally:
                m.close()
            out[key] = m.recorder.rows
    return out


def test_three_systems_interleaved_give_the_bits_of_each_alone(alone):
    scenarios = _scenarios()
    with load_system(SSP_FILE) as shared, load_system(SSP_FILE) as own:
        masters = {"A": _master(shared, scenarios["A"]), "B": _master(shared, scenarios["B"]),
                   "C": _master(own, scenarios["C"])}
        try:
            for m in masters.values():
                m.initialize()
            while any(m.steps_done < m.n_steps for m in masters.values()):
                for m in masters.values():
                    m.run(steps=1)
        finally:
            for m in masters.values():
                m.close()
    for key, m in masters.items():
        assert m.steps_done == m.n_steps == 1000 and m.time == pytest.approx(STOP)
        assert len(m.recorder.rows) == 1000
        assert m.recorder.rows == alone[key], key


def test_the_three_spacecraft_really_differ(alone):
    # else "the same as alone" would hold trivially for a shared state
    last = [alone[k][-1][1] for k in "ABC"]
    assert len(set(last)) == 3


def test_run_in_pieces_is_the_run_in_one_go(alone):
    # Master.run(steps=n) resumes where it stopped: 1000 steps as 7 + 300 + the rest
    with load_system(SSP_FILE) as system:
        m = _master(system, _scenarios()["A"])
        try:
            m.initialize()
            for steps in (7, 300, None):
                m.run(steps=steps)
            assert m.time == pytest.approx(STOP)
        finally:
            m.close()
    assert m.recorder.rows == alone["A"]
