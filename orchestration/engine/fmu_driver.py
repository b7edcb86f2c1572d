"""One FMU driven alone through fmpy, by variable name: how the test bench, the contract's smoke
run and the pytest plugin get into an FMU. It relies on the FMI 2.0 functions and the
modelDescription only, so it drives any vendor's FMU as it drives ours.

    with FmuDriver("Vendor.fmu", values={"w_BI_B": [0.01, 0.0, 0.0]}) as fmu:
        fmu.step(0.1)
        fmu.get("gyro_w_B")        # [x, y, z]: a vector by its base name
        fmu.messages               # [(status, text)] as the FMU logged them

A call that fails raises fmpy's FMICallException (`.status`: 3 error, 4 fatal); `status()`
makes a call and returns its status instead, for tests of the FMU's error behaviour.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from fmus.common.interface import flatten
from orchestration.engine.master import (  # fmpy has one logger per process: route by instance
    _LOGS,
    routed_callbacks,
)
from orchestration.engine.safe_archive import safe_extract
from orchestration.engine.values import scalar_names

ERROR, FATAL = 3, 4
_CAST = {"Real": float, "Integer": int, "Enumeration": int, "Boolean": bool, "String": str}


class FmuDriver:
    """One instance of the FMU at `path`, instantiated and (unless `initialise` is false)
    initialised at `start_time` with `values` (parameters and inputs by name)."""

    def __init__(self, path, *, values: dict | None = None, start_time: float = 0.0,
                 stop_time: float | None = None, initialise: bool = True,
                 instance_name: str = "under_test"):
        self.path = Path(path)
        self.md = read_model_description(str(self.path), validate=False)
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.name, self.source = instance_name, str(self.path)   # values.scalar_names' wording
        self.messages: list[tuple[int, str]] = []
        self.time = float(start_time)
        self.failed = 0        # the status of the first failed call
        self.phase = "loaded"  # then instantiated, initialisation, stepping
        self._tmp = tempfile.TemporaryDirectory(prefix="adcs_fmu_")
        self.slave = None
        try:
            unzipped = safe_extract(self.path, self._tmp.name)
            self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=str(unzipped),
                                   modelIdentifier=self.md.coSimulation.modelIdentifier,
                                   instanceName=instance_name)
            self._callbacks = routed_callbacks(self, self.messages)   # kept alive: the C side points into it
            self.slave.instantiate(loggingOn=True, callbacks=self._callbacks)
            self.phase = "instantiated"
            if initialise:
                self.initialise(values, stop_time)
        except BaseException:
            self.close()
            raise

    def initialise(self, values: dict | None = None, stop_time: float | None = None) -> None:
        self._guard(self.slave.setupExperiment, startTime=self.time, stopTime=stop_time)
        self._guard(self.slave.enterInitializationMode)
        self.phase = "initialisation"
        self.set(values or {})
        self._guard(self.slave.exitInitializationMode)
        self.phase = "stepping"

    # ------------------------------------------------------------------ values by name
    def names(self, name: str) -> list[str]:
        """The scalars `name` denotes: itself, or a vector's or matrix's elements in order."""
        return scalar_names(self, name)

    def set(self, values: dict) -> None:
        """Set {name: value}; a vector or matrix by its base name takes a (nested) sequence."""
        by_type: dict[str, tuple[list, list]] = {}
        for name, value in values.items():
            scalars = self.names(name)
            flat = list(flatten(value)) if len(scalars) > 1 or scalars[0] != name else [value]
            if len(flat) != len(scalars):
                raise ValueError(f"{name} has {len(scalars)} elements; got {len(flat)} value(s)")
            for n, x in zip(scalars, flat):
                sv = self.variables[n]
                vrs, xs = by_type.setdefault(sv.type, ([], []))
                vrs.append(sv.valueReference)
                xs.append(_CAST[sv.type](x))
        for t, (vrs, xs) in by_type.items():
            self._guard(self.setter(t), vrs, xs)

    def get(self, name: str):
        """A scalar's value, or a vector's (matrix's) values as a list in index order."""
        scalars = self.names(name)
        values = [self._get_one(n) for n in scalars]
        return values if len(scalars) > 1 or scalars[0] != name else values[0]

    def _get_one(self, name: str):
        sv = self.variables[name]
        x = self._guard(self.getter(sv.type), [sv.valueReference])[0]
        return x.decode() if isinstance(x, bytes) else bool(x) if sv.type == "Boolean" else x

    def setter(self, fmi_type: str):
        s = self.slave
        return {"Real": s.setReal, "Integer": s.setInteger, "Enumeration": s.setInteger,
                "Boolean": s.setBoolean, "String": s.setString}[fmi_type]

    def getter(self, fmi_type: str):
        s = self.slave
        return {"Real": s.getReal, "Integer": s.getInteger, "Enumeration": s.getInteger,
                "Boolean": s.getBoolean, "String": s.getString}[fmi_type]

    # ------------------------------------------------------------------ stepping, statuses
    def step(self, h: float) -> None:
        self._guard(self.slave.doStep, currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h

    def status(self, function: str, *args, **kwargs) -> int:
        """Call fmpy's FMU2Slave.`function` and return the FMI status (0 when it succeeds)."""
        try:
            self._guard(getattr(self.slave, function), *args, **kwargs)
        except FMICallException as err:
            return err.status
        return 0

    def _guard(self, call, *args, **kwargs):
        try:
            return call(*args, **kwargs)
        except FMICallException as err:
            self.failed = self.failed or err.status
            raise

    def cause(self, since: int = 0) -> str:
        """Of the messages logged from index `since` on, the first at error level (the cause:
        later lines tend to be a wrapper's summary), else the last; "" if none."""
        logged = self.messages[since:]
        errors = [text for status, text in logged if status >= ERROR]
        return errors[0] if errors else logged[-1][1] if logged else ""

    def close(self) -> None:
        """Terminate and free; after fmi2Fatal FMI 2.0 allows no call at all, not even
        fmi2FreeInstance, so such an instance is left to the process's exit."""
        slave, self.slave = self.slave, None
        if slave is not None and self.failed != FATAL and self.phase != "loaded":
            if self.phase == "stepping" and not self.failed:
                try:
                    slave.terminate()
                except FMICallException:
                    pass
            slave.freeInstance()
        _LOGS.pop(id(self), None)
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

