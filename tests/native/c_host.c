/* A minimal non-Python FMI 2.0 co-simulation host, written for the test suite.
 *
 * It loads an extracted FMU's binary with dlopen (RTLD_LOCAL, as most tools do), resolves the
 * FMI 2.0 C API with dlsym, instantiates the FMU, sets parameters, reads one input value per
 * communication step from stdin, steps, and prints the outputs of every communication point.
 *
 * usage: c_host UNZIP_DIR MODEL_IDENTIFIER GUID STEP N_STEPS INPUT_VR OUTPUT_VRS [VR=VALUE ...]
 *   INPUT_VR    value reference of the Real input read from stdin, or "-" for none
 *   OUTPUT_VRS  comma-separated value references of Real outputs, e.g. "5,6,7", or "-" for none
 *   VR=VALUE    Real parameter values set in initialization mode
 * stdin:  (with an input) N_STEPS + 1 input values (one per communication point t_k = k STEP, k = 0..N_STEPS)
 * stdout: one line per communication point: "t y_1 y_2 ..." with %.17g (exact round trip)
 * Exit code 0 on success; an FMI error is reported on stderr with exit code 2.
 *
 * A Python FMU (pythonfmu) calls into libpython, which its binary does not link: a C host must
 * preload the libpython of the Python that has the FMU's dependencies (LD_PRELOAD on Linux).
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdarg.h>
#include "fmi2Functions.h"

#define MAX_OUTPUTS 64

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s] status %d %s: ", instance ? instance : "?", (int)status, category ? category : "");
    vfprintf(stderr, message, args);
    fprintf(stderr, "\n");
    va_end(args);
}

static void *symbol(void *library, const char *name) {
    void *function = dlsym(library, name);
    if (!function) {
        fprintf(stderr, "c_host: missing FMI function %s: %s\n", name, dlerror());
        exit(2);
    }
    return function;
}

#define CHECK(call, what) do { fmi2Status s_ = (call); if (s_ > fmi2Warning) { \
    fprintf(stderr, "c_host: %s failed with status %d\n", what, (int)s_); return 2; } } while (0)

int main(int argc, char **argv) {
    if (argc < 8) {
        fprintf(stderr, "usage: %s UNZIP_DIR MODEL_IDENTIFIER GUID STEP N_STEPS INPUT_VR OUTPUT_VRS [VR=VALUE ...]\n",
                argv[0]);
        return 1;
    }
    const char *unzip_dir = argv[1], *model_identifier = argv[2], *guid = argv[3];
    double step = strtod(argv[4], NULL);
    long n_steps = strtol(argv[5], NULL, 10);
    int has_input = strcmp(argv[6], "-") != 0;
    fmi2ValueReference input_vr = has_input ? (fmi2ValueReference)strtoul(argv[6], NULL, 10) : 0;
    fmi2ValueReference output_vrs[MAX_OUTPUTS];
    size_t n_outputs = 0;
    char *list = strdup(argv[7]);
    for (char *token = strcmp(list, "-") ? strtok(list, ",") : NULL; token && n_outputs < MAX_OUTPUTS; token = strtok(NULL, ","))
        output_vrs[n_outputs++] = (fmi2ValueReference)strtoul(token, NULL, 10);
    free(list);

    char path[4096], resources[4200];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", unzip_dir, model_identifier);
    snprintf(resources, sizeof resources, "file://%s/resources", unzip_dir);
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "c_host: dlopen(%s) failed: %s\n", path, dlerror());
        return 2;
    }
    fmi2InstantiateTYPE *instantiate = (fmi2InstantiateTYPE *)symbol(library, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)symbol(library, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter = (fmi2EnterInitializationModeTYPE *)symbol(library, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *leave = (fmi2ExitInitializationModeTYPE *)symbol(library, "fmi2ExitInitializationMode");
    fmi2SetRealTYPE *set_real = (fmi2SetRealTYPE *)symbol(library, "fmi2SetReal");
    fmi2GetRealTYPE *get_real = (fmi2GetRealTYPE *)symbol(library, "fmi2GetReal");
    fmi2DoStepTYPE *do_step = (fmi2DoStepTYPE *)symbol(library, "fmi2DoStep");
    fmi2TerminateTYPE *terminate = (fmi2TerminateTYPE *)symbol(library, "fmi2Terminate");
    fmi2FreeInstanceTYPE *free_instance = (fmi2FreeInstanceTYPE *)symbol(library, "fmi2FreeInstance");

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component fmu = instantiate("c_host", fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2False);
    if (!fmu) {
        fprintf(stderr, "c_host: fmi2Instantiate returned NULL\n");
        return 2;
    }
    CHECK(setup(fmu, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
    CHECK(enter(fmu), "fmi2EnterInitializationMode");
    for (int i = 8; i < argc; i++) {
        char *equals = strchr(argv[i], '=');
        if (!equals) { fprintf(stderr, "c_host: expected VR=VALUE, got %s\n", argv[i]); return 1; }
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[i], NULL, 10);
        fmi2Real value = strtod(equals + 1, NULL);
        CHECK(set_real(fmu, &vr, 1, &value), "fmi2SetReal (parameter)");
    }
    CHECK(leave(fmu), "fmi2ExitInitializationMode");

    fmi2Real outputs[MAX_OUTPUTS];
    for (long k = 0; k <= n_steps; k++) {
        double t = k * step, u;
        if (has_input) {
            if (scanf("%lf", &u) != 1) { fprintf(stderr, "c_host: expected %ld input values\n", n_steps + 1); return 1; }
            CHECK(set_real(fmu, &input_vr, 1, &u), "fmi2SetReal (input)");
        }
        if (n_outputs) CHECK(get_real(fmu, output_vrs, n_outputs, outputs), "fmi2GetReal");
        printf("%.17g", t);
        for (size_t i = 0; i < n_outputs; i++) printf(" %.17g", outputs[i]);
        printf("\n");
        if (k < n_steps) CHECK(do_step(fmu, t, step, fmi2True), "fmi2DoStep");
    }
    CHECK(terminate(fmu), "fmi2Terminate");
    free_instance(fmu);
    return 0;
}
