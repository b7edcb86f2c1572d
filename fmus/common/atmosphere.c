/* atmosphere.c: atmospheric density, the exponential model of Vallado, Fundamentals of
   Astrodynamics and Applications (4th ed., 2013), Table 8-4 (CIRA-72 below 1000 km, US Standard
   Atmosphere 1976 at 0-25 km):

       rho(h) = rho0_k exp(-(h - h0_k) / H_k)   for h0_k <= h < h0_k+1

   h is the altitude above the ellipsoid, in km in the table, in metres here. Above 1000 km the
   last band continues; below 0 m the sea-level band is extrapolated downwards. The model is
   static: no solar or geomagnetic activity, no diurnal bulge; real thermospheric density at
   400-700 km varies by a factor of 5-10 over the solar cycle, so this is an order-of-magnitude
   model for drag torque and decay estimates. */
#include <math.h>

#include "atmosphere.h"

/* (h0 km, rho0 kg/m3, H km), Vallado Table 8-4 */
static const double TABLE[][3] = {
    {0.0, 1.225, 7.249}, {25.0, 3.899e-2, 6.349}, {30.0, 1.774e-2, 6.682},
    {40.0, 3.972e-3, 7.554}, {50.0, 1.057e-3, 8.382}, {60.0, 3.206e-4, 7.714},
    {70.0, 8.770e-5, 6.549}, {80.0, 1.905e-5, 5.799}, {90.0, 3.396e-6, 5.382},
    {100.0, 5.297e-7, 5.877}, {110.0, 9.661e-8, 7.263}, {120.0, 2.438e-8, 9.473},
    {130.0, 8.484e-9, 12.636}, {140.0, 3.845e-9, 16.149}, {150.0, 2.070e-9, 22.523},
    {180.0, 5.464e-10, 29.740}, {200.0, 2.789e-10, 37.105}, {250.0, 7.248e-11, 45.546},
    {300.0, 2.418e-11, 53.628}, {350.0, 9.518e-12, 53.298}, {400.0, 3.725e-12, 58.515},
    {450.0, 1.585e-12, 60.828}, {500.0, 6.967e-13, 63.822}, {600.0, 1.454e-13, 71.835},
    {700.0, 3.614e-14, 88.667}, {800.0, 1.170e-14, 124.64}, {900.0, 5.245e-15, 181.05},
    {1000.0, 3.019e-15, 268.00},
};
#define N_BANDS ((int)(sizeof TABLE / sizeof TABLE[0]))

double atm_density(double altitude_m)
{
    const double h = altitude_m * 1e-3;
    /* the band by bisect_right on the base altitudes, as the Python (a NaN lands in the last) */
    int lo = 0, hi = N_BANDS;
    while (lo < hi) {
        const int mid = (lo + hi) / 2;
        if (h < TABLE[mid][0]) hi = mid;
        else lo = mid + 1;
    }
    const double *row = TABLE[lo > 0 ? lo - 1 : 0];
    return row[1] * exp(-(h - row[0]) / row[2]);
}
