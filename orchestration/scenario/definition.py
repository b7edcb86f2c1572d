"""Scenario files (scenarios/*.toml, read with tomllib).

    name = "conasat-nominal"
    description = "..."
    parameter_set = "CONASAT"          # a set bound in the SSP
    stop_time = 18000.0                # s
    start_time = 0.0                   # s, optional

    [master]                           # optional
    step = 0.1                         # communication step h, s
    multiples = { sensors = 1, adcs_fsw = 1, plant = 1 }   # each component steps every m-th step, by m h
    algorithm = "gauss-seidel"         # or "jacobi", libcosim's scheme (orchestration.engine.master)

    [replace]                          # optional: another FMU in a component's socket
    sensors = "vendor/IdealSensors.fmu"  # relative to this file; contract-checked before the run

    [parameters]                       # overrides of the parameter set, applied at initialisation
    "adcs_fsw.mode_initial" = 2
    "plant.att0_euler_deg" = [60.0, 30.0, 40.0]       # a whole vector (a matrix: list of rows)

    [inputs]                           # initial values of scenario-driven (unconnected) inputs
    "sensors.gnss_outage" = false

    [[events]]                         # applied at the first communication point >= time
    time = 6000.0
    label = "wheel 3 fails"
    set = { "plant.wheel_failed[3]" = true, "adcs_fsw.wheel_failed_tc[3]" = true }
    duration = 600.0                   # optional: the inputs return to their earlier values

    [record]
    interval = 1.0                     # s, a multiple of the step
    signals = ["plant.q_BO", "adcs_fsw.mode"]

    [kpis.pointing]                    # the KPIs to evaluate, each with its options (kpi.py)
    after = 1000.0

    [[requirements]]                   # judged on the KPIs (requirements.py)
    id = "pointing"
    text = "Pointing error after the slew"
    kpi = "pointing.max_deg"
    max = 5.0
    paper = "5 deg from nadir (Carrara et al., CONASAT)"

Components are named plant, sensors and adcs_fsw; a file that still says `fsw` is read with a
warning (orchestration.names).
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from orchestration.errors import ScenarioError
from orchestration.names import Spelling
from orchestration.paths import ROOT
from orchestration.scenario import requirements as req

SCENARIO_DIR = ROOT / "scenarios"
DEFAULT_STEP = 0.1
SWEEP_ORDER = ("sensors", "adcs_fsw", "plant")
# beyond 2^53 steps t0 + n h no longer gives distinct doubles: consecutive communication
# times would coincide
MAX_STEPS = 2**53

_TOP_KEYS = {"name", "description", "parameter_set", "stop_time", "start_time", "master",
             "parameters", "inputs", "events", "record", "kpis", "requirements", "replace",
             "montecarlo"}  # read by orchestration.campaign.montecarlo


@dataclass
class Event:
    time: float
    values: dict[str, object]
    duration: float | None = None
    label: str = ""


@dataclass
class Scenario:
    name: str
    description: str
    parameter_set: str
    stop_time: float
    start_time: float = 0.0
    step: float = DEFAULT_STEP
    multiples: dict[str, int] = field(default_factory=lambda: {c: 1 for c in SWEEP_ORDER})
    algorithm: str = "gauss-seidel"
    replace: dict[str, Path] = field(default_factory=dict)  # component -> FMU file
    parameters: dict[str, object] = field(default_factory=dict)
    inputs: dict[str, object] = field(default_factory=dict)
    events: list[Event] = field(default_factory=list)
    record_interval: float = 1.0
    record_signals: list[str] = field(default_factory=list)
    kpis: dict[str, dict] = field(default_factory=dict)
    requirements: list[req.Requirement] = field(default_factory=list)
    path: Path | None = None


def scenario_paths() -> dict[str, Path]:
    return {p.stem: p for p in sorted(SCENARIO_DIR.glob("*.toml"))}


def list_scenarios() -> list[Scenario]:
    return [load_scenario(p) for p in scenario_paths().values()]


def load_scenario(name_or_path) -> Scenario:
    path = Path(name_or_path)
    if path.suffix != ".toml":
        paths = scenario_paths()
        if str(name_or_path) not in paths:
            raise ScenarioError(f"unknown scenario {name_or_path!r} (known: {', '.join(paths)})")
        path = paths[str(name_or_path)]
    if not path.exists():
        raise ScenarioError(f"scenario file {path} does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"{path}: {err}") from None
    try:
        return _parse(data, path)
    except (TypeError, ValueError, AttributeError) as err:  # a value of the wrong kind, e.g. step = "fast"
        raise ScenarioError(f"{path}: {err}") from None


def _need(data, key, types, where):
    if key not in data:
        raise ScenarioError(f"{where}: missing {key!r}")
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, types):
        raise ScenarioError(f"{where}: {key} = {value!r} has the wrong type")
    return value


def _parse(data: dict, path: Path) -> Scenario:
    where = str(path)
    names = Spelling(where)   # a user's file may still say `fsw` (orchestration.names)
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise ScenarioError(f"{where}: unknown keys {sorted(unknown)}")
    sc = Scenario(
        name=_need(data, "name", str, where),
        description=data.get("description", ""),
        parameter_set=_need(data, "parameter_set", str, where),
        stop_time=float(_need(data, "stop_time", (int, float), where)),
        start_time=float(data.get("start_time", 0.0)),
        path=path,
    )
    master = data.get("master", {})
    sc.step = float(master.get("step", DEFAULT_STEP))
    sc.multiples.update(names.keys(master.get("multiples", {}), qualified=False))
    sc.algorithm = master.get("algorithm", sc.algorithm)
    if not isinstance(sc.algorithm, str):
        raise ScenarioError(f"{where}: master.algorithm = {sc.algorithm!r} is not a name")
    for comp, fmu in data.get("replace", {}).items():
        if not isinstance(fmu, str):
            raise ScenarioError(f"{where}: replace.{comp} = {fmu!r} is not a path to an FMU")
        sc.replace[names.component(comp)] = path.parent / Path(fmu).expanduser()
    for comp, m in sc.multiples.items():
        if isinstance(m, bool) or not isinstance(m, int) or m < 1:
            raise ScenarioError(f"{where}: multiple of {comp} must be a positive integer, got {m!r}")
    sc.parameters = names.keys(data.get("parameters", {}))
    sc.inputs = names.keys(data.get("inputs", {}))
    for i, ev in enumerate(data.get("events", [])):
        w = f"{where}: events[{i}]"
        values = _need(ev, "set", dict, w)
        duration = ev.get("duration")
        sc.events.append(Event(float(_need(ev, "time", (int, float), w)), names.keys(values),
                               float(duration) if duration is not None else None, ev.get("label", "")))
    record = data.get("record", {})
    sc.record_interval = float(record.get("interval", 1.0))
    sc.record_signals = [names.qualified(s) for s in record.get("signals", [])]
    sc.kpis = {k: dict(v) for k, v in data.get("kpis", {}).items()}
    sc.requirements = req.parse(data.get("requirements", []), where, sc.kpis)
    if not (math.isfinite(sc.step) and sc.step > 0.0):
        raise ScenarioError(f"{where}: master.step = {sc.step!r} s: the step must be positive and finite")
    if not (math.isfinite(sc.record_interval) and sc.record_interval > 0.0):
        raise ScenarioError(f"{where}: record.interval = {sc.record_interval!r} s: the interval must be "
                            "positive and finite")
    check_times(sc.start_time, sc.stop_time, sc.step, f"{where}: stop_time = {sc.stop_time!r}")
    return sc


def check_times(start: float, stop: float, step: float, label: str) -> None:
    """A run from `start` to `stop` by `step` (s) that the master can make; `label` says where
    the stop time was written (the file, --stop)."""
    if not math.isfinite(start):
        raise ScenarioError(f"{label}: the start time {start!r} s is not a finite number")
    if not math.isfinite(stop):
        raise ScenarioError(f"{label}: the stop time must be a finite number of seconds")
    if not stop > start:
        raise ScenarioError(f"{label}: the stop time is not after the start time {start:g} s")
    steps = (stop - start) / step
    if steps >= MAX_STEPS:
        raise ScenarioError(f"{label}: {steps:.3g} steps of {step:g} s, more than 2^53: the "
                            "communication times would no longer be distinct numbers")
