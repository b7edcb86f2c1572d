"""The FMI adapter's per-step copies between the value list and a model core (model_core.py):
the gathered inputs and the flat outputs are exactly Var.group's and Interface.flatten_outputs'
forms, for every variable of the three interfaces (scalars, vectors, a 1-element vector and
matrices included)."""
from __future__ import annotations

import random

import pytest

from fmus.adcs_fsw.interface import ADCS_FSW
from fmus.common.interface import Interface, inp, out, param
from fmus.common.model_core import ModelCore
from fmus.plant.interface import PLANT
from fmus.sensors.interface import SENSORS

SHAPES = Interface("Shapes", "every input shape", [
    param("p", 1.0), inp("s", 0.0), inp("one", (0.0,)), inp("v", (0.0, 0.0, 0.0)),
    inp("m", ((0.0, 0.0), (0.0, 0.0), (0.0, 0.0))), inp("col", ((0.0,), (0.0,))),
    inp("flag", False, type="Boolean"), out("y", (0.0, 0.0)), out("z", 0.0)])


@pytest.mark.parametrize("itf", (PLANT, SENSORS, ADCS_FSW, SHAPES), ids=lambda i: i.model_name)
def test_gather_and_flat_outputs_match_the_table(itf):
    core = type("Core", (ModelCore,), {"interface": itf, "model_class": object})()
    core._setup_core()
    rng = random.Random(3)
    core.values = [rng.random() if isinstance(x, float) else x for x in core.values]
    v = core.values
    expected = {name: var.group(v[sl]) for name, var, sl in core._inputs}
    assert core._gather() == expected
    assert all(type(core._gather()[n]) is type(x) for n, x in expected.items())
    outputs = {name: var.group(v[sl]) for name, var, sl in core._outputs}
    flat = itf.flatten_outputs(outputs)
    assert flat == v[core._output_span]
    assert itf.group_outputs(flat) == outputs
