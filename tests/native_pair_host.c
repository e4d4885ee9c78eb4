/* A Python-free FMI 2.0 master for the native pair: the thesis 60 ft depth change, Jacobi ordering.
 *
 *   native_pair_host PLANT_FOLDER CONTROLLER_FOLDER [STEPS]
 *
 * The folders are the unzipped fmus/native/SubmarinePlant.fmu and Controller8080.fmu. The run is
 * orchestrator/scenarios/thesis-depth-60ft.toml as orchestrator/master.py sets it up (the test checks these
 * constants against the scenario and both variable tables): sample period 0.5 s, 800 steps (400 s), error
 * limiter and plane limits on, start at 100 ft and 25.34 ft/s, ordered depth 100 ft -> 160 ft at t = 100 s.
 * Each step n: both FMUs get the other's outputs at t_n (the controller the plant's measured depth and
 * pitch, as the default connection map), then both step (Jacobi). One line per
 * communication point: "t depth" with depth printed exactly (%.17g). Exit 1 on any unexpected status.
 * At the end: an FMU state round trip of both FMUs (get, serialize, deserialize, set) so valgrind sees it.
 *
 * Portable to Windows (tests/test_platforms.py cross-compiles it with mingw-w64 and runs it under Wine):
 * LoadLibrary for dlopen, binaries/win64/MODEL.dll, a file:///C:/... resource URI. -DFMU_PLATFORM="..."
 * picks another binaries/ folder (aarch64-linux: FMI 2.0 names none).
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
#ifndef FMU_PLATFORM
#define FMU_PLATFORM "win64"
#endif
#else
#include <dlfcn.h>
typedef void *library;
static library library_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *library_symbol(library lib, const char *name) { return dlsym(lib, name); }
static void library_close(library lib) { dlclose(lib); }
static const char *library_error(void) { return dlerror(); }
#define LIBRARY_SUFFIX ".so"
#ifndef FMU_PLATFORM
#define FMU_PLATFORM "linux64"
#endif
#endif
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"   /* fmpy's copy, -I at compile time */
#include "host_model_description.h"

/* value references (value reference = row of plant_fmu/variables.py, controller_fmu/variables.py) */
enum { P_STERN_PLANE_ORDER = 0, P_BOW_PLANE_ORDER = 1, P_RUDDER_ORDER = 2, P_COMMAND_SPEED = 3, P_DEPTH = 4, P_PITCH = 5,
       P_SPEED = 6, P_INITIAL_DEPTH = 23, P_INITIAL_SPEED = 24, P_PLANE_LIMITS = 26, P_MEASURED_DEPTH = 40,
       P_MEASURED_PITCH = 41 };
enum { C_DEPTH = 0, C_PITCH = 1, C_SPEED = 2, C_ORDERED_DEPTH = 3, C_ORDERED_PITCH = 4, C_C1 = 5, C_C2 = 6,
       C_IW1 = 7, C_IW2 = 8, C_STERN_PLANE_ORDER = 9, C_BOW_PLANE_ORDER = 10, C_ERROR_LIMITER = 22, C_SAMPLE_PERIOD = 24,
       C_ORDERED_HEADING = 29, C_HEADING_AUTOPILOT = 30, C_TRIM_CONTROL = 31 };

/* the scenario (SI, as orchestrator.scenario converts it) */
#define H 0.5                   /* s, sample_period_s */
#define N_STEPS 800             /* duration_s / H */
#define INITIAL_DEPTH 30.48     /* m, 100 ft */
#define SPEED 7.723632          /* m/s, 25.34 ft/s: initial_speed and command_speed */
#define NEW_DEPTH 48.768        /* m, 160 ft */
#define CHANGE_STEP 200         /* the first communication point >= 100 s */

static int failures = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list args;
    (void)env; (void)category;
    fprintf(stderr, "[%s status %d] ", name, (int)status);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

/* The functions of one loaded FMU. */
typedef struct {
    library lib;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2TerminateTYPE *terminate;
    fmi2GetFMUstateTYPE *get_state;
    fmi2SetFMUstateTYPE *set_state;
    fmi2FreeFMUstateTYPE *free_state;
    fmi2SerializedFMUstateSizeTYPE *state_size;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
    fmi2Component c;
} fmu;

static char *read_guid(const char *folder) { return model_description_attribute(folder, "guid"); }

static void *symbol(library lib, const char *name) {
    void *f = library_symbol(lib, name);
    if (!f) { fprintf(stderr, "no %s\n", name); exit(1); }
    return f;
}

/* The resource folder's URI: file:///path, or on Windows file:///C:/path (a drive path's '\\' as '/'). */
static void resource_uri(char *uri, size_t size, const char *folder) {
    char *c;
    snprintf(uri, size, "file://%s%s/resources", folder[0] == '/' ? "" : "/", folder);
    for (c = uri; *c; ++c)
        if (*c == '\\') *c = '/';
}

/* load folder/binaries/FMU_PLATFORM/MODEL.so (.dll) and instantiate it (exit 1 on failure). */
static void load(fmu *f, const char *folder, const char *model, const fmi2CallbackFunctions *callbacks) {
    char path[4096], uri[4200], *guid;
    snprintf(path, sizeof path, "%s/binaries/%s/%s%s", folder, FMU_PLATFORM, model, LIBRARY_SUFFIX);
    f->lib = library_open(path);
    if (!f->lib) { fprintf(stderr, "cannot load %s: %s\n", path, library_error()); exit(1); }
    f->instantiate = (fmi2InstantiateTYPE *)symbol(f->lib, "fmi2Instantiate");
    f->free_instance = (fmi2FreeInstanceTYPE *)symbol(f->lib, "fmi2FreeInstance");
    f->setup = (fmi2SetupExperimentTYPE *)symbol(f->lib, "fmi2SetupExperiment");
    f->enter_init = (fmi2EnterInitializationModeTYPE *)symbol(f->lib, "fmi2EnterInitializationMode");
    f->exit_init = (fmi2ExitInitializationModeTYPE *)symbol(f->lib, "fmi2ExitInitializationMode");
    f->set_real = (fmi2SetRealTYPE *)symbol(f->lib, "fmi2SetReal");
    f->set_integer = (fmi2SetIntegerTYPE *)symbol(f->lib, "fmi2SetInteger");
    f->set_boolean = (fmi2SetBooleanTYPE *)symbol(f->lib, "fmi2SetBoolean");
    f->get_real = (fmi2GetRealTYPE *)symbol(f->lib, "fmi2GetReal");
    f->do_step = (fmi2DoStepTYPE *)symbol(f->lib, "fmi2DoStep");
    f->terminate = (fmi2TerminateTYPE *)symbol(f->lib, "fmi2Terminate");
    f->get_state = (fmi2GetFMUstateTYPE *)symbol(f->lib, "fmi2GetFMUstate");
    f->set_state = (fmi2SetFMUstateTYPE *)symbol(f->lib, "fmi2SetFMUstate");
    f->free_state = (fmi2FreeFMUstateTYPE *)symbol(f->lib, "fmi2FreeFMUstate");
    f->state_size = (fmi2SerializedFMUstateSizeTYPE *)symbol(f->lib, "fmi2SerializedFMUstateSize");
    f->serialize = (fmi2SerializeFMUstateTYPE *)symbol(f->lib, "fmi2SerializeFMUstate");
    f->deserialize = (fmi2DeSerializeFMUstateTYPE *)symbol(f->lib, "fmi2DeSerializeFMUstate");
    guid = read_guid(folder);
    if (!guid) { fprintf(stderr, "no guid in %s/modelDescription.xml\n", folder); exit(1); }
    resource_uri(uri, sizeof uri, folder);
    f->c = f->instantiate(model, fmi2CoSimulation, guid, uri, callbacks, fmi2False, fmi2False);
    free(guid);
    if (!f->c) { fprintf(stderr, "fmi2Instantiate of %s failed\n", model); exit(1); }
}

#define EXPECT_OK(call) do { if ((call) != fmi2OK) { fprintf(stderr, "%s: not fmi2OK\n", #call); failures++; } } while (0)

static void set_real(fmu *f, fmi2ValueReference vr, double x) { EXPECT_OK(f->set_real(f->c, &vr, 1, &x)); }
static void set_integer(fmu *f, fmi2ValueReference vr, int x) { EXPECT_OK(f->set_integer(f->c, &vr, 1, &x)); }
static void set_boolean(fmu *f, fmi2ValueReference vr, int x) {
    fmi2Boolean b = x ? fmi2True : fmi2False;
    EXPECT_OK(f->set_boolean(f->c, &vr, 1, &b));
}

/* get, serialize, deserialize and set back an FMU state: the instance must be unchanged afterwards */
static void state_round_trip(fmu *f) {
    fmi2FMUstate state = NULL, copy = NULL;
    size_t size = 0;
    fmi2Byte *bytes;
    EXPECT_OK(f->get_state(f->c, &state));
    EXPECT_OK(f->state_size(f->c, state, &size));
    bytes = malloc(size);
    if (!bytes) { failures++; return; }
    EXPECT_OK(f->serialize(f->c, state, bytes, size));
    EXPECT_OK(f->deserialize(f->c, bytes, size, &copy));
    EXPECT_OK(f->set_state(f->c, copy));
    EXPECT_OK(f->free_state(f->c, &state));
    EXPECT_OK(f->free_state(f->c, &copy));
    free(bytes);
}

int main(int argc, char **argv) {
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmu plant, ctrl;
    int n, steps;
    if (argc < 3) { fprintf(stderr, "usage: native_pair_host PLANT_FOLDER CONTROLLER_FOLDER [STEPS]\n"); return 2; }
    steps = argc > 3 ? atoi(argv[3]) : N_STEPS;
    memset(&plant, 0, sizeof plant);
    memset(&ctrl, 0, sizeof ctrl);
    load(&plant, argv[1], "SubmarinePlant", &callbacks);
    load(&ctrl, argv[2], "Controller8080", &callbacks);

    /* the commands at step 0 (master: before initialisation) */
    set_real(&plant, P_COMMAND_SPEED, SPEED);
    set_real(&plant, P_RUDDER_ORDER, 0.0);
    set_real(&ctrl, C_ORDERED_DEPTH, INITIAL_DEPTH);
    set_real(&ctrl, C_ORDERED_PITCH, 0.0);
    set_real(&ctrl, C_C1, 10.0);
    set_real(&ctrl, C_C2, 10.0);
    set_integer(&ctrl, C_IW1, 3);
    set_integer(&ctrl, C_IW2, 3);
    set_real(&ctrl, C_ORDERED_HEADING, 0.0);       /* the start heading: the heading autopilot is off */
    set_boolean(&ctrl, C_HEADING_AUTOPILOT, 0);
    set_boolean(&ctrl, C_TRIM_CONTROL, 0);
    /* initialisation with the scenario's options as parameters */
    EXPECT_OK(plant.setup(plant.c, fmi2False, 0.0, 0.0, fmi2True, N_STEPS * H));
    EXPECT_OK(plant.enter_init(plant.c));
    set_boolean(&plant, P_PLANE_LIMITS, 1);
    set_real(&plant, P_INITIAL_DEPTH, INITIAL_DEPTH);
    set_real(&plant, P_INITIAL_SPEED, SPEED);
    EXPECT_OK(plant.exit_init(plant.c));
    EXPECT_OK(ctrl.setup(ctrl.c, fmi2False, 0.0, 0.0, fmi2True, N_STEPS * H));
    EXPECT_OK(ctrl.enter_init(ctrl.c));
    set_boolean(&ctrl, C_ERROR_LIMITER, 1);
    set_real(&ctrl, C_SAMPLE_PERIOD, H);
    EXPECT_OK(ctrl.exit_init(ctrl.c));
    if (failures) return 1;

    {
        /* the controller reads the plant's sensors (the default map: orchestrator/connections.py SENSED) */
        const fmi2ValueReference plant_out[3] = {P_MEASURED_DEPTH, P_MEASURED_PITCH, P_SPEED};
        const fmi2ValueReference true_depth = P_DEPTH;
        const fmi2ValueReference ctrl_in[3] = {C_DEPTH, C_PITCH, C_SPEED};
        const fmi2ValueReference ctrl_out[2] = {C_STERN_PLANE_ORDER, C_BOW_PLANE_ORDER};
        const fmi2ValueReference plant_in[2] = {P_STERN_PLANE_ORDER, P_BOW_PLANE_ORDER};
        fmi2Real sensed[3], orders[2], depth;
        EXPECT_OK(plant.get_real(plant.c, &true_depth, 1, &depth));
        printf("%.17g %.17g\n", 0.0, depth);
        for (n = 0; n < steps && !failures; ++n) {
            double t = n * H;   /* as the master: t = n * h, not a running sum */
            if (n == CHANGE_STEP) set_real(&ctrl, C_ORDERED_DEPTH, NEW_DEPTH);
            /* Jacobi: both inputs from the outputs at t_n, then both step */
            EXPECT_OK(plant.get_real(plant.c, plant_out, 3, sensed));
            EXPECT_OK(ctrl.get_real(ctrl.c, ctrl_out, 2, orders));
            EXPECT_OK(ctrl.set_real(ctrl.c, ctrl_in, 3, sensed));
            EXPECT_OK(plant.set_real(plant.c, plant_in, 2, orders));
            EXPECT_OK(ctrl.do_step(ctrl.c, t, H, fmi2True));
            EXPECT_OK(plant.do_step(plant.c, t, H, fmi2True));
            EXPECT_OK(plant.get_real(plant.c, &true_depth, 1, &depth));
            printf("%.17g %.17g\n", (n + 1) * H, depth);
        }
    }
    state_round_trip(&plant);
    state_round_trip(&ctrl);
    EXPECT_OK(plant.terminate(plant.c));
    EXPECT_OK(ctrl.terminate(ctrl.c));
    plant.free_instance(plant.c);
    ctrl.free_instance(ctrl.c);
    library_close(plant.lib);
    library_close(ctrl.lib);
    return failures ? 1 : 0;
}
