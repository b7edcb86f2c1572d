"""Operating-mode state machine, fmus/adcs_fsw/modes.c, driven cycle by cycle.

Timing convention under test: a condition first true at cycle k0 fires at cycle
k0 + persistence / period exactly (not one cycle before); STANDBY leaves at t = separation_delay.
"""
from __future__ import annotations

import pytest

from support import adcs_fsw as md

P = 0.1


def _logic(mode0=md.STANDBY, sep=10.0, acq=300.0, safe=120.0):
    return md.ModeLogic(P, mode0, sep, acq, safe)


def _run(logic, n, **kw):
    """n cycles with the given flags; returns the list of modes."""
    args = dict(request=-1, rates_low=False, filter_converged=False, wheels=md.WHEELS_3AXIS,
                pointing_fault=False, wheel_saturation=False, filter_fault=False, sensor_fault=False,
                eclipse_near=False)
    args.update(kw)
    return [logic.update(**args) for _ in range(n)]


def test_cycles_rounding():
    assert md.cycles(300.0, 0.1) == 3000
    assert md.cycles(0.25, 0.1) == 3          # not a multiple: rounds up
    assert md.cycles(0.0, 0.1) == 0


def test_standby_leaves_exactly_at_separation_delay():
    lg = _logic()
    modes = _run(lg, 150)
    k = modes.index(md.ACQUISITION)
    assert k == 100                            # cycle 100 is t = 10.0 s
    assert set(modes[:100]) == {md.STANDBY}


def test_acquisition_to_nominal_after_persistence_and_convergence():
    lg = _logic(md.ACQUISITION)
    assert _run(lg, 50) == [md.ACQUISITION] * 50               # rates high
    modes = _run(lg, 3001, rates_low=True, filter_converged=True)
    assert modes[:3000] == [md.ACQUISITION] * 3000             # 299.9 s: not yet
    assert modes[3000] == md.NOMINAL                           # 300.0 s after the rates dropped


def test_acquisition_waits_for_filter_convergence():
    lg = _logic(md.ACQUISITION)
    assert set(_run(lg, 5000, rates_low=True)) == {md.ACQUISITION}
    assert _run(lg, 1, rates_low=True, filter_converged=True) == [md.NOMINAL]


def test_acquisition_waits_for_the_eclipse_without_restarting_the_persistence():
    """An eclipse under way or predicted within acq_eclipse_margin (fsw.c) holds the entry back
    like the filter does; the rate persistence keeps counting, so the entry comes on the first
    cycle the eclipse no longer stands in the way."""
    lg = _logic(md.ACQUISITION)
    ready = dict(rates_low=True, filter_converged=True)
    assert set(_run(lg, 5000, eclipse_near=True, **ready)) == {md.ACQUISITION}
    assert _run(lg, 1, **ready) == [md.NOMINAL]
    lg = _logic(md.ACQUISITION, acq=0.0)
    assert _run(lg, 2, eclipse_near=True, wheels=md.WHEELS_XY, **ready) == [md.ACQUISITION] * 2
    assert _run(lg, 1, wheels=md.WHEELS_XY, **ready) == [md.TWO_AXIS]


def test_acquisition_with_z_wheel_failed_goes_two_axis_and_none_stays():
    lg = _logic(md.ACQUISITION, acq=0.0)
    assert _run(lg, 3, rates_low=True, filter_converged=True, wheels=md.WHEELS_NONE) == [md.ACQUISITION] * 3
    assert _run(lg, 1, rates_low=True, filter_converged=True, wheels=md.WHEELS_XY) == [md.TWO_AXIS]


@pytest.mark.parametrize("fault", ["pointing_fault", "wheel_saturation", "filter_fault", "sensor_fault"])
def test_nominal_fault_to_safe_exact_persistence(fault):
    lg = _logic(md.NOMINAL)
    assert set(_run(lg, 10)) == {md.NOMINAL}
    modes = _run(lg, 1201, **{fault: True})
    assert modes[:1200] == [md.NOMINAL] * 1200
    assert modes[1200] == md.ACQUISITION
    names = {"pointing_fault": "pointing", "wheel_saturation": "wheel_saturation",
             "filter_fault": "filter", "sensor_fault": "sensors"}
    assert lg.last_faults == (names[fault],)
    assert lg.last_reason == "persistent fault: " + names[fault]


def test_no_chattering_with_oscillating_inputs():
    # rate flag toggling every 100 s with a 300 s persistence: never NOMINAL
    lg = _logic(md.ACQUISITION)
    for _ in range(20):
        assert set(_run(lg, 1000, rates_low=True, filter_converged=True)) == {md.ACQUISITION}
        _run(lg, 1, filter_converged=True)
    # pointing error oscillating around the threshold every cycle: no transition at all
    lg = _logic(md.NOMINAL)
    seen = [lg.update(-1, True, True, md.WHEELS_3AXIS, k % 2 == 0, False, False, False) for k in range(20000)]
    assert set(seen) == {md.NOMINAL}
    # a persistent fault oscillating slowly: exactly one transition (NOMINAL -> SAFE), then
    # SAFE must see the full acquisition persistence before NOMINAL again
    lg = _logic(md.NOMINAL)
    seq = []
    for k in range(6000):
        fault = (k // 1500) % 2 == 0           # fault for 150 s, clear for 150 s
        seq.append(lg.update(-1, True, True, md.WHEELS_3AXIS, fault, False, False, False))
    changes = [k for k in range(1, len(seq)) if seq[k] != seq[k - 1]]
    assert changes == [1200, 1200 + 1 + 3000]   # SAFE at 120 s; NOMINAL after 300 s more


def test_returned_to_safe_waits_full_persistence_again():
    lg = _logic(md.NOMINAL)
    _run(lg, 1201, pointing_fault=True, rates_low=True, filter_converged=True)
    assert lg.mode == md.ACQUISITION
    # conditions for NOMINAL hold all the time: transition after exactly 1 + 3000 cycles
    modes = _run(lg, 3002, rates_low=True, filter_converged=True)
    assert modes.index(md.NOMINAL) == 3000


def test_mode_request_overrides_and_release():
    lg = _logic(md.STANDBY)
    assert _run(lg, 5, request=md.NOMINAL) == [md.NOMINAL] * 5
    assert lg.last_reason == "telecommand"
    # a forced mode is held even with faults present
    assert set(_run(lg, 2000, request=md.NOMINAL, pointing_fault=True)) == {md.NOMINAL}
    # released: the automatic logic continues from NOMINAL with fresh counters
    modes = _run(lg, 1202, pointing_fault=True)
    assert modes.index(md.ACQUISITION) == 1200
    assert _run(lg, 1, request=md.STANDBY) == [md.STANDBY]


def test_wheel_configuration_changes():
    lg = _logic(md.NOMINAL)
    assert _run(lg, 1, wheels=md.WHEELS_XY) == [md.TWO_AXIS]
    assert _run(lg, 1, wheels=md.WHEELS_XY) == [md.TWO_AXIS]
    assert _run(lg, 1, wheels=md.WHEELS_3AXIS) == [md.NOMINAL]
    assert _run(lg, 1, wheels=md.WHEELS_NONE) == [md.ACQUISITION]


def test_two_axis_pointing_fault_has_its_own_persistence():
    """TWO_AXIS: the pointing fault fires after two_axis_persistence (here 600 s), the other
    faults after safe_persistence (120 s); NOMINAL keeps safe_persistence for pointing."""
    lg = md.ModeLogic(P, md.TWO_AXIS, 10.0, 300.0, 120.0, 600.0)
    modes = _run(lg, 6001, wheels=md.WHEELS_XY, pointing_fault=True)
    assert modes[:6000] == [md.TWO_AXIS] * 6000 and modes[6000] == md.ACQUISITION
    assert lg.last_faults == ("pointing",)
    lg = md.ModeLogic(P, md.TWO_AXIS, 10.0, 300.0, 120.0, 600.0)
    modes = _run(lg, 1201, wheels=md.WHEELS_XY, wheel_saturation=True)
    assert modes.index(md.ACQUISITION) == 1200
    lg = md.ModeLogic(P, md.NOMINAL, 10.0, 300.0, 120.0, 600.0)
    assert _run(lg, 1201, pointing_fault=True).index(md.ACQUISITION) == 1200
    # default: the same persistence as NOMINAL
    lg = md.ModeLogic(P, md.TWO_AXIS, 10.0, 300.0, 120.0)
    assert _run(lg, 1201, wheels=md.WHEELS_XY, pointing_fault=True).index(md.ACQUISITION) == 1200


def test_simultaneous_faults_are_all_named():
    lg = _logic(md.NOMINAL)
    _run(lg, 1201, pointing_fault=True, sensor_fault=True)
    assert lg.mode == md.ACQUISITION
    assert lg.last_faults == ("pointing", "sensors")
    assert lg.last_reason == "persistent fault: pointing, sensors"
    _run(lg, 1, request=md.STANDBY)
    assert lg.last_reason == "telecommand" and lg.last_faults == ()
