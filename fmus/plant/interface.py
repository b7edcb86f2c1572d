"""The plant FMU's connectors and parameters (defaults: CONASAT 8U, Carrara et al.)."""
from ..common.conasat import CONASAT
from ..common.interface import Interface, inp, out, param

MAX_WHEELS = 4

PLANT = Interface(
    "Plant",
    "CubeSat plant: rigid-body attitude dynamics with reaction wheels and magnetorquers, "
    "truth orbit (two-body + J2), geomagnetic field (IGRF), sun and Earth shadow, "
    "disturbance torques",
    [
        # ---- mass properties and actuators
        param("J_B", CONASAT["J_B"], "kg.m2",
              "Spacecraft inertia about its centre of mass, body axes (wheels' spin inertia included)"),
        param("n_wheels", CONASAT["n_wheels"], "", "Number of reaction wheels in use (0 to 4)", "Integer"),
        param("wheel_axis_B", CONASAT["wheel_axis_B"], "", "Unit spin axis of each wheel, body axes (one row a wheel)"),
        param("wheel_J", (1.88e-5,) * 4, "kg.m2", "Spin inertia of each wheel rotor"),
        param("wheel_torque_max", CONASAT["wheel_torque_max"], "N.m", "Maximum motor torque of each wheel"),
        param("wheel_h_max", CONASAT["wheel_h_max"], "N.m.s", "Maximum stored momentum of each wheel"),
        param("wheel_viscous", (0.0,) * 4, "N.m.s/rad", "Viscous friction coefficient of each wheel"),
        param("wheel_coulomb", (0.0,) * 4, "N.m", "Coulomb friction torque of each wheel"),
        param("wheel_h0", (0.0,) * 4, "N.m.s", "Initial absolute spin momentum Jw (Omega + a.w) of each wheel"),
        param("mtq_dipole_max", CONASAT["mtq_dipole_max"], "A.m2", "Magnetorquer dipole limit per body axis"),
        # ---- orbit
        param("epoch_utc", CONASAT["epoch_utc"], "", "Epoch of the initial state, UTC, ISO 8601", "String"),
        param("orbit_a", CONASAT["orbit_a"], "m", "Semi-major axis"),
        param("orbit_e", CONASAT["orbit_e"], "", "Eccentricity, 0 <= e < 1"),
        param("orbit_i_deg", CONASAT["orbit_i_deg"], "deg", "Inclination"),
        param("orbit_raan_deg", CONASAT["orbit_raan_deg"], "deg", "Right ascension of the ascending node (0.71 with the default epoch: eclipses begin near 2240, 8065 and 13890 s as in Carrara et al. (CONASAT))"),
        param("orbit_argp_deg", CONASAT["orbit_argp_deg"], "deg", "Argument of perigee"),
        param("orbit_nu_deg", CONASAT["orbit_nu_deg"], "deg", "True anomaly at the epoch"),
        param("j2_on", True, "", "Include the J2 perturbation in the orbit", "Boolean"),
        # ---- environment
        param("field_model", 0, "", "Geomagnetic field: 0 = IGRF, 1 = tilted dipole (IGRF degree 1)", "Integer"),
        param("igrf_degree", 13, "", "IGRF truncation degree, 1 to 13", "Integer"),
        # ---- disturbances
        param("residual_dipole_on", True, "", "Residual magnetic dipole torque on", "Boolean"),
        param("m_residual_B", CONASAT["m_residual_B"], "A.m2", "Residual magnetic dipole, body axes"),
        param("gravity_gradient_on", True, "", "Gravity-gradient torque on", "Boolean"),
        param("aero_on", False, "", "Aerodynamic torque on (exponential atmosphere)", "Boolean"),
        param("aero_area", 0.06, "m2", "Aerodynamic reference area"),
        param("aero_cd", 2.2, "", "Drag coefficient"),
        param("aero_cp_B", (0.01, 0.0, 0.0), "m", "Centre of pressure relative to the centre of mass, body axes"),
        param("aero_corotating", True, "", "Drag on the velocity relative to the atmosphere co-rotating "
              "with the Earth (False: relative to inertial)", "Boolean"),
        # ---- initial attitude and rate
        param("att0_frame", 0, "", "Initial attitude relative to: 0 = orbit frame (Carrara et al.: x zenith, "
              "z orbit normal), 1 = inertial, 2 = LVLH (Dumitriu and Secara: z nadir, y anti-normal)", "Integer"),
        param("att0_euler_seq", 123, "", "Euler sequence of att0_euler_deg (e.g. 123, 121, 313); "
              "0 = use q0 instead", "Integer"),
        param("att0_euler_deg", (60.0, 30.0, 40.0), "deg", "Initial Euler angles (t1, t2, t3)"),
        param("q0", (0.0, 0.0, 0.0, 1.0), "", "Initial quaternion (scalar last) when att0_euler_seq = 0"),
        param("att0_offset_deg", (0.0, 0.0, 0.0), "deg", "Rotation vector of a further rotation of the initial body "
              "frame, after att0_euler_deg or q0: C_BA = C(offset) C_BA (an attitude dispersed about a nominal one)"),
        param("w0_BI_B_rpm", (0.6, 0.3, 0.9), "rpm", "Initial body rate, body axes: relative to inertial, "
              "or to the att0_frame frame when w0_relative_to_att0_frame"),
        param("w0_relative_to_att0_frame", False, "", "w0_BI_B_rpm is the rate relative to the att0_frame frame "
              "(0 = at rest in the orbit frame or LVLH): w_BI = w0 + C_BA w_AI at t0", "Boolean"),
        # ---- numerics and evaluation
        param("integrator_step", 0.05, "s", "Longest RK4 sub-step: a communication step h takes ceil(h / integrator_step) "
              "equal sub-steps"),
        param("env_period", 1.0, "s", "Period of the environment grid (orbit, field, sun, shadow, density), "
              "interpolated in between; a whole multiple of integrator_step, at most 60 s"),
        param("nadir_axis_B", (-1.0, 0.0, 0.0), "", "Body axis whose angle to nadir is output"),
        # ---- inputs
        inp("tau_w_cmd", (0.0,) * MAX_WHEELS, "N.m", "Motor torque command on each wheel (dh_w/dt = tau; the body feels -tau)"),
        inp("wheel_failed", (False,) * MAX_WHEELS, "", "Wheel failure: a failed wheel delivers no torque", "Boolean"),
        inp("wheel_stuck", (False,) * MAX_WHEELS, "", "Stuck wheel: the rotor is locked to the body (its speed relative "
            "to the body held at zero by the lock, no motor torque reaches it)", "Boolean"),
        inp("wheel_torque_scale", (1.0,) * MAX_WHEELS, "", "Degraded wheel: the fraction, 0 to 1, of the torque a "
            "healthy wheel would deliver for the command (1 healthy)"),
        inp("m_cmd_B", (0.0, 0.0, 0.0), "A.m2", "Magnetorquer dipole command, body axes"),
        # ---- truth outputs
        out("q_BI", (0.0, 0.0, 0.0, 1.0), "", "Attitude of body relative to inertial (GCRF), scalar last"),
        out("w_BI_B", (0.0,) * 3, "rad/s", "Body rate relative to inertial, body axes"),
        out("r_I", (0.0,) * 3, "m", "Position, inertial"),
        out("v_I", (0.0,) * 3, "m/s", "Velocity, inertial"),
        out("B_B", (0.0,) * 3, "T", "Geomagnetic field at the spacecraft, body axes"),
        out("sun_B", (0.0,) * 3, "", "Unit vector to the sun, body axes"),
        out("illumination", 1.0, "", "Fraction of the solar disc visible (0 umbra, 1 sunlight)"),
        out("w_wheel", (0.0,) * MAX_WHEELS, "rad/s", "Wheel speed relative to the body"),
        out("h_wheel", (0.0,) * MAX_WHEELS, "N.m.s", "Absolute spin momentum Jw (Omega + a.w) of each wheel"),
        out("tau_wheel", (0.0,) * MAX_WHEELS, "N.m", "Motor torque delivered to each wheel (mean over the last step)"),
        out("m_B", (0.0,) * 3, "A.m2", "Magnetorquer dipole applied (command clipped), body axes"),
        out("tau_mtq_B", (0.0,) * 3, "N.m", "Magnetorquer torque, body axes"),
        out("tau_dist_B", (0.0,) * 3, "N.m", "Sum of disturbance torques, body axes"),
        out("H_I", (0.0,) * 3, "N.m.s", "Total angular momentum (body + wheels), inertial"),
        out("E_kin", 0.0, "J", "Rotational kinetic energy of body and wheels"),
        # ---- evaluation outputs
        out("q_BO", (0.0, 0.0, 0.0, 1.0), "", "Attitude relative to the orbit frame of Carrara et al. (CONASAT)"),
        out("euler123_BO", (0.0,) * 3, "rad", "1-2-3 Euler angles of q_BO"),
        out("w_BO_B", (0.0,) * 3, "rad/s", "Body rate relative to the orbit frame, body axes"),
        out("q_BL", (0.0, 0.0, 0.0, 1.0), "", "Attitude relative to the LVLH frame of Dumitriu and Secara (Goliat)"),
        out("euler121_BL", (0.0,) * 3, "rad", "x-y-x Euler angles (alpha, beta, gamma) of q_BL, Dumitriu and Secara, eq. 2"),
        out("nadir_angle", 0.0, "rad", "Angle between nadir_axis_B and the nadir direction"),
    ],
)
