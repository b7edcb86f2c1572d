"""Cost of one plant communication step: `python benchmarks/plant_step.py [--steps 3000]`.

Prints µs per 0.1 s step for the model core (`PlantModel.step`, in-process: its Python code, and
with the compiled kernels plant_kernel.c and field_kernel.c, built here into a temporary
directory) and for Plant.fmu's doStep through fmpy (build it first: `python -m fmus.build Plant`;
it runs its kernels), at the default parameters
(IGRF degree 13, residual dipole and gravity gradient on, seed 001 tumbling) and a few variants.
Each figure is the median over --runs runs of the mean over --steps consecutive steps (after a
warm-up), so the environment grid's once-per-env_period work is averaged in. Two clocks:
wall time (`time.perf_counter`) and the process's CPU time (`time.process_time`), which is the
steadier of the two on a shared machine.

`--root DIR` and `--fmu FILE` time another source tree or FMU (e.g. an earlier commit unpacked
with `git archive`), for before/after comparisons in one session. `--parts` adds the CPU cost of
the step's parts at the defaults, each called alone (minimum over the runs: the parts are short
enough that the minimum is the undisturbed cost).
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
H = 0.1
VARIANTS = {
    "defaults (IGRF 13, env_period 1 s)": {},
    "env_period = 2 s": {"env_period": 2.0},
    "igrf_degree = 8": {"igrf_degree": 8},
    "field_model = 1 (dipole)": {"field_model": 1},
    "4 wheels torqued, viscous friction, aero": {"n_wheels": 4, "wheel_viscous": (1e-8,) * 4, "aero_on": True},
}


def _inputs(params: dict) -> dict:
    tau = (1e-5, -1e-5, 2e-5, -2e-5) if params.get("n_wheels") == 4 else (0.0,) * 4
    return {"tau_w_cmd": tau, "wheel_failed": (False,) * 4, "m_cmd_B": (0.01, 0.0, -0.02)}


def _timed(step, steps: int, runs: int):
    """(wall, cpu) µs per call: medians over runs of the mean over `steps` calls."""
    wall, cpu = [], []
    for _ in range(runs):
        w0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            step()
        wall.append((time.perf_counter() - w0) / steps * 1e6)
        cpu.append((time.process_time() - c0) / steps * 1e6)
    return statistics.median(wall), statistics.median(cpu)


def core_us(overrides: dict, steps: int, runs: int, kernel: bool):
    os.environ["ADCS_KERNELS"] = "on" if kernel else "off"
    from fmus.plant.interface import PLANT
    from fmus.plant.model import PlantModel
    params = {v.name: v.start for v in PLANT.of("parameter")}
    unknown = set(overrides) - set(params)
    if unknown:  # an older tree without a parameter
        return float("nan"), float("nan")
    inputs = _inputs(overrides)
    model = PlantModel({**params, **overrides}, 0.0, inputs)

    step_flat = getattr(model, "step_flat", model.step)  # what the FMU adapter calls

    def step():
        step_flat(model.t, H, inputs)
    for _ in range(20):
        step()
    return _timed(step, steps, runs)


def parts_us(runs: int) -> dict:
    """CPU µs per call of the step's parts at the defaults, after 20 steps (minimum of runs)."""
    from fmus.plant import dynamics as dyn
    from fmus.plant.interface import PLANT
    from fmus.plant.model import PlantModel
    params = {v.name: v.start for v in PLANT.of("parameter")}
    inputs = _inputs({})
    model = PlantModel(params, 0.0, inputs)
    for _ in range(20):
        model.step(model.t, H, inputs)
    grid, y, e, m_tot = model.grid, model.y, model.e, (0.02, -0.01, -0.015)
    tau = [1e-5, -1e-5, 2e-5][:model.n]
    env_mid, env_end = grid.env(1), grid.env(2)
    calls = {
        "one RK4 sub-step (dynamics.rk4)": lambda: dyn.rk4(y, model.dt, model.cfg, tau, m_tot, e, env_mid, env_end),
        "one interpolated stage environment (env)": lambda: grid.env(3),
        "all outputs (outputs)": model.outputs,
        "one environment grid point (_point)": lambda: grid._point(grid.k + 1, grid.p1.r, grid.p1.v),
        "IGRF field_I alone": lambda: grid.field.field_I(grid.p1.r, grid.jd0),
    }
    n = 2000
    return {name: min(_timed(call, n, 1)[1] for _ in range(runs)) for name, call in calls.items()}


def fmu_us(fmu_file: Path, overrides: dict, steps: int, runs: int):
    from fmu_harness import FmuRunner
    from test_plant_support import flat
    inputs = _inputs(overrides)
    try:
        fmu = FmuRunner(str(fmu_file), flat(overrides), inputs=flat(inputs))
    except Exception:  # noqa: BLE001 - an older FMU without a parameter
        return float("nan"), float("nan")
    with fmu:
        do_step, n = fmu.slave.doStep, 0

        def step():
            nonlocal n
            do_step(currentCommunicationPoint=n * H, communicationStepSize=H)
            n += 1
        for _ in range(20):
            step()
        return _timed(step, steps, runs)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000, help="steps per run")
    ap.add_argument("--runs", type=int, default=5, help="runs (the median is printed)")
    ap.add_argument("--root", type=Path, default=ROOT, help="source tree holding fmus/ (model core)")
    ap.add_argument("--fmu", type=Path, default=ROOT / "build" / "fmus" / "Plant.fmu")
    ap.add_argument("--no-fmu", action="store_true", help="model core only")
    ap.add_argument("--parts", action="store_true", help="also time the step's parts alone")
    args = ap.parse_args(argv)
    sys.path[:0] = [str(args.root), str(ROOT / "tests")]
    print(f"µs per {H} s communication step, wall / CPU ({args.runs} runs x {args.steps} steps; "
          f"core from {args.root}, FMU {args.fmu})")
    kernel_dir = tempfile.TemporaryDirectory(prefix="adcs_kernels_")
    try:  # a tree from before the kernels has no build_kernels: its core is Python only
        from fmus.native.loader import build_kernels
        build_kernels(args.root / "fmus" / "plant", Path(kernel_dir.name))
        os.environ["ADCS_KERNEL_DIR"] = kernel_dir.name
    except ImportError:
        pass
    print(f"{'case':44s} {'core, Python':>17s} {'core, kernel':>17s} {'fmpy doStep':>17s}")
    for name, overrides in VARIANTS.items():
        slow = core_us(overrides, args.steps, args.runs, kernel=False)
        fast = core_us(overrides, args.steps, args.runs, kernel=True)
        fmu = (float("nan"),) * 2 if args.no_fmu else fmu_us(args.fmu, overrides, args.steps, args.runs)
        print(f"{name:44s} " + "  ".join(f"{w:8.1f} /{c:6.1f}" for w, c in (slow, fast, fmu)))
    os.environ["ADCS_KERNELS"] = "off"  # the parts are the Python code's
    if args.parts:
        print(f"\nparts at the defaults, CPU µs per call (minimum of {args.runs} runs x 2000 calls)")
        for name, us in parts_us(args.runs).items():
            print(f"{name:44s} {us:8.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
