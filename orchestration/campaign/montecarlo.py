"""Monte Carlo campaigns on Dask distributed.

    from orchestration.campaign.montecarlo import run_campaign
    result = run_campaign("conasat-nominal", runs=100, workers=2)
    result.statistics["success"]["rate"], result.out_dir / "report.html"

A campaign is a scenario's `[montecarlo]` table (docs/montecarlo.md). Run k's overrides are
drawn from (campaign seed, k) alone (dispersions.py), on the client, before the run starts;
run_one executes them in a Dask worker process (one thread each: every run has its own FMU
instances). By default a LocalCluster on this machine; with `scheduler=` an existing Dask
scheduler, so a campaign scales to a cluster with no code change.

The client keeps at most one run per worker thread in flight, so a worker that dies takes
only its own run with it; the LocalCluster is told to mark such a run failed at the first
death (Dask's default retries it on three more workers). Every finished run, ok or failed,
is appended to the ledger at once; rerunning the same campaign into the same folder skips the
runs the ledger holds.

Output folder:
    campaign.json       what the campaign is (scenario, seed, stop time, dispersions), written
                        once and checked on every resume
    runs.jsonl          the ledger: one JSON line per finished run, flushed and fsync'ed
    runs/run_00007/     run 7's own output (signals.csv, summary.json)
    runs.csv, runs.parquet, statistics.json, report.html, *.png   rebuilt from the ledger
"""
from __future__ import annotations

import copy
import dataclasses
import fcntl
import functools
import hashlib
import json
import math
import os
import socket
import time
import tomllib
import traceback
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from orchestration.campaign import dispersions as disp
from orchestration.campaign.report import run_dir
from orchestration.errors import CosimError, ScenarioError
from orchestration.paths import ROOT
from orchestration.scenario import requirements as reqs

OUT_DIR = ROOT / "out"
LEDGER = "runs.jsonl"
HEADER = "campaign.json"
_TOP_KEYS = {"runs", "seed", "stop_time", "dispersions", "success", "report"}
_NOT_IDENTITY = ("runs", "success", "report")   # may change between invocations of one campaign


class CampaignError(CosimError):
    """The output folder holds another campaign, or the campaign is malformed."""


# ---------------------------------------------------------------------------- the campaign
@dataclass
class Campaign:
    path: Path
    name: str
    data: dict                       # the whole scenario file
    runs: int
    seed: int
    stop_time: float | None
    dispersions: list[disp.Dispersion]
    success: dict[str, dict]         # KPI column -> {"max": x} / {"min": x} / {} (must exist)
    report: dict
    table: dict = field(repr=False, default_factory=dict)   # the [montecarlo] table
    requirements: list = field(default_factory=list)        # the scenario's [[requirements]]

    def identity(self) -> dict:
        """What every invocation writing into one output folder must share."""
        # requirements judge the runs and do not change them: a new limit keeps the folder
        scenario = {k: v for k, v in self.data.items() if k not in ("montecarlo", "requirements")}
        mc = {k: v for k, v in self.table.items() if k not in _NOT_IDENTITY}
        digest = hashlib.sha256(json.dumps([scenario, mc], sort_keys=True).encode()).hexdigest()
        return {"scenario": self.name, "seed": self.seed, "stop_time": self.stop_time,
                "definition_sha256": digest}


def scenario_file(scenario) -> Path:
    from orchestration.scenario.definition import scenario_paths
    path = Path(scenario)
    if path.suffix == ".toml":
        if not path.exists():
            raise ScenarioError(f"scenario file {path} does not exist")
        return path.resolve()
    paths = scenario_paths()
    if str(scenario) not in paths:
        raise ScenarioError(f"unknown scenario {scenario!r} (known: {', '.join(paths)})")
    return paths[str(scenario)]


def load_campaign(scenario, table: dict | None = None) -> Campaign:
    """The campaign a scenario declares; `table` replaces the file's [montecarlo] table."""
    path = scenario_file(scenario)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"{path}: {err}") from None
    table = data.get("montecarlo") if table is None else table
    if table is None:
        raise CampaignError(f"{path} declares no [montecarlo] table (docs/montecarlo.md)")
    where = str(path)
    unknown = set(table) - _TOP_KEYS
    if unknown:
        raise CampaignError(f"{where}: unknown keys {sorted(unknown)} in [montecarlo]")
    runs, seed = table.get("runs", 10), table.get("seed", 0)
    for key, value in (("runs", runs), ("seed", seed)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise CampaignError(f"{where}: montecarlo.{key} must be a non-negative integer, got {value!r}")
    stop = table.get("stop_time")
    if stop is not None:
        if isinstance(stop, bool) or not isinstance(stop, (int, float)):
            raise CampaignError(f"{where}: montecarlo.stop_time must be a number, got {stop!r}")
        check_stop(path, float(stop), f"{where}: montecarlo.stop_time = {stop!r}")
    dispersions = disp.parse_dispersions(table.get("dispersions", {}), where,
                                         n_events=len(data.get("events", [])))
    requirements = reqs.parse(data.get("requirements", []), where, data.get("kpis", {}))
    success = (table["success"] if "success" in table else
               {requirement_column(r): r.rule() for r in requirements} or default_criteria(data.get("kpis", {})))
    for column, rule in success.items():
        if not isinstance(rule, dict) or set(rule) - {"max", "min"}:
            raise CampaignError(f"{where}: montecarlo.success.{column} must be a table with "
                                f"`max` and/or `min`, got {rule!r}")
    return Campaign(path, data.get("name", path.stem), data, runs, seed,
                    float(stop) if stop is not None else None, dispersions, dict(success),
                    dict(table.get("report", {})), dict(table), requirements)


def requirement_column(req) -> str:
    """The campaign table's column of a requirement's judged value (its worst element)."""
    return f"requirement.{req.id}"


def check_stop(path: Path, stop: float, label: str) -> None:
    """Every run of the campaign can stop at `stop` (scenario.check_times, with the scenario's
    start time and step)."""
    from orchestration.scenario.definition import check_times, load_scenario
    sc = load_scenario(path)
    try:
        check_times(sc.start_time, stop, sc.step, label)
    except ScenarioError as err:
        raise CampaignError(str(err)) from None


def default_criteria(kpis: dict) -> dict[str, dict]:
    """Without requirements or [montecarlo.success]: the pointing error settles below its
    threshold (by `after` when the KPI has one), the body rate settles below the detumble
    threshold."""
    out = {}
    if "pointing" in kpis:
        after = kpis["pointing"].get("after")
        out["pointing.settles_at_s"] = {"max": float(after)} if after is not None else {}
    if "detumble" in kpis:
        out["detumble.time_to_detumble_s"] = {}
    return out


def nominal_values(camp: Campaign, targets, ssp=None) -> dict:
    """Each target's value before dispersion: the scenario's [parameters] over its parameter
    set over the FMU's start value, as the run itself would start."""
    from orchestration.api import start_values
    from orchestration.engine.values import parse_text, scalar_names, split_name
    from orchestration.scenario.definition import Scenario
    from orchestration.ssp.package import SSP_FILE
    from orchestration.ssp.system import load_system
    d = camp.data
    sc = Scenario(camp.name, "", d["parameter_set"], float(d["stop_time"]),
                  parameters=dict(d.get("parameters", {})), inputs=dict(d.get("inputs", {})))
    out = {}
    with load_system(ssp or SSP_FILE) as system:
        all_values, _named = start_values(system, sc, {})
        values = {(c, n): v for c, n, v in all_values}
        for target in targets:
            comp, var = split_name(target, system.components)
            info = system.components[comp]
            names = scalar_names(info, var)
            flat = [values[(comp, n)] if (comp, n) in values
                    else parse_text(f"{comp}.{n}", info.variables[n], info.variables[n].start)
                    for n in names]
            out[target] = _shaped(names, var, flat)
    return out


def _shaped(names, var, flat):
    if names == [var]:
        return flat[0]
    index = [tuple(int(i) for i in n[len(var) + 1:-1].split(",")) for n in names]
    if len(index[0]) == 1:
        return flat
    cols = max(i[1] for i in index)
    return [flat[r * cols:(r + 1) * cols] for r in range(len(flat) // cols)]


def draws_for(camp: Campaign, indices, campaign_seed: int | None = None, ssp=None) -> dict:
    """{run index: (overrides, draws)}."""
    seed = camp.seed if campaign_seed is None else campaign_seed
    targets = sorted({d.target for d in camp.dispersions if d.needs_nominal})
    nominal = nominal_values(camp, targets, ssp).__getitem__ if targets else None
    return {k: disp.draw(camp.dispersions, seed, k, nominal) for k in indices}


def overrides_for(scenario, run_index: int, campaign_seed: int | None = None, table: dict | None = None,
                  ssp=None) -> dict:
    """Run `run_index`'s overrides: `component.variable` -> value, and `events[N].time` /
    `events[N].enabled` for dispersed events (apply_event_overrides). The seed defaults to
    the scenario's montecarlo.seed."""
    camp = load_campaign(scenario, table)
    return draws_for(camp, [run_index], campaign_seed, ssp)[run_index][0]


def prepare_run(scenario, run_index: int, campaign_seed: int | None = None, table: dict | None = None,
                ssp=None):
    """(Scenario, FMU overrides) that reproduce campaign run `run_index` exactly:
    `run_scenario(sc, overrides=ov)` is what the campaign ran (with the campaign's stop time)."""
    from orchestration.scenario.definition import load_scenario
    camp = load_campaign(scenario, table)
    sc = load_scenario(camp.path)
    if camp.stop_time is not None:
        sc.stop_time = camp.stop_time
    return apply_event_overrides(sc, overrides_for(camp.path, run_index, campaign_seed, table, ssp))


def apply_event_overrides(sc, overrides: dict):
    """(a copy of sc with the `events[N].*` overrides applied, the remaining overrides)."""
    events = list(sc.events)
    keep = [True] * len(events)
    rest = {}
    for key, value in overrides.items():
        if not key.startswith("events["):
            rest[key] = value
            continue
        head, _, attr = key.partition("].")
        n = int(head[len("events["):])
        if not 1 <= n <= len(events) or attr not in ("time", "enabled"):
            raise ScenarioError(f"override {key}: the scenario has {len(events)} events; "
                                "expected events[N].time or events[N].enabled")
        if attr == "time":
            events[n - 1] = dataclasses.replace(events[n - 1], time=float(value))
        else:
            keep[n - 1] = bool(value)
    sc = copy.copy(sc)
    sc.events = [e for e, k in zip(events, keep) if k]
    return sc, rest


# ---------------------------------------------------------------------------- one run
def run_one(scenario, overrides: dict, out_dir, *, stop_time: float | None = None, ssp=None,
            engine: str = "inprocess") -> dict:
    """The seam between campaign and orchestrator: run one scenario with `overrides` into
    `out_dir` and return its KPIs; raises on failure (an FMU error, a bad override). Engine
    "inprocess" by default, the fast path with the same bits as "fmi"."""
    from orchestration.api import run_scenario
    from orchestration.scenario.definition import load_scenario
    sc, fmu_overrides = apply_event_overrides(load_scenario(scenario), overrides)
    kwargs = {"ssp": Path(ssp)} if ssp is not None else {}
    result = run_scenario(sc, stop_time=stop_time, overrides=fmu_overrides, out_dir=out_dir,
                          plots=False, engine=engine, **kwargs)
    return result.kpis


def _execute(run_fn, scenario, overrides, out_dir, stop_time) -> dict:
    """The Dask task: a run that raises is a result (failed, with its error), not a task error."""
    t0, c0 = time.perf_counter(), time.process_time()
    rec = {"worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        rec.update(status="ok", kpis=run_fn(scenario, overrides, out_dir, stop_time=stop_time),
                   error=None)
    except BaseException as err:  # noqa: BLE001 - any failure of one run is recorded, the campaign goes on
        rec.update(status="failed", kpis={}, error=f"{type(err).__name__}: {err}",
                   traceback=traceback.format_exc(limit=-6))
    rec["wall_s"] = time.perf_counter() - t0
    rec["cpu_s"] = time.process_time() - c0  # the worker process's CPU time: wall >> cpu means waiting
    return rec


# ---------------------------------------------------------------------------- the ledger
class Ledger:
    """One JSON object per line, one line per finished run; the last line of a run wins."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self._file = None

    def read(self) -> dict[int, dict]:
        out = {}
        if not self.path.exists():
            return out
        for line in self.path.read_text().splitlines():
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut by a crash: that run is simply run again
            out[int(rec["run"])] = rec
        return out

    def __enter__(self):
        if self.path.exists():
            data = self.path.read_bytes()
            if data and not data.endswith(b"\n"):  # drop a partial last line before appending
                with open(self.path, "r+b") as f:
                    f.truncate(data.rfind(b"\n") + 1)
        self._file = open(self.path, "a")
        try:  # one campaign process per folder: a second one would run the same runs again
            fcntl.flock(self._file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._file.close()
            raise CampaignError(f"another campaign process is writing {self.path}") from None
        return self

    def append(self, rec: dict):
        self._file.write(json.dumps(_jsonable(rec), allow_nan=False) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def __exit__(self, *exc):
        self._file.close()


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


def _check_header(out: Path, camp: Campaign):
    header = out / HEADER
    mine = {**camp.identity(), "numpy": np.__version__}
    if not header.exists():
        tmp = header.with_name(header.name + ".tmp")
        tmp.write_text(json.dumps({**mine, "scenario_file": str(camp.path),
                                   "montecarlo": camp.table}, indent=2) + "\n")
        tmp.replace(header)
        return
    theirs = json.loads(header.read_text())
    differ = [k for k in camp.identity() if theirs.get(k) != mine[k]]
    if differ:
        raise CampaignError(f"{out} holds another campaign ({', '.join(f'{k}: {theirs.get(k)!r}' for k in differ)}); "
                            "use another --out")
    if theirs.get("numpy") != mine["numpy"]:
        warnings.warn(f"{out} was started with numpy {theirs.get('numpy')}, this is {mine['numpy']}: "
                      "draws may differ from the recorded ones", stacklevel=3)


# ---------------------------------------------------------------------------- Dask
@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None):
    """A client of the scheduler at `scheduler`, or of a new LocalCluster of `workers`
    single-threaded worker processes (default: one per CPU)."""
    from distributed import Client, LocalCluster
    if scheduler is not None:
        with Client(scheduler) as client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                      scheduler_kwargs={"allowed_failures": 0}) as cluster, Client(cluster) as client:
        yield client


def _capacity(client) -> int:
    return max(1, sum(client.nthreads().values()))


@dataclass
class CampaignResult:
    campaign: Campaign
    out_dir: Path
    records: dict[int, dict]
    table: dict
    statistics: dict
    report: Path | None
    executed: list[int]              # the runs this invocation ran


def run_campaign(scenario, runs: int | None = None, *, out_dir=None, seed: int | None = None,
                 stop_time: float | None = None, workers: int | None = None,
                 scheduler: str | None = None, client=None, run_fn=run_one, table: dict | None = None,
                 retry_failed: bool = False, progress: bool = True, report: bool = True,
                 ssp=None, engine: str = "inprocess") -> CampaignResult:
    """Run (or resume) a campaign. `client`: an existing dask.distributed Client (else one is
    made from `workers` / `scheduler`). `run_fn(scenario, overrides, out_dir, stop_time=)`
    returns a run's KPIs; run_one by default, with `ssp` and `engine` ("inprocess" or "fmi":
    the same results). `table` replaces the scenario's [montecarlo]."""
    camp = load_campaign(scenario, table)
    if runs is not None:
        camp.runs = runs
    if seed is not None:
        camp.seed = seed
    if stop_time is not None:
        camp.stop_time = float(stop_time)
        check_stop(camp.path, camp.stop_time, f"{camp.path}: --stop {camp.stop_time:g}")
    out = Path(out_dir) if out_dir is not None else OUT_DIR / f"{camp.name}-montecarlo"
    out.mkdir(parents=True, exist_ok=True)
    _check_header(out, camp)
    executed = []
    with Ledger(out / LEDGER) as ledger:
        done = ledger.read()
        todo = [k for k in range(camp.runs)
                if k not in done or (retry_failed and done[k]["status"] != "ok")]
        if todo:
            if run_fn is run_one:
                from orchestration.engine.master import ENGINES
                from orchestration.scenario.definition import load_scenario
                if engine not in ENGINES:
                    raise ScenarioError(f"unknown engine {engine!r} (one of {', '.join(ENGINES)})")
                load_scenario(camp.path)  # a scenario the orchestrator rejects fails here, not in every run
                run_fn = functools.partial(run_one, ssp=None if ssp is None else str(ssp), engine=engine)
            draws = draws_for(camp, todo, ssp=ssp)
            with _null(client) if client is not None else dask_client(workers, scheduler) as cl:
                executed = _execute_all(cl, camp, out, todo, draws, run_fn, ledger,
                                        progress, n_done=camp.runs - len(todo))
        records = {k: r for k, r in ledger.read().items() if k < camp.runs}
    from orchestration.campaign import report as campaign_report
    tab = campaign_report.build_table(records, camp.success, camp.requirements)
    stats = campaign_report.statistics(tab, camp.success, camp.runs)
    campaign_report.write_tables(tab, stats, out)
    page = campaign_report.write_report(out, camp, tab, stats) if report else None
    return CampaignResult(camp, out, records, tab, stats, page, executed)


@contextmanager
def _null(x):
    yield x


def _execute_all(client, camp, out, todo, draws, run_fn, ledger, progress, n_done) -> list[int]:
    from distributed import KilledWorker, as_completed
    from tqdm import tqdm
    tag = camp.identity()["definition_sha256"][:8]
    pending = iter(todo)
    futures = {}
    queue = as_completed()
    bar = tqdm(total=camp.runs, initial=n_done, unit="run", desc=camp.name, disable=not progress,
               dynamic_ncols=True)
    failed = 0

    def top_up():
        while len(futures) < _capacity(client):
            k = next(pending, None)
            if k is None:
                return
            fut = client.submit(_execute, run_fn, str(camp.path), draws[k][0], str(run_dir(out, k)),
                                camp.stop_time, key=f"adcs-mc-{tag}-{camp.seed}-{k}", pure=False,
                                retries=0)
            futures[fut.key] = k
            queue.add(fut)

    executed = []
    try:
        top_up()
        for fut in queue:
            k = futures.pop(fut.key)
            try:
                rec = fut.result()
            except KilledWorker as err:
                rec = {"status": "failed", "kpis": {}, "wall_s": None, "cpu_s": None, "worker": None,
                       "error": f"the worker process died while running this run ({err})"}
            fut.release()
            overrides, drawn = draws[k]
            ledger.append({"run": k, "seed": camp.seed, **rec, "overrides": overrides, "draws": drawn})
            executed.append(k)
            failed += rec["status"] != "ok"
            bar.set_postfix_str(f"{failed} failed", refresh=False)
            bar.update()
            top_up()
    finally:
        for fut in list(queue.futures):
            fut.cancel()
        bar.close()
    return executed


def summary_text(result: CampaignResult) -> str:
    """What the command line prints at the end of a campaign."""
    st = result.statistics
    s = st["success"]
    rate = f"{100 * s['rate']:.1f} %" if s["rate"] is not None else "-"
    lines = [f"{result.campaign.name}: {st['recorded']} of {st['runs']} runs recorded "
             f"({len(result.executed)} run now), {st['completed']} completed, {st['failed']} failed",
             f"success {s['count']}/{st['recorded']} = {rate} (95 % interval {100 * s['ci95'][0]:.1f} "
             f"to {100 * s['ci95'][1]:.1f} %) against: " + (", ".join(result.campaign.success) or "completion"),
             f"results: {result.out_dir}"]
    if result.report is not None:
        lines.append(f"report: {result.report}")
    return "\n".join(lines)
