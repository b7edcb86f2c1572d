"""Shared helpers of the plant tests (no tests here): run Plant.fmu through fmpy with
prescribed inputs and record outputs."""
from __future__ import annotations

import numpy as np

from fmu_harness import FmuRunner, flat

# Disturbances off: torque-free rigid body (plus whatever the test switches on).
QUIET = {"residual_dipole_on": False, "gravity_gradient_on": False}

VEC_OUTPUTS = ("q_BI", "w_BI_B", "r_I", "v_I", "B_B", "sun_B", "w_wheel", "h_wheel", "tau_wheel",
               "m_B", "tau_mtq_B", "tau_dist_B", "H_I", "q_BO", "euler123_BO", "w_BO_B", "q_BL",
               "euler121_BL")
SCALAR_OUTPUTS = ("illumination", "E_kin", "nadir_angle")



def record(fmu: FmuRunner, n_steps: int, h: float, names=VEC_OUTPUTS + SCALAR_OUTPUTS,
           inputs=None, every: int = 1) -> dict:
    """Step n_steps of size h (inputs: dict set before every step, or a callable t -> dict);
    return {'t': times, name: array} sampled at t0 and every `every` steps."""
    vec = [n for n in names if n in VEC_OUTPUTS]
    refs = {n: [v.valueReference for k, v in fmu.vars.items() if k.startswith(n + "[")] for n in vec}
    sca = {n: fmu.vars[n].valueReference for n in names if n in SCALAR_OUTPUTS}
    rec = {n: [] for n in ["t", *names]}

    def sample():
        rec["t"].append(fmu.time)
        for n, vr in refs.items():
            rec[n].append(fmu.slave.getReal(vr))
        for n, vr in sca.items():
            rec[n].append(fmu.slave.getReal([vr])[0])

    sample()
    for k in range(n_steps):
        if inputs is not None:
            fmu.set(flat(inputs(fmu.time) if callable(inputs) else inputs))
        fmu.step(h)
        if (k + 1) % every == 0:
            sample()
    return {n: np.asarray(v) for n, v in rec.items()}


def run(params: dict, n_steps: int, h: float, **kw) -> dict:
    with FmuRunner("Plant", flat(params)) as fmu:
        return record(fmu, n_steps, h, **kw)
