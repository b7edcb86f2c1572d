/* field_kernel.c: geomagnetic.FieldModel's IGRF field in C (fmus/common/kernels.py).

   The entry points FieldModel binds (field_I, field_ecef) around env_kernel.h, which holds the
   computation itself (time scales, frames, segment choice, recursion, weighted sum) for every
   kernel that needs the field. Same operations in the same order as the Python, so the same
   bits: ISO C11, -ffp-contract=off. Each returns 0 with B (T) set, or 1 when the date is
   outside the model's range: FieldModel then runs its Python code, which raises its error. */
#include "env_kernel.h"

#define EXPORT __attribute__((visibility("default")))

EXPORT int field_kernel_I(const env_field_tables *t, double *B, double x, double y, double z, double jd_utc);
EXPORT int field_kernel_ecef(const env_field_tables *t, double *B, double x, double y, double z, double year);

int field_kernel_I(const env_field_tables *t, double *B, double x, double y, double z, double jd_utc) {
    const double r[3] = {x, y, z};
    return env_field_I(t, r, jd_utc, B);
}

int field_kernel_ecef(const env_field_tables *t, double *B, double x, double y, double z, double year) {
    const double r[3] = {x, y, z};
    return env_field_ecef(t, r, year, B);
}
