"""The sensor-suite FMU's connectors and parameters (defaults: CONASAT, Carrara et al.).

Inputs carry the plant's truth outputs under the same names; outputs feed the flight
software under the names its inputs use. Fault codes (Integer inputs `*_fault`):
0 nominal, 1 stuck at the last value, 2 zero output, 3 bias jump (adds `*_fault_bias`),
4 noise increase (noise sigma times `*_fault_noise_factor`).
"""
from ..common.conasat import CONASAT
from ..common.interface import Interface, inp, out, param

MAX_WHEELS = 4
_CSS_NORMALS = ((1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0),
                (0.0, -1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, -1.0))

SENSORS = Interface(
    "Sensors",
    "CubeSat sensor suite: 3-axis MEMS gyro, 3-axis magnetometer, six coarse sun sensors, "
    "GNSS receiver, wheel tachometers and an optional star tracker, each sampled at its own "
    "rate with seeded noise and fault injection",
    [
        param("seed", 1, "", "Seed of all noise streams (same seed, same outputs)", "Integer"),
        # ---- gyro, Carrara et al., eqs. 6, 24
        param("gyro_period", 0.1, "s", "Gyro sample period"),
        param("gyro_bias_deg_h", CONASAT["gyro_bias_deg_h"], "deg/h", "Gyro constant bias b, body axes"),
        param("gyro_noise_deg_h", CONASAT["gyro_noise_deg_h"], "deg/h", "Gyro white-noise sigma per sample (v in eq. 24)"),
        param("gyro_arw", 0.0, "rad/sqrt(s)", "Angle random walk (white rate noise density)"),
        param("gyro_rrw", 0.0, "rad/s/sqrt(s)", "Rate random walk: bias drift density"),
        param("gyro_scale_factor", (0.0, 0.0, 0.0), "", "Scale-factor error per axis"),
        param("gyro_misalignment", (0.0, 0.0, 0.0), "rad", "Small-angle misalignment of the sensor frame"),
        param("gyro_range", 10.0, "rad/s", "Measurement range (saturation)"),
        param("gyro_quantum", 0.0, "rad/s", "Quantisation step (0 = none)"),
        param("gyro_fault_bias", (0.01, 0.01, 0.01), "rad/s", "Bias added by the bias-jump fault"),
        param("gyro_fault_noise_factor", 10.0, "", "Noise multiplier of the noise-increase fault"),
        # ---- magnetometer, eq. 23
        param("mag_period", 0.1, "s", "Magnetometer sample period"),
        param("mag_bias_nT", CONASAT["mag_bias_nT"], "nT", "Magnetometer bias b_m, body axes"),
        param("mag_noise_nT", CONASAT["mag_noise_nT"], "nT", "Magnetometer white-noise sigma"),
        param("mag_scale_factor", (0.0, 0.0, 0.0), "", "Scale-factor error per axis"),
        param("mag_misalignment", (0.0, 0.0, 0.0), "rad", "Small-angle misalignment of the sensor frame"),
        param("mag_quantum", 0.0, "T", "Quantisation step (0 = none)"),
        param("mag_mtq_coupling", ((0.0,) * 3,) * 3, "T/(A.m2)",
              "Magnetometer interference from the magnetorquers: dB = K m_cmd (rows: sensor axes)"),
        param("mag_fault_bias", (5e-6, 5e-6, 5e-6), "T", "Bias added by the bias-jump fault"),
        param("mag_fault_noise_factor", 10.0, "", "Noise multiplier of the noise-increase fault"),
        # ---- coarse sun sensors, eqs. 21-22
        param("css_period", 0.1, "s", "Sun-sensor sample period"),
        param("css_normals_B", _CSS_NORMALS, "", "Unit normal of each of the six sun sensors, body axes"),
        param("css_noise", 0.01, "", "Sigma of the relative noise tau_k (1 %)"),
        param("css_fov_deg", 90.0, "deg", "Field-of-view half angle from the normal"),
        param("css_fault_bias", 0.1, "", "Current added by the bias-jump fault"),
        param("css_fault_noise_factor", 10.0, "", "Noise multiplier of the noise-increase fault"),
        # ---- GNSS
        param("gnss_period", 1.0, "s", "GNSS fix period"),
        param("gnss_pos_noise", 10.0, "m", "Position white-noise sigma per axis"),
        param("gnss_vel_noise", 0.1, "m/s", "Velocity white-noise sigma per axis"),
        param("gnss_fault_bias", 1000.0, "m", "Position bias added by the bias-jump fault"),
        param("gnss_fault_noise_factor", 10.0, "", "Noise multiplier of the noise-increase fault"),
        # ---- wheel tachometers
        param("tach_period", 0.1, "s", "Tachometer sample period"),
        param("tach_noise", 0.1, "rad/s", "Wheel-speed white-noise sigma"),
        param("tach_quantum", 0.0, "rad/s", "Quantisation step (0 = none)"),
        param("tach_fault_bias", 50.0, "rad/s", "Speed bias added by the bias-jump fault"),
        param("tach_fault_noise_factor", 10.0, "", "Noise multiplier of the noise-increase fault"),
        # ---- star tracker
        param("st_on", False, "", "Star tracker fitted", "Boolean"),
        param("st_period", 0.5, "s", "Star-tracker sample period"),
        param("st_boresight_B", (0.0, 0.0, 1.0), "", "Star-tracker boresight, body axes"),
        param("st_noise_cross_arcsec", 20.0, "arcsec", "Noise sigma across the boresight"),
        param("st_noise_about_arcsec", 200.0, "arcsec", "Noise sigma about the boresight"),
        param("st_fault_bias", 1e-3, "rad", "Attitude error added by the bias-jump fault"),
        param("st_fault_noise_factor", 10.0, "", "Noise multiplier of the noise-increase fault"),
        # ---- inputs: truth from the plant, dipole command from the flight software
        inp("w_BI_B", (0.0,) * 3, "rad/s", "True body rate relative to inertial, body axes"),
        inp("B_B", (0.0,) * 3, "T", "True geomagnetic field, body axes"),
        inp("sun_B", (1.0, 0.0, 0.0), "", "True unit vector to the sun, body axes"),
        inp("illumination", 1.0, "", "True illuminated fraction of the solar disc"),
        inp("r_I", (7008137.0, 0.0, 0.0), "m", "True position, inertial"),
        inp("v_I", (0.0, 7541.0, 0.0), "m/s", "True velocity, inertial"),
        inp("q_BI", (0.0, 0.0, 0.0, 1.0), "", "True attitude relative to inertial, scalar last"),
        inp("w_wheel", (0.0,) * MAX_WHEELS, "rad/s", "True wheel speeds"),
        inp("m_cmd_B", (0.0,) * 3, "A.m2", "Magnetorquer dipole command (for the coupling into the magnetometer)"),
        inp("gnss_outage", False, "", "GNSS outage: no fix while true", "Boolean"),
        inp("gyro_fault", 0, "", "Gyro fault code", "Integer"),
        inp("mag_fault", 0, "", "Magnetometer fault code", "Integer"),
        inp("css_fault", 0, "", "Sun-sensor fault code (all six)", "Integer"),
        inp("gnss_fault", 0, "", "GNSS fault code", "Integer"),
        inp("tach_fault", 0, "", "Tachometer fault code", "Integer"),
        inp("st_fault", 0, "", "Star-tracker fault code", "Integer"),
        # ---- outputs: measurements
        out("gyro_w_B", (0.0,) * 3, "rad/s", "Measured body rate, body axes"),
        out("mag_B_B", (0.0,) * 3, "T", "Measured geomagnetic field, body axes"),
        out("css_I", (0.0,) * 6, "", "Normalised current of each sun sensor (1 = sun on the normal)"),
        out("gnss_r_I", (0.0,) * 3, "m", "Measured position, inertial (held during an outage)"),
        out("gnss_v_I", (0.0,) * 3, "m/s", "Measured velocity, inertial (held during an outage)"),
        out("gnss_valid", False, "", "A GNSS fix is available", "Boolean"),
        out("tach_w_wheel", (0.0,) * MAX_WHEELS, "rad/s", "Measured wheel speeds"),
        out("st_q_BI", (0.0, 0.0, 0.0, 1.0), "", "Measured attitude relative to inertial, scalar last"),
        out("st_valid", False, "", "The star-tracker attitude is valid", "Boolean"),
    ],
)
