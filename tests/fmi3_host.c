/* A minimal FMI 3.0 host with no Python, in two modes.
 *
 *   fmi3_host BINARY TOKEN RESOURCES STEP STEPS INPUT_VR PARAMETER_VR [ARRAY_VR ARRAY_SIZE]
 *   fmi3_host pair PLANT_FOLDER CONTROLLER_FOLDER [STEPS]
 *
 * The first, for valgrind: one native FMI 3.0 unit run on its start values, the refused calls, a state round
 * trip, and an instance whose initialisation fails. INPUT_VR: a Float64 input (set to NaN: refused);
 * PARAMETER_VR: a Float64 parameter with a minimum (set to NaN: exitInitializationMode refuses it); ARRAY_VR:
 * a Float64 array parameter, read and set back before initialisation (so the model takes it).
 * tests/test_fmi3.py passes them from the model description.
 *
 * "pair": the FMI 3.0 twin of tests/native_pair_host.c, the thesis 60 ft depth change with the unzipped
 * fmus/fmi3/SubmarinePlant.fmu and Controller8080.fmu (Jacobi ordering, the same constants, the same output:
 * "t depth" per communication point, %.17g), so its lines compare with the FMI 2.0 pair's bit for bit.
 *
 * Portable as native_pair_host.c (tests/test_platforms.py cross-compiles it with mingw-w64 for Wine and for
 * aarch64 for qemu-user): LoadLibrary for dlopen, binaries/PLATFORM/MODEL.dll (.so), PLATFORM this
 * machine's FMI 3.0 tuple unless -DFMU_PLATFORM="..." says another. Exit status 1 on any unexpected status.
 */
#ifdef _WIN32
#define __USE_MINGW_ANSI_STDIO 1   /* C99 printf: %.17g exact, as glibc's (the output is compared bit for bit) */
#include <stdio.h>
#include <windows.h>
typedef HMODULE library;
static library library_open(const char *path) { return LoadLibraryA(path); }
static void *library_symbol(library lib, const char *name) { return (void *)GetProcAddress(lib, name); }
static void library_close(library lib) { FreeLibrary(lib); }
static const char *library_error(void) { static char text[32]; sprintf(text, "error %lu", GetLastError()); return text; }
#define LIBRARY_SUFFIX ".dll"
#define PATH_SEPARATOR '\\'
#ifndef FMU_PLATFORM
#define FMU_PLATFORM "x86_64-windows"
#endif
#else
#include <dlfcn.h>
typedef void *library;
static library library_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *library_symbol(library lib, const char *name) { return dlsym(lib, name); }
static void library_close(library lib) { dlclose(lib); }
static const char *library_error(void) { return dlerror(); }
#define LIBRARY_SUFFIX ".so"
#define PATH_SEPARATOR '/'
#ifndef FMU_PLATFORM
#ifdef __aarch64__
#define FMU_PLATFORM "aarch64-linux"
#else
#define FMU_PLATFORM "x86_64-linux"
#endif
#endif
#endif
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3FunctionTypes.h"   /* fmpy's copy, -I at compile time */
#include "host_model_description.h"

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    fprintf(stderr, "[status %d %s] %s\n", (int)status, category, message);
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)library_symbol(lib, #name); if (!name) { fprintf(stderr, "no %s\n", #name); return 1; }
#define EXPECT(call, status) do { if ((call) != (status)) { fprintf(stderr, "%s: unexpected status\n", #call); failures++; } } while (0)

static int run_pair(int argc, char **argv);

int main(int argc, char **argv) {
    const char *token, *resources;
    double step;
    int steps, k, failures = 0;
    fmi3ValueReference input, parameter, array = 0;
    size_t array_size = 0;
    library lib;
    if (argc > 1 && strcmp(argv[1], "pair") == 0) return run_pair(argc, argv);
    if (argc < 8) {
        fprintf(stderr, "usage: fmi3_host BINARY TOKEN RESOURCES STEP STEPS INPUT_VR PARAMETER_VR\n");
        return 2;
    }
    token = argv[2];
    resources = argv[3];
    step = atof(argv[4]);
    steps = atoi(argv[5]);
    input = (fmi3ValueReference)atoi(argv[6]);
    parameter = (fmi3ValueReference)atoi(argv[7]);
    if (argc > 9) {
        array = (fmi3ValueReference)atoi(argv[8]);
        array_size = (size_t)atol(argv[9]);
    }
    lib = library_open(argv[1]);
    if (!lib) { fprintf(stderr, "cannot load %s: %s\n", argv[1], library_error()); return 1; }
    {
        LOAD(fmi3InstantiateCoSimulation) LOAD(fmi3FreeInstance) LOAD(fmi3EnterInitializationMode)
        LOAD(fmi3ExitInitializationMode) LOAD(fmi3SetFloat64) LOAD(fmi3GetFloat64) LOAD(fmi3DoStep)
        LOAD(fmi3Terminate) LOAD(fmi3GetFMUState) LOAD(fmi3SetFMUState) LOAD(fmi3FreeFMUState)
        LOAD(fmi3SerializedFMUStateSize) LOAD(fmi3SerializeFMUState) LOAD(fmi3DeserializeFMUState)
        LOAD(fmi3Reset)
        fmi3Boolean event = 0, stop = 0, early = 0;
        fmi3Float64 last = 0.0, value = 0.0, nan_value = NAN;
        fmi3FMUState state = NULL, copy = NULL;
        size_t size = 0;
        fmi3Byte *bytes;
        fmi3Instance c = fmi3InstantiateCoSimulation("host", token, resources, 0, 0, 0, 0, NULL, 0, NULL, logger,
                                                     NULL);
        if (!c) { fprintf(stderr, "fmi3InstantiateCoSimulation failed\n"); return 1; }
        if (array_size > 0) {
            fmi3Float64 *table = malloc(array_size * sizeof *table);
            EXPECT(fmi3GetFloat64(c, &array, 1, table, array_size), fmi3OK);
            EXPECT(fmi3SetFloat64(c, &array, 1, table, array_size - 1), fmi3Error);
            EXPECT(fmi3SetFloat64(c, &array, 1, table, array_size), fmi3OK);
            free(table);
        }
        EXPECT(fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
        EXPECT(fmi3ExitInitializationMode(c), fmi3OK);
        for (k = 0; k < steps; ++k) {
            EXPECT(fmi3DoStep(c, step * k, step, 1, &event, &stop, &early, &last), fmi3OK);
            EXPECT(fmi3GetFloat64(c, &input, 1, &value, 1), fmi3OK);
        }
        EXPECT(fmi3SetFloat64(c, &input, 1, &nan_value, 1), fmi3Error);
        EXPECT(fmi3DoStep(c, step * steps, -step, 1, &event, &stop, &early, &last), fmi3Error);
        EXPECT(fmi3GetFMUState(c, &state), fmi3OK);
        EXPECT(fmi3GetFMUState(c, &state), fmi3OK);   /* overwrite in place */
        EXPECT(fmi3SerializedFMUStateSize(c, state, &size), fmi3OK);
        bytes = malloc(size);
        EXPECT(fmi3SerializeFMUState(c, state, bytes, size), fmi3OK);
        EXPECT(fmi3DeserializeFMUState(c, bytes, size - 1, &copy), fmi3Error);
        EXPECT(fmi3DeserializeFMUState(c, bytes, size, &copy), fmi3OK);
        EXPECT(fmi3DoStep(c, step * steps, step, 1, &event, &stop, &early, &last), fmi3OK);
        EXPECT(fmi3SetFMUState(c, copy), fmi3OK);
        EXPECT(fmi3FreeFMUState(c, &state), fmi3OK);
        EXPECT(fmi3FreeFMUState(c, &copy), fmi3OK);
        free(bytes);
        EXPECT(fmi3Terminate(c), fmi3OK);
        EXPECT(fmi3Reset(c), fmi3OK);
        fmi3FreeInstance(c);
        /* an instance that fails its initialisation is freed as cleanly */
        c = fmi3InstantiateCoSimulation("bad", token, resources, 0, 0, 0, 0, NULL, 0, NULL, logger, NULL);
        if (!c) { fprintf(stderr, "second fmi3InstantiateCoSimulation failed\n"); return 1; }
        EXPECT(fmi3SetFloat64(c, &parameter, 1, &nan_value, 1), fmi3OK);   /* checked at exit */
        EXPECT(fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
        EXPECT(fmi3ExitInitializationMode(c), fmi3Error);
        fmi3FreeInstance(c);
        /* event mode is refused at instantiation */
        c = fmi3InstantiateCoSimulation("events", token, resources, 0, 0, 1, 0, NULL, 0, NULL, logger, NULL);
        if (c) { fprintf(stderr, "eventModeUsed accepted\n"); failures++; fmi3FreeInstance(c); }
    }
    library_close(lib);
    return failures ? 1 : 0;
}

/* --- pair mode ------------------------------------------------------------------------------------------ */

/* value references (value reference = row of plant_fmu/variables.py, controller_fmu/variables.py, as in 2.0) */
enum { P_STERN_PLANE_ORDER = 0, P_BOW_PLANE_ORDER = 1, P_RUDDER_ORDER = 2, P_COMMAND_SPEED = 3, P_DEPTH = 4,
       P_SPEED = 6, P_INITIAL_DEPTH = 23, P_INITIAL_SPEED = 24, P_PLANE_LIMITS = 26, P_MEASURED_DEPTH = 40,
       P_MEASURED_PITCH = 41 };
enum { C_DEPTH = 0, C_PITCH = 1, C_SPEED = 2, C_ORDERED_DEPTH = 3, C_ORDERED_PITCH = 4, C_C1 = 5, C_C2 = 6,
       C_IW1 = 7, C_IW2 = 8, C_STERN_PLANE_ORDER = 9, C_BOW_PLANE_ORDER = 10, C_ERROR_LIMITER = 22,
       C_SAMPLE_PERIOD = 24 };

/* the scenario, as in tests/native_pair_host.c (which the tests check against the scenario) */
#define H 0.5
#define N_STEPS 800
#define INITIAL_DEPTH 30.48
#define SPEED 7.723632
#define NEW_DEPTH 48.768
#define CHANGE_STEP 200

static int pair_failures = 0;

typedef struct {
    library lib;
    fmi3InstantiateCoSimulationTYPE *instantiate;
    fmi3FreeInstanceTYPE *free_instance;
    fmi3EnterInitializationModeTYPE *enter_init;
    fmi3ExitInitializationModeTYPE *exit_init;
    fmi3SetFloat64TYPE *set_float64;
    fmi3GetFloat64TYPE *get_float64;
    fmi3SetInt32TYPE *set_int32;
    fmi3SetBooleanTYPE *set_boolean;
    fmi3DoStepTYPE *do_step;
    fmi3TerminateTYPE *terminate;
    fmi3Instance c;
} unit3;

static void *pair_symbol(library lib, const char *name) {
    void *f = library_symbol(lib, name);
    if (!f) { fprintf(stderr, "no %s\n", name); exit(1); }
    return f;
}

/* folder/modelDescription.xml's instantiationToken (malloc'ed), or NULL */
static char *read_token(const char *folder) { return model_description_attribute(folder, "instantiationToken"); }

/* load folder/binaries/FMU_PLATFORM/MODEL.so (.dll) and instantiate it, resources folder/resources/ */
static void load3(unit3 *u, const char *folder, const char *model) {
    char path[4096], resources[4200], *token, *c;
    snprintf(path, sizeof path, "%s/binaries/%s/%s%s", folder, FMU_PLATFORM, model, LIBRARY_SUFFIX);
    u->lib = library_open(path);
    if (!u->lib) { fprintf(stderr, "cannot load %s: %s\n", path, library_error()); exit(1); }
    u->instantiate = (fmi3InstantiateCoSimulationTYPE *)pair_symbol(u->lib, "fmi3InstantiateCoSimulation");
    u->free_instance = (fmi3FreeInstanceTYPE *)pair_symbol(u->lib, "fmi3FreeInstance");
    u->enter_init = (fmi3EnterInitializationModeTYPE *)pair_symbol(u->lib, "fmi3EnterInitializationMode");
    u->exit_init = (fmi3ExitInitializationModeTYPE *)pair_symbol(u->lib, "fmi3ExitInitializationMode");
    u->set_float64 = (fmi3SetFloat64TYPE *)pair_symbol(u->lib, "fmi3SetFloat64");
    u->get_float64 = (fmi3GetFloat64TYPE *)pair_symbol(u->lib, "fmi3GetFloat64");
    u->set_int32 = (fmi3SetInt32TYPE *)pair_symbol(u->lib, "fmi3SetInt32");
    u->set_boolean = (fmi3SetBooleanTYPE *)pair_symbol(u->lib, "fmi3SetBoolean");
    u->do_step = (fmi3DoStepTYPE *)pair_symbol(u->lib, "fmi3DoStep");
    u->terminate = (fmi3TerminateTYPE *)pair_symbol(u->lib, "fmi3Terminate");
    token = read_token(folder);
    if (!token) { fprintf(stderr, "no instantiationToken in %s/modelDescription.xml\n", folder); exit(1); }
    snprintf(resources, sizeof resources, "%s/resources/", folder);
    for (c = resources; *c; ++c)
        if (*c == '/' || *c == '\\') *c = PATH_SEPARATOR;
    u->c = u->instantiate(model, token, resources, 0, 0, 0, 0, NULL, 0, NULL, logger, NULL);
    free(token);
    if (!u->c) { fprintf(stderr, "fmi3InstantiateCoSimulation of %s failed\n", model); exit(1); }
}

#define PAIR_OK(call) do { if ((call) != fmi3OK) { fprintf(stderr, "%s: not fmi3OK\n", #call); pair_failures++; } } while (0)

static void set_float64(unit3 *u, fmi3ValueReference vr, double x) { PAIR_OK(u->set_float64(u->c, &vr, 1, &x, 1)); }
static void set_int32(unit3 *u, fmi3ValueReference vr, int x) {
    fmi3Int32 v = x;
    PAIR_OK(u->set_int32(u->c, &vr, 1, &v, 1));
}
static void set_boolean(unit3 *u, fmi3ValueReference vr, int x) {
    fmi3Boolean b = x ? fmi3True : fmi3False;
    PAIR_OK(u->set_boolean(u->c, &vr, 1, &b, 1));
}

static int run_pair(int argc, char **argv) {
    unit3 plant, ctrl;
    int n, steps;
    fmi3Boolean event = 0, stop = 0, early = 0;
    fmi3Float64 last = 0.0;
    if (argc < 4) { fprintf(stderr, "usage: fmi3_host pair PLANT_FOLDER CONTROLLER_FOLDER [STEPS]\n"); return 2; }
    steps = argc > 4 ? atoi(argv[4]) : N_STEPS;
    load3(&plant, argv[2], "SubmarinePlant");
    load3(&ctrl, argv[3], "Controller8080");
    /* FMI 3.0: parameters and the commands at step 0 before initialisation (the instantiated phase) */
    set_float64(&plant, P_COMMAND_SPEED, SPEED);
    set_float64(&plant, P_RUDDER_ORDER, 0.0);
    set_boolean(&plant, P_PLANE_LIMITS, 1);
    set_float64(&plant, P_INITIAL_DEPTH, INITIAL_DEPTH);
    set_float64(&plant, P_INITIAL_SPEED, SPEED);
    set_float64(&ctrl, C_ORDERED_DEPTH, INITIAL_DEPTH);
    set_float64(&ctrl, C_ORDERED_PITCH, 0.0);
    set_float64(&ctrl, C_C1, 10.0);
    set_float64(&ctrl, C_C2, 10.0);
    set_int32(&ctrl, C_IW1, 3);
    set_int32(&ctrl, C_IW2, 3);
    set_boolean(&ctrl, C_ERROR_LIMITER, 1);
    set_float64(&ctrl, C_SAMPLE_PERIOD, H);
    PAIR_OK(plant.enter_init(plant.c, fmi3False, 0.0, 0.0, fmi3True, N_STEPS * H));
    PAIR_OK(plant.exit_init(plant.c));
    PAIR_OK(ctrl.enter_init(ctrl.c, fmi3False, 0.0, 0.0, fmi3True, N_STEPS * H));
    PAIR_OK(ctrl.exit_init(ctrl.c));
    if (pair_failures) return 1;
    {
        const fmi3ValueReference plant_out[3] = {P_MEASURED_DEPTH, P_MEASURED_PITCH, P_SPEED};
        const fmi3ValueReference true_depth = P_DEPTH;
        const fmi3ValueReference ctrl_in[3] = {C_DEPTH, C_PITCH, C_SPEED};
        const fmi3ValueReference ctrl_out[2] = {C_STERN_PLANE_ORDER, C_BOW_PLANE_ORDER};
        const fmi3ValueReference plant_in[2] = {P_STERN_PLANE_ORDER, P_BOW_PLANE_ORDER};
        fmi3Float64 sensed[3], orders[2], depth;
        PAIR_OK(plant.get_float64(plant.c, &true_depth, 1, &depth, 1));
        printf("%.17g %.17g\n", 0.0, depth);
        for (n = 0; n < steps && !pair_failures; ++n) {
            double t = n * H;   /* as the master: t = n * h, not a running sum */
            if (n == CHANGE_STEP) set_float64(&ctrl, C_ORDERED_DEPTH, NEW_DEPTH);
            PAIR_OK(plant.get_float64(plant.c, plant_out, 3, sensed, 3));
            PAIR_OK(ctrl.get_float64(ctrl.c, ctrl_out, 2, orders, 2));
            PAIR_OK(ctrl.set_float64(ctrl.c, ctrl_in, 3, sensed, 3));
            PAIR_OK(plant.set_float64(plant.c, plant_in, 2, orders, 2));
            PAIR_OK(ctrl.do_step(ctrl.c, t, H, fmi3True, &event, &stop, &early, &last));
            PAIR_OK(plant.do_step(plant.c, t, H, fmi3True, &event, &stop, &early, &last));
            PAIR_OK(plant.get_float64(plant.c, &true_depth, 1, &depth, 1));
            printf("%.17g %.17g\n", (n + 1) * H, depth);
        }
    }
    PAIR_OK(plant.terminate(plant.c));
    PAIR_OK(ctrl.terminate(ctrl.c));
    plant.free_instance(plant.c);
    ctrl.free_instance(ctrl.c);
    library_close(plant.lib);
    library_close(ctrl.lib);
    return pair_failures ? 1 : 0;
}
