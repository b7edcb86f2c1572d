"""A flight-software component prototyped in Python: B-dot detumbling, in the flight software's
socket (the same inputs and outputs as the AdcsFsw FMU), exported with pythonfmu.

    python -m fmus.python.build docs/examples/bdot_fsw.py          # -> build/fmus/prototypes/BdotFsw.fmu
    adcs-cosim run conasat-acquisition --stop 3000 --replace adcs_fsw=build/fmus/prototypes/BdotFsw.fmu

The law (Carrara et al., eqs. 31-32, with the magnetometer's finite difference over the step):
m = -k dB/dt / |B|, each axis clipped to +-m_max; the wheels are left alone. Every output this
prototype does not compute keeps its start value.
"""
import math

from fmus.adcs_fsw.interface import ADCS_FSW
from fmus.common.interface import param
from fmus.python.slave import Prototype


class BdotFsw(Prototype):
    """B-dot detumbling in Python: m = -k dB/dt / |B|, each axis clipped to m_max"""

    interface = ADCS_FSW.socket("BdotFsw", "B-dot detumbling prototyped in Python", [
        param("bdot_gain", 5.0, "A.m2.s", "B-dot gain k in m = -k dB/dt / |B|"),
        param("mtq_dipole_max", (0.07,) * 3, "A.m2", "Magnetorquer dipole limit per body axis"),
    ])

    def start(self, parameters, inputs):
        if parameters["bdot_gain"] < 0.0:
            raise ValueError(f"bdot_gain = {parameters['bdot_gain']} must be >= 0")
        self.k, self.m_max = parameters["bdot_gain"], parameters["mtq_dipole_max"]
        self.B_prev = inputs["mag_B_B"]
        return {"mode": 1}

    def step(self, t, h, inputs):
        B = inputs["mag_B_B"]
        norm = math.sqrt(sum(b * b for b in B))
        m = [0.0, 0.0, 0.0]
        if norm > 0.0:
            m = [max(-lim, min(lim, -self.k * (b - a) / h / norm)) for a, b, lim in zip(self.B_prev, B, self.m_max)]
        self.B_prev = B
        return {"m_cmd_B": tuple(m), "mode": 1, "w_BI_B_est": inputs["gyro_w_B"]}
