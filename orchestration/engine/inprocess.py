"""Engine "inprocess": each component's model core called directly, without fmpy and without the
FMI layer: the FMU's own binary (binaries/linux64/<id>.so, so the very code the FMU runs) through
its adcs_* functions (fmus/core.py), which the FMI 2.0 functions of that binary only translate.
The results are the FMUs' bits.

`InProcessSlave(info)` stands in for fmpy's FMU2Slave in orchestration.engine.master: the same list
calls (initialisation and events), and under `dll` the low-level functions the master's loop
calls, with the FMI 2.0 signatures (the C loop, loop.c, calls them directly; `core_step` is the
core's doStep). A failed call raises fmpy's FMICallException with its status, as fmpy does.
"""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

from fmpy.fmi1 import FMICallException

from fmus.core import Core, CoreError, library
from orchestration.errors import ScenarioError


def core_library(info) -> Path:
    """The model core in component `info`'s FMU, or ScenarioError for an FMU that has none."""
    path = Path(info.unzip_dir) / "binaries" / "linux64" / f"{info.model_identifier}.so"
    try:
        library(path)
    except OSError:
        raise ScenarioError(f"component {info.name} ({info.source}) is not one of this project's native FMUs: "
                            "it cannot run in-process; use engine 'fmi'") from None
    return path


class InProcessSlave:
    """One model-core instance behind FMU2Slave's calls."""

    def __init__(self, info):
        self.info = info
        self.path = core_library(info)
        self.core = self.component = self.dll = self.core_step = None

    def _call(self, function: str, method, *args):
        try:
            return method(*args)
        except CoreError as err:
            raise FMICallException(function, err.status) from None

    def instantiate(self, logger):
        """`logger(status, text)` receives the instance's log messages."""
        self.core = Core(self.path, None, name=self.info.name, logging_on=True,
                         logger=lambda status, category, text: logger(status, text))
        lib = self.core.lib
        self.component = self.core.handle
        self.core_step = lib.adcs_do_step
        self.dll = SimpleNamespace(
            fmi2GetReal=lib.adcs_get_real, fmi2GetInteger=lib.adcs_get_integer, fmi2GetBoolean=lib.adcs_get_boolean,
            fmi2SetReal=lib.adcs_set_real, fmi2SetInteger=lib.adcs_set_integer, fmi2SetBoolean=lib.adcs_set_boolean,
            fmi2DoStep=lambda c, t, h, no_prior_state: lib.adcs_do_step(c, t, h))

    def setupExperiment(self, startTime=0.0, stopTime=None, tolerance=None):
        self._call("fmi2SetupExperiment", self.core.setup, float(startTime))

    def enterInitializationMode(self):
        self._call("fmi2EnterInitializationMode", self.core.enter_init)

    def exitInitializationMode(self):
        self._call("fmi2ExitInitializationMode", self.core.exit_init)

    def terminate(self):
        self._call("fmi2Terminate", self.core.terminate)

    def freeInstance(self):
        self.core = self.component = self.dll = self.core_step = None

    def _setter(typ):
        def set_values(self, vr, values):
            self._call(f"fmi2Set{typ}", self.core.set_vr, typ, list(vr), list(values))
        return set_values

    def _getter(typ):
        def get_values(self, vr):
            values = self._call(f"fmi2Get{typ}", self.core.get_vr, typ, list(vr))
            return [int(x) for x in values] if typ == "Boolean" else values
        return get_values

    setReal, setInteger, setBoolean, setString = _setter("Real"), _setter("Integer"), _setter("Boolean"), _setter("String")
    getReal, getInteger, getBoolean, getString = _getter("Real"), _getter("Integer"), _getter("Boolean"), _getter("String")
    del _setter, _getter
