"""The `adcs-cosim` command line; it mirrors orchestration.api.

    adcs-cosim run SCENARIO [--stop T] [--set component.variable=value ...] [--out DIR]
                            [--engine fmi|inprocess] [--replace component=FILE.fmu ...] [--strict]
                            [--record-socket component ...] [--no-disk-check] [--allow-outside-sources]
    adcs-cosim compare RUN_DIR RUN_DIR [...] [--out DIR]
    adcs-cosim list
    adcs-cosim build
    adcs-cosim inspect FILE.fmu|FILE.ssp [--allow-outside-sources]
    adcs-cosim montecarlo SCENARIO [--runs N] [--workers K | --scheduler ADDRESS] [--out DIR] [--engine inprocess|fmi]
    adcs-cosim check-contract COMPONENT FILE.fmu
    adcs-cosim test-fmu COMPONENT FILE.fmu [--trace TRACE | --scenario NAME] [--closed-loop SCENARIO]
    adcs-cosim traces [SCENARIO ...] [--stop T]

Errors are one line on stderr and exit status 1 (2 for a malformed command line); with
--strict a run that fails one of its scenario's requirements exits with status 3.
"""
from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

# One command runs one single-threaded simulation: OpenBLAS's threads would only spin after
# numpy's import (0.1 s of CPU a start) and share the cores with it. A user's own setting wins.
# Set before the imports below, which import numpy.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from orchestration.analysis.text_table import table_lines  # noqa: E402
from orchestration.errors import CosimError, ScenarioError  # noqa: E402
from orchestration.names import component, qualified  # noqa: E402
from orchestration.ssp import contract  # noqa: E402
from orchestration.ssp.package import SSP_FILE  # noqa: E402

PROG = "adcs-cosim"
EXIT_REQUIREMENT_FAILED = 3


def _parse_sets(items: list[str]) -> dict[str, str]:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ScenarioError(f"--set {item!r}: expected component.variable=value")
        out[qualified(name.strip(), f"--set {item}")] = value.strip()
    return out


def _parse_replace(items: list[str]) -> dict[str, Path]:
    out = {}
    for item in items:
        comp, sep, fmu = item.partition("=")
        if not sep or not comp.strip() or not fmu.strip():
            raise ScenarioError(f"--replace {item!r}: expected component=FILE.fmu")
        out[component(comp.strip(), f"--replace {item}")] = Path(fmu.strip()).expanduser()
    return out


def cmd_run(args) -> int:
    from orchestration.api import run_scenario
    scenario, mc_overrides = args.scenario, {}
    if args.mc_run is not None:  # run K of the scenario's Monte Carlo campaign, reproduced exactly
        from orchestration.campaign.montecarlo import prepare_run
        scenario, mc_overrides = prepare_run(args.scenario, args.mc_run, args.mc_seed, ssp=args.ssp)
    result = run_scenario(scenario, stop_time=args.stop, overrides={**mc_overrides, **_parse_sets(args.set)},
                          out_dir=args.out, parameter_set=args.parameter_set, ssp=args.ssp,
                          progress=not args.quiet, plots=not args.no_plots, engine=args.engine,
                          replace=_parse_replace(args.replace),
                          record_sockets=[component(c, f"--record-socket {c}") for c in args.record_socket],
                          disk_check=not args.no_disk_check, allow_outside_sources=args.allow_outside_sources)
    for line in result.summary["warnings"]:
        print(f"{PROG}: warning: {line}", file=sys.stderr)
    t = result.summary["timing"]
    print(f"{result.scenario.name}: {result.summary['reached_time']:g} s simulated in "
          f"{t['wall_s']:.1f} s ({t['real_time_factor']:.0f}x real time; "
          f"{t['per_step_us']:.1f} us/step, {t['loop']} loop, master overhead {t['master_overhead_us']:.1f} us/step)")
    failed = [r for r in result.requirements if not r["passed"]]
    if result.requirements:
        print(f"requirements: {len(result.requirements) - len(failed)} of {len(result.requirements)} met"
              + "".join(f"\n  FAILED {r['id']}: {r['text']} ({_judged(r)})" for r in failed))
    print(f"results: {result.out_dir}")
    if (result.out_dir / "report.html").exists():
        print(f"report: {result.out_dir / 'report.html'}")
    return EXIT_REQUIREMENT_FAILED if args.strict and failed else 0


def _judged(row) -> str:
    limits = " and ".join(f"{k} {row[k]:g}" for k in ("max", "min") if row[k] is not None)
    value = "no value" if row["value"] is None else f"{row['value']:.4g}"
    return f"{row['kpi']}{row['element'] or ''} = {value} {row['unit']}, {limits}".replace("  ", " ")


def cmd_compare(args) -> int:
    from orchestration.api import compare_runs
    result = compare_runs(args.run_dirs, out_dir=args.out)
    print(f"compared {len(result.runs)} runs, {len(result.common)} common signals")
    print(f"report: {result.page}")
    return 0


def cmd_validate(args) -> int:
    from orchestration.validation.report import validate
    return validate(args)


def cmd_list(args) -> int:
    from orchestration.scenario.definition import list_scenarios
    rows = [(s.name, s.parameter_set, f"{s.stop_time:g} s", _shorten(s.description, 72))
            for s in list_scenarios()]
    _table(["scenario", "set", "stop", "description"], rows)
    return 0


def _shorten(text: str, n: int) -> str:
    text = " ".join(text.split())
    return text if len(text) <= n else text[:n - 3].rstrip() + "..."


def cmd_build(args) -> int:
    from fmus.build import main as build_fmus
    from orchestration.ssp import package as sp
    build_fmus(["--out", str(sp.FMU_DIR)])
    try:
        print(sp.build_ssp(sp.SSP_FILE, sp.FMU_DIR))
    except sp.PackageError as err:
        raise CosimError(str(err)) from None
    return 0


_INDEXED = re.compile(r"^(?P<base>.+)\[(?P<idx>[0-9,]+)\]$")


def _span(base, idx):
    if idx is None:
        return base
    if len(idx) == 1:
        return f"{base}[{idx[0]}]"
    dims = zip(*(tuple(int(k) for k in i.split(",")) for i in idx))
    return f"{base}[{','.join(f'{min(d)}..{max(d)}' for d in dims)}]"


def _compact(rows):
    """Merge consecutive scalars of one vector whose other columns agree."""
    groups = []  # [base or name, indices or None, other columns]
    for name, *attrs in rows:
        m = _INDEXED.match(name)
        if m and groups and groups[-1][1] is not None and groups[-1][0] == m["base"] \
                and groups[-1][2] == attrs:
            groups[-1][1].append(m["idx"])
            continue
        groups.append([m["base"], [m["idx"]], attrs] if m else [name, None, attrs])
    return [(_span(base, idx), *attrs) for base, idx, attrs in groups]


def _fmu_rows(md):
    return _compact([(v.name, v.causality, v.type, getattr(v, "unit", None) or "",
                      v.description or "") for v in md.modelVariables])


def cmd_inspect(args) -> int:
    path = Path(args.file)
    if not path.exists():
        raise CosimError(f"{path} does not exist")
    if path.suffix == ".fmu":
        from fmpy import read_model_description
        try:
            md = read_model_description(str(path), validate=False)
        except Exception as err:  # noqa: BLE001 - not an FMU, or a broken one
            raise CosimError(f"{path}: cannot read the modelDescription: {err}") from None
        kind = "co-simulation" if md.coSimulation else "no co-simulation interface"
        print(f"{md.modelName}: FMI {md.fmiVersion} {kind}, GUID {md.guid}")
        if md.description:
            print(md.description)
        _table(["variable", "causality", "type", "unit", "description"], _fmu_rows(md))
        return 0
    if path.suffix == ".ssp":
        from orchestration.ssp.system import load_system
        with load_system(path, allow_outside_sources=args.allow_outside_sources) as system:
            for comp, info in system.components.items():
                print(f"component {comp}: {info.source} ({info.model_identifier}, "
                      f"{len(info.variables)} variables)")
            print()
            rows = [(c.start, c.start_var, c.end, c.end_var) for c in system.connections]
            print(f"{len(rows)} connections:")
            _table(["from", "output", "", "to", "input"], _compact_connections(rows))
            print()
            print("parameter sets: " + ", ".join(
                f"{name} ({sum(len(r) for r in comps.values())} bindings)"
                for name, comps in system.parameter_sets.items()))
        return 0
    raise CosimError(f"{path}: expected an .fmu or .ssp file")


def _compact_connections(rows):
    """Merge the scalar connections of one vector into one row."""
    groups = []  # [from, output base, to, input base, indices]
    for a, av, b, bv in rows:
        ma, mb = _INDEXED.match(av), _INDEXED.match(bv)
        if ma and mb and groups and groups[-1][4] is not None and groups[-1][:4] == \
                [a, ma["base"], b, mb["base"]]:
            groups[-1][4].append(ma["idx"])
            continue
        groups.append([a, ma["base"], b, mb["base"], [ma["idx"]]] if ma and mb else [a, av, b, bv, None])
    return [(a, _span(av, idx), "->", b, _span(bv, idx)) for a, av, b, bv, idx in groups]


def _table(header, rows):
    print("\n".join(table_lines(header, rows)))


def _allow_outside(p) -> None:
    p.add_argument("--allow-outside-sources", action="store_true",
                   help="load files the SSP's SystemStructure.ssd refers to outside the archive "
                        "(absolute paths, '..', file: URIs; refused by default); a run's "
                        "summary.json lists them")


def add_montecarlo(sub) -> None:
    """The `montecarlo` subcommand (orchestration.campaign.montecarlo, docs/montecarlo.md)."""
    mc = sub.add_parser("montecarlo", help="run (or resume) the scenario's Monte Carlo campaign on Dask")
    mc.add_argument("scenario", help="scenario name or .toml file with a [montecarlo] table")
    mc.add_argument("--runs", type=int, help="number of runs (default: the scenario's montecarlo.runs)")
    where = mc.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="local worker processes (default: one per CPU)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://host:8786")
    mc.add_argument("--out", type=Path, help="output folder (default out/<scenario>-montecarlo); "
                                             "the same command again resumes")
    mc.add_argument("--seed", type=int, help="campaign seed (default: the scenario's montecarlo.seed)")
    mc.add_argument("--stop", type=float, help="stop time (s) of every run, instead of the campaign's")
    mc.add_argument("--ssp", type=Path, default=SSP_FILE, help="the SSP archive (default build/ssp/CubeSatADCS.ssp)")
    mc.add_argument("--retry-failed", action="store_true", help="run the recorded failed runs again")
    mc.add_argument("--engine", choices=("inprocess", "fmi"), default="inprocess",
                    help="inprocess: the FMUs' own code in one C loop (default, the fast path); fmi: "
                         "the FMUs through fmpy; the same results")
    mc.add_argument("--quiet", action="store_true", help="no progress bar")

    def cmd_montecarlo(args) -> int:
        from orchestration.campaign.montecarlo import run_campaign, summary_text
        print(summary_text(run_campaign(
            args.scenario, args.runs, out_dir=args.out, seed=args.seed, stop_time=args.stop,
            workers=args.workers, scheduler=args.scheduler, ssp=args.ssp,
            retry_failed=args.retry_failed, progress=not args.quiet, engine=args.engine)))
        return 0
    mc.set_defaults(func=cmd_montecarlo)


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=PROG, description="Run and inspect the CubeSat ADCS co-simulation.")
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a scenario and write signals, KPIs, plots and a report")
    run.add_argument("scenario", help="scenario name (see `adcs-cosim list`) or a .toml file")
    run.add_argument("--stop", type=float, help="stop time (s), instead of the scenario's")
    run.add_argument("--set", action="append", default=[], metavar="COMPONENT.VARIABLE=VALUE",
                     help="override a parameter or initial input (repeatable); a vector takes "
                          "comma-separated values")
    run.add_argument("--out", type=Path, help="output folder (default out/<scenario>)")
    run.add_argument("--parameter-set", help="parameter set bound in the SSP, instead of the scenario's")
    run.add_argument("--ssp", type=Path, default=SSP_FILE, help="the SSP archive (default build/ssp/CubeSatADCS.ssp)")
    run.add_argument("--mc-run", type=int, metavar="K", help="reproduce run K of the scenario's Monte Carlo campaign")
    run.add_argument("--mc-seed", type=int, metavar="S", help="its campaign seed (default: the scenario's montecarlo.seed)")
    run.add_argument("--engine", choices=("fmi", "inprocess"), default="fmi",
                     help="fmi: the FMUs through fmpy (default); inprocess: the FMUs' own code "
                          "called directly, in one C loop where it can: the same results, faster")
    run.add_argument("--replace", action="append", default=[], metavar="COMPONENT=FILE.fmu",
                     help="run with another FMU in a component's socket (repeatable; checked "
                          "with check-contract first; values it has no variable for are skipped "
                          "with a warning)")
    run.add_argument("--record-socket", action="append", default=[], metavar="COMPONENT",
                     help="write every step's inputs and outputs of a component (plant, sensors, "
                          "adcs_fsw) to trace_COMPONENT.parquet, for `test-fmu --trace` (repeatable)")
    run.add_argument("--no-plots", action="store_true", help="skip the PNG plots and the report")
    run.add_argument("--no-disk-check", action="store_true",
                     help="run even if signals.csv, as estimated, would not fit in the output "
                          "folder's free space (a compressing file system, say)")
    _allow_outside(run)
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--strict", action="store_true",
                     help=f"exit with status {EXIT_REQUIREMENT_FAILED} when a requirement of the scenario fails")
    run.set_defaults(func=cmd_run)
    cmp = sub.add_parser("compare", help="one report comparing runs: requirements side by side, "
                                         "every common signal overlaid with its difference")
    cmp.add_argument("run_dirs", nargs="+", type=Path, metavar="RUN_DIR",
                     help="output folders of `adcs-cosim run` (the first is the baseline)")
    cmp.add_argument("--out", type=Path, help="output folder (default: <first RUN_DIR>/compare)")
    cmp.set_defaults(func=cmd_compare)
    sub.add_parser("list", help="list the scenarios").set_defaults(func=cmd_list)
    from orchestration.validation.report import add_arguments
    add_arguments(sub.add_parser("validate", help="run the paper validation and write "
                                 "docs/validation.md")).set_defaults(func=cmd_validate)
    sub.add_parser("build", help="build the FMUs and the SSP package").set_defaults(func=cmd_build)
    ins = sub.add_parser("inspect", help="show the interface of an FMU or an SSP as a table")
    ins.add_argument("file", help="an .fmu or .ssp file")
    _allow_outside(ins)
    ins.set_defaults(func=cmd_inspect)
    add_montecarlo(sub)
    cc = sub.add_parser("check-contract", help="check that an FMU fits a component's socket before a swap")
    contract.add_arguments(cc)
    cc.set_defaults(func=contract.run)
    from orchestration.testbench import reference_traces
    from orchestration.testbench import runner as testbench
    tf = sub.add_parser("test-fmu", help="test an FMU for a socket: contract, open loop against a "
                                         "trace, closed-loop KPIs")
    testbench.add_arguments(tf)
    tf.set_defaults(func=testbench.run)
    tr = sub.add_parser("traces", help="record our components' reference traces of the scenarios "
                                       "(build/traces)")
    reference_traces.add_arguments(tr)
    tr.set_defaults(func=reference_traces.run)
    return ap


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except CosimError as err:
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head`: not an error
        sys.stdout = open(os.devnull, "w")
        return 0
    except OSError as err:  # e.g. --out names a file or a folder without write permission
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
