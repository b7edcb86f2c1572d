"""Reduced issue-6 validation of conasat-acquisition: the hand-over phase. From a slow tumble
(0.3 rpm per axis) in ACQUISITION with the automatic mode logic, the flight software must
switch to NOMINAL once the rates have been low for acq_persistence (300 s) and the filter has
converged, exactly once, and then point within 5 deg; the run stops early (AcquisitionStop)
300 s after the error has stayed below 5 deg. The 5 rpm detumbling and the 50-run campaign
are `make validate`."""
from orchestration.api import run_scenario
from orchestration.validation import AcquisitionStop, acquisition_metrics


class FakeMaster:
    def __init__(self):
        self.time, self.mode, self.q = 0.0, 1, (0.0, 0.0, 0.0, 1.0)

    def value(self, comp, name):
        if name == "mode":
            return self.mode
        return self.q[int(name[-2]) - 1]


def test_stop_condition_needs_nominal_and_5_deg_held():
    stop, m = AcquisitionStop(hold=100.0), FakeMaster()
    for m.time in (0.0, 50.0, 200.0):               # ACQUISITION: never stops
        assert not stop(m)
    m.mode = 2
    s6 = 0.05233595624294383                         # sin(3 deg): a 6 deg rotation about x
    m.q = (s6, 0.0, 0.0, (1 - s6 * s6) ** 0.5)
    for m.time in (210.0, 400.0):
        assert not stop(m)
    m.q = (0.0, 0.0, 0.0, 1.0)
    m.time = 410.0
    assert not stop(m)
    m.time = 509.0
    assert not stop(m)
    m.time = 510.0
    assert stop(m)
    m.mode, m.time = 1, 520.0                        # leaving NOMINAL restarts the clock
    assert not stop(m)


def test_switches_to_nominal_once_and_points_within_5_deg(tmp_path):
    r = run_scenario("conasat-acquisition", stop_time=2000.0, plots=False, out_dir=tmp_path,
                     overrides={"plant.w0_BI_B_rpm": [0.3, -0.3, 0.3]},
                     stop_when=AcquisitionStop(hold=300.0))
    m = acquisition_metrics(r.signals)
    assert r.complete and r.summary["stopped_early_at"] is not None
    assert m["switches"] == 1 and m["final_mode"] == 2
    assert 300.0 <= m["t_nominal_s"] <= 400.0       # the 300 s persistence, the filter converged
    assert m["t_within_5deg_s"] is not None and m["t_within_5deg_s"] < 1000.0
