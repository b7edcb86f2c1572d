/* sensor_errors.c: the deterministic errors of the vector sensors (gyro, magnetometer,
   tachometers): scale factor and misalignment, saturation, quantisation.

   Sensor frame. M = diag(1 + s) C_SB(delta): the sensor axes S are the body axes turned by the
   rotation vector delta (`*_misalignment`, rad, |delta| <= pi; an exact rotation, C_SB =
   I - [delta x] to first order), and each sensor axis reads (1 + s_i) times the true component
   (s = `*_scale_factor`, each > -1). C_SB = C(q) of Carrara et al. eq. 3, q the frame rotation
   by |delta| about delta / |delta| (fmus/common/rotation.h). The sensor then reads M x for the
   true body-axes vector x. */
#include <math.h>

#include "rotation.h"
#include "sensors.h"

/* saturation: x clipped to [-limit, limit] */
double sens_clip(double x, double limit)
{
    return x > limit ? limit : (x < -limit ? -limit : x);
}

/* x rounded to the nearest multiple of q (ties upwards). q = 0 leaves x unchanged, and so does a
   q below the float resolution of x (|x / q| >= 2^52, where x / q may even overflow: x is then
   within one ulp of a multiple of q). Below 2^52, floor(n + 0.5) is an exact integer. */
double sens_quantise(double x, double q)
{
    if (q > 0.0) {
        const double n = x / q;
        if (fabs(n) < 4503599627370496.0) return q * floor(n + 0.5);
    }
    return x;
}

/* M from the parameters v_scale (s) and v_misalignment (delta): *has_matrix = 0 when M is the
   identity (s = 0 and delta = 0), when the sensor reads the true vector as it is */
int sens_measurement_matrix(Report *r, const ModelData *d, int v_scale, int v_misalignment, int *has_matrix,
                            double M[9])
{
    const double *s = d->v + v_scale, *delta = d->v + v_misalignment;
    for (int i = 0; i < 3; i++)
        if (!(s[i] > -1.0)) {
            char x[NUM_TEXT];
            return model_error(r, "parameter %s[%d] = %s is invalid: valid range is > -1",
                               GROUPS[GROUP_OF[v_scale]].name, i + 1, fmt_g9(x, s[i]));
        }
    const double angle = rot_norm(delta);
    if (angle > ROT_PI) return parameter_error(r, d, v_misalignment, "a rotation vector of norm <= pi rad");
    *has_matrix = !(angle == 0.0 && s[0] == 0.0 && s[1] == 0.0 && s[2] == 0.0);
    if (!*has_matrix) return 0;
    double c[9] = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
    if (angle > 0.0) {
        double q[4];
        rot_quat_from_axis_angle(delta, angle, q);
        rot_dcm(q, c);
    }
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) M[3 * i + j] = (1.0 + s[i]) * c[3 * i + j];
    return 0;
}
