"""Python API: run a scenario end to end.

    from orchestration.api import run_scenario
    result = run_scenario("conasat-nominal", stop_time=1800.0, overrides={"fsw.pid_kp": 0.008})
    result.signals["plant.w_BI_B[1]"], result.kpis["pointing"], result.out_dir / "report.html"

Every run writes to its output folder: signals.csv (streamed while running), summary.json
(scenario, parameter set, overrides, KPIs, timing, complete or not), PNG plots and
report.html. Each file is written under a temporary name and renamed when complete. An FMU
failure mid-run keeps what was recorded, marks summary.json incomplete and raises
FmuCallError (after the files are written) unless `raise_on_error=False`.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import kpi as kpis_mod
from .errors import CosimError, FmuCallError, ScenarioError
from .events import schedule
from .master import Master
from .recorder import CsvRecorder, read_signals
from .scenario import SWEEP_ORDER, Scenario, load_scenario
from .ssp_package import SSP_FILE
from .system import load_system
from .values import parse_text, resolve, signal_names

ROOT = Path(__file__).resolve().parent.parent
OUT_DIR = ROOT / "out"


@dataclass
class RunResult:
    scenario: Scenario
    out_dir: Path
    complete: bool
    kpis: dict
    summary: dict
    error: str | None = None
    _signals: np.ndarray | None = field(default=None, repr=False)

    @property
    def signals(self) -> np.ndarray:
        """The recorded signals as a structured array (fields `time`, `plant.q_BI[1]`, ...)."""
        if self._signals is None:
            types = {c["name"]: c["type"] for c in self.summary["columns"]}
            self._signals = read_signals(self.out_dir / "signals.csv", types)
        return self._signals


def _ssv_value(sv, text):
    return parse_text(sv.name, sv, text) if sv.type != "String" else text


def start_values(system, scenario: Scenario, overrides: dict):
    """(start values, set by name): the parameter set, then the scenario's parameters and
    initial inputs, then the overrides (later wins); each a [(component, scalar, value)]."""
    if scenario.parameter_set not in system.parameter_sets:
        raise ScenarioError(f"unknown parameter set {scenario.parameter_set!r} (the SSP binds "
                            f"{', '.join(system.parameter_sets)})")
    values: dict[tuple[str, str], object] = {}
    for comp, rows in system.parameter_sets[scenario.parameter_set].items():
        variables = system.components[comp].variables
        for name, _type, text in rows:
            if name in variables:  # a shared set: each component takes the names it declares
                values[(comp, name)] = _ssv_value(variables[name], text)
    connected = system.connected_inputs()
    named = {}
    for table, causalities in ((scenario.parameters, ("parameter",)), (scenario.inputs, ("input",)),
                               (overrides, ("parameter", "input"))):
        for qualified, value in table.items():
            for comp, name, v in resolve(system, qualified, value, causalities):
                if (comp, name) in connected:
                    raise ScenarioError(f"{comp}.{name} is fed by a connection: it cannot be set")
                values[(comp, name)] = named[(comp, name)] = v
    return [(c, n, v) for (c, n), v in values.items()], [(c, n, v) for (c, n), v in named.items()]


def _record_list(system, scenario: Scenario) -> list[tuple[str, str]]:
    wanted = list(scenario.record_signals)
    for name in scenario.kpis:
        if name not in kpis_mod.KPIS:
            raise ScenarioError(f"unknown KPI {name!r} (known: {', '.join(kpis_mod.KPIS)})")
        wanted += kpis_mod.KPIS[name].signals
    from .plots import PLOT_SIGNALS
    available = [s for s in PLOT_SIGNALS if _exists(system, s)]
    seen, out = set(), []
    for s in wanted + available:
        for key in signal_names(system, s):
            if key not in seen:
                seen.add(key)
                out.append(key)
    return out


def _exists(system, qualified):
    try:
        signal_names(system, qualified)
        return True
    except CosimError:
        return False


def _write_json(path: Path, data):
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=_json_default) + "\n")
    tmp.replace(path)


def _json_default(x):
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating,)):
        return float(x)
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(type(x))


def _finite(obj):
    """JSON has no NaN/inf: write them as null."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def run_scenario(scenario, *, stop_time: float | None = None, overrides: dict | None = None,
                 out_dir=None, parameter_set: str | None = None, ssp: Path = SSP_FILE,
                 progress: bool = False, plots: bool = True, raise_on_error: bool = True) -> RunResult:
    sc = dataclasses.replace(scenario) if isinstance(scenario, Scenario) else load_scenario(scenario)
    if stop_time is not None:
        sc.stop_time = float(stop_time)
    if parameter_set is not None:
        sc.parameter_set = parameter_set
    overrides = dict(overrides or {})
    out = Path(out_dir) if out_dir is not None else OUT_DIR / sc.name
    out.mkdir(parents=True, exist_ok=True)
    with load_system(ssp) as system:
        values, named = start_values(system, sc, overrides)
        record = _record_list(system, sc)
        every = sc.record_interval / sc.step
        if abs(every - round(every)) > 1e-9 or round(every) < 1:
            raise ScenarioError(f"record interval {sc.record_interval:g} s is not a multiple of "
                                f"the step {sc.step:g} s")
        initial = {(c, n): v for c, n, v in values}
        for comp, info in system.components.items():
            for name, sv in info.variables.items():
                if sv.causality == "input" and (comp, name) not in initial and sv.start is not None:
                    initial[(comp, name)] = _ssv_value(sv, sv.start)
        actions = schedule(sc.events, system, sc.start_time, sc.step, initial)
        master = Master(system, step=sc.step, start_time=sc.start_time, stop_time=sc.stop_time,
                        multiples=sc.multiples, order=SWEEP_ORDER, start_values=values,
                        actions=actions, record=record, record_every=int(round(every)))
        recorder = master.recorder = CsvRecorder(out / "signals.csv", [f"{c}.{n}" for c, n in record])
        error = interrupted = None
        context = {}
        bar = ProgressBar(sc) if progress else None
        try:
            master.initialize()
            context = {k: master.value(*k.split(".", 1)) for k in _context_names(system)}
            master.run(progress=bar)
        except FmuCallError as err:
            error = err
        except KeyboardInterrupt as err:  # keep and report what was done, then stop
            interrupted = err
        finally:
            recorder.close()
            if bar is not None:
                bar.close()
            master.close()
        columns_meta = [{"name": f"{c}.{n}", "type": system.components[c].variables[n].type,
                         "unit": getattr(system.components[c].variables[n], "unit", None) or ""}
                        for c, n in record]
    complete = error is None and interrupted is None
    message = str(error) if error else (f"interrupted at t = {master.time:g} s" if interrupted else None)
    summary = {
        "scenario": sc.name, "description": sc.description, "parameter_set": sc.parameter_set,
        "complete": complete, "error": message,
        "error_log": error.messages if error else [],
        "start_time": sc.start_time, "stop_time": sc.stop_time, "reached_time": master.time,
        "step": sc.step, "multiples": sc.multiples, "record_interval": sc.record_interval,
        "overrides": {f"{c}.{n}": v for c, n, v in named},
        "events": [{"time": t_req, "applied_at": t_app, "label": label}
                   for t_req, t_app, label in master.applied],
        "timing": master.timing(), "columns": [{"name": "time", "type": "Real", "unit": "s"}, *columns_meta],
        "kpis": {},
    }
    result = RunResult(sc, out, complete, {}, summary, message)
    signals = result.signals
    context["t_end"] = master.time
    context["pointing_threshold_deg"] = float(sc.kpis.get("pointing", {}).get("threshold_deg", 5.0))
    if len(signals):
        result.kpis = _finite(kpis_mod.evaluate(signals, sc.kpis, context))
        summary["kpis"] = result.kpis
    summary["files"] = ["signals.csv", "summary.json"]
    pngs = []
    if plots:
        from .plots import make_plots
        from .report import write_report
        pngs = make_plots(signals, out, context) if len(signals) > 1 else []
        summary["files"] += [p.name for p in pngs] + ["report.html"]
    _write_json(out / "summary.json", _finite(summary))
    if plots:
        write_report(out, summary, pngs)
    if interrupted is not None:
        raise interrupted
    if error is not None and raise_on_error:
        raise error
    return result


def _context_names(system) -> list[str]:
    """Parameters the KPIs and plots read (e.g. the true gyro bias), those the system has."""
    names = set(kpis_mod.CONTEXT)
    return sorted(n for n in names if _param_exists(system, n))


def _param_exists(system, qualified):
    comp, _, name = qualified.partition(".")
    return comp in system.components and name in system.components[comp].variables


class ProgressBar:
    """tqdm bar over simulated time, with the real-time factor as postfix."""

    def __init__(self, sc: Scenario):
        from tqdm import tqdm
        self.t0 = self.t = sc.start_time
        self.bar = tqdm(total=sc.stop_time - sc.start_time, unit="s", desc=sc.name,
                        dynamic_ncols=True, bar_format="{desc}: {percentage:3.0f}%|{bar}| "
                        "{n:.0f}/{total:.0f} s simulated [{elapsed}<{remaining}{postfix}]")

    def __call__(self, t: float):
        self.bar.update(t - self.t)
        self.t = t
        wall = self.bar.format_dict["elapsed"]
        if wall > 0:
            self.bar.set_postfix_str(f"{(t - self.t0) / wall:.0f}x real time", refresh=False)

    def close(self):
        self.bar.close()
