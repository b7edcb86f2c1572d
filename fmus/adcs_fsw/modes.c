/* modes.c: the operating-mode state machine (Carrara et al., CONASAT, sec. 1 and 6), counted
   in cycles.

   Modes: 0 STANDBY (no control), 1 ACQUISITION = SAFE (magnetic only), 2 NOMINAL (MEKF, wheel
   PID, momentum dumping), 3 TWO_AXIS (wheels on body x and y only).

   Transitions (automatic logic, request = -1):
     STANDBY     -> ACQUISITION  after separation_delay in STANDBY
     ACQUISITION -> NOMINAL      rates low for acq_persistence AND filter converged AND no
                                 eclipse under way or predicted within acq_eclipse_margin
                                 (-> TWO_AXIS instead if only the x and y wheels remain)
     NOMINAL/TWO_AXIS -> ACQUISITION  one fault (pointing error, wheel saturation, filter
                                 divergence, invalid sensors) held for safe_persistence, or no
                                 usable wheel configuration left; in TWO_AXIS the pointing
                                 fault has its own persistence (two_axis_persistence, and the
                                 model a larger threshold): the underactuated z axis recovers
                                 slowly, and SAFE (magnetic only) could not do better
     NOMINAL <-> TWO_AXIS        the wheel-failure telecommand leaves x and y only / is cleared
   A request >= 0 forces that mode. Persistence: a condition first seen at cycle k0 fires at
   cycle k0 + n, n = ceil(persistence / period), i.e. once it has held for `persistence`
   seconds; it restarts from zero whenever the condition is false on a cycle. Every
   transition restarts every counter, so a spacecraft sent back to SAFE waits the full
   persistence again. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "state.h"

static const char *const MODE_NAMES[] = {"STANDBY", "ACQUISITION", "NOMINAL", "TWO_AXIS"};
static const char *const FAULT_NAMES[FSW_N_FAULTS] = {"pointing", "wheel_saturation", "filter", "sensors"};
static const char *const REASONS[] = {"initial", "telecommand", "separation delay elapsed",
                                      "rates low and filter converged", "no usable wheel configuration",
                                      "wheel configuration changed", "persistent fault"};

/* the number of cycles spanning `persistence` seconds (exact for multiples of the period) */
int64_t fsw_cycles(double persistence, double period)
{
    const double n = ceil(persistence / period - 1e-9);
    return n > 0.0 ? (int64_t)n : 0;
}

static void persistence_init(FswPersistence *p, int64_t n)
{
    p->n = n;
    p->count = 0;
}

/* fires once the condition has held on consecutive cycles for n cycles after the first */
static int persistence_update(FswPersistence *p, int condition)
{
    p->count = condition ? p->count + 1 : 0;
    return p->count > p->n;
}

void fsw_modes_init(FswModes *lg, double period, int mode_initial, double separation_delay,
                    double acq_persistence, double safe_persistence, double two_axis_persistence)
{
    lg->mode = mode_initial;
    lg->n_sep = fsw_cycles(separation_delay, period);
    persistence_init(&lg->rates_low, fsw_cycles(acq_persistence, period));
    for (int i = 0; i < FSW_N_FAULTS; i++) persistence_init(&lg->faults[i], fsw_cycles(safe_persistence, period));
    persistence_init(&lg->two_axis_pointing, fsw_cycles(two_axis_persistence, period));
    lg->cycles_in_mode = 0;
    lg->last_reason = FSW_WHY_INITIAL;
    lg->last_faults = 0;
}

static void enter(FswModes *lg, int mode, int reason, int faults)
{
    if (mode != lg->mode) {
        lg->mode = mode;
        lg->last_reason = reason;
        lg->last_faults = faults;
    }
    lg->cycles_in_mode = 0;
    lg->rates_low.count = 0;
    for (int i = 0; i < FSW_N_FAULTS; i++) lg->faults[i].count = 0;
    lg->two_axis_pointing.count = 0;
}

static void decide(FswModes *lg, int request, int rates_low, int filter_converged, int eclipse_near, int wheels,
                   const int fault[FSW_N_FAULTS])
{
    if (request >= 0) {
        if (request != lg->mode) enter(lg, request, FSW_WHY_TELECOMMAND, 0);
        return;
    }
    const int mode = lg->mode, wheel_mode = wheels == FSW_WHEELS_3AXIS ? FSW_NOMINAL : FSW_TWO_AXIS;
    if (mode == FSW_STANDBY) {
        if (lg->cycles_in_mode >= lg->n_sep) enter(lg, FSW_ACQUISITION, FSW_WHY_SEPARATION, 0);
    } else if (mode == FSW_ACQUISITION) {
        const int held = persistence_update(&lg->rates_low, rates_low);
        if (held && filter_converged && !eclipse_near && wheels != FSW_WHEELS_NONE)
            enter(lg, wheel_mode, FSW_WHY_ACQUIRED, 0);
    } else if (wheels == FSW_WHEELS_NONE) {   /* NOMINAL or TWO_AXIS from here on */
        enter(lg, FSW_ACQUISITION, FSW_WHY_NO_WHEELS, 0);
    } else if (wheel_mode != mode) {
        enter(lg, wheel_mode, FSW_WHY_WHEELS_CHANGED, 0);
    } else {
        /* every counter on every cycle; TWO_AXIS's pointing fault has its own */
        int fired = 0;
        for (int i = 0; i < FSW_N_FAULTS; i++) {
            FswPersistence *p = (i == FSW_FAULT_POINTING && mode == FSW_TWO_AXIS) ? &lg->two_axis_pointing
                                                                                  : &lg->faults[i];
            if (persistence_update(p, fault[i])) fired |= 1 << i;
        }
        if (fired) enter(lg, FSW_ACQUISITION, FSW_WHY_FAULT, fired);
    }
}

/* one cycle of the logic; returns the mode for this cycle */
int fsw_modes_update(FswModes *lg, int request, int rates_low, int filter_converged, int eclipse_near, int wheels,
                     int pointing_fault, int wheel_saturation, int filter_fault, int sensor_fault)
{
    const int fault[FSW_N_FAULTS] = {pointing_fault, wheel_saturation, filter_fault, sensor_fault};
    decide(lg, request, rates_low, filter_converged, eclipse_near, wheels, fault);
    lg->cycles_in_mode += 1;
    return lg->mode;
}

const char *fsw_mode_name(int mode)
{
    return (mode >= 0 && mode <= FSW_TWO_AXIS) ? MODE_NAMES[mode] : "?";
}

/* the latest transition's cause, e.g. "persistent fault: pointing, sensors" */
void fsw_modes_reason(const FswModes *lg, char *text, int size)
{
    int n = snprintf(text, (size_t)size, "%s", REASONS[lg->last_reason]);
    const char *sep = ": ";
    for (int i = 0; i < FSW_N_FAULTS && n > 0 && n < size; i++)
        if (lg->last_faults & (1 << i)) {
            n += snprintf(text + n, (size_t)(size - n), "%s%s", sep, FAULT_NAMES[i]);
            sep = ", ";
        }
}
