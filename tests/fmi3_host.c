/* A minimal FMI 3.0 host with no Python, for valgrind: dlopen a native FMI 3.0 unit, run it on its start
 * values, make the refused calls, a state round trip, and an instance whose initialisation fails.
 *
 *   fmi3_host BINARY TOKEN RESOURCES STEP STEPS INPUT_VR PARAMETER_VR [ARRAY_VR ARRAY_SIZE]
 *
 * INPUT_VR: a Float64 input (set to NaN: refused); PARAMETER_VR: a Float64 parameter with a minimum (set to
 * NaN: exitInitializationMode refuses it); ARRAY_VR: a Float64 array parameter, read and set back before
 * initialisation (so the model takes it). tests/test_fmi3.py passes them from the model description.
 * Exit status 1 on any unexpected status.
 */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3FunctionTypes.h"   /* fmpy's copy, -I at compile time */

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    fprintf(stderr, "[status %d %s] %s\n", (int)status, category, message);
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); if (!name) { fprintf(stderr, "no %s\n", #name); return 1; }
#define EXPECT(call, status) do { if ((call) != (status)) { fprintf(stderr, "%s: unexpected status\n", #call); failures++; } } while (0)

int main(int argc, char **argv) {
    const char *token, *resources;
    double step;
    int steps, k, failures = 0;
    fmi3ValueReference input, parameter, array = 0;
    size_t array_size = 0;
    void *lib;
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
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 1; }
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
    dlclose(lib);
    return failures ? 1 : 0;
}
