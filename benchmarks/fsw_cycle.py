"""Cost of one flight-software cycle: `python benchmarks/fsw_cycle.py [--rounds 5]`.

Records the FSW's inputs over the first 600 s of conasat-nominal (NOMINAL: MEKF, TRIAD, PID,
dumping) and 900 s of conasat-acquisition (detumbling: TRIAD, FD rate, magnetic laws) from the
model cores in closed loop (the Python FSW in it), then replays them into fresh FSW cores and
prints the CPU µs per cycle (`time.process_time`; median over the rounds, the variants
alternating within each, after a warm-up round) of:
  python      step_flat without the kernel (ADCS_KERNELS=off);
  pieces      step with the kernel: the Python cycle, its orbit, estimation and NOMINAL control
              in the kernel's pieces (what the kernel did before fsw_step);
  fsw_step    step_flat with the kernel: whole doSteps in fsw_step where it may run them.
The kernels are built into a temporary directory.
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
sys.path.insert(0, str(ROOT))

from fmus.native.loader import build_kernels  # noqa: E402
from orchestration.parameter_sets import core_values  # noqa: E402

H = 0.1
SCENARIOS = {   # plant and FSW parameters of the scenarios' files, recorded span
    "NOMINAL": ({"att0_frame": 0, "att0_euler_seq": 123, "att0_euler_deg": (60.0, 30.0, 40.0),
                 "w0_BI_B_rpm": (0.6, 0.3, 0.9)}, {"mode_initial": 2}, 600.0),
    "ACQUISITION": ({"att0_frame": 0, "att0_euler_seq": 123, "att0_euler_deg": (60.0, 30.0, 40.0),
                     "w0_BI_B_rpm": (2.886751345948129, -2.886751345948129, 2.886751345948129)},
                    {"mode_initial": 1}, 900.0),
}
VARIANTS = {"python": ("off", "step_flat"), "pieces": ("on", "step"), "fsw_step": ("on", "step_flat")}


def record(plant_over, fsw_over, stop):
    """(FSW parameters, initial inputs, [(t, h, inputs)]) of a closed-loop run."""
    from fmus.adcs_fsw.interface import ADCS_FSW
    from fmus.adcs_fsw.model import FswModel
    from fmus.plant.interface import PLANT
    from fmus.plant.model import PlantModel
    from fmus.sensors.interface import SENSORS
    from fmus.sensors.model import SensorsModel
    pin = core_values(PLANT, "input")
    plant = PlantModel(core_values(PLANT, "parameter", plant_over), 0.0, pin)
    truth, sin_ = plant.outputs(), core_values(SENSORS, "input")
    sin_.update({k: v for k, v in truth.items() if k in sin_})
    sensors = SensorsModel(core_values(SENSORS, "parameter"), 0.0, sin_)
    fin = core_values(ADCS_FSW, "input")
    fin.update({k: v for k, v in sensors.outputs().items() if k in fin})
    params = core_values(ADCS_FSW, "parameter", fsw_over)
    fsw, steps = FswModel(params, 0.0, fin), []
    for i in range(round(stop / H)):
        sin_.update({n: truth[n] for n in sin_ if n in truth})
        y_s = sensors.step(i * H, H, sin_)
        u = dict(fin, **{n: y_s[n] for n in fin if n in y_s})
        steps.append((i * H, H, u))
        y = fsw.step(i * H, H, u)
        pin["tau_w_cmd"], pin["m_cmd_B"] = y["tau_w_cmd"], y["m_cmd_B"]
        truth = plant.step(i * H, H, pin)
    return params, fin, steps


def replay_us(params, fin, steps, kernels: str, method: str) -> float:
    from fmus.adcs_fsw.model import FswModel
    os.environ["ADCS_KERNELS"] = kernels
    model = FswModel(params, 0.0, fin)
    step = getattr(model, method)
    c0 = time.process_time()
    for t, h, u in steps:
        step(t, h, u)
    return (time.process_time() - c0) / len(steps) * 1e6


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for model in ("plant", "sensors", "adcs_fsw"):
            build_kernels(ROOT / "fmus" / model, Path(tmp))
        os.environ["ADCS_KERNEL_DIR"] = tmp
        print(f"{'µs per cycle':14s}" + "".join(f"{v:>10s}" for v in VARIANTS))
        for name, (plant_over, fsw_over, stop) in SCENARIOS.items():
            os.environ["ADCS_KERNELS"] = "on"
            run = record(plant_over, fsw_over, stop)
            times = {v: [] for v in VARIANTS}
            for k in range(args.rounds + 1):
                for v, (kernels, method) in VARIANTS.items():
                    us = replay_us(*run, kernels, method)
                    if k:   # round 0 warms up
                        times[v].append(us)
            print(f"{name:14s}" + "".join(f"{statistics.median(times[v]):10.1f}" for v in VARIANTS), flush=True)


if __name__ == "__main__":
    main()
