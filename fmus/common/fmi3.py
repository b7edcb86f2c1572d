"""The FMI 3.0 co-simulation adapter (pythonfmu3): the same interface tables and model cores
as the FMI 2.0 adapter (fmi.py), with vectors and matrices as FMI 3.0 arrays.

Value references: 0 is `time` (FMI 3.0 requires the independent variable); then one per
interface variable, in table order, an array variable covering all its elements (row-major
for matrices). Values live in one flat list, as in fmi.py. The modelDescription is written
at build time by fmus/build_fmi3.py from the interface table.
"""
from __future__ import annotations

import math
import pickle
import traceback

from pythonfmu3 import Fmi3Slave
from pythonfmu3.enums import Fmi3Status
from pythonfmu3.fmi3slave import Fmi3StepResult

from .interface import FmuError, InputError, Interface, ParameterError


class AdcsSlave3(Fmi3Slave):
    """Base of the FMI 3.0 slaves. A subclass sets `interface` and `model_class` only."""

    interface: Interface
    model_class: type
    fmu_version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        itf = self.interface
        self.description = itf.description
        self.values = itf.start_values()
        self.model = None
        self.time = 0.0
        # value reference -> slice of self.values (vr 0 is time)
        self._slices = [None] + [slice(itf.vr_of[v.name].start, itf.vr_of[v.name].stop)
                                 for v in itf.variables]
        self._params = itf.compile("parameter")
        self._inputs = itf.compile("input")
        self._outputs = itf.compile("output")
        self._real_inputs = [(n, s) for n, v, s in self._inputs if v.type == "Real"]

    # ---------------------------------------------------------------- errors
    def _fail(self, err: Exception, where: str):
        if isinstance(err, FmuError):
            msg = f"{self.instance_name}: {err}"
        else:
            msg = f"{self.instance_name}: internal error in {where}: {err!r}\n{traceback.format_exc()}"
        self.log(msg, Fmi3Status.error)
        raise FmuError(msg) from None

    # ---------------------------------------------------------------- life cycle
    def setup_experiment(self, start_time):
        self.time = float(start_time)

    def exit_initialization_mode(self):
        try:
            v = self.values
            params = {}
            for name, var, sl in self._params:
                flat = v[sl]
                if var.type == "Real" and not all(math.isfinite(x) for x in flat):
                    raise ParameterError(name, var.group(flat), "finite numbers")
                params[name] = var.group(flat)
            self.model = self.model_class(params, self.time, self._gather())
            self._scatter(self.model.outputs())
        except Exception as err:  # noqa: BLE001 - every error becomes an FMI status
            self._fail(err, "initialisation")

    def do_step(self, current_time, step_size, no_set_fmu_state_prior=False):
        try:
            if self.model is None:
                raise FmuError("doStep called before initialisation")
            if abs(current_time - self.time) > 1e-9 * max(1.0, abs(self.time)):
                # also catches a start time other than 0: pythonfmu3 0.3.4 does not pass
                # fmi3EnterInitializationMode's startTime on to Python
                raise FmuError(f"doStep at t = {current_time!r} s, but the FMU is at t = "
                               f"{self.time!r} s (FMI 3.0 builds start at t = 0)")
            v = self.values
            for name, sl in self._real_inputs:
                for x in v[sl]:
                    if not math.isfinite(x):
                        raise InputError(name, x)
            self._scatter(self.model.step(current_time, step_size, self._gather()))
            self.time = current_time + step_size
        except Exception as err:  # noqa: BLE001
            self._fail(err, f"doStep at t = {current_time!r} s")
        return Fmi3StepResult()

    def _gather(self) -> dict:
        v = self.values
        return {name: (v[sl.start] if not var.shape else var.group(v[sl]))
                for name, var, sl in self._inputs}

    def _scatter(self, outputs: dict):
        v = self.values
        for name, var, sl in self._outputs:
            x = outputs[name]
            if var.shape:
                v[sl] = [e for row in x for e in row] if len(var.shape) == 2 else x
            else:
                v[sl.start] = x

    # ---------------------------------------------------------------- variable access
    def _get(self, vrs):
        out = []
        for vr in vrs:
            if vr == 0:
                out.append(self.time)
            else:
                out.extend(self.values[self._slices[vr]])
        return out

    def _set(self, vrs, values):
        k = 0
        for vr in vrs:
            sl = self._slices[vr]
            n = sl.stop - sl.start
            self.values[sl] = values[k:k + n]
            k += n

    get_float64 = get_int32 = get_boolean = get_string = _get
    set_float64 = set_int32 = set_boolean = set_string = _set

    # ---------------------------------------------------------------- FMU state
    def _get_fmu_state(self):
        return pickle.dumps((self.values, self.model, self.time), protocol=5)

    def _set_fmu_state(self, state):
        values, self.model, self.time = pickle.loads(state)
        self.values[:] = values

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        return state

    @staticmethod
    def _fmu_state_from_bytes(state) -> bytes:
        return bytes(state)
