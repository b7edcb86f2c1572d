"""How a flight-software FMU's outputs are compared with a recorded trace of ours
(`adcs-cosim test-fmu adcs_fsw`, orchestration/testbench/signal_checks.py): one entry per output of
interface.py. The kinds are those of fmus/plant/tolerances.py.

The flight software is deterministic: fed the same measurements and telecommands it gives the
same commands and estimates, so the tolerances leave room only for another implementation's
rounding; modes and flags must agree exactly.
"""

REL = 1e-9   # the relative room of every continuous output

TOLERANCES = {
    "tau_w_cmd": {"kind": "close", "abs": 1e-15, "rel": REL},
    "m_cmd_B": {"kind": "close", "abs": 1e-12, "rel": REL},
    "mode": {"kind": "exact"},
    "q_BI_est": {"kind": "rotation", "angle": 1e-9},
    "w_BI_B_est": {"kind": "close", "abs": 1e-12, "rel": REL},
    "gyro_bias_est": {"kind": "close", "abs": 1e-14, "rel": REL},
    "att_err_euler123": {"kind": "angle", "abs": 1e-9},
    "P_att_diag": {"kind": "close", "abs": 1e-15, "rel": REL},
    "P_bias_diag": {"kind": "close", "abs": 1e-20, "rel": REL},
    "P_att_offdiag": {"kind": "close", "abs": 1e-15, "rel": REL},
    "mag_bias_est": {"kind": "close", "abs": 1e-15, "rel": REL},        # T: 1e-6 nT
    "m_residual_est_B": {"kind": "close", "abs": 1e-12, "rel": REL},    # A.m2, as m_cmd_B
    "P_mag_bias_diag": {"kind": "close", "abs": 1e-27, "rel": REL},     # T^2: (3e-5 nT)^2
    "sun_B_est": {"kind": "close", "abs": 1e-12, "rel": REL},
    "sun_valid": {"kind": "exact"},
    "eclipse": {"kind": "exact"},
    "filter_converged": {"kind": "exact"},
    "gyro_health": {"kind": "exact"},
    "mag_health": {"kind": "exact"},
    "css_health": {"kind": "exact"},
    "wheel_health": {"kind": "exact"},
}
