"""Socket traces (issue 19, item 1): `adcs-cosim run --record-socket COMPONENT` writes every
communication step's inputs and outputs of the component, with time, units and parameters,
to one Parquet file; replayed alone, our FMUs give their own traces back."""
import math

import numpy as np
import pytest

from orchestration.api import run_scenario
from orchestration.cli import main
from orchestration.errors import ScenarioError
from orchestration.testbench.open_loop import replay
from orchestration.testbench import reference_traces
from orchestration.testbench.reference_traces import reference_trace, trace_path
from orchestration.engine.socket_trace import Trace, read_meta
from fmus.sensors.interface import SENSORS
from support.fmu_harness import fmu_path

OURS = {"plant": "Plant", "sensors": "Sensors", "adcs_fsw": "AdcsFsw"}


def test_a_trace_holds_every_step_with_units_and_parameters(nominal_traces):
    tr = Trace.read(nominal_traces["sensors"])
    assert (tr.component, tr.scenario, tr.meta["step"], tr.meta["stop_time"]) == ("sensors", "conasat-nominal", 0.1, 100.0)
    assert len(tr.time) == 1001 and tr.step_size[0] == 0.0 and np.all(tr.step_size[1:] == 0.1)
    assert np.allclose(tr.time[1:], np.arange(1000) * 0.1, rtol=0, atol=1e-12)   # t of each fmi2DoStep
    ours = {n: v for n, v, _ in SENSORS.scalars}
    assert [n for n in tr.inputs] == [n for n, v, _ in SENSORS.scalars if v.causality == "input"]
    assert [n for n in tr.outputs] == [n for n, v, _ in SENSORS.scalars if v.causality == "output"]
    assert all(tr.units[n] == ours[n].unit for n in [*tr.inputs, *tr.outputs])
    assert tr.types["gnss_valid"] == "Boolean" and tr.outputs["gnss_valid"].dtype == bool
    assert tr.parameters["gyro_bias_deg_h[2]"] == 50.0 and tr.parameters["seed"] == 1
    assert {p["name"]: p["unit"] for p in tr.meta["parameters"]}["gyro_noise_deg_h"] == "deg/h"


def test_the_traces_agree_with_the_recorded_signals(nominal_traces, tmp_path):
    """The sensors saw the plant's outputs of the step before (Gauss-Seidel sweep), the plant
    the flight software's commands of the same step."""
    plant, sensors, fsw = (Trace.read(nominal_traces[c]) for c in ("plant", "sensors", "adcs_fsw"))
    for name in ("w_BI_B[2]", "q_BI[4]", "B_B[1]", "illumination"):
        assert np.array_equal(sensors.inputs[name][2:], plant.outputs[name][1:-1])
    assert np.array_equal(plant.inputs["tau_w_cmd[1]"][1:], fsw.outputs["tau_w_cmd[1]"][1:])
    assert np.array_equal(fsw.inputs["gyro_w_B[3]"][1:], sensors.outputs["gyro_w_B[3]"][1:])


@pytest.mark.parametrize("component", list(OURS))
def test_our_fmus_replay_their_own_traces_bit_for_bit(nominal_traces, component):
    tr = Trace.read(nominal_traces[component])
    rep = replay(fmu_path(OURS[component]), tr)
    assert rep.error is None and rep.rows_done == len(tr.time) and rep.skipped_parameters == []
    assert all(np.array_equal(rep.outputs[n], tr.outputs[n].astype(float)) for n in tr.outputs)


def test_recording_is_refused_before_any_output(tmp_path):
    with pytest.raises(ScenarioError, match="--engine fmi"):
        run_scenario("goliat-case1", stop_time=1.0, out_dir=tmp_path / "a", engine="inprocess",
                     record_sockets=["sensors"])
    with pytest.raises(ScenarioError, match="no such component"):
        run_scenario("goliat-case1", stop_time=1.0, out_dir=tmp_path / "b", record_sockets=["gyro"])
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_command_line_records_the_socket_with_the_values_set(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "conasat-wheel-failure", "--stop", "3", "--no-plots", "--quiet", "--out", str(out),
                 "--record-socket", "plant", "--set", "plant.wheel_failed[2]=true"]) == 0
    tr = Trace.read(out / "trace_plant.parquet")
    assert tr.inputs["wheel_failed[2]"].all() and not tr.inputs["wheel_failed[1]"].any()
    assert tr.meta["overrides"]["plant.wheel_failed[2]"] is True          # --set
    assert tr.meta["overrides"]["plant.att0_euler_deg[2]"] == 30.0         # the scenario's [parameters]
    assert "trace_plant.parquet" in (out / "summary.json").read_text()


def test_reference_traces_are_made_when_missing_or_made_from_another_ssp(tmp_path, monkeypatch):
    path = reference_trace("goliat-case2", "adcs_fsw", root=tmp_path)
    assert path == trace_path("goliat-case2", "adcs_fsw", tmp_path) and path.exists()
    assert read_meta(path)["stop_time"] == 100.0           # the whole scenario: shorter than 300 s
    calls = []
    monkeypatch.setattr(reference_traces, "make_traces", lambda *args, **kwargs: calls.append(args[0]))
    reference_trace("goliat-case2", "adcs_fsw", root=tmp_path)
    assert calls == []
    monkeypatch.setattr(reference_traces, "sha256", lambda ssp: "another SSP")
    reference_trace("goliat-case2", "adcs_fsw", root=tmp_path)
    assert calls == [["goliat-case2"]]


def test_a_replay_the_fmu_stops_says_where_and_why(nominal_traces):
    tr = Trace.read(nominal_traces["sensors"])
    tr.inputs["illumination"] = tr.inputs["illumination"].copy()
    tr.inputs["illumination"][500] = np.nan
    rep = replay(fmu_path("Sensors"), tr)
    assert rep.rows_done == 500 and np.isnan(rep.outputs["gyro_w_B[1]"][500:]).all()
    assert "row 500, t = 49.9 s" in rep.error and "input illumination = nan is invalid" in rep.error


def test_a_convertible_unit_is_converted(tmp_path):
    """The replay converts a unit the contract calls convertible (IdealSensorsMismatched
    declares gyro_w_B in deg/s): ours = factor * theirs + offset."""
    from fmpy import read_model_description
    from orchestration.ssp.contract import unit_conversions
    from support.vendor_fmu import load_vendor_tool
    md = read_model_description(str(load_vendor_tool().build_vendor_fmu(tmp_path, "mismatched")))
    ours = {n: v.unit for n, v, _ in SENSORS.scalars if v.causality != "parameter"}
    assert unit_conversions(md, ours) == {f"gyro_w_B[{k}]": (pytest.approx(math.pi / 180, rel=1e-15), 0.0)
                                          for k in (1, 2, 3)}


def test_a_new_run_leaves_no_trace_of_an_earlier_one(tmp_path):
    run_scenario("goliat-case1", stop_time=0.5, out_dir=tmp_path, plots=False, record_sockets=["plant"])
    assert (tmp_path / "trace_plant.parquet").exists()
    run_scenario("goliat-case1", stop_time=0.5, out_dir=tmp_path, plots=False, record_sockets=["adcs_fsw"])
    assert sorted(p.name for p in tmp_path.glob("trace_*")) == ["trace_adcs_fsw.parquet"]
