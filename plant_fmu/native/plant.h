/* The native SubmarinePlant core: the C API a FMI 2.0 glue wraps (docs/plant.md, "Native plant").
 *
 * One Plant is one instance: a vehicle chosen by name, its actuator settings, the integration step, the
 * ballast commands and the 21 numbers that evolve (12 body states, 3 surface positions, 6 ballast stores). No function aborts, prints or keeps
 * global state: every refusal is a status with a sentence in the caller's buffer, and a refused call
 * leaves the plant as it was. Units SI (m, m/s, rad, rad/s, s) as the FMU's variables.
 */
#ifndef SUBMARINE_PLANT_H
#define SUBMARINE_PLANT_H

#include <stddef.h>

#define PLANT_N_BODY 12     /* u v w p q r north east depth roll pitch heading */
#define PLANT_N_SURFACES 3  /* stern plane, bow plane, rudder (rad) */
#define PLANT_N_STORES 6    /* forward trim, after trim, auxiliary, flooded, main ballast water (kg), air (kg) */
#define PLANT_N_STATE 21    /* body, surfaces, stores: what plant_get_state / plant_set_state carry */
#define PLANT_N_COMMANDS 7  /* plant_set_commands: trim pump, ballast pump order (1), flooding rate (kg/s),
                               main ballast blow, stern-plane, bow-plane, rudder jammed (0 or 1) */
#define PLANT_N_INPUTS 4    /* stern-plane, bow-plane, rudder order (rad), command speed (m/s) */

/* What a library built from these files exports: the build uses -fvisibility=hidden, so the helpers'
 * names (and this API's, when a glue defines its own) cannot bind to another loaded library's functions. */
#ifndef PLANT_API
#if defined(__GNUC__)
#define PLANT_API __attribute__((visibility("default")))
#else
#define PLANT_API
#endif
#endif

typedef enum {
    PLANT_OK = 0,
    PLANT_BAD_ARGUMENT = 1, /* a value the plant never accepts: parameter, input, time, state, NULL */
    PLANT_BAD_STEP = 2,     /* a communication step it never takes (not finite/positive, too long, too
                               many substeps); the Python slave makes this fmi2Fatal */
    PLANT_NONFINITE = 3     /* the step would make the state non-finite; discarded, state unchanged */
} PlantStatus;

/* The FMU's parameters except `vehicle` and the sensors' (plant_fmu/variables.py), generated from the
 * variable table into plant_params.h; plant_default_params fills the table's start values. A negative
 * plane_limit, dead_zone, plane_rate or rudder_rate means "the vehicle file's value", as in the Python
 * slave; sea_state 0 with significant_wave_height 0 is a calm. */
#include "generated/plant_params.h"

typedef struct Plant Plant;

PLANT_API void plant_default_params(PlantParams *params);

/* A new plant at its start state (straight and level at initial_speed, initial_depth, initial_heading,
 * surfaces at zero, tanks at their trimmed levels, air banks charged), or NULL with the reason in msg
 * (unknown vehicle, a vehicle file path, a parameter out of range or not finite, a sea the parameters cannot make, no memory). `vehicle` is a vehicle name compiled into the library
 * (plant_vehicle_name); NULL or blank means the default vehicle. */
PLANT_API Plant *plant_create(const char *vehicle, const PlantParams *params, char *msg, size_t msg_size);
PLANT_API void plant_free(Plant *plant);

/* Advance the plant from time t by one communication step h with inputs held: orders[0..2] the
 * stern-plane, bow-plane and rudder orders (rad, |order| <= 10), orders[3] the command speed (m/s,
 * 0 .. 30). The sea's time is t (the time of the state afterwards t + h, for the wave elevation). */
PLANT_API PlantStatus plant_step(Plant *plant, double t, double h, const double orders[PLANT_N_INPUTS], char *msg,
                       size_t msg_size);

/* The commands held from now on (until set again; all 0 at creation): trim_pump_order and
 * ballast_pump_order (-1 .. 1), flooding_rate (kg/s, >= 0), main_ballast_blow, stern_plane_jammed,
 * bow_plane_jammed, rudder_jammed (0 false, otherwise true). A value out of its range is refused with the
 * variable's name and changes nothing. */
PLANT_API PlantStatus plant_set_commands(Plant *plant, const double commands[PLANT_N_COMMANDS], char *msg,
                                         size_t msg_size);

/* The FMU's outputs in the variable table's order (plant_output_name(i)); out holds plant_output_count()
 * numbers. wave_elevation is the sea's at the time of the state (0 at creation, t + h after a step; 0 in
 * a calm). */
PLANT_API void plant_outputs(const Plant *plant, double *out);
PLANT_API int plant_output_count(void);
PLANT_API const char *plant_output_name(int i);   /* NULL outside 0 .. count-1 */

/* d(body state)/dt with the sea at time t (s): plant_derivatives plus the sea's forces (the same as
 * plant_derivatives in a calm). */
PLANT_API void plant_derivatives_at(const Plant *plant, double t, const double body[PLANT_N_BODY],
                                    const double inputs[PLANT_N_INPUTS], double dot[PLANT_N_BODY]);

/* The whole state, PLANT_N_STATE numbers (body, surfaces, ballast stores), for FMU-state save and restore;
 * plant_set_state refuses a non-finite number and then changes nothing. */
PLANT_API void plant_get_state(const Plant *plant, double state[PLANT_N_STATE]);
PLANT_API PlantStatus plant_set_state(Plant *plant, const double state[PLANT_N_STATE], char *msg, size_t msg_size);

/* d(body state)/dt of the plant's vehicle at a body state and (ds, db, dr, u_c): the generated equations
 * alone, for tests and for comparing with the Python plant. */
PLANT_API void plant_derivatives(const Plant *plant, const double body[PLANT_N_BODY], const double inputs[PLANT_N_INPUTS],
                       double dot[PLANT_N_BODY]);

/* A sensor's measured value at output instant `index` (doSteps completed since initialisation) of a true
 * value: true + (bias + std * N(0, 1)), the normal number drawn from channel `channel`'s SplitMix64 stream
 * of `seed` (plant_fmu/sensors.py: channel 0 depth, 1 pitch); the true value itself when std and bias
 * are 0. A pure function, so a roll-back replays the same noise. */
PLANT_API double plant_sensor_measure(double true_value, double std, double bias, long seed, int channel,
                                      unsigned long long index);

/* The vehicles compiled in (the bundled ones first), and the one a NULL or blank name selects. */
PLANT_API int plant_vehicle_count(void);
PLANT_API const char *plant_vehicle_name(int i);  /* NULL outside 0 .. count-1 */
PLANT_API const char *plant_default_vehicle(void);

#endif
