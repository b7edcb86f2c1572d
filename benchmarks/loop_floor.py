"""What the co-simulation loop costs without the models' work:
`python benchmarks/loop_floor.py [--stop 600] [--repeat 3]`.

conasat-nominal in-process with every model core's step replaced by returning the outputs it
had at initialisation (so each doStep still checks its inputs, copies them in, writes and
checks the outputs, by the same path as the real step: step_flat where the model has it), the
master, the buses, the binding and the recording as they are. The result is the floor below
which no model speed-up can take a Python closed loop of three components; compare Basilisk's
whole step (nominal_speed.py). That floor is why engine "inprocess" runs its loop in C over the
models' compiled steps (orchestration/fused.py); this benchmark measures the master's Python
loop (ADCS_KERNELS=off, which also keeps the stubbed models off their kernels).
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import orchestration.inprocess as inprocess  # noqa: E402
from orchestration.api import run_scenario  # noqa: E402

_exit = inprocess.InProcessSlave.exitInitializationMode


def _stub_cores(self):
    _exit(self)
    model = self.slave.model
    outputs = model.outputs()
    model.step = lambda t, h, inputs: dict(outputs)
    if hasattr(model, "step_flat"):
        flat = self.slave.interface.flatten_outputs(outputs)
        model.step_flat = lambda t, h, inputs: list(flat)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=600.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    inprocess.InProcessSlave.exitInitializationMode = _stub_cores
    os.environ["ADCS_KERNELS"] = "off"      # the master's loop (see the docstring)
    steps = round(args.stop / 0.1)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeat):
            t = run_scenario("conasat-nominal", stop_time=args.stop, plots=False, engine="inprocess",
                             out_dir=Path(tmp) / str(k)).summary["timing"]
            rows.append((1e6 * t["cpu_s"] / steps, t["do_step_us"]))
            print(f"  run {k + 1}: {rows[-1][0]:.1f} CPU us/step; doStep " +
                  ", ".join(f"{n} {v:.1f}" for n, v in rows[-1][1].items()), flush=True)
    print(f"loop with stubbed model cores: median {statistics.median(r[0] for r in rows):.1f} CPU us/step "
          f"over {args.repeat} runs of {steps} steps")
    return 0


if __name__ == "__main__":
    sys.exit(main())
