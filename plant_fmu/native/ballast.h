/* Variable weight: the C twin of plant_fmu/ballast.py (trim tanks, auxiliary tank, flooding, main ballast
 * tanks and their blow). The vehicle's constants are generated (native_plant.vehicle_ballast) as the very
 * doubles the Python computes; the run's initial out-of-trim condition comes from the parameters. */
#ifndef PLANT_BALLAST_H
#define PLANT_BALLAST_H

#include "actuators.h"
#include "plant.h"

#define PLANT_N_TANKS 5     /* the waters of the PLANT_N_STORES stores */

typedef struct {
    double x, y, z;      /* m, body axes from the CG */
    double capacity;     /* kg */
    double trimmed;      /* kg: the content the vehicle's mass includes */
} PlantTank;

/* One vehicle's ballast constants (ballast.Ballast's attributes). n_tanks 0: no [ballast] section. */
typedef struct {
    int n_tanks;
    PlantTank tanks[PLANT_N_TANKS];
    double trim_rate, aux_rate, blow_rate;             /* kg/s */
    double bank_pressure_per_kg, rated_drive;           /* Pa/kg, Pa */
    double air_per_water_pascal, sea_pressure_per_m;    /* kg/(kg Pa), Pa/m */
    double start[PLANT_N_STORES];                       /* kg */
    double g, xb, yb, zb;                               /* m/s^2, m */
    double own_weight, own_moment;                      /* N, N m */
    int inverse_count[6];                               /* A^-1's non-zero entries per row, */
    double inverse_coef[6][6];                          /* their values */
    int inverse_equation[6][6];                         /* and equations (X Y Z K M N = 0..5) */
} PlantBallast;

/* What the ballast system is told during a step (ballast.Orders). */
typedef struct {
    double trim_pump, ballast_pump, flooding_rate;
    int blow;
} BallastOrders;

/* The run's system: the vehicle's constants and the initial out-of-trim condition (N, N m). */
typedef struct {
    const PlantBallast *data;
    double excess_weight0, excess_moment0;
} BallastRun;

/* The variable weight at one instant (ballast.Load); nil == 1: none (nothing to add). */
typedef struct {
    int nil;
    double weight, sx, sy, sz;
} BallastLoad;

/* How each store moves during dt s from `stores` at `depth` (m); 0 (flows left as they were) when none moves. */
int plant_ballast_plan(const BallastRun *run, const double stores[PLANT_N_STORES], const BallastOrders *orders,
                       double depth, double dt, SurfaceMotion flows[PLANT_N_STORES]);
BallastLoad plant_ballast_load(const BallastRun *run, const double stores[PLANT_N_STORES]);
void plant_ballast_add(const BallastRun *run, const BallastLoad *load, const double x[12], double dot[12]);
void plant_ballast_excess(const BallastRun *run, const double stores[PLANT_N_STORES], double *weight, double *moment);

#endif
