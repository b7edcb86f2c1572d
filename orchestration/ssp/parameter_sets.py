"""The two reference spacecraft as SSP parameter sets (ssp/CONASAT_*.ssv, ssp/Goliat_*.ssv).

One set holds bare variable names (as SSP intends for a set bound to a component, and as
libcosim requires); the SSP generator writes it as one file per component holding the names
that component declares (libcosim warns about any other). A name declared by several components (the plant's truth inertia J_B and the flight
software's onboard J_B, the wheel data, the epoch) means the same physical quantity there, so
one number serves both; a scenario that wants onboard knowledge to differ from the truth
overrides `adcs_fsw.J_B[1,1]`, say. Values are base names -> scalar / tuple / tuple of rows.
"""
from __future__ import annotations

from fmus.common.conasat import CONASAT, WHEEL_AXES

# The CONASAT orbit's eclipses, measured with the project's orbit, sun and shadow models
# (illumination crossing 0.5): (start s, duration s). 2124 s is the longest eclipse this orbit
# has (sun in the orbit plane), and the J2 period (5826.2 s) fixes the spacing.
CONASAT_ECLIPSES = ((2238.8, 2124.0), (8064.9, 2124.0), (13891.1, 2123.9))

PARAMETER_SETS: dict[str, dict[str, object]] = {
    # Carrara et al.: CONASAT 8U, every value the interface tables' default
    "CONASAT": dict(CONASAT),
    # Dumitriu and Secară: Goliat 1U, two wheels on body x and y, LVLH pointing
    "Goliat": {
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
    },
}
