/* field_kernel.c: the recursion of the geomagnetic synthesis in C (fmus/common/kernels.py).

   The twin of the loop in geomagnetic.FieldModel.field_ecef: the solid harmonics V_nm, W_nm
   of the Earth-fixed position by their column recursions, written in the same order as the
   Python (all V, then all W); the weighted sum stays numpy's (the same call either way). Same
   operations in the same order as the Python, so the same bits: ISO C11, -ffp-contract=off. */
#include <math.h>

#define EXPORT __attribute__((visibility("default")))

/* f: per order m = 0 .. degree + 1, the diagonal factor (2m - 1), then for n = m + 1 ..
   degree + 1 the pair ((2n - 1)/(n - m), (n + m - 1)/(n - m)) (FieldModel._columns).
   out: 2 L values, L = (degree + 2)(degree + 3) / 2. */
EXPORT void field_vw(double ref, int degree, const double *f, double *out, double x, double y, double z) {
    const int n1 = degree + 1, L = (n1 + 1) * (n1 + 2) / 2;
    const double r2 = x * x + y * y + z * z, k = ref / r2;
    const double xa = x * k, ya = y * k, za = z * k, a2 = ref * k;
    double vd = ref / sqrt(r2), wd = 0.0;  /* V_00, W_00 */
    int i = 0;
    for (int m = 0; m <= n1; m++) {
        const double c_mm = *f++;
        if (m) {
            const double v = c_mm * (xa * vd - ya * wd), w = c_mm * (xa * wd + ya * vd);
            vd = v;
            wd = w;
        }
        out[i] = vd;
        out[L + i] = wd;
        i++;
        double v1 = vd, w1 = wd, v2 = 0.0, w2 = 0.0;
        for (int n = m + 1; n <= n1; n++) {
            const double f1 = f[0] * za, f2 = f[1] * a2;
            f += 2;
            const double v = f1 * v1 - f2 * v2, w = f1 * w1 - f2 * w2;
            v2 = v1; v1 = v;
            w2 = w1; w1 = w;
            out[i] = v1;
            out[L + i] = w1;
            i++;
        }
    }
}
