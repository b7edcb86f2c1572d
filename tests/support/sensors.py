"""Helpers for the Sensors tests (no tests here): the model's C core (fmus.core.Core) with its
own clock, vector-valued parameters and inputs, and reads as lists."""
from __future__ import annotations

import math

from fmus.core import CoreError
from support.cores import ModelCore

ARCSEC = math.pi / 180.0 / 3600.0
DEG_H = math.pi / 180.0 / 3600.0
OUTS = ("gyro_w_B", "mag_B_B", "css_I", "gnss_r_I", "gnss_v_I", "gnss_valid", "tach_w_wheel",
        "st_q_BI", "st_valid")


class SensorsCore(ModelCore):
    """One instance of the Sensors core, initialised at t0 with the parameters and inputs
    (base names, vectors as tuples; FMI scalar names such as gyro_scale_factor[2] too)."""

    def __init__(self, params: dict | None = None, inputs: dict | None = None, t0: float = 0.0,
                 name: str = "sensors"):
        super().__init__("Sensors", t0, [{**(params or {}), **(inputs or {})}], name=name)

    def put(self, **inputs):
        self.core.set(inputs)

    def read(self, *names) -> dict:
        """{name: value, or a list for a vector}."""
        out = {}
        for n in names:
            v = self.core.get(n)
            out[n] = list(v) if isinstance(v, tuple) else v
        return out


def init_failure(params: dict | None = None, inputs: dict | None = None) -> CoreError:
    """Initialise with bad values: the CoreError (its message is the logged error)."""
    try:
        SensorsCore(params, inputs)
    except CoreError as err:
        return err
    raise AssertionError(f"initialisation accepted {params} {inputs}")
