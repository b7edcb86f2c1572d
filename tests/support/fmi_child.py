"""Run one FMU call sequence in this (child) process and print what happened as JSON, so that a
crash shows as the child's signal instead of killing the test run.

    python fmi_child.py FMU SEQUENCE [logging]      # or, from a test: fmi_child.run(FMU, SEQUENCE, ...)

Sequences (each call's fmi status, 0 = OK .. 4 = Fatal, or "ok"):
  bad_input VALUE   initialise, step, set the first Real input to VALUE (nan, inf), doStep
                    three times, reset, initialise again and step once
  wrong_order       calls in states that do not allow them, and bad value references
  steps N [NAME=X]  set the named Real or Integer scalars (FMI 2.0 names) before initialising,
                    then take N steps of 0.1 s (for the log messages)
The output also lists every log message (status, category, text).
"""
from __future__ import annotations

import ctypes
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

# the calls of the wrong_order sequence that every FMU must refuse
REFUSED = ("doStep", "enterInitializationMode again", "setReal parameter after init", "setReal output",
           "getReal unknown vr", "doStep negative h", "doStep after error", "doStep at the wrong time",
           "doStep after terminate")


def run(fmu: Path, *args, timeout: float = 300) -> dict:
    """This file as a child process on `fmu` with the sequence `args`: its JSON answer."""
    r = subprocess.run([sys.executable, __file__, str(fmu), *args], capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"the child died (code {r.returncode}): {r.stderr[-2000:]}"
    return json.loads(r.stdout)


def open_fmu(path: str, logging: bool, messages: list):
    md = read_model_description(path)
    unzip = extract(path, tempfile.mkdtemp(prefix="fmi_child_"))

    def logger(*args):
        *_, status, category, message = args
        messages.append([int(status), (category or b"").decode(), (message or b"").decode()])

    if md.fmiVersion == "3.0":
        fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName="child")
        fmu.instantiate(loggingOn=logging, logMessage=logger)
    else:
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName="child")
        fmu.instantiate(loggingOn=logging, callbacks=_callbacks(logger))
    return md, fmu


def _callbacks(logger):
    """fmpy's callbacks (its memory functions, which pythonfmu's binary uses) with our logger."""
    from fmpy.fmi2 import (calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)
    from fmpy.logging import addLoggerProxy
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(ctypes.byref(callbacks))
    _KEEP.append(callbacks)
    return callbacks


_KEEP: list = []   # the callbacks live as long as the process


def call(results: list, name: str, fn, *args):
    try:
        fn(*args)
        results.append([name, "ok"])
    except FMICallException as e:
        results.append([name, int(e.status)])
    except Exception as e:  # noqa: BLE001 - fmpy raises others for a bad argument
        results.append([name, f"{type(e).__name__}"])


def initialise(md, fmu, results):
    if md.fmiVersion == "3.0":
        call(results, "enterInitializationMode", fmu.enterInitializationMode, None, 0.0, None)
    else:
        call(results, "setupExperiment", fmu.setupExperiment, None, 0.0)
        call(results, "enterInitializationMode", fmu.enterInitializationMode)
    call(results, "exitInitializationMode", fmu.exitInitializationMode)


def first_real_input(md):
    for v in md.modelVariables:
        if v.causality == "input" and v.type in ("Real", "Float64"):
            return v
    raise SystemExit("the FMU has no Real input")


def set_real(md, fmu, var, value):
    if md.fmiVersion == "3.0":
        n = 1
        for d in var.dimensions:
            n *= int(d.start)
        fmu.setFloat64([var.valueReference], [value] * n)
    else:
        fmu.setReal([var.valueReference], [value])


def step(md, fmu, t, h):
    fmu.doStep(t, h)


def bad_input(md, fmu, value: float) -> list:
    results = []
    initialise(md, fmu, results)
    call(results, "doStep", step, md, fmu, 0.0, 0.1)
    call(results, "setReal", set_real, md, fmu, first_real_input(md), value)
    for k in range(3):
        call(results, "doStep", step, md, fmu, 0.1 * (k + 1), 0.1)
    call(results, "reset", fmu.reset)
    initialise(md, fmu, results)
    call(results, "doStep", step, md, fmu, 0.0, 0.1)
    return results


def wrong_order(md, fmu) -> list:
    results = []
    call(results, "doStep", step, md, fmu, 0.0, 0.1)                 # before initialisation
    call(results, "exitInitializationMode", fmu.exitInitializationMode)   # before entering
    initialise(md, fmu, results)
    call(results, "enterInitializationMode again", fmu.enterInitializationMode,
         *((None, 0.0, None) if md.fmiVersion == "3.0" else ()))
    param = next(v for v in md.modelVariables if v.causality == "parameter" and v.type in ("Real", "Float64"))
    output = next(v for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Float64"))
    call(results, "setReal parameter after init", set_real, md, fmu, param, 1.0)
    call(results, "setReal output", set_real, md, fmu, output, 1.0)
    getter = fmu.getFloat64 if md.fmiVersion == "3.0" else fmu.getReal
    call(results, "getReal unknown vr", getter, [10 ** 6])
    call(results, "doStep negative h", step, md, fmu, 0.0, -0.1)
    call(results, "doStep after error", step, md, fmu, 0.0, 0.1)
    call(results, "reset", fmu.reset)
    initialise(md, fmu, results)
    call(results, "doStep at the wrong time", step, md, fmu, 5.0, 0.1)
    call(results, "terminate", fmu.terminate)
    call(results, "doStep after terminate", step, md, fmu, 0.0, 0.1)
    return results


def bad_state(md, fmu) -> list:
    """A serialised state cut short, or of another build (its GUID hash changed), is refused;
    the instance goes on, and the state as it was restores."""
    results = []
    initialise(md, fmu, results)
    fmi3 = md.fmiVersion == "3.0"
    get, ser, deser, put = ((fmu.getFMUState, fmu.serializeFMUState, fmu.deserializeFMUState, fmu.setFMUState)
                            if fmi3 else (fmu.getFMUstate, fmu.serializeFMUstate, fmu.deSerializeFMUstate,
                                          fmu.setFMUstate))
    good = ser(get())
    other = bytearray(good)
    other[8] ^= 0xFF                    # the first byte of the GUID hash (after the magic number)
    call(results, "deserialize cut short", deser, good[:len(good) // 2])
    call(results, "deserialize another build", deser, bytes(other))
    call(results, "doStep", step, md, fmu, 0.0, 0.1)
    call(results, "restore", lambda: put(deser(good)))
    call(results, "doStep after restore", step, md, fmu, 0.0, 0.1)
    if fmi3:
        call(results, "enterEventMode", fmu.enterEventMode)
        call(results, "getDirectionalDerivative", fmu.getDirectionalDerivative, [1], [1], [1.0], 1)
    return results


def main(argv):
    path, sequence, *rest = argv
    logging = "logging" in rest
    messages: list = []
    md, fmu = open_fmu(path, logging, messages)
    if sequence == "bad_input":
        results = bad_input(md, fmu, float(rest[0]))
    elif sequence == "bad_state":
        results = bad_state(md, fmu)
    elif sequence == "steps":
        results = []
        by_name = {v.name: v for v in md.modelVariables}
        for item in rest[1:]:
            if "=" in item:
                name, value = item.split("=")
                v = by_name[name]
                if v.type == "Real":
                    fmu.setReal([v.valueReference], [float(value)])
                else:
                    fmu.setInteger([v.valueReference], [int(value)])
        initialise(md, fmu, results)
        for k in range(int(rest[0])):
            call(results, "doStep", step, md, fmu, 0.1 * k, 0.1)
    else:
        results = wrong_order(md, fmu)
    fmu.freeInstance()
    print(json.dumps({"results": results, "messages": messages}))


if __name__ == "__main__":
    main(sys.argv[1:])
