/* The variable-table work both FMI glues share (glue_values.h). */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "glue_values.h"

#define MODEL (glue_model_definition)

const char *glue_causality_name(glue_causality c) {
    static const char *const names[] = {"parameter", "input", "output"};
    return names[c];
}

const char *const GLUE_PHASE_NAMES[] = {"instantiated", "initialization mode", "step mode", "terminated"};

int glue_set_refused(const glue_variable *v, glue_phase phase, const char *api, char *why, size_t size) {
    if (v->causality == GLUE_OUTPUT) {
        snprintf(why, size, "'%s' is an output; the FMU computes it", v->name);
        return 1;
    }
    if (phase == PHASE_TERMINATED) {
        snprintf(why, size, "'%s' cannot be set after %sTerminate", v->name, api);
        return 1;
    }
    if (v->causality == GLUE_PARAMETER && !v->tunable && phase == PHASE_STEP) {
        snprintf(why, size, "parameter '%s' is fixed: set it before %sExitInitializationMode", v->name, api);
        return 1;
    }
    return 0;
}

int glue_step_refused(glue_phase phase, int init_failed, double t, double h, const char *api, char *why,
                      size_t size) {
    if (phase != PHASE_STEP) {
        snprintf(why, size, "%sDoStep at t = %g s: not allowed in %s%s%s%s", api, t, GLUE_PHASE_NAMES[phase],
                 init_failed ? " (" : "", init_failed ? api : "",
                 init_failed ? "ExitInitializationMode failed, see its message)" : "");
        return 1;
    }
    if (!isfinite(h) || h <= 0.0) {
        snprintf(why, size, "%sDoStep at t = %g s: communication step %g s must be finite and positive", api, t, h);
        return 1;
    }
    if (!isfinite(t)) {
        snprintf(why, size, "%sDoStep: communication point %g s is not finite", api, t);
        return 1;
    }
    return 0;
}

static const char *unit_suffix(const glue_variable *v, char *buf, size_t size) {
    if (v->unit == NULL || strcmp(v->unit, "1") == 0) return "";
    snprintf(buf, size, " %s", v->unit);
    return buf;
}

int glue_real_refused(const glue_variable *v, double x, char *why, size_t size) {
    char unit[32];
    const char *u = unit_suffix(v, unit, sizeof unit);
    if (!isfinite(x)) {
        snprintf(why, size, "%s '%s' must be finite, got %g", glue_causality_name(v->causality), v->name, x);
        return 1;
    }
    if (v->has_min && x < v->min) {
        snprintf(why, size, "%s '%s' = %.17g%s is below its minimum %.17g%s", glue_causality_name(v->causality),
                 v->name, x, u, v->min, u);
        return 1;
    }
    if (v->has_max && x > v->max) {
        snprintf(why, size, "%s '%s' = %.17g%s is above its maximum %.17g%s", glue_causality_name(v->causality),
                 v->name, x, u, v->max, u);
        return 1;
    }
    return 0;
}

int glue_integer_refused(const glue_variable *v, long long x, char *why, size_t size) {
    double low = v->has_min ? v->min : (double)INT_MIN, high = v->has_max ? v->max : (double)INT_MAX;
    if (x < (long long)INT_MIN || x > (long long)INT_MAX || (double)x < low || (double)x > high) {
        snprintf(why, size, "%s '%s' = %lld is outside %.0f..%.0f", glue_causality_name(v->causality), v->name, x,
                 low, high);
        return 1;
    }
    return 0;
}

int glue_value_refused(const glue_variable *v, const glue_value *x, char *why, size_t size) {
    return (v->kind == GLUE_REAL && glue_real_refused(v, x->r, why, size)) ||
           (v->kind == GLUE_INTEGER && glue_integer_refused(v, x->i, why, size));
}

int glue_values_refused(const glue_value *values, int parameters_checked, char *why, size_t size) {
    size_t vr;
    for (vr = 0; vr < MODEL.n_variables; ++vr) {
        const glue_variable *v = &MODEL.variables[vr];
        const glue_value *x = &values[vr];
        int checked = v->causality == GLUE_INPUT || (v->causality == GLUE_PARAMETER && parameters_checked);
        if (v->kind == GLUE_BOOLEAN && x->i != 0 && x->i != 1) {
            snprintf(why, size, "%s '%s' = %d is neither 0 (false) nor 1 (true)", glue_causality_name(v->causality),
                     v->name, x->i);
            return 1;
        }
        if (checked && glue_value_refused(v, x, why, size)) return 1;
    }
    return 0;
}

void glue_set_start_values(glue_value *values) {
    size_t vr;
    for (vr = 0; vr < MODEL.n_variables; ++vr) {
        const glue_variable *v = &MODEL.variables[vr];
        glue_value *value = &values[vr];
        switch (v->kind) {
        case GLUE_REAL: value->r = v->start_real; break;
        case GLUE_INTEGER:
        case GLUE_BOOLEAN: value->i = v->start_int; break;
        case GLUE_STRING:
            free(value->s);
            value->s = glue_strdup(v->start_string ? v->start_string : "");
            break;
        }
    }
}

void glue_free_strings(glue_value *values) {
    size_t vr;
    for (vr = 0; vr < MODEL.n_variables; ++vr)
        if (MODEL.variables[vr].kind == GLUE_STRING) { free(values[vr].s); values[vr].s = NULL; }
}

int glue_copy_values(glue_value *dst, const glue_value *src) {
    size_t vr;
    for (vr = 0; vr < MODEL.n_variables; ++vr) {
        if (MODEL.variables[vr].kind == GLUE_STRING) {
            dst[vr].s = glue_strdup(src[vr].s ? src[vr].s : "");
            if (dst[vr].s == NULL) {
                while (vr-- > 0) if (MODEL.variables[vr].kind == GLUE_STRING) free(dst[vr].s);
                return 0;
            }
        } else {
            dst[vr] = src[vr];
        }
    }
    return 1;
}

static uint64_t fnv1a(uint64_t h, const void *data, size_t size) {
    const unsigned char *p = (const unsigned char *)data;
    size_t i;
    for (i = 0; i < size; ++i) h = (h ^ p[i]) * 0x100000001B3ull;
    return h;
}

uint64_t glue_build_tag(void) {
    uint64_t h = 0xCBF29CE484222325ull, size = MODEL.state_size, n = MODEL.n_variables;
    size_t vr;
    h = fnv1a(h, MODEL.model_identifier, strlen(MODEL.model_identifier) + 1);
    h = fnv1a(h, MODEL.guid, strlen(MODEL.guid) + 1);
    h = fnv1a(h, &size, sizeof size);
    h = fnv1a(h, &n, sizeof n);
    for (vr = 0; vr < MODEL.n_variables; ++vr) {
        const glue_variable *v = &MODEL.variables[vr];
        uint32_t kind = (uint32_t)v->kind, causality = (uint32_t)v->causality;
        h = fnv1a(h, v->name, strlen(v->name) + 1);
        h = fnv1a(h, &kind, sizeof kind);
        h = fnv1a(h, &causality, sizeof causality);
    }
    return h;
}

void glue_put(glue_writer *w, const void *data, size_t size) {
    if (w->p) memcpy(w->p + w->n, data, size);
    w->n += size;
}

void glue_put_text(glue_writer *w, const char *text) {
    uint32_t u = (uint32_t)strlen(text);
    glue_put(w, &u, 4);
    glue_put(w, text, u);
}

void glue_put_values(glue_writer *w, const glue_value *values) {
    size_t vr;
    for (vr = 0; vr < MODEL.n_variables; ++vr) {
        const glue_value *v = &values[vr];
        int32_t i;
        switch (MODEL.variables[vr].kind) {
        case GLUE_REAL: glue_put(w, &v->r, 8); break;
        case GLUE_INTEGER:
        case GLUE_BOOLEAN: i = v->i; glue_put(w, &i, 4); break;
        case GLUE_STRING: glue_put_text(w, v->s); break;
        }
    }
}

void glue_get(glue_reader *r, void *out, size_t size) {
    if (r->bad || size > r->n - r->at) { r->bad = 1; memset(out, 0, size); return; }
    memcpy(out, r->p + r->at, size);
    r->at += size;
}

void glue_get_values(glue_reader *r, glue_value *values) {
    size_t vr;
    uint32_t u;
    for (vr = 0; vr < MODEL.n_variables && !r->bad; ++vr) {
        glue_value *v = &values[vr];
        int32_t i;
        switch (MODEL.variables[vr].kind) {
        case GLUE_REAL: glue_get(r, &v->r, 8); break;
        case GLUE_INTEGER:
        case GLUE_BOOLEAN: glue_get(r, &i, 4); v->i = i; break;
        case GLUE_STRING:
            glue_get(r, &u, 4);
            if (r->bad || u > r->n - r->at) { r->bad = 1; break; }
            v->s = (char *)malloc((size_t)u + 1);
            if (v->s == NULL) { r->bad = 1; break; }
            memcpy(v->s, r->p + r->at, u);
            v->s[u] = '\0';
            r->at += u;
            break;
        }
    }
}

void glue_put_core(glue_writer *w, const glue_core *core) {
    uint32_t u = (uint32_t)MODEL.n_variables;
    uint64_t size = MODEL.state_size;
    glue_put(w, &u, 4);
    glue_put(w, &size, 8);
    u = (uint32_t)core->phase; glue_put(w, &u, 4);
    u = (uint32_t)core->init_failed; glue_put(w, &u, 4);
    glue_put(w, &core->time, 8);
    glue_put_values(w, core->values);
    glue_put(w, core->state, MODEL.state_size);
}

void glue_get_core(glue_reader *r, glue_core *core) {
    uint32_t n, phase, failed;
    uint64_t state_size;
    glue_get(r, &n, 4);
    glue_get(r, &state_size, 8);
    glue_get(r, &phase, 4);
    glue_get(r, &failed, 4);
    glue_get(r, &core->time, 8);
    if (n != MODEL.n_variables || state_size != MODEL.state_size || phase > PHASE_TERMINATED || failed > 1)
        r->bad = 1;
    if (r->bad) return;
    core->phase = (glue_phase)phase;
    core->init_failed = (int)failed;
    glue_get_values(r, core->values);
    glue_get(r, core->state, MODEL.state_size);
}

int glue_core_refused(const glue_core *core, char *why, size_t size) {
    if (!isfinite(core->time)) {
        snprintf(why, size, "its time %g is not finite", core->time);
        return 1;
    }
    return glue_values_refused(core->values, core->phase == PHASE_STEP, why, size) ||
           (MODEL.state_refused != NULL && MODEL.state_refused(core->state, why, size));
}
