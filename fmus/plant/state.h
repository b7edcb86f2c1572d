/* state.h: everything the plant remembers between calls, as plain data (fmus/fmi/model.h). */
#ifndef ADCS_PLANT_STATE_H
#define ADCS_PLANT_STATE_H

#include <stdint.h>

#include "dynamics.h"
#include "grid.h"

typedef struct {
    /* constants, from the parameters */
    PlantConfig cfg;
    double dt;                                 /* integrator_step: the longest RK4 sub-step */
    double tau_max[PLANT_MAX_WHEELS], h_max[PLANT_MAX_WHEELS], coulomb[PLANT_MAX_WHEELS];
    double stick[PLANT_MAX_WHEELS];            /* each rotor's impulse response (wheels.h) */
    double m_res[3];                           /* residual dipole (0 when off) */
    double mtq_max[3], nadir[3];               /* magnetorquer limits; unit nadir_axis_B */
    double q_OL[4];                            /* the LVLH frame relative to the orbit frame */
    int32_t has_coulomb, has_friction, j2_on, pad;
    /* the environment grid and its current interval */
    PlantGrid grid;
    /* the state at t = t0 + N dt + rem: rem = 0 after communication steps of whole sub-steps,
       else the part of a sub-step that other steps left (plant.c) */
    double y[PLANT_NY];
    int64_t N;
    double rem;
    double e[9];                               /* the torques' environment at t */
    double m_B[3];                             /* dipole applied over the last step */
    double tau_avg[PLANT_MAX_WHEELS];          /* motor torques, mean over the last step */
} ModelState;

#endif
