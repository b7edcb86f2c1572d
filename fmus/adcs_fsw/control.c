/* control.c: the control laws of the flight software (Carrara et al., CONASAT, sec. 4 and 6) and
   the wheel-torque allocation.

   Conventions: the body torque u_B is the torque the controller wants on the spacecraft body;
   a wheel's motor torque tau_k (dh_k/dt = tau_k) acts on the body as -tau_k a_k, so the body
   torque of the wheel set is -A tau with A = [a_1 ... a_n] (3 x n). The magnetorquer torque on
   the body is m x B.

   Laws (equation numbers of Carrara et al., CONASAT):
   - B-dot, eqs. 31-32: Bdot ~ (B(t) - B(t - dt)) / dt, m = -kd Bdot / |B|. Bdot/|B| has the
     unit 1/s, so kd is in A.m2.s (the paper's value: 5).
   - Detumbling alternatives (acq_law, not in the paper): bang-bang B-dot m_i = -m_max sgn(dB_i);
     m = k (w x B)/|B| from the gyro; its box optimum for |H|, m_i = -m_max sgn((B x J w)_i).
   - Magnetic PD, eq. 30 with the PD of eq. 25: u = -kp theta - kd w, then the dipole whose
     torque m x B is the part of u perpendicular to B, m = B x u / |B|^2 ((B x u) x B =
     |B|^2 u - (u.B) B). The paper prints m = B x u / |B| (its torque is |B| u_perp): kept as an
     option. Off inside a dead zone on the principal error angle (the paper: 5 deg).
   - Safe-mode pointing (not in the paper): the same eq. 30 dipole on the quaternion error
     theta = 2 sign(eta) eps (fsw_attitude_error) with small gains (wn below the orbit rate,
     README), and the residual dipole estimated from the gyro (FswMres) and cancelled.
   - Wheel PID, eq. 25: u_k = -kp theta_k - ki sum_{i<=k} theta_i dt - kd w_k, with
     conditional-integration anti-windup and a clamped integral.
   - Momentum dumping (not in the paper): m = k (h x B) / |B|^2 gives m x B = -k h_perp, a
     torque that removes the stored wheel momentum h while the PID holds the attitude (the
     wheels take up the magnetic torque, dh/dt = -k h_perp). The order h x B matters: B x h
     would pump momentum in.
   Every dipole is limited per axis by scaling the whole vector (its direction is kept); B-dot
   and the magnetic PD may instead clip each axis on its own (Carrara et al.: -m_max < m_i < m_max),
   which keeps every component's sign, so -m.Bdot (the rate of kinetic-energy loss of B-dot) is
   larger: saturated, it is the bang-bang B-dot, the largest loss the per-axis limits allow.

   Allocation: tau = -pinv(A_active) u, the minimum-norm torques, scaled down as a whole so
   that every |tau_k| <= tau_max_k (the delivered torque keeps the commanded direction). The
   pseudo-inverse comes from a one-sided Jacobi SVD of A_active, with numpy.linalg.pinv's and
   matrix_rank's cut-offs; for axes that are orthonormal (three wheels on the body axes) it is
   exactly A^T, tau_k = -a_k . u. */
#include <float.h>
#include <math.h>
#include <string.h>

#include "rotation.h"
#include "state.h"

#define PINV_RCOND 1e-15      /* numpy.linalg.pinv: singular values <= rcond s_max count as 0 */
#define JACOBI_SWEEPS 60

static const double ZERO3[3] = {0.0, 0.0, 0.0};
static const double NO_LIMIT[3] = {INFINITY, INFINITY, INFINITY};

/* v scaled by the largest factor <= 1 that puts every |v_i| within limits_i */
void fsw_clip_vector(const double *v, const double *limits, int n, double *out)
{
    double s = 1.0;
    for (int i = 0; i < n; i++) {
        const double ax = v[i] >= 0.0 ? v[i] : -v[i];
        if (ax > limits[i] && limits[i] / ax < s) s = limits[i] / ax;
    }
    for (int i = 0; i < n; i++) out[i] = s == 1.0 ? v[i] : s * v[i];
}

/* each component of v clipped to +-limits_i on its own (the direction may change) */
void fsw_clip_axes(const double v[3], const double limits[3], double out[3])
{
    for (int i = 0; i < 3; i++) {
        const double x = v[i], lim = limits[i];
        out[i] = x > lim ? lim : x < -lim ? -lim : x;
    }
}

static void clip(const double m[3], const double m_max[3], int per_axis, double out[3])
{
    if (per_axis) fsw_clip_axes(m, m_max, out);
    else fsw_clip_vector(m, m_max, 3, out);
}

/* eqs. 31-32: m = -kd (B - B_prev) / (dt |B|) plus the constant dipole `bias` (e.g. the one
   cancelling the residual dipole), clipped. B in T, dt in s, m in A.m2. */
void fsw_bdot_dipole(const double B[3], const double B_prev[3], double dt, double gain, const double m_max[3],
                     int per_axis, const double bias[3], double m[3])
{
    const double nb = rot_norm(B);
    if (nb == 0.0 || dt <= 0.0) {
        clip(bias, m_max, per_axis, m);
        return;
    }
    const double k = -gain / (dt * nb);
    const double v[3] = {(B[0] - B_prev[0]) * k + bias[0], (B[1] - B_prev[1]) * k + bias[1],
                         (B[2] - B_prev[2]) * k + bias[2]};
    clip(v, m_max, per_axis, m);
}

/* the detumbling laws acq_law 1-3 (README "Detumbling laws"), each with the constant dipole
   `bias`. sgn(0) = 0: a component with no effect on the loss gets no dipole. */
static double sgn(double x)
{
    return x > 0.0 ? 1.0 : x < 0.0 ? -1.0 : 0.0;
}

/* the bang-bang laws switch m_i between bias_i -+ (m_max_i - |bias_i|): the compensation dipole
   (|bias_i| <= m_max_i) stays whole, so the residual dipole is cancelled in every cycle instead of
   being clipped away on the axes where the law and the compensation agree */
static double bang_amplitude(double m_max, double bias)
{
    const double a = m_max - fabs(bias);
    return a > 0.0 ? a : 0.0;
}

/* acq_law 1's field rate: Bdot_f += a ((B - B_prev) / dt - Bdot_f), a = dt / (tau + dt), a
   first-order low-pass of the differenced field (tau = 0: the raw difference). The
   magnetometer's noise (100 nT per sample) is as large as the change of the field over one
   0.1 s cycle at 1 rpm; the filter trades that noise against a lag of the field rate by tau. */
void fsw_bdot_filter(double bdot_f[3], int fresh, const double B[3], const double B_prev[3], double dt, double tau)
{
    const double a = dt / (tau + dt);
    for (int i = 0; i < 3; i++) {
        const double raw = (B[i] - B_prev[i]) / dt;
        bdot_f[i] = fresh ? raw : bdot_f[i] + a * (raw - bdot_f[i]);
    }
}

/* acq_law 1, bang-bang B-dot: m_i = -m_max_i sgn(Bdot_i). With Bdot_B = B x w (field fixed in
   inertial space) this maximises the energy loss -m.(B x w) over the box, from the
   magnetometer alone. */
void fsw_bdot_bang_dipole(const double bdot[3], const double m_max[3], const double bias[3], double m[3])
{
    for (int i = 0; i < 3; i++) m[i] = bias[i] - bang_amplitude(m_max[i], bias[i]) * sgn(bdot[i]);
}

/* acq_law 2: m = k (w x B) / |B| from the gyro rate w, i.e. eq. 32 with its rigid-body
   Bdot = B x w: torque m x B = -k |B| w_perp, energy rate -k |B| |w_perp|^2 <= 0 */
void fsw_rate_cross_dipole(const double w[3], const double B[3], double gain, const double m_max[3], int per_axis,
                           const double bias[3], double m[3])
{
    const double nb = rot_norm(B);
    if (nb == 0.0) {
        clip(bias, m_max, per_axis, m);
        return;
    }
    double c[3];
    rot_cross(w, B, c);
    const double k = gain / nb;
    const double v[3] = {c[0] * k + bias[0], c[1] * k + bias[1], c[2] * k + bias[2]};
    clip(v, m_max, per_axis, m);
}

/* acq_law 3, box-optimal momentum removal: m_i = -m_max_i sgn((B x J w)_i), the box's
   minimum of d|H|/dt = m.(B x H)/|H| with H = J w (the bound's greedy law) */
void fsw_momentum_bang_dipole(const double J[9], const double w[3], const double B[3], const double m_max[3],
                              const double bias[3], double m[3])
{
    const double H[3] = {J[0] * w[0] + J[1] * w[1] + J[2] * w[2], J[3] * w[0] + J[4] * w[1] + J[5] * w[2],
                         J[6] * w[0] + J[7] * w[1] + J[8] * w[2]};
    double c[3];
    rot_cross(B, H, c);
    for (int i = 0; i < 3; i++) m[i] = bias[i] - bang_amplitude(m_max[i], bias[i]) * sgn(c[i]);
}

/* the dipole producing the part of u perpendicular to B: B x u / |B|^2 (projection 0) or the
   paper's B x u / |B| (projection 1), clipped */
void fsw_torque_to_dipole(const double u[3], const double B[3], int projection, const double m_max[3],
                          int per_axis, double m[3])
{
    const double b2 = rot_dot(B, B);
    if (b2 == 0.0) {
        m[0] = m[1] = m[2] = 0.0;
        return;
    }
    const double d = projection == 0 ? b2 : sqrt(b2);
    double c[3];
    rot_cross(B, u, c);
    const double v[3] = {c[0] / d, c[1] / d, c[2] / d};
    clip(v, m_max, per_axis, m);
}

/* pointing (eq. 30): u = -kp theta - kd w made a dipole, plus the constant dipole `bias` (the
   integral compensating the residual dipole), clipped; u is zero while the principal error
   angle is inside the dead zone. m_pd: the PD dipole before the bias and the clip. */
void fsw_mag_pd_dipole(const double theta[3], double error_angle, const double w[3], const double B[3],
                       double kp, double kd, double deadzone, int projection, const double m_max[3],
                       int per_axis, const double bias[3], double m[3], double m_pd[3])
{
    double u[3] = {0.0, 0.0, 0.0};
    if (!(error_angle < deadzone))
        for (int i = 0; i < 3; i++) u[i] = -kp * theta[i] - kd * w[i];
    fsw_torque_to_dipole(u, B, projection, NO_LIMIT, 0, m_pd);
    const double v[3] = {m_pd[0] + bias[0], m_pd[1] + bias[1], m_pd[2] + bias[2]};
    clip(v, m_max, per_axis, m);
}

/* theta = 2 sign(eta) eps of the error quaternion q: the rotation vector to first order and,
   unlike Euler angles, continuous up to 180 deg (the PD of Lovera and Astolfi) */
void fsw_attitude_error(const double q[4], double theta[3])
{
    const double s = q[3] >= 0.0 ? 2.0 : -2.0;
    theta[0] = s * q[0];
    theta[1] = s * q[1];
    theta[2] = s * q[2];
}

/* m = k (h x B) / |B|^2: its torque m x B = -k h_perp unloads the wheels */
void fsw_dump_dipole(const double h_B[3], const double B[3], double gain, const double m_max[3], double m[3])
{
    const double hx = h_B[0], hy = h_B[1], hz = h_B[2], bx = B[0], by = B[1], bz = B[2];
    const double b2 = bx * bx + by * by + bz * bz;
    if (b2 == 0.0) {
        m[0] = m[1] = m[2] = 0.0;
        return;
    }
    const double k = gain / b2;
    const double v[3] = {(hy * bz - hz * by) * k, (hz * bx - hx * bz) * k, (hx * by - hy * bx) * k};
    fsw_clip_vector(v, m_max, 3, m);
}

/* h_B = sum_k a_k J_k w_k and h_k = J_k w_k from the tachometer speeds of the n wheels */
void fsw_wheel_momentum(const double axes[][3], const double wheel_J[], const double w_wheel[], int n,
                        double h_B[3], double h_k[])
{
    double hx = 0.0, hy = 0.0, hz = 0.0;
    for (int k = 0; k < n; k++) {
        const double h = wheel_J[k] * w_wheel[k];
        hx += axes[k][0] * h;
        hy += axes[k][1] * h;
        hz += axes[k][2] * h;
        h_k[k] = h;
    }
    h_B[0] = hx;
    h_B[1] = hy;
    h_B[2] = hz;
}

/* ------------------------------------------------------------------ residual-dipole estimator */
/* Least squares of the spacecraft's residual dipole m_res (constant in body axes) from the
   gyro. Over a block of n cycles Euler's equation (Carrara et al., eq. 7: d(J w + h)/dt =
   m x B + m_res x B - w x (J w + h)) integrates to
       J (w_end - w_start) + (h_end - h_start) - sum_i (m_i x B_i - w_i x (J w_i + h_i)) P = m_res x S,
   S = sum_i B_i P
   (m_i, B_i, h_i: dipole commanded, field measured and wheel momentum on cycle i, held to the
   next), i.e. y = -[S x] m_res, whose normal equations accumulate M += |S|^2 I - S S^T and
   c += S x y, both first multiplied by `forget` per block (old blocks fade). A block with a rate
   component above `rate_max` is dropped: there the gyroscopic term and a gyro-bias estimate
   still converging outweigh the residual torque (5e-7 N.m). The part of m_res along a field
   direction that never turns is unobservable and harmless; a small ridge keeps it at zero. A
   block of 60 s makes the gyro's endpoint noise (5 deg/h) 1/14 of the residual torque's
   impulse. */
void fsw_mres_init(FswMres *e, const double J[9], double period, int64_t block_cycles, int64_t min_blocks,
                   double forget, double rate_max)
{
    memset(e, 0, sizeof *e);
    memcpy(e->J, J, sizeof e->J);
    e->P = period;
    e->n = block_cycles;
    e->min_blocks = min_blocks;
    e->forget = forget;
    e->rate_max = rate_max;
}

/* start a new block on the next sample (the rate history was interrupted) */
void fsw_mres_reset(FswMres *e)
{
    e->open = 0;
}

/* 1 when the normal equations are singular (every block's field summed to zero) */
static int mres_accumulate(FswMres *e, const double y[3], const double S[3])
{
    const double s2 = rot_dot(S, S), f = e->forget;
    double sy[3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) e->M[3 * i + j] = f * e->M[3 * i + j] + (i == j ? s2 : 0.0) - S[i] * S[j];
    rot_cross(S, y, sy);
    for (int i = 0; i < 3; i++) e->c[i] = f * e->c[i] + sy[i];
    e->blocks += 1;
    if (e->blocks >= e->min_blocks) {
        const double *M = e->M;
        const double ridge = 1e-4 * (M[0] + M[4] + M[8]) / 3.0;
        double A[9], inv[9];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) A[3 * i + j] = M[3 * i + j] + (i == j ? ridge : 0.0);
        if (rot_inv3(A, inv)) return 1;
        rot_mv(inv, e->c, e->estimate);
    }
    return 0;
}

/* w: the rate measured this cycle; m, B, h: the dipole commanded, the field measured and the
   wheel momentum (body axes) this cycle. Returns 0, or 1 when a completed block leaves the
   normal equations singular (no estimate). */
int fsw_mres_update(FswMres *e, const double w[3], const double m[3], const double B[3], const double h[3])
{
    if (e->open && e->count == e->n) {
        if (e->calm) {
            double dw[3], jdw[3], y[3];
            for (int i = 0; i < 3; i++) dw[i] = w[i] - e->w0[i];
            rot_mv(e->J, dw, jdw);
            for (int i = 0; i < 3; i++) y[i] = jdw[i] + (h[i] - e->h0[i]) - e->tau[i];
            if (mres_accumulate(e, y, e->S)) return 1;
        }
        e->open = 0;
    }
    if (!e->open) {
        e->open = 1;
        memcpy(e->w0, w, sizeof e->w0);
        memcpy(e->h0, h, sizeof e->h0);
        e->count = 0;
        memcpy(e->tau, ZERO3, sizeof e->tau);
        memcpy(e->S, ZERO3, sizeof e->S);
        e->calm = 1;
    }
    double wmax = fabs(w[0]);
    if (fabs(w[1]) > wmax) wmax = fabs(w[1]);
    if (fabs(w[2]) > wmax) wmax = fabs(w[2]);
    e->calm = e->calm && wmax <= e->rate_max;
    double mb[3], jw[3], hw[3], wh[3];
    rot_cross(m, B, mb);
    rot_mv(e->J, w, jw);
    for (int i = 0; i < 3; i++) hw[i] = jw[i] + h[i];
    rot_cross(w, hw, wh);
    for (int i = 0; i < 3; i++) {
        const double g = mb[i] - wh[i];
        e->tau[i] = e->tau[i] + g * e->P;
        e->S[i] = e->S[i] + B[i] * e->P;
    }
    e->count += 1;
    return 0;
}

/* ------------------------------------------------------------------ dipole integral, dumping */
/* Integral action of the magnetic PD in dipole space: a residual dipole m_res (constant in
   body axes) makes the torque m_res x B, which a PD alone holds only with a standing error;
   the PD dipole needed to cancel it is -m_res projected normal to B, and as B turns in the
   body over an orbit those projections span 3-D, so b converges to -m_res (rate k, 1/s). */
void fsw_dipole_integral_update(FswDipoleIntegral *di, const double m_pd[3], double dt)
{
    const double k = di->k * dt;
    for (int i = 0; i < 3; i++) di->b[i] = rot_clamp(di->b[i] + k * m_pd[i], di->lim[i]);
}

/* dumping starts above the threshold fraction and stops below half of it */
int fsw_dumping_update(FswDumping *dm, double fraction)
{
    dm->active = dm->active ? fraction >= dm->off_level : fraction > dm->on_level;
    return dm->active;
}

/* ------------------------------------------------------------------ allocation */
/* The singular values s (m of them) of the 3 x m matrix whose columns are the m axes, with
   V (m x m, row-major) and U (3 x m, column j of unit norm or zero) of A = U diag(s) V^T, by
   one-sided Jacobi rotations of the columns */
static void jacobi_svd(int m, const double axes[][3], double U[3][FSW_MAX_WHEELS], double V[][FSW_MAX_WHEELS],
                       double s[])
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < m; j++) U[i][j] = axes[j][i];
    for (int i = 0; i < m; i++)
        for (int j = 0; j < m; j++) V[i][j] = i == j ? 1.0 : 0.0;
    for (int sweep = 0; sweep < JACOBI_SWEEPS; sweep++) {
        int rotated = 0;
        for (int p = 0; p < m - 1; p++)
            for (int q = p + 1; q < m; q++) {
                double alpha = 0.0, beta = 0.0, gamma = 0.0;
                for (int i = 0; i < 3; i++) {
                    alpha += U[i][p] * U[i][p];
                    beta += U[i][q] * U[i][q];
                    gamma += U[i][p] * U[i][q];
                }
                if (!(fabs(gamma) > DBL_EPSILON * sqrt(alpha * beta))) continue;
                rotated = 1;
                const double zeta = (beta - alpha) / (2.0 * gamma);
                const double t = (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
                const double c = 1.0 / sqrt(1.0 + t * t), sn = c * t;
                for (int i = 0; i < 3; i++) {
                    const double x = U[i][p], y = U[i][q];
                    U[i][p] = c * x - sn * y;
                    U[i][q] = sn * x + c * y;
                }
                for (int i = 0; i < m; i++) {
                    const double x = V[i][p], y = V[i][q];
                    V[i][p] = c * x - sn * y;
                    V[i][q] = sn * x + c * y;
                }
            }
        if (!rotated) break;
    }
    for (int j = 0; j < m; j++) {
        s[j] = sqrt(U[0][j] * U[0][j] + U[1][j] * U[1][j] + U[2][j] * U[2][j]);
        for (int i = 0; i < 3; i++) U[i][j] = s[j] > 0.0 ? U[i][j] / s[j] : 0.0;
    }
}

/* rows of -pinv(A) for the active wheels (zero rows for the others) and the rank of the
   active axes, numpy's way: pinv drops singular values <= 1e-15 s_max, matrix_rank counts
   those > s_max max(3, m) eps */
void fsw_alloc_configure(FswAllocator *a, int active)
{
    int idx[FSW_MAX_WHEELS], m = 0;
    double sel[FSW_MAX_WHEELS][3], U[3][FSW_MAX_WHEELS], V[FSW_MAX_WHEELS][FSW_MAX_WHEELS], s[FSW_MAX_WHEELS];
    a->active = active;
    for (int k = 0; k < a->n; k++) {
        a->rows[k][0] = a->rows[k][1] = a->rows[k][2] = 0.0;
        if (active & (1 << k)) {
            memcpy(sel[m], a->axes[k], sizeof sel[m]);
            idx[m++] = k;
        }
    }
    a->rank = 0;
    if (m == 0) return;
    jacobi_svd(m, sel, U, V, s);
    double s_max = 0.0;
    for (int j = 0; j < m; j++)
        if (s[j] > s_max) s_max = s[j];
    const double tol = s_max * (m > 3 ? m : 3) * DBL_EPSILON;
    for (int j = 0; j < m; j++) a->rank += s[j] > tol;
    for (int r = 0; r < m; r++)
        for (int i = 0; i < 3; i++) {
            double x = 0.0;
            for (int j = 0; j < m; j++)
                if (s[j] > PINV_RCOND * s_max) x += V[r][j] * (1.0 / s[j]) * U[i][j];
            a->rows[idx[r]][i] = -x;
        }
}

/* -pinv(A_active) u for the n wheels */
void fsw_alloc_raw(const FswAllocator *a, const double u[3], double tau[])
{
    const double ux = u[0], uy = u[1], uz = u[2];
    for (int k = 0; k < a->n; k++) tau[k] = a->rows[k][0] * ux + a->rows[k][1] * uy + a->rows[k][2] * uz;
}

/* the active wheels cannot deliver u within their torque limits */
int fsw_alloc_saturates(const FswAllocator *a, const double u[3])
{
    double tau[FSW_MAX_WHEELS];
    fsw_alloc_raw(a, u, tau);
    for (int k = 0; k < a->n; k++)
        if (fabs(tau[k]) > a->tmax[k]) return 1;
    return 0;
}

/* the motor torques of every wheel slot (zero beyond n) for the body torque u; returns 1 when
   they were scaled into the limits */
int fsw_alloc_allocate(const FswAllocator *a, const double u[3], double tau[FSW_MAX_WHEELS])
{
    double raw[FSW_MAX_WHEELS];
    fsw_alloc_raw(a, u, raw);
    const int saturated = fsw_alloc_saturates(a, u);
    for (int k = 0; k < FSW_MAX_WHEELS; k++) tau[k] = 0.0;
    if (saturated) fsw_clip_vector(raw, a->tmax, a->n, tau);
    else memcpy(tau, raw, (size_t)a->n * sizeof(double));
    return saturated;
}

/* the torque the wheel motor torques put on the body, -A tau */
void fsw_alloc_body_torque(const FswAllocator *a, const double tau[], double t[3])
{
    t[0] = t[1] = t[2] = 0.0;
    for (int k = 0; k < a->n; k++) {
        const double *ax = a->axes[k], x = tau[k];
        t[0] = t[0] - ax[0] * x;
        t[1] = t[1] - ax[1] * x;
        t[2] = t[2] - ax[2] * x;
    }
}

/* ------------------------------------------------------------------ PID, eq. 25 */
static void pid_law(const FswPid *pid, const double theta[3], const double w[3], const double i[3], double u[3])
{
    for (int k = 0; k < 3; k++) u[k] = -pid->kp * theta[k] - pid->ki * i[k] - pid->kd * w[k];
}

/* u_k = -kp theta_k - ki I_k - kd w_k with I_k = I_(k-1) + theta_k dt, for the error theta
   (rad) and the rate w (rad/s). Anti-windup: while the command saturates the wheels of `a`
   (NULL: never), an axis integrates only if that reduces |I| (conditional integration); I is
   clamped to |ki I_j| <= u_int_max (i_max = u_int_max / ki), so the integral alone never asks
   for more than the actuator limit. */
void fsw_pid_command(FswPid *pid, const double theta[3], const double w[3], double dt, const FswAllocator *a,
                     double u[3])
{
    double old[3], nw[3];
    for (int k = 0; k < 3; k++) {
        old[k] = pid->integral[k];
        nw[k] = rot_clamp(old[k] + theta[k] * dt, pid->i_max);
    }
    pid_law(pid, theta, w, nw, u);
    if (a && fsw_alloc_saturates(a, u)) {
        for (int k = 0; k < 3; k++) nw[k] = fabs(nw[k]) < fabs(old[k]) ? nw[k] : old[k];
        pid_law(pid, theta, w, nw, u);
    }
    memcpy(pid->integral, nw, sizeof nw);
}
