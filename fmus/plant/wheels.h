/* wheels.h: the reaction wheels' torque laws, applied once per RK4 sub-step (wheels.c). */
#ifndef ADCS_PLANT_WHEELS_H
#define ADCS_PLANT_WHEELS_H

#define PLANT_OMEGA_REST 1e-9   /* rad/s: a relative wheel speed this small counts as "at rest" */

/* the motor torque delivered over a sub-step of length dt for the command cmd, with the torque
   limit tau_max and the momentum limit h_max on the absolute momentum h; 0 for a failed wheel */
double plant_motor_torque(double cmd, int failed, double tau_max, double h, double h_max, double dt);
/* Coulomb friction on the rotor for one sub-step, the sign of omega (relative speed) frozen at
   its start; a rotor at rest is held while |tau_motor| <= tau_c */
double plant_coulomb_torque(double omega, double tau_motor, double tau_c);
/* 1 when the rotor stopped during the sub-step (omega from omega_start to omega_end) and the
   motor cannot break it loose */
int plant_sticks(double omega_start, double omega_end, double tau_motor, double tau_c);
/* the momentum change that brings a rotor turning at omega relative to the body to rest by an
   internal impulse, s = 1 / (1/Jw + a^T J_p^-1 a) its effective inertia */
double plant_stick_impulse(double omega, double s);

#endif
