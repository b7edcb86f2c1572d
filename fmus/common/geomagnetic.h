/* geomagnetic.h: the geomagnetic field, IGRF-14 truncated at degree 1..13 or the tilted dipole
   (geomagnetic.c has the synthesis, frames and accuracy).

   A GeoField is plain data (copy it with memcpy, keep it in a model's state): its kind and
   degree, the recursion factors of its degree and, for the IGRF, the synthesis weights of the
   one table segment (5 years) it last worked in. A call in another segment rebuilds them, so
   every function taking a GeoField may write to it. */
#ifndef ADCS_GEOMAGNETIC_H
#define ADCS_GEOMAGNETIC_H

#include <stdint.h>

#define GEO_REF_RADIUS 6371200.0       /* m, IGRF reference radius a */
#define GEO_MAX_DEGREE 13
#define GEO_YEAR_MIN 1900.0            /* the table's start; 5 years of SV extrapolation past 2030 */
#define GEO_YEAR_MAX 2035.0
#define GEO_IGRF 0                     /* kinds */
#define GEO_DIPOLE 1
/* harmonics V_pk (and as many W_pk), p = 0 .. degree + 1, k = 0 .. p */
#define GEO_MAX_HARMONICS ((GEO_MAX_DEGREE + 2) * (GEO_MAX_DEGREE + 3) / 2)
/* recursion factors: per order m = 0 .. degree + 1, one diagonal factor and two per degree above */
#define GEO_MAX_FACTORS ((GEO_MAX_DEGREE + 2) * (GEO_MAX_DEGREE + 2))

typedef struct {
    int32_t kind, degree;   /* GEO_IGRF with degree 1 .. 13, or GEO_DIPOLE (degree 1) */
    int32_t segment;        /* the table segment of weights, -1 before the first IGRF call */
    int32_t n_harmonics;    /* L = (degree + 2) (degree + 3) / 2 */
    double factors[GEO_MAX_FACTORS];
    /* rows B_x, B_y, B_z at the segment start, then their rates per year, each over the L
       V_pk then the L W_pk */
    double weights[6][2 * GEO_MAX_HARMONICS];
} GeoField;

/* 0, or 1 (f unset) for a kind other than 0, 1 or an IGRF degree outside 1 .. 13 */
int geo_init(GeoField *f, int kind, int degree);
/* the segment k of the table, [epoch k, epoch k+1], used at a decimal year (the last one
   extended to GEO_YEAR_MAX), or -1 outside GEO_YEAR_MIN .. GEO_YEAR_MAX (a NaN too) */
int geo_segment(double year);
/* The following return 0, or 1 (output unset) when the date is outside the model's years. */
/* B (T) in the Earth-fixed frame at the Earth-fixed position r_ecef (m), decimal year */
int geo_field_ecef(GeoField *f, const double r_ecef[3], double year, double B[3]);
/* B (T) in the inertial frame at the inertial position r_I (m), UTC Julian date */
int geo_field_I(GeoField *f, const double r_I[3], double jd_utc, double B[3]);
/* the Earth-fixed dipole m = a^3 (g11, h11, g10) (T m^3) of the degree-1 field */
int geo_dipole_moment(double year, double m[3]);
/* centred dipole B = (3 (m.r) r / r^2 - m) / r^3 (T) of the moment m (T m^3), any frame */
void geo_dipole_field(const double m[3], const double r[3], double B[3]);

#endif
