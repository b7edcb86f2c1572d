"""The native FMI 3.0 FMUs (build/fmus/fmi3): vectors and matrices as arrays, the same binary as
the FMI 2.0 FMUs, so through fmpy's FMI 3.0 interface they give the FMI 2.0 bits for the same
parameters and prescribed inputs, also from a start time other than zero; the FMI 3.0 state
round trip carries the whole state.
"""
import zipfile

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from fmus.adcs_fsw.interface import ADCS_FSW
from fmus.plant.interface import PLANT
from fmus.sensors.interface import SENSORS
from support.fmi_builds import project
from support.fmi_state import CASES, Stepper
from support.fmu_harness import FmuRunner

TABLES = {"Plant": PLANT, "Sensors": SENSORS, "AdcsFsw": ADCS_FSW}
H, N = 0.1, 300
PARAMS = {"Plant": {"J_B[1,2]": 0.002, "J_B[2,1]": 0.002, "wheel_J[3]": 2.5e-5, "j2_on": False},
          "Sensors": {"seed": 5, "st_on": True, "css_normals_B[1,1]": 0.8, "css_normals_B[1,2]": 0.6},
          "AdcsFsw": {"mode_initial": 1, "acq_persistence": 10.0, "epoch_utc": "2026-03-20T00:00:00Z"}}


class Fmi3Runner:
    """One FMI 3.0 instance set by FMI 2.0 scalar names (w_BI_B[2]) mapped onto arrays."""

    def __init__(self, path, table, params, start_time=0.0):
        self.table, self.log = table, []
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.flat = {v.name: v.flat_start() for v in table.variables}
        self.fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmi3")
        self.fmu.instantiate(loggingOn=True, logMessage=lambda *a: self.log.append(a[-1]))
        self.fmu.enterInitializationMode(startTime=start_time)
        self.set(params)
        self.time = start_time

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
def test_fmi3_fmu_validates_and_carries_arrays(name):
    path = project(name, "fmi3")
    assert validate_fmu(str(path)) == []      # includes the FMI 3.0 XML schema
    md = read_model_description(str(path))
    assert md.fmiVersion == "3.0"
    cs = md.coSimulation
    assert (cs.canGetAndSetFMUstate, cs.canSerializeFMUstate) == (True, True)  # fmpy spells both FMI versions so
    w = {v.name: v for v in md.modelVariables}
    arr = next(v for v in TABLES[name].variables if len(v.shape) == 1)
    assert [d.start for d in w[arr.name].dimensions] == [arr.shape[0]]
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        assert {f"binaries/x86_64-linux/{name}.so", f"binaries/x86_64-windows/{name}.dll",
                "sources/buildDescription.xml", "documentation/index.html"} <= names
        with zipfile.ZipFile(project(name, "fmi2")) as z2:   # one binary serves both versions
            assert z.read(f"binaries/x86_64-linux/{name}.so") == z2.read(f"binaries/linux64/{name}.so")


@pytest.mark.parametrize("start", [0.0, 1000.0])
@pytest.mark.parametrize("name", list(TABLES))
def test_fmi3_gives_the_fmi2_bits(name, start):
    inputs = CASES[name][0]
    with FmuRunner(project(name, "fmi2"), PARAMS[name], inputs=inputs(start), start_time=start) as f2:
        st = Stepper(f2, inputs)
        ref = [st.outputs()] + st.run(N)
    f3 = Fmi3Runner(project(name, "fmi3"), TABLES[name], PARAMS[name], start)
    try:
        f3.set(inputs(start))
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
