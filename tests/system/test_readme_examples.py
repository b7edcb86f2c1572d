"""Every example of the top README runs: each `adcs-cosim ...` line of its code blocks and its
Python API example, as a user at the repository root would type them, made short so that the
whole file takes well under two minutes. An example that stops working (a renamed option, a
campaign a scenario does not declare, an API argument that went) fails here.

What is changed, and only that (`shorten`):
  * `--stop` becomes STOP s (and is added to `run` and `montecarlo`, except a `--strict` run,
    whose requirements hold only over its whole scenario), `--runs` becomes RUNS;
  * `--out` goes under the test's temporary folder (and is added to `run` and `montecarlo`),
    `build` writes there too: nothing is written into the repository;
  * the placeholders are files (PLACEHOLDERS): `path/to/Vendor.fmu` is IdealSensors.fmu, the
    vendor-style C FMU that tools/build_vendor_fmu.py builds from tests/support/vendor/ideal_sensors;
    `vendor/MySensors.fmu` and `build/MyAdcsFsw.fmu`, which the README tests with `test-fmu`,
    are our own Sensors and AdcsFsw FMUs (which pass); the Python prototype's FMU is built from
    docs/examples/bdot_fsw.py; any other `path/to/` placeholder fails the test until it is
    mapped here;
  * the run folders `compare` reads, and the socket trace `test-fmu --trace` reads, are made
    first by short runs when no earlier command made them.
The `make` lines are not run: `make test` is this suite, `make demo` one `adcs-cosim run`. The
README's pytest example is a test file: tests/orchestration/testbench/test_pytest_plugin.py runs the example
files it is taken from.
"""
from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from orchestration import cli
from support import ROOT
from support.reliability_system import needs_ssp

README = ROOT / "README.md"
STOP = 10.0      # s
RUNS = 2
PLACEHOLDERS = {"path/to/Vendor.fmu": "vendor", "vendor/MySensors.fmu": "sensors", "build/MyAdcsFsw.fmu": "adcs_fsw",
                "build/fmus/prototypes/BdotFsw.fmu": "prototype"}

pytestmark = needs_ssp


def code_blocks(text: str) -> list[tuple[str, str]]:
    """(language, body) of each fenced block."""
    return re.findall(r"^```(\w*)\n(.*?)^```", text, re.S | re.M)


def commands(text: str) -> list[str]:
    """The `adcs-cosim` lines of the code blocks, comments removed."""
    out = []
    for _lang, body in code_blocks(text):
        for line in body.splitlines():
            line = line.split(" #", 1)[0].strip()
            if line.startswith("adcs-cosim"):
                out.append(line)
    return out


def python_examples(text: str) -> list[str]:
    """The Python blocks that are programs (not pytest files)."""
    return [body for lang, body in code_blocks(text) if lang == "python" and "def test_" not in body]


README_COMMANDS = commands(README.read_text())


def shorten(command: str, tmp: Path, files: dict[str, Path]) -> list[str]:
    """The command line's arguments (after `adcs-cosim`), made short and pointed at `tmp`."""
    words = shlex.split(command)
    assert words[0] == "adcs-cosim", command
    args = words[1:]
    for k, a in enumerate(args):
        for placeholder, key in PLACEHOLDERS.items():
            args[k] = a = a.replace(placeholder, str(files[key]))
        assert "path/to/" not in a, f"{command}: map the placeholder {a!r} in PLACEHOLDERS"
    for k, a in enumerate(args[:-1]):
        if a == "--stop":
            args[k + 1] = str(STOP)
        elif a == "--runs":
            args[k + 1] = str(RUNS)
        elif a == "--out":
            args[k + 1] = str(tmp / args[k + 1].replace("/", "_"))
        elif a == "--trace" and args[k + 1].startswith("out/"):
            folder, name = args[k + 1].rsplit("/", 1)
            args[k + 1] = str(tmp / folder.replace("/", "_") / name)
    if args and args[0] in ("run", "montecarlo"):
        if "--stop" not in args and "--strict" not in args:
            args += ["--stop", str(STOP)]
        if "--out" not in args:
            args += ["--out", str(tmp / "out")]
    return args


@pytest.fixture(scope="module")
def files(tmp_path_factory, ideal_sensors) -> dict[str, Path]:
    from fmus.python.build import prototype_fmu
    return {"vendor": ideal_sensors,
            "sensors": ROOT / "build" / "fmus" / "Sensors.fmu", "adcs_fsw": ROOT / "build" / "fmus" / "AdcsFsw.fmu",
            "prototype": prototype_fmu(ROOT / "docs" / "examples" / "bdot_fsw.py", tmp_path_factory.mktemp("proto"))}


def run_command(command: str, tmp: Path, files, monkeypatch, capsys) -> str:
    """`command` through the command line in this process, from the repository root; its
    stdout. Fails on a non-zero status, argparse's included."""
    from orchestration.ssp import package as ssp_package
    monkeypatch.chdir(ROOT)
    args = shorten(command, tmp, files)
    if args[:1] == ["build"]:   # read when `build` runs; other modules bind SSP_FILE at import
        monkeypatch.setattr(ssp_package, "FMU_DIR", tmp / "build" / "fmus")
        monkeypatch.setattr(ssp_package, "SSP_FILE", tmp / "build" / "ssp" / "CubeSatADCS.ssp")
    if args[:1] == ["compare"]:
        for d in args[1:]:
            if not d.startswith("-") and not Path(d).exists():
                short_run(d)
    if "--trace" in args and not Path(trace := args[args.index("--trace") + 1]).exists():
        short_run(Path(trace).parent, "--record-socket", Path(trace).stem.removeprefix("trace_"))
    try:
        rc = cli.main(args)
    except SystemExit as exit_:      # argparse: unknown command or option
        rc = exit_.code
    out, err = capsys.readouterr()
    assert rc == 0, f"{command} (run as adcs-cosim {shlex.join(args)}): status {rc}\n{err}"
    return out


def short_run(out, *options):
    assert cli.main(["run", "conasat-nominal", "--stop", str(STOP), "--out", str(out), "--quiet", *options]) == 0


def test_the_readme_shows_commands_and_a_python_example():
    names = [shlex.split(c)[1] for c in README_COMMANDS]
    assert {"run", "list", "montecarlo", "inspect", "check-contract", "build"} <= set(names)
    assert len(python_examples(README.read_text())) == 1


@pytest.mark.parametrize("command", README_COMMANDS)
def test_readme_command(command, files, tmp_path, monkeypatch, capsys):
    out = run_command(command, tmp_path, files, monkeypatch, capsys)
    if command == "adcs-cosim build":
        assert (tmp_path / "build" / "ssp" / "CubeSatADCS.ssp").exists()
    if " run " in f" {command} ":
        assert (f"{STOP:g} s simulated" in out or "--strict" in command) and "results: " in out
    if " montecarlo " in f" {command} ":
        assert f"{RUNS} of {RUNS} runs recorded" in out and f"{RUNS} completed" in out


def test_the_runner_fails_a_command_that_does_not_work(files, tmp_path, monkeypatch, capsys):
    for bad in ("adcs-cosim frobnicate", "adcs-cosim run conasat-nominal --no-such-option",
                "adcs-cosim montecarlo no-such-scenario", "adcs-cosim inspect path/to/Other.fmu"):
        with pytest.raises(AssertionError):
            run_command(bad, tmp_path, files, monkeypatch, capsys)


def test_readme_python_example(tmp_path, monkeypatch, capsys):
    """The API example with its stop time shortened and its "out/..." folders under tmp_path;
    the runs it reads but does not write (the demo's) are made first by short runs."""
    (code,) = python_examples(README.read_text())
    short, n = re.subn(r"stop_time=[0-9.e+]+", f"stop_time={STOP!r}", code)
    assert n == 1, "the example's stop_time is what this test shortens"
    written = set(re.findall(r'out_dir="out/([^"]*)"', short))
    for name in set(re.findall(r'"out/([^"]*)"', short)) - written:
        short_run(tmp_path / name)
    short = re.sub(r'"out/([^"]*)"', lambda m: repr(str(tmp_path / m.group(1))), short)
    monkeypatch.chdir(ROOT)
    exec(compile(short, "README.md (python example)", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert any(line.startswith("True ") for line in out) and str(tmp_path / "kp008" / "report.html") in out
    assert (tmp_path / "kp008-vs-nominal" / "compare.html").exists()
