/* The sea of the native plant: plant_fmu/seaway.py (the components, the elevation, the orbital flow along
 * the hull) and plant_fmu/wave_forces.py (the generalised force), operation for operation, so both builds
 * give the same numbers (docs/plant.md "Native build" of the sea says where and why).
 *
 * The per-vehicle hull constants (HullStrips in wave_forces.py) are generated into plant_model.c as the
 * very doubles the Python computes; the table constants (sea states, number of components, frequency
 * range, JONSWAP widths) into plant_generated.h. */
#ifndef PLANT_SEAWAY_H
#define PLANT_SEAWAY_H

#include <stddef.h>

#include "plant.h"

/* wave_forces.HullStrips of one vehicle. Station arrays have n entries; the traversal orders (shallowest
 * station first) visit order[0], order[1], ... with gap_id[s] the index into gaps of x[order[s]] -
 * x[order[s - 1]] (gap_id[0] = -1). */
typedef struct {
    int n;
    const double *x;             /* m, body x of each station */
    const double *cx, *cy, *cz;  /* kg: weights of the body-axis fluid acceleration (FK + added mass; Simpson) */
    const double *drag_cy, *drag_cz;  /* hull.cross_flow_stations' cy, cz */
    const double *mean_weight;   /* the loads' (Simpson's) weights / their sum */
    double Yv, Nv, Zw, Mw;       /* the linear lift terms (dimensional) */
    double inverse_mass[6][6];   /* A^-1: rows u..r, columns X..N; zero entries are skipped as the Python's */
    const int *ascending, *ascending_gap;    /* pitch <= 0: stations by increasing x */
    const int *descending, *descending_gap;  /* pitch > 0: by decreasing x */
    int n_gaps;
    const double *gaps;          /* the distinct signed spacings, m */
    /* the section centres, where the wave loads act, and the free surface (HullStrips.free_surface) */
    double centre_z;             /* m, body z of the section centres (the CB's) */
    const double *buoyancy;      /* N, rho g A dx of each strip */
    const double *semi_height;   /* m */
    double reach, top;           /* m: the guard's max |x| and |centre_z| + max semi-height */
} PlantHull;

typedef struct PlantSea PlantSea;

/* The sea the parameters ask for on a vehicle's hull (vehicle_name for the messages, hull NULL if the
 * vehicle has no cross-flow stations): *sea = NULL for a flat calm (sea_state 0 and no height), else a
 * new sea. Non-zero with the Python's sentence in msg (seaway.sea_spec, wave_forces.HullStrips) if the
 * parameters cannot make one or there is no memory. */
int plant_sea_create(const PlantParams *params, const char *vehicle_name, const PlantHull *hull, double g,
                     PlantSea **sea, char *msg, size_t msg_size);
void plant_sea_free(PlantSea *sea);

/* zeta (m, positive up) at time t (s) and earth point (north, east) (m): Seaway.elevation. */
double plant_sea_elevation(const PlantSea *sea, double t, double north, double east);

/* dot += A^-1 (X, Y, Z, K, M, N) of the sea at time t and body state x: SeaForces.add. */
void plant_sea_add(PlantSea *sea, double t, const double x[PLANT_N_BODY], double dot[PLANT_N_BODY]);

/* dot += A^-1 (X, Y, Z, K, M, N) of the calm surface's lost buoyancy (emerged sections): FreeSurface.add. */
void plant_surface_add(const PlantHull *hull, const double x[PLANT_N_BODY], double dot[PLANT_N_BODY]);

#endif
