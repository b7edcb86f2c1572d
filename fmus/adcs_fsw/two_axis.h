/* two_axis.h: attitude control of a spacecraft with reaction wheels on body x and y only
   (Goliat, Dumitriu and Secara; CONASAT after a z-wheel failure): large manoeuvres by
   principal-axis slews, then fine pointing. Mode TWO_AXIS of the flight software.

   Frames: T is the target frame (LVLH for Goliat), possibly rotating; q_BT, w_BT_B are the
   body attitude and rate relative to it. Output: the torque wanted ON THE BODY about body x
   and y, (Tx, Ty), each within +-torque_max (the assembler commands tau_w = -T).

   Method. Dumitriu and Secara (eq. 2) write the attitude as C_BT = R1(gamma) R2(beta)
   R1(alpha) (x-y-x, sequence 121). Left-multiplying by a rotation about a BODY axis peels one
   factor off: R1(-gamma) C_BT = R2(beta) R1(alpha), then R2(-beta), then R1(-alpha) gives
   C_BT = 1. So three rest-to-rest slews, x by -gamma, y by -beta, x by -alpha, take any attitude to the
   target. The y-x-y decomposition C_BT = R2(c) R1(b) R2(a) works the same way with the axes
   swapped, and each proper-Euler sequence has two branches, (t1, t2, t3) and
   (t1 + pi, -t2, t3 + pi). A small error mostly about z (which no single actuated axis
   reaches) has a cheaper plan, the commutator loop x s, y r, x -s, y -r (net rotation
   ~ -+ s r about z, s ~ sqrt(psi)), closed by two small x, y slews. The planner takes the
   quickest candidate. The decomposition is read from the DCM (rot_euler_from_dcm), never
   from the Euler-angle rates, so beta = 0 or pi is harmless: there the whole rotation is one
   x slew (beta = 0) or a y slew of pi plus one x slew (beta = pi).

   Why it converges. (1) A slew about x (or y) is a rotation about a principal axis (J_B must
   be diagonal): with no gyroscopic coupling the motion stays single-axis, so the actuated
   axis alone carries it. (2) Gyroscopic coupling needs stored momentum: at rest relative to
   the target the total momentum is H = J w_TI, and the target (LVLH) turns about its own y
   axis, which is fixed in inertial space, so H stays consistent with the target motion;
   only the inertia asymmetry leaves a part of H off that axis, which makes a body z rate
   relative to the target of at most (Jz - Jx) / (2 Jz) * n (Goliat: 0.9 % of the orbit
   rate, 5e-4 deg/s). (3) Each slew is a discrete-time bang-(coast)-bang profile: the
   acceleration is constant over whole control periods, so under zero-order hold it is
   exactly realisable, and it uses accel_fraction of the torque limit, leaving the rest for
   feedback. (4) A PD on the x and y components of the error w.r.t. the moving reference
   attitude, plus the profile's mean acceleration over the period as feedforward, tracks the
   profile; the unactuated z component is only fed by products of small tracking errors and
   the slew rate. (5) After the slews a PD holds x and y on the target; there the z error
   has no restoring torque and drifts only at the rate of (2); once settled, an error above
   replan_deg gets a new plan (for a z error, the commutator loop: 0.2 deg takes ~8 s with
   3.4 deg excursions). A slew whose tracking error exceeds abort_deg (an unmodelled
   disturbance) falls back to rate damping and a new plan. Time budget (Goliat,
   accel_fraction 0.8): a slew of pi about x takes 2 sqrt(pi Jx / (0.8 Tmax)) = 14.7 s
   (14.8 s in whole periods), so no plan exceeds 45 s; the Table 1 cases of Dumitriu
   and Secara take 24.5 and 27.1 s.

   What the wheels cannot do: remove a total momentum component along the target z axis
   (it forces a body z rate at the target). That needs an external torque;
   two_axis_fine_pointing_z gives the z torque demand for magnetorquers (CONASAT),
   two_axis_magnetic_assist_dipole the dipole that makes it (plus x-y momentum dumping), and
   two_axis_magnetic_z_leak_xy the x-y torque of the plain z dipole, for the wheels to cancel.

   Conventions: quaternions scalar last (q = (e1, e2, e3, eta)), vectors double[3], the
   inertia double[9] row-major; axis 0 = body x, 1 = body y. Every function reproduces
   fmus/adcs_fsw/two_axis.py of the reference bit for bit (two_axis.c says how). */
#ifndef ADCS_TWO_AXIS_H
#define ADCS_TWO_AXIS_H

#include <stddef.h>

enum { TWO_AXIS_DAMP = 0, TWO_AXIS_SLEW = 1, TWO_AXIS_FINE = 2 };   /* TwoAxis.phase */

#define TWO_AXIS_MAX_SLEWS 6     /* the longest plan: the z loop's four slews and two closing ones */
#define TWO_AXIS_MIN_SLEW 1e-6   /* rad: a smaller slew is skipped (it would only cost periods) */
#define TWO_AXIS_ERROR_MAX 512   /* room for two_axis_init's message */

/* The keyword options of the controller; two_axis_options gives the defaults. */
typedef struct {
    double accel_fraction;  /* share of the torque limit the slew profiles use, (0, 1); 0.8 */
    double rate_max;        /* rad/s, cap on slew rates (e.g. wheel momentum limit / J); inf */
    double bandwidth;       /* rad/s, PD natural frequency wn, (0, 0.5 / dt); 1.5 */
    double damping;         /* PD damping ratio zeta, [0.3, 2]; 0.9 */
    double replan_deg;      /* deg, settled error above which FINE plans a correction; 0.2 */
    double settle_time;     /* s, time in FINE before that check; 3 */
    double abort_deg;       /* deg, slew tracking error that triggers DAMP + replan, (0, 90]; 10 */
    double rest_rate;       /* rad/s, x-y rate below which DAMP hands over to planning; 1e-3 */
} TwoAxisOptions;

/* One slew of a plan: rotate the body by `angle` (rad) about `axis`, starting at t_start
   from the attitude q_start (relative to T), on the profile (n_acc, n_coast, accel) of
   two_axis_slew_profile. */
typedef struct {
    int axis;
    double angle, t_start, n_acc, n_coast, accel, q_start[4];
} TwoAxisSlew;

/* Everything the controller keeps (plain data: an FMU state is a byte copy). */
typedef struct {
    /* set by two_axis_init */
    double J[3];             /* principal inertia (the diagonal of J_B), kg.m2 */
    double torque_max[2];    /* N.m, body x and y */
    double h;                /* control period, s */
    double accel_max[2];     /* accel_fraction torque_max / J, rad/s2 */
    double rate_max;         /* rad/s */
    double kp[2], kd[2];     /* fine-pointing PD gains: J wn^2, 2 zeta wn J */
    double wn2, zwn2;        /* wn^2 and 2 zeta wn, for the tracking PD */
    double replan;           /* rad */
    double settle_time;      /* s */
    double abort2;           /* (2 sin(abort / 2))^2, compared with |2 eps|^2 */
    double rest_rate;        /* rad/s */
    /* the manoeuvre */
    int phase;               /* TWO_AXIS_DAMP, _SLEW or _FINE */
    int plans;               /* plans made since the last reset (1 = no correction needed) */
    int n_plan;              /* slews in plan */
    int k;                   /* the slew flown (SLEW) */
    TwoAxisSlew plan[TWO_AXIS_MAX_SLEWS];
    double plan_end;         /* time the current plan's last slew ends, s */
    /* the slew flown: its axis, start, acceleration, start attitude and profile times
       (end of acceleration T1, of coasting T2, of the slew Tf; coast rate wc; angle thf) */
    int axis;
    double t0, a, q0[4], T1, T2, Tf, wc, thf;
    double t_fine;           /* time FINE was entered, s */
} TwoAxis;

/* The defaults of the options (TwoAxisController's keyword defaults). */
void two_axis_options(TwoAxisOptions *o);

/* TwoAxisController.__init__: check the parameters and build the controller in DAMP with no
   plan. J_B the onboard inertia (must be diagonal, principal axes = body axes, positive),
   torque_max_xy the body torque limits on x and y (N.m; a scalar limit is passed as a pair),
   dt the control period (s; the zero-order-hold interval the profiles are built on).
   Returns 0, or 1 with error holding the Python's ParameterError message word for word
   ("parameter bandwidth = 6 is invalid: valid range is (0, 5) rad/s"; the model passes it
   on with model_error(r, "%s", error)). error has room for `size` bytes
   (TWO_AXIS_ERROR_MAX is enough). */
int two_axis_init(TwoAxis *c, const double J_B[9], const double torque_max_xy[2], double dt,
                  const TwoAxisOptions *o, char *error, size_t size);

/* TwoAxisController.reset: start a manoeuvre at time t from the current state: plan at once
   if the x-y rate is below rest_rate, else DAMP first. Clears the plan count. */
void two_axis_reset(TwoAxis *c, double t, const double q_BT[4], const double w_BT_B[3]);

/* TwoAxisController.command: the body torque T_xy = (Tx, Ty), N.m, for the period starting
   at t (the wheels get tau_w = -T). Advances the phase (slew to slew, FINE, a correction
   plan, an abort to DAMP). */
void two_axis_command(TwoAxis *c, double t, const double q_BT[4], const double w_BT_B[3],
                      double T_xy[2]);

/* TwoAxisController.decompose: the quickest slew sequence to the target from q_BT, without
   the slews under TWO_AXIS_MIN_SLEW (as flown): axes[i] (0 = x, 1 = y) by angles[i] rad,
   in order. Returns the number of slews (<= TWO_AXIS_MAX_SLEWS). */
int two_axis_decompose(const TwoAxis *c, const double q_BT[4], int axes[TWO_AXIS_MAX_SLEWS],
                       double angles[TWO_AXIS_MAX_SLEWS]);

/* The same sequence with every slew kept (the quickest candidate of decompose: the four
   three-slew Euler decompositions and, for an error mostly about z, the z loop). */
int two_axis_sequence(const TwoAxis *c, const double q_BT[4], int axes[TWO_AXIS_MAX_SLEWS],
                      double angles[TWO_AXIS_MAX_SLEWS]);

/* TwoAxisController._slew_time: duration (s) of a slew of `angle` about `axis` in whole
   periods (0 under TWO_AXIS_MIN_SLEW). */
double two_axis_slew_time(const TwoAxis *c, int axis, double angle);

/* q_BT after the body slews (axes[i], angles[i]), i = 0 .. n-1, in order: C <- R_axis(angle) C
   each (two_axis.py's _apply). out may be q_BT. */
void two_axis_apply(int n, const int *axes, const double *angles, const double q_BT[4],
                    double out[4]);

/* slew_profile: discrete-time rest-to-rest profile for a rotation `angle` (rad): constant
   acceleration for n_acc periods of h, coast n_coast periods, constant deceleration n_acc
   periods, with |accel| <= accel_max and peak rate <= rate_max; the signed accel carries the
   direction. The counts are whole numbers held as doubles (as the Python's ints enter its
   float arithmetic). */
void two_axis_slew_profile(double angle, double accel_max, double rate_max, double h,
                           double *n_acc, double *n_coast, double *accel);

/* fine_pointing_xy: steady-state PD on body x and y (wheels): T_i = -kp_i dtheta_i - kd_i w_i,
   with dtheta = 2 sign(eta) eps the small error rotation of B w.r.t. T, clipped per axis to
   +-torque_max_xy[i]. */
void two_axis_fine_pointing_xy(const double q_BT[4], const double w_BT_B[3], const double kp_xy[2],
                               const double kd_xy[2], const double torque_max_xy[2], double T_xy[2]);

/* fine_pointing_z: desired body z torque for a magnetically assisted third axis (CONASAT with
   its z wheel failed): u_z = -kp_z dtheta_z - kd_z w_z. The assembler makes it with
   m = B x u / |B|^2, u = (0, 0, u_z): only the part of u normal to B is produced, so the
   axis is controllable on average over an orbit as B turns, not at every instant. */
double two_axis_fine_pointing_z(const double q_BT[4], const double w_BT_B[3], double kp_z, double kd_z);

/* magnetic_z_leak_xy: x and y torque of the dipole m = B x (0, 0, u_z) / |B|^2:
   m x B = u - (u.b) b with b = B/|B|, so the leak is -u_z b_z (b_x, b_y); the wheels should
   subtract it. */
void two_axis_magnetic_z_leak_xy(double u_z, const double B_B[3], double T_xy[2]);

/* magnetic_assist_dipole: the dipole m (A.m2) for the magnetically assisted third axis
   (wheels on x and y only), z first. Torque m x B is any vector normal to B
   (m = B x T / |B|^2 gives exactly T for T . B = 0). With b = B/|B|: the z demand u_z is
   projected on that plane, T_z = u_z (e_z - b_z b) (its z part u_z (1 - b_z^2): z is
   controllable on average as B turns); the x-y demand d_xy (wheel-momentum dumping, made by
   the wheels' cancelling the magnetic x-y torque) is projected on v = b x e_z =
   (b_y, -b_x, 0), the one direction normal to both B and z, so dumping never disturbs z.
   Limits: the z dipole is scaled into m_max (direction kept), then the largest share
   alpha <= 1 of the dumping dipole that still fits is added. B = 0 gives m = 0. Its torque
   is rot_cross(m, B_B). */
void two_axis_magnetic_assist_dipole(double u_z, const double d_xy[2], const double B_B[3],
                                     const double m_max[3], double m[3]);

#endif
