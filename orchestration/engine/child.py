"""Run FMU work in a child Python process, so that an FMU that crashes (a segfault, an abort,
a call to exit) takes the child down and not the caller, and the caller can say what happened.

    [result] = run_cases("orchestration.ssp.contract:_smoke_child", [job])
    if isinstance(result, Crash): print(result.message)

`function` ("module:name") runs in the child once per case as function(case, workdir) and
returns a picklable result. The child appends each result to a file as soon as it has it, so
when it dies the case it was running is known: that case becomes a Crash, and a new child
goes on with the cases after it.
"""
from __future__ import annotations

import pickle
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from orchestration.paths import ROOT


@dataclass(frozen=True)
class Crash:
    """A case during which the child process died or hung."""
    message: str


def run_cases(function: str, cases: list, timeout: float = 120.0) -> list:
    """function(case, workdir) for every case, each result or a Crash, in order."""
    results: list = []
    with tempfile.TemporaryDirectory(prefix="adcs_child_") as tmp:
        while len(results) < len(cases):
            done = _run_child(function, cases[len(results):], Path(tmp), timeout)
            results += done.results
            if done.crash is not None:
                results.append(done.crash)
    return results


@dataclass
class _Done:
    results: list
    crash: Crash | None


def _run_child(function: str, cases: list, tmp: Path, timeout: float) -> _Done:
    job, out = tmp / "job.pickle", tmp / "results.pickle"
    job.write_bytes(pickle.dumps((function, cases)))
    out.unlink(missing_ok=True)
    try:
        proc = subprocess.run([sys.executable, "-c", "import sys; sys.path.insert(0, sys.argv[1]); "
                               "from orchestration.engine.child import _child; _child(sys.argv[2], sys.argv[3])",
                               str(ROOT), str(job), str(out)],
                              capture_output=True, text=True, timeout=timeout)
        how = None if proc.returncode == 0 else (
            f"killed by signal {-proc.returncode}" if proc.returncode < 0 else f"exit status {proc.returncode}")
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
    except subprocess.TimeoutExpired:
        how, tail = f"no answer within {timeout:g} s", []
    results = _read_results(out)
    if len(results) == len(cases):
        return _Done(results, None)
    return _Done(results, Crash(f"the FMU crashed its host process ({how or 'no result'})"
                                + (": " + " | ".join(tail) if tail else "")))


def _read_results(path: Path) -> list:
    results = []
    if path.exists():
        with open(path, "rb") as f:
            while True:
                try:
                    results.append(pickle.load(f))
                except EOFError:
                    return results
                except pickle.UnpicklingError:  # a result cut short by the crash
                    return results
    return results


def _child(job_path: str, out_path: str) -> None:
    import importlib
    function, cases = pickle.loads(Path(job_path).read_bytes())
    module, _, name = function.partition(":")
    func = getattr(importlib.import_module(module), name)
    with open(out_path, "ab") as out:
        for k, case in enumerate(cases):
            with tempfile.TemporaryDirectory(prefix=f"case{k}_") as workdir:
                result = func(case, Path(workdir))
            out.write(pickle.dumps(result))
            out.flush()
