/* libcosim's C API (libcosimc, the shared library inside the libcosimpy wheel) driving the native pair from an
 * OSP system structure, with no Python in the process.
 *
 *   libcosim_pair_host OSP_FOLDER
 *
 * OSP_FOLDER holds OspSystemStructure.xml (orchestrator.system_description.write_osp: the two native FMUs,
 * 0.5 s fixed step, the scenario's options and step-0 commands as initial values). The run is the thesis
 * 60 ft depth change: 800 steps, ordered depth 48.768 m from step 200 on (libcosim's override manipulator, as
 * orchestrator/libcosim_runner.py delivers it). Prints "t depth" per communication point (%.17g).
 *
 * The wheel ships libcosimc.so but no header, so the few functions used are declared here from the C ABI
 * the wheel's own ctypes bindings call (libcosimpy/CosimExecution.py, CosimObserver.py, CosimManipulator.py):
 * opaque handles, time in int64 nanoseconds, 0 = success.
 */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

typedef struct cosim_execution_s cosim_execution;
typedef struct cosim_observer_s cosim_observer;
typedef struct cosim_manipulator_s cosim_manipulator;
typedef struct {
    char name[1024];   /* SLAVE_NAME_MAX_SIZE */
    int index;
} cosim_slave_info;

cosim_execution *cosim_osp_config_execution_create(const char *config_path, _Bool start_time_defined,
                                                   int64_t start_time);
int cosim_execution_destroy(cosim_execution *execution);
size_t cosim_execution_get_num_slaves(cosim_execution *execution);
int cosim_execution_get_slave_infos(cosim_execution *execution, cosim_slave_info infos[], size_t num_slaves);
int cosim_execution_add_observer(cosim_execution *execution, cosim_observer *observer);
int cosim_execution_add_manipulator(cosim_execution *execution, cosim_manipulator *manipulator);
int cosim_execution_step(cosim_execution *execution, int64_t num_steps);
cosim_observer *cosim_last_value_observer_create(void);
int cosim_observer_destroy(cosim_observer *observer);
int cosim_observer_slave_get_real(cosim_observer *observer, int slave, const uint32_t variables[], size_t nv,
                                  double values[]);
cosim_manipulator *cosim_override_manipulator_create(void);
int64_t cosim_manipulator_destroy(cosim_manipulator *manipulator);
int cosim_manipulator_slave_set_real(cosim_manipulator *manipulator, int slave, const uint32_t variables[],
                                     size_t nv, const double values[]);
const char *cosim_last_error_message(void);
void cosim_log_set_output_level(int level);   /* 0 trace .. 4 error, 5 fatal */

enum { P_DEPTH = 4, C_ORDERED_DEPTH = 3 };   /* value references (the tables' rows) */
#define N_STEPS 800
#define CHANGE_STEP 200
#define NEW_DEPTH 48.768
#define H 0.5

static int index_of(const cosim_slave_info *infos, size_t n, const char *name) {
    size_t i;
    for (i = 0; i < n; ++i)
        if (strcmp(infos[i].name, name) == 0) return infos[i].index;
    return -1;
}

int main(int argc, char **argv) {
    cosim_execution *ex;
    cosim_observer *observer;
    cosim_manipulator *override;
    cosim_slave_info infos[2];
    int plant, ctrl, n, failed = 0;
    const uint32_t depth_vr = P_DEPTH, ordered_vr = C_ORDERED_DEPTH;
    const double new_depth = NEW_DEPTH;
    double depth;
    if (argc != 2) { fprintf(stderr, "usage: libcosim_pair_host OSP_FOLDER\n"); return 2; }
    cosim_log_set_output_level(4);   /* libcosim logs to stdout: errors only, so stdout is the trace */
    ex = cosim_osp_config_execution_create(argv[1], 1, 0);
    if (!ex) { fprintf(stderr, "libcosim: %s\n", cosim_last_error_message()); return 1; }
    if (cosim_execution_get_num_slaves(ex) != 2 || cosim_execution_get_slave_infos(ex, infos, 2) != 0) {
        fprintf(stderr, "libcosim: %s\n", cosim_last_error_message());
        return 1;
    }
    plant = index_of(infos, 2, "plant");
    ctrl = index_of(infos, 2, "controller");
    observer = cosim_last_value_observer_create();
    override = cosim_override_manipulator_create();
    if (plant < 0 || ctrl < 0 || !observer || !override || cosim_execution_add_observer(ex, observer) != 0 ||
        cosim_execution_add_manipulator(ex, override) != 0) {
        fprintf(stderr, "libcosim setup: %s\n", cosim_last_error_message());
        return 1;
    }
    for (n = 0; n < N_STEPS && !failed; ++n) {
        if (n == CHANGE_STEP && cosim_manipulator_slave_set_real(override, ctrl, &ordered_vr, 1, &new_depth) != 0)
            failed = 1;
        if (!failed && cosim_execution_step(ex, 1) != 0) failed = 1;
        if (!failed && cosim_observer_slave_get_real(observer, plant, &depth_vr, 1, &depth) != 0) failed = 1;
        if (!failed) printf("%.17g %.17g\n", (n + 1) * H, depth);
    }
    if (failed) fprintf(stderr, "libcosim at step %d: %s\n", n, cosim_last_error_message());
    cosim_execution_destroy(ex);
    cosim_observer_destroy(observer);
    cosim_manipulator_destroy(override);
    return failed;
}
