"""Helpers of the system-level reliability tests (no tests here): altered copies of the SSP,
the command line run in-process or as a child process, the recorded results read back, and
the child script of the long runs.

Run as a script (`python reliability_system.py REQUEST.json`), this file is the
long-run child: it runs one scenario through orchestration.api with the FMI engine, samples
its own resident memory (VmRSS) at given fractions of the run, and prints one JSON line.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]   # also run as a script: not support.ROOT
PYTHON = sys.executable
SSP = ROOT / "build" / "ssp" / "CubeSatADCS.ssp"
needs_ssp = pytest.mark.skipif(not SSP.exists(), reason="build/ssp/CubeSatADCS.ssp is missing: run `make build`")
PREFIX = "adcs-cosim: error: "


# ====================================================================== altered SSPs
def altered_ssp(dst: Path, *, ssd=None, drop=(), files=None) -> Path:
    """A copy of the built SSP with SystemStructure.ssd passed through `ssd(text) -> text`,
    the entries in `drop` left out and `files` {entry: bytes -> bytes} applied."""
    files = dict(files or {})
    with zipfile.ZipFile(SSP) as zi, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zo:
        missing = set(files) - set(zi.namelist())
        assert not missing, f"{missing} not in {SSP}"
        for info in zi.infolist():
            if info.filename in drop:
                continue
            data = zi.read(info)
            if info.filename == "SystemStructure.ssd" and ssd is not None:
                data = ssd(data.decode()).encode()
            if info.filename in files:
                data = files[info.filename](data)
            zo.writestr(info, data)
    return dst


def in_component(text: str, comp: str, old: str, new: str) -> str:
    """Replace the first `old` inside the SSD element of component `comp`."""
    start = text.index(f'<ssd:Component name="{comp}"')
    end = text.index("</ssd:Component>", start)
    block = text[start:end]
    assert old in block, (comp, old)
    return text[:start] + block.replace(old, new, 1) + text[end:]


def replace_once(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def altered_fmu(fmu: bytes, model_description) -> bytes:
    """An FMU (zip bytes) with modelDescription.xml passed through `model_description`."""
    import io
    src, out = zipfile.ZipFile(io.BytesIO(fmu)), io.BytesIO()
    with src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zo:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "modelDescription.xml":
                data = model_description(data.decode()).encode()
            zo.writestr(info, data)
    return out.getvalue()


# ====================================================================== command line
def cli(capsys, *argv):
    """`adcs-cosim ARGV` in this process: (exit status, stdout, stderr)."""
    from orchestration import cli as cli_mod
    rc = cli_mod.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def one_error_line(rc: int, err: str, *words: str) -> str:
    """The run failed with status 1 and exactly one stderr line, naming every word."""
    assert rc == 1, (rc, err)
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(PREFIX), err
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0][len(PREFIX):]


def scenario_text(*extra: str, stop_time: float = 2.0) -> str:
    """A small CONASAT scenario with the TOML lines `extra` appended."""
    return "\n".join(['name = "reliability-test"', 'parameter_set = "CONASAT"',
                      f"stop_time = {stop_time!r}", *extra])


def start_cli(*argv, env=None) -> subprocess.Popen:
    """`adcs-cosim ARGV` as a child process (stdout/stderr piped), with Ctrl-C's default
    disposition: a test run started in the background (nohup, `&`) inherits SIGINT ignored, and
    the command rightly keeps an ignored SIGINT ignored."""
    return subprocess.Popen([PYTHON, "-m", "orchestration.cli", *map(str, argv)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, **(env or {})},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def wait_for_rows(path: Path, rows: int, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    """Wait until the streamed CSV `path` holds at least `rows` lines (flushed)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists() and path.read_bytes().count(b"\n") >= rows:
            return
        if proc.poll() is not None:
            raise AssertionError(f"the run ended (status {proc.returncode}) before {rows} rows: "
                                 f"{proc.stderr.read()}")
        time.sleep(0.05)
    raise AssertionError(f"{path}: fewer than {rows} rows after {timeout} s")


def read_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of a signals CSV; every row must be whole (as many fields as the header)."""
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    rows = [line.split(",") for line in lines[1:]]
    for k, r in enumerate(rows):
        assert len(r) == len(header), f"{path}: row {k + 1} has {len(r)} of {len(header)} fields"
    return header, rows


def summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())


# ====================================================================== long-run child
def long_run(request: dict, timeout: float) -> dict:
    """Run the child below on `request` and return its JSON answer."""
    proc = start_long_run(request)
    return finish_long_run(proc, timeout)


def start_long_run(request: dict) -> subprocess.Popen:
    return subprocess.Popen([PYTHON, str(Path(__file__)), json.dumps(request)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish_long_run(proc: subprocess.Popen, timeout: float) -> dict:
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        raise AssertionError(f"long run still running after {timeout} s: {err[-2000:]}") from None
    assert proc.returncode == 0, err[-3000:]
    return json.loads(out.strip().splitlines()[-1])


def _child(request: dict) -> dict:
    """request: scenario, stop_time, out, overrides, inputs, record (extra signals),
    record_interval, rss_at (fractions of the run)."""
    sys.path[:0] = [str(ROOT), str(ROOT / "tests")]
    from orchestration.api import run_scenario
    from orchestration.scenario.definition import load_scenario
    from support.reliability import rss_kib
    sc = load_scenario(request["scenario"])
    sc.record_signals = [*sc.record_signals, *request.get("record", [])]
    sc.record_interval = float(request.get("record_interval", sc.record_interval))
    sc.inputs = {**sc.inputs, **request.get("inputs", {})}
    sc.parameters = {**sc.parameters, **request.get("parameters", {})}
    stop = float(request["stop_time"])
    fractions = sorted(request.get("rss_at", []))
    rss = {}

    def sample(master):
        f = (master.time - sc.start_time) / (stop - sc.start_time)
        while fractions and f >= fractions[0] - 1e-12:
            rss[repr(fractions.pop(0))] = rss_kib()
        return False
    t0 = time.perf_counter()
    result = run_scenario(sc, stop_time=stop, out_dir=request["out"], plots=False, stop_when=sample)
    return {"complete": result.complete, "wall_s": time.perf_counter() - t0, "rss_kib": rss,
            "per_step_us": result.summary["timing"]["per_step_us"]}


if __name__ == "__main__":
    print(json.dumps(_child(json.loads(sys.argv[1]))), flush=True)
