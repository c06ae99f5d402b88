/* A minimal non-Python FMI 3.0 co-simulation host, written for the test suite (c_host.c for FMI 3.0).
 *
 * It loads an extracted FMU's binary with dlopen (RTLD_LOCAL, as most tools do), resolves the
 * FMI 3.0 C API with dlsym, instantiates the FMU, sets parameters, reads one input value per
 * communication step from stdin, steps, and prints the outputs of every communication point.
 *
 * usage: c_host3 UNZIP_DIR MODEL_IDENTIFIER INSTANTIATION_TOKEN STEP N_STEPS INPUT_VR OUTPUT_VRS [VR=VALUE ...]
 *   INPUT_VR    value reference of the Float64 input read from stdin, or "-" for none
 *   OUTPUT_VRS  comma-separated value references of Float64 outputs, e.g. "5,6,7", or "-" for none
 *   VR=VALUE    Float64 parameter values set in initialization mode
 * stdin:  (with an input) N_STEPS + 1 input values (one per communication point t_k = k STEP, k = 0..N_STEPS)
 * stdout: one line per communication point: "t y_1 y_2 ..." with %.17g (exact round trip)
 * Exit code 0 on success; an FMI error is reported on stderr with exit code 2.
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"

#define MAX_OUTPUTS 64

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    fprintf(stderr, "status %d %s: %s\n", (int)status, category ? category : "", message ? message : "");
}

static void *symbol(void *library, const char *name) {
    void *function = dlsym(library, name);
    if (!function) {
        fprintf(stderr, "c_host3: missing FMI function %s: %s\n", name, dlerror());
        exit(2);
    }
    return function;
}

#define CHECK(call, what) do { fmi3Status s_ = (call); if (s_ > fmi3Warning) { \
    fprintf(stderr, "c_host3: %s failed with status %d\n", what, (int)s_); return 2; } } while (0)

int main(int argc, char **argv) {
    if (argc < 8) {
        fprintf(stderr, "usage: %s UNZIP_DIR MODEL_IDENTIFIER INSTANTIATION_TOKEN STEP N_STEPS INPUT_VR OUTPUT_VRS [VR=VALUE ...]\n",
                argv[0]);
        return 1;
    }
    const char *unzip_dir = argv[1], *model_identifier = argv[2], *guid = argv[3];
    double step = strtod(argv[4], NULL);
    long n_steps = strtol(argv[5], NULL, 10);
    int has_input = strcmp(argv[6], "-") != 0;
    fmi3ValueReference input_vr = has_input ? (fmi3ValueReference)strtoul(argv[6], NULL, 10) : 0;
    fmi3ValueReference output_vrs[MAX_OUTPUTS];
    size_t n_outputs = 0;
    char *list = strdup(argv[7]);
    for (char *token = strcmp(list, "-") ? strtok(list, ",") : NULL; token && n_outputs < MAX_OUTPUTS; token = strtok(NULL, ","))
        output_vrs[n_outputs++] = (fmi3ValueReference)strtoul(token, NULL, 10);
    free(list);

    char path[4096], resources[4200];
    snprintf(path, sizeof path, "%s/binaries/x86_64-linux/%s.so", unzip_dir, model_identifier);
    snprintf(resources, sizeof resources, "%s/resources/", unzip_dir);
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "c_host3: dlopen(%s) failed: %s\n", path, dlerror());
        return 2;
    }
    fmi3InstantiateCoSimulationTYPE *instantiate =
        (fmi3InstantiateCoSimulationTYPE *)symbol(library, "fmi3InstantiateCoSimulation");
    fmi3EnterInitializationModeTYPE *enter = (fmi3EnterInitializationModeTYPE *)symbol(library, "fmi3EnterInitializationMode");
    fmi3ExitInitializationModeTYPE *leave = (fmi3ExitInitializationModeTYPE *)symbol(library, "fmi3ExitInitializationMode");
    fmi3SetFloat64TYPE *set_real = (fmi3SetFloat64TYPE *)symbol(library, "fmi3SetFloat64");
    fmi3GetFloat64TYPE *get_real = (fmi3GetFloat64TYPE *)symbol(library, "fmi3GetFloat64");
    fmi3DoStepTYPE *do_step = (fmi3DoStepTYPE *)symbol(library, "fmi3DoStep");
    fmi3TerminateTYPE *terminate = (fmi3TerminateTYPE *)symbol(library, "fmi3Terminate");
    fmi3FreeInstanceTYPE *free_instance = (fmi3FreeInstanceTYPE *)symbol(library, "fmi3FreeInstance");

    fmi3Instance fmu = instantiate("c_host", guid, resources, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0,
                                   NULL, logger, NULL);
    if (!fmu) {
        fprintf(stderr, "c_host3: fmi3InstantiateCoSimulation returned NULL\n");
        return 2;
    }
    CHECK(enter(fmu, fmi3False, 0.0, 0.0, fmi3False, 0.0), "fmi3EnterInitializationMode");
    for (int i = 8; i < argc; i++) {
        char *equals = strchr(argv[i], '=');
        if (!equals) { fprintf(stderr, "c_host3: expected VR=VALUE, got %s\n", argv[i]); return 1; }
        fmi3ValueReference vr = (fmi3ValueReference)strtoul(argv[i], NULL, 10);
        fmi3Float64 value = strtod(equals + 1, NULL);
        CHECK(set_real(fmu, &vr, 1, &value, 1), "fmi3SetFloat64 (parameter)");
    }
    CHECK(leave(fmu), "fmi3ExitInitializationMode");

    fmi3Float64 outputs[MAX_OUTPUTS];
    fmi3Boolean event, stop, early;
    fmi3Float64 reached;
    for (long k = 0; k <= n_steps; k++) {
        double t = k * step, u;
        if (has_input) {
            if (scanf("%lf", &u) != 1) { fprintf(stderr, "c_host3: expected %ld input values\n", n_steps + 1); return 1; }
            CHECK(set_real(fmu, &input_vr, 1, &u, 1), "fmi3SetFloat64 (input)");
        }
        if (n_outputs) CHECK(get_real(fmu, output_vrs, n_outputs, outputs, n_outputs), "fmi3GetFloat64");
        printf("%.17g", t);
        for (size_t i = 0; i < n_outputs; i++) printf(" %.17g", outputs[i]);
        printf("\n");
        if (k < n_steps) CHECK(do_step(fmu, t, step, fmi3True, &event, &stop, &early, &reached), "fmi3DoStep");
    }
    CHECK(terminate(fmu), "fmi3Terminate");
    free_instance(fmu);
    return 0;
}
