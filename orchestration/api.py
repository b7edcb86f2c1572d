"""Python API: run a scenario end to end.

    from orchestration.api import run_scenario
    result = run_scenario("conasat-nominal", stop_time=1800.0, overrides={"adcs_fsw.pid_kp": 0.008})
    result.signals["plant.w_BI_B[1]"], result.kpis["pointing"], result.out_dir / "report.html"

Every run writes to its output folder: signals.csv (streamed while running), summary.json
(scenario, parameter set, overrides, KPIs, the requirement table, timing, complete or not),
PNG plots and report.html (orchestration/analysis/report.py). Each file is written under a temporary name and renamed when complete. An FMU
failure mid-run keeps what was recorded, marks summary.json incomplete and raises
FmuCallError (after the files are written) unless `raise_on_error=False`.
"""
from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import signal
import threading
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from orchestration.analysis import kpi as kpis_mod
from orchestration.engine import socket_trace
from orchestration.engine.events import schedule
from orchestration.engine.master import Master
from orchestration.engine.recorder import CsvRecorder, estimate_bytes, read_signals
from orchestration.engine.values import parse_text, resolve, signal_names
from orchestration.errors import CosimError, FmuCallError, ScenarioError
from orchestration.names import Spelling
from orchestration.names import component as canonical
from orchestration.paths import ROOT
from orchestration.scenario import requirements as reqs
from orchestration.scenario.definition import (
    SWEEP_ORDER,
    Scenario,
    check_times,
    load_scenario,
)
from orchestration.ssp import preflight, swap
from orchestration.ssp.package import SSP_FILE
from orchestration.ssp.system import load_system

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
    def requirements(self) -> list[dict]:
        """The requirement table (orchestration/scenario/requirements.py): one row per requirement."""
        return self.summary["requirements"]

    @property
    def signals(self) -> np.ndarray:
        """The recorded signals as a structured array (fields `time`, `plant.q_BI[1]`, ...)."""
        if self._signals is None:
            types = {c["name"]: c["type"] for c in self.summary["columns"]}
            self._signals = read_signals(self.out_dir / "signals.csv", types)
        return self._signals


def _ssv_value(sv, text):
    return parse_text(sv.name, sv, text) if sv.type != "String" else text


def start_values(system, scenario: Scenario, overrides: dict, warnings: list | None = None):
    """(start values, set by name): the parameter set, then the scenario's parameters and
    initial inputs, then the overrides (later wins); each a [(component, scalar, value)].
    Values for variables a component's FMU lacks (a replaced one, orchestration.ssp.swap) are
    skipped, one line each appended to `warnings`."""
    warnings = [] if warnings is None else warnings
    where = _where(scenario)
    if scenario.parameter_set not in system.parameter_sets:
        raise ScenarioError(f"{where}: unknown parameter set {scenario.parameter_set!r} "
                            f"({system.ssp_path} binds {', '.join(system.parameter_sets)})")
    values: dict[tuple[str, str], object] = {}
    for comp, rows in system.parameter_sets[scenario.parameter_set].items():
        variables = system.components[comp].variables
        for name, _type, text in rows:
            if name in variables:  # a shared set: each component takes the names it declares
                with _located(f"{system.ssp_path}: parameter set {scenario.parameter_set}"):
                    values[(comp, name)] = _ssv_value(variables[name], text)
        lacking = [name for name, _type, _text in rows if name not in variables]
        if lacking:
            warnings.append(swap.skipped_set_values(system, scenario.parameter_set, comp, lacking))
    connected = system.connected_inputs()
    named = {}
    for table, causalities, label in (
            (scenario.parameters, ("parameter",), lambda q, v: f"{where}: [parameters] {q}"),
            (scenario.inputs, ("input",), lambda q, v: f"{where}: [inputs] {q}"),
            (overrides, ("parameter", "input"), lambda q, v: f"--set {q}={v}")):
        for qualified, value in table.items():
            if swap.lacks(system, qualified):
                warnings.append(swap.skipped_value(system, qualified, label(qualified, value)))
                continue
            with _located(label(qualified, value)):
                for comp, name, v in resolve(system, qualified, value, causalities):
                    if (comp, name) in connected:
                        raise ScenarioError(f"{comp}.{name} is fed by a connection: it cannot be set")
                    values[(comp, name)] = named[(comp, name)] = v
    return [(c, n, v) for (c, n), v in values.items()], [(c, n, v) for (c, n), v in named.items()]


def _plan(system, sc: Scenario, values, named):
    """(recorded signals, record every n steps, event actions), after checking the clocks."""
    pset = {(c, r[0]) for c, rows in system.parameter_sets[sc.parameter_set].items() for r in rows}
    named_keys = {(c, n) for c, n, _ in named}
    preflight.check_clocks(system, values, sc.step, sc.multiples, lambda c, n: (
        "set by the scenario or --set" if (c, n) in named_keys else
        f"parameter set {sc.parameter_set}" if (c, n) in pset else "the FMU's default"))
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
    with _located("[[events]]"):
        actions = schedule(sc.events, system, sc.start_time, sc.step, initial)
    return record, int(round(every)), actions


def _where(scenario: Scenario) -> str:
    return str(scenario.path) if scenario.path is not None else f"scenario {scenario.name}"


@contextlib.contextmanager
def _located(prefix: str):
    """Prefix a ScenarioError with where the bad value was written (file, table, --set)."""
    try:
        yield
    except ScenarioError as err:
        raise ScenarioError(f"{prefix}: {err}") from None


def _record_list(system, scenario: Scenario) -> list[tuple[str, str]]:
    wanted = list(scenario.record_signals)
    for name in scenario.kpis:
        if name not in kpis_mod.KPIS:
            raise ScenarioError(f"unknown KPI {name!r} (known: {', '.join(kpis_mod.KPIS)})")
        wanted += kpis_mod.KPIS[name].signals
    from orchestration.analysis.report import REPORT_SIGNALS
    available = [s for s in REPORT_SIGNALS if _exists(system, s)]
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
                 progress: bool = False, plots: bool = True, raise_on_error: bool = True,
                 stop_when=None, engine: str = "fmi", replace: dict | None = None,
                 record_sockets=(), disk_check: bool = True, allow_outside_sources: bool = False) -> RunResult:
    """Run one scenario (see the module docstring). `stop_when(master) -> bool`, checked every
    STOP_WHEN_EVERY (100) steps, ends the run early as a complete run (summary `stopped_early_at`), e.g. once a
    campaign's success condition holds. `engine`: "fmi" (the FMUs through fmpy) or
    "inprocess" (the model cores in the FMUs' binaries called directly: bit-identical, no FMI layer).
    `replace`: component -> FMU file swapped in for ours after a contract check
    (orchestration.ssp.swap), over the scenario's [replace] table; skipped values are listed in
    summary["warnings"]. `record_sockets`: components whose every step is written to
    trace_<component>.parquet (orchestration.engine.socket_trace; engine "fmi" only).
    `disk_check`: refuse a run whose signals.csv would not fit in the
    output folder's free space (estimated from the recorded columns and the record interval).
    `allow_outside_sources`: load files the SSD refers to outside the SSP archive (refused
    otherwise); summary["outside_sources"] lists them."""
    sc = dataclasses.replace(scenario) if isinstance(scenario, Scenario) else load_scenario(scenario)
    where = _where(sc)
    stop_label = f"{where}: stop_time = {sc.stop_time!r}"
    if stop_time is not None:
        sc.stop_time = float(stop_time)
        stop_label = f"{where}: --stop {sc.stop_time:g}"
    check_times(sc.start_time, sc.stop_time, sc.step, stop_label)
    if parameter_set is not None:
        sc.parameter_set = parameter_set
    overrides = Spelling("run_scenario(overrides=...)").keys(overrides or {})
    replace = Spelling("run_scenario(replace=...)").keys(replace or {}, qualified=False)
    record_sockets = [canonical(c, "run_scenario(record_sockets=...)") for c in record_sockets]
    out = Path(out_dir) if out_dir is not None else OUT_DIR / sc.name
    # everything is checked before the output folder is touched: a bad input leaves no files
    with load_system(ssp, allow_outside_sources=allow_outside_sources) as system:
        swap.apply(system, {**sc.replace, **replace})
        socket_trace.check_request(system, record_sockets, engine)
        outside = [{"element": owner, "source": ref.uri, "path": str(ref.path)} for owner, ref in system.outside]
        warnings: list[str] = [f"{o['element']}: {o['source']!r} loaded from {o['path']}, outside the SSP "
                               "(allow_outside_sources)" for o in outside]
        values, named = start_values(system, sc, overrides, warnings)   # its errors name their table
        with _located(where):
            record, every, actions = _plan(system, sc, values, named)
            master = Master(system, step=sc.step, start_time=sc.start_time, stop_time=sc.stop_time,
                            multiples=sc.multiples, order=SWEEP_ORDER, start_values=values,
                            actions=actions, record=record, record_every=every, engine=engine,
                            algorithm=sc.algorithm)
        if disk_check:
            rows = -(-master.n_steps // every)   # a row at every record-th step from the first
            types = ["Real", *(system.components[c].variables[n].type for c, n in record)]
            preflight.check_disk(out, estimate_bytes(types, rows),
                                 f"{stop_label}: signals.csv ({rows} rows of {len(types)} columns)")
        _start_output(out, sc)
        recorder = master.recorder = CsvRecorder(out / "signals.csv", [f"{c}.{n}" for c, n in record],
                                                 [system.components[c].variables[n].type for c, n in record])
        sockets = [socket_trace.SocketRecorder(out / socket_trace.file_name(c), master, c,
                                               _trace_meta(system, sc, c, named))
                   for c in record_sockets]
        error = interrupted = stopped_at = None
        context = {}
        bar = ProgressBar(sc) if progress else None
        try:
            with _sigint_between_steps() as sigint:
                master.initialize()
                for s in sockets:
                    s.attach()
                context = {k: master.value(*k.split(".", 1)) for k in _context_names(system)}
                master.run(progress=_interruptible(sigint, _stop_hook(master, bar, stop_when)),
                           progress_every=STOP_WHEN_EVERY if stop_when else PROGRESS_EVERY)
        except EarlyStop as stop:
            stopped_at = stop.time
        except FmuCallError as err:
            error = err
        except KeyboardInterrupt as err:  # keep and report what was done, then stop
            interrupted = err
        finally:
            recorder.close()
            traces = [s.close() for s in sockets]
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
        "engine": engine, "algorithm": sc.algorithm,
        "replaced": {c: {"fmu": system.components[c].source, "model": r.model_name,
                         "guid": system.components[c].model_description.guid}
                     for c, r in system.replaced.items()},
        "warnings": warnings,
        "allow_outside_sources": allow_outside_sources, "outside_sources": outside,
        "complete": complete, "error": message,
        "error_log": error.messages if error else [],
        "start_time": sc.start_time, "stop_time": sc.stop_time, "reached_time": master.time,
        "stopped_early_at": stopped_at,
        "step": sc.step, "multiples": sc.multiples, "record_interval": sc.record_interval,
        "overrides": {f"{c}.{n}": v for c, n, v in named},
        "events": [{"time": t_req, "applied_at": t_app, "label": label}
                   for t_req, t_app, label in master.applied],
        "timing": master.timing(), "columns": [{"name": "time", "type": "Real", "unit": "s"}, *columns_meta],
        "kpis": {}, "requirements": [], "verdict": reqs.verdict([]),
    }
    result = RunResult(sc, out, complete, {}, summary, message, recorder.signals)
    signals = result.signals
    context["t_end"] = master.time
    context["pointing_threshold_deg"] = float(sc.kpis.get("pointing", {}).get("threshold_deg", 5.0))
    if len(signals):
        result.kpis = _finite(kpis_mod.evaluate(signals, sc.kpis, context))
        summary["kpis"] = result.kpis
    summary["requirements"] = reqs.evaluate(sc.requirements, result.kpis)
    summary["verdict"] = reqs.verdict(summary["requirements"])
    summary["context"] = context  # what the plots read besides the signals: a report can be rebuilt
    summary["files"] = ["signals.csv", "summary.json", *(p.name for p in traces if p is not None)]
    if plots:
        from orchestration.analysis.plots import make_plots
        from orchestration.analysis.report import REPORT_FILES, write_report
        pngs = make_plots(signals, out, context) if len(signals) > 1 else []
        summary["files"] += [p.name for p in pngs] + REPORT_FILES
    _write_json(out / "summary.json", _finite(summary))
    if plots:
        write_report(out, summary, signals)
    if interrupted is not None:
        raise interrupted
    if error is not None and raise_on_error:
        raise error
    return result


def _trace_meta(system, sc: Scenario, comp: str, named) -> dict:
    """What a socket trace records about its run besides the rows and the parameters."""
    info = system.components[comp]
    return {"scenario": sc.name, "description": sc.description, "parameter_set": sc.parameter_set,
            "start_time": sc.start_time, "stop_time": sc.stop_time, "step": sc.step,
            "multiple": int(sc.multiples.get(comp, 1)), "algorithm": sc.algorithm,
            "overrides": {f"{c}.{n}": v for c, n, v in named if c == comp},
            "fmu": {"source": info.source, "model_name": info.model_description.modelName,
                    "guid": info.model_description.guid},
            "ssp": str(system.ssp_path), "ssp_sha256": socket_trace.sha256(system.ssp_path)}


def _context_names(system) -> list[str]:
    """Parameters the KPIs and plots read (e.g. the true gyro bias), those the system has."""
    from orchestration.analysis.report import CONTEXT
    names = set(kpis_mod.CONTEXT) | set(CONTEXT)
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


# ---------------------------------------------------------------------------- early stop
# Steps between two calls of the progress hook: each hands the C loop back to Python (0.1 ms),
# so a 1000-step stretch costs 1 % at 10 us per step and answers Ctrl-C within a second where
# a step takes 1 ms. stop_when is checked every 100 steps: a campaign's result depends on it.
PROGRESS_EVERY, STOP_WHEN_EVERY = 1000, 100


class EarlyStop(Exception):
    """Raised by the progress hook when `stop_when` holds; ends the run as complete."""

    def __init__(self, time: float):
        super().__init__(f"stopped early at t = {time:g} s")
        self.time = time


def _stop_hook(master, bar, stop_when):
    if stop_when is None:
        return bar

    def hook(t: float):
        if bar is not None:
            bar(t)
        if stop_when(master):
            raise EarlyStop(t)
    return hook


# ---------------------------------------------------------------------------- crash safety
def _start_output(out: Path, sc: Scenario) -> None:
    """Mark the folder as holding a run that has not finished, before anything else is
    written: if the process is killed, summary.json says so, and no signals.csv, socket trace or
    report of an earlier run is left next to it. The final summary replaces this one."""
    out.mkdir(parents=True, exist_ok=True)
    for stale in ("signals.csv", "report.html", *(p.name for p in out.glob(socket_trace.file_name("*")))):
        (out / stale).unlink(missing_ok=True)
    _write_json(out / "summary.json", {
        "scenario": sc.name, "complete": False, "reached_time": None,
        "error": "the run has not finished: it is running, or it was killed"})


@contextlib.contextmanager
def _sigint_between_steps():
    """Ctrl-C noted in a flag and acted on between steps. pythonfmu runs each FMU's Python in
    this interpreter, so a KeyboardInterrupt raised inside a doStep would come back as that
    FMU's fmi2Fatal (a false "sensors failed"). Only where Python's own handler is installed
    (main thread, SIGINT not ignored or taken by the caller)."""
    flag: list[bool] = []
    if threading.current_thread() is not threading.main_thread() or \
            signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        yield flag
        return
    old = signal.signal(signal.SIGINT, lambda *_: flag.append(True))
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, old)


def _interruptible(flag: list, hook):
    """The progress hook, raising KeyboardInterrupt once Ctrl-C was pressed."""
    def check(t: float):
        if hook is not None:
            hook(t)
        if flag:
            raise KeyboardInterrupt
    return check


def compare_runs(run_dirs, out_dir=None):
    """One report comparing runs (orchestration/analysis/compare.py): the requirement tables side by
    side and every common signal overlaid with its difference to the first run. Returns the
    Comparison; its page is `out_dir / "compare.html"` (default: beside the first run)."""
    from orchestration.analysis.compare import compare
    return compare(run_dirs, out_dir)
