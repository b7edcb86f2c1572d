/* wheels.c: reaction-wheel torque laws, applied once per RK4 sub-step (held over it).

   Momentum is the rotor's absolute spin momentum h = Jw (Omega + a . w) (dynamics.c); the
   limits act on it:
     * motor torque: a failed wheel gives 0; otherwise the command clipped to +-tau_max, and no
       torque that would carry |h| beyond h_max in the saturating direction: the torque is cut
       to (h_max - h) / dt so that h lands on the limit at the end of the sub-step (dt the
       sub-step's length); torque back out of saturation is delivered at once;
     * Coulomb friction -tau_c sign(Omega), with the sign of Omega taken at the start of the
       sub-step; a wheel at rest relative to the body (|Omega| <= PLANT_OMEGA_REST) sticks
       while |tau_motor| <= tau_c. When Omega changes sign during a sub-step and the motor
       cannot break it loose, the rotor is stopped (Omega = 0) at the end of the sub-step by an
       impulsive exchange of momentum with the body, which keeps the total momentum H exact:
       an impulse dh on the rotor changes w = J_p^-1 (H_B - sum a h) by -J_p^-1 a dh, so
       Omega' = Omega + dh (1/Jw + a^T J_p^-1 a) = 0 gives dh = -s Omega,
       s = 1 / (1/Jw + a^T J_p^-1 a);
     * viscous friction -c Omega is evaluated inside the RK4 derivative (dynamics.c).
   The clips are the reference Python's (max(room, 0.0), min(room, 0.0)), zeros' signs included. */
#include <math.h>

#include "wheels.h"

double plant_motor_torque(double cmd, int failed, double tau_max, double h, double h_max, double dt)
{
    if (failed) return 0.0;
    const double tau = cmd > tau_max ? tau_max : cmd < -tau_max ? -tau_max : cmd;
    if (tau > 0.0) {
        const double room = (h_max - h) / dt;
        return tau <= room ? tau : (0.0 > room ? 0.0 : room);
    }
    if (tau < 0.0) {
        const double room = (-h_max - h) / dt;
        return tau >= room ? tau : (0.0 < room ? 0.0 : room);
    }
    return tau;
}

double plant_coulomb_torque(double omega, double tau_motor, double tau_c)
{
    if (omega > PLANT_OMEGA_REST) return -tau_c;
    if (omega < -PLANT_OMEGA_REST) return tau_c;
    if (-tau_c <= tau_motor && tau_motor <= tau_c) return -tau_motor;   /* static friction holds it */
    return tau_motor > 0.0 ? -tau_c : tau_c;
}

int plant_sticks(double omega_start, double omega_end, double tau_motor, double tau_c)
{
    if (fabs(tau_motor) > tau_c) return 0;
    return fabs(omega_start) <= PLANT_OMEGA_REST || ((omega_start > 0.0) != (omega_end > 0.0));
}

double plant_stick_impulse(double omega, double s)
{
    return -(s * omega);
}
