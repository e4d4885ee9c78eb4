/* The C API of plant.h: parameter checks as the Python slave's (plant_fmu/submarine_plant_fmu.py and
 * the variable table's bounds), vehicle selection by name, and the step with the state kept as it was
 * when the step is refused or would make the state non-finite. */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "format.h"
#include "integrator.h"
#include "plant.h"
#include "generated/plant_generated.h"
#include "seaway.h"

struct Plant {
    const PlantVehicle *vehicle;
    ActuatorSettings actuators;
    double h;                      /* integration_step, s */
    double state[PLANT_N_STATE];   /* body, surfaces, ballast stores */
    PlantSea *sea;                 /* NULL: calm */
    BallastRun ballast;            /* the vehicle's tanks and the initial out-of-trim condition */
    BallastOrders ballast_orders;  /* plant_set_commands */
    int jammed[3];
    double time;                   /* s, the time of the state (for the wave elevation) */
};

void plant_default_params(PlantParams *params)
{
#define NUMBER(name) params->name = PLANT_START_##name;
#define TEXT(name) snprintf(params->name, sizeof params->name, "%s", PLANT_START_##name);
    PLANT_PARAMETERS(NUMBER, NUMBER, NUMBER, TEXT)
#undef NUMBER
#undef TEXT
}

static void say(char *msg, size_t msg_size, const char *text)
{
    if (msg && msg_size)
        snprintf(msg, msg_size, "%s", text);
}

/* Var.check of fmu_common/variables.py: finite, then within the table's bounds; the same sentence. */
static int real_problem(const char *causality, const char *name, const char *unit, double minimum,
                        double maximum, double value, char *msg, size_t msg_size)
{
    char v[32], b[32];
    const char *space = unit[0] ? " " : "";
    if (!isfinite(value))
        snprintf(msg, msg_size, "%s '%s' must be finite, got %s", causality, name, plant_format_double(value, v));
    else if (value < minimum)
        snprintf(msg, msg_size, "%s '%s' = %s%s%s is below its minimum %s%s%s", causality, name,
                 plant_format_double(value, v), space, unit, plant_format_double(minimum, b), space, unit);
    else if (value > maximum)
        snprintf(msg, msg_size, "%s '%s' = %s%s%s is above its maximum %s%s%s", causality, name,
                 plant_format_double(value, v), space, unit, plant_format_double(maximum, b), space, unit);
    else
        return 0;
    return 1;
}

/* The vehicle a name selects, as plant_fmu.vehicle.resolve_vehicle_path: blanks around it ignored,
 * blank = the default. A file path cannot be read here (the equations are compiled), so it is refused
 * with the way to compile it in. */
static const PlantVehicle *find_vehicle(const char *spec, char *msg, size_t msg_size)
{
    const char *name = spec ? spec : "";
    while (isspace((unsigned char)*name))
        ++name;
    size_t len = strlen(name);
    while (len && isspace((unsigned char)name[len - 1]))
        --len;
    if (len == 0) {
        name = plant_default_vehicle_name;
        len = strlen(name);
    }
    for (int i = 0; i < plant_vehicles_count; ++i)
        if (strlen(plant_vehicles[i].name) == len && strncmp(plant_vehicles[i].name, name, len) == 0)
            return &plant_vehicles[i];
    char known[512] = "";
    for (int i = 0; i < plant_vehicles_count; ++i) {
        if (i)
            strncat(known, ", ", sizeof known - strlen(known) - 1);
        strncat(known, plant_vehicles[i].name, sizeof known - strlen(known) - 1);
    }
    snprintf(msg, msg_size, "vehicle '%.*s': not compiled into this native plant (its vehicles: %s). The "
             "native plant's equations are generated and compiled at build time, so it cannot read a vehicle "
             "file at run time: build one that includes the file with 'python -m plant_fmu.build.native_plant "
             "build OUTDIR --vehicle FILE.toml' and select it by the file's name without '.toml'",
             (int)(len > 200 ? 200 : len), name, known);
    return NULL;
}

Plant *plant_create(const char *vehicle, const PlantParams *params, char *msg, size_t msg_size)
{
    char scratch[8];  /* messages go nowhere if the caller gave no buffer */
    if (!msg || !msg_size) {
        msg = scratch;
        msg_size = sizeof scratch;
    }
    if (!params) {
        say(msg, msg_size, "plant_create: no parameters (NULL)");
        return NULL;
    }
    const PlantVehicle *v = find_vehicle(vehicle, msg, msg_size);
    if (!v)
        return NULL;
    /* the real parameters against the table's bounds, in its order (the sea checks sea_state and spectrum) */
#define CHECK(name) || real_problem("parameter", PLANT_BOUNDS_##name, params->name, msg, msg_size)
#define UNCHECKED(name)
    const int bad_parameter = 0 PLANT_PARAMETERS(CHECK, UNCHECKED, UNCHECKED, UNCHECKED);
#undef CHECK
#undef UNCHECKED
    if (bad_parameter)
        return NULL;
    PlantSea *sea = NULL;
    if (plant_sea_create(params, v->name, v->hull, v->g, &sea, msg, msg_size))
        return NULL;
    Plant *plant = calloc(1, sizeof *plant);
    if (!plant) {
        plant_sea_free(sea);
        say(msg, msg_size, "plant_create: out of memory");
        return NULL;
    }
    plant->vehicle = v;
    plant->sea = sea;
    /* SubmarinePlant._actuator_settings: a negative parameter means the vehicle file's value */
    plant->actuators.rates[0] = params->plane_rate < 0 ? v->stern_plane_rate : params->plane_rate;
    plant->actuators.rates[1] = params->plane_rate < 0 ? v->bow_plane_rate : params->plane_rate;
    plant->actuators.rates[2] = params->rudder_rate < 0 ? v->rudder_rate : params->rudder_rate;
    plant->actuators.dead_zone = params->dead_zone < 0 ? v->dead_zone : params->dead_zone;
    plant->actuators.limited = params->plane_limits != 0;
    plant->actuators.limit = params->plane_limit < 0 ? v->plane_limit : params->plane_limit;
    plant->h = params->integration_step;
    plant->state[0] = params->initial_speed;
    plant->state[8] = params->initial_depth;
    plant->state[11] = params->initial_heading;
    plant->ballast.data = v->ballast;
    plant->ballast.excess_weight0 = params->initial_excess_weight;
    plant->ballast.excess_moment0 = params->initial_excess_moment;
    for (int i = 0; i < PLANT_N_STORES; ++i)
        plant->state[PLANT_N_BODY + PLANT_N_SURFACES + i] = v->ballast->start[i];
    return plant;
}

void plant_free(Plant *plant)
{
    if (plant)
        plant_sea_free(plant->sea);
    free(plant);
}

PlantStatus plant_step(Plant *plant, double t, double h, const double orders[PLANT_N_INPUTS], char *msg,
                       size_t msg_size)
{
    char scratch[8], a[32];
    if (!msg || !msg_size) {
        msg = scratch;
        msg_size = sizeof scratch;
    }
    if (!plant || !orders) {
        say(msg, msg_size, "plant_step: no plant or no inputs (NULL)");
        return PLANT_BAD_ARGUMENT;
    }
    if (plant_step_problem(h, plant->h, msg, msg_size))
        return PLANT_BAD_STEP;
    if (!isfinite(t)) {
        snprintf(msg, msg_size, "communication point %s s is not finite", plant_format_double(t, a));
        return PLANT_BAD_ARGUMENT;
    }
    if (real_problem("input", PLANT_BOUNDS_stern_plane_order, orders[0], msg, msg_size)
        || real_problem("input", PLANT_BOUNDS_bow_plane_order, orders[1], msg, msg_size)
        || real_problem("input", PLANT_BOUNDS_rudder_order, orders[2], msg, msg_size)
        || real_problem("input", PLANT_BOUNDS_command_speed, orders[3], msg, msg_size))
        return PLANT_BAD_ARGUMENT;
    double next[PLANT_N_STATE];
    plant_advance(plant->state, t, h, orders, orders[3], plant->vehicle, plant->sea, &plant->actuators, plant->h,
                  &plant->ballast, &plant->ballast_orders, plant->jammed, next);
    for (int i = 0; i < PLANT_N_BODY; ++i)
        if (!isfinite(next[i])) {
            say(msg, msg_size, "the state became non-finite; the step is discarded and the state left as it was");
            return PLANT_NONFINITE;
        }
    memcpy(plant->state, next, sizeof next);
    plant->time = t + h;
    return PLANT_OK;
}

PlantStatus plant_set_commands(Plant *plant, const double commands[PLANT_N_COMMANDS], char *msg, size_t msg_size)
{
    char scratch[8];
    if (!msg || !msg_size) {
        msg = scratch;
        msg_size = sizeof scratch;
    }
    if (!plant || !commands) {
        say(msg, msg_size, "plant_set_commands: no plant or no commands (NULL)");
        return PLANT_BAD_ARGUMENT;
    }
    if (real_problem("input", PLANT_BOUNDS_trim_pump_order, commands[0], msg, msg_size)
        || real_problem("input", PLANT_BOUNDS_ballast_pump_order, commands[1], msg, msg_size)
        || real_problem("input", PLANT_BOUNDS_flooding_rate, commands[2], msg, msg_size))
        return PLANT_BAD_ARGUMENT;
    plant->ballast_orders.trim_pump = commands[0];
    plant->ballast_orders.ballast_pump = commands[1];
    plant->ballast_orders.flooding_rate = commands[2];
    plant->ballast_orders.blow = commands[3] != 0.0;
    for (int i = 0; i < 3; ++i)
        plant->jammed[i] = commands[4 + i] != 0.0;
    return PLANT_OK;
}

void plant_outputs(const Plant *plant, double *out)
{
    double weight, moment;
    plant_ballast_excess(&plant->ballast, plant->state + PLANT_N_BODY + PLANT_N_SURFACES, &weight, &moment);
    for (int i = 0; i < plant_outputs_count; ++i) {
        const int k = plant_output_index[i];
        if (k >= 0)
            out[i] = plant->state[k];
        else if (k == -1)   /* the wave elevation at the boat's (north, east) */
            out[i] = plant->sea ? plant_sea_elevation(plant->sea, plant->time, plant->state[6], plant->state[7]) : 0.0;
        else
            out[i] = k == -2 ? weight : moment;
    }
}

int plant_output_count(void)
{
    return plant_outputs_count;
}

const char *plant_output_name(int i)
{
    return i >= 0 && i < plant_outputs_count ? plant_output_names[i] : NULL;
}

void plant_get_state(const Plant *plant, double state[PLANT_N_STATE])
{
    memcpy(state, plant->state, sizeof plant->state);
}

PlantStatus plant_set_state(Plant *plant, const double state[PLANT_N_STATE], char *msg, size_t msg_size)
{
    char scratch[8], a[32];
    if (!msg || !msg_size) {
        msg = scratch;
        msg_size = sizeof scratch;
    }
    if (!plant || !state) {
        say(msg, msg_size, "plant_set_state: no plant or no state (NULL)");
        return PLANT_BAD_ARGUMENT;
    }
    for (int i = 0; i < PLANT_N_STATE; ++i)
        if (!isfinite(state[i])) {
            snprintf(msg, msg_size, "plant state element %d is %s: not a state of this plant", i,
                     plant_format_double(state[i], a));
            return PLANT_BAD_ARGUMENT;
        }
    memcpy(plant->state, state, sizeof plant->state);
    return PLANT_OK;
}

void plant_derivatives(const Plant *plant, const double body[PLANT_N_BODY], const double inputs[PLANT_N_INPUTS],
                       double dot[PLANT_N_BODY])
{
    plant->vehicle->rhs(body, inputs, dot);
}

void plant_derivatives_at(const Plant *plant, double t, const double body[PLANT_N_BODY],
                          const double inputs[PLANT_N_INPUTS], double dot[PLANT_N_BODY])
{
    plant_body_derivatives(plant->vehicle, plant->sea, t, body, inputs, dot);
}

int plant_vehicle_count(void)
{
    return plant_vehicles_count;
}

const char *plant_vehicle_name(int i)
{
    return i >= 0 && i < plant_vehicles_count ? plant_vehicles[i].name : NULL;
}

const char *plant_default_vehicle(void)
{
    return plant_default_vehicle_name;
}
