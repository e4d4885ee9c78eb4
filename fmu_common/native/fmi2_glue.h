/* The shared FMI 2.0 Co-Simulation glue: every fmi2* entry point, written once for the project's native FMUs.
 *
 * A model provides `glue_model_definition` (its variable table, the size of its plain-data state and its
 * hooks: initialize, do_step, an optional release); the glue does the rest: instantiation and freeing,
 * logging, the phase checks of each call, typed get/set with the input checks (finite, min/max), FMU state
 * get/set/serialize, the resource URI.
 * Semantics per call: docs/fmi-behaviour.md ("Native FMUs").
 *
 * The model's state is one block of plain bytes (no pointers): copying it is a complete FMU state. Variable
 * values live in the glue, indexed by value reference (value reference = row of the table).
 */
#ifndef FMI2_GLUE_H
#define FMI2_GLUE_H

#include <stddef.h>
#include "fmi2Functions.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { GLUE_REAL, GLUE_INTEGER, GLUE_BOOLEAN, GLUE_STRING } glue_kind;
typedef enum { GLUE_PARAMETER, GLUE_INPUT, GLUE_OUTPUT } glue_causality;

/* One row of the variable table (generated from the Python table at build time). */
typedef struct {
    const char *name;
    glue_kind kind;
    glue_causality causality;
    double start_real;          /* GLUE_REAL */
    int start_int;              /* GLUE_INTEGER, GLUE_BOOLEAN */
    const char *start_string;   /* GLUE_STRING */
    const char *unit;           /* for messages; NULL or "1": none */
    int has_min, has_max;
    double min, max;            /* REAL / INTEGER bounds; inputs outside are refused, parameters fail init */
    int tunable;                /* GLUE_PARAMETER: may also be set in step mode (variability "tunable") */
} glue_variable;

typedef union {
    double r;
    int i;        /* Integer and Boolean */
    char *s;      /* String: owned by the glue (malloc) */
} glue_value;

typedef struct glue_instance glue_instance;

typedef struct {
    const char *model_identifier;
    const char *guid;
    size_t n_variables;
    const glue_variable *variables;
    size_t state_size;      /* plain bytes saved in FMU states; zeroed at instantiate and reset */
    size_t scratch_size;    /* the model's private work buffer (not part of the FMU state) */
    /* exitInitializationMode, after the glue checked every parameter against its table row: build the state
       from the parameters, or log why not and return fmi2Error. */
    fmi2Status (*initialize)(glue_instance *inst);
    /* doStep (in step mode, t finite, h finite and > 0): advance and write the outputs, or log why not and
       return fmi2Error with the state and the outputs as they were. */
    fmi2Status (*do_step)(glue_instance *inst, double t, double h);
    /* Optional (NULL: none): release what the model keeps outside its plain state (e.g. a cache behind a
       pointer in the scratch buffer); called at fmi2Reset and fmi2FreeInstance, also when never initialised. */
    void (*release)(glue_instance *inst);
    /* Optional (NULL: any bytes will do): why the plain state bytes of a deserialized FMU state cannot be
       this model's (message into why, e.g. a non-finite number), or 0. Values and phase the glue checks. */
    int (*state_refused)(const void *state, char *why, size_t size);
} glue_model;

/* Provided by the model's sources. */
extern const glue_model glue_model_definition;

/* What a model's hooks use. */
glue_value *glue_values(glue_instance *inst);         /* indexed by value reference */
void *glue_state(glue_instance *inst);
void *glue_scratch(glue_instance *inst);
const char *glue_resources(const glue_instance *inst); /* local path of resources/, or NULL */
void glue_log(glue_instance *inst, fmi2Status status, const char *category, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* A malloc'ed copy of s (strdup is POSIX, not C99), or NULL. In fmi2_uri.c. */
char *glue_strdup(const char *s);

/* file: URI -> local path (malloc'ed), or NULL when it is no local file URI. In fmi2_uri.c. */
char *glue_uri_to_path(const char *uri);

#ifdef __cplusplus
}
#endif
#endif
