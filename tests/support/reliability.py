"""Helpers of the reliability tests (no tests here): run FMU cases in a child process, so that
a crash (a signal) or a hang (no answer within a timeout) of an FMU is observed and reported
instead of taking pytest down.

The child is this file run as a script: it reads one JSON request on stdin and writes one
JSON line per event on stdout, flushed, so the parent knows which case was running when the
child died or stopped answering. Requests:

  {"fmu": name, "cases": [case, ...]}   fuzz cases; a case is
      {"params": {fmi name: value}, "inputs": {..}, "steps": [{"h": h, "inputs": {..}}, ..]}
      and its result lists every FMI call: {"call", "status", "errors", "nonfinite"}, where
      errors are the messages logged at error level during the call and nonfinite the Real
      outputs that are NaN or infinite after a call that succeeded;
  {"fmu": name, "record": case}         the same case, answering every Real output after
      initialisation and after every step as float.hex strings (bit-exact comparison);
  {"fmu": "Plant", "long_run": {...}}   see long_run().

JSON carries NaN and infinities as Python's json writes them (NaN, Infinity).
"""
from __future__ import annotations

import functools
import json
import math
import os
import select
import shutil
import subprocess
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
PYTHON = sys.executable


# ====================================================================== parent side
class ChildFailure:
    """What happened to a case that produced no result: 'crash' (signal or exit code) or
    'hang' (no answer within the timeout)."""

    def __init__(self, kind: str, detail: str, stderr: str):
        self.kind, self.detail, self.stderr = kind, detail, stderr

    def __repr__(self):
        return f"ChildFailure({self.kind}: {self.detail}; stderr tail: {self.stderr[-800:]!r})"


def _run_child(request: dict, n_items: int, timeout: float, env: dict | None = None):
    """Start a child on `request` (with `env` added to the environment); return ({item index:
    result}, ChildFailure or None, index of the item that was running when the child failed)."""
    proc = subprocess.Popen([PYTHON, str(Path(__file__))], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, cwd=ROOT, env={**os.environ, **(env or {})})
    proc.stdin.write(json.dumps(request).encode())
    proc.stdin.close()
    results, running, buf = {}, 0, b""
    deadline = time.monotonic() + timeout
    failure = None
    while len(results) < n_items:
        left = deadline - time.monotonic()
        ready, _, _ = select.select([proc.stdout], [], [], max(left, 0.0))
        if not ready:
            proc.kill()
            failure = ChildFailure("hang", f"no answer within {timeout:g} s", "")
            break
        chunk = os.read(proc.stdout.fileno(), 1 << 20)
        if not chunk:
            rc = proc.wait()
            how = f"killed by signal {-rc}" if rc < 0 else f"exit code {rc}"
            failure = ChildFailure("crash", how, "")
            break
        buf += chunk
        *lines, buf = buf.split(b"\n")
        for line in lines:
            event = json.loads(line)
            if "start" in event:
                running = event["start"]
                deadline = time.monotonic() + timeout
            else:
                results[event["done"]] = event["result"]
    stderr = proc.stderr.read().decode(errors="replace")
    proc.wait()
    if failure is not None:
        failure.stderr = stderr
    return results, failure, running


def run_cases(fmu: str, cases: list[dict], timeout: float = 20.0) -> list:
    """Run `cases` on `fmu` in child processes; one entry per case: its result dict, or a
    ChildFailure. After a crash or a hang the remaining cases run in a new child."""
    out: list = [None] * len(cases)
    start = 0
    while start < len(cases):
        batch = cases[start:]
        results, failure, running = _run_child({"fmu": fmu, "cases": batch}, len(batch), timeout)
        for i, r in results.items():
            out[start + i] = r
        if failure is None:
            break
        out[start + running] = failure
        start += running + 1
    return out


def run_one(request: dict, timeout: float = 120.0, env: dict | None = None):
    """A single-item request ('record' or 'long_run'): its result, or a ChildFailure."""
    results, failure, _ = _run_child(request, 1, timeout, env)
    return failure if failure is not None else results[0]


# ====================================================================== child side
def _real_outputs(runner) -> list[tuple[str, int]]:
    return [(v.name, v.valueReference) for v in runner.md.modelVariables
            if v.causality == "output" and v.type == "Real"]


def fuzz_case(fmu: str, case: dict) -> dict:
    from fmpy.fmi1 import FMICallException

    from support.fmu_harness import FmuRunner

    calls = []
    runner = None
    logged = 0

    def record(call, status, fmu_runner):
        nonlocal logged
        msgs = fmu_runner.messages if fmu_runner is not None else []
        stats = fmu_runner.statuses if fmu_runner is not None else []
        errors = [m for m, s in zip(msgs[logged:], stats[logged:]) if s >= 3]
        logged = len(msgs)
        nonfinite = []
        if status == 0:
            vrs = _real_outputs(fmu_runner)
            values = fmu_runner.slave.getReal([vr for _, vr in vrs])
            nonfinite = [(n, x) for (n, _), x in zip(vrs, values) if not math.isfinite(x)]
        calls.append({"call": call, "status": status, "errors": errors, "nonfinite": nonfinite})

    holder = {}

    class Runner(FmuRunner):  # keep a handle on the instance even when its initialisation fails
        def __init__(self, *a, **kw):
            holder["r"] = self
            super().__init__(*a, **kw)

    try:
        runner = Runner(fmu, case["params"], inputs=case["inputs"])
    except FMICallException as err:
        record("init", err.status, holder.get("r"))
        return {"calls": calls}
    record("init", 0, runner)
    try:
        for step in case["steps"]:
            runner.set(step["inputs"])
            try:
                runner.step(step["h"])
            except FMICallException as err:
                record(f"doStep(h={step['h']!r})", err.status, runner)
                break
            record(f"doStep(h={step['h']!r})", 0, runner)
    finally:
        runner.close()
    return {"calls": calls}


def record_case(fmu: str, case: dict) -> dict:
    from support.fmu_harness import FmuRunner

    with FmuRunner(fmu, case["params"], inputs=case["inputs"]) as runner:
        vrs = _real_outputs(runner)
        refs = [vr for _, vr in vrs]
        rows = [[x.hex() for x in runner.slave.getReal(refs)]]
        for step in case["steps"]:
            runner.set(step["inputs"])
            runner.step(step["h"])
            rows.append([x.hex() for x in runner.slave.getReal(refs)])
    return {"names": [n for n, _ in vrs], "rows": rows}


def rss_kib() -> int:
    """Resident set size of this process (VmRSS in /proc/self/status), KiB."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError("VmRSS missing from /proc/self/status")


def long_run(spec: dict) -> dict:
    """Step Plant for spec['n_steps'] of spec['h'] with spec['params']; report max | |q| - 1 |,
    the largest |H_I(t) - H_I(0)|, |H_I(0)|, and the RSS at the requested fractions of the run
    (the first step and checkpoint 0 warm up caches before any RSS is compared)."""
    from support.fmu_harness import FmuRunner

    n, h = spec["n_steps"], spec["h"]
    marks = {max(1, round(f * n)): f for f in spec["rss_at"]}
    with FmuRunner("Plant", spec["params"]) as fmu:
        vq = [fmu.vars[f"q_BI[{k}]"].valueReference for k in range(1, 5)]
        vh = [fmu.vars[f"H_I[{k}]"].valueReference for k in range(1, 4)]
        get = fmu.slave.getReal
        H0 = get(vh)
        q_err = abs(math.sqrt(sum(x * x for x in get(vq))) - 1.0)
        dH = 0.0
        rss = {}
        t_start = time.perf_counter()
        for k in range(1, n + 1):
            fmu.step(h)
            q = get(vq)
            q_err = max(q_err, abs(math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]) - 1.0))
            H = get(vh)
            dH = max(dH, math.sqrt(sum((a - b) ** 2 for a, b in zip(H, H0))))
            if k in marks:
                rss[str(marks[k])] = rss_kib()
        wall = time.perf_counter() - t_start
    return {"q_err": q_err, "dH": dH, "H0": math.sqrt(sum(x * x for x in H0)), "rss_kib": rss,
            "wall_s": wall}


def _emit(event: dict):
    sys.stdout.write(json.dumps(event) + "\n")
    sys.stdout.flush()


def main():
    sys.path[0] = str(HERE.parent)   # tests/, for support.*, instead of this script's folder
    from support import fmu_harness

    # one parse of each modelDescription per child, not one per case
    fmu_harness.read_model_description = functools.lru_cache(maxsize=None)(fmu_harness.read_model_description)

    request = json.loads(sys.stdin.read())
    fmu = request["fmu"]
    if "cases" in request:
        jobs = [lambda c=c: fuzz_case(fmu, c) for c in request["cases"]]
    elif "record" in request:
        jobs = [lambda: record_case(fmu, request["record"])]
    else:
        jobs = [lambda: long_run(request["long_run"])]
    try:
        for i, job in enumerate(jobs):
            _emit({"start": i})
            try:
                result = job()
            except Exception:  # noqa: BLE001 - a failure of the driver itself, not a crash of the FMU
                result = {"driver_error": traceback.format_exc()}
            _emit({"done": i, "result": result})
    finally:
        for d in fmu_harness._extracted.values():
            shutil.rmtree(d, ignore_errors=True)
        sys.stdout.flush()
        # instances left after fmi2Fatal cannot be freed (FMI 2.0): skip interpreter teardown
        os._exit(0)


if __name__ == "__main__":
    main()
