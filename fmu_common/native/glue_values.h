/* What both FMI glues (fmi2_glue.c, fmi3_glue.c) do alike with a model's variable table, written once: the
 * start values, the checks a value passes on its way in, copies of the values, the build tag an FMU state
 * carries, and the serialized form of the values. Internal to the glues; a model's sources need only
 * fmi2_glue.h.
 */
#ifndef GLUE_VALUES_H
#define GLUE_VALUES_H

#include <stddef.h>
#include <stdint.h>
#include "fmi2_glue.h"

#ifdef __cplusplus
extern "C" {
#endif

const char *glue_causality_name(glue_causality c);

/* Where an instance is in the FMI state machine (the same four phases in FMI 2.0 and 3.0 Co-Simulation),
   and their names for messages. */
typedef enum { PHASE_INSTANTIATED, PHASE_INITIALIZATION, PHASE_STEP, PHASE_TERMINATED } glue_phase;
extern const char *const GLUE_PHASE_NAMES[];

/* Why the host may not set v in `phase` (message into why, naming the variable), or 0: inputs and tunable
   parameters always (before terminate), fixed parameters only before the end of initialisation, outputs
   never. `api` ("fmi2", "fmi3") names the calls the message points to. */
int glue_set_refused(const glue_variable *v, glue_phase phase, const char *api, char *why, size_t size);

/* Why doStep(t, h) may not run (the whole message into why, naming the call), or 0: only in step mode, with a
   finite positive step from a finite communication point. */
int glue_step_refused(glue_phase phase, int init_failed, double t, double h, const char *api, char *why,
                      size_t size);

/* Why a value is refused for variable v (message into why, naming the variable), or 0 when it is acceptable:
   a Real must be finite and within the row's bounds; an integer (of any FMI width) within the row's bounds
   and an int's range (the glue keeps every integer in an int). */
int glue_real_refused(const glue_variable *v, double x, char *why, size_t size);
int glue_integer_refused(const glue_variable *v, long long x, char *why, size_t size);
int glue_value_refused(const glue_variable *v, const glue_value *x, char *why, size_t size);   /* by v's kind */

/* Why the values of a deserialized FMU state are none the glue could hold (message into why), or 0: every
   Boolean is 0 or 1; inputs pass the set checks above, and so do parameters when `parameters_checked`
   (once a state is past exitInitializationMode, which checked them). */
int glue_values_refused(const glue_value *values, int parameters_checked, char *why, size_t size);

void glue_set_start_values(glue_value *values);   /* strings: the old ones freed, the start ones copied */
void glue_free_strings(glue_value *values);
/* Copy values (strings duplicated); 0 when out of memory (dst then holds no new strings). */
int glue_copy_values(glue_value *dst, const glue_value *src);

/* A 64-bit FNV-1a digest of what a state's layout and meaning rest on: the model, its GUID (instantiation
   token), its variable table (names, kinds, causalities) and the size of its plain state. A state of another
   model or of another build of this one (other GUID, other table) has another tag. */
uint64_t glue_build_tag(void);

/* Serialized values: Real f64, Integer/Boolean i32, String u32 length + bytes, in value-reference order (native
   byte order: a state moves between instances of the same build). */
typedef struct { unsigned char *p; size_t n; } glue_writer;      /* p NULL: only counts n */
void glue_put(glue_writer *w, const void *data, size_t size);
void glue_put_text(glue_writer *w, const char *text);            /* u32 length + bytes */
void glue_put_values(glue_writer *w, const glue_value *values);

typedef struct { const unsigned char *p; size_t n, at; int bad; } glue_reader;   /* bad: ran short or malformed */
void glue_get(glue_reader *r, void *out, size_t size);
void glue_get_values(glue_reader *r, glue_value *values);        /* strings malloc'ed into values */

/* What both glues' serialized states carry alike after their own heads (magic, model, build tag):
   n_variables u32 | state_size u64 | phase u32 | init_failed u32 | time f64 | the values | the model's state
   bytes. glue_get_core marks the reader bad when the counts are not this build's or the phase or flag is none
   a glue writes (values and state are then left unread). */
typedef struct {
    glue_phase phase;
    int init_failed;
    double time;
    glue_value *values;   /* n_variables of them */
    void *state;          /* MODEL.state_size bytes */
} glue_core;
void glue_put_core(glue_writer *w, const glue_core *core);
void glue_get_core(glue_reader *r, glue_core *core);

/* Why a deserialized core is none the glue could have made (message into why), or 0: its time is finite,
   its values pass glue_values_refused (parameters too once it is in step mode), the model's bytes pass the
   model's state_refused. */
int glue_core_refused(const glue_core *core, char *why, size_t size);

#ifdef __cplusplus
}
#endif
#endif
