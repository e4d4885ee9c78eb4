/* PLGEN actuators, statement for statement as plant_fmu/actuators.py (so both give the same bits):
 * the surface moves toward its (limited) order at its rate while |order - position| exceeds the dead
 * zone, i.e. it comes to rest at the edge of the band; the motion is piecewise linear and moved exactly. */
#include <math.h>

#include "actuators.h"

SurfaceMotion plant_plan_motion(double position, double order, double rate, double dead_zone, int limited,
                          double limit, double dt)
{
    double target = order;
    if (limited) {
        /* a position outside the limit (limits switched back on) is brought to the limit at once */
        if (position > limit)
            position = limit;
        else if (position < -limit)
            position = -limit;
        /* min(max(order, -limit), limit) as Python evaluates it */
        if (-limit > target)
            target = -limit;
        if (limit < target)
            target = limit;
    }
    double error = target - position;
    double travel = fabs(error) - dead_zone;
    SurfaceMotion m = {position, 0.0, 0.0};
    if (travel <= 0.0 || rate <= 0.0)
        return m;
    double duration = travel / rate;
    m.rate = error > 0 ? rate : -rate;
    m.duration = duration < dt ? duration : dt;
    return m;
}

double plant_motion_at(const SurfaceMotion *m, double tau)
{
    return m->start + m->rate * (tau < m->duration ? tau : m->duration);
}
