"""What the FMI layer and the loop cost per communication step: `python benchmarks/fmi_overhead.py
[--stop 1800] [--repeat 5]`.

The same run of conasat-nominal (0.1 s step, the three FMUs every step) rotates between three
variants in this one process, all giving the same bits:
  inprocess         engine "inprocess": the C loop over the model cores' adcs_* functions;
  fmi               engine "fmi": the C loop over the FMUs' fmi2 functions, loaded by fmpy;
  fmi-python-loop   engine "fmi" held to the master's Python loop (what runs without a C
                    compiler: orchestration/engine/master.py).
So fmi - inprocess is what the FMI layer (fmi2.c's translation, fmpy's loading) adds per step,
and fmi-python-loop - fmi what the C loop saves. The variant that goes first rotates; medians
over the rounds, in CPU time (the robust one when the machine is loaded) and wall time.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from orchestration.api import run_scenario  # noqa: E402
from orchestration.engine import loop  # noqa: E402

VARIANTS = ("inprocess", "fmi", "fmi-python-loop")


def timed(variant: str, stop: float, out: Path) -> dict:
    """The master's timing of one run (its loop only: set-up, KPIs and files excluded)."""
    lib = loop._library()
    if variant == "fmi-python-loop":
        loop._LIB = None
    try:
        r = run_scenario("conasat-nominal", stop_time=stop, plots=False, progress=False,
                         engine="inprocess" if variant == "inprocess" else "fmi", out_dir=out / variant)
    finally:
        loop._LIB = lib
    t = r.summary["timing"]
    assert t["loop"] == ("python" if variant == "fmi-python-loop" else "c")
    return t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=1800.0)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    steps = round(args.stop / 0.1)
    rows = {v: [] for v in VARIANTS}
    with tempfile.TemporaryDirectory() as tmp:
        for v in VARIANTS:   # warm-up
            timed(v, 10.0, Path(tmp))
        for k in range(args.repeat):
            order = VARIANTS[k % 3:] + VARIANTS[:k % 3]
            for v in order:
                rows[v].append(timed(v, args.stop, Path(tmp)))
    med = {v: (1e6 * statistics.median(t["cpu_s"] for t in ts) / steps,
               1e6 * statistics.median(t["wall_s"] for t in ts) / steps) for v, ts in rows.items()}
    print(f"conasat-nominal {args.stop:g} s, {steps} steps, medians of {args.repeat} (us per step)")
    print(f"{'':17s}{'cpu':>8s}{'wall':>8s}   doStep per component (wall, measured in the loop)")
    for v, (cpu, wall) in med.items():
        ds = {n: statistics.median(t["do_step_us"][n] for t in rows[v]) for n in rows[v][0]["do_step_us"]}
        print(f"{v:17s}{cpu:8.2f}{wall:8.2f}   " + ", ".join(f"{n} {x:.2f}" for n, x in ds.items()))
    print(f"FMI layer (fmi - inprocess): {med['fmi'][0] - med['inprocess'][0]:+.2f} us/step cpu")
    print(f"the C loop saves (fmi-python-loop - fmi): {med['fmi-python-loop'][0] - med['fmi'][0]:+.2f} us/step cpu")
    return 0


if __name__ == "__main__":
    sys.exit(main())
