/* One communication step of the plant: the C twin of plant_fmu/integrator.py. */
#ifndef PLANT_INTEGRATOR_H
#define PLANT_INTEGRATOR_H

#include <stddef.h>

#include "ballast.h"
#include "model.h"

/* Actuator data in SI: rates of stern plane, bow plane and rudder (rad/s); limit (rad) if limited. */
typedef struct {
    double rates[3];
    double dead_zone;
    int limited;
    double limit;
} ActuatorSettings;

/* Non-zero, with the reason in msg, if a communication step of `step` s with integration step h is
 * refused (integrator.step_problem: not finite/positive, above PLANT_MAX_STEP, more than
 * PLANT_MAX_SUBSTEPS substeps). */
int plant_step_problem(double step, double h, char *msg, size_t msg_size);

/* The state (body, surfaces, ballast stores) after `step` s from `state` at time t0 (s) with orders (rad)
 * and command speed (m/s) held, in the sea `sea` (NULL: calm), the ballast system `ballast` told
 * `ballast_orders`, the surfaces jammed[i] != 0 held where they are; the step must have passed
 * plant_step_problem. `out` may not alias `state`. */
void plant_advance(const double state[PLANT_N_STATE], double t0, double step, const double orders[3],
                   double command_speed, const PlantVehicle *vehicle, PlantSea *sea,
                   const ActuatorSettings *actuators, double h, const BallastRun *ballast,
                   const BallastOrders *ballast_orders, const int jammed[3], double out[PLANT_N_STATE]);

/* d(body)/dt at time t: the vehicle's equations, plus the sea's forces when there is a sea
 * (dynamics.derivatives). */
void plant_body_derivatives(const PlantVehicle *vehicle, PlantSea *sea, double t, const double x[PLANT_N_BODY],
                            const double inputs[PLANT_N_INPUTS], double dot[PLANT_N_BODY]);

#endif
