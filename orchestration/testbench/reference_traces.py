"""Reference socket traces of our own components for the standard scenarios, the references
`adcs-cosim test-fmu COMPONENT FILE.fmu --scenario NAME` compares a candidate with.

    adcs-cosim traces [SCENARIO ...] [--stop T]      (make traces)

records build/traces/<scenario>/trace_<component>.parquet for plant, sensors and adcs_fsw in one
run through FMI per scenario (every scenario in scenarios/ by default), over the first
TRACE_STOP s of each (the whole run when it is shorter), next to that run's signals.csv and
summary.json. A trace is recorded again when it is missing or was made from another SSP
than build/ssp's (reference_trace).
"""
from __future__ import annotations

from pathlib import Path

from orchestration.engine.socket_trace import file_name, read_meta, sha256
from orchestration.paths import ROOT
from orchestration.scenario.definition import load_scenario, scenario_paths
from orchestration.ssp.package import SSP_FILE

TRACE_DIR = ROOT / "build" / "traces"
TRACE_STOP = 300.0   # s: enough samples for the noise statistics (300 GNSS fixes), seconds to make
COMPONENTS = ("plant", "sensors", "adcs_fsw")


def trace_path(scenario: str, component: str, root: Path = TRACE_DIR) -> Path:
    return Path(root) / scenario / file_name(component)


def make_traces(scenarios=None, stop: float = TRACE_STOP, root: Path = TRACE_DIR,
                ssp: Path = SSP_FILE) -> list[Path]:
    from orchestration.api import run_scenario
    paths = []
    for name in scenarios or list(scenario_paths()):
        sc = load_scenario(name)
        run_scenario(sc, stop_time=min(stop, sc.stop_time), out_dir=Path(root) / sc.name, ssp=ssp,
                     plots=False, record_sockets=COMPONENTS)
        paths += [trace_path(sc.name, c, root) for c in COMPONENTS]
    return paths


def reference_trace(scenario: str, component: str, root: Path = TRACE_DIR, ssp: Path = SSP_FILE) -> Path:
    """The reference trace, recorded first when it is missing or stale."""
    path = trace_path(scenario, component, root)
    if not path.exists() or read_meta(path).get("ssp_sha256") != sha256(ssp):
        make_traces([scenario], root=root, ssp=ssp)
    return path


def add_arguments(ap) -> None:
    ap.add_argument("scenarios", nargs="*", metavar="SCENARIO",
                    help="scenario names (default: every scenario in scenarios/)")
    ap.add_argument("--stop", type=float, default=TRACE_STOP,
                    help=f"length of each trace in s (default {TRACE_STOP:g}, or the scenario's if shorter)")
    ap.add_argument("--out", type=Path, default=TRACE_DIR, help="folder (default build/traces)")
    ap.add_argument("--ssp", type=Path, default=SSP_FILE, help="the SSP archive (default build/ssp/CubeSatADCS.ssp)")


def run(args) -> int:
    for path in make_traces(args.scenarios or None, args.stop, args.out, args.ssp):
        print(path)
    return 0
