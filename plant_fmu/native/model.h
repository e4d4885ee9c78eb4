/* The interface between the generated model (plant_model.c, written by plant_fmu/build/native_plant.py
 * from plant_fmu/terms.py and the vehicle files) and the hand-written core. */
#ifndef PLANT_MODEL_H
#define PLANT_MODEL_H

#include "ballast.h"
#include "plant.h"
#include "seaway.h"

/* d(body)/dt at body state x and inputs (ds, db, dr, u_c): the vehicle's equations, constants inlined. */
typedef void (*PlantRhs)(const double x[PLANT_N_BODY], const double inputs[PLANT_N_INPUTS],
                         double dot[PLANT_N_BODY]);

typedef struct {
    const char *name;         /* as the `vehicle` parameter names it */
    const char *source;       /* the name of the vehicle file it was generated from */
    PlantRhs rhs;
    double stern_plane_rate;  /* rad/s, the vehicle file's actuator data */
    double bow_plane_rate;
    double rudder_rate;
    double dead_zone;         /* rad */
    double plane_limit;       /* rad */
    const PlantHull *hull;    /* the sea's hull constants; NULL without cross-flow stations */
    double g;                 /* m/s^2, the vehicle file's gravity (the waves' dispersion) */
    const PlantBallast *ballast;  /* the variable weight's constants (every vehicle has them; no tanks: n_tanks 0) */
} PlantVehicle;

extern const PlantVehicle plant_vehicles[];
extern const int plant_vehicles_count;
extern const char *const plant_default_vehicle_name;

/* The FMU's outputs in the variable table's order: name and index into the flat state (body, surfaces,
 * stores); index -1: the wave elevation, -2 the excess weight, -3 the excess moment. */
extern const char *const plant_output_names[];
extern const int plant_output_index[];
extern const int plant_outputs_count;

#endif
