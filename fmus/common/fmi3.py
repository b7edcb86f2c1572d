"""The FMI 3.0 co-simulation adapter (pythonfmu3): the same interface tables and model cores
as the FMI 2.0 adapter (fmi.py), with vectors and matrices as FMI 3.0 arrays.

Value references: 0 is `time` (FMI 3.0 requires the independent variable); then one per
interface variable, in table order, an array variable covering all its elements (row-major
for matrices). Values live in one flat list, as in fmi.py. The modelDescription is written
at build time by fmus/build_fmi3.py from the interface table.
"""
from __future__ import annotations

from pythonfmu3 import Fmi3Slave
from pythonfmu3.enums import Fmi3Status
from pythonfmu3.fmi3slave import Fmi3StepResult

from .interface import FmuError
from .model_core import ModelCore


class AdcsSlave3(ModelCore, Fmi3Slave):
    """Base of the FMI 3.0 slaves. A subclass sets `interface` and `model_class` only."""

    fmu_version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        itf = self.interface
        self.description = itf.description
        self._setup_core()
        self.time = 0.0
        # value reference -> slice of self.values (vr 0 is time)
        self._slices = [None] + [slice(itf.vr_of[v.name].start, itf.vr_of[v.name].stop)
                                 for v in itf.variables]

    def _fail(self, err: Exception, where: str):
        msg = self._failure_message(err, where)
        self.log(msg, Fmi3Status.error)
        raise FmuError(msg) from None

    # ---------------------------------------------------------------- life cycle
    def setup_experiment(self, start_time):
        self.time = float(start_time)

    def exit_initialization_mode(self):
        try:
            self.model = self.model_class(self._parameters(), self.time, self._gather())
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
            self._check_inputs()
            self._step(current_time, step_size)
            self.time = current_time + step_size
        except Exception as err:  # noqa: BLE001
            self._fail(err, f"doStep at t = {current_time!r} s")
        return Fmi3StepResult()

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
        return self._dump_state(self.time)

    def _set_fmu_state(self, state):
        self.time = self._load_state(state)
