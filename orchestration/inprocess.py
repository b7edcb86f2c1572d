"""The in-process binding: the master drives each FMU's own Python slave directly, with no
FMI in between (and, where it can, runs its loop in C over the models' compiled steps:
orchestration/fused.py, which starts from the slaves this binding initialised).

`InProcessSlave(info)` stands in for fmpy's FMU2Slave in orchestration.master: the same list
calls (initialisation and events) and the same low-level calls on ctypes arrays (the loop),
so the master, its buses and its sweep order are shared and only the binding differs. The
slave class is imported from the FMU's own resources/ (pythonfmu's slavemodule.txt names the
script), i.e. the very code the FMU runs, not today's fmus/ tree: a run in-process is
bit-identical to the same run through the FMUs.

Values cross the binding as pythonfmu 0.7.0's binary converts them (PySlaveInstance.cpp):
  set Real     C double -> Python float        get Real     PyFloat_AsDouble
  set Integer  C int -> Python int             get Integer  C int (ctypes, as PyLong_AsLong)
  set Boolean  fmi2Boolean -> PyBool_FromLong  get Boolean  PyObject_IsTrue -> 0 / 1
  set String   bytes -> str                    get String   str
struct's "d" and "i" codes use the same C conversions (PyFloat_AsDouble, an int), so packing
a slave's list into the master's ctypes array is the binary's loop; our adapters hand their
value list over at initialisation (see the low-level calls), as to our native loader. Statuses are those of our native loader
(fmus/native): an FmuError of the adapter (its cause logged at fmi2Error) is fmi2Error, any
other exception fmi2Fatal, a do_step returning False fmi2Discard; each raises fmpy's
FMICallException, as fmpy does for a failed call. The low-level calls return fmi2OK otherwise,
as the C functions they stand in for return their status.
"""
from __future__ import annotations

import ctypes
import importlib
import operator
import struct
import sys
import threading
from pathlib import Path

from fmpy.fmi1 import FMICallException
from pythonfmu import Fmi2Slave

from .errors import ScenarioError

_OK, _DISCARD, _ERROR, _FATAL = 0, 2, 3, 4
_LABEL = {_ERROR: "fmi2Error", _FATAL: "fmi2Fatal"}


def slave_class(info) -> type:
    """The pythonfmu slave class packed in component `info`'s FMU, imported as pythonfmu's
    binary imports it (resources/ on sys.path, the module slavemodule.txt names)."""
    resources = Path(info.unzip_dir) / "resources"
    marker = resources / "slavemodule.txt"
    if not marker.exists():
        raise ScenarioError(f"component {info.name} ({info.source}) is not a Python (pythonfmu) "
                            "FMU: it cannot run in-process; use engine 'fmi'")
    module_name = marker.read_text().splitlines()[0].strip()
    # the packages are named by their sources' hash: one already imported is the same code
    sys.path.insert(0, str(resources))
    try:
        module = importlib.import_module(module_name)
    finally:
        sys.path.remove(str(resources))
    cls = getattr(module, info.model_identifier, None)
    if not (isinstance(cls, type) and issubclass(cls, Fmi2Slave)):
        raise ScenarioError(f"component {info.name}: {module_name} defines no Fmi2Slave class "
                            f"{info.model_identifier}")
    return cls


class InProcessSlave:
    """One FMU instance as its Python slave object, behind FMU2Slave's calls."""

    def __init__(self, info):
        self.info = info
        self.cls = slave_class(info)
        self.slave = None
        self.component = None   # the master passes it back on every low-level call
        self._log = None
        self._plans: dict[int, tuple] = {}  # id(value array) -> see _plan
        self.values = None      # the adapter's value list, once handed over

    # ---------------------------------------------------------------- calls and statuses
    def _call(self, function: str, method, *args):
        """One FMI call: the slave's method, its log passed on, exceptions as FMI statuses."""
        slave = self.slave
        try:
            result = method(*args)
        except Exception as err:  # noqa: BLE001 - every exception becomes an FMI status
            status = _ERROR if self._flush() or type(err).__name__ == "FmuError" else _FATAL
            self._log(status, f"{function} failed ({_LABEL[status]}): " +
                      ("the model rejected the call, cause logged above" if status == _ERROR
                       else f"unexpected Python exception: {err!r}"))
            raise FMICallException(function, status) from None
        if slave.log_queue:
            self._flush()
        return result

    def _flush(self) -> bool:
        """Pass the slave's queued log messages on; True if one was at error level."""
        queue, error = self.slave.log_queue, False
        for msg in queue:
            status = int(msg.status)
            error |= status == _ERROR
            self._log(status, msg.msg)
        queue.clear()
        return error

    # ---------------------------------------------------------------- life cycle
    def instantiate(self, logger):
        """`logger(status, text)` receives the instance's log messages."""
        self._log = logger
        self.slave = self.cls(instance_name=self.info.name,
                              resources=str(Path(self.info.unzip_dir) / "resources"), visible=False)
        self.component = self.slave

    def setupExperiment(self, startTime=0.0, stopTime=None, tolerance=None):
        self._call("fmi2SetupExperiment", self.slave.setup_experiment, float(startTime),
                   None if stopTime is None else float(stopTime),
                   None if tolerance is None else float(tolerance))

    def enterInitializationMode(self):
        self._call("fmi2EnterInitializationMode", self.slave.enter_initialization_mode)

    def exitInitializationMode(self):
        requests = sys.__dict__.setdefault("_adcs_fmu_values", {})
        me = threading.get_ident()
        requests[me] = False
        try:
            self._call("fmi2ExitInitializationMode", self.slave.exit_initialization_mode)
        finally:
            handed = requests.pop(me, False)
        self.values = handed if isinstance(handed, list) else None

    def terminate(self):
        self._call("fmi2Terminate", self.slave.terminate)

    def freeInstance(self):
        self.slave = self.component = self.values = None

    # ---------------------------------------------------------------- list API (fmpy's)
    def setReal(self, vr, values):
        self._call("fmi2SetReal", self.slave.set_real, list(vr), [float(x) for x in values])

    def setInteger(self, vr, values):
        self._call("fmi2SetInteger", self.slave.set_integer, list(vr), [int(x) for x in values])

    def setBoolean(self, vr, values):
        self._call("fmi2SetBoolean", self.slave.set_boolean, list(vr), [bool(x) for x in values])

    def setString(self, vr, values):
        self._call("fmi2SetString", self.slave.set_string, list(vr), [str(x) for x in values])

    def getReal(self, vr):
        return [float(x) for x in self._call("fmi2GetReal", self.slave.get_real, list(vr))]

    def getInteger(self, vr):
        return [int(x) for x in self._call("fmi2GetInteger", self.slave.get_integer, list(vr))]

    def getBoolean(self, vr):
        return [1 if x else 0 for x in self._call("fmi2GetBoolean", self.slave.get_boolean, list(vr))]

    def getString(self, vr):
        return [str(x) for x in self._call("fmi2GetString", self.slave.get_string, list(vr))]

    # ---------------------------------------------------------------- low-level (the loop)
    # (component, vr array, n, value array) as fmpy's fmi2Get*/fmi2Set*. The master passes
    # the same arrays every step, so each gets its plan once. Once initialised, an adapter of
    # ours hands its value list over (fmus/common/fmi.py _hand_over, the protocol our native
    # loader uses): the values are then read and written there, as the loader does, and
    # only a slave that handed nothing over is called.
    def _plan(self, vr, n: int, values, code: str):
        """(vr, value array, value references as a list, a struct of n `code` values, a buffer on
        `values`, the value-list reader, the value-list runs (slice, first, end)) for a ctypes
        array or a pointer to n values, built at the first call. The plan holds both arrays, so
        their ids are not reused while it is cached."""
        plan = self._plans.get(id(values))
        if plan is None or plan[0] is not vr:
            buffer = values if isinstance(values, ctypes.Array) else \
                (values._type_ * n).from_address(ctypes.addressof(values.contents))
            vrs = list(vr[:n])
            take = operator.itemgetter(*vrs) if n > 1 else (lambda v, i=vrs[0]: (v[i],))
            plan = self._plans[id(values)] = (vr, values, vrs, struct.Struct(f"={n}{code}"), buffer, take,
                                              _runs(vrs))
        return plan

    def _read(self, vr, n, values, code, function, method, convert):
        _, _, vrs, fmt, buf, take, _ = self._plan(vr, n, values, code)
        got = take(self.values) if self.values is not None else self._call(function, method, vrs)
        fmt.pack_into(buf, 0, *(got if convert is None else [convert(x) for x in got]))
        return _OK

    def _write(self, vr, n, values, code, function, method, convert):
        _, _, vrs, fmt, buf, _, runs = self._plan(vr, n, values, code)
        x = fmt.unpack_from(buf) if convert is None else [convert(v) for v in fmt.unpack_from(buf)]
        if self.values is None:
            self._call(function, method, vrs, list(x))
        else:
            target = self.values
            for sl, a, b in runs:
                target[sl] = x[a:b]
        return _OK

    def fmi2GetReal(self, c, vr, n, values):
        return self._read(vr, n, values, "d", "fmi2GetReal", c.get_real, None)

    def fmi2GetInteger(self, c, vr, n, values):
        return self._read(vr, n, values, "i", "fmi2GetInteger", c.get_integer, None)

    def fmi2GetBoolean(self, c, vr, n, values):
        return self._read(vr, n, values, "i", "fmi2GetBoolean", c.get_boolean, _truth)

    def fmi2SetReal(self, c, vr, n, values):
        return self._write(vr, n, values, "d", "fmi2SetReal", c.set_real, None)

    def fmi2SetInteger(self, c, vr, n, values):
        return self._write(vr, n, values, "i", "fmi2SetInteger", c.set_integer, None)

    def fmi2SetBoolean(self, c, vr, n, values):
        return self._write(vr, n, values, "i", "fmi2SetBoolean", c.set_boolean, bool)

    def fmi2DoStep(self, c, t, h, no_set_fmu_state_prior):
        if not self._call("fmi2DoStep", c.do_step, t, h):
            self._log(_DISCARD, "fmi2DoStep returned fmi2Discard")
            raise FMICallException("fmi2DoStep", _DISCARD)
        return _OK


def _truth(x) -> int:
    return 1 if x else 0  # PyObject_IsTrue, as pythonfmu reads a Boolean


def _runs(vrs: list[int]) -> list[tuple[slice, int, int]]:
    """Consecutive value references as (slice of the value list, first, end in vrs)."""
    runs, a = [], 0
    for k in range(1, len(vrs) + 1):
        if k == len(vrs) or vrs[k] != vrs[k - 1] + 1:
            runs.append((slice(vrs[a], vrs[k - 1] + 1), a, k))
            a = k
    return runs
