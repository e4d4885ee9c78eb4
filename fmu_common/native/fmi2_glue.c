/* The FMI 2.0 Co-Simulation entry points of a native FMU, on top of a glue_model (fmi2_glue.h).
 *
 * Rules kept everywhere (docs/fmi-behaviour.md, "Native FMUs"):
 * - a call the host may not make now, a wrong value reference or a refused value returns fmi2Error with a
 *   logged message naming the call and the variable; nothing of that call is applied;
 * - errors and warnings always reach the logger; debug messages only with loggingOn;
 * - nothing ever exits or aborts the host; every allocation is released in fmi2FreeInstance;
 * - an instance or FMU state of another FMU on this glue, or a state of another build, is refused by its tag
 *   (glue_tag) before anything else of it is used; deserialized values pass the checks they passed on
 *   their way in (restored_refused).
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_glue.h"
#include "glue_values.h"

#define MODEL (glue_model_definition)


/* What every instance and every FMU state of this glue begins with. A host may hand one library another
   library's handle (both native FMUs share this glue and its layouts): the tag tells ours from theirs
   before anything else of the handle is used. */
typedef struct {
    uint32_t magic;         /* INSTANCE_MAGIC or SAVED_MAGIC: the layout that follows */
    uint64_t build;         /* glue_build_tag() of the model that made it */
} glue_tag;

struct glue_instance {
    /* the head, up to logging_on, is what INSTANCE_MAGIC promises: another library reads it to refuse and log */
    glue_tag tag;
    const glue_model *model;   /* &glue_model_definition of the library that made it */
    char *name;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    int logging_on;
    char *resources;        /* decoded resource folder, or NULL */
    /* what an FMU state holds: */
    glue_phase phase;
    int init_failed;        /* exitInitializationMode returned fmi2Error: no doStep until reset */
    double time;
    glue_value *values;
    void *state;
    /* not in an FMU state: */
    void *scratch;
};

/* An FMU state: a copy of the instance's state part. */
typedef struct {
    glue_tag tag;
    glue_phase phase;
    int init_failed;
    double time;
    glue_value *values;
    void *state;
} glue_saved;

/* Both magics changed with the tag: a handle of an older build of the glue is refused on its first word.
   Change INSTANCE_MAGIC whenever the instance's head changes, SAVED_MAGIC whenever glue_tag does. */
#define INSTANCE_MAGIC 0x49534732u         /* "2GSI" */
#define SAVED_MAGIC 0x46534732u            /* "2GSF" */
static const char SERIAL_MAGIC[8] = {'F', 'M', 'I', '2', 'G', 'L', 'U', '2'};

/* ----- logging ----- */

void glue_log(glue_instance *inst, fmi2Status status, const char *category, const char *format, ...) {
    char text[1024], escaped[2048];
    size_t i, j;
    va_list args;
    if (inst == NULL || inst->logger == NULL) return;
    if (status == fmi2OK && !inst->logging_on) return;   /* debug chatter only on request */
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    /* The logger's message is a printf format for the host: a '%' in a path must not be read as one. */
    for (i = j = 0; text[i] && j + 2 < sizeof escaped; ++i) {
        if (text[i] == '%') escaped[j++] = '%';
        escaped[j++] = text[i];
    }
    escaped[j] = '\0';
    inst->logger(inst->environment, inst->name, status, category, escaped);
}

#define LOG_ERROR(inst, ...) glue_log((inst), fmi2Error, "logStatusError", __VA_ARGS__)

/* The instance behind a host's component, or NULL when it is none of this library's. An instance of
   another FMU on this glue (same head, see glue_tag) is told so through its own logger; of anything else
   nothing can be read, so nothing is logged. */
static glue_instance *instance_of(fmi2Component c, const char *call) {
    glue_instance *inst = (glue_instance *)c;
    if (inst == NULL || inst->tag.magic != INSTANCE_MAGIC) return NULL;
    if (inst->model != &MODEL) {
        LOG_ERROR(inst, "%s: the component '%s' is an instance of %s (GUID %s), not of this %s (GUID %s); "
                  "call refused", call, inst->name, inst->model->model_identifier, inst->model->guid,
                  MODEL.model_identifier, MODEL.guid);
        return NULL;
    }
    return inst;
}

glue_value *glue_values(glue_instance *inst) { return inst->values; }
void *glue_state(glue_instance *inst) { return inst->state; }
void *glue_scratch(glue_instance *inst) { return inst->scratch; }
const char *glue_resources(const glue_instance *inst) { return inst->resources; }

/* ----- values ----- */

static const char *kind_name(glue_kind kind) {
    static const char *const names[] = {"Real", "Integer", "Boolean", "String"};
    return names[kind];
}

/* ----- instance life ----- */

static void free_instance(glue_instance *inst) {
    if (inst == NULL) return;
    if (inst->scratch && MODEL.release) MODEL.release(inst);
    if (inst->values) glue_free_strings(inst->values);
    free(inst->values);
    free(inst->state);
    free(inst->scratch);
    free(inst->resources);
    free(inst->name);
    *(volatile uint32_t *)&inst->tag.magic = 0;   /* a use after free: more likely refused than obeyed */
    free(inst);
}

static void reset_instance(glue_instance *inst) {
    if (MODEL.release) MODEL.release(inst);
    inst->phase = PHASE_INSTANTIATED;
    inst->init_failed = 0;
    inst->time = 0.0;
    memset(inst->state, 0, MODEL.state_size);
    glue_set_start_values(inst->values);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    glue_instance probe, *inst;
    size_t vr;
    (void)visible;
    if (functions == NULL || functions->logger == NULL || instanceName == NULL) return NULL; /* none to tell */
    /* a stack instance, to log before anything is allocated */
    memset(&probe, 0, sizeof probe);
    probe.name = (char *)instanceName;
    probe.logger = functions->logger;
    probe.environment = functions->componentEnvironment;
    if (fmuType != fmi2CoSimulation) {
        LOG_ERROR(&probe, "fmi2Instantiate: %s is a Co-Simulation FMU only (no Model Exchange)",
                  MODEL.model_identifier);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, MODEL.guid) != 0) {
        LOG_ERROR(&probe, "fmi2Instantiate: GUID %s is not this binary's %s (modelDescription.xml and binary "
                  "from different builds?)", fmuGUID ? fmuGUID : "(null)", MODEL.guid);
        return NULL;
    }
    inst = (glue_instance *)calloc(1, sizeof *inst);
    if (inst == NULL) goto out_of_memory;
    inst->tag.magic = INSTANCE_MAGIC;
    inst->tag.build = glue_build_tag();
    inst->model = &MODEL;
    inst->logger = functions->logger;
    inst->environment = functions->componentEnvironment;
    inst->logging_on = loggingOn != fmi2False;
    inst->name = glue_strdup(instanceName);
    inst->values = (glue_value *)calloc(MODEL.n_variables ? MODEL.n_variables : 1, sizeof *inst->values);
    inst->state = calloc(1, MODEL.state_size ? MODEL.state_size : 1);
    inst->scratch = calloc(1, MODEL.scratch_size ? MODEL.scratch_size : 1);
    if (!inst->name || !inst->values || !inst->state || !inst->scratch) goto out_of_memory;
    reset_instance(inst);
    for (vr = 0; vr < MODEL.n_variables; ++vr)
        if (MODEL.variables[vr].kind == GLUE_STRING && inst->values[vr].s == NULL) goto out_of_memory;
    inst->resources = glue_uri_to_path(fmuResourceLocation);
    if (inst->resources == NULL)
        glue_log(inst, fmi2Warning, "logStatusWarning", "fmi2Instantiate: fmuResourceLocation %s%s%s is no "
                 "local file URI: the FMU's resources cannot be found", fmuResourceLocation ? "'" : "",
                 fmuResourceLocation ? fmuResourceLocation : "(null)", fmuResourceLocation ? "'" : "");
    glue_log(inst, fmi2OK, "logAll", "instantiated, resources in %s", inst->resources ? inst->resources : "-");
    return inst;
out_of_memory:
    LOG_ERROR(&probe, "fmi2Instantiate: out of memory");
    free_instance(inst);
    return NULL;
}

void fmi2FreeInstance(fmi2Component c) { free_instance(instance_of(c, "fmi2FreeInstance")); }

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    glue_instance *inst = instance_of(c, "fmi2SetDebugLogging");
    (void)nCategories; (void)categories;   /* errors and warnings always go out; loggingOn adds the rest */
    if (inst == NULL) return fmi2Error;
    inst->logging_on = loggingOn != fmi2False;
    return fmi2OK;
}

/* A call allowed only in the given phases (bit mask of 1 << phase). */
static int phase_refused(glue_instance *inst, const char *call, unsigned allowed) {
    if (allowed & (1u << inst->phase)) return 0;
    LOG_ERROR(inst, "%s: not allowed in %s", call, GLUE_PHASE_NAMES[inst->phase]);
    return 1;
}

#define ANY_PHASE 0xFu
#define BIT(p) (1u << (p))

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    glue_instance *inst = instance_of(c, "fmi2SetupExperiment");
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (inst == NULL) return fmi2Error;
    if (phase_refused(inst, "fmi2SetupExperiment", BIT(PHASE_INSTANTIATED))) return fmi2Error;
    if (!isfinite(startTime)) {
        LOG_ERROR(inst, "fmi2SetupExperiment: start time %g is not finite", startTime);
        return fmi2Error;
    }
    inst->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    glue_instance *inst = instance_of(c, "fmi2EnterInitializationMode");
    if (inst == NULL) return fmi2Error;
    if (phase_refused(inst, "fmi2EnterInitializationMode", BIT(PHASE_INSTANTIATED))) return fmi2Error;
    inst->phase = PHASE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    glue_instance *inst = instance_of(c, "fmi2ExitInitializationMode");
    char why[512];
    size_t vr;
    int bad = 0;
    if (inst == NULL) return fmi2Error;
    if (phase_refused(inst, "fmi2ExitInitializationMode", BIT(PHASE_INITIALIZATION))) return fmi2Error;
    /* parameters are taken as set and checked here, all of them, so one run names every bad one */
    for (vr = 0; vr < MODEL.n_variables; ++vr) {
        const glue_variable *v = &MODEL.variables[vr];
        if (v->causality == GLUE_PARAMETER && glue_value_refused(v, &inst->values[vr], why, sizeof why)) {
            LOG_ERROR(inst, "fmi2ExitInitializationMode: %s", why);
            bad = 1;
        }
    }
    if (bad || MODEL.initialize(inst) != fmi2OK) {
        inst->init_failed = 1;   /* stays in initialization mode: a host can only reset or free */
        return fmi2Error;
    }
    inst->phase = PHASE_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    glue_instance *inst = instance_of(c, "fmi2Terminate");
    if (inst == NULL) return fmi2Error;
    if (phase_refused(inst, "fmi2Terminate", BIT(PHASE_STEP) | BIT(PHASE_INITIALIZATION))) return fmi2Error;
    inst->phase = PHASE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    glue_instance *inst = instance_of(c, "fmi2Reset");
    if (inst == NULL) return fmi2Error;
    reset_instance(inst);
    return fmi2OK;
}

/* ----- get / set ----- */

/* The variable behind vr if it is of `kind`, else log and NULL. */
static const glue_variable *lookup(glue_instance *inst, const char *call, fmi2ValueReference vr, glue_kind kind) {
    if (vr >= MODEL.n_variables || MODEL.variables[vr].kind != kind) {
        LOG_ERROR(inst, "%s: no %s variable has value reference %u", call, kind_name(kind), (unsigned)vr);
        return NULL;
    }
    return &MODEL.variables[vr];
}

/* May the host set v now? (glue_set_refused) */
static int set_refused(glue_instance *inst, const char *call, const glue_variable *v) {
    char why[256];
    if (!glue_set_refused(v, inst->phase, "fmi2", why, sizeof why)) return 0;
    LOG_ERROR(inst, "%s: %s", call, why);
    return 1;
}

#define CHECK_ARRAYS(inst, call, nvr, vr, value)                                     \
    do {                                                                             \
        if ((inst) == NULL) return fmi2Error;                                        \
        if ((nvr) > 0 && ((vr) == NULL || (value) == NULL)) {                        \
            LOG_ERROR((inst), "%s: null value reference or value array", (call));   \
            return fmi2Error;                                                        \
        }                                                                            \
    } while (0)

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    glue_instance *inst = instance_of(c, "fmi2GetReal");
    size_t k;
    CHECK_ARRAYS(inst, "fmi2GetReal", nvr, vr, value);
    for (k = 0; k < nvr; ++k) {
        if (!lookup(inst, "fmi2GetReal", vr[k], GLUE_REAL)) return fmi2Error;
        value[k] = inst->values[vr[k]].r;
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    glue_instance *inst = instance_of(c, "fmi2GetInteger");
    size_t k;
    CHECK_ARRAYS(inst, "fmi2GetInteger", nvr, vr, value);
    for (k = 0; k < nvr; ++k) {
        if (!lookup(inst, "fmi2GetInteger", vr[k], GLUE_INTEGER)) return fmi2Error;
        value[k] = inst->values[vr[k]].i;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    glue_instance *inst = instance_of(c, "fmi2GetBoolean");
    size_t k;
    CHECK_ARRAYS(inst, "fmi2GetBoolean", nvr, vr, value);
    for (k = 0; k < nvr; ++k) {
        if (!lookup(inst, "fmi2GetBoolean", vr[k], GLUE_BOOLEAN)) return fmi2Error;
        value[k] = inst->values[vr[k]].i ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    glue_instance *inst = instance_of(c, "fmi2GetString");
    size_t k;
    CHECK_ARRAYS(inst, "fmi2GetString", nvr, vr, value);
    for (k = 0; k < nvr; ++k) {
        if (!lookup(inst, "fmi2GetString", vr[k], GLUE_STRING)) return fmi2Error;
        value[k] = inst->values[vr[k]].s;   /* valid until the next set of this variable */
    }
    return fmi2OK;
}

/* Setters check every value of the call first and apply them only if all are accepted. */
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    glue_instance *inst = instance_of(c, "fmi2SetReal");
    char why[512];
    size_t k;
    CHECK_ARRAYS(inst, "fmi2SetReal", nvr, vr, value);
    for (k = 0; k < nvr; ++k) {
        const glue_variable *v = lookup(inst, "fmi2SetReal", vr[k], GLUE_REAL);
        if (v == NULL || set_refused(inst, "fmi2SetReal", v)) return fmi2Error;
        /* an input is checked now (the step must not see it); a parameter at exitInitializationMode */
        if (v->causality == GLUE_INPUT && glue_real_refused(v, value[k], why, sizeof why)) {
            LOG_ERROR(inst, "fmi2SetReal: %s; value refused, '%s' keeps %.17g", why, v->name,
                      inst->values[vr[k]].r);
            return fmi2Error;
        }
    }
    for (k = 0; k < nvr; ++k) inst->values[vr[k]].r = value[k];
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    glue_instance *inst = instance_of(c, "fmi2SetInteger");
    char why[512];
    size_t k;
    CHECK_ARRAYS(inst, "fmi2SetInteger", nvr, vr, value);
    for (k = 0; k < nvr; ++k) {
        const glue_variable *v = lookup(inst, "fmi2SetInteger", vr[k], GLUE_INTEGER);
        if (v == NULL || set_refused(inst, "fmi2SetInteger", v)) return fmi2Error;
        if (v->causality == GLUE_INPUT && glue_integer_refused(v, value[k], why, sizeof why)) {
            LOG_ERROR(inst, "fmi2SetInteger: %s; value refused, '%s' keeps %d", why, v->name,
                      inst->values[vr[k]].i);
            return fmi2Error;
        }
    }
    for (k = 0; k < nvr; ++k) inst->values[vr[k]].i = value[k];
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    glue_instance *inst = instance_of(c, "fmi2SetBoolean");
    size_t k;
    CHECK_ARRAYS(inst, "fmi2SetBoolean", nvr, vr, value);
    for (k = 0; k < nvr; ++k) {
        const glue_variable *v = lookup(inst, "fmi2SetBoolean", vr[k], GLUE_BOOLEAN);
        if (v == NULL || set_refused(inst, "fmi2SetBoolean", v)) return fmi2Error;
    }
    for (k = 0; k < nvr; ++k) inst->values[vr[k]].i = value[k] != fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    glue_instance *inst = instance_of(c, "fmi2SetString");
    size_t k;
    CHECK_ARRAYS(inst, "fmi2SetString", nvr, vr, value);
    for (k = 0; k < nvr; ++k) {
        const glue_variable *v = lookup(inst, "fmi2SetString", vr[k], GLUE_STRING);
        if (v == NULL || set_refused(inst, "fmi2SetString", v)) return fmi2Error;
        if (value[k] == NULL) {
            LOG_ERROR(inst, "fmi2SetString: null string for '%s'; value refused", v->name);
            return fmi2Error;
        }
    }
    for (k = 0; k < nvr; ++k) {
        char *copy = glue_strdup(value[k]);
        if (copy == NULL) {
            LOG_ERROR(inst, "fmi2SetString: out of memory");
            return fmi2Error;
        }
        free(inst->values[vr[k]].s);
        inst->values[vr[k]].s = copy;
    }
    return fmi2OK;
}

/* ----- stepping ----- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    glue_instance *inst = instance_of(c, "fmi2DoStep");
    fmi2Status status;
    char why[256];
    (void)noSetFMUStatePriorToCurrentPoint;
    if (inst == NULL) return fmi2Error;
    if (glue_step_refused(inst->phase, inst->init_failed, currentCommunicationPoint, communicationStepSize,
                          "fmi2", why, sizeof why)) {
        LOG_ERROR(inst, "%s", why);
        return fmi2Error;
    }
    status = MODEL.do_step(inst, currentCommunicationPoint, communicationStepSize);
    if (status == fmi2OK) inst->time = currentCommunicationPoint + communicationStepSize;
    return status;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    glue_instance *inst = instance_of(c, "fmi2CancelStep");
    if (inst == NULL) return fmi2Error;
    LOG_ERROR(inst, "fmi2CancelStep: doStep always completes synchronously; nothing to cancel");
    return fmi2Error;
}

/* The answer for a status that is not available: fmi2Discard, the standard's; a component that is not one
   of ours gets fmi2Error, as in every other call. */
static fmi2Status no_async_status(glue_instance *inst, const char *call) {
    if (inst == NULL) return fmi2Error;
    LOG_ERROR(inst, "%s: no asynchronous doStep, so no such status", call);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    return no_async_status(instance_of(c, "fmi2GetStatus"), "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    glue_instance *inst = instance_of(c, "fmi2GetRealStatus");
    if (inst != NULL && s == fmi2LastSuccessfulTime && value != NULL) {
        *value = inst->time;
        return fmi2OK;
    }
    return no_async_status(inst, "fmi2GetRealStatus");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    return no_async_status(instance_of(c, "fmi2GetIntegerStatus"), "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    glue_instance *inst = instance_of(c, "fmi2GetBooleanStatus");
    if (inst != NULL && s == fmi2Terminated && value != NULL) {
        *value = fmi2False;   /* the FMU never asks to end the simulation */
        return fmi2OK;
    }
    return no_async_status(inst, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    return no_async_status(instance_of(c, "fmi2GetStringStatus"), "fmi2GetStringStatus");
}

static fmi2Status unsupported(fmi2Component c, const char *call, const char *why) {
    glue_instance *inst = instance_of(c, call);
    if (inst != NULL) LOG_ERROR(inst, "%s: not supported (%s)", call, why);
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false");
}

/* ----- FMU state ----- */

static void free_saved(glue_saved *saved) {
    if (saved == NULL) return;
    if (saved->values) glue_free_strings(saved->values);
    free(saved->values);
    free(saved->state);
    *(volatile uint32_t *)&saved->tag.magic = 0;   /* a use after free: more likely refused than obeyed */
    free(saved);
}

static glue_saved *new_saved(const glue_instance *inst) {
    glue_saved *saved = (glue_saved *)calloc(1, sizeof *saved);
    if (saved == NULL) return NULL;
    saved->tag.magic = SAVED_MAGIC;
    saved->tag.build = inst->tag.build;
    saved->values = (glue_value *)calloc(MODEL.n_variables ? MODEL.n_variables : 1, sizeof *saved->values);
    saved->state = malloc(MODEL.state_size ? MODEL.state_size : 1);
    if (!saved->values || !saved->state) { free_saved(saved); return NULL; }
    return saved;
}

/* The saved state behind a host's handle, or NULL (logged) if it is none of this model's and build's: only
   its tag is read, which a state of the other native FMU (same glue) also has. */
static glue_saved *saved_of(glue_instance *inst, const char *call, fmi2FMUstate state) {
    glue_saved *saved = (glue_saved *)state;
    if (saved == NULL || saved->tag.magic != SAVED_MAGIC) {
        LOG_ERROR(inst, "%s: the handle is no FMU state of this %s (GUID %s); call refused", call,
                  MODEL.model_identifier, MODEL.guid);
        return NULL;
    }
    if (saved->tag.build != inst->tag.build) {
        LOG_ERROR(inst, "%s: the FMU state was made by another FMU or another build (its tag %016llx, this %s "
                  "build's %016llx); call refused", call, (unsigned long long)saved->tag.build,
                  MODEL.model_identifier, (unsigned long long)inst->tag.build);
        return NULL;
    }
    return saved;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    glue_instance *inst = instance_of(c, "fmi2GetFMUstate");
    glue_saved *saved;
    if (inst == NULL) return fmi2Error;
    if (FMUstate == NULL) {
        LOG_ERROR(inst, "fmi2GetFMUstate: null state pointer");
        return fmi2Error;
    }
    if (*FMUstate != NULL) {            /* the standard lets a host hand back a state to overwrite */
        saved = saved_of(inst, "fmi2GetFMUstate", *FMUstate);
        if (saved == NULL) return fmi2Error;
        glue_free_strings(saved->values);
    } else {
        saved = new_saved(inst);
        if (saved == NULL) {
            LOG_ERROR(inst, "fmi2GetFMUstate: out of memory");
            return fmi2Error;
        }
    }
    if (!glue_copy_values(saved->values, inst->values)) {
        if (*FMUstate == NULL) free_saved(saved);
        LOG_ERROR(inst, "fmi2GetFMUstate: out of memory");
        return fmi2Error;
    }
    saved->phase = inst->phase;
    saved->init_failed = inst->init_failed;
    saved->time = inst->time;
    memcpy(saved->state, inst->state, MODEL.state_size);
    *FMUstate = saved;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    glue_instance *inst = instance_of(c, "fmi2SetFMUstate");
    glue_saved *saved;
    glue_value *values;
    if (inst == NULL) return fmi2Error;
    saved = saved_of(inst, "fmi2SetFMUstate", FMUstate);
    if (saved == NULL) return fmi2Error;
    values = (glue_value *)calloc(MODEL.n_variables ? MODEL.n_variables : 1, sizeof *values);
    if (values == NULL || !glue_copy_values(values, saved->values)) {   /* copy first: failure changes nothing */
        free(values);
        LOG_ERROR(inst, "fmi2SetFMUstate: out of memory");
        return fmi2Error;
    }
    glue_free_strings(inst->values);
    free(inst->values);
    inst->values = values;
    inst->phase = saved->phase;
    inst->init_failed = saved->init_failed;
    inst->time = saved->time;
    memcpy(inst->state, saved->state, MODEL.state_size);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    glue_instance *inst = instance_of(c, "fmi2FreeFMUstate");
    if (inst == NULL || FMUstate == NULL) return fmi2Error;
    if (*FMUstate == NULL) return fmi2OK;
    if (saved_of(inst, "fmi2FreeFMUstate", *FMUstate) == NULL) return fmi2Error;
    free_saved((glue_saved *)*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

/* Serialized form (native byte order: a state moves between instances of the same build):
   magic[8] | guid length u32 | guid | build tag u64 | the core both glues write alike (glue_put_core: counts,
   phase, flag, time, the values, the model's state bytes). */

static size_t serialize(const glue_saved *saved, unsigned char *out) {
    glue_writer w = {out, 0};
    glue_core core = {saved->phase, saved->init_failed, saved->time, saved->values, saved->state};
    glue_put(&w, SERIAL_MAGIC, sizeof SERIAL_MAGIC);
    glue_put_text(&w, MODEL.guid);
    glue_put(&w, &saved->tag.build, 8);
    glue_put_core(&w, &core);
    return w.n;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    glue_instance *inst = instance_of(c, "fmi2SerializedFMUstateSize");
    glue_saved *saved;
    if (inst == NULL || size == NULL) return fmi2Error;
    saved = saved_of(inst, "fmi2SerializedFMUstateSize", FMUstate);
    if (saved == NULL) return fmi2Error;
    *size = serialize(saved, NULL);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    glue_instance *inst = instance_of(c, "fmi2SerializeFMUstate");
    glue_saved *saved;
    size_t needed;
    if (inst == NULL) return fmi2Error;
    saved = saved_of(inst, "fmi2SerializeFMUstate", FMUstate);
    if (saved == NULL) return fmi2Error;
    needed = serialize(saved, NULL);
    if (serializedState == NULL || size < needed) {
        LOG_ERROR(inst, "fmi2SerializeFMUstate: buffer of %zu bytes, the state needs %zu", size, needed);
        return fmi2Error;
    }
    serialize(saved, (unsigned char *)serializedState);
    return fmi2OK;
}

/* Why a deserialized state is none this build could have made (message into why), or 0. Its values must
   pass the checks they passed on their way in: inputs those of fmi2SetReal / fmi2SetInteger (in any phase),
   parameters those of fmi2ExitInitializationMode once the state is in step mode (before, a host may still
   set anything, and exitInitializationMode checks it then); a Boolean is 0 or 1 as fmi2SetBoolean stores it;
   the time is finite; the model's own bytes pass its state_refused. */
static int restored_refused(const glue_saved *saved, char *why, size_t size) {
    glue_core core = {saved->phase, saved->init_failed, saved->time, saved->values, saved->state};
    return glue_core_refused(&core, why, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    glue_instance *inst = instance_of(c, "fmi2DeSerializeFMUstate");
    glue_reader r;
    glue_saved *saved, *reused = NULL;
    glue_core core;
    char magic[8], why[512];
    uint32_t u;
    uint64_t build;
    size_t guid_length = strlen(MODEL.guid);
    if (inst == NULL) return fmi2Error;
    if (FMUstate == NULL || (serializedState == NULL && size > 0)) {
        LOG_ERROR(inst, "fmi2DeSerializeFMUstate: null argument");
        return fmi2Error;
    }
    /* a host may hand in a state to re-use (fmpy does): it must be ours, and it is overwritten only at the end */
    if (*FMUstate != NULL && (reused = saved_of(inst, "fmi2DeSerializeFMUstate", *FMUstate)) == NULL)
        return fmi2Error;
    r.p = (const unsigned char *)serializedState; r.n = size; r.at = 0; r.bad = 0;
    glue_get(&r, magic, 8);
    glue_get(&r, &u, 4);
    if (r.bad || memcmp(magic, SERIAL_MAGIC, 8) != 0 || u != guid_length || size - r.at < guid_length ||
        memcmp(r.p + r.at, MODEL.guid, guid_length) != 0) {
        LOG_ERROR(inst, "fmi2DeSerializeFMUstate: these %zu bytes are no serialized state of this %s build "
                  "(GUID %s)", size, MODEL.model_identifier, MODEL.guid);
        return fmi2Error;
    }
    r.at += guid_length;
    glue_get(&r, &build, 8);
    if (!r.bad && build != inst->tag.build) {
        LOG_ERROR(inst, "fmi2DeSerializeFMUstate: these %zu bytes are a state of another build of %s with this "
                  "GUID (build tag %016llx, this one's %016llx: other variables or state layout)", size,
                  MODEL.model_identifier, (unsigned long long)build, (unsigned long long)inst->tag.build);
        return fmi2Error;
    }
    saved = new_saved(inst);
    if (saved == NULL) {
        LOG_ERROR(inst, "fmi2DeSerializeFMUstate: out of memory");
        return fmi2Error;
    }
    core.values = saved->values;
    core.state = saved->state;
    glue_get_core(&r, &core);
    if (r.bad || r.at != r.n) {
        free_saved(saved);
        LOG_ERROR(inst, "fmi2DeSerializeFMUstate: damaged or truncated state (%zu bytes)", size);
        return fmi2Error;
    }
    saved->phase = core.phase;
    saved->init_failed = core.init_failed;
    saved->time = core.time;
    if (restored_refused(saved, why, sizeof why)) {
        free_saved(saved);
        LOG_ERROR(inst, "fmi2DeSerializeFMUstate: %s; these %zu bytes are no state this %s could be in "
                  "(forged or damaged), state refused", why, size, MODEL.model_identifier);
        return fmi2Error;
    }
    if (reused != NULL) {   /* the new contents into the host's state; the old ones go with `saved` */
        glue_saved old = *reused;
        *reused = *saved;
        *saved = old;
        free_saved(saved);
        saved = reused;
    }
    *FMUstate = saved;
    return fmi2OK;
}
