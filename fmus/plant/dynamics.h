/* dynamics.h: the plant's attitude equations of motion (body + reaction wheels), the external
   torques and the fixed-step RK4 sub-step (dynamics.c has the equations).

   State y: q_BI (4, scalar last), H_B (3), then h_i (one per wheel in use): PLANT_NB + n. */
#ifndef ADCS_PLANT_DYNAMICS_H
#define ADCS_PLANT_DYNAMICS_H

#include <stdint.h>

#define PLANT_MAX_WHEELS 4   /* interface.MAX_WHEELS */
#define PLANT_NB 7           /* q (4), H_B (3); the wheel momenta follow */
#define PLANT_NY (PLANT_NB + PLANT_MAX_WHEELS)

/* The constant mass properties and switches the derivative uses. */
typedef struct {
    double J[9];        /* J_B, total inertia with the rotors as if locked, row-major */
    double Jp[9];       /* J_p = J_B - sum Jw_i a_i a_i^T */
    double Jpi[9];      /* J_p^-1 */
    double gg_diag[3];  /* (J33 - J22, J11 - J33, J22 - J11): u x J_B u for a diagonal J_B */
    double cp[3];       /* centre of pressure relative to the centre of mass, body axes */
    double ax[PLANT_MAX_WHEELS], ay[PLANT_MAX_WHEELS], az[PLANT_MAX_WHEELS];   /* unit spin axes */
    double jw[PLANT_MAX_WHEELS];     /* rotor spin inertia */
    double visc[PLANT_MAX_WHEELS];   /* viscous friction coefficient */
    int32_t n;          /* wheels in use, 0 .. 4 */
    int32_t J_diag;     /* J_B diagonal: the gravity-gradient stages take the gg_diag form */
    int32_t Jp_diag;    /* J_p^-1 diagonal: the stages skip its zeros */
    int32_t viscous;    /* some wheel has viscous friction */
    int32_t gg_on, aero_on;
} PlantConfig;

/* Magnetic torque of the dipole m plus the switched-on gravity-gradient and aerodynamic
   torques (body axes) for the attitude matrix c (C_BI, row-major) and the environment
   e = (B_I, g_I, f_I) (grid.h). */
void plant_external_torque(const PlantConfig *p, const double c[9], const double e[9], const double m[3],
                           double g[3]);
/* One classical RK4 sub-step of length dt of y, in place, with the wheel torques tau_w (motor +
   Coulomb, held) and the dipole m held; e0, e1, e2 the environment at the sub-step's start,
   middle and end. The quaternion is renormalised. */
void plant_rk4(const PlantConfig *p, double y[PLANT_NY], double dt, const double tau_w[], const double m[3],
               const double e0[9], const double e1[9], const double e2[9]);
/* y from the attitude, the body rate w_BI_B and the wheel momenta h */
void plant_initial_state(const PlantConfig *p, const double q[4], const double w[3], const double h[],
                         double y[PLANT_NY]);
/* w_BI_B = J_p^-1 (H_B - sum a_i h_i) */
void plant_body_rate(const PlantConfig *p, const double y[PLANT_NY], double w[3]);
/* Omega_i = h_i / Jw_i - a_i . w, the rotor speeds relative to the body */
void plant_wheel_speeds(const PlantConfig *p, const double y[PLANT_NY], const double w[3], double omega[]);
/* E = 1/2 w^T J_p w + sum h_i^2 / (2 Jw_i) */
double plant_kinetic_energy(const PlantConfig *p, const double y[PLANT_NY], const double w[3]);

#endif
