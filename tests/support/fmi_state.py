"""The prescribed inputs and parameters of the FMU state tests (tests/fmi/test_state.py,
tests/fmi/test_fmi3.py) per FMU, and a stepper that reads every output after each step."""
import math

from support.adcs_fsw import EPOCH, World, dcm, flat, qmul, quat_from_axis_angle, quat_from_euler123, unit

H = 0.1


def plant_inputs(t):
    u = {f"tau_w_cmd[{k}]": 2e-4 * math.sin(0.02 * t + k) for k in range(1, 5)}
    u.update({f"m_cmd_B[{k}]": 0.02 * math.cos(0.01 * t + k) for k in range(1, 4)})
    u["wheel_failed[2]"] = t > 400.0
    return u


def sensors_inputs(t):
    s = tuple(unit((math.cos(0.002 * t), math.sin(0.002 * t), 0.2)))
    q = tuple(quat_from_axis_angle(unit((1.0, 2.0, 3.0)), 0.003 * t))
    n = 1.0e-3
    u = flat({"w_BI_B": (0.01 * math.sin(0.01 * t), 0.01 * math.cos(0.013 * t), 0.005),
              "B_B": (3e-5 * math.cos(1e-3 * t), 3e-5 * math.sin(1e-3 * t), 1e-5),
              "sun_B": s, "q_BI": q, "w_wheel": (100.0, -50.0, 20.0 * math.sin(0.01 * t), 0.0),
              "r_I": (7e6 * math.cos(n * t), 7e6 * math.sin(n * t), 0.0),
              "v_I": (-7e3 * math.sin(n * t), 7e3 * math.cos(n * t), 0.0)})
    u["illumination"] = 0.0 if 200.0 < t < 260.0 else 1.0
    u["gnss_outage"] = 100.0 < t < 150.0
    u["gyro_fault"] = 4 if 250.0 < t < 350.0 else 0
    u["mag_fault"] = 1 if 420.0 < t < 440.0 else 0
    return u


_WORLD = World()
_Q_BO = quat_from_euler123((0.3, -0.2, 0.1))


def fsw_inputs(t):
    """Ideal measurements of a body held at _Q_BO in the orbit frame (MEKF runs in NOMINAL)."""
    q_BI = qmul(_Q_BO, _WORLD.q_OI(t))
    return flat(_WORLD.sensors(t, q_BI, dcm(_Q_BO) @ (0.0, 0.0, 1.08e-3)))


CASES = {
    # name: (inputs(t), parameters of the reference run, parameters of the fresh instance)
    "Plant": (plant_inputs, {"aero_on": True, "wheel_coulomb[1]": 1e-6},
              {"w0_BI_B_rpm[1]": -3.0}),
    "Sensors": (sensors_inputs, {"seed": 7, "st_on": True, "gyro_rrw": 1e-5},
                {"seed": 8}),
    # a body held still with ideal sensors: its constant gyro and tachometers at 0 would read as
    # faults to the FDIR. The World's first eclipse begins 1857 s in: beyond an eclipse margin of
    # 1000 s, so the look-ahead runs (its prediction is in the state) and NOMINAL still comes at 60 s
    "AdcsFsw": (fsw_inputs, {"mode_initial": 1, "acq_persistence": 60.0, "fdir_wheels": False,
                             "fdir_sensors": False, "acq_eclipse_margin": 1000.0, "epoch_utc": EPOCH},
                {"mode_initial": 0}),
}


class Stepper:
    """Steps a runner with prescribed inputs and reads every output in one call per type."""

    def __init__(self, runner, inputs):
        self.r, self.inputs = runner, inputs
        outs = [v for v in runner.md.modelVariables if v.causality == "output"]
        self.out_vr = {t: [v.valueReference for v in outs if v.type == t]
                       for t in ("Real", "Integer", "Boolean")}

    def outputs(self):
        s = self.r.slave
        return (tuple(s.getReal(self.out_vr["Real"])), tuple(s.getInteger(self.out_vr["Integer"])),
                tuple(s.getBoolean(self.out_vr["Boolean"])))

    def run(self, n):
        rows = []
        for _ in range(n):
            self.r.set(self.inputs(self.r.time))
            self.r.step(H)
            rows.append(self.outputs())
        return rows
