"""Our FMUs in non-Python hosts (fmus/native): two C hosts that never load Python themselves,
one on libcosim's C API (libcosimc from the libcosimpy wheel), one of our own, must give the
same outputs as fmpy, bit for bit, at the same communication points; the loader must report
a missing Python or numpy through the host's logger and an FmuError as fmi2Error.
"""
from __future__ import annotations

import ctypes
import math
import os
import shutil
import struct
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

from fmu_harness import FmuRunner, fmu_path

from fmus.native import loader

ROOT = Path(__file__).resolve().parent.parent
NATIVE = Path(__file__).resolve().parent / "native"
SSP = ROOT / "build" / "ssp" / "CubeSatADCS.ssp"
CC = loader.compiler()
H, STEPS = 0.1, 20

# Non-default parameters and inputs, so that the hosts' set calls are exercised too.
SETTINGS = {
    "Plant": {"J_B[1,1]": 0.06, "w0_BI_B_rpm[3]": 1.5, "tau_w_cmd[1]": 1e-4, "m_cmd_B[2]": 0.02},
    "Sensors": {},
    "AdcsFsw": {},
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
    subprocess.run([CC, "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{ROOT / 'fmus' / 'native'}",
                    "-o", str(built["mini"]), str(NATIVE / "mini_host.c"), "-ldl"], check=True)
    if LIBCOSIMC is not None:
        built["cosim"] = out / "cosim_host"
        lib = LIBCOSIMC.parent
        subprocess.run([CC, "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-o", str(built["cosim"]),
                        str(NATIVE / "cosim_host.c"), f"-L{lib}", "-lcosimc", f"-Wl,-rpath,{lib}", "-lm"],
                       check=True)
    for exe in built.values():  # the hosts themselves must not bring Python along
        assert "libpython" not in subprocess.run(["ldd", str(exe)], capture_output=True, text=True).stdout
    return built


def _env(**extra) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("LD_PRELOAD", "PYTHONHOME", "PYTHONPATH", "ADCS_FMU_PYTHON")}
    env.update(extra)
    return env


class HostRun:
    def __init__(self, cmd, env):
        p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, env=env, timeout=300)
        self.returncode, self.text = p.returncode, p.stdout + p.stderr
        lines = p.stdout.splitlines()
        self.rows = [[float(x) for x in ln.split()[1:]] for ln in lines if ln.startswith("OUT ")]
        self.logs = [ln for ln in lines if ln.startswith("LOG ")]
        self.statuses = [ln.split()[1:] for ln in lines if ln.startswith("STATUS ")]
        self.errors = [ln for ln in lines if ln.startswith("ERROR ")]
        self.null = "INSTANTIATE_NULL" in lines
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


def _outputs(rows) -> list[list[float]]:
    """The host's rows without their time column."""
    return [row[1:] for row in rows]


def fmpy_rows(fmu: Fmu, settings: dict, schedule, with_initial: bool) -> list[list[float]]:
    """Outputs through fmpy after initialisation (optionally) and after each step of
    `schedule`, a list of (t, h) as the host passes them to fmi2DoStep."""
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


def mini_schedule(n: int, h: float):
    return [(k * h, h) for k in range(n)]


def libcosim_schedule(n: int, h: float):
    """libcosim's fixed-step points: integer nanoseconds, t_k = k h_ns / 1e9, h_k = t_{k+1} - t_k."""
    h_ns = round(h * 1e9)
    t = [(k * h_ns) / 1e9 for k in range(n + 1)]
    return [(t[k], t[k + 1] - t[k]) for k in range(n)]


def built(name: str) -> Fmu:
    if not (ROOT / "build" / "fmus" / f"{name}.fmu").exists():
        pytest.skip(f"build/fmus/{name}.fmu not built")
    return Fmu(name)


# ---------------------------------------------------------------------------- the binary
def test_loader_compiles_reproducibly_and_is_in_the_fmu():
    a, b = loader.loader_binary.__wrapped__(), loader.loader_binary.__wrapped__()
    assert a == b
    with zipfile.ZipFile(fmu_path("Plant")) as z:
        assert z.read("binaries/linux64/Plant.so") == a, "build/fmus/Plant.fmu is stale: rebuild"
        assert z.read(f"binaries/linux64/{loader.PYTHONFMU_BINARY}") == loader.pythonfmu_binary()
        assert "binaries/win64/Plant.dll" in z.namelist()


FMI2_CS_API = (
    "GetTypesPlatform", "GetVersion", "SetDebugLogging", "Instantiate", "FreeInstance", "SetupExperiment",
    "EnterInitializationMode", "ExitInitializationMode", "Terminate", "Reset", "GetReal", "GetInteger",
    "GetBoolean", "GetString", "SetReal", "SetInteger", "SetBoolean", "SetString", "GetFMUstate",
    "SetFMUstate", "FreeFMUstate", "SerializedFMUstateSize", "SerializeFMUstate", "DeSerializeFMUstate",
    "GetDirectionalDerivative", "SetRealInputDerivatives", "GetRealOutputDerivatives", "DoStep",
    "CancelStep", "GetStatus", "GetRealStatus", "GetIntegerStatus", "GetBooleanStatus", "GetStringStatus")


def test_loader_exports_what_pythonfmu_exports(tmp_path):
    binaries = Fmu("Plant").unzipped(tmp_path) / "binaries" / "linux64"
    for lib in (binaries / loader.PYTHONFMU_BINARY, binaries / "Plant.so"):
        so = ctypes.CDLL(str(lib))
        assert [f for f in FMI2_CS_API if not hasattr(so, "fmi2" + f)] == [], lib.name
    version = ctypes.CDLL(str(binaries / "Plant.so")).fmi2GetVersion
    version.restype = ctypes.c_char_p
    assert version() == b"2.0"


# ---------------------------------------------------------------------------- same numbers
@pytest.mark.parametrize("name", ["Plant", "Sensors", "AdcsFsw"])
def test_mini_host_matches_fmpy(hosts, tmp_path, name):
    fmu = built(name)
    settings = SETTINGS[name]
    run = HostRun([hosts["mini"], fmu.unzipped(tmp_path), name, fmu.md.guid, H, STEPS, *fmu.tokens(settings)],
                  _env(ADCS_FMU_PYTHON=sys.prefix))  # a venv directory
    assert run.returncode == 0 and run.done and not run.statuses, run.text
    assert len(run.rows) == STEPS + 1
    assert [row[0] for row in run.rows] == [k * H for k in range(STEPS + 1)]
    reference = fmpy_rows(fmu, settings, mini_schedule(STEPS, H), with_initial=True)
    assert _bits(_outputs(run.rows)) == _bits(reference)


@needs_libcosim
@pytest.mark.parametrize("name", ["Plant", "Sensors", "AdcsFsw"])
def test_libcosim_host_matches_fmpy(hosts, name):
    fmu = built(name)
    settings = SETTINGS[name]
    run = HostRun([hosts["cosim"], "fmu", fmu.path, H, STEPS, *fmu.tokens(settings)],
                  _env(ADCS_FMU_PYTHON=sys.executable))  # a python executable
    assert run.returncode == 0 and run.done and not run.errors, run.text
    assert len(run.rows) == STEPS
    schedule = libcosim_schedule(STEPS, H)
    assert [row[0] for row in run.rows] == [t + h for t, h in schedule]
    reference = fmpy_rows(fmu, settings, schedule, with_initial=False)
    assert _bits(_outputs(run.rows)) == _bits(reference)


@needs_libcosim
def test_libcosim_runs_the_ssp(hosts, tmp_path):
    # the closed loop against our orchestrator: tests/test_interop_libcosim.py
    if not SSP.exists():
        pytest.skip(f"{SSP.relative_to(ROOT)} not built yet")
    ssp_dir = tmp_path / "ssp"
    with zipfile.ZipFile(SSP) as z:
        z.extractall(ssp_dir)
    # libcosim indexes the components in the order of SystemStructure.ssd
    sources = [e.get("source") for e in ElementTree.parse(ssp_dir / "SystemStructure.ssd").iter()
               if e.tag.endswith("}Component") and e.get("source", "").endswith(".fmu")]
    assert sources, "the SSP holds no FMU component"
    fmus = [Fmu(Path(src).stem, ssp_dir / src) for src in sources]
    toks = [f"{i}:R:{v.valueReference}" for i, f in enumerate(fmus) for v in f.outputs if v.type == "Real"]
    run = HostRun([hosts["cosim"], "ssp", ssp_dir, H, STEPS, *toks], _env(ADCS_FMU_PYTHON=sys.executable))
    assert run.returncode == 0 and run.done and not run.errors, run.text
    assert "No such variable" not in run.text  # each binding holds its component's names only
    assert len(run.rows) == STEPS and all(math.isfinite(x) for row in run.rows for x in row)


# ---------------------------------------------------------------------------- finding Python
def _no_python_path() -> str:
    """A PATH whose python3, if any, has no numpy (the system's, here), so only the
    mechanism under test can succeed."""
    return os.pathsep.join(p for p in ("/usr/bin", "/bin") if Path(p).is_dir())


def test_python_from_resources_python_host_txt(hosts, tmp_path):
    from fmus.native.deploy import deploy
    fmu = Fmu("Plant", shutil.copyfile(fmu_path("Plant"), tmp_path / "Plant.fmu"))
    deploy(fmu.path, sys.executable)
    run = HostRun([hosts["mini"], fmu.unzipped(tmp_path / "x"), "Plant", fmu.md.guid, H, 2, *fmu.tokens({})],
                  _env(PATH=_no_python_path()))
    assert run.returncode == 0 and run.done and not run.statuses and len(run.rows) == 3, run.text


def test_python3_on_path(hosts, tmp_path):
    fmu = Fmu("Plant")
    path = os.pathsep.join([str(Path(sys.prefix) / "bin"), _no_python_path()])
    run = HostRun([hosts["mini"], fmu.unzipped(tmp_path), "Plant", fmu.md.guid, H, 2, *fmu.tokens({})],
                  _env(PATH=path))
    assert run.returncode == 0 and run.done and not run.statuses and len(run.rows) == 3, run.text


@pytest.fixture(scope="module")
def python_without_numpy(tmp_path_factory) -> Path:
    venv = tmp_path_factory.mktemp("venv") / "bare"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    return venv


@pytest.mark.parametrize("case", ["nonexistent", "no numpy"])
def test_clear_error_without_a_usable_python(hosts, tmp_path, python_without_numpy, case):
    target = str(tmp_path / "no" / "such" / "python") if case == "nonexistent" else str(python_without_numpy)
    expected = "no such interpreter" if case == "nonexistent" else "numpy is not installed"
    fmu = Fmu("Plant")
    env = _env(ADCS_FMU_PYTHON=target)
    run = HostRun([hosts["mini"], fmu.unzipped(tmp_path), "Plant", fmu.md.guid, H, 2], env)
    assert run.returncode == 0 and run.done and run.null, run.text
    (log,) = run.logs
    assert log.startswith("LOG Error ") and "ADCS_FMU_PYTHON" in log and target in log and expected in log
    if "cosim" in hosts:
        run = HostRun([hosts["cosim"], "fmu", fmu.path, H, 2], env)
        assert run.returncode == 0 and run.done and run.errors, run.text
        assert expected in run.text and target in run.text


# ---------------------------------------------------------------------------- FMI statuses
NAN_PARAMETER = {"J_B[1,1]": float("nan")}


def _names_the_cause(text: str, name: str) -> bool:
    return name in text and "nan" in text and "finite" in text


def test_fmu_error_is_fmi2error_in_fmpy():
    run = FmuRunner.__new__(FmuRunner)  # keep the runner, for its log, when __init__ raises
    with pytest.raises(FMICallException) as exc:
        FmuRunner.__init__(run, "Plant", NAN_PARAMETER)
    assert exc.value.status == 3 and run.statuses == [3, 3]
    assert _names_the_cause(run.messages[0], "J_B") and "fmi2ExitInitializationMode" in run.messages[1]


def test_after_an_fmu_error_calls_are_refused_without_crashing():
    with FmuRunner("Plant") as run:
        run.set({"m_cmd_B[1]": float("nan")})
        with pytest.raises(FMICallException) as exc:
            run.step(H)
        assert exc.value.status == 3 and "input m_cmd_B = nan is invalid" in run.messages[-2]
        for call in (lambda: run.slave.getReal([0]), lambda: run.slave.doStep(0.0, H), run.slave.terminate):
            with pytest.raises(FMICallException) as exc:
                call()
            assert exc.value.status == 3 and "refused" in run.messages[-1]
    # leaving the block freed the instance: pythonfmu's own binary may crash there


def test_other_python_exception_stays_fatal():
    with FmuRunner("Plant") as run:
        with pytest.raises(FMICallException) as exc:
            run.slave.getString([10**6])  # no such value reference: IndexError, not an FmuError
        run.failed = exc.value.status
        assert exc.value.status == 4 and "list index out of range" in run.messages[-1]


def test_loader_serves_get_and_set_from_the_value_list():
    """After initialisation the loader reads and writes the adapter's value list itself
    (fmi2_loader.c, "fast variable access"): a bad value reference or type is then its own
    fmi2Error (pythonfmu's path would raise in Python: fmi2Fatal) and the instance goes on."""
    with FmuRunner("Plant") as run:
        vr = run.vars["m_cmd_B[1]"].valueReference
        run.slave.setReal([vr], [0.01])
        assert run.slave.getReal([vr]) == [0.01]
        for call, what in ((lambda: run.slave.getReal([10**6]), "value reference 1000000 does not exist"),
                           (lambda: run.slave.setReal([10**6], [1.0]), "value reference 1000000 does not exist"),
                           (lambda: run.slave.getInteger([vr]), f"value reference {vr} is not of this type")):
            with pytest.raises(FMICallException) as exc:
                call()
            assert exc.value.status == 3 and what in run.messages[-1]
        run.step(H)
        assert run.get_vec("m_B")[0] == pytest.approx(0.01)
        assert sys._adcs_fmu_values == {}  # the hand-over request was taken out again


def test_reset_and_set_state_recover_after_an_error():
    fmu = Fmu("Plant")
    vr = fmu.vars["m_cmd_B[1]"].valueReference
    outs = [v.valueReference for v in fmu.outputs if v.type == "Real"]
    with FmuRunner("Plant") as clean:
        clean.step(H)
        expected = clean.slave.getReal(outs)
    with FmuRunner("Plant") as run:
        state = run.slave.getFMUstate()
        run.slave.setReal([vr], [float("nan")])
        with pytest.raises(FMICallException) as exc:
            run.step(H)
        assert exc.value.status == 3
        run.slave.setFMUstate(state)  # re-creates the instance, then restores the state
        run.slave.setReal([vr], [0.0])
        run.slave.doStep(0.0, H)
        assert run.slave.getReal(outs) == expected
        run.slave.freeFMUstate(state)
        run.slave.reset()
        run.slave.setupExperiment(startTime=0.0)
        run.slave.enterInitializationMode()
        run.slave.exitInitializationMode()
        run.slave.doStep(0.0, H)
        assert run.slave.getReal(outs) == expected


def test_fmu_error_is_fmi2error_in_the_mini_host(hosts, tmp_path):
    fmu = Fmu("Plant")
    run = HostRun([hosts["mini"], fmu.unzipped(tmp_path), "Plant", fmu.md.guid, H, 2, *fmu.tokens(NAN_PARAMETER)],
                  _env(ADCS_FMU_PYTHON=sys.executable))
    assert run.returncode == 0 and run.done, run.text
    assert run.statuses == [["fmi2ExitInitializationMode", "3"]]
    assert run.logs[0].startswith("LOG Error ") and _names_the_cause(run.logs[0], "J_B")


@needs_libcosim
def test_fmu_error_is_fmi2error_in_libcosim(hosts):
    # An input error at doStep: libcosim aborts the process on any error status from
    # fmi2ExitInitializationMode (an exception escapes its worker thread), see README.md.
    fmu = Fmu("Plant")
    nan_input = f"o:{fmu.vars['m_cmd_B[1]'].valueReference}=nan"  # set after the first step
    run = HostRun([hosts["cosim"], "fmu", fmu.path, H, 3, nan_input, *fmu.tokens({})],
                  _env(ADCS_FMU_PYTHON=sys.executable))
    assert run.returncode == 0 and run.done, run.text
    assert "[FMI status=error, category=logStatusError]" in run.text and "m_cmd_B = nan" in run.text
    assert "status=fatal" not in run.text and "Model error" in run.errors[0] and len(run.rows) == 1
