"""FMI overhead per communication step: `python benchmarks/fmi_overhead.py [--stop 1800]
[--repeat 5] [--profile]`.

The same run of conasat-nominal (0.1 s step, the three FMUs every step) alternates between
the two engines of orchestration.master in this one process: "fmi" (the FMUs' binaries
through fmpy) and "inprocess" (the FMUs' own Python slaves called directly, bit-identical
results). Both share the master's loop, buses and recording and the FMUs' adapter and model
code, so (fmi - inprocess) / steps is what FMI adds per step: fmpy's call wrappers, ctypes,
our native loader and pythonfmu's C++ marshalling (Python lists built and parsed per call).
Pairs alternate which engine goes first; medians over the pairs are printed, in wall time
and in CPU time (the robust one when the machine is loaded). Target: <= 50 us/step.

--profile: one cProfile run per engine, with the cost (own time) grouped by where it is
spent: each FMU's model core, each FMU's adapter (fmus/common/fmi.py), the in-process
binding, fmpy plus everything below it in C, the master, the recorder, the rest (set-up,
KPIs, files). Built-ins are charged to their callers in proportion. The profiler's clock is
this process's CPU time (a wall clock charges other processes' time slices to whatever
function was running); cProfile inflates Python-heavy code more than C calls.
"""
from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from orchestration.api import run_scenario  # noqa: E402
from orchestration.ssp_package import SSP_FILE  # noqa: E402

ENGINES = ("fmi", "inprocess")


def timed(engine: str, stop: float, ssp: Path, out: Path) -> dict:
    """The master's timing of one run (its loop only: set-up, KPIs and files excluded)."""
    r = run_scenario("conasat-nominal", stop_time=stop, plots=False, ssp=ssp, engine=engine,
                     out_dir=out / engine)
    return r.summary["timing"]


def overhead(stop: float, repeat: int, ssp: Path) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        for e in ENGINES:  # warm-up: imports, first-call caches
            timed(e, 10.0, ssp, Path(tmp))
        rows = {e: [] for e in ENGINES}
        for k in range(repeat):
            for e in (ENGINES if k % 2 == 0 else ENGINES[::-1]):
                rows[e].append(timed(e, stop, ssp, Path(tmp)))
                t = rows[e][-1]
                print(f"  pair {k + 1} {e:9s} {1e6 * t['wall_s'] / t['steps']:7.1f} us/step wall "
                      f"{1e6 * t['cpu_s'] / t['steps']:7.1f} us/step cpu", flush=True)
    steps = rows["fmi"][0]["steps"]
    out = {"steps": steps}
    for clock in ("wall_s", "cpu_s"):
        per = {e: [1e6 * t[clock] / steps for t in rows[e]] for e in ENGINES}
        out[clock] = {e: statistics.median(v) for e, v in per.items()}
        out[clock]["overhead"] = statistics.median(f - i for f, i in zip(per["fmi"], per["inprocess"]))
    for e in ENGINES:
        out[e] = {k: statistics.median(t[k] for t in rows[e]) for k in ("exchange_us", "master_overhead_us")}
        out[e]["do_step_us"] = {c: statistics.median(t["do_step_us"][c] for t in rows[e])
                                for c in rows[e][0]["do_step_us"]}
    return out


# ---------------------------------------------------------------------------- profile
def category(filename: str) -> str | None:
    f = filename.replace("\\", "/")
    for key, comp in (("adcs_plant_", "plant"), ("adcs_sensors_", "sensors"), ("adcs_adcsfsw_", "fsw")):
        if key in f:
            return f"{comp} adapter (common/fmi.py)" if f.endswith("common/fmi.py") else f"{comp} model core"
    for key, name in (("orchestration/inprocess.py", "in-process binding"),
                      ("orchestration/master.py", "master loop and exchange"),
                      ("orchestration/recorder.py", "recorder"),
                      ("/fmpy/", "fmpy + C below it (ctypes, loader, pythonfmu)"),
                      ("/pythonfmu/", "pythonfmu Python side")):
        if key in f:
            return name
    return None if filename == "~" else "other (set-up, KPIs, files)"


def grouped(stats: pstats.Stats) -> dict[str, float]:
    """Own time per category; a built-in's time goes to its callers' categories."""
    raw = stats.stats
    cost: dict[str, float] = {}

    def charge(func, tt, depth=0):
        cat = category(func[0])
        if cat is not None or depth > 5:
            cat = cat or "other (set-up, KPIs, files)"
            cost[cat] = cost.get(cat, 0.0) + tt
            return
        callers = raw[func][4]
        total = sum(v[2] for v in callers.values()) or 1.0
        for caller, v in callers.items():
            charge(caller, tt * v[2] / total, depth + 1)

    for func, (_, _, tt, _, _) in raw.items():
        charge(func, tt)
    return cost


def profile(stop: float, ssp: Path, top: int):
    with tempfile.TemporaryDirectory() as tmp:
        for e in ENGINES:
            timed(e, 10.0, ssp, Path(tmp))
            prof = cProfile.Profile(time.process_time)
            prof.enable()
            t = timed(e, stop, ssp, Path(tmp))
            prof.disable()
            stats = pstats.Stats(prof)
            steps = t["steps"]
            print(f"\n== profile, engine {e}: {steps} steps, own CPU time per step (cProfile on) ==")
            for cat, s in sorted(grouped(stats).items(), key=lambda kv: -kv[1]):
                print(f"  {1e6 * s / steps:8.1f} us  {cat}")
            print(f"  top {top} functions by own time:")
            rows = sorted(stats.stats.items(), key=lambda kv: -kv[1][2])[:top]
            for (fname, line, func), (_, nc, tt, ct, _) in rows:
                short = fname.split("/resources/")[-1] if "/resources/" in fname else fname.split("/site-packages/")[-1]
                print(f"  {1e6 * tt / steps:8.1f} us {nc / steps:6.1f} calls  {short}:{line}({func})")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=1800.0, help="simulated seconds per run (default 1800)")
    ap.add_argument("--repeat", type=int, default=5, help="pairs of runs (default 5)")
    ap.add_argument("--ssp", type=Path, default=SSP_FILE)
    ap.add_argument("--profile", action="store_true", help="profile one run per engine instead")
    ap.add_argument("--top", type=int, default=25)
    args = ap.parse_args(argv)
    if args.profile:
        profile(args.stop, args.ssp, args.top)
        return 0
    r = overhead(args.stop, args.repeat, args.ssp)
    print(f"\nconasat-nominal, {r['steps']} steps of 0.1 s, medians of {args.repeat} alternating pairs")
    print(f"{'':28s}{'fmi':>10s}{'inprocess':>11s}{'fmi - inproc':>14s}")
    for clock, label in (("wall_s", "wall us/step"), ("cpu_s", "cpu us/step")):
        c = r[clock]
        print(f"{label:28s}{c['fmi']:10.1f}{c['inprocess']:11.1f}{c['overhead']:14.1f}")
    for e in ENGINES:
        d = r[e]
        print(f"{e}: doStep " + ", ".join(f"{c} {v:.1f}" for c, v in d["do_step_us"].items()) +
              f"; get/set {d['exchange_us']:.1f}; master {d['master_overhead_us']:.1f} us/step (wall)")
    verdict = "met" if r["cpu_s"]["overhead"] <= 50.0 else "missed"
    print(f"FMI overhead {r['cpu_s']['overhead']:.1f} us/step (cpu), target <= 50: {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
