"""The ADCS flight-software FMU's connectors and parameters (defaults: CONASAT, Carrara et al.).

Inputs are the sensor FMU's outputs under the same names plus telecommands; the actuator
outputs feed the plant's inputs under the same names. Modes (Integer): 0 STANDBY,
1 ACQUISITION (safe: magnetic only), 2 NOMINAL (MEKF + wheels), 3 TWO_AXIS (wheels on
body x and y only). `mode_request` = -1 leaves the automatic mode logic in charge.
"""
from ..common.conasat import CONASAT
from ..common.interface import Interface, inp, out, param

MAX_WHEELS = 4
_CSS_NORMALS = ((1.0, 0.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 1.0, 0.0),
                (0.0, -1.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, -1.0))

ADCS_FSW = Interface(
    "AdcsFsw",
    "CubeSat ADCS flight software: sun vector, TRIAD/QUEST, MEKF with gyro-bias estimation, "
    "B-dot, magnetic PD pointing, wheel PID with momentum dumping, two-axis control of an "
    "underactuated spacecraft, and the operating-mode state machine",
    [
        param("epoch_utc", CONASAT["epoch_utc"], "", "Epoch of simulation time 0, UTC, ISO 8601", "String"),
        param("fsw_period", 0.1, "s", "Control and estimation cycle"),
        # ---- spacecraft knowledge
        param("J_B", CONASAT["J_B"], "kg.m2", "Inertia known on board, body axes"),
        param("n_wheels", CONASAT["n_wheels"], "", "Number of reaction wheels fitted (0 to 4)", "Integer"),
        param("wheel_axis_B", CONASAT["wheel_axis_B"], "", "Unit spin axis of each wheel, body axes"),
        param("wheel_J", (1.88e-5,) * 4, "kg.m2", "Spin inertia of each wheel rotor"),
        param("wheel_torque_max", CONASAT["wheel_torque_max"], "N.m", "Torque limit of each wheel"),
        param("wheel_h_max", CONASAT["wheel_h_max"], "N.m.s", "Momentum limit of each wheel"),
        param("mtq_dipole_max", CONASAT["mtq_dipole_max"], "A.m2", "Magnetorquer dipole limit per axis (all zero: no magnetorquers fitted)"),
        # ---- onboard reference models
        param("field_model", 0, "", "Onboard field model: 0 = IGRF, 1 = tilted dipole", "Integer"),
        param("igrf_degree", 8, "", "Onboard IGRF truncation degree (lower than the plant's truth)", "Integer"),
        param("ref_model_period", 1.0, "s", "Period of the onboard field and sun evaluations (field extrapolated linearly in between; 0 = every cycle)"),
        param("onboard_j2", True, "", "The onboard orbit propagator (GNSS fix to now) includes J2", "Boolean"),
        # ---- attitude determination
        param("attitude_method", 0, "", "Single-frame attitude: 0 = TRIAD, 1 = QUEST", "Integer"),
        param("triad_primary", 0, "", "Vector trusted more: 0 = sun, 1 = magnetic field", "Integer"),
        param("quest_sigma_sun_deg", 1.0, "deg", "Sun-vector accuracy used for the QUEST weights"),
        param("quest_sigma_mag_deg", 2.0, "deg", "Field-direction accuracy used for the QUEST weights"),
        param("css_min_current", 0.1, "", "Sum of sun-sensor currents below which the sun is not seen (eclipse)"),
        param("css_normals_B", _CSS_NORMALS, "", "Unit normal of each of the six sun sensors, body axes (as the sensors FMU)"),
        param("mag_min_field", 1e-6, "T", "Measured field magnitude below which the magnetometer counts as invalid"),
        param("mekf_R", 1e-4, "", "MEKF measurement variance of each quaternion component (Carrara et al., CONASAT)"),
        param("mekf_P0_q", 0.0025, "", "Initial attitude variance (quaternion component; Carrara et al., CONASAT)"),
        param("mekf_P0_b", 0.001, "rad2/s2", "Initial gyro-bias variance (Carrara et al., CONASAT)"),
        param("mekf_Q_q", 1e-4, "1/s", "Attitude process noise density: variance per second of a quaternion component (Carrara et al., CONASAT)"),
        param("mekf_Q_b", 1e-10, "rad2/s3", "Gyro-bias process noise density: (rad/s)^2 per second (Carrara et al., CONASAT)"),
        param("mekf_converged_deg", 2.0, "deg", "3-sigma attitude uncertainty below which the filter counts as converged"),
        param("mekf_diverge_deg", 30.0, "deg", "Innovation angle (measured vs predicted attitude) above which the filter counts as diverging"),
        param("fd_dtheta_deg", 0.6, "deg", "Rotation angle spanned by the safe-mode finite-difference rate (eq. 29)"),
        # ---- control laws
        param("bdot_gain", 5.0, "A.m2.s", "B-dot gain kd in m = -kd dB/dt / |B| (eqs. 31-32)"),
        param("mag_kp", 0.0008, "N.m/rad", "Magnetic PD proportional gain (eq. 30 of Carrara et al.)"),
        param("mag_kd", 5.0, "N.m.s/rad", "Magnetic PD derivative gain (eq. 30 of Carrara et al., as printed)"),
        param("mag_deadzone_deg", 5.0, "deg", "Attitude error dead zone of the magnetic PD"),
        param("mag_projection", 0, "", "Dipole from torque: 0 = m = B x u / |B|^2, 1 = B x u / |B| as Carrara et al. print it", "Integer"),
        param("mag_clip", 1, "", "Dipole limit in B-dot and magnetic PD: 1 = clip each axis (Carrara et al.: -m_max < m_i < m_max; detumbles faster), 0 = scale the vector (direction kept)", "Integer"),
        param("mag_ki_dipole", 0.0, "1/s", "Magnetic PD: integral gain in dipole space (b += k dt m_pd, |b_i| <= m_max/2), cancels the residual dipole; 0 = off (Carrara et al., CONASAT)"),
        param("m_residual_comp_B", (0.0, 0.0, 0.0), "A.m2", "Residual dipole known on board (ground calibration, same sign as the plant's m_residual_B); the ACQUISITION magnetic laws add its opposite to cancel it; 0 = no compensation (Carrara et al., CONASAT)"),
        param("acq_eclipse_bdot_rpm", 0.0, "rpm", "ACQUISITION in eclipse: B-dot only while a gyro rate component exceeds this (back above twice it), below it the coils keep the attitude (see acq_eclipse_mekf_pd); 0 = B-dot throughout every eclipse (Carrara et al., CONASAT)"),
        param("acq_eclipse_mekf_pd", False, "", "ACQUISITION in eclipse below acq_eclipse_bdot_rpm: magnetic PD on the MEKF attitude and gyro rate when the filter runs (true), else only the residual-dipole compensation (false)", "Boolean"),
        param("acq_point_mekf", True, "", "ACQUISITION once the MEKF runs (rates low): magnetic PD (eq. 30) with acq_point_kp, acq_point_kd on the MEKF's quaternion error and the gyro rate relative to the target frame, in sunlight and eclipse; false: TRIAD + finite-difference rate with mag_kp, mag_kd in sunlight, B-dot in eclipse throughout (Carrara et al., CONASAT)", "Boolean"),
        param("acq_point_kp", 4.6e-8, "N.m/rad", "ACQUISITION pointing, proportional gain: J wn^2 with J = 0.055 kg.m2, wn = 0.85 n (n = 1.08e-3 rad/s the orbit rate)"),
        param("acq_point_kd", 8.6e-5, "N.m.s/rad", "ACQUISITION pointing, derivative gain: 2 zeta J wn, zeta = 0.85"),
        param("acq_mres_estimate", True, "", "ACQUISITION pointing: estimate the residual dipole from the gyro (least squares on Euler's equation over 60 s blocks) and add its opposite to the dipole: the part m_residual_comp_B leaves uncancelled", "Boolean"),
        param("acq_bdot_rate_rpm", 0.0, "rpm", "ACQUISITION: B-dot also in sunlight while a finite-difference rate exceeds this (back above twice it); 0 = magnetic PD whenever the attitude is known (Carrara et al., CONASAT)"),
        param("pid_kp", 0.006, "N.m/rad", "Wheel PID proportional gain (eq. 25)"),
        param("pid_kd", 0.08, "N.m.s/rad", "Wheel PID derivative gain (eq. 25)"),
        param("pid_ki", 4e-5, "N.m/(rad.s)", "Wheel PID integral gain (eq. 25)"),
        param("pid_int_torque_max", 6.25e-5, "N.m", "Anti-windup clamp of the integral term |ki sum(theta dt)| per axis (10 % of the wheel torque limit)"),
        param("dump_on", True, "", "Magnetic momentum dumping on", "Boolean"),
        param("dump_threshold", 0.3, "", "Fraction of wheel_h_max above which dumping acts"),
        param("dump_gain", 0.05, "1/s", "Dumping gain k in m = k (h x B) / |B|^2 (its torque -k h_perp unloads the wheels)"),
        param("target_frame", 0, "", "Pointing target: 0 = orbit frame (Carrara et al., CONASAT), 2 = LVLH (Dumitriu and Secara, Goliat)", "Integer"),
        param("wheel_sat_fraction", 0.95, "", "Fraction of wheel_h_max at which a wheel counts as saturated (NOMINAL fault)"),
        param("two_axis_kp_z", 3.5875e-5, "N.m/rad", "TWO_AXIS: magnetic PD on body z, proportional gain (J_z wn^2, wn = 0.025 rad/s; the coils deliver 20-60 % of it as B turns)"),
        param("two_axis_kd_z", 2.87e-3, "N.m.s/rad", "TWO_AXIS: magnetic PD on body z, derivative gain (2 J_z wn)"),
        param("two_axis_replan_deg", 2.0, "deg", "TWO_AXIS without magnetorquers: settled error above which the x-y planner re-slews"),
        # ---- operating modes
        param("mode_initial", 0, "", "Mode at start (0 STANDBY, 1 ACQUISITION, 2 NOMINAL, 3 TWO_AXIS)", "Integer"),
        param("separation_delay", 10.0, "s", "Time in STANDBY before ACQUISITION"),
        param("acq_rate_threshold_rpm", 1.0, "rpm", "Each body rate below this for NOMINAL (Carrara et al., CONASAT)"),
        param("acq_persistence", 300.0, "s", "Time the rate and filter conditions must hold before NOMINAL"),
        param("safe_error_deg", 30.0, "deg", "Pointing error that, held for safe_persistence, sends NOMINAL to SAFE"),
        param("safe_persistence", 120.0, "s", "Persistence of a NOMINAL fault before SAFE"),
        param("two_axis_safe_error_deg", 60.0, "deg", "TWO_AXIS: pointing error that, held for two_axis_safe_persistence, sends TWO_AXIS to SAFE"),
        param("two_axis_safe_persistence", 3000.0, "s", "TWO_AXIS: persistence of the pointing fault before SAFE (other faults: safe_persistence)"),
        # ---- inputs: measurements
        inp("gyro_w_B", (0.0,) * 3, "rad/s", "Measured body rate"),
        inp("mag_B_B", (0.0,) * 3, "T", "Measured geomagnetic field, body axes"),
        inp("css_I", (0.0,) * 6, "", "Normalised sun-sensor currents"),
        inp("gnss_r_I", (7008137.0, 0.0, 0.0), "m", "Measured position, inertial"),
        inp("gnss_v_I", (0.0, 7541.0, 0.0), "m/s", "Measured velocity, inertial"),
        inp("gnss_valid", True, "", "A GNSS fix is available", "Boolean"),
        inp("tach_w_wheel", (0.0,) * MAX_WHEELS, "rad/s", "Measured wheel speeds"),
        inp("st_q_BI", (0.0, 0.0, 0.0, 1.0), "", "Star-tracker attitude"),
        inp("st_valid", False, "", "The star-tracker attitude is valid", "Boolean"),
        # ---- inputs: telecommands
        inp("mode_request", -1, "", "Commanded mode, -1 = automatic", "Integer"),
        inp("wheel_failed_tc", (False,) * MAX_WHEELS, "", "Telecommand: wheel k has failed", "Boolean"),
        # ---- outputs: actuator commands
        out("tau_w_cmd", (0.0,) * MAX_WHEELS, "N.m", "Motor torque command on each wheel (the body feels -tau)"),
        out("m_cmd_B", (0.0,) * 3, "A.m2", "Magnetorquer dipole command, body axes"),
        # ---- outputs: evaluation
        out("mode", 0, "", "Operating mode", "Integer"),
        out("q_BI_est", (0.0, 0.0, 0.0, 1.0), "", "Estimated attitude relative to inertial"),
        out("w_BI_B_est", (0.0,) * 3, "rad/s", "Estimated body rate (gyro minus bias, or finite difference in safe mode)"),
        out("gyro_bias_est", (0.0,) * 3, "rad/s", "Estimated gyro bias"),
        out("att_err_euler123", (0.0,) * 3, "rad", "Estimated attitude error, 1-2-3 Euler angles w.r.t. the target frame"),
        out("P_att_diag", (0.0,) * 3, "rad2", "MEKF attitude-error covariance diagonal"),
        out("P_bias_diag", (0.0,) * 3, "rad2/s2", "MEKF gyro-bias covariance diagonal"),
        out("sun_B_est", (0.0,) * 3, "", "Sun unit vector from the six currents, body axes"),
        out("sun_valid", False, "", "The sun vector is valid", "Boolean"),
        out("eclipse", False, "", "Eclipse detected from the sun sensors", "Boolean"),
        out("filter_converged", False, "", "The MEKF has converged", "Boolean"),
    ],
)
