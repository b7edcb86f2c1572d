/* rate_fd.c: the safe mode's body rate without gyros, from the finite difference of the
   attitude matrix (Carrara et al., CONASAT, sec. 6, eqs. 27-29).

   For C = C_bo (body relative to the orbit frame, from TRIAD, eq. 26) the kinematics are
   [w x] = -C_dot C^T (eq. 27), w the rate of b relative to o in body axes. Over an interval
   dt with w constant, C_k = exp(-[w x] dt) C_(k-1), so the rotation vector of
   dC = C_k C_(k-1)^T is exactly w dt. That is what is used here; the paper's difference
   quotient (eq. 28), -(C_k - C_(k-1)) C_k^T / dt, agrees with it to first order (its skew part
   is sin(th)/th w, 2e-5 low at th = 0.6 deg) but is not exact.

   Interval (eq. 29): a new estimate is formed only when dt_k > dtheta / |w_(k-1)|, i.e. when
   the attitude has turned by about dtheta since the reference sample, trading noise (short dt)
   against the change of w within dt (long dt); between estimates the last one is held. The
   first estimate uses the shortest interval (the next sample after the reference), and
   max_interval bounds the wait when the rate is near zero. */
#include <math.h>
#include <string.h>

#include "rotation.h"
#include "state.h"

void fsw_rate_init(FswRate *fd, double dtheta, double max_interval)
{
    fd->dtheta = dtheta;
    fd->max_interval = max_interval;
    fsw_rate_reset(fd);
}

/* forget the reference sample and the estimate (the attitude was lost) */
void fsw_rate_reset(FswRate *fd)
{
    fd->has_ref = fd->valid = fd->has_estimate = 0;
    fd->t_ref = fd->interval = fd->t_estimate = 0.0;
    for (int i = 0; i < 9; i++) fd->c_ref[i] = 0.0;
    fd->w[0] = fd->w[1] = fd->w[2] = 0.0;
}

/* dtheta / |w_(k-1)| (eq. 29), capped at max_interval; 0 before the first estimate */
double fsw_rate_required_interval(const FswRate *fd)
{
    if (!fd->valid) return 0.0;
    const double wn = rot_norm(fd->w);
    return wn * fd->max_interval <= fd->dtheta ? fd->max_interval : fd->dtheta / wn;
}

/* Take the attitude C_bo at time t; w: the rate estimate (rad/s, body axes), the last one held
   between estimates (zero before the first). Returns 0, or 1 (nothing changed) when t is
   before the reference sample. */
int fsw_rate_update(FswRate *fd, double t, const double c[9], double w[3])
{
    if (!fd->has_ref) {
        fd->has_ref = 1;
        fd->t_ref = t;
        memcpy(fd->c_ref, c, sizeof fd->c_ref);
    } else {
        const double dt = t - fd->t_ref;
        if (dt < 0.0) return 1;
        if (dt > 0.0) {
            const double need = fsw_rate_required_interval(fd);
            if (dt > need || dt >= fd->max_interval) {
                double ct[9], d[9], dq[4];
                rot_transpose(fd->c_ref, ct);
                rot_mm(c, ct, d);
                rot_quat_from_dcm(d, dq);   /* scalar >= 0 */
                const double v = sqrt(dq[0] * dq[0] + dq[1] * dq[1] + dq[2] * dq[2]);
                /* rotation vector = angle * axis, angle = 2 atan2(|v|, eta) in [0, pi] */
                const double f = v > 0.0 ? 2.0 * atan2(v, dq[3]) / v / dt : 2.0 / dt;
                fd->w[0] = f * dq[0];
                fd->w[1] = f * dq[1];
                fd->w[2] = f * dq[2];
                fd->valid = 1;
                fd->interval = dt;
                fd->has_estimate = 1;
                fd->t_estimate = t;
                fd->t_ref = t;
                memcpy(fd->c_ref, c, sizeof fd->c_ref);
            }
        }
    }
    memcpy(w, fd->w, sizeof fd->w);
    return 0;
}
