/* Fixed-step integration over one communication step, statement for statement as
 * plant_fmu/integrator.py: n = ceil(step / h) equal substeps; in each the surfaces move exactly
 * (actuators.c) and the 12 body states advance by classical RK4 with the surface positions at the stage
 * times; a substep in which a surface comes to rest is split at that instant, so no RK4 step straddles a
 * kink of the surface motion. The time is carried for the sea (the calm equations are autonomous). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "actuators.h"
#include "format.h"
#include "integrator.h"
#include "generated/plant_generated.h"

/* integrator.substeps: a tiny tolerance avoids 1.0000000001 -> 2; a double, so a huge count cannot
 * overflow an int before it is refused */
static double substeps(double step, double h)
{
    double n = ceil(step / h - 1e-9);
    return n > 1.0 ? n : 1.0;
}

int plant_step_problem(double step, double h, char *msg, size_t msg_size)
{
    char a[32], b[32];
    if (!(isfinite(step) && step > 0.0)) {
        snprintf(msg, msg_size, "communication step %s s must be finite and positive", plant_format_double(step, a));
        return 1;
    }
    if (step > PLANT_MAX_STEP) {
        snprintf(msg, msg_size, "communication step %s s is longer than the plant's maximum %g s (the orders "
                 "are held for a whole step: a longer step is no closed loop)", plant_format_double(step, a),
                 PLANT_MAX_STEP);
        return 1;
    }
    double n = substeps(step, h);
    if (n > PLANT_MAX_SUBSTEPS) {
        snprintf(msg, msg_size, "communication step %s s needs %.0f RK4 substeps of integration_step = %s s, "
                 "more than the %d one doStep may take (about 5 s of CPU); use shorter communication steps "
                 "or a larger integration_step", plant_format_double(step, a), n, plant_format_double(h, b),
                 PLANT_MAX_SUBSTEPS);
        return 1;
    }
    return 0;
}

void plant_body_derivatives(const PlantVehicle *vehicle, PlantSea *sea, double t, const double x[PLANT_N_BODY],
                            const double inputs[PLANT_N_INPUTS], double dot[PLANT_N_BODY])
{
    vehicle->rhs(x, inputs, dot);
    if (sea)
        plant_sea_add(sea, t, x, dot);
    else if (vehicle->hull)
        plant_surface_add(vehicle->hull, x, dot);   /* the calm surface (dynamics.derivatives) */
}

/* The ballast's load of the stores `flows` move to tau seconds into the piece. */
static BallastLoad load_at(const BallastRun *ballast, const SurfaceMotion flows[PLANT_N_STORES], double tau, int start)
{
    double stores[PLANT_N_STORES];
    for (int i = 0; i < PLANT_N_STORES; ++i)
        stores[i] = start ? flows[i].start : plant_motion_at(&flows[i], tau);
    return plant_ballast_load(ballast, stores);
}

/* One classical RK4 step of the body states from time t, the surfaces moving as `motions` say and the
 * ballast's `stores` as `flows` (NULL: they stay); their weight added only where it is not nil. */
static void rk4(double x[PLANT_N_BODY], double t, double dt, const SurfaceMotion motions[3], double command_speed,
                const PlantVehicle *vehicle, PlantSea *sea, const BallastRun *ballast,
                const double stores[PLANT_N_STORES], const SurfaceMotion *flows)
{
    double half = 0.5 * dt;
    const double s_start[4] = {motions[0].start, motions[1].start, motions[2].start, command_speed};
    const double s_mid[4] = {plant_motion_at(&motions[0], half), plant_motion_at(&motions[1], half),
                             plant_motion_at(&motions[2], half), command_speed};
    const double s_end[4] = {plant_motion_at(&motions[0], dt), plant_motion_at(&motions[1], dt),
                             plant_motion_at(&motions[2], dt), command_speed};
    double k1[PLANT_N_BODY], k2[PLANT_N_BODY], k3[PLANT_N_BODY], k4[PLANT_N_BODY], xs[PLANT_N_BODY];
    const BallastLoad w_start = flows ? load_at(ballast, flows, 0.0, 1) : plant_ballast_load(ballast, stores);
    const BallastLoad w_mid = flows ? load_at(ballast, flows, half, 0) : w_start;
    const BallastLoad w_end = flows ? load_at(ballast, flows, dt, 0) : w_start;
    int i;
    plant_body_derivatives(vehicle, sea, t, x, s_start, k1);
    if (!w_start.nil)
        plant_ballast_add(ballast, &w_start, x, k1);
    for (i = 0; i < PLANT_N_BODY; ++i)
        xs[i] = x[i] + half * k1[i];
    plant_body_derivatives(vehicle, sea, t + half, xs, s_mid, k2);
    if (!w_mid.nil)
        plant_ballast_add(ballast, &w_mid, xs, k2);
    for (i = 0; i < PLANT_N_BODY; ++i)
        xs[i] = x[i] + half * k2[i];
    plant_body_derivatives(vehicle, sea, t + half, xs, s_mid, k3);
    if (!w_mid.nil)
        plant_ballast_add(ballast, &w_mid, xs, k3);
    for (i = 0; i < PLANT_N_BODY; ++i)
        xs[i] = x[i] + dt * k3[i];
    plant_body_derivatives(vehicle, sea, t + dt, xs, s_end, k4);
    if (!w_end.nil)
        plant_ballast_add(ballast, &w_end, xs, k4);
    double sixth = dt / 6.0;
    for (i = 0; i < PLANT_N_BODY; ++i)
        x[i] = x[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
}

void plant_advance(const double state[PLANT_N_STATE], double t0, double step, const double orders[3],
                   double command_speed, const PlantVehicle *vehicle, PlantSea *sea,
                   const ActuatorSettings *actuators, double h, const BallastRun *ballast,
                   const BallastOrders *ballast_orders, const int jammed[3], double out[PLANT_N_STATE])
{
    double n = substeps(step, h);
    double dt = step / n;
    double *x = out, *surf = out + PLANT_N_BODY, *stores = out + PLANT_N_BODY + PLANT_N_SURFACES;
    int i;
    for (i = 0; i < PLANT_N_STATE; ++i)
        out[i] = state[i];
    for (long k = 0; k < (long)n; ++k) {
        double t = t0 + (double)k * dt;   /* integrator.advance: t = t0 + k * dt, then t += piece */
        double left = dt;
        while (left > 0.0) {
            SurfaceMotion motions[3], flows[PLANT_N_STORES];
            double stop = HUGE_VAL;  /* the earliest instant a surface or store comes to rest inside the piece */
            for (i = 0; i < 3; ++i) {
                if (jammed[i]) {
                    SurfaceMotion held = {surf[i], 0.0, 0.0};
                    motions[i] = held;
                } else {
                    motions[i] = plant_plan_motion(surf[i], orders[i], actuators->rates[i], actuators->dead_zone,
                                                   actuators->limited, actuators->limit, left);
                }
                if (0.0 < motions[i].duration && motions[i].duration < left && motions[i].duration < stop)
                    stop = motions[i].duration;
            }
            const int moving = plant_ballast_plan(ballast, stores, ballast_orders, x[8], left, flows);
            for (i = 0; moving && i < PLANT_N_STORES; ++i)
                if (0.0 < flows[i].duration && flows[i].duration < left && flows[i].duration < stop)
                    stop = flows[i].duration;
            double piece = (stop != HUGE_VAL && stop > 1e-9 * dt) ? stop : left;
            rk4(x, t, piece, motions, command_speed, vehicle, sea, ballast, stores, moving ? flows : NULL);
            for (i = 0; i < 3; ++i)
                surf[i] = plant_motion_at(&motions[i], piece);
            for (i = 0; moving && i < PLANT_N_STORES; ++i)
                stores[i] = plant_motion_at(&flows[i], piece);
            t += piece;
            left = piece < left ? left - piece : 0.0;
        }
    }
}
