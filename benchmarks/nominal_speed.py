"""Real-time factor of conasat-nominal through FMI, in-process, and Basilisk side by side:
`python benchmarks/nominal_speed.py [--stop 18000] [--repeat 3] [--no-basilisk]`.

conasat-nominal: 18000 s (5 h, about 3 orbits) at a 0.1 s communication step, sensors and
flight software at 10 Hz (every step), recorded at 1 s, through orchestration.api.run_scenario
(no plots) with engine "fmi" and "inprocess". The time is the master's loop (recording
included; set-up, KPIs and files excluded). Basilisk: benchmarks/basilisk_nominal.py's
configuration (Basilisk's own C++ modules at 0.1 s), ExecuteSimulation only. The three
alternate within each repeat (the engine that goes first alternates), so a load from
elsewhere on the machine hits all alike; medians over the repeats are printed, in wall time
and in this process's CPU time (the robust one on a loaded machine).
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from orchestration.api import run_scenario  # noqa: E402
from orchestration.ssp_package import SSP_FILE  # noqa: E402

ENGINES = ("fmi", "inprocess")


def run_engine(engine: str, stop: float, ssp: Path, out: Path) -> tuple[float, float]:
    t = run_scenario("conasat-nominal", stop_time=stop, plots=False, ssp=ssp, engine=engine,
                     out_dir=out / engine).summary["timing"]
    return t["wall_s"], t["cpu_s"]


def run_basilisk(stop: float) -> tuple[float, float]:
    from basilisk_nominal import build  # benchmarks/basilisk_nominal.py (needs `bsk`)
    sim, _ = build(stop)
    w0, c0 = time.perf_counter(), time.process_time()
    sim.ExecuteSimulation()
    return time.perf_counter() - w0, time.process_time() - c0


def measure(stop: float, repeat: int, ssp: Path, basilisk: bool) -> dict[str, list[tuple[float, float]]]:
    names = [*ENGINES, *(["basilisk"] if basilisk else [])]
    rows: dict[str, list] = {n: [] for n in names}
    with tempfile.TemporaryDirectory() as tmp:
        for e in ENGINES:  # warm-up: imports and first-call caches
            run_engine(e, 10.0, ssp, Path(tmp))
        if basilisk:
            run_basilisk(10.0)
        for k in range(repeat):
            for n in (names if k % 2 == 0 else names[::-1]):
                wall, cpu = run_basilisk(stop) if n == "basilisk" else run_engine(n, stop, ssp, Path(tmp))
                rows[n].append((wall, cpu))
                print(f"  repeat {k + 1} {n:9s} {wall:8.2f} s wall {cpu:8.2f} s cpu "
                      f"({stop / wall:6.0f}x real time)", flush=True)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=18000.0, help="simulated seconds (default 18000)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each (default 3)")
    ap.add_argument("--ssp", type=Path, default=SSP_FILE)
    ap.add_argument("--no-basilisk", action="store_true", help="skip Basilisk")
    args = ap.parse_args(argv)
    rows = measure(args.stop, args.repeat, args.ssp, not args.no_basilisk)
    steps = round(args.stop / 0.1)
    med = {n: (statistics.median(w for w, _ in r), statistics.median(c for _, c in r)) for n, r in rows.items()}
    print(f"\nconasat-nominal, {args.stop:g} s simulated, {steps} steps of 0.1 s, medians of {args.repeat}")
    print(f"{'':11s}{'wall s':>9s}{'cpu s':>9s}{'RTF wall':>10s}{'RTF cpu':>9s}{'us/step cpu':>13s}")
    for n, (w, c) in med.items():
        print(f"{n:11s}{w:9.2f}{c:9.2f}{args.stop / w:10.0f}{args.stop / c:9.0f}{1e6 * c / steps:13.1f}")
    if "basilisk" in med:
        for e in ENGINES:
            print(f"{e} / basilisk: {med[e][0] / med['basilisk'][0]:.1f}x the wall time, "
                  f"{med[e][1] / med['basilisk'][1]:.1f}x the cpu time")
    return 0


if __name__ == "__main__":
    sys.exit(main())
