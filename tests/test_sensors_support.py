"""Helpers for the Sensors FMU tests (no tests here): vector-valued parameters and inputs,
and one FMI call per type for reading or writing many scalars."""
from __future__ import annotations

import math

from fmpy.fmi1 import FMICallException

from fmu_harness import FmuRunner, flat

ARCSEC = math.pi / 180.0 / 3600.0
DEG_H = math.pi / 180.0 / 3600.0



class SensorsFmu(FmuRunner):
    """The Sensors FMU with vector-valued params/inputs and batched get/set."""

    def __init__(self, params: dict | None = None, inputs: dict | None = None, **kw):
        super().__init__("Sensors", flat(params or {}), inputs=flat(inputs or {}), **kw)
        self._plans: dict = {}

    def _scalars(self, base: str) -> list:
        if base in self.vars:
            return [self.vars[base]]
        names = sorted((n for n in self.vars if n.startswith(base + "[")),
                       key=lambda n: [int(i) for i in n[len(base) + 1:-1].split(",")])
        if not names:
            raise KeyError(base)
        return [self.vars[n] for n in names]

    def put(self, **inputs):
        by_type: dict = {}
        for base, value in inputs.items():
            vs = self._scalars(base)
            xs = list(value) if isinstance(value, (tuple, list)) else [value]
            for v, x in zip(vs, xs, strict=True):
                by_type.setdefault(v.type, ([], []))
                by_type[v.type][0].append(v.valueReference)
                by_type[v.type][1].append(x)
        for typ, (vrs, xs) in by_type.items():
            if typ == "Real":
                self.slave.setReal(vrs, [float(x) for x in xs])
            elif typ == "Integer":
                self.slave.setInteger(vrs, [int(x) for x in xs])
            else:
                self.slave.setBoolean(vrs, [bool(x) for x in xs])

    def read(self, *bases) -> dict:
        """{base: value or list of values} for each base name, one FMI call per type."""
        key = bases
        if key not in self._plans:
            plan = []
            for base in bases:
                vs = self._scalars(base)
                plan.append((base, vs[0].type, [v.valueReference for v in vs], base in self.vars))
            self._plans[key] = plan
        out = {}
        for base, typ, vrs, scalar in self._plans[key]:
            get = self.slave.getReal if typ == "Real" else (
                self.slave.getBoolean if typ == "Boolean" else self.slave.getInteger)
            vals = get(vrs)
            out[base] = vals[0] if scalar else list(vals)
        return out


def init_failure(params: dict | None = None, inputs: dict | None = None):
    """Instantiate with bad values: (the FMICallException, the FMU's log messages)."""
    fmu = SensorsFmu.__new__(SensorsFmu)
    try:
        fmu.__init__(params, inputs)
    except FMICallException as err:
        return err, fmu.messages
    fmu.close()
    raise AssertionError(f"initialisation accepted {params} {inputs}")
