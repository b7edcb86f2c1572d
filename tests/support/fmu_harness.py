"""Drive one FMU alone through fmpy with prescribed inputs, as the tests do.

    with FmuRunner("Plant", {"J_B[1,1]": 0.06}) as fmu:
        fmu.set({"tau_w_cmd[1]": 1e-4})
        fmu.step(0.1)
        w = fmu.get_vec("w_BI_B")

Status codes: fmpy raises FMICallException with `.status` (3 error, 4 fatal); `messages`
holds every log line the FMU sent, for checking that an error names its cause.
"""
from __future__ import annotations

import ctypes
import shutil
import tempfile
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, calloc, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free
from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
from fmpy.logging import addLoggerProxy

from support import ROOT

FMU_DIR = ROOT / "build" / "fmus"

_extracted: dict[str, str] = {}
# fmpy's addLoggerProxy keeps ONE logger for the whole process, the last one added, and calls it
# for every FMU 2.0 instance (fmpy's default callbacks too): it must outlive the runner that added it
_proxied_logger: list = []


def flat(values: dict) -> dict:
    """{'b': (1, 2), 'K': ((1, 2), (3, 4)), 'on': True} -> FMI structured names
    {'b[1]': 1, 'b[2]': 2, 'K[1,1]': 1, ..., 'on': True}."""
    out = {}
    for name, v in values.items():
        if isinstance(v, (tuple, list, np.ndarray)):
            for i, x in enumerate(v, 1):
                if isinstance(x, (tuple, list, np.ndarray)):
                    out.update({f"{name}[{i},{j}]": y for j, y in enumerate(x, 1)})
                else:
                    out[f"{name}[{i}]"] = x
        else:
            out[name] = v
    return out


def fmu_path(name: str) -> Path:
    p = FMU_DIR / f"{name}.fmu"
    if not p.exists():
        raise FileNotFoundError(f"{p} is missing: run `make build` first")
    return p


def _unzipdir(path: Path) -> str:
    key = str(path)
    if key not in _extracted:
        _extracted[key] = extract(str(path), tempfile.mkdtemp(prefix="fmu_test_"))
    return _extracted[key]


class FmuRunner:
    """One instance of an FMU, initialised with `params`, stepping from `start_time`."""

    def __init__(self, name_or_path, params: dict | None = None, start_time: float = 0.0,
                 inputs: dict | None = None, instance_name: str = "instance"):
        path = Path(name_or_path) if str(name_or_path).endswith(".fmu") else fmu_path(name_or_path)
        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: list[str] = []
        self.statuses: list[int] = []

        def logger(component, instance, status, category, message):
            self.messages.append(message.decode(errors="replace"))
            self.statuses.append(status)

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(cb))
        self._callbacks = cb  # keep the ctypes callbacks alive as long as the instance
        _proxied_logger[:] = [cb]   # and the logger fmpy's proxy calls until another replaces it

        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=_unzipdir(path),
                               modelIdentifier=self.md.coSimulation.modelIdentifier,
                               instanceName=instance_name)
        self.slave.instantiate(loggingOn=True, callbacks=cb)
        self.time = start_time
        self.failed = 0  # status of a failed call: after fmi2Fatal no further call is allowed
        try:
            self.slave.setupExperiment(startTime=start_time)
            self.slave.enterInitializationMode()
            self.set(params or {})
            self.set(inputs or {})
            self.slave.exitInitializationMode()
        except FMICallException as err:
            self.failed = err.status
            self.close()
            raise

    # ------------------------------------------------------------------ values by name
    def set(self, values: dict):
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Real":
                self.slave.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.slave.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.slave.setBoolean([v.valueReference], [bool(value)])
            else:
                self.slave.setString([v.valueReference], [str(value)])

    def get(self, name: str):
        v = self.vars[name]
        getter = {"Real": self.slave.getReal, "Integer": self.slave.getInteger,
                  "Boolean": self.slave.getBoolean, "String": self.slave.getString}[v.type]
        return getter([v.valueReference])[0]

    def get_vec(self, base: str) -> list:
        names = sorted((n for n in self.vars if n.startswith(base + "[")),
                       key=lambda n: [int(i) for i in n[len(base) + 1:-1].split(",")])
        return [self.get(n) for n in names]

    def set_vec(self, base: str, values):
        self.set({f"{base}[{k + 1}]": x for k, x in enumerate(values)})

    def step(self, h: float):
        try:
            self.slave.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        except FMICallException as err:
            self.failed = err.status
            raise
        self.time += h

    def close(self):
        """Terminate and free; after fmi2Fatal FMI 2.0 allows no call, not even
        fmi2FreeInstance (pythonfmu's binary crashes on it), so leave it to process exit."""
        if self.failed == 4 or self.slave is None:
            return
        slave, self.slave = self.slave, None
        if not self.failed:
            slave.terminate()
        slave.freeInstance()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def copy_fmu(name: str, dest: Path) -> Path:
    dst = Path(dest) / f"{name}.fmu"
    shutil.copyfile(fmu_path(name), dst)
    return dst


