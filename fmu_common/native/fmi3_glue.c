/* The FMI 3.0 Co-Simulation entry points of a native FMU, on top of a glue_model (fmi2_glue.h, fmi3_glue.h).
 *
 * The same rules as the FMI 2.0 glue (docs/fmi-behaviour.md, "Native FMUs" and "FMI 3.0 units"):
 * - a call the host may not make now, a wrong value reference or type, or a refused value returns fmi3Error
 *   with a logged message naming the call and the variable; nothing of that call is applied;
 * - errors and warnings always reach the logger (if the host gave one); debug messages only with loggingOn;
 * - nothing ever exits or aborts the host; every allocation is released in fmi3FreeInstance.
 * Co-Simulation only: no event mode, no intermediate update, no early return, no clocks.
 */
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3_glue.h"
#include "glue_values.h"

#define MODEL (glue_model_definition)
/* the independent variable "time" of the model description: the value reference after the table's */
#define TIME_VR (MODEL.n_variables)
#define FIRST_ARRAY_VR (MODEL.n_variables + 1)


struct glue_instance {
    char *name;
    fmi3LogMessageCallback logger;      /* may be NULL: FMI 3.0 lets a host log nothing */
    fmi3InstanceEnvironment environment;
    int logging_on;
    char *resources;        /* the resource folder without its trailing separator, or NULL */
    /* what an FMU state holds: */
    glue_phase phase;
    int init_failed;        /* exitInitializationMode returned fmi3Error: no doStep until reset */
    double time;
    glue_value *values;
    void *state;
    double *arrays;         /* every array's values, one after the other */
    int *array_set;         /* per array: the host set it */
    /* not in an FMU state: */
    void *scratch;
};

/* An FMU state: a copy of the instance's state part. */
typedef struct {
    uint32_t magic;
    const glue_model *model;   /* whose state: the model definition of the binary that made it */
    glue_phase phase;
    int init_failed;
    double time;
    glue_value *values;
    void *state;
    double *arrays;
    int *array_set;
} glue_saved;

#define SAVED_MAGIC 0x46534733u            /* "3GSF": a glue_saved of the FMI 3.0 glue (2.0's is "1GSF") */
/* The serialized form names the FMI version: bytes of the FMI 2.0 glue ("FMI2GLU" and its format digit) are refused. */
static const char SERIAL_MAGIC[8] = {'F', 'M', 'I', '3', 'G', 'L', 'U', '2'};

/* ----- logging ----- */

static fmi3Status fmi3_status(fmi2Status status) {
    switch (status) {
    case fmi2OK: return fmi3OK;
    case fmi2Warning: return fmi3Warning;
    case fmi2Discard: return fmi3Discard;
    case fmi2Error: return fmi3Error;
    default: return fmi3Fatal;
    }
}

void glue_log(glue_instance *inst, fmi2Status status, const char *category, const char *format, ...) {
    char text[1024];
    va_list args;
    if (inst == NULL || inst->logger == NULL) return;
    if (status == fmi2OK && !inst->logging_on) return;   /* debug chatter only on request */
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    /* the models name their calls as FMI 2.0 does (fmi2DoStep ...); this is the FMI 3.0 call */
    if (strncmp(text, "fmi2", 4) == 0) text[3] = '3';
    /* FMI 3.0's message is plain text (no printf format, unlike 2.0's): no '%' escaping */
    inst->logger(inst->environment, fmi3_status(status), category, text);
}

#define LOG_ERROR(inst, ...) glue_log((inst), fmi2Error, "logStatusError", __VA_ARGS__)

glue_value *glue_values(glue_instance *inst) { return inst->values; }
void *glue_state(glue_instance *inst) { return inst->state; }
void *glue_scratch(glue_instance *inst) { return inst->scratch; }
const char *glue_resources(const glue_instance *inst) { return inst->resources; }

/* ----- values ----- */

static const char *type_name(glue3_type type) {
    static const char *const names[] = {"Float64", "Int32", "UInt8", "UInt16", "UInt64", "Boolean", "String"};
    return names[type];
}

/* ----- instance life ----- */

/* ----- arrays ----- */

static size_t arrays_size(void) {
    size_t k, n = 0;
    for (k = 0; k < glue_fmi3_n_arrays; ++k) n += glue_fmi3_arrays[k].size;
    return n;
}

/* The array behind value reference vr (its first value's offset in *offset), or NULL. */
static const glue3_array *array_of(fmi3ValueReference vr, size_t *offset) {
    size_t k, at = 0;
    if (vr < FIRST_ARRAY_VR) return NULL;
    for (k = 0; k < glue_fmi3_n_arrays; ++k) {
        if (vr == FIRST_ARRAY_VR + k) { *offset = at; return &glue_fmi3_arrays[k]; }
        at += glue_fmi3_arrays[k].size;
    }
    return NULL;
}

static void set_array_starts(double *arrays, int *set) {
    size_t k, at = 0;
    for (k = 0; k < glue_fmi3_n_arrays; ++k) {
        memcpy(arrays + at, glue_fmi3_arrays[k].start, glue_fmi3_arrays[k].size * sizeof *arrays);
        at += glue_fmi3_arrays[k].size;
        set[k] = 0;
    }
}

static double *new_arrays(void) { return (double *)malloc((arrays_size() ? arrays_size() : 1) * sizeof(double)); }
static int *new_flags(void) { return (int *)calloc(glue_fmi3_n_arrays ? glue_fmi3_n_arrays : 1, sizeof(int)); }

static void copy_arrays(double *dst, int *dst_set, const double *src, const int *src_set) {
    memcpy(dst, src, arrays_size() * sizeof *dst);
    memcpy(dst_set, src_set, glue_fmi3_n_arrays * sizeof *dst_set);
}

static void free_instance(glue_instance *inst) {
    if (inst == NULL) return;
    if (inst->scratch && MODEL.release) MODEL.release(inst);
    if (inst->values) glue_free_strings(inst->values);
    free(inst->values);
    free(inst->arrays);
    free(inst->array_set);
    free(inst->state);
    free(inst->scratch);
    free(inst->resources);
    free(inst->name);
    free(inst);
}

static void reset_instance(glue_instance *inst) {
    if (MODEL.release) MODEL.release(inst);
    inst->phase = PHASE_INSTANTIATED;
    inst->init_failed = 0;
    inst->time = 0.0;
    memset(inst->state, 0, MODEL.state_size);
    glue_set_start_values(inst->values);
    set_array_starts(inst->arrays, inst->array_set);
}

/* FMI 3.0 passes the resource folder as a path (with a trailing separator), not a URI. */
static char *resource_folder(const char *path) {
    char *copy;
    size_t n;
    if (path == NULL || *path == '\0') return NULL;
    copy = glue_strdup(path);
    if (copy == NULL) return NULL;
    n = strlen(copy);
    while (n > 1 && (copy[n - 1] == '/' || copy[n - 1] == '\\')) copy[--n] = '\0';
    return copy;
}

/* A stack instance, to log before anything is allocated. */
static glue_instance probe_of(fmi3String name, fmi3InstanceEnvironment environment, fmi3LogMessageCallback logger) {
    glue_instance probe;
    memset(&probe, 0, sizeof probe);
    probe.name = (char *)name;
    probe.logger = logger;
    probe.environment = environment;
    return probe;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    glue_instance probe = probe_of(instanceName, instanceEnvironment, logMessage), *inst = NULL;
    size_t vr;
    /* earlyReturnAllowed: a step never returns early, so allowing it changes nothing */
    (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables; (void)intermediateUpdate;
    if (instanceName == NULL) {
        LOG_ERROR(&probe, "fmi3InstantiateCoSimulation: no instance name");
        return NULL;
    }
    if (instantiationToken == NULL || strcmp(instantiationToken, MODEL.guid) != 0) {
        LOG_ERROR(&probe, "fmi3InstantiateCoSimulation: instantiation token %s is not this binary's %s "
                  "(modelDescription.xml and binary from different builds?)",
                  instantiationToken ? instantiationToken : "(null)", MODEL.guid);
        return NULL;
    }
    if (eventModeUsed) {
        LOG_ERROR(&probe, "fmi3InstantiateCoSimulation: %s has no event mode (hasEventMode is false)",
                  MODEL.model_identifier);
        return NULL;
    }
    if (nRequiredIntermediateVariables > 0) {
        LOG_ERROR(&probe, "fmi3InstantiateCoSimulation: %s provides no intermediate update, so no "
                  "intermediate variables (%zu requested)", MODEL.model_identifier, nRequiredIntermediateVariables);
        return NULL;
    }
    if (glue_fmi3_n_types != MODEL.n_variables) {
        LOG_ERROR(&probe, "fmi3InstantiateCoSimulation: the FMI 3.0 type table has %zu rows, the variable "
                  "table %zu (sources from different builds)", glue_fmi3_n_types, MODEL.n_variables);
        return NULL;
    }
    inst = (glue_instance *)calloc(1, sizeof *inst);
    if (inst == NULL) goto out_of_memory;
    inst->logger = logMessage;
    inst->environment = instanceEnvironment;
    inst->logging_on = loggingOn != 0;
    inst->name = glue_strdup(instanceName);
    inst->values = (glue_value *)calloc(MODEL.n_variables ? MODEL.n_variables : 1, sizeof *inst->values);
    inst->state = calloc(1, MODEL.state_size ? MODEL.state_size : 1);
    inst->scratch = calloc(1, MODEL.scratch_size ? MODEL.scratch_size : 1);
    inst->arrays = new_arrays();
    inst->array_set = new_flags();
    if (!inst->name || !inst->values || !inst->state || !inst->scratch || !inst->arrays || !inst->array_set)
        goto out_of_memory;
    reset_instance(inst);
    for (vr = 0; vr < MODEL.n_variables; ++vr)
        if (MODEL.variables[vr].kind == GLUE_STRING && inst->values[vr].s == NULL) goto out_of_memory;
    inst->resources = resource_folder(resourcePath);
    if (inst->resources == NULL)
        glue_log(inst, fmi2Warning, "logStatusWarning", "fmi3InstantiateCoSimulation: no resourcePath: the "
                 "FMU's resources cannot be found");
    glue_log(inst, fmi2OK, "logAll", "instantiated, resources in %s", inst->resources ? inst->resources : "-");
    return inst;
out_of_memory:
    LOG_ERROR(&probe, "fmi3InstantiateCoSimulation: out of memory");
    free_instance(inst);
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    glue_instance probe = probe_of(instanceName, instanceEnvironment, logMessage);
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    LOG_ERROR(&probe, "fmi3InstantiateModelExchange: %s is a Co-Simulation FMU only", MODEL.model_identifier);
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    glue_instance probe = probe_of(instanceName, instanceEnvironment, logMessage);
    (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn; (void)clockUpdate;
    (void)lockPreemption; (void)unlockPreemption;
    LOG_ERROR(&probe, "fmi3InstantiateScheduledExecution: %s is a Co-Simulation FMU only",
              MODEL.model_identifier);
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { free_instance((glue_instance *)instance); }

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    glue_instance *inst = (glue_instance *)instance;
    (void)nCategories; (void)categories;   /* errors and warnings always go out; loggingOn adds the rest */
    if (inst == NULL) return fmi3Error;
    inst->logging_on = loggingOn != 0;
    return fmi3OK;
}

/* A call allowed only in the given phases (bit mask of 1 << phase). */
static int phase_refused(glue_instance *inst, const char *call, unsigned allowed) {
    if (allowed & (1u << inst->phase)) return 0;
    LOG_ERROR(inst, "%s: not allowed in %s", call, GLUE_PHASE_NAMES[inst->phase]);
    return 1;
}

#define BIT(p) (1u << (p))

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    glue_instance *inst = (glue_instance *)instance;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (inst == NULL) return fmi3Error;
    if (phase_refused(inst, "fmi3EnterInitializationMode", BIT(PHASE_INSTANTIATED))) return fmi3Error;
    if (!isfinite(startTime)) {
        LOG_ERROR(inst, "fmi3EnterInitializationMode: start time %g is not finite", startTime);
        return fmi3Error;
    }
    inst->time = startTime;
    inst->phase = PHASE_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    glue_instance *inst = (glue_instance *)instance;
    char why[512];
    size_t vr;
    int bad = 0;
    if (inst == NULL) return fmi3Error;
    if (phase_refused(inst, "fmi3ExitInitializationMode", BIT(PHASE_INITIALIZATION))) return fmi3Error;
    if (inst->init_failed) {
        LOG_ERROR(inst, "fmi3ExitInitializationMode: it failed already; reset or free the instance");
        return fmi3Error;
    }
    /* parameters were taken as given; now each is checked against its row (one message per bad one) */
    for (vr = 0; vr < MODEL.n_variables; ++vr) {
        const glue_variable *v = &MODEL.variables[vr];
        if (v->causality == GLUE_PARAMETER && glue_value_refused(v, &inst->values[vr], why, sizeof why)) {
            LOG_ERROR(inst, "fmi3ExitInitializationMode: %s", why);
            bad = 1;
        }
    }
    if (bad || MODEL.initialize(inst) != fmi2OK) {
        inst->init_failed = 1;   /* stays in initialization mode: a host can only reset or free */
        return fmi3Error;
    }
    {
        size_t k, at = 0;
        for (k = 0; k < glue_fmi3_n_arrays; at += glue_fmi3_arrays[k].size, ++k) {
            if (inst->array_set[k] && glue_fmi3_arrays[k].apply(inst, inst->arrays + at) != fmi2OK) {
                inst->init_failed = 1;
                return fmi3Error;
            }
        }
    }
    inst->phase = PHASE_STEP;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    glue_instance *inst = (glue_instance *)instance;
    if (inst == NULL) return fmi3Error;
    if (phase_refused(inst, "fmi3Terminate", BIT(PHASE_STEP) | BIT(PHASE_INITIALIZATION))) return fmi3Error;
    inst->phase = PHASE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    glue_instance *inst = (glue_instance *)instance;
    if (inst == NULL) return fmi3Error;
    reset_instance(inst);
    return fmi3OK;
}

/* ----- get / set ----- */

/* The variable behind vr if its FMI 3.0 type is `type`, else log and NULL. */
static const glue_variable *lookup(glue_instance *inst, const char *call, fmi3ValueReference vr, glue3_type type) {
    if (vr >= MODEL.n_variables || glue_fmi3_types[vr] != type) {
        LOG_ERROR(inst, "%s: no %s variable has value reference %u", call, type_name(type), (unsigned)vr);
        return NULL;
    }
    return &MODEL.variables[vr];
}

/* May the host set v now? (glue_set_refused) */
static int set_refused(glue_instance *inst, const char *call, const glue_variable *v) {
    char why[256];
    if (!glue_set_refused(v, inst->phase, "fmi3", why, sizeof why)) return 0;
    LOG_ERROR(inst, "%s: %s", call, why);
    return 1;
}

/* Every variable is a scalar: one value per value reference. */
#define CHECK_ARRAYS(inst, call, nvr, vr, values, nvalues)                                           \
    do {                                                                                             \
        if ((inst) == NULL) return fmi3Error;                                                        \
        if ((nvr) > 0 && ((vr) == NULL || (values) == NULL)) {                                       \
            LOG_ERROR((inst), "%s: null value reference or value array", (call));                   \
            return fmi3Error;                                                                        \
        }                                                                                            \
        if ((nvalues) != (nvr)) {                                                                    \
            LOG_ERROR((inst), "%s: %zu values for %zu value references (every variable is a scalar)", \
                      (call), (size_t)(nvalues), (size_t)(nvr));                                     \
            return fmi3Error;                                                                        \
        }                                                                                            \
    } while (0)

/* How many values the Float64 value references take (a scalar one, an array its size); 0 after logging
   when one is no Float64 variable. */
static size_t float64_count(glue_instance *inst, const char *call, const fmi3ValueReference vr[], size_t nvr) {
    size_t k, n = 0, offset;
    for (k = 0; k < nvr; ++k) {
        const glue3_array *array = array_of(vr[k], &offset);
        if (array != NULL) n += array->size;
        else if (vr[k] == TIME_VR || lookup(inst, call, vr[k], GLUE3_FLOAT64)) n += 1;
        else return 0;
    }
    return n;
}

#define CHECK_FLOAT64(inst, call, nvr, vr, values, nValues)                                             \
    do {                                                                                                \
        size_t expected_;                                                                               \
        if ((inst) == NULL) return fmi3Error;                                                           \
        if ((nvr) > 0 && ((vr) == NULL || (values) == NULL)) {                                          \
            LOG_ERROR((inst), "%s: null value reference or value array", (call));                      \
            return fmi3Error;                                                                           \
        }                                                                                               \
        expected_ = float64_count((inst), (call), (vr), (nvr));                                         \
        if (expected_ == 0 && (nvr) > 0) return fmi3Error;                                              \
        if ((nValues) != expected_) {                                                                   \
            LOG_ERROR((inst), "%s: %zu values for value references that take %zu", (call), (size_t)(nValues), \
                      expected_);                                                                       \
            return fmi3Error;                                                                           \
        }                                                                                               \
    } while (0)

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    glue_instance *inst = (glue_instance *)instance;
    size_t k, at = 0, offset;
    CHECK_FLOAT64(inst, "fmi3GetFloat64", nvr, vr, values, nValues);
    for (k = 0; k < nvr; ++k) {
        const glue3_array *array = array_of(vr[k], &offset);
        if (array != NULL) {
            memcpy(values + at, inst->arrays + offset, array->size * sizeof *values);
            at += array->size;
        } else {
            values[at++] = vr[k] == TIME_VR ? inst->time : inst->values[vr[k]].r;
        }
    }
    return fmi3OK;
}

/* Setters check every value of the call first and apply them only if all are accepted. */
fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    glue_instance *inst = (glue_instance *)instance;
    char why[512];
    size_t k, j, at = 0, offset;
    CHECK_FLOAT64(inst, "fmi3SetFloat64", nvr, vr, values, nValues);
    for (k = 0; k < nvr; ++k) {
        const glue3_array *array = array_of(vr[k], &offset);
        const glue_variable *v;
        if (vr[k] == TIME_VR) {
            LOG_ERROR(inst, "fmi3SetFloat64: 'time' is the independent variable; the host sets it by stepping");
            return fmi3Error;
        }
        if (array != NULL) {   /* a fixed parameter: set before the end of initialisation, finite values */
            if (inst->phase == PHASE_STEP || inst->phase == PHASE_TERMINATED) {
                LOG_ERROR(inst, "fmi3SetFloat64: parameter '%s' is fixed: set it before "
                          "fmi3ExitInitializationMode", array->name);
                return fmi3Error;
            }
            for (j = 0; j < array->size; ++j) {
                if (!isfinite(values[at + j])) {
                    LOG_ERROR(inst, "fmi3SetFloat64: parameter '%s': value %zu of %zu (row-major) must be finite, "
                              "got %g; the array is refused and keeps its values", array->name, j + 1, array->size,
                              values[at + j]);
                    return fmi3Error;
                }
            }
            at += array->size;
            continue;
        }
        v = &MODEL.variables[vr[k]];
        if (set_refused(inst, "fmi3SetFloat64", v)) return fmi3Error;
        /* an input is checked now (the step must not see it); a parameter at exitInitializationMode */
        if (v->causality == GLUE_INPUT && glue_real_refused(v, values[at], why, sizeof why)) {
            LOG_ERROR(inst, "fmi3SetFloat64: %s; value refused, '%s' keeps %.17g", why, v->name,
                      inst->values[vr[k]].r);
            return fmi3Error;
        }
        at += 1;
    }
    for (k = at = 0; k < nvr; ++k) {
        const glue3_array *array = array_of(vr[k], &offset);
        if (array != NULL) {
            memcpy(inst->arrays + offset, values + at, array->size * sizeof *values);
            inst->array_set[vr[k] - FIRST_ARRAY_VR] = 1;
            at += array->size;
        } else {
            inst->values[vr[k]].r = values[at++];
        }
    }
    return fmi3OK;
}

/* The integer types: the int each keeps in .i, read out in the type's width and set with its range. */
static long long wide_signed(long long x) { return x; }
static long long wide_unsigned(unsigned long long x) { return x > (unsigned long long)LLONG_MAX ? LLONG_MAX : (long long)x; }

#define INTEGER_ACCESSORS(NAME, CTYPE, TYPE, WIDE)                                                            \
    fmi3Status fmi3Get##NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, CTYPE values[], \
                             size_t nValues) {                                                            \
        glue_instance *inst = (glue_instance *)instance;                                                  \
        size_t k;                                                                                         \
        CHECK_ARRAYS(inst, "fmi3Get" #NAME, nvr, vr, values, nValues);                                     \
        for (k = 0; k < nvr; ++k) {                                                                       \
            if (!lookup(inst, "fmi3Get" #NAME, vr[k], TYPE)) return fmi3Error;                            \
            values[k] = (CTYPE)inst->values[vr[k]].i;                                                     \
        }                                                                                                 \
        return fmi3OK;                                                                                    \
    }                                                                                                     \
    fmi3Status fmi3Set##NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,            \
                             const CTYPE values[], size_t nValues) {                                      \
        glue_instance *inst = (glue_instance *)instance;                                                  \
        char why[512];                                                                                    \
        size_t k;                                                                                         \
        CHECK_ARRAYS(inst, "fmi3Set" #NAME, nvr, vr, values, nValues);                                     \
        for (k = 0; k < nvr; ++k) {                                                                       \
            const glue_variable *v = lookup(inst, "fmi3Set" #NAME, vr[k], TYPE);                          \
            if (v == NULL || set_refused(inst, "fmi3Set" #NAME, v)) return fmi3Error;                     \
            long long x = WIDE(values[k]);                                                                \
            /* every value must fit the int the glue keeps; an input also its min/max, now */            \
            if ((v->causality == GLUE_INPUT || x < INT32_MIN || x > INT32_MAX)                            \
                && glue_integer_refused(v, x, why, sizeof why)) {                                              \
                LOG_ERROR(inst, "fmi3Set" #NAME ": %s; value refused, '%s' keeps %d", why, v->name,       \
                          inst->values[vr[k]].i);                                                         \
                return fmi3Error;                                                                         \
            }                                                                                             \
        }                                                                                                 \
        for (k = 0; k < nvr; ++k) inst->values[vr[k]].i = (int)values[k];                                 \
        return fmi3OK;                                                                                    \
    }

INTEGER_ACCESSORS(Int32, fmi3Int32, GLUE3_INT32, wide_signed)
INTEGER_ACCESSORS(UInt8, fmi3UInt8, GLUE3_UINT8, wide_unsigned)
INTEGER_ACCESSORS(UInt16, fmi3UInt16, GLUE3_UINT16, wide_unsigned)
INTEGER_ACCESSORS(UInt64, fmi3UInt64, GLUE3_UINT64, wide_unsigned)

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues) {
    glue_instance *inst = (glue_instance *)instance;
    size_t k;
    CHECK_ARRAYS(inst, "fmi3GetBoolean", nvr, vr, values, nValues);
    for (k = 0; k < nvr; ++k) {
        if (!lookup(inst, "fmi3GetBoolean", vr[k], GLUE3_BOOLEAN)) return fmi3Error;
        values[k] = inst->values[vr[k]].i != 0;
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues) {
    glue_instance *inst = (glue_instance *)instance;
    size_t k;
    CHECK_ARRAYS(inst, "fmi3SetBoolean", nvr, vr, values, nValues);
    for (k = 0; k < nvr; ++k) {
        const glue_variable *v = lookup(inst, "fmi3SetBoolean", vr[k], GLUE3_BOOLEAN);
        if (v == NULL || set_refused(inst, "fmi3SetBoolean", v)) return fmi3Error;
    }
    for (k = 0; k < nvr; ++k) inst->values[vr[k]].i = values[k] != 0;
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                         size_t nValues) {
    glue_instance *inst = (glue_instance *)instance;
    size_t k;
    CHECK_ARRAYS(inst, "fmi3GetString", nvr, vr, values, nValues);
    for (k = 0; k < nvr; ++k) {
        if (!lookup(inst, "fmi3GetString", vr[k], GLUE3_STRING)) return fmi3Error;
        values[k] = inst->values[vr[k]].s;   /* valid until the next set of this variable */
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[],
                         size_t nValues) {
    glue_instance *inst = (glue_instance *)instance;
    char *copies[64];
    size_t k;
    CHECK_ARRAYS(inst, "fmi3SetString", nvr, vr, values, nValues);
    if (nvr > sizeof copies / sizeof copies[0]) {
        LOG_ERROR(inst, "fmi3SetString: %zu strings in one call; at most %zu", nvr, sizeof copies / sizeof copies[0]);
        return fmi3Error;
    }
    for (k = 0; k < nvr; ++k) {
        const glue_variable *v = lookup(inst, "fmi3SetString", vr[k], GLUE3_STRING);
        if (v == NULL || set_refused(inst, "fmi3SetString", v)) return fmi3Error;
        if (values[k] == NULL) {
            LOG_ERROR(inst, "fmi3SetString: null string for '%s'; value refused", v->name);
            return fmi3Error;
        }
    }
    /* copy all first: out of memory then changes nothing */
    for (k = 0; k < nvr; ++k) {
        copies[k] = glue_strdup(values[k]);
        if (copies[k] == NULL) {
            while (k-- > 0) free(copies[k]);
            LOG_ERROR(inst, "fmi3SetString: out of memory");
            return fmi3Error;
        }
    }
    for (k = 0; k < nvr; ++k) {
        free(inst->values[vr[k]].s);
        inst->values[vr[k]].s = copies[k];
    }
    return fmi3OK;
}

/* Types no variable has: every value reference is refused, with the same message as a wrong type. */
#define NO_SUCH_TYPE(NAME, CTYPE)                                                                         \
    fmi3Status fmi3Get##NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, CTYPE values[], \
                             size_t nValues) {                                                            \
        glue_instance *inst = (glue_instance *)instance;                                                  \
        CHECK_ARRAYS(inst, "fmi3Get" #NAME, nvr, vr, values, nValues);                                     \
        if (nvr == 0) return fmi3OK;                                                                      \
        LOG_ERROR(inst, "fmi3Get" #NAME ": no " #NAME " variable has value reference %u", (unsigned)vr[0]); \
        return fmi3Error;                                                                                 \
    }                                                                                                     \
    fmi3Status fmi3Set##NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,            \
                             const CTYPE values[], size_t nValues) {                                      \
        glue_instance *inst = (glue_instance *)instance;                                                  \
        CHECK_ARRAYS(inst, "fmi3Set" #NAME, nvr, vr, values, nValues);                                     \
        if (nvr == 0) return fmi3OK;                                                                      \
        LOG_ERROR(inst, "fmi3Set" #NAME ": no " #NAME " variable has value reference %u", (unsigned)vr[0]); \
        return fmi3Error;                                                                                 \
    }

NO_SUCH_TYPE(Float32, fmi3Float32)
NO_SUCH_TYPE(Int8, fmi3Int8)
NO_SUCH_TYPE(Int16, fmi3Int16)
NO_SUCH_TYPE(UInt32, fmi3UInt32)
NO_SUCH_TYPE(Int64, fmi3Int64)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues) {
    glue_instance *inst = (glue_instance *)instance;
    (void)valueSizes;
    CHECK_ARRAYS(inst, "fmi3GetBinary", nvr, vr, values, nValues);
    if (nvr == 0) return fmi3OK;
    LOG_ERROR(inst, "fmi3GetBinary: no Binary variable has value reference %u", (unsigned)vr[0]);
    return fmi3Error;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    glue_instance *inst = (glue_instance *)instance;
    (void)valueSizes;
    CHECK_ARRAYS(inst, "fmi3SetBinary", nvr, vr, values, nValues);
    if (nvr == 0) return fmi3OK;
    LOG_ERROR(inst, "fmi3SetBinary: no Binary variable has value reference %u", (unsigned)vr[0]);
    return fmi3Error;
}

/* ----- stepping ----- */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    glue_instance *inst = (glue_instance *)instance;
    fmi2Status status;
    char why[256];
    (void)noSetFMUStatePriorToCurrentPoint;
    if (inst == NULL) return fmi3Error;
    /* no events, never asks to stop, never returns early; the last good time is set below */
    if (eventHandlingNeeded) *eventHandlingNeeded = 0;
    if (terminateSimulation) *terminateSimulation = 0;
    if (earlyReturn) *earlyReturn = 0;
    if (lastSuccessfulTime) *lastSuccessfulTime = inst->time;
    if (glue_step_refused(inst->phase, inst->init_failed, currentCommunicationPoint, communicationStepSize,
                          "fmi3", why, sizeof why)) {
        LOG_ERROR(inst, "%s", why);
        return fmi3Error;
    }
    status = MODEL.do_step(inst, currentCommunicationPoint, communicationStepSize);
    if (status == fmi2OK) {
        inst->time = currentCommunicationPoint + communicationStepSize;
        if (lastSuccessfulTime) *lastSuccessfulTime = inst->time;
    }
    return fmi3_status(status);
}

static fmi3Status unsupported(fmi3Instance instance, const char *call, const char *why) {
    glue_instance *inst = (glue_instance *)instance;
    if (inst != NULL) LOG_ERROR(inst, "%s: not supported (%s)", call, why);
    return fmi3Error;
}

#define CO_SIMULATION_ONLY "a Co-Simulation FMU without event mode"

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterEventMode", CO_SIMULATION_ONLY);
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterStepMode", CO_SIMULATION_ONLY);
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterConfigurationMode", "no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3ExitConfigurationMode", "no structural parameters");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
    (void)vr; (void)nvr; (void)orders; (void)values; (void)nValues;
    return unsupported(instance, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference; (void)nDependencies;
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies", "providesPerElementDependencies is false");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies;
    return unsupported(instance, "fmi3GetVariableDependencies", "providesPerElementDependencies is false");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    return unsupported(instance, "fmi3GetDirectionalDerivative", "providesDirectionalDerivatives is false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    return unsupported(instance, "fmi3GetAdjointDerivative", "providesAdjointDerivatives is false");
}

/* Clocks (no clock variables) */
#define NO_CLOCKS "no clocks"

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    (void)vr; (void)nvr; (void)values;
    return unsupported(instance, "fmi3GetClock", NO_CLOCKS);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    (void)vr; (void)nvr; (void)values;
    return unsupported(instance, "fmi3SetClock", NO_CLOCKS);
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)intervals; (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    return unsupported(instance, "fmi3GetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3GetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[]) {
    (void)vr; (void)nvr; (void)intervals;
    return unsupported(instance, "fmi3SetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3SetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[]) {
    (void)vr; (void)nvr; (void)shifts;
    return unsupported(instance, "fmi3SetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]) {
    (void)vr; (void)nvr; (void)counters; (void)resolutions;
    return unsupported(instance, "fmi3SetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    return unsupported(instance, "fmi3EvaluateDiscreteStates", CO_SIMULATION_ONLY);
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged; (void)nextEventTimeDefined; (void)nextEventTime;
    return unsupported(instance, "fmi3UpdateDiscreteStates", CO_SIMULATION_ONLY);
}

/* Model Exchange and Scheduled Execution: never instantiated, so never called with an instance of ours. */
#define MODEL_EXCHANGE_ONLY "Model Exchange only; this is a Co-Simulation FMU"

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    return unsupported(instance, "fmi3EnterContinuousTimeMode", MODEL_EXCHANGE_ONLY);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return unsupported(instance, "fmi3CompletedIntegratorStep", MODEL_EXCHANGE_ONLY);
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    (void)time;
    return unsupported(instance, "fmi3SetTime", MODEL_EXCHANGE_ONLY);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    (void)continuousStates; (void)nContinuousStates;
    return unsupported(instance, "fmi3SetContinuousStates", MODEL_EXCHANGE_ONLY);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    (void)derivatives; (void)nContinuousStates;
    return unsupported(instance, "fmi3GetContinuousStateDerivatives", MODEL_EXCHANGE_ONLY);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    (void)eventIndicators; (void)nEventIndicators;
    return unsupported(instance, "fmi3GetEventIndicators", MODEL_EXCHANGE_ONLY);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    (void)continuousStates; (void)nContinuousStates;
    return unsupported(instance, "fmi3GetContinuousStates", MODEL_EXCHANGE_ONLY);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) {
    (void)nominals; (void)nContinuousStates;
    return unsupported(instance, "fmi3GetNominalsOfContinuousStates", MODEL_EXCHANGE_ONLY);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    (void)nEventIndicators;
    return unsupported(instance, "fmi3GetNumberOfEventIndicators", MODEL_EXCHANGE_ONLY);
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetNumberOfContinuousStates", MODEL_EXCHANGE_ONLY);
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) {
    (void)clockReference; (void)activationTime;
    return unsupported(instance, "fmi3ActivateModelPartition", "Scheduled Execution only; this is a "
                       "Co-Simulation FMU");
}

/* ----- FMU state ----- */

static void free_saved(glue_saved *saved) {
    if (saved == NULL) return;
    if (saved->values) glue_free_strings(saved->values);
    free(saved->values);
    free(saved->arrays);
    free(saved->array_set);
    free(saved->state);
    free(saved);
}

static glue_saved *new_saved(void) {
    glue_saved *saved = (glue_saved *)calloc(1, sizeof *saved);
    if (saved == NULL) return NULL;
    saved->magic = SAVED_MAGIC;
    saved->model = &MODEL;
    saved->values = (glue_value *)calloc(MODEL.n_variables ? MODEL.n_variables : 1, sizeof *saved->values);
    saved->state = malloc(MODEL.state_size ? MODEL.state_size : 1);
    saved->arrays = new_arrays();
    saved->array_set = new_flags();
    if (!saved->values || !saved->state || !saved->arrays || !saved->array_set) { free_saved(saved); return NULL; }
    return saved;
}

/* The saved state behind a host's handle, or NULL (logged) if it is none of ours. */
static glue_saved *saved_of(glue_instance *inst, const char *call, fmi3FMUState state) {
    glue_saved *saved = (glue_saved *)state;
    if (saved == NULL || saved->magic != SAVED_MAGIC || saved->model != &MODEL) {
        LOG_ERROR(inst, "%s: not an FMI 3.0 FMU state of %s", call, MODEL.model_identifier);
        return NULL;
    }
    return saved;
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    glue_instance *inst = (glue_instance *)instance;
    glue_saved *saved;
    if (inst == NULL) return fmi3Error;
    if (FMUState == NULL) {
        LOG_ERROR(inst, "fmi3GetFMUState: null state pointer");
        return fmi3Error;
    }
    if (*FMUState != NULL) {            /* the standard lets a host hand back a state to overwrite */
        saved = saved_of(inst, "fmi3GetFMUState", *FMUState);
        if (saved == NULL) return fmi3Error;
        glue_free_strings(saved->values);
    } else {
        saved = new_saved();
        if (saved == NULL) {
            LOG_ERROR(inst, "fmi3GetFMUState: out of memory");
            return fmi3Error;
        }
    }
    if (!glue_copy_values(saved->values, inst->values)) {
        if (*FMUState == NULL) free_saved(saved);
        LOG_ERROR(inst, "fmi3GetFMUState: out of memory");
        return fmi3Error;
    }
    saved->phase = inst->phase;
    saved->init_failed = inst->init_failed;
    saved->time = inst->time;
    memcpy(saved->state, inst->state, MODEL.state_size);
    copy_arrays(saved->arrays, saved->array_set, inst->arrays, inst->array_set);
    *FMUState = saved;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    glue_instance *inst = (glue_instance *)instance;
    glue_saved *saved;
    glue_value *values;
    if (inst == NULL) return fmi3Error;
    saved = saved_of(inst, "fmi3SetFMUState", FMUState);
    if (saved == NULL) return fmi3Error;
    values = (glue_value *)calloc(MODEL.n_variables ? MODEL.n_variables : 1, sizeof *values);
    if (values == NULL || !glue_copy_values(values, saved->values)) {   /* copy first: failure changes nothing */
        free(values);
        LOG_ERROR(inst, "fmi3SetFMUState: out of memory");
        return fmi3Error;
    }
    glue_free_strings(inst->values);
    free(inst->values);
    inst->values = values;
    inst->phase = saved->phase;
    inst->init_failed = saved->init_failed;
    inst->time = saved->time;
    memcpy(inst->state, saved->state, MODEL.state_size);
    copy_arrays(inst->arrays, inst->array_set, saved->arrays, saved->array_set);
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    glue_instance *inst = (glue_instance *)instance;
    if (inst == NULL || FMUState == NULL) return fmi3Error;
    if (*FMUState == NULL) return fmi3OK;
    if (saved_of(inst, "fmi3FreeFMUState", *FMUState) == NULL) return fmi3Error;
    free_saved((glue_saved *)*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

/* Serialized form (native byte order: a state moves between instances of the same binary):
   magic[8] "FMI3GLU2" | model identifier length u32 | model identifier | instantiation token length u32 |
   instantiation token | build tag u64 (glue_build_tag) | the core both glues write alike (glue_put_core:
   counts, phase, flag, time, the values, the model's state bytes) | per array: set flag u32, then its values f64. */

static size_t serialize(const glue_saved *saved, unsigned char *out) {
    glue_writer w = {out, 0};
    glue_core core = {saved->phase, saved->init_failed, saved->time, saved->values, saved->state};
    uint32_t u;
    uint64_t build = glue_build_tag();
    size_t k, at;
    glue_put(&w, SERIAL_MAGIC, sizeof SERIAL_MAGIC);
    glue_put_text(&w, MODEL.model_identifier);
    glue_put_text(&w, MODEL.guid);
    glue_put(&w, &build, 8);
    glue_put_core(&w, &core);
    for (k = 0, at = 0; k < glue_fmi3_n_arrays; at += glue_fmi3_arrays[k].size, ++k) {
        u = (uint32_t)saved->array_set[k]; glue_put(&w, &u, 4);
        glue_put(&w, saved->arrays + at, glue_fmi3_arrays[k].size * sizeof(double));
    }
    return w.n;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    glue_instance *inst = (glue_instance *)instance;
    glue_saved *saved;
    if (inst == NULL) return fmi3Error;
    if (size == NULL) {
        LOG_ERROR(inst, "fmi3SerializedFMUStateSize: null size pointer");
        return fmi3Error;
    }
    saved = saved_of(inst, "fmi3SerializedFMUStateSize", FMUState);
    if (saved == NULL) return fmi3Error;
    *size = serialize(saved, NULL);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    glue_instance *inst = (glue_instance *)instance;
    glue_saved *saved;
    size_t needed;
    if (inst == NULL) return fmi3Error;
    saved = saved_of(inst, "fmi3SerializeFMUState", FMUState);
    if (saved == NULL) return fmi3Error;
    needed = serialize(saved, NULL);
    if (serializedState == NULL || size < needed) {
        LOG_ERROR(inst, "fmi3SerializeFMUState: buffer of %zu bytes, the state needs %zu", size, needed);
        return fmi3Error;
    }
    serialize(saved, (unsigned char *)serializedState);
    return fmi3OK;
}

/* Does a length-prefixed text equal `text`? (Consumes it; a mismatch marks the reader bad.) */
static void expect_text(glue_reader *r, const char *text) {
    uint32_t u;
    size_t n = strlen(text);
    glue_get(r, &u, 4);
    if (r->bad || u != n || n > r->n - r->at || memcmp(r->p + r->at, text, n) != 0) { r->bad = 1; return; }
    r->at += n;
}

/* Why a deserialized state is none this binary could have made (message into why), or 0: as in the FMI 2.0
   glue, its values must pass the checks they passed on their way in (inputs always, parameters once the state
   is in step mode), the time be finite, the model's own bytes pass its state_refused; an array the host set
   passed the model's `apply` at exitInitializationMode, so a set array's values must at least be finite. */
static int restored_refused(const glue_saved *saved, char *why, size_t size) {
    glue_core core = {saved->phase, saved->init_failed, saved->time, saved->values, saved->state};
    size_t k, i, at;
    if (glue_core_refused(&core, why, size)) return 1;
    for (k = 0, at = 0; k < glue_fmi3_n_arrays; at += glue_fmi3_arrays[k].size, ++k)
        for (i = 0; i < glue_fmi3_arrays[k].size; ++i)
            if (!isfinite(saved->arrays[at + i])) {
                snprintf(why, size, "array '%s'[%zu] = %g is not finite", glue_fmi3_arrays[k].name, i,
                         saved->arrays[at + i]);
                return 1;
            }
    return 0;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    glue_instance *inst = (glue_instance *)instance;
    glue_reader r;
    glue_saved *saved;
    glue_core core;
    char magic[8], why[512];
    uint32_t u;
    uint64_t build;
    size_t k, at;
    if (inst == NULL) return fmi3Error;
    if (FMUState == NULL || (serializedState == NULL && size > 0)) {
        LOG_ERROR(inst, "fmi3DeserializeFMUState: null argument");
        return fmi3Error;
    }
    r.p = (const unsigned char *)serializedState; r.n = size; r.at = 0; r.bad = 0;
    glue_get(&r, magic, 8);
    if (!r.bad && memcmp(magic, SERIAL_MAGIC, 8) != 0) r.bad = 1;
    expect_text(&r, MODEL.model_identifier);
    expect_text(&r, MODEL.guid);
    if (r.bad) {
        LOG_ERROR(inst, "fmi3DeserializeFMUState: these %zu bytes are no serialized FMI 3.0 state of this %s "
                  "build (instantiation token %s)%s", size, MODEL.model_identifier, MODEL.guid,
                  size >= 8 && memcmp(serializedState, "FMI2GLU", 7) == 0 ? "; they are an FMI 2.0 state" : "");
        return fmi3Error;
    }
    glue_get(&r, &build, 8);
    if (!r.bad && build != glue_build_tag()) {
        LOG_ERROR(inst, "fmi3DeserializeFMUState: these %zu bytes are a state of another build of %s with this "
                  "instantiation token (build tag %016llx, this one's %016llx: other variables or state layout)",
                  size, MODEL.model_identifier, (unsigned long long)build, (unsigned long long)glue_build_tag());
        return fmi3Error;
    }
    saved = new_saved();
    if (saved == NULL) {
        LOG_ERROR(inst, "fmi3DeserializeFMUState: out of memory");
        return fmi3Error;
    }
    core.values = saved->values;
    core.state = saved->state;
    glue_get_core(&r, &core);
    for (k = 0, at = 0; k < glue_fmi3_n_arrays && !r.bad; at += glue_fmi3_arrays[k].size, ++k) {
        glue_get(&r, &u, 4);
        if (u > 1) r.bad = 1;
        saved->array_set[k] = u != 0;
        glue_get(&r, saved->arrays + at, glue_fmi3_arrays[k].size * sizeof(double));
    }
    if (r.bad || r.at != r.n) {
        free_saved(saved);
        LOG_ERROR(inst, "fmi3DeserializeFMUState: damaged or truncated state (%zu bytes)", size);
        return fmi3Error;
    }
    saved->phase = core.phase;
    saved->init_failed = core.init_failed;
    saved->time = core.time;
    if (restored_refused(saved, why, sizeof why)) {
        free_saved(saved);
        LOG_ERROR(inst, "fmi3DeserializeFMUState: %s; these %zu bytes are no state this %s could be in "
                  "(forged or damaged), state refused", why, size, MODEL.model_identifier);
        return fmi3Error;
    }
    *FMUState = saved;
    return fmi3OK;
}
