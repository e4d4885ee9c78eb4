/* The shared FMI 3.0 Co-Simulation glue (fmi3_glue.c): every fmi3* entry point over the same glue_model the
 * FMI 2.0 glue serves (fmi2_glue.h: variable table, plain-data state, hooks). A model's sources are the same
 * for both versions; a binary links one glue.
 *
 * What FMI 3.0 adds to the model's table: each variable's FMI 3.0 type (the 8080's own widths where the
 * table knows them), generated at build time into fmi3_types.c as glue_fmi3_types[value reference].
 * Values still live in glue_value: Float64 in .r, every integer type in .i (the table's ranges fit an int),
 * Boolean in .i, String in .s.
 *
 * The hooks keep their fmi2Status returns and their "fmi2..." call names in messages: fmi2Status and
 * fmi3Status have the same values for OK..Fatal, and glue_log here names the FMI 3.0 call (a message that
 * starts with "fmi2" is logged with "fmi3").
 * Semantics per call: docs/fmi-behaviour.md ("FMI 3.0 units").
 */
#ifndef FMI3_GLUE_H
#define FMI3_GLUE_H

#include "fmi2_glue.h"
#include "fmi3Functions.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    GLUE3_FLOAT64, GLUE3_INT32, GLUE3_UINT8, GLUE3_UINT16, GLUE3_UINT64, GLUE3_BOOLEAN, GLUE3_STRING
} glue3_type;

/* Generated (fmi3_types.c): the FMI 3.0 type of each variable, indexed by value reference. */
extern const glue3_type glue_fmi3_types[];
extern const size_t glue_fmi3_n_types;

/* An FMI 3.0 array parameter (Float64, fixed) the FMI 2.0 build has no way to declare. Its values live in
 * the glue (part of every FMU state); value reference = the table's rows, then "time", then the arrays in
 * order. After the model's initialize, the glue hands each array the host has set to `apply` (an array never
 * set leaves the model as its scalars made it). */
typedef struct {
    const char *name;
    size_t size;                 /* number of values: the product of the dimensions (row-major) */
    const double *start;
    /* write the values into the model, or log why not (naming the entry) and return fmi2Error */
    fmi2Status (*apply)(glue_instance *inst, const double *values);
} glue3_array;

/* Generated (fmi3_types.c) too; none for a model without arrays. */
extern const glue3_array glue_fmi3_arrays[];
extern const size_t glue_fmi3_n_arrays;

#ifdef __cplusplus
}
#endif
#endif
