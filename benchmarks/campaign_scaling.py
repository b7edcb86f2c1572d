"""Campaign throughput with 2 Dask workers against 1 (target: >= 1.8x).

    .venv/bin/python benchmarks/campaign_scaling.py [--runs 16] [--cost 0.5] [--real] [--real-stop 100]

Fake: every run burns a fixed CPU cost (a pure-Python loop calibrated to --cost seconds), so
the ideal speed-up is exactly the number of workers. Real (--real): goliat-case1 with the
Goliat dispersions (Dumitriu and Secară) of docs/montecarlo.md, stopped at --real-stop s. Each
configuration gets its LocalCluster, whose workers import the orchestrator before the clock starts
(the one-off import, ~2 s per worker, is not throughput); the time is run_campaign's wall time,
client-side draws, ledger and table included, report excluded. 1 and 2 workers alternate --repeat
times and the medians are compared, so a load from elsewhere on the machine hits both alike.
--cost 0 measures the engine's own overhead per run.
"""
from __future__ import annotations

import argparse
import functools
import statistics
import tempfile
import time
from pathlib import Path

from orchestration.campaign import montecarlo as mc

FAKE_TABLE = {"seed": 1, "dispersions": {"rate": {"kind": "rate", "magnitude": {"uniform": [0.0, 3.0]}},
                                         "attitude": {"kind": "uniform_so3"}}}
REAL_TABLE = {"seed": 1, "dispersions": {
    "attitude": {"kind": "uniform_so3"},
    "rate": {"kind": "rate", "magnitude": {"uniform": [0.0, 0.5]}},
    "inertia": {"kind": "scale", "target": "plant.J_B", "factor": {"normal": [1.0, 0.03]}},
    "seed": {"kind": "seed"}}}


def burn(n: int) -> float:
    x = 0.0
    for i in range(n):
        x += (i % 7) * 0.5
    return x


def calibrate(seconds: float) -> int:
    n = 200_000
    t0 = time.perf_counter()
    burn(n)
    return int(n * seconds / (time.perf_counter() - t0))


def fake_run(scenario, overrides, out_dir, *, stop_time=None, iterations=0):
    burn(iterations)
    return {"pointing": {"final_deg": sum(abs(w) for w in overrides["plant.w0_BI_B_rpm"])}}


def _warm():
    import orchestration.api  # noqa: F401 - the one-off import of fmpy, numpy, the orchestrator
    return True


def measure(runs: int, run_fn, scenario, table, stop_time, repeat: int) -> tuple[float, float]:
    """(runs/s with 1 worker, runs/s with 2), medians of `repeat` alternating measurements
    (alternating evens out the load of anything else running on the machine)."""
    from distributed import Client, LocalCluster
    times = {1: [], 2: []}
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                      scheduler_kwargs={"allowed_failures": 0}) as c1, Client(c1) as one, \
            LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                         scheduler_kwargs={"allowed_failures": 0}) as c2, Client(c2) as two:
        for client in (one, two):
            client.run(_warm)
        for _ in range(repeat):
            for n, client in ((1, one), (2, two)):
                with tempfile.TemporaryDirectory() as tmp:
                    t0 = time.perf_counter()
                    result = mc.run_campaign(scenario, runs, out_dir=Path(tmp), client=client, run_fn=run_fn,
                                             table=table, stop_time=stop_time, progress=False, report=False)
                    times[n].append(time.perf_counter() - t0)
                failed = [k for k, r in result.records.items() if r["status"] != "ok"]
                if failed:
                    raise SystemExit(f"runs {failed} failed: {result.records[failed[0]]['error']}")
    return runs / statistics.median(times[1]), runs / statistics.median(times[2])


def report(label: str, one: float, two: float):
    print(f"{label}: 1 worker {one:.3f} runs/s, 2 workers {two:.3f} runs/s, speed-up {two / one:.2f}x")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--cost", type=float, default=0.5, help="CPU seconds per fake run")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--real", action="store_true", help="also a real goliat-case1 campaign")
    ap.add_argument("--real-runs", type=int, default=8)
    ap.add_argument("--real-stop", type=float, default=100.0)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        scenario = Path(tmp) / "fake.toml"
        scenario.write_text('name = "fake"\nparameter_set = "CONASAT"\nstop_time = 1.0\n')
        run_fn = functools.partial(fake_run, iterations=calibrate(args.cost))
        report(f"fake, {args.runs} runs of {args.cost:g} s CPU",
               *measure(args.runs, run_fn, scenario, FAKE_TABLE, None, args.repeat))
    if args.real:
        report(f"goliat-case1, {args.real_runs} runs of {args.real_stop:g} s simulated",
               *measure(args.real_runs, mc.run_one, "goliat-case1", REAL_TABLE, args.real_stop, args.repeat))


if __name__ == "__main__":
    main()
