/* The native FMUs' FMI call sequences, FMU states and the handles and bytes they must refuse, from C:
 *
 *   native_faults_host CONTROLLER_FOLDER PLANT_FOLDER
 *
 * The folders are the unzipped Controller8080.fmu and SubmarinePlant.fmu. tests/test_native_faults.py runs
 * this host on the FMUs build.py makes and, compiled with SANITIZER_FLAGS, on FMUs built with them, where any
 * invalid access, leak or undefined behaviour a call reaches is a sanitizer report.
 * Checked: the phases of each call, state get / set / serialize round trips and their replay, every state call
 * given the other FMU's state and every call given the other FMU's instance (fmi2Error, the owner unharmed),
 * serialized bytes forged (non-finite or out-of-range first input, time, phase, counts, tag, GUID),
 * truncated or with trailing bytes, and every byte of the header and first values flipped (refused, or
 * accepted and then stepped without harm).
 * A check that does not get its status prints "FAIL line N: call"; the last line is "N checks, M failed"; exit 1
 * if any failed. The FMUs' log messages are kept, not printed (a refused call is expected to log one).
 */
#define _DEFAULT_SOURCE   /* realpath */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"   /* fmpy's copy, -I at compile time */
#include "host_model_description.h"

static int checks = 0, failed = 0;
static char last_message[2048];   /* the last message any instance logged */
static int messages = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list args;
    (void)env; (void)name; (void)status; (void)category;
    va_start(args, message);
    vsnprintf(last_message, sizeof last_message, message, args);
    va_end(args);
    ++messages;
}

static void check(int ok, int line, const char *what) {
    ++checks;
    if (!ok) {
        ++failed;
        printf("FAIL line %d: %s (last message: %s)\n", line, what, last_message);
    }
}

#define EXPECT(call, status) check((call) == (status), __LINE__, #call " == " #status)
/* a refused call: fmi2Error and a new log message containing `said` */
#define REFUSED(call, said) do {                                                                           \
        int before_ = messages;                                                                            \
        check((call) == fmi2Error, __LINE__, #call " == fmi2Error");                                        \
        check(messages > before_ && strstr(last_message, said) != NULL, __LINE__, #call " logs '" said "'");  \
    } while (0)

typedef struct {
    const char *model;
    char *guid;
    char uri[4200];
    void *lib;
    double h;                          /* the communication step the defaults take */
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetDebugLoggingTYPE *set_debug_logging;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2GetRealStatusTYPE *get_real_status;
    fmi2GetFMUstateTYPE *get_state;
    fmi2SetFMUstateTYPE *set_state;
    fmi2FreeFMUstateTYPE *free_state;
    fmi2SerializedFMUstateSizeTYPE *state_size;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
} fmu;

static const fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, NULL};

static char *read_guid(const char *folder) { return model_description_attribute(folder, "guid"); }

static void *symbol(void *lib, const char *name) {
    void *f = dlsym(lib, name);
    if (!f) { fprintf(stderr, "no %s\n", name); exit(1); }
    return f;
}

static void load(fmu *f, const char *folder, const char *model) {
    char path[4096];
    memset(f, 0, sizeof *f);
    f->model = model;
    f->h = 0.5;
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", folder, model);
    f->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!f->lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); exit(1); }
    f->guid = read_guid(folder);
    if (!f->guid) { fprintf(stderr, "no guid in %s/modelDescription.xml\n", folder); exit(1); }
    if (realpath(folder, path) == NULL) { fprintf(stderr, "no folder %s\n", folder); exit(1); }
    snprintf(f->uri, sizeof f->uri, "file://%s/resources", path);   /* a URI needs the absolute path */
#define LOAD(field, name) f->field = (name##TYPE *)symbol(f->lib, #name)
    LOAD(instantiate, fmi2Instantiate);
    LOAD(free_instance, fmi2FreeInstance);
    LOAD(set_debug_logging, fmi2SetDebugLogging);
    LOAD(setup, fmi2SetupExperiment);
    LOAD(enter_init, fmi2EnterInitializationMode);
    LOAD(exit_init, fmi2ExitInitializationMode);
    LOAD(terminate, fmi2Terminate);
    LOAD(reset, fmi2Reset);
    LOAD(set_real, fmi2SetReal);
    LOAD(get_real, fmi2GetReal);
    LOAD(do_step, fmi2DoStep);
    LOAD(get_real_status, fmi2GetRealStatus);
    LOAD(get_state, fmi2GetFMUstate);
    LOAD(set_state, fmi2SetFMUstate);
    LOAD(free_state, fmi2FreeFMUstate);
    LOAD(state_size, fmi2SerializedFMUstateSize);
    LOAD(serialize, fmi2SerializeFMUstate);
    LOAD(deserialize, fmi2DeSerializeFMUstate);
#undef LOAD
}

static fmi2Component make(const fmu *f, const char *name) {
    fmi2Component c = f->instantiate(name, fmi2CoSimulation, f->guid, f->uri, &CALLBACKS, fmi2False, fmi2False);
    check(c != NULL, __LINE__, "fmi2Instantiate");
    if (c == NULL) { printf("%d checks, %d failed\n", checks, failed); exit(1); }
    return c;
}

static void start(const fmu *f, fmi2Component c) {
    EXPECT(f->setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK);
    EXPECT(f->enter_init(c), fmi2OK);
    EXPECT(f->exit_init(c), fmi2OK);
}

/* the first value reference: a Real input of both models (depth, stern_plane_order) */
static const fmi2ValueReference FIRST = 0;

/* `n` steps from t; then eight Real variables of both models into out (inputs, and outputs that move) */
static void run(const fmu *f, fmi2Component c, double t, int n, double out[8]) {
    static const fmi2ValueReference outs[8] = {1, 2, 3, 4, 5, 6, 9, 10};
    int k;
    for (k = 0; k < n; ++k) EXPECT(f->do_step(c, t + k * f->h, f->h, fmi2True), fmi2OK);
    EXPECT(f->get_real(c, outs, 8, out), fmi2OK);
}

static fmi2Byte *serialized(const fmu *f, fmi2Component c, fmi2FMUstate s, size_t *size) {
    fmi2Byte *bytes;
    *size = 0;
    EXPECT(f->state_size(c, s, size), fmi2OK);
    bytes = malloc(*size + 4096);   /* room for the trailing-bytes checks */
    if (!bytes) exit(1);
    memset(bytes, 0, *size + 4096);
    EXPECT(f->serialize(c, s, bytes, *size), fmi2OK);
    return bytes;
}

/* ----- the call sequence of one FMU ----- */

static void call_sequence(const fmu *f) {
    fmi2Component c = make(f, "sequence");
    fmi2FMUstate s = NULL, copy = NULL, none = NULL;
    double first[8], again[8], t;
    size_t size;
    fmi2Byte *bytes;
    fmi2Real last = -1.0, nan_input = NAN;
    REFUSED(f->do_step(c, 0.0, f->h, fmi2True), "not allowed in instantiated");
    REFUSED(f->exit_init(c), "not allowed in instantiated");
    EXPECT(f->setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK);
    EXPECT(f->enter_init(c), fmi2OK);
    REFUSED(f->enter_init(c), "not allowed in initialization mode");
    REFUSED(f->setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "not allowed in initialization mode");
    EXPECT(f->exit_init(c), fmi2OK);
    REFUSED(f->exit_init(c), "not allowed in step mode");
    run(f, c, 0.0, 4, first);
    t = 4 * f->h;
    REFUSED(f->do_step(c, t, 0.0, fmi2True), "must be finite and positive");
    REFUSED(f->do_step(c, t, NAN, fmi2True), "must be finite and positive");
    REFUSED(f->do_step(c, NAN, f->h, fmi2True), "is not finite");
    REFUSED(f->set_real(c, &FIRST, 1, &nan_input), "must be finite");
    EXPECT(f->get_real_status(c, fmi2LastSuccessfulTime, &last), fmi2OK);
    check(last == t, __LINE__, "fmi2LastSuccessfulTime is the end of the last step");
    /* a state, replayed: the same steps from it give the same outputs */
    EXPECT(f->get_state(c, &s), fmi2OK);
    run(f, c, t, 3, first);
    EXPECT(f->set_state(c, s), fmi2OK);
    run(f, c, t, 3, again);
    check(memcmp(first, again, sizeof first) == 0, __LINE__, "replay from an FMU state");
    EXPECT(f->get_state(c, &s), fmi2OK);                  /* overwrite in place */
    bytes = serialized(f, c, s, &size);
    EXPECT(f->deserialize(c, bytes, size, &copy), fmi2OK);
    EXPECT(f->deserialize(c, bytes, size, &copy), fmi2OK); /* into the state it made: re-used */
    run(f, c, t + 3 * f->h, 2, first);
    EXPECT(f->set_state(c, copy), fmi2OK);
    run(f, c, t + 3 * f->h, 2, again);
    check(memcmp(first, again, sizeof first) == 0, __LINE__, "replay from a deserialized state");
    EXPECT(f->free_state(c, &s), fmi2OK);
    check(s == NULL, __LINE__, "fmi2FreeFMUstate sets the handle to NULL");
    EXPECT(f->free_state(c, &copy), fmi2OK);
    EXPECT(f->free_state(c, &none), fmi2OK);
    EXPECT(f->serialize(c, NULL, bytes, size), fmi2Error);
    free(bytes);
    EXPECT(f->terminate(c), fmi2OK);
    REFUSED(f->terminate(c), "not allowed in terminated");
    REFUSED(f->do_step(c, 0.0, f->h, fmi2True), "not allowed in terminated");
    REFUSED(f->set_real(c, &FIRST, 1, &last), "cannot be set after fmi2Terminate");
    EXPECT(f->reset(c), fmi2OK);
    start(f, c);
    run(f, c, 0.0, 1, first);
    f->free_instance(c);
}

/* ----- the other FMU's states and instances ----- */

static void foreign_handles(const fmu *a, const fmu *b) {
    fmi2Component ca = make(a, "a"), cb = make(b, "b");
    fmi2FMUstate sb = NULL, kept, none = NULL;
    double out[8], x = 0.0, t;
    size_t size = 0, own_size;
    fmi2Byte *own;
    fmi2FMUstate sa = NULL;
    start(a, ca);
    start(b, cb);
    run(a, ca, 0.0, 2, out);
    run(b, cb, 0.0, 2, out);
    EXPECT(b->get_state(cb, &sb), fmi2OK);
    EXPECT(a->get_state(ca, &sa), fmi2OK);
    own = serialized(a, ca, sa, &own_size);
    kept = sb;
    /* b's state in every state call of a */
    REFUSED(a->set_state(ca, sb), "another FMU or another build");
    REFUSED(a->free_state(ca, &sb), "another FMU or another build");
    check(sb == kept, __LINE__, "a refused fmi2FreeFMUstate leaves the handle");
    REFUSED(a->state_size(ca, sb, &size), "another FMU or another build");
    REFUSED(a->serialize(ca, sb, own, own_size), "another FMU or another build");
    REFUSED(a->get_state(ca, &sb), "another FMU or another build");
    REFUSED(a->deserialize(ca, own, own_size, &sb), "another FMU or another build");
    check(sb == kept, __LINE__, "refused calls leave the handle");
    /* b's instance in every call of a: refused, told through b's logger */
    REFUSED(a->do_step(cb, 1.0, a->h, fmi2True), "is an instance of");
    REFUSED(a->set_real(cb, &FIRST, 1, &x), "is an instance of");
    REFUSED(a->get_real(cb, &FIRST, 1, &x), "is an instance of");
    REFUSED(a->get_state(cb, &none), "is an instance of");
    REFUSED(a->set_state(cb, sa), "is an instance of");
    REFUSED(a->free_state(cb, &sa), "is an instance of");
    REFUSED(a->state_size(cb, sa, &size), "is an instance of");
    REFUSED(a->deserialize(cb, own, own_size, &none), "is an instance of");
    REFUSED(a->reset(cb), "is an instance of");
    REFUSED(a->terminate(cb), "is an instance of");
    REFUSED(a->enter_init(cb), "is an instance of");
    REFUSED(a->setup(cb, fmi2False, 0.0, 0.0, fmi2False, 0.0), "is an instance of");
    REFUSED(a->set_debug_logging(cb, fmi2True, 0, NULL), "is an instance of");
    REFUSED(a->get_real_status(cb, fmi2LastSuccessfulTime, &x), "is an instance of");
    {
        int before = messages;
        a->free_instance(cb);                            /* must not free b's instance */
        check(messages > before && strstr(last_message, "is an instance of"), __LINE__,
              "fmi2FreeInstance of another FMU's instance logs and frees nothing");
    }
    check(none == NULL, __LINE__, "a refused fmi2GetFMUstate leaves the handle");
    /* the owners are unharmed: b steps, takes its state back and frees it; a steps and round-trips */
    t = 2 * b->h;
    run(b, cb, t, 1, out);
    EXPECT(b->set_state(cb, sb), fmi2OK);
    run(b, cb, t, 1, out);
    EXPECT(b->free_state(cb, &sb), fmi2OK);
    run(a, ca, 2 * a->h, 1, out);
    EXPECT(a->deserialize(ca, own, own_size, &sa), fmi2OK);
    EXPECT(a->set_state(ca, sa), fmi2OK);
    EXPECT(a->free_state(ca, &sa), fmi2OK);
    free(own);
    a->free_instance(ca);
    b->free_instance(cb);
}

/* ----- forged, truncated and flipped bytes ----- */

typedef struct { size_t guid, build, n_variables, state_size, phase, init_failed, time, first; } layout;

/* where the header fields sit (the format fmi2_glue.c documents) */
static layout layout_of(const fmi2Byte *bytes) {
    layout l;
    uint32_t guid_length;
    memcpy(&guid_length, bytes + 8, 4);
    l.guid = 12;
    l.build = l.guid + guid_length;
    l.n_variables = l.build + 8;
    l.state_size = l.n_variables + 4;
    l.phase = l.state_size + 8;
    l.init_failed = l.phase + 4;
    l.time = l.init_failed + 4;
    l.first = l.time + 8;
    return l;
}

static void refused_bytes(const fmu *f, fmi2Component c, const fmi2Byte *bytes, size_t size, int line,
                          const char *what) {
    fmi2FMUstate s = NULL;
    fmi2Status status = f->deserialize(c, bytes, size, &s);
    check(status == fmi2Error && s == NULL, line, what);
    if (s) f->free_state(c, &s);
}

static void put_double(fmi2Byte *at, double x) { memcpy(at, &x, 8); }

static void forged_bytes(const fmu *f) {
    fmi2Component c = make(f, "forged");
    fmi2FMUstate s = NULL, good = NULL;
    double out[8], reference[8], t = 2 * f->h;
    size_t size, n, i;
    fmi2Byte *bytes, *work;
    layout l;
    int accepted = 0;
    static const double forged_inputs[] = {NAN, INFINITY, -INFINITY, 1e308, -1e308, 1e9, -1e9};
    start(f, c);
    run(f, c, 0.0, 2, out);
    EXPECT(f->get_state(c, &good), fmi2OK);
    bytes = serialized(f, c, good, &size);
    work = malloc(size + 4096);
    if (!work) exit(1);
    l = layout_of(bytes);
    run(f, c, t, 1, reference);
#define FORGE(edit, what) do { memcpy(work, bytes, size); edit; refused_bytes(f, c, work, size, __LINE__, what); } while (0)
    for (i = 0; i < sizeof forged_inputs / sizeof forged_inputs[0]; ++i) {
        FORGE(put_double(work + l.first, forged_inputs[i]), "the first input forged: non-finite or beyond its limits");
        check(strstr(last_message, "state refused") != NULL, __LINE__, "the message says the state is refused");
    }
    FORGE(put_double(work + l.time, NAN), "time NaN");
    FORGE(work[l.phase] = 7, "phase 7");
    FORGE(work[l.init_failed] = 2, "init_failed 2");
    FORGE(work[l.n_variables] ^= 1, "another number of variables");
    FORGE(work[l.state_size] ^= 1, "another state size");
    FORGE(work[l.build] ^= 1, "another build tag");
    FORGE(work[l.guid + 1] ^= 1, "another GUID");
    FORGE(work[0] = 'X', "another magic");
    /* truncated: every length of the header and the first values, then a stride, then the tail */
    for (n = 0; n < size; ++n)
        if (n < 600 || n + 600 >= size || n % 4099 == 0) refused_bytes(f, c, bytes, n, __LINE__, "truncated state bytes");
    memcpy(work, bytes, size);
    refused_bytes(f, c, work, size + 1, __LINE__, "one trailing byte");
    refused_bytes(f, c, work, size + 4096, __LINE__, "4096 trailing bytes");
    EXPECT(f->serialize(c, good, work, size - 1), fmi2Error);
    EXPECT(f->serialize(c, good, NULL, size), fmi2Error);
    /* every byte of the header and the first values flipped: refused, or a state the instance takes and steps */
    for (i = 0; i < l.first + 200 && i < size; ++i) {
        static const fmi2Byte flips[] = {0xFF, 0x01, 0x80};
        size_t k;
        for (k = 0; k < sizeof flips; ++k) {
            fmi2Status status;
            memcpy(work, bytes, size);
            work[i] ^= flips[k];
            s = NULL;
            status = f->deserialize(c, work, size, &s);
            if (status != fmi2OK) {
                check(status == fmi2Error && s == NULL, __LINE__, "a flipped byte: fmi2Error, no state");
                continue;
            }
            ++accepted;
            EXPECT(f->set_state(c, s), fmi2OK);
            status = f->do_step(c, t, f->h / 50.0, fmi2True);    /* short: a flipped integration_step stays cheap */
            check(status == fmi2OK || status == fmi2Error || status == fmi2Discard, __LINE__, "a step after a flip");
            status = f->do_step(c, t, f->h, fmi2True);
            check(status == fmi2OK || status == fmi2Error || status == fmi2Discard, __LINE__, "a step after a flip");
            EXPECT(f->free_state(c, &s), fmi2OK);
        }
    }
    printf("%s: %d of %d flipped states accepted\n", f->model, accepted, (int)(3 * (l.first + 200)));
#undef FORGE
    /* the good state still works, and the instance with it steps as before */
    EXPECT(f->set_state(c, good), fmi2OK);
    run(f, c, t, 1, out);
    check(memcmp(out, reference, sizeof out) == 0, __LINE__, "the instance unharmed by every refusal");
    EXPECT(f->free_state(c, &good), fmi2OK);
    free(bytes);
    free(work);
    f->free_instance(c);
}

int main(int argc, char **argv) {
    fmu controller, plant;
    if (argc != 3) { fprintf(stderr, "usage: native_faults_host CONTROLLER_FOLDER PLANT_FOLDER\n"); return 2; }
    setvbuf(stdout, NULL, _IOLBF, 0);   /* each FAIL line out before a crash could lose it */
    load(&controller, argv[1], "Controller8080");
    load(&plant, argv[2], "SubmarinePlant");
    call_sequence(&controller);
    call_sequence(&plant);
    foreign_handles(&controller, &plant);
    foreign_handles(&plant, &controller);
    forged_bytes(&controller);
    forged_bytes(&plant);
    free(controller.guid);
    free(plant.guid);
    dlclose(controller.lib);
    dlclose(plant.lib);
    printf("%d checks, %d failed\n", checks, failed);
    return failed ? 1 : 0;
}
