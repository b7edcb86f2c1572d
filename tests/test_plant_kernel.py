"""The plant's compiled kernel (fmus/plant/plant_kernel.c) against the Python model it stands in
for: the same inputs give the same bits (==, no tolerance), over every branch of the step
(wheel limits, Coulomb stick, viscous friction, drag, non-diagonal inertia, grid intervals
crossed inside a step), through a pickled state, and inside the built FMU."""
from __future__ import annotations

import pickle
import random

import pytest

from fmus.common.interface import FmuError
from fmus.plant.interface import PLANT
from fmus.plant.model import PlantModel
from orchestration.parameter_sets import PARAMETER_SETS
from tests.fmu_harness import FmuRunner, fmu_finds_kernel

FOUR = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.577, 0.577, 0.577))
CASES = {
    "CONASAT": {},
    "friction-drag-4-wheels": {"wheel_coulomb": (1e-5,) * 4, "wheel_viscous": (1e-6,) * 4, "aero_on": True,
                               "n_wheels": 4, "wheel_axis_B": FOUR},
    "corotating-drag-no-J2": {"aero_on": True, "aero_corotating": True, "env_period": 0.5, "j2_on": False},
    "full-inertia-coulomb": {"J_B": ((0.05, 0.001, 0.0), (0.001, 0.06, 0.002), (0.0, 0.002, 0.04)),
                             "wheel_coulomb": (2e-6,) * 4},
    "fast-residual-dipole": {"w0_BI_B_rpm": (5.0, -3.0, 2.0), "residual_dipole_on": True},
    "near-saturation": {"wheel_h0": (0.0117, -0.0117, 0.0, 0.0)},
    "dipole-field-two-wheels": {"field_model": 1, "n_wheels": 2, "gravity_gradient_on": False},
}


def _params(over):
    v = {x.name: x.start for x in PLANT.of("parameter")}
    v.update({k: x for k, x in PARAMETER_SETS["CONASAT"].items() if k in v})
    v.update(over)
    return v


def _inputs(rng, scale):
    return {"tau_w_cmd": tuple(rng.uniform(-scale, scale) for _ in range(4)),
            "m_cmd_B": tuple(rng.uniform(-0.1, 0.1) for _ in range(3)),
            "wheel_failed": tuple(rng.random() < 0.05 for _ in range(4))}


def _run(model, steps, seed, scale=2e-3):
    """Outputs after every step of random commands and steps of 1-3 x 0.1 s."""
    rng = random.Random(seed)
    outs = [model.outputs()]
    for _ in range(steps):
        outs.append(model.step(model.t, 0.1 * rng.choice((1, 1, 1, 2, 3)), _inputs(rng, scale)))
    return outs


def _model(over):
    return PlantModel(_params(over), 0.0, {x.name: x.start for x in PLANT.of("input")})


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("scale", (2e-3, 5e-6))  # wheels driven hard; commands below the Coulomb torque
def test_kernel_bit_identical_to_python(use_kernel, case, scale):
    use_kernel(True)
    fast = _model(CASES[case])
    assert fast.kernel is not None
    use_kernel(False)
    slow = _model(CASES[case])
    assert slow.kernel is None
    a, b = _run(fast, 300, 7, scale), _run(slow, 300, 7, scale)
    assert a == b
    assert a[-1]["q_BI"] != a[0]["q_BI"]
    # the FMU adapter's path: one list in the interface's order
    u = {x.name: x.start for x in PLANT.of("input")}
    flat = fast.step_flat(fast.t, 0.2, u)
    assert flat == slow.step_flat(slow.t, 0.2, u) == PLANT.flatten_outputs(slow.outputs())
    assert len(flat) == sum(v.size for v in PLANT.of("output"))


def test_divergence_named_alike(use_kernel):
    errors = []
    for on in (True, False):
        use_kernel(on)
        m = _model({"w0_BI_B_rpm": (1e8, 0.0, 0.0), "integrator_step": 1.0, "env_period": 1.0})
        with pytest.raises(FmuError) as err:
            for _ in range(50):
                m.step(m.t, 1.0, {x.name: x.start for x in PLANT.of("input")})
        errors.append(str(err.value))
    assert errors[0] == errors[1] and "diverged" in errors[0]


@pytest.mark.parametrize("restore_use_kernel", (True, False))
def test_pickled_state_continues_bit_identically(use_kernel, restore_use_kernel):
    use_kernel(True)
    m = _model(CASES["friction-drag-4-wheels"])
    _run(m, 120, 3)
    state = pickle.dumps(m)
    reference = _run(m, 150, 4)
    use_kernel(restore_use_kernel)
    restored = pickle.loads(state)
    assert (restored.kernel is not None) == restore_use_kernel
    assert _run(restored, 150, 4) == reference


def test_fmu_runs_its_kernel_and_matches_python(monkeypatch):
    """The built Plant FMU carries the kernel for linux64, finds it from its resources/, and
    gives the Python code's bits."""
    monkeypatch.delenv("ADCS_KERNEL_DIR", raising=False)
    assert fmu_finds_kernel("Plant", "plant_kernel")
    runs = []
    for on in ("on", "off"):
        monkeypatch.setenv("ADCS_KERNELS", on)
        with FmuRunner("Plant", {"w0_BI_B_rpm[1]": 0.5, "w0_BI_B_rpm[3]": -0.7}) as fmu:
            rows = []
            for k in range(200):
                fmu.set({"tau_w_cmd[1]": 1e-4 * (k % 7 - 3), "m_cmd_B[2]": 0.01 * (k % 5 - 2)})
                fmu.step(0.1)
                rows.append([fmu.get(n) for n in fmu.vars if fmu.vars[n].causality == "output"])
            runs.append(rows)
    assert runs[0] == runs[1]
