"""pythonfmu slaves driven by an interface table: the Python flavour of our models, and the
base of a component prototyped in Python.

`CoreSlave`: our models' Python flavour. Every call goes to the model's C core (fmus/core.py)
in the FMU's resources/core/<platform>/, so it gives the native FMUs' bits; the core's log
messages go to pythonfmu's log with their status and category. A failed call raises after its
cause is logged at fmi2Error (pythonfmu turns the exception into a status; the FMU's linux64
binary, fmus/python/loader.c, reports it as fmi2Error).

`Prototype`: a component written in Python. A subclass sets `interface` (the socket it fills,
e.g. fmus.adcs_fsw.interface.ADCS_FSW) and implements `start(parameters, inputs)` and
`step(t, h, inputs) -> outputs`, with parameters, inputs and outputs as dicts keyed by the
variables' base names (a float, int, bool or str; a tuple for a vector; a tuple of rows for a
matrix). Non-finite inputs are refused before `step` is called and non-finite outputs after,
as the native FMUs do; an exception in `start` or `step` is the failed call's cause.
"""
from __future__ import annotations

import math
import pickle
import sys
from pathlib import Path

from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from ..common.interface import Interface
from ..core import Core, CoreError

# the core library of this platform, as packed by fmus/python/build.py
CORE_PLATFORM = {"linux": ("linux64", ".so"), "win32": ("win64", ".dll")}
_STATUS = {0: Fmi2Status.ok, 1: Fmi2Status.warning, 2: Fmi2Status.discard, 3: Fmi2Status.error,
           4: Fmi2Status.fatal}


class FmuError(Exception):
    """A failed call, its cause logged at fmi2Error."""


class _Slave(Fmi2Slave):
    interface: Interface
    fmu_version = "0.2.0"

    def _fail(self, message: str):
        self.log(f"{self.instance_name}: {message}", Fmi2Status.error, "logStatusError")
        raise FmuError(message) from None

    # a state is bytes already (pythonfmu's default would JSON-encode a dict of variable values)
    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        return state

    @staticmethod
    def _fmu_state_from_bytes(state) -> bytes:
        return bytes(state)


class CoreSlave(_Slave):
    """A model's C core behind pythonfmu. A subclass sets `interface` and `model_identifier`."""

    model_identifier: str

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        key = next((k for k in CORE_PLATFORM if sys.platform.startswith(k)), None)
        if key is None:
            raise RuntimeError(f"{self.model_identifier}: no core library for platform {sys.platform}")
        folder, ext = CORE_PLATFORM[key]
        lib = Path(self.resources) / "core" / folder / f"{self.model_identifier}{ext}"
        self.core = Core(lib, self.interface, name=self.instance_name, logging_on=True, logger=self._relay)
        self._types = {}
        for name, var, k in self.interface.scalars:
            self._types[self.interface.vr_of[var.name].start + k] = var.type

    def _relay(self, status: int, category: str, text: str):
        self.log(text, _STATUS.get(status, Fmi2Status.error), category)

    def _call(self, method, *args):
        try:
            return method(*args)
        except CoreError:
            raise FmuError("the call failed: cause logged above") from None

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._call(self.core.setup, float(start_time))

    def enter_initialization_mode(self):
        self._call(self.core.enter_init)

    def exit_initialization_mode(self):
        self._call(self.core.exit_init)

    def do_step(self, current_time, step_size):
        self._call(self.core.step, current_time, step_size)
        return True

    def terminate(self):
        self._call(self.core.terminate)

    def _get(self, typ, vrs):
        return self._call(self.core.get_vr, typ, list(vrs))

    def _set(self, typ, vrs, values):
        self._call(self.core.set_vr, typ, list(vrs), list(values))

    def get_real(self, vrs):
        return self._get("Real", vrs)

    def get_integer(self, vrs):
        return self._get("Integer", vrs)

    def get_boolean(self, vrs):
        return self._get("Boolean", vrs)

    def get_string(self, vrs):
        return self._get("String", vrs)

    def set_real(self, vrs, values):
        self._set("Real", vrs, values)

    def set_integer(self, vrs, values):
        self._set("Integer", vrs, values)

    def set_boolean(self, vrs, values):
        self._set("Boolean", vrs, values)

    def set_string(self, vrs, values):
        self._set("String", vrs, values)

    # the core's state is bytes already
    def _get_fmu_state(self):
        return self._call(self.core.get_state)

    def _set_fmu_state(self, state):
        self._call(self.core.set_state, bytes(state))


class Prototype(_Slave):
    """A component written in Python (see the module doc)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        itf = self.interface
        self.values = itf.start_values()
        self._start_time = 0.0
        self._started = False
        self._vars = {c: [(v, itf.vr_of[v.name]) for v in itf.of(c)] for c in ("parameter", "input", "output")}

    # ---------------------------------------------------------------- for subclasses
    def start(self, parameters: dict, inputs: dict) -> dict:
        """Check the parameters, set up the state; return the outputs at the start time."""
        raise NotImplementedError

    def step(self, t: float, h: float, inputs: dict) -> dict:
        """Advance from t to t + h with the inputs held; return the outputs at t + h."""
        raise NotImplementedError

    # ---------------------------------------------------------------- the FMI side
    def _group(self, causality: str) -> dict:
        return {v.name: v.group(self.values[r.start:r.stop]) for v, r in self._vars[causality]}

    def _checked_inputs(self) -> dict:
        for v, r in self._vars["input"]:
            if v.type == "Real":
                for x in self.values[r.start:r.stop]:
                    if not math.isfinite(x):
                        self._fail(f"input {v.name} = {x!r} is invalid: must be a finite number")
        return self._group("input")

    def _scatter(self, outputs: dict, where: str):
        for v, r in self._vars["output"]:
            flat = v.flat_start() if v.name not in outputs else (
                [outputs[v.name]] if not v.shape else [x for row in outputs[v.name]
                                                       for x in (row if isinstance(row, (tuple, list)) else [row])])
            if v.type == "Real" and not all(math.isfinite(x) for x in flat):
                self._fail(f"output {v.name} = {flat!r} is not finite {where}")
            self.values[r.start:r.stop] = flat

    def _run(self, where: str, fn, *args):
        try:
            return fn(*args)
        except FmuError:
            raise
        except Exception as err:  # noqa: BLE001 - every error of the user's code becomes a status
            self._fail(f"{where}: {type(err).__name__}: {err}")

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._start_time = float(start_time)

    def exit_initialization_mode(self):
        inputs = self._checked_inputs()
        self._scatter(self._run("initialisation", self.start, self._group("parameter"), inputs), "at initialisation")
        self._started = True

    def do_step(self, current_time, step_size):
        if not self._started:
            self._fail("doStep called before initialisation")
        inputs = self._checked_inputs()
        outputs = self._run(f"doStep at t = {current_time!r} s", self.step, current_time, step_size, inputs)
        self._scatter(outputs, f"after doStep at t = {current_time!r} s")
        return True

    def get_real(self, vrs):
        return [self.values[i] for i in vrs]

    get_integer = get_boolean = get_string = get_real

    def set_real(self, vrs, values):
        for i, x in zip(vrs, values):
            self.values[i] = x

    set_integer = set_boolean = set_string = set_real

    # the state is the whole object but pythonfmu's own bookkeeping
    def _get_fmu_state(self):
        return pickle.dumps({k: v for k, v in self.__dict__.items() if k not in ("vars", "log_queue")})

    def _set_fmu_state(self, state):
        self.__dict__.update(pickle.loads(state))
