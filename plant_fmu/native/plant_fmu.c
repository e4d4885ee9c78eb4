/* SubmarinePlant as a native FMU: the plant core (plant.h) on the shared FMI 2.0 glue (fmi2_glue.h).
 *
 * The glue keeps the variables and checks every call; this file only moves numbers between them and the
 * core. The FMU state must be plain bytes (the glue copies and serializes it), but the core's Plant is a
 * heap object holding a pointer to its vehicle's equations. So the plain state is the core's 21 numbers
 * plus one flag, and the Plant lives in the scratch buffer as a cache keyed by the parameters it was made
 * from: after fmi2SetFMUstate with a state of other parameters (or into an instance never initialised) the
 * next step makes the matching Plant. Inputs and parameters travel in the glue's variables, which are part
 * of every FMU state.
 *
 * Status mapping (docs/fmi-behaviour.md, "Native FMUs"): a failed plant_create -> fmi2Error at
 * exitInitializationMode with the core's message; PLANT_BAD_STEP -> fmi2Error; PLANT_NONFINITE ->
 * fmi2Discard once a step has succeeded, fmi2Error before (a run that cannot start must fail). Inputs are
 * refused by the glue at fmi2SetReal from the table's bounds, the same bounds the core checks.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_glue.h"
#include "plant.h"
#include "generated/plant_fmu_model.h"
#include "generated/plant_generated.h"

/* What an FMU state holds besides the variables. */
typedef struct {
    double x[PLANT_N_STATE];   /* plant_get_state: body, surfaces, ballast stores */
    int stepped;               /* a doStep has succeeded since initialisation */
    unsigned long long steps;  /* doSteps completed since initialisation: the sensor noise's draw number */
} plant_fmu_state;

/* Not in an FMU state: the Plant made from `params` and `vehicle`. */
typedef struct {
    Plant *plant;
    PlantParams params;
    char *vehicle;
} plant_cache;

static void plant_fmu_release(glue_instance *inst)
{
    plant_cache *cache = (plant_cache *)glue_scratch(inst);
    plant_free(cache->plant);
    free(cache->vehicle);
    memset(cache, 0, sizeof *cache);
}

/* The Plant for the parameters now in the variables (cached, or made now), or NULL with the core's
 * reason in msg. */
static Plant *current_plant(glue_instance *inst, char *msg, size_t msg_size)
{
    plant_cache *cache = (plant_cache *)glue_scratch(inst);
    const glue_value *v = glue_values(inst);
    const char *vehicle = v[PFMU_VR_VEHICLE].s;
    PlantParams params;
    params_of(v, &params);
    if (cache->plant && memcmp(&params, &cache->params, sizeof params) == 0 && strcmp(vehicle, cache->vehicle) == 0)
        return cache->plant;
    plant_fmu_release(inst);
    cache->vehicle = glue_strdup(vehicle);
    if (cache->vehicle == NULL) {
        strncpy(msg, "out of memory", msg_size);
        return NULL;
    }
    cache->plant = plant_create(vehicle, &params, msg, msg_size);
    if (cache->plant == NULL) {
        plant_fmu_release(inst);
        return NULL;
    }
    cache->params = params;
    return cache->plant;
}

/* The outputs of the plant's present state into the variables (plant_outputs is in the table's order). */
static void publish(glue_instance *inst, const Plant *plant)
{
    const plant_fmu_state *s = (const plant_fmu_state *)glue_state(inst);
    double out[PFMU_N_OUTPUTS];
    glue_value *v = glue_values(inst);
    int i;
    plant_outputs(plant, out);
    for (i = 0; i < PFMU_N_OUTPUTS; ++i)
        v[PFMU_OUTPUT_VR[i]].r = out[i];
    /* the sensors: from the true depth and pitch just published */
    v[PFMU_VR_MEASURED_DEPTH].r = plant_sensor_measure(v[PFMU_VR_DEPTH].r, v[PFMU_VR_DEPTH_NOISE].r,
        v[PFMU_VR_DEPTH_BIAS].r, v[PFMU_VR_NOISE_SEED].i, PFMU_CHANNEL_MEASURED_DEPTH, s->steps);
    v[PFMU_VR_MEASURED_PITCH].r = plant_sensor_measure(v[PFMU_VR_PITCH].r, v[PFMU_VR_PITCH_NOISE].r,
        v[PFMU_VR_PITCH_BIAS].r, v[PFMU_VR_NOISE_SEED].i, PFMU_CHANNEL_MEASURED_PITCH, s->steps);
}

static fmi2Status plant_fmu_initialize(glue_instance *inst)
{
    plant_fmu_state *s = (plant_fmu_state *)glue_state(inst);
    char msg[1024];
    Plant *plant = current_plant(inst, msg, sizeof msg);
    if (plant == NULL) {
        /* the core's hint names its own library build; this FMU is rebuilt by build.py */
        glue_log(inst, fmi2Error, "logStatusError", "fmi2ExitInitializationMode: %s%s", msg,
                 strstr(msg, "FILE.toml") ? " (for this FMU: python build.py --native-vehicle FILE.toml)" : "");
        return fmi2Error;
    }
    plant_get_state(plant, s->x);
    s->stepped = 0;
    s->steps = 0;
    publish(inst, plant);
    return fmi2OK;
}

static fmi2Status plant_fmu_do_step(glue_instance *inst, double t, double h)
{
    plant_fmu_state *s = (plant_fmu_state *)glue_state(inst);
    const glue_value *v = glue_values(inst);
    char msg[1024];
    double orders[PLANT_N_INPUTS];
    PlantStatus status;
    Plant *plant = current_plant(inst, msg, sizeof msg);
    if (plant == NULL) {   /* only after fmi2SetFMUstate with a state whose parameters this build lacks */
        glue_log(inst, fmi2Error, "logStatusError", "fmi2DoStep at t = %g s: %s", t, msg);
        return fmi2Error;
    }
    if (plant_set_state(plant, s->x, msg, sizeof msg) != PLANT_OK) {
        glue_log(inst, fmi2Error, "logStatusError", "fmi2DoStep at t = %g s: %s", t, msg);
        return fmi2Error;
    }
    orders[0] = v[PFMU_VR_STERN_PLANE_ORDER].r;
    orders[1] = v[PFMU_VR_BOW_PLANE_ORDER].r;
    orders[2] = v[PFMU_VR_RUDDER_ORDER].r;
    orders[3] = v[PFMU_VR_COMMAND_SPEED].r;
    {
        const double commands[PLANT_N_COMMANDS] = {
            v[PFMU_VR_TRIM_PUMP_ORDER].r, v[PFMU_VR_BALLAST_PUMP_ORDER].r, v[PFMU_VR_FLOODING_RATE].r,
            v[PFMU_VR_MAIN_BALLAST_BLOW].i ? 1.0 : 0.0, v[PFMU_VR_STERN_PLANE_JAMMED].i ? 1.0 : 0.0,
            v[PFMU_VR_BOW_PLANE_JAMMED].i ? 1.0 : 0.0, v[PFMU_VR_RUDDER_JAMMED].i ? 1.0 : 0.0,
        };
        if (plant_set_commands(plant, commands, msg, sizeof msg) != PLANT_OK) {
            glue_log(inst, fmi2Error, "logStatusError", "fmi2DoStep at t = %g s: %s", t, msg);
            return fmi2Error;
        }
    }
    status = plant_step(plant, t, h, orders, msg, sizeof msg);
    if (status == PLANT_OK) {
        plant_get_state(plant, s->x);
        s->stepped = 1;
        s->steps += 1;
        publish(inst, plant);
        return fmi2OK;
    }
    /* refused: s->x and the outputs are as before the step */
    if (status == PLANT_NONFINITE && s->stepped) {
        glue_log(inst, fmi2Discard, "logStatusDiscard", "fmi2DoStep at t = %g s: %s", t, msg);
        return fmi2Discard;
    }
    glue_log(inst, fmi2Error, "logStatusError", "fmi2DoStep at t = %g s: %s", t, msg);
    return fmi2Error;
}

/* A deserialized state's own bytes: the 21 numbers finite (as plant_set_state wants them) and the flag 0 or 1. */
static int plant_fmu_state_refused(const void *state, char *why, size_t size)
{
    const plant_fmu_state *s = (const plant_fmu_state *)state;
    int i;
    for (i = 0; i < PLANT_N_STATE; ++i)
        if (!isfinite(s->x[i])) {
            snprintf(why, size, "plant state element %d is %g, not finite", i, s->x[i]);
            return 1;
        }
    if (s->stepped != 0 && s->stepped != 1) {
        snprintf(why, size, "its stepped flag is %d, neither 0 nor 1", s->stepped);
        return 1;
    }
    return 0;
}

const glue_model glue_model_definition = {
    PFMU_MODEL_IDENTIFIER, PFMU_GUID, PFMU_N_VARIABLES, PFMU_VARIABLES, sizeof(plant_fmu_state),
    sizeof(plant_cache), plant_fmu_initialize, plant_fmu_do_step, plant_fmu_release, plant_fmu_state_refused,
};
