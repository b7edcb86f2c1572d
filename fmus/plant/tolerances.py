"""How a plant FMU's outputs are compared with a recorded trace of ours (`adcs-cosim test-fmu
plant`, orchestration/testbench/signal_checks.py): one entry per output of interface.py.

The plant is deterministic: with the same parameters and the same commands its outputs
repeat, so the tolerances leave room only for another implementation's rounding. Kinds:
  close     |x - x_ref| <= abs + rel |x_ref| at every row (abs in the output's unit)
  angle     the same for an angle, its difference taken modulo 2 pi (abs in rad)
  rotation  a scalar-last quaternion: the angle of the rotation between x and x_ref (either
            sign of the quaternion) at most `angle` rad
  exact     equal at every row (Integer and Boolean outputs)
"""

REL = 1e-9   # the relative room of every continuous output

TOLERANCES = {
    "q_BI": {"kind": "rotation", "angle": 1e-9},
    "w_BI_B": {"kind": "close", "abs": 1e-12, "rel": REL},
    "r_I": {"kind": "close", "abs": 1e-6, "rel": REL},
    "v_I": {"kind": "close", "abs": 1e-9, "rel": REL},
    "B_B": {"kind": "close", "abs": 1e-15, "rel": REL},
    "sun_B": {"kind": "close", "abs": 1e-12, "rel": REL},
    "illumination": {"kind": "close", "abs": 1e-9, "rel": REL},
    "w_wheel": {"kind": "close", "abs": 1e-9, "rel": REL},
    "h_wheel": {"kind": "close", "abs": 1e-15, "rel": REL},
    "tau_wheel": {"kind": "close", "abs": 1e-15, "rel": REL},
    "m_B": {"kind": "close", "abs": 1e-12, "rel": REL},
    "tau_mtq_B": {"kind": "close", "abs": 1e-16, "rel": REL},
    "tau_dist_B": {"kind": "close", "abs": 1e-16, "rel": REL},
    "H_I": {"kind": "close", "abs": 1e-15, "rel": REL},
    "E_kin": {"kind": "close", "abs": 1e-15, "rel": REL},
    "q_BO": {"kind": "rotation", "angle": 1e-9},
    "euler123_BO": {"kind": "angle", "abs": 1e-9},
    "w_BO_B": {"kind": "close", "abs": 1e-12, "rel": REL},
    "q_BL": {"kind": "rotation", "angle": 1e-9},
    "euler121_BL": {"kind": "angle", "abs": 1e-9},
    "nadir_angle": {"kind": "close", "abs": 1e-9, "rel": REL},
}
