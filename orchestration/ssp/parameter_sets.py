"""The two reference spacecraft as SSP parameter sets (ssp/CONASAT_*.ssv, ssp/Goliat_*.ssv).

One set holds bare variable names (as SSP intends for a set bound to a component, and as
libcosim requires); the SSP generator writes it as one file per component holding the names
that component declares (libcosim warns about any other). A name declared by several components (the plant's truth inertia J_B and the flight
software's onboard J_B, the wheel data, the epoch) means the same physical quantity there, so
one number serves both; a scenario that wants onboard knowledge to differ from the truth
overrides `adcs_fsw.J_B[1,1]`, say. Values are base names -> scalar / tuple / tuple of rows.
"""
from __future__ import annotations

R_EARTH = 6378137.0        # m, WGS-84 equatorial radius (fmus/common/orbit.h R_EARTH)
_AXES4 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.57735026918962573,) * 3)

# Epoch and RAAN of the CONASAT orbit, fitted by orchestration/validation/eclipse_fit.py so that the
# eclipses of the 18000 s nominal run begin near 2240, 8065 and 13890 s and last about 2130 s,
# as Carrara et al. (CONASAT) report. Measured with the project's orbit, sun and shadow models
# (illumination crossing 0.5): (start s, duration s) below; 2124 s is the longest eclipse this
# orbit has (sun in the orbit plane), and the J2 period (5826.2 s) fixes the spacing.
CONASAT_EPOCH_UTC = "2026-04-15T00:00:00Z"
CONASAT_RAAN_DEG = 0.71
CONASAT_ECLIPSES = ((2238.8, 2124.0), (8064.9, 2124.0), (13891.1, 2123.9))

PARAMETER_SETS: dict[str, dict[str, object]] = {
    # Carrara et al.: CONASAT 8U
    "CONASAT": {
        "J_B": ((0.0547, 0.0, 0.0), (0.0, 0.0519, 0.0), (0.0, 0.0, 0.0574)),
        "n_wheels": 3,
        "wheel_axis_B": _AXES4,
        "wheel_torque_max": (0.625e-3,) * 4,
        "wheel_h_max": (0.0118,) * 4,
        "mtq_dipole_max": (0.07,) * 3,
        "epoch_utc": CONASAT_EPOCH_UTC,
        "orbit_a": R_EARTH + 630e3,
        "orbit_e": 0.0,
        "orbit_i_deg": 25.0,
        "orbit_raan_deg": CONASAT_RAAN_DEG,
        "orbit_argp_deg": 0.0,
        "orbit_nu_deg": 0.0,
        "m_residual_B": (0.01, -0.01, 0.005),
        "gyro_bias_deg_h": (50.0, 50.0, 50.0),
        "gyro_noise_deg_h": 5.0,
        "mag_bias_nT": (400.0, -300.0, 200.0),
        "mag_noise_nT": 100.0,
    },
    # Dumitriu and Secară: Goliat 1U, two wheels on body x and y, LVLH pointing
    "Goliat": {
        "J_B": ((1.651e-3, 0.0, 0.0), (0.0, 1.651e-3, 0.0), (0.0, 0.0, 1.680e-3)),
        "n_wheels": 2,
        "wheel_axis_B": _AXES4,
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


def core_values(interface, kind: str, overrides=(), set_name: str = "CONASAT") -> dict:
    """A model core's values of `kind` ("parameter", "input"): the interface's start values,
    then the parameter set's values of the names it declares, then `overrides` (the model cores
    built directly, without FMI: tests and benchmarks)."""
    values = {v.name: v.start for v in interface.of(kind)}
    values.update({k: v for k, v in PARAMETER_SETS[set_name].items() if k in values})
    values.update(overrides)
    return values
