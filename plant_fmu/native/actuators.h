/* Plane and rudder actuators after the thesis's PLGEN: the C twin of plant_fmu/actuators.py. */
#ifndef PLANT_ACTUATORS_H
#define PLANT_ACTUATORS_H

/* The motion of one surface over a substep: start position (rad), rate (rad/s), how long it moves (s). */
typedef struct {
    double start;
    double rate;
    double duration;
} SurfaceMotion;

/* How a surface at `position` moves during dt s toward `order`; limited == 0: no deflection limit. */
SurfaceMotion plant_plan_motion(double position, double order, double rate, double dead_zone, int limited,
                          double limit, double dt);

/* Position tau seconds into the substep. */
double plant_motion_at(const SurfaceMotion *m, double tau);

#endif
