"""Goliat 1U (Dumitriu and Secară), the second reference spacecraft: two wheels on body x and y,
no magnetorquers, LVLH pointing; the SSP's Goliat parameter set (orchestration/ssp/parameter_sets.py)
and the model tests take it from here, so that each number is written once."""

from fmus.common.conasat import WHEEL_AXES

GOLIAT: dict[str, object] = {
    "J_B": ((1.651e-3, 0.0, 0.0), (0.0, 1.651e-3, 0.0), (0.0, 0.0, 1.680e-3)),
    "n_wheels": 2,
    "wheel_axis_B": WHEEL_AXES,
    "wheel_torque_max": (0.12e-3,) * 4,
    "mtq_dipole_max": (0.0, 0.0, 0.0),  # Goliat has no magnetorquers
    "orbit_a": 7153.14e3,
    "orbit_e": 0.0594,
    "orbit_i_deg": 71.0,
    "orbit_raan_deg": 0.0,
    "orbit_argp_deg": 0.0,
    "orbit_nu_deg": 0.0,
    "mode_initial": 3,
    "target_frame": 2,
    "att0_frame": 2,
    "att0_euler_seq": 121,
}
