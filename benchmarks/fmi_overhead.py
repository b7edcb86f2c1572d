"""FMI overhead per communication step: `python benchmarks/fmi_overhead.py [--stop 1800]
[--repeat 5] [--profile]`.

The same run of conasat-nominal (0.1 s step, the three FMUs every step) rotates between three
variants in this one process: "fmi" (the FMUs' binaries through fmpy, the master's loop),
"inprocess" (engine "inprocess" as it runs: the sweep in C over the models' compiled steps,
orchestration/fused.py) and "inprocess-master" (engine "inprocess" held to the master's
Python loop, the FMUs' own Python slaves called directly). All give the same bits. So
  fmi - inprocess          what a run through FMI costs per step against the fast path (the
                           target, <= 50 us/step: the FMI calls, the adapters, the Python loop);
  fmi - inprocess-master   what the FMI layer itself adds when both share the master's loop,
                           buses and recording and the adapters' code: fmpy's call wrappers,
                           ctypes, our native loader and pythonfmu's C++ marshalling.
The variant that goes first rotates; medians over the rounds are printed, in wall time and in
CPU time (the robust one when the machine is loaded).

--profile: one cProfile run per variant, with the cost (own time) grouped by where it is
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

from orchestration import fused  # noqa: E402
from orchestration.api import run_scenario  # noqa: E402
from orchestration.ssp_package import SSP_FILE  # noqa: E402

VARIANTS = ("fmi", "inprocess", "inprocess-master")
_FOR_MASTER = fused.FusedLoop.for_master


def timed(variant: str, stop: float, ssp: Path, out: Path) -> dict:
    """The master's timing of one run (its loop only: set-up, KPIs and files excluded)."""
    engine = "fmi" if variant == "fmi" else "inprocess"
    fused.FusedLoop.for_master = (lambda master: None) if variant == "inprocess-master" else _FOR_MASTER
    try:
        r = run_scenario("conasat-nominal", stop_time=stop, plots=False, ssp=ssp, engine=engine,
                         out_dir=out / variant)
    finally:
        fused.FusedLoop.for_master = _FOR_MASTER
    return r.summary["timing"]


def overhead(stop: float, repeat: int, ssp: Path) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        for v in VARIANTS:  # warm-up: imports, first-call caches
            timed(v, 10.0, ssp, Path(tmp))
        rows = {v: [] for v in VARIANTS}
        for k in range(repeat):
            for v in VARIANTS[k % 3:] + VARIANTS[:k % 3]:
                rows[v].append(timed(v, stop, ssp, Path(tmp)))
                t = rows[v][-1]
                print(f"  round {k + 1} {v:16s} {1e6 * t['wall_s'] / t['steps']:7.1f} us/step wall "
                      f"{1e6 * t['cpu_s'] / t['steps']:7.1f} us/step cpu", flush=True)
    steps = rows["fmi"][0]["steps"]
    out = {"steps": steps}
    for clock in ("wall_s", "cpu_s"):
        per = {v: [1e6 * t[clock] / steps for t in rows[v]] for v in VARIANTS}
        out[clock] = {v: statistics.median(x) for v, x in per.items()}
        out[clock]["overhead"] = statistics.median(f - i for f, i in zip(per["fmi"], per["inprocess"]))
        out[clock]["layer"] = statistics.median(f - i for f, i in zip(per["fmi"], per["inprocess-master"]))
    for v in ("fmi", "inprocess-master"):
        out[v] = {k: statistics.median(t[k] for t in rows[v]) for k in ("exchange_us", "master_overhead_us")}
        out[v]["do_step_us"] = {c: statistics.median(t["do_step_us"][c] for t in rows[v])
                                for c in rows[v][0]["do_step_us"]}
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
        for e in VARIANTS:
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
    print(f"\nconasat-nominal, {r['steps']} steps of 0.1 s, medians of {args.repeat} rounds")
    print(f"{'':14s}" + "".join(f"{v:>18s}" for v in VARIANTS) + f"{'fmi - inprocess':>17s}{'fmi - in.-master':>18s}")
    for clock, label in (("wall_s", "wall us/step"), ("cpu_s", "cpu us/step")):
        c = r[clock]
        print(f"{label:14s}" + "".join(f"{c[v]:18.1f}" for v in VARIANTS) + f"{c['overhead']:17.1f}{c['layer']:18.1f}")
    for v in ("fmi", "inprocess-master"):
        d = r[v]
        print(f"{v}: doStep " + ", ".join(f"{c} {x:.1f}" for c, x in d["do_step_us"].items()) +
              f"; get/set {d['exchange_us']:.1f}; master {d['master_overhead_us']:.1f} us/step (wall)")
    verdict = "met" if r["cpu_s"]["overhead"] <= 50.0 else "missed"
    print(f"FMI overhead {r['cpu_s']['overhead']:.1f} us/step (cpu) against engine inprocess, target <= 50: "
          f"{verdict}; the FMI layer alone {r['cpu_s']['layer']:.1f} us/step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
