/* The native plant core in a sea, with no Python, for valgrind (tests/test_native_sea.py): sea state 5 on
 * the default vehicle for 20 s of plane and rudder work, the SDV broaching (stations above the surface:
 * the direct evaluation), and a refused sea (sea_state 1). Prints the final depth and elevation; exit 1 on
 * an unexpected status. */
#include <stdio.h>
#include <string.h>

#include "plant.h"

int main(void)
{
    PlantParams p;
    char msg[1024];
    double out[64];
    const double orders[4] = {0.1, 0.0, 0.05, 7.7};
    int k;
    plant_default_params(&p);
    p.sea_state = 5;
    p.wave_direction = 0.7;
    Plant *boat = plant_create(NULL, &p, msg, sizeof msg);
    if (!boat) { fprintf(stderr, "%s\n", msg); return 1; }
    for (k = 0; k < 40; ++k)
        if (plant_step(boat, k * 0.5, 0.5, orders, msg, sizeof msg) != PLANT_OK) { fprintf(stderr, "%s\n", msg); return 1; }
    int depth = -1, elevation = -1;
    for (k = 0; k < plant_output_count(); ++k) {
        if (strcmp(plant_output_name(k), "depth") == 0) depth = k;
        if (strcmp(plant_output_name(k), "wave_elevation") == 0) elevation = k;
    }
    if (plant_output_count() > 64 || depth < 0 || elevation < 0) return 1;
    plant_outputs(boat, out);
    printf("%.17g %.17g\n", out[depth], out[elevation]);
    p.initial_depth = -3.0;   /* broaching */
    Plant *sdv = plant_create("healey-lienard-sdv", &p, msg, sizeof msg);
    if (!sdv) { fprintf(stderr, "%s\n", msg); return 1; }
    for (k = 0; k < 10; ++k)
        (void)plant_step(sdv, k * 0.5, 0.5, orders, msg, sizeof msg);
    p.sea_state = 1;
    if (plant_create(NULL, &p, msg, sizeof msg) != NULL) return 1;
    plant_free(boat);
    plant_free(sdv);
    return 0;
}
