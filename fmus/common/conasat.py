"""CONASAT 8U (Carrara et al.), the reference spacecraft: the default of every parameter the
interface tables share with it, and the SSP's CONASAT parameter set
(orchestration/ssp/parameter_sets.py), so that each number is written once."""

R_EARTH = 6378137.0   # m, WGS-84 equatorial radius (fmus/common/orbit.h R_EARTH)
WHEEL_AXES = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (0.57735026918962573,) * 3)

CONASAT: dict[str, object] = {
    "J_B": ((0.0547, 0.0, 0.0), (0.0, 0.0519, 0.0), (0.0, 0.0, 0.0574)),
    "n_wheels": 3,
    "wheel_axis_B": WHEEL_AXES,
    "wheel_torque_max": (0.625e-3,) * 4,
    "wheel_h_max": (0.0118,) * 4,
    "mtq_dipole_max": (0.07,) * 3,
    # epoch and RAAN fitted by orchestration/validation/eclipse_fit.py: the nominal run's eclipses
    # then begin near 2240, 8065 and 13890 s and last about 2130 s, as Carrara et al. report
    "epoch_utc": "2026-04-15T00:00:00Z",
    "orbit_a": R_EARTH + 630e3,
    "orbit_e": 0.0,
    "orbit_i_deg": 25.0,
    "orbit_raan_deg": 0.71,
    "orbit_argp_deg": 0.0,
    "orbit_nu_deg": 0.0,
    "m_residual_B": (0.01, -0.01, 0.005),
    "gyro_bias_deg_h": (50.0, 50.0, 50.0),
    "gyro_noise_deg_h": 5.0,
    "mag_bias_nT": (400.0, -300.0, 200.0),
    "mag_noise_nT": 100.0,
}
