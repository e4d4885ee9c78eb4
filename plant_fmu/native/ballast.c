/* Variable weight, statement for statement as plant_fmu/ballast.py (docs/plant.md, "Variable weight"):
 * each store moves linearly over a substep at a rate fixed at its start, until a tank fills or empties or
 * the air runs out; the water's weight and its moments enter through the same A^-1 as the equations. */
#include <math.h>

#include "ballast.h"
#include "generated/plant_generated.h"

enum { FORWARD, AFTER, AUXILIARY, FLOODED, MAIN, AIR };

static SurfaceMotion motion(double start, double rate, double duration)
{
    SurfaceMotion m = {start, rate, duration};
    return m;
}

/* Python's min(a, b): the first unless the second is smaller */
static double least(double a, double b)
{
    return b < a ? b : a;
}

int plant_ballast_plan(const BallastRun *run, const double stores[PLANT_N_STORES], const BallastOrders *orders,
                       double depth, double dt, SurfaceMotion flows[PLANT_N_STORES])
{
    const PlantBallast *b = run->data;
    int i, moving = 0;
    if (b->n_tanks == 0 || !(orders->trim_pump || orders->ballast_pump || orders->flooding_rate || orders->blow))
        return 0;
    for (i = 0; i < PLANT_N_STORES; ++i)
        flows[i] = motion(stores[i], 0.0, 0.0);
    /* trim pump: after -> forward at a positive order, forward -> after at a negative one */
    double flow = orders->trim_pump * b->trim_rate;
    if (flow > 0.0) {
        double time = least((b->tanks[FORWARD].capacity - stores[FORWARD]) / flow, stores[AFTER] / flow);
        if (time > 0.0) {
            double d = least(time, dt);
            flows[FORWARD] = motion(stores[FORWARD], flow, d);
            flows[AFTER] = motion(stores[AFTER], -flow, d);
        }
    } else if (flow < 0.0) {
        double time = least(stores[FORWARD] / -flow, (b->tanks[AFTER].capacity - stores[AFTER]) / -flow);
        if (time > 0.0) {
            double d = least(time, dt);
            flows[FORWARD] = motion(stores[FORWARD], flow, d);
            flows[AFTER] = motion(stores[AFTER], -flow, d);
        }
    }
    /* auxiliary pump: floods in from the sea at a positive order, pumps out at a negative one */
    flow = orders->ballast_pump * b->aux_rate;
    if (flow > 0.0 && stores[AUXILIARY] < b->tanks[AUXILIARY].capacity)
        flows[AUXILIARY] = motion(stores[AUXILIARY], flow,
                                  least((b->tanks[AUXILIARY].capacity - stores[AUXILIARY]) / flow, dt));
    else if (flow < 0.0 && stores[AUXILIARY] > 0.0)
        flows[AUXILIARY] = motion(stores[AUXILIARY], flow, least(stores[AUXILIARY] / -flow, dt));
    /* flooding: up to the compartment's volume */
    flow = orders->flooding_rate;
    if (flow > 0.0 && stores[FLOODED] < b->tanks[FLOODED].capacity)
        flows[FLOODED] = motion(stores[FLOODED], flow, least((b->tanks[FLOODED].capacity - stores[FLOODED]) / flow, dt));
    /* the blow: while there is water to expel and the banks are above the sea's pressure */
    if (orders->blow && stores[MAIN] > 0.0 && stores[AIR] > 0.0) {
        double sea = PLANT_P_ATMOSPHERE + b->sea_pressure_per_m * (depth > 0.0 ? depth : 0.0);
        double drive = stores[AIR] * b->bank_pressure_per_kg - sea;
        if (drive > 0.0) {
            double water = b->blow_rate * sqrt(drive / b->rated_drive);
            double air = water * (sea * b->air_per_water_pascal);
            double d = least(least(stores[MAIN] / water, stores[AIR] / air), dt);
            flows[MAIN] = motion(stores[MAIN], -water, d);
            flows[AIR] = motion(stores[AIR], -air, d);
        }
    }
    for (i = 0; i < PLANT_N_STORES; ++i)
        moving = moving || flows[i].duration > 0.0;
    return moving;
}

BallastLoad plant_ballast_load(const BallastRun *run, const double stores[PLANT_N_STORES])
{
    const PlantBallast *b = run->data;
    BallastLoad load;
    load.weight = run->excess_weight0;
    load.sx = run->excess_weight0 * b->xb + run->excess_moment0;
    load.sy = run->excess_weight0 * b->yb;
    load.sz = run->excess_weight0 * b->zb;
    for (int i = 0; i < b->n_tanks; ++i) {
        const PlantTank *t = &b->tanks[i];
        double w = b->g * (stores[i] - t->trimmed);
        load.weight += w;
        load.sx += w * t->x;
        load.sy += w * t->y;
        load.sz += w * t->z;
    }
    load.nil = load.weight == 0.0 && load.sx == 0.0 && load.sy == 0.0 && load.sz == 0.0;
    return load;
}

void plant_ballast_add(const BallastRun *run, const BallastLoad *load, const double x[12], double dot[12])
{
    const PlantBallast *b = run->data;
    const double phi = x[9], theta = x[10];
    const double st = sin(theta), ct = cos(theta), sp = sin(phi), cp = cos(phi);
    const double ctcp = ct * cp, ctsp = ct * sp;
    const double force[6] = {
        -st * load->weight, ctsp * load->weight, ctcp * load->weight,
        ctcp * load->sy - ctsp * load->sz,
        -st * load->sz - ctcp * load->sx,
        ctsp * load->sx + st * load->sy,
    };
    for (int i = 0; i < 6; ++i) {
        double total = 0.0;
        for (int k = 0; k < b->inverse_count[i]; ++k)
            total += b->inverse_coef[i][k] * force[b->inverse_equation[i][k]];
        dot[i] += total;
    }
}

void plant_ballast_excess(const BallastRun *run, const double stores[PLANT_N_STORES], double *weight, double *moment)
{
    const PlantBallast *b = run->data;
    BallastLoad load = plant_ballast_load(run, stores);
    if (load.nil)
        load.weight = load.sx = 0.0;
    *weight = b->own_weight + load.weight;
    *moment = b->own_moment + (load.sx - b->xb * load.weight);
}
