"""FMI 3.0 builds (issue 7, item 8): the same model cores and interface tables packed with
pythonfmu3 (fmus/build_fmi3.py, fmus/common/fmi3.py) give, through fmpy's FMI 3.0 interface,
the same bits as the FMI 2.0 FMUs for the same parameters and prescribed inputs.
"""
import subprocess
import sys
import zipfile

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from fmu_harness import ROOT, FmuRunner
from test_interop_state import CASES, Stepper

pytest.importorskip("pythonfmu3")
from fmus.plant.interface import PLANT  # noqa: E402
from fmus.sensors.interface import SENSORS  # noqa: E402
from fmus.adcs_fsw.interface import ADCS_FSW  # noqa: E402

TABLES = {"Plant": PLANT, "Sensors": SENSORS, "AdcsFsw": ADCS_FSW}
H, N = 0.1, 300
PARAMS = {"Plant": {"J_B[1,2]": 0.002, "J_B[2,1]": 0.002, "wheel_J[3]": 2.5e-5, "j2_on": False},
          "Sensors": {"seed": 5, "st_on": True, "css_normals_B[1,1]": 0.8, "css_normals_B[1,2]": 0.6},
          "AdcsFsw": {"mode_initial": 1, "acq_persistence": 10.0, "epoch_utc": "2026-03-20T00:00:00Z"}}


def _build(module, out):
    """Build in a child process: an in-process build would import the FMUs' packages into
    this interpreter, where the FMUs then run (the trap test_interop_isolation.py covers)."""
    subprocess.run([sys.executable, "-m", module, "--out", str(out), *TABLES], cwd=ROOT,
                   check=True, capture_output=True)
    return {n: out / f"{n}.fmu" for n in TABLES}


@pytest.fixture(scope="module")
def fmus3(tmp_path_factory):
    return _build("fmus.build_fmi3", tmp_path_factory.mktemp("fmus3"))


@pytest.fixture(scope="module")
def fmus2(tmp_path_factory):
    """FMI 2.0 builds of the same sources, now (build/fmus may lag behind the sources)."""
    return _build("fmus.build", tmp_path_factory.mktemp("fmus2"))


class Fmi3Runner:
    """One FMI 3.0 instance set by FMI 2.0 scalar names (w_BI_B[2]) mapped onto arrays."""

    def __init__(self, path, table, params):
        self.table, self.log = table, []
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.flat = {v.name: v.flat_start() for v in table.variables}
        self.fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmi3")
        self.fmu.instantiate(loggingOn=True, logMessage=lambda *a: self.log.append(a[-1]))
        self.fmu.enterInitializationMode(startTime=0.0)
        self.set(params)
        self.time = 0.0

    def set(self, scalars: dict):
        touched = set()
        for name, x in scalars.items():
            base = name.split("[")[0]
            var = self.table.by_name[base]
            self.flat[base][var.scalar_names().index(name)] = x
            touched.add(var)
        for var in touched:
            vals, vr = self.flat[var.name], [self.vr[var.name]]
            if var.type == "Real":
                self.fmu.setFloat64(vr, [float(x) for x in vals])
            elif var.type == "Integer":
                self.fmu.setInt32(vr, [int(x) for x in vals])
            elif var.type == "Boolean":
                self.fmu.setBoolean(vr, [bool(x) for x in vals])
            else:
                self.fmu.setString(vr, [str(x) for x in vals])

    def outputs(self):
        res = {"Real": [], "Integer": [], "Boolean": []}
        get = {"Real": self.fmu.getFloat64, "Integer": self.fmu.getInt32, "Boolean": self.fmu.getBoolean}
        for var in self.table.of("output"):
            res[var.type] += get[var.type]([self.vr[var.name]], var.size)
        return tuple(tuple(res[t]) for t in ("Real", "Integer", "Boolean"))

    def step(self):
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=H)
        self.time += H


@pytest.mark.parametrize("name", list(TABLES))
def test_fmi3_build_validates(fmus3, name):
    assert validate_fmu(str(fmus3[name])) == []      # includes the FMI 3.0 XML schema
    md = read_model_description(str(fmus3[name]))
    assert md.fmiVersion == "3.0"
    cs = md.coSimulation
    assert (cs.canGetAndSetFMUstate, cs.canSerializeFMUstate) == (True, True)  # fmpy spells both FMI versions so
    w = {v.name: v for v in md.modelVariables}
    arr = next(v for v in TABLES[name].variables if len(v.shape) == 1)
    assert [d.start for d in w[arr.name].dimensions] == [arr.shape[0]]
    with zipfile.ZipFile(fmus3[name]) as z:
        assert f"binaries/x86_64-linux/{name}.so" in z.namelist()
        assert "documentation/index.html" in z.namelist()


@pytest.mark.parametrize("name", list(TABLES))
def test_fmi3_gives_the_fmi2_bits(fmus3, fmus2, name):
    inputs = CASES[name][0]
    with FmuRunner(fmus2[name], PARAMS[name], inputs=inputs(0.0)) as f2:
        st = Stepper(f2, inputs)
        ref = [st.outputs()] + st.run(N)
    f3 = Fmi3Runner(fmus3[name], TABLES[name], PARAMS[name])
    try:
        f3.set(inputs(0.0))
        f3.fmu.exitInitializationMode()
        rows = [f3.outputs()]
        for _ in range(N):
            f3.set(inputs(f3.time))
            f3.step()
            rows.append(f3.outputs())
        # FMI 3.0 state: serialise, run on, restore, run again
        blob = f3.fmu.serializeFMUState(f3.fmu.getFMUState())
        t = f3.time
        f3.step()
        after = f3.outputs()
        f3.fmu.setFMUState(f3.fmu.deserializeFMUState(blob))
        f3.time = t
        f3.step()
        assert f3.outputs() == after
        f3.fmu.terminate()
        f3.fmu.freeInstance()
    except Exception:
        print("\n".join(map(str, f3.log)))
        raise
    assert len(rows) == len(ref)
    for k, (a, b) in enumerate(zip(rows, ref)):
        assert a == b, f"{name}: first difference at step {k}"


def test_fmi3_start_time_other_than_zero_is_refused_with_a_message(fmus3):
    """pythonfmu3 0.3.4 drops fmi3EnterInitializationMode's startTime; the adapter refuses
    the first step rather than run with a wrong clock. In a child process: after fmi3Fatal
    the instance must not be used again, not even freed."""
    code = (
        "import sys\n"
        "from fmpy import extract, read_model_description\n"
        "from fmpy.fmi3 import FMU3Slave\n"
        "p = sys.argv[1]; md = read_model_description(p); log = []\n"
        "f = FMU3Slave(guid=md.guid, unzipDirectory=extract(p), modelIdentifier='Sensors', instanceName='x')\n"
        "f.instantiate(loggingOn=True, logMessage=lambda *a: log.append(a[-1].decode()))\n"
        "f.enterInitializationMode(startTime=5.0); f.exitInitializationMode()\n"
        "try:\n    f.doStep(5.0, 0.1)\nexcept Exception as e:\n    print('status', e.status)\n"
        "print('\\n'.join(log))\n")
    out = subprocess.run([sys.executable, "-c", code, str(fmus3["Sensors"])], capture_output=True,
                         text=True, timeout=120).stdout
    assert "status 4" in out or "status 3" in out
    assert "doStep at t = 5.0 s, but the FMU is at t = 0.0 s (FMI 3.0 builds start at t = 0)" in out
