"""`adcs-cosim test-fmu COMPONENT FILE.fmu`: an FMU tested alone and in the loop, level by level.

  1. contract     orchestration.ssp.contract: connectors, units, a short run alone (always first;
                  a misfit stops here)
  2. open loop    the FMU driven alone with a socket trace's inputs (--trace FILE, or the
                  reference trace of --scenario NAME, conasat-nominal by default) in a child
                  process, its outputs against the trace's under the socket's tolerances
                  (orchestration/testbench/signal_checks.py): a table per signal, and report.html with
                  the overlay and error plots in the output folder
  3. closed loop  --closed-loop SCENARIO: the scenario run with the FMU swapped in, its KPIs
                  against the scenario's requirements (orchestration/testbench/acceptance.py)
With --closed-loop the open loop runs only when --trace or --scenario asks for it too.
Output folder: --out, default out/test-fmu/<component>-<FMU name>/ (open-loop/ and
closed-loop-<scenario>/). Exit status 0 when every level that ran passed, 1 otherwise.
"""
from __future__ import annotations

import time as _time
from pathlib import Path

from orchestration.analysis.text_table import table_lines
from orchestration.errors import ScenarioError
from orchestration.names import component as canonical
from orchestration.paths import ROOT
from orchestration.testbench.reference_traces import COMPONENTS, reference_trace

DEFAULT_SCENARIO = "conasat-nominal"


def add_arguments(ap) -> None:
    ap.add_argument("component", type=lambda name: canonical(name, "test-fmu"), choices=COMPONENTS,
                    help="the socket the FMU is for")
    ap.add_argument("fmu", type=Path)
    source = ap.add_mutually_exclusive_group()
    source.add_argument("--trace", type=Path, help="a socket trace (adcs-cosim run --record-socket)")
    source.add_argument("--scenario", help=f"compare with our reference trace of this scenario "
                                           f"(made if missing; default {DEFAULT_SCENARIO})")
    ap.add_argument("--closed-loop", metavar="SCENARIO",
                    help="run SCENARIO with the FMU swapped in and check its KPI requirements")
    ap.add_argument("--stop", type=float, help="stop time (s) of the closed-loop run, instead of the scenario's")
    ap.add_argument("--out", type=Path, help="output folder (default out/test-fmu/COMPONENT-NAME)")
    ap.add_argument("--no-plots", action="store_true", help="no overlay and error plots")


def run(args, echo=print) -> int:
    component = canonical(args.component, "test-fmu")   # a caller of run() without the parser
    fmu = Path(args.fmu)
    if not fmu.is_file():
        raise ScenarioError(f"{fmu} is not a file")
    out = args.out or ROOT / "out" / "test-fmu" / f"{component}-{fmu.stem}"
    report = contract_level(component, fmu, echo)
    if not report.ok:
        return 1
    ok = True
    if args.closed_loop is None or args.trace or args.scenario:
        ok &= open_loop_level(component, fmu, args.trace, args.scenario or DEFAULT_SCENARIO,
                              out / "open-loop", echo, plots=not args.no_plots)
    if args.closed_loop is not None:
        ok &= closed_loop_level(component, fmu, args.closed_loop, args.stop,
                                out / f"closed-loop-{Path(args.closed_loop).stem}", echo)
    return 0 if ok else 1


def contract_level(component: str, fmu: Path, echo):
    from orchestration.ssp.contract import check_contract
    t0 = _time.perf_counter()
    report = check_contract(component, fmu)
    echo(f"== 1. contract: {'PASS' if report.ok else 'FAIL'} ({_time.perf_counter() - t0:.1f} s)")
    echo(report.format())
    return report


def open_loop_level(component: str, fmu: Path, trace_path, scenario: str, out: Path, echo,
                    plots: bool = True) -> bool:
    from orchestration.engine.socket_trace import Trace
    from orchestration.testbench import signal_report
    from orchestration.testbench.open_loop import replay_in_child
    from orchestration.testbench.signal_checks import compare
    t0 = _time.perf_counter()
    path = Path(trace_path) if trace_path else reference_trace(scenario, component)
    trace = Trace.read(path)
    if canonical(trace.component, str(path)) != component:
        raise ScenarioError(f"{path} is a trace of {trace.component}, not of {component}")
    rep = replay_in_child(fmu, path)
    comparisons = compare(component, trace, rep.outputs, rep.rows_done) if rep.rows_done else []
    checks = [c for cmp in comparisons for c in cmp.checks]
    counts = {v: sum(c.verdict == v for c in checks) for v in ("pass", "fail", "n/a")}
    ok = rep.error is None and counts["fail"] == 0
    span = f"{len(trace.time) - 1} steps of {trace.meta['step']:g} s from t = {trace.time[0]:g} s"
    lines = [f"{fmu} against {path} ({trace.scenario}, {span}): "
             f"{counts['pass']} checks pass, {counts['fail']} fail, {counts['n/a']} do not apply",
             f"replayed in {rep.wall_s:.1f} s" + (f"; STOPPED: {rep.error}" if rep.error else "")]
    if rep.skipped_parameters:
        lines.append(f"{len(rep.skipped_parameters)} of the trace's parameters are not the FMU's "
                     "(its own values apply)")
    page = signal_report.write_report(out, f"{component}: {fmu.name} open loop", lines, comparisons, plots)
    echo(f"== 2. open loop: {'PASS' if ok else 'FAIL'} ({_time.perf_counter() - t0:.1f} s)")
    echo("\n".join(lines))
    notes = {k: [f"      {'!' if c.verdict == 'fail' else '-'} {c.reason}"]
             for k, c in enumerate(checks) if c.reason}
    echo("\n".join(table_lines(["signal", "check", "verdict", "measured", "tolerance"],
                               [(c.signal, c.kind, c.verdict.upper(), c.measured, c.tolerance) for c in checks],
                               notes)))
    echo(f"report: {page}")
    return ok


def closed_loop_level(component: str, fmu: Path, scenario: str, stop, out: Path, echo) -> bool:
    from orchestration.testbench.acceptance import closed_loop
    res = closed_loop(component, fmu, scenario, stop_time=stop, out_dir=out)
    echo(f"== 3. closed loop: {'PASS' if res.ok else 'FAIL'} ({res.wall_s:.1f} s)")
    sc = res.scenario
    echo(f"{sc.name} with {fmu} as {component}, {sc.start_time:g} to {sc.stop_time:g} s: "
         + ("run complete" if res.complete else f"RUN FAILED: {res.error}"))
    for line in res.warnings:
        echo(f"warning: {line}")
    options = "; ".join(f"[kpis.{k}] " + ", ".join(f"{o} = {v}" for o, v in opts.items())
                        for k, opts in sc.kpis.items() if opts)
    echo(f"requirements from the scenario's KPI thresholds ({options}):")
    notes = {k: [f"      ! {c.failure}"] for k, c in enumerate(res.checks) if not c.ok}
    echo("\n".join(table_lines(["requirement", "rule", "value", "verdict"],
                               [(c.requirement, c.rule_text, _fmt(c.value), "PASS" if c.ok else "FAIL")
                                for c in res.checks], notes)))
    echo(f"report: {res.out_dir / 'report.html'}")
    return res.ok


def _fmt(v) -> str:
    return "-" if v is None else f"{v:.6g}" if isinstance(v, float) else str(v)
