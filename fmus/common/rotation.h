/* rotation.h: quaternions, direction-cosine matrices and Euler angles, the project's one
   rotation convention.

   Convention (Carrara et al., CONASAT; Shuster): q = (e1, e2, e3, eta), scalar LAST, unit
   norm. q_BA is the attitude of frame B relative to frame A; its matrix C_BA = rot_dcm(q_BA)
   maps components:
   v_B = C_BA v_A (a passive, frame rotation). Carrara et al., eq. 3:

       C(q) = (eta^2 - e.e) I + 2 e e^T - 2 eta [e x]

   Composition follows the order of matrices: C(rot_qmul(q, p)) = C(q) C(p), so
   q_CA = rot_qmul(q_CB, q_BA). Kinematics (Carrara et al., eq. 5): q_dot = 1/2 Omega(w) q with w
   the rate of B relative to A in B axes.

   Euler angles: a sequence ijk (an int: 123 is 1-2-3) means C = R_k(t3) R_j(t2) R_i(t1), with
   R_n(t) the elementary frame rotation about axis n. The "1-2-3" of Carrara et al. is 123;
   the x-y-x of Dumitriu and Secara (A = Rx(alpha) Ry(beta) Rx(gamma), v_LVLH = A v_sat) is
   C_sat,LVLH = R1(gamma) R2(beta) R1(alpha), i.e. 121 with angles (alpha, beta, gamma). The 12
   valid sequences: 123, 132, 213, 231, 312, 321, 121, 131, 212, 232, 313, 323.

   Arrays: vectors double[3], matrices double[9] row-major, quaternions double[4]; outputs
   last, and an output may be the same array as an input. */
#ifndef ADCS_ROTATION_H
#define ADCS_ROTATION_H

#define ROT_PI 3.141592653589793   /* math.pi (ISO C's math.h has no M_PI) */

/* ---------------------------------------------------------------- 3-vectors, 3x3 matrices */
double rot_dot(const double a[3], const double b[3]);
void rot_cross(const double a[3], const double b[3], double out[3]);
double rot_norm(const double a[3]);
/* max(-limit, min(limit, x)), signed zeros as the Python's */
double rot_clamp(double x, double limit);
void rot_unit(const double a[3], double out[3]);
void rot_scale(double k, const double a[3], double out[3]);
void rot_add(const double a[3], const double b[3], double out[3]);
void rot_sub(const double a[3], const double b[3], double out[3]);
void rot_mv(const double m[9], const double v[3], double out[3]);    /* m v */
void rot_mtv(const double m[9], const double v[3], double out[3]);   /* m^T v */
void rot_mm(const double a[9], const double b[9], double out[9]);    /* a b */
void rot_transpose(const double m[9], double out[9]);
double rot_det3(const double m[9]);   /* the determinant, by the first row's cofactors */
/* inverse by cofactors; 1 (out unchanged) when the determinant is 0 */
int rot_inv3(const double m[9], double out[9]);
/* C_FA from the rows x, y, z: frame F's axes written in A (v_F = C_FA v_A) */
void rot_frame_from_rows(const double x[3], const double y[3], const double z[3], double out[9]);

/* ---------------------------------------------------------------- quaternions */
double rot_qnorm(const double q[4]);
void rot_qnormalize(const double q[4], double out[4]);
void rot_qconj(const double q[4], double out[4]);                    /* q_AB from q_BA */
void rot_qmul(const double q[4], const double p[4], double out[4]);  /* C(out) = C(q) C(p) */
void rot_qpositive(const double q[4], double out[4]);                /* the same rotation, eta >= 0 */
void rot_dcm(const double q[4], double out[9]);                      /* C(q), Carrara et al. eq. 3 */
void rot_rotate(const double q[4], const double v[3], double out[3]); /* C(q) v */
/* inverse of rot_dcm by Shepperd's method: normalised, eta >= 0 */
void rot_quat_from_dcm(const double c[9], double out[4]);
/* frame rotation by angle (rad) about the axis (normalised here): (a sin(angle/2), cos(angle/2)) */
void rot_quat_from_axis_angle(const double axis[3], double angle, double out[4]);
double rot_rotation_angle(const double q[4]);                        /* principal angle, [0, pi] */
/* q_dot = 1/2 Omega(w) q, Omega = [[-[w x], w], [-w^T, 0]] (Carrara et al., eq. 5) */
void rot_qdot(const double q[4], const double w[3], double out[4]);

/* ---------------------------------------------------------------- Euler angles */
/* R_axis(angle) for axis 1, 2 or 3; 1 for another axis */
int rot_elementary(int axis, double angle, double out[9]);
/* 1 when seq is one of the 12 sequences, else 0 */
int rot_euler_valid(int seq);
/* Each returns 0, or 1 (output unchanged) for a sequence rot_euler_valid refuses. */
int rot_dcm_from_euler(int seq, const double t[3], double c[9]);
/* inverse of rot_dcm_from_euler: t1, t3 in (-pi, pi]; t2 in [-pi/2, pi/2] (Tait-Bryan) or
   [0, pi] (proper); at the singularity t3 = 0 */
int rot_euler_from_dcm(int seq, const double c[9], double t[3]);
int rot_quat_from_euler(int seq, const double t[3], double q[4]);
int rot_euler_from_quat(int seq, const double q[4], double t[3]);

#endif
