"""The native FMUs in hosts without Python: two C hosts, one on libcosim's C API (libcosimc from
the libcosimpy wheel), one of our own (tests/support/native/mini_host.c), give the same outputs as fmpy
bit for bit; libcosim runs the SSP's closed loop from a C program; an FMU error is fmi2Error
there too; and the win64 binaries, run under wine by the same host built with mingw-w64, give
linux64's outputs for 600 s of recorded closed-loop inputs to 1e-12 of each signal's range (the
flight software to 1e-9: see WIN64_TOLERANCE).
"""
from __future__ import annotations

import math
import os
import shutil
import struct
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
from fmpy import extract, read_model_description

from fmus.compile import compiler
from fmus.core import Core
from orchestration.ssp import generate as ssp_gen
from support import ROOT
from support.fmi_builds import MODELS
from support.fmu_harness import FmuRunner, fmu_path

NATIVE = ROOT / "tests" / "support" / "native"
HEADERS = ROOT / "fmus" / "fmi" / "headers"
SSP = ROOT / "build" / "ssp" / "CubeSatADCS.ssp"
CC, MINGW = compiler("linux64"), compiler("win64")
WINE = shutil.which("wine")
H, STEPS = 0.1, 20

# non-default parameters and inputs, so that the hosts' set calls are exercised too
SETTINGS = {
    "Plant": {"J_B[1,1]": 0.06, "w0_BI_B_rpm[3]": 1.5, "tau_w_cmd[1]": 1e-4, "m_cmd_B[2]": 0.02},
    "Sensors": {"seed": 7, "st_on": True},
    "AdcsFsw": {"mode_initial": 1},
}

pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler (cc or $CC)")


def _libcosimc() -> Path | None:
    try:
        import libcosimpy
    except ImportError:
        return None
    p = Path(libcosimpy.__file__).parent / "libcosimc" / "libcosimc.so"
    return p if p.exists() else None


LIBCOSIMC = _libcosimc()
needs_libcosim = pytest.mark.skipif(LIBCOSIMC is None, reason="libcosimpy (libcosimc) not installed")


@pytest.fixture(scope="module")
def hosts(tmp_path_factory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("native_hosts")
    built = {"mini": out / "mini_host"}
    flags = ["-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{HEADERS}"]
    subprocess.run([CC, *flags, "-o", str(built["mini"]), str(NATIVE / "mini_host.c"), "-ldl"], check=True)
    if LIBCOSIMC is not None:
        built["cosim"] = out / "cosim_host"
        lib = LIBCOSIMC.parent
        subprocess.run([CC, "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-o", str(built["cosim"]),
                        str(NATIVE / "cosim_host.c"), f"-L{lib}", "-lcosimc", f"-Wl,-rpath,{lib}", "-lm"],
                       check=True)
    for exe in built.values():  # the hosts themselves bring no Python along
        assert "libpython" not in subprocess.run(["ldd", str(exe)], capture_output=True, text=True).stdout
    return built


class HostRun:
    def __init__(self, cmd, stdin: str = "", wine: bool = False):
        env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONHOME", "PYTHONPATH")}
        env["WINEDEBUG"] = "-all"
        cmd = [str(c) for c in cmd]
        p = subprocess.run([WINE, *cmd] if wine else cmd, input=stdin, capture_output=True, text=True,
                           env=env, timeout=900)
        self.returncode, self.text = p.returncode, p.stdout + p.stderr
        lines = p.stdout.splitlines()
        self.rows = [[float(x) for x in ln.split()[1:]] for ln in lines if ln.startswith("OUT ")]
        self.logs = [ln for ln in lines if ln.startswith("LOG ")]
        self.statuses = [ln.split()[1:] for ln in lines if ln.startswith("STATUS ")]
        self.errors = [ln for ln in lines if ln.startswith("ERROR ")]
        self.done = "DONE" in lines


class Fmu:
    """Names, value references and host tokens of one built FMU."""

    def __init__(self, name: str, path: Path | None = None):
        self.name = name
        self.path = path or fmu_path(name)
        self.md = read_model_description(str(self.path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.outputs = [v for v in self.md.modelVariables if v.causality == "output"]

    def tokens(self, settings: dict) -> list[str]:
        """The hosts' arguments: set `settings` in initialisation mode, print every output."""
        text = {"Real": lambda x: repr(float(x)), "Integer": lambda x: str(int(x)),
                "Boolean": lambda x: str(int(bool(x))), "String": str}
        toks = [f"{self.vars[n].type[0].lower()}:{self.vars[n].valueReference}={text[self.vars[n].type](x)}"
                for n, x in settings.items()]
        return toks + [f"{v.type[0]}:{v.valueReference}" for v in self.outputs]

    def unzipped(self, dest: Path) -> Path:
        return Path(extract(str(self.path), str(dest)))


def _bits(rows) -> list[list[bytes]]:
    return [[struct.pack("<d", x) for x in row] for row in rows]


def fmpy_rows(fmu: Fmu, settings: dict, schedule, with_initial: bool) -> list[list[float]]:
    """Outputs through fmpy after initialisation (optionally) and after each (t, h) of schedule."""
    with FmuRunner(fmu.path, settings) as run:
        s = run.slave
        getters = {"Real": s.getReal, "Integer": s.getInteger, "Boolean": s.getBoolean}

        def row():
            return [float(getters[v.type]([v.valueReference])[0]) for v in fmu.outputs]

        rows = [row()] if with_initial else []
        for t, h in schedule:
            s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            rows.append(row())
    return rows


def test_the_binaries_need_no_python_and_nothing_beyond_libc_and_libm(tmp_path):
    for name in MODELS:
        lib = Fmu(name).unzipped(tmp_path / name) / "binaries" / "linux64" / f"{name}.so"
        deps = subprocess.run(["ldd", str(lib)], capture_output=True, text=True).stdout
        names = {line.split()[0] for line in deps.splitlines() if line.strip()}
        assert not any("python" in n for n in names), deps
        assert {n for n in names if not n.startswith(("linux-vdso", "/lib64/ld-linux"))} <= {"libm.so.6", "libc.so.6"}


@pytest.mark.parametrize("name", MODELS)
def test_mini_host_matches_fmpy(hosts, tmp_path, name):
    fmu = Fmu(name)
    settings = SETTINGS[name]
    run = HostRun([hosts["mini"], fmu.unzipped(tmp_path), name, fmu.md.guid, H, STEPS, *fmu.tokens(settings)])
    assert run.returncode == 0 and run.done and not run.statuses, run.text
    assert [row[0] for row in run.rows] == [k * H for k in range(STEPS + 1)]
    reference = fmpy_rows(fmu, settings, [(k * H, H) for k in range(STEPS)], with_initial=True)
    assert _bits([row[1:] for row in run.rows]) == _bits(reference)


def libcosim_schedule(n: int, h: float):
    """libcosim's fixed-step points: integer nanoseconds, t_k = k h_ns / 1e9, h_k = t_{k+1} - t_k."""
    h_ns = round(h * 1e9)
    t = [(k * h_ns) / 1e9 for k in range(n + 1)]
    return [(t[k], t[k + 1] - t[k]) for k in range(n)]


@needs_libcosim
@pytest.mark.parametrize("name", MODELS)
def test_libcosim_host_matches_fmpy(hosts, name):
    fmu = Fmu(name)
    settings = SETTINGS[name]
    run = HostRun([hosts["cosim"], "fmu", fmu.path, H, STEPS, *fmu.tokens(settings)])
    assert run.returncode == 0 and run.done and not run.errors, run.text
    schedule = libcosim_schedule(STEPS, H)
    assert [row[0] for row in run.rows] == [t + h for t, h in schedule]
    reference = fmpy_rows(fmu, settings, schedule, with_initial=False)
    assert _bits([row[1:] for row in run.rows]) == _bits(reference)


@needs_libcosim
def test_libcosim_runs_the_ssp_from_c(hosts, tmp_path):
    """The closed loop, with no Python in the process (against the orchestrator's own Jacobi
    run: tests/system/test_libcosim.py)."""
    ssp_dir = tmp_path / "ssp"
    with zipfile.ZipFile(SSP) as z:
        z.extractall(ssp_dir)
    # libcosim indexes the components in the order of SystemStructure.ssd
    sources = [e.get("source") for e in ElementTree.parse(ssp_dir / "SystemStructure.ssd").iter()
               if e.tag.endswith("}Component") and e.get("source", "").endswith(".fmu")]
    fmus = [Fmu(Path(src).stem, ssp_dir / src) for src in sources]
    toks = [f"{i}:R:{v.valueReference}" for i, f in enumerate(fmus) for v in f.outputs if v.type == "Real"]
    run = HostRun([hosts["cosim"], "ssp", ssp_dir, H, 3000, *toks])
    assert run.returncode == 0 and run.done and not run.errors, run.text
    assert "No such variable" not in run.text   # each binding holds its component's names only
    assert len(run.rows) == 3000 and all(math.isfinite(x) for row in run.rows for x in row)
    plant = [i for i, f in enumerate(fmus) if f.name == "Plant"][0]
    names = [f"{i}:{v.name}" for i, f in enumerate(fmus) for v in f.outputs if v.type == "Real"]
    # the loop closes: the flight software leaves STANDBY after its 10 s separation delay
    # (the FMUs' default mode_initial) and the plant applies its dipole commands
    m = np.array([[row[1 + names.index(f"{plant}:m_B[{k}]")] for k in (1, 2, 3)] for row in run.rows])
    t = np.array([row[0] for row in run.rows])
    assert np.all(m[t < 10.0] == 0.0) and np.any(m[t > 11.0] != 0.0)


def test_an_fmu_error_is_fmi2error_in_the_mini_host(hosts, tmp_path):
    fmu = Fmu("Plant")
    run = HostRun([hosts["mini"], fmu.unzipped(tmp_path), "Plant", fmu.md.guid, H, 2,
                   *fmu.tokens({"J_B[1,1]": float("nan")})])
    assert run.returncode == 0 and run.done, run.text
    assert run.statuses == [["fmi2ExitInitializationMode", "3"]]
    assert run.logs[0].startswith("LOG Error ") and "parameter J_B = ((nan" in run.logs[0]


@needs_libcosim
def test_an_fmu_error_is_fmi2error_in_libcosim(hosts):
    # an input error at doStep (libcosim aborts its process on an error at initialisation)
    fmu = Fmu("Plant")
    nan_input = f"o:{fmu.vars['m_cmd_B[1]'].valueReference}=nan"  # set after the first step
    run = HostRun([hosts["cosim"], "fmu", fmu.path, H, 3, nan_input, *fmu.tokens({})])
    assert run.returncode == 0 and run.done, run.text
    assert "[FMI status=error, category=logStatusError]" in run.text and "m_cmd_B = nan" in run.text
    assert "status=fatal" not in run.text and "Model error" in run.errors[0] and len(run.rows) == 1


# ---------------------------------------------------------------------------- win64 under wine
REPLAY_S = 600.0


def recorded_inputs(seconds: float) -> dict[str, list[tuple[list[tuple[str, int]], list[list[float]]]]]:
    """Each model's connected inputs at every step of conasat-nominal's closed loop (the three
    cores swept as the master sweeps them: sensors, fsw, plant), as (input names and types,
    one row of values per step)."""
    cores = {c.name: Core.load(c.model_identifier) for c in ssp_gen.COMPONENTS}
    links = {c.name: [(e, s, l.start.name) for l in ssp_gen.links() if l.end is c
                      for s, e in l.scalars()] for c in ssp_gen.COMPONENTS}
    order = ["plant", "sensors", "adcs_fsw"]            # initialisation: each with those before it
    for name in order:
        core = cores[name]
        core.setup(0.0)
        core.enter_init()
        if name == "adcs_fsw":
            core.set({"mode_initial": 2})
        core.set({e: cores[src].get(s) for e, s, src in links[name] if order.index(src) < order.index(name)})
        core.exit_init()
    rows = {name: [] for name in cores}
    for n in range(int(round(seconds / H))):
        for name in ("sensors", "adcs_fsw", "plant"):
            values = {e: cores[src].get(s) for e, s, src in links[name]}
            cores[name].set(values)
            rows[name].append([float(values[e]) for e, _, _ in links[name]])
            cores[name].step(n * H, H)
    return {c.name: ([e for e, _, _ in links[c.name]], rows[c.name]) for c in ssp_gen.COMPONENTS}


# glibc and mingw-w64's CRT round the transcendental functions differently by an ulp now and then
# (in the flight software first at 16.6 s, in the attitude error's atan2/asin); the plant and the
# sensors keep such an ulp at that size, while the MEKF's covariance, updated with sun-sensor
# directions whose variance nears zero where a cell's current does, carries it to 1.3e-10 of a
# signal's range within the 600 s (measured)
WIN64_TOLERANCE = {"adcs_fsw": 1e-9}


@pytest.mark.skipif(MINGW is None or WINE is None, reason="needs mingw-w64 and wine (tools/system-deps --test)")
def test_win64_binaries_under_wine_give_linux64s_outputs(hosts, tmp_path):
    exe = tmp_path / "mini_host.exe"
    subprocess.run([MINGW, "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-D__USE_MINGW_ANSI_STDIO=1",
                    f"-I{HEADERS}", "-o", str(exe), str(NATIVE / "mini_host.c")], check=True)
    inputs = recorded_inputs(REPLAY_S)
    for comp in ssp_gen.COMPONENTS:
        fmu = Fmu(comp.model_identifier)
        names, rows = inputs[comp.name]
        settings = {"mode_initial": 2} if comp.name == "adcs_fsw" else {}
        toks = [f"u:{fmu.vars[n].type[0].lower()}:{fmu.vars[n].valueReference}" for n in names] + fmu.tokens(settings)
        stdin = "\n".join(" ".join(repr(x) for x in row) for row in rows) + "\n"
        unzip = fmu.unzipped(tmp_path / comp.name)
        args = [unzip, fmu.name, fmu.md.guid, H, len(rows), *toks]
        linux = HostRun([hosts["mini"], *args], stdin)
        win = HostRun([exe, *args], stdin, wine=True)
        for run in (linux, win):
            assert run.returncode == 0 and run.done and not run.statuses, run.text[-3000:]
        a, b = np.array(linux.rows), np.array(win.rows)
        assert a.shape == b.shape == (len(rows) + 1, 1 + len(fmu.outputs))
        scale = np.maximum(np.max(np.abs(a), axis=0), 1e-300)      # each signal's own magnitude
        rel = np.max(np.abs(a - b) / scale, axis=0)
        assert np.max(rel) <= WIN64_TOLERANCE.get(comp.name, 1e-12), \
            (comp.name, [fmu.outputs[k - 1].name for k in np.argsort(rel)[-3:]], np.max(rel))
        assert np.any(a[1:] != a[:-1])                              # the outputs do change
