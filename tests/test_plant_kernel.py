"""The plant's compiled kernel (fmus/plant/plant_kernel.c) against the Python model it stands in
for: the same inputs give the same bits (==, no tolerance), over every branch of the step
(wheel limits, Coulomb stick, viscous friction, drag, non-diagonal inertia, grid intervals
crossed inside a step), with the environment grid advanced in C (env_period, J2, gravity
gradient, drag, IGRF degree), through a pickled state both ways, where the kernel hands the
grid back to the Python (dipole field, a date past the field's years, a non-finite point), and
inside the built FMU."""
from __future__ import annotations

import math
import pickle
import random

import pytest

from fmus.common.interface import FmuError
from fmus.plant.environment_grid import GridPoint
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


@pytest.mark.parametrize("params", ({}, {"env_period": 0.3, "aero_on": True, "igrf_degree": 8}))
def test_fmu_runs_its_kernel_and_matches_python(monkeypatch, params):
    """The built Plant FMU carries the kernel for linux64, finds it from its resources/, and
    gives the Python code's bits (its grid advanced in C: 20 and 66 advances)."""
    monkeypatch.delenv("ADCS_KERNEL_DIR", raising=False)
    assert fmu_finds_kernel("Plant", "plant_kernel")
    runs = []
    for on in ("on", "off"):
        monkeypatch.setenv("ADCS_KERNELS", on)
        with FmuRunner("Plant", {"w0_BI_B_rpm[1]": 0.5, "w0_BI_B_rpm[3]": -0.7, **params}) as fmu:
            rows = []
            for k in range(200):
                fmu.set({"tau_w_cmd[1]": 1e-4 * (k % 7 - 3), "m_cmd_B[2]": 0.01 * (k % 5 - 2)})
                fmu.step(0.1)
                rows.append([fmu.get(n) for n in fmu.vars if fmu.vars[n].causality == "output"])
            runs.append(rows)
    assert runs[0] == runs[1]


# ---------------------------------------------------------------- the grid advanced in C
# With the IGRF field the kernel advances the environment grid itself (plant_kernel.c
# grid_advance with env_kernel.h): hundreds of grid advances per case, against the Python.
GRID_CASES = {
    "T1-J2-gg-drag": {"env_period": 1.0, "aero_on": True, "aero_corotating": False},
    "T0.3-noJ2-gg-corotating-drag": {"env_period": 0.3, "j2_on": False, "aero_on": True, "aero_corotating": True},
    "T10-J2-no-gg-no-drag": {"env_period": 10.0, "gravity_gradient_on": False},
    "T1-noJ2-no-gg-corotating-drag-deg8": {"env_period": 1.0, "j2_on": False, "gravity_gradient_on": False,
                                           "aero_on": True, "igrf_degree": 8},
    "T10-gg-corotating-drag-deg2": {"env_period": 10.0, "aero_on": True, "igrf_degree": 2},
    "T0.3-J2-gg-no-drag-deg1-coulomb": {"env_period": 0.3, "igrf_degree": 1, "wheel_coulomb": (2e-6,) * 4},
}


def _hex(x):
    """Every float of x (dicts, tuples, lists) as its hex text: -0.0 and 0.0 differ too."""
    if isinstance(x, dict):
        return {k: _hex(v) for k, v in x.items()}
    if isinstance(x, (tuple, list)):
        return [_hex(v) for v in x]
    return x if isinstance(x, (bool, int)) and not isinstance(x, float) else float(x).hex()


def _run_grid(model, steps, seed):
    """Outputs after every step of random commands, steps of 1 .. 2m sub-steps (one grid
    interval per step on average)."""
    rng = random.Random(seed)
    outs = [model.outputs()]
    for _ in range(steps):
        h = model.dt * rng.randint(1, 2 * model.m)
        outs.append(model.step(model.t, h, _inputs(rng, 2e-3)))
    return _hex(outs)


def _grid_state(model):
    """The Python model's state, grid included (GridPoint slots, coefficients, k)."""
    g = model.grid
    points = [{name: getattr(p, name) for name in GridPoint.__slots__} for p in (g.p0, g.p1)]
    return _hex({"y": model.y, "N": model.N, "e": model.e, "tau_avg": model.tau_avg, "k": g.k,
                 "points": points, "cr": g.cr, "cv": g.cv, "cg": g.cg, "dB": g.dB, "ds": g.ds,
                 "drho": g.drho, "torque_coef": g.torque_coef})


def _ws_coefficients(ws):
    return _hex([list(ws.cr), list(ws.cv), list(ws.tc), ws.drho, list(ws.dB), list(ws.ds)])


def _py_coefficients(grid):
    return _hex([[x for row in grid.cr for x in row], [x for row in grid.cv for x in row], grid.torque_coef,
                 grid.drho, grid.dB, grid.ds])


@pytest.mark.parametrize("case", GRID_CASES)
def test_grid_advanced_in_c_bit_identical_to_python(use_kernel, case):
    use_kernel(True)
    fast = _model(GRID_CASES[case])
    assert fast.kernel is not None and fast.kernel.ws.grid_c
    use_kernel(False)
    slow = _model(GRID_CASES[case])
    assert slow.kernel is None
    steps = 250
    assert _run_grid(fast, steps, 21) == _run_grid(slow, steps, 21)
    assert slow.grid.k > 200
    assert fast.grid.k == 0   # the Python grid never advanced: the kernel did every advance
    assert fast.kernel.ws.k == slow.grid.k
    assert _ws_coefficients(fast.kernel.ws) == _py_coefficients(slow.grid)
    fast.kernel.to_model(fast)
    assert _grid_state(fast) == _grid_state(slow)


@pytest.mark.parametrize("case", ("friction-drag-4-wheels", "T0.3-noJ2-gg-corotating-drag"))
@pytest.mark.parametrize("saved, restored", ((True, False), (True, True), (False, True)))
def test_pickled_state_continues_bit_identically(use_kernel, case, saved, restored):
    """A state saved mid-run, with or without the kernel, restores into either, grid included."""
    case = {**CASES, **GRID_CASES}[case]
    use_kernel(saved)
    m = _model(case)
    _run_grid(m, 120, 3)
    state = pickle.dumps(m)
    reference = _run_grid(m, 150, 4)
    use_kernel(restored)
    again = pickle.loads(state)
    assert (again.kernel is not None) == restored
    assert _run_grid(again, 150, 4) == reference
    use_kernel(not restored)
    other = pickle.loads(state)
    assert _run_grid(other, 150, 4) == reference
    assert _grid_state(pickle.loads(pickle.dumps(again))) == _grid_state(pickle.loads(pickle.dumps(other)))


def test_grid_leaving_the_field_years_raises_the_python_error(use_kernel):
    """The grid point past 2035.0: the kernel hands the advance back, the Python raises."""
    errors = []
    for on in (True, False):
        use_kernel(on)
        m = _model({"epoch_utc": "2034-12-31T23:59:30Z"})
        assert (m.kernel is not None) == on
        with pytest.raises(FmuError) as err:
            for _ in range(100):
                m.step(m.t, 1.0, {x.name: x.start for x in PLANT.of("input")})
        errors.append((str(err.value), m.t))
    assert errors[0] == errors[1]
    assert "geomagnetic field at the environment grid point" in errors[0][0]


def test_non_finite_grid_point_handed_to_the_python(use_kernel):
    """A grid point that is not finite (here from a poisoned acceleration at the interval's
    end, which only the next orbit step reads) is the Python's to compute: the same outputs,
    then the same divergence error in the step that enters the next interval."""
    runs = []
    for on in (True, False):
        use_kernel(on)
        m = _model({})
        if on:
            m.kernel.ws.p1.a[0] = math.nan
        else:
            m.grid.p1.a = (math.nan, *m.grid.p1.a[1:])
        outs = []
        with pytest.raises(FmuError) as err:
            for _ in range(40):
                outs.append(m.step(m.t, 0.1, {x.name: x.start for x in PLANT.of("input")}))
        runs.append((_hex(outs), str(err.value)))
    assert runs[0] == runs[1]
    assert "diverged" in runs[0][1] and len(runs[0][0]) == 10
