/* A minimal FMI 2.0 host with no Python: dlopen the native Controller8080, step it on fixed inputs, print.
 *
 *   native_host FMU_FOLDER STEPS [--errors]
 *
 * FMU_FOLDER is the unzipped FMU. Each line: step stern_plane_order bow_plane_order cycles dac_stern dac_bow
 * clamp_flags (tests/test_native_controller.py compares them with the pythonfmu FMU on the same inputs).
 * --errors also makes the refused calls (bad input, bad step size, damaged state) and a state round trip,
 * so valgrind sees those paths too. Exit status 1 on any unexpected status.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"   /* fmpy's copy, -I at compile time */
#include "host_model_description.h"

/* value references of the controller (test_native_controller checks them against the table) */
enum { DEPTH = 0, PITCH = 1, SPEED = 2, ORDERED_DEPTH = 3, STERN = 9, BOW = 10, CYCLES = 11, DAC_STERN = 17,
       DAC_BOW = 18, CLAMP_FLAGS = 19, EXACT_TIMING = 26 };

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

static char *read_guid(const char *folder) { return model_description_attribute(folder, "guid"); }

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); if (!name) { fprintf(stderr, "no %s\n", #name); return 1; }
#define EXPECT(call, status) do { if ((call) != (status)) { fprintf(stderr, "%s: unexpected status\n", #call); failures++; } } while (0)

int main(int argc, char **argv) {
    char path[4096], uri[4200];
    const char *folder;
    int steps, errors, k, failures = 0;
    void *lib;
    char *guid;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c;
    if (argc < 3) { fprintf(stderr, "usage: native_host FMU_FOLDER STEPS [--errors]\n"); return 2; }
    folder = argv[1];
    steps = atoi(argv[2]);
    errors = argc > 3 && strcmp(argv[3], "--errors") == 0;
    snprintf(path, sizeof path, "%s/binaries/linux64/Controller8080.so", folder);
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 1; }
    {
        LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
        LOAD(fmi2ExitInitializationMode) LOAD(fmi2SetReal) LOAD(fmi2SetBoolean) LOAD(fmi2GetReal)
        LOAD(fmi2GetInteger) LOAD(fmi2DoStep) LOAD(fmi2Terminate) LOAD(fmi2GetFMUstate) LOAD(fmi2SetFMUstate)
        LOAD(fmi2FreeFMUstate) LOAD(fmi2SerializedFMUstateSize) LOAD(fmi2SerializeFMUstate)
        LOAD(fmi2DeSerializeFMUstate)
        fmi2ValueReference in_vr[4] = {DEPTH, PITCH, SPEED, ORDERED_DEPTH};
        fmi2ValueReference real_out[2] = {STERN, BOW};
        fmi2ValueReference int_out[4] = {CYCLES, DAC_STERN, DAC_BOW, CLAMP_FLAGS};
        fmi2ValueReference exact_vr = EXACT_TIMING;
        fmi2Boolean on = fmi2True;
        guid = read_guid(folder);
        if (!guid) { fprintf(stderr, "no guid in %s/modelDescription.xml\n", folder); return 1; }
        snprintf(uri, sizeof uri, "file://%s/resources", folder);
        c = fmi2Instantiate("host", fmi2CoSimulation, guid, uri, &callbacks, fmi2False, fmi2False);
        free(guid);
        if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 1; }
        EXPECT(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK);
        EXPECT(fmi2EnterInitializationMode(c), fmi2OK);
        EXPECT(fmi2SetBoolean(c, &exact_vr, 1, &on), fmi2OK);
        EXPECT(fmi2ExitInitializationMode(c), fmi2OK);
        for (k = 0; k < steps; ++k) {
            /* the same double arithmetic as test_native_controller._host_inputs */
            fmi2Real in[4] = {30.48 + 0.05 * k, 0.002 * (k % 9) - 0.008, 7.723632 - 0.01 * k, 48.768};
            fmi2Real orders[2];
            fmi2Integer words[4];
            EXPECT(fmi2SetReal(c, in_vr, 4, in), fmi2OK);
            EXPECT(fmi2DoStep(c, 0.5 * k, 0.5, fmi2True), fmi2OK);
            EXPECT(fmi2GetReal(c, real_out, 2, orders), fmi2OK);
            EXPECT(fmi2GetInteger(c, int_out, 4, words), fmi2OK);
            printf("%d %.17g %.17g %d %d %d %d\n", k, orders[0], orders[1], words[0], words[1], words[2], words[3]);
        }
        if (errors) {
            fmi2Real nan_depth = 0.0 / 0.0;
            fmi2FMUstate state = NULL, copy = NULL;
            size_t size = 0;
            fmi2Byte *bytes;
            EXPECT(fmi2SetReal(c, in_vr, 1, &nan_depth), fmi2Error);
            EXPECT(fmi2DoStep(c, 0.5 * steps, 0.25, fmi2True), fmi2Error);
            EXPECT(fmi2GetFMUstate(c, &state), fmi2OK);
            EXPECT(fmi2GetFMUstate(c, &state), fmi2OK);   /* overwrite in place */
            EXPECT(fmi2SerializedFMUstateSize(c, state, &size), fmi2OK);
            bytes = malloc(size);
            EXPECT(fmi2SerializeFMUstate(c, state, bytes, size), fmi2OK);
            EXPECT(fmi2DeSerializeFMUstate(c, bytes, size - 1, &copy), fmi2Error);
            EXPECT(fmi2DeSerializeFMUstate(c, bytes, size, &copy), fmi2OK);
            EXPECT(fmi2DoStep(c, 0.5 * steps, 0.5, fmi2True), fmi2OK);
            EXPECT(fmi2SetFMUstate(c, copy), fmi2OK);
            EXPECT(fmi2FreeFMUstate(c, &state), fmi2OK);
            EXPECT(fmi2FreeFMUstate(c, &copy), fmi2OK);
            free(bytes);
        }
        EXPECT(fmi2Terminate(c), fmi2OK);
        fmi2FreeInstance(c);
        /* an instance that fails its initialisation is freed as cleanly */
        {
            fmi2ValueReference sp = 24;
            fmi2Real zero = 0.0;
            char *g = read_guid(folder);
            c = fmi2Instantiate("bad", fmi2CoSimulation, g, uri, &callbacks, fmi2False, fmi2False);
            free(g);
            EXPECT(fmi2EnterInitializationMode(c), fmi2OK);
            EXPECT(fmi2SetReal(c, &sp, 1, &zero), fmi2OK);
            EXPECT(fmi2ExitInitializationMode(c), fmi2Error);
            fmi2FreeInstance(c);
        }
    }
    dlclose(lib);
    return failures ? 1 : 0;
}
