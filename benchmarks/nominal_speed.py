"""The README's main job, the way the command line runs it, side by side with Basilisk:
`python benchmarks/nominal_speed.py [--stop 18000] [--repeat 3] [--no-basilisk]`.

Contenders, each a child process (the whole command: start-up, set-up, run, KPIs, files):
  fmi        adcs-cosim run conasat-nominal --no-plots (the command line's default engine)
  inprocess  the same with --engine inprocess
  basilisk   benchmarks/basilisk_nominal.py --record OUT: Basilisk's configuration of the same
             spacecraft, with its recorders of comparable signals at 1 s written to a CSV
conasat-nominal: 18000 s (5 h, about 3 orbits) at a 0.1 s communication step, every component
every step, 64 signals recorded every second. The contenders alternate within each repeat (the
one that goes first alternates), so a load from elsewhere hits all alike; medians over the
repeats. Two figures each: the whole command (wall time, and the child's CPU time from its
rusage), and the simulation loop alone (CPU time: ours from summary.json, Basilisk's
ExecuteSimulation as its script prints it).
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CONTENDERS = ("fmi", "inprocess", "basilisk")


def _child(cmd: list[str]) -> tuple[float, float, str]:
    """(wall s, CPU s of the child, its stdout)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - w0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed: {p.stderr[-2000:]}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), p.stdout


def run(name: str, stop: float, out: Path) -> dict:
    if name == "basilisk":
        wall, cpu, text = _child([sys.executable, str(HERE / "basilisk_nominal.py"), "--stop", str(stop),
                                  "--record", str(out / "basilisk.csv")])
        loop = json.loads(text.splitlines()[-1])["cpu_s"]
    else:
        wall, cpu, _ = _child([sys.executable, "-m", "orchestration.cli", "run", "conasat-nominal", "--stop",
                               str(stop), "--no-plots", "--quiet", "--engine", name, "--out", str(out / name)])
        loop = json.loads((out / name / "summary.json").read_text())["timing"]["cpu_s"]
    return {"wall": wall, "cpu": cpu, "loop": loop}


def measure(stop: float, repeat: int, names) -> dict[str, list[dict]]:
    rows: dict[str, list] = {n: [] for n in names}
    with tempfile.TemporaryDirectory() as tmp:
        for n in names:    # warm-up: the C loop's build, the OS's file cache
            run(n, 10.0, Path(tmp))
        for k in range(repeat):
            for n in (names if k % 2 == 0 else names[::-1]):
                r = run(n, stop, Path(tmp))
                rows[n].append(r)
                print(f"  repeat {k + 1} {n:9s} command {r['wall']:7.2f} s wall {r['cpu']:7.2f} s cpu, "
                      f"loop {r['loop']:7.2f} s cpu", flush=True)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=18000.0, help="simulated seconds (default 18000)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each (default 3)")
    ap.add_argument("--no-basilisk", action="store_true", help="skip Basilisk")
    args = ap.parse_args(argv)
    names = CONTENDERS[:2] if args.no_basilisk else CONTENDERS
    rows = measure(args.stop, args.repeat, names)
    steps = round(args.stop / 0.1)
    med = {n: {k: statistics.median(r[k] for r in rs) for k in ("wall", "cpu", "loop")} for n, rs in rows.items()}
    print(f"\nconasat-nominal, {args.stop:g} s simulated, {steps} steps of 0.1 s, medians of {args.repeat}; "
          f"load average {os.getloadavg()[0]:.1f}")
    print(f"{'':11s}{'command s':>11s}{'cpu s':>8s}{'RTF':>8s}{'loop cpu s':>12s}{'RTF':>8s}{'us/step':>9s}")
    for n, m in med.items():
        print(f"{n:11s}{m['wall']:11.2f}{m['cpu']:8.2f}{args.stop / m['wall']:8.0f}{m['loop']:12.2f}"
              f"{args.stop / m['loop']:8.0f}{1e6 * m['loop'] / steps:9.2f}")
    if "basilisk" in med:
        b = med["basilisk"]
        for n in CONTENDERS[:2]:
            print(f"{n} speed / Basilisk's: command {b['wall'] / med[n]['wall']:.2f}x (wall), "
                  f"{b['cpu'] / med[n]['cpu']:.2f}x (cpu); loop {b['loop'] / med[n]['loop']:.2f}x (cpu)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
