"""Memory of a run: `python benchmarks/memory.py [--engine fmi] [--orbits 10] [--peak-stop 18000]`.

1. Peak RSS of one run: conasat-nominal (18000 s, as `adcs-cosim run`, plots and report
   included) in a fresh Python process; its ru_maxrss. Target < 300 MB.
2. Flatness: conasat-nominal for --orbits orbits (the CONASAT orbit, a = R_E + 630 km,
   T = 2 pi sqrt(a^3 / mu) = 5839 s), RSS sampled from /proc/self/statm during the loop at
   10 %, 50 % and 100 % of the steps (the master's stop_when hook, every 100 steps), then
   after the KPIs in a fresh process. The recorder keeps the rows it writes (8 bytes a value)
   for the run's KPIs and report, so RSS grows by those; a leak per step (an FMI call that
   keeps a Python object, a log that grows) shows as growth beyond them from 10 % to 100 %.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from orchestration.ssp.package import SSP_FILE  # noqa: E402

MU, R_E, ALTITUDE = 3.986004418e14, 6378137.0, 630e3   # the CONASAT set (Carrara et al.)
PERIOD = 2.0 * math.pi * math.sqrt((R_E + ALTITUDE) ** 3 / MU)
_PAGE = os.sysconf("SC_PAGE_SIZE")


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * _PAGE / 2**20


def child(engine: str, stop: float, out: str, plots: bool, ssp: str) -> dict:
    """One run in this (fresh) process: RSS at 10/50/100 % of the loop, after, and the peak."""
    import resource

    from orchestration.api import run_scenario
    n_steps = round(stop / 0.1)
    marks, samples = [0.1, 0.5, 1.0], {}

    def sample(master):
        while marks and master.steps_done >= marks[0] * n_steps - 1e-9:
            mark = f"{round(100 * marks.pop(0))} %"
            samples[mark] = rss_mb()
            samples["rows " + mark] = master.recorder.rows * len(master.recorder.types) * 8 / 2**20
        return False

    samples["before"] = rss_mb()
    r = run_scenario("conasat-nominal", stop_time=stop, engine=engine, out_dir=out, plots=plots,
                     ssp=Path(ssp), stop_when=sample)
    samples.setdefault("100 %", rss_mb())  # the last hook call may fall before the last step
    samples.setdefault("rows 100 %", len(r.signals) * len(r.signals.dtype) * 8 / 2**20)
    samples["after KPIs" + (", plots" if plots else "")] = rss_mb()
    samples["peak"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    samples["wall_s"] = r.summary["timing"]["wall_s"]
    return samples


def in_fresh_process(engine: str, stop: float, plots: bool, ssp: Path = SSP_FILE) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, __file__, "--child", engine, str(stop), tmp, str(int(plots)), str(ssp)]
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main(argv=None) -> int:
    if argv is None and len(sys.argv) > 1 and sys.argv[1] == "--child":
        engine, stop, out, plots, ssp = sys.argv[2:7]
        print(json.dumps(child(engine, float(stop), out, plots == "1", ssp)))
        return 0
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", choices=("fmi", "inprocess"), default="fmi")
    ap.add_argument("--orbits", type=float, default=10.0)
    ap.add_argument("--peak-stop", type=float, default=18000.0)
    ap.add_argument("--ssp", type=Path, default=SSP_FILE)
    args = ap.parse_args(argv)
    peak = in_fresh_process(args.engine, args.peak_stop, plots=True, ssp=args.ssp)
    print(f"1. peak RSS, conasat-nominal {args.peak_stop:g} s with plots and report, engine "
          f"{args.engine}: {peak['peak']:.0f} MB (target < 300 MB)")
    stop = round(args.orbits * PERIOD)
    flat = in_fresh_process(args.engine, float(stop), plots=False, ssp=args.ssp)
    print(f"2. RSS over {args.orbits:g} orbits ({stop} s, {round(stop / 0.1)} steps, orbit {PERIOD:.0f} s), "
          f"engine {args.engine}, loop {flat['wall_s']:.0f} s wall:")
    for k in ("before", "10 %", "50 %", "100 %", "after KPIs", "peak"):
        print(f"   {k:12s}{flat[k]:8.1f} MB")
    growth = flat["100 %"] - flat["10 %"]
    rows = flat["rows 100 %"] - flat["rows 10 %"]
    per_step = (growth - rows) * 2**20 / (0.9 * stop / 0.1)
    print(f"   growth 10 % -> 100 %: {growth:+.1f} MB, of which the recorded rows {rows:.1f} MB; beyond them "
          f"{growth - rows:+.1f} MB ({per_step:+.1f} bytes per step)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
