/*
 * The FMI rules of issue 25, checked on one FMU binary through its C API (FMI 2.0 or 3.0,
 * co-simulation or Model Exchange), written against FMI and not against our runtime: the same
 * program runs on our FMUs and, as the control, on Modelica's Reference FMUs.
 *
 * Each rule runs in a child process (fork), so that a crash or a hang (alarm after 10 s) of one
 * rule is reported as that rule's result and the others still run. A rule makes one illegal call
 * in a well-defined situation and prints
 *     RULE <id> status=<what the illegal call returned> reuse=<same|different|-> log=<last message>
 * where reuse says whether, after the refusal, fmiReset and a new run of the instance give the
 * same values, bit for bit, as a fresh instance (the FMU stays usable per FMI); a crashed child is
 * "RULE <id> crash=<signal>", a hung one "RULE <id> hang".
 * The rules that concern a variable are also checked with each type (the typed rules, "RULE <rule>.<type>"):
 * those run one after the other in one child and one instance (fmiReset before each, the reuse check after
 * each); one that crashes or hangs the child is that rule's result, and a new child goes on with the next.
 *
 * Built with -DRULES_FMI=2 or 3 against that version's headers.
 * usage: fmi_rules LIBRARY TOKEN cs|me SPEC [OTHER_LIBRARY OTHER_TOKEN]
 *   SPEC: the fuzzer's file (tests/fmi_fuzz_run.py: "<R|I|B|S> <vr> <causality> <start>" lines,
 *   "nx <n>", "nz <n>", "fixed <vr>", "tunable <vr>"); OTHER_*: a second FMU (another FMU's state).
 *   $FMI_RULES_RESOURCES, $FMI_RULES_OTHER_RESOURCES: the resource URI (FMI 2.0) or path (FMI 3.0)
 *   of each (default: a folder that does not exist; a Python FMU needs its own).
 */
#include <dlfcn.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#if RULES_FMI == 2
#include "fmi2Functions.h"
typedef fmi2Component Instance;
typedef fmi2FMUstate State;
#define FMI_ERROR fmi2Error
#define FMI_OK fmi2OK
#else
#include "fmi3Functions.h"
typedef fmi3Instance Instance;
typedef fmi3FMUState State;
#define FMI_ERROR fmi3Error
#define FMI_OK fmi3OK
#endif

/* ------------------------------------------------------------------------ the FMU's variables */
static unsigned real_inputs[256], real_outputs[256], fixed_reals[256], tunable_reals[256];
static double fixed_starts[256], tunable_starts[256];
static int n_inputs, n_outputs, n_fixed, n_tunable;
/* Every variable of the four types our FMUs declare, by type (T_REAL ... T_STRING: the spec's R, I, B, S), for the
   rules checked with each type (the typed rules below). */
enum { T_REAL, T_INTEGER, T_BOOLEAN, T_STRING, N_TYPES };
typedef struct { unsigned vr; char causality; int fixed, tunable; char start[256]; } Variable;
static Variable variables[N_TYPES][256];
static int n_variables[N_TYPES];
static size_t nx, nz;
static int me;
static const char *token;
/* FMI 2.0: the resource URI, FMI 3.0: the resource path (a Python FMU needs its own). */
static const char *resources;

static void read_spec(const char *path)
{
    char line[70000];
    unsigned fixed[4096], tunable[4096];
    int n_fixed_vr = 0, n_tunable_vr = 0;
    struct { char type, causality; unsigned vr; double start; char text[256]; } all[4096];
    int n_all = 0;
    FILE *file = fopen(path, "r");
    if (!file) { perror(path); exit(2); }
    while (fgets(line, sizeof line, file)) {
        unsigned long n;
        unsigned vr;
        char type, causality;
        int offset = 0;
        if (sscanf(line, "nx %lu", &n) == 1) { nx = n; continue; }
        if (sscanf(line, "nz %lu", &n) == 1) { nz = n; continue; }
        if (sscanf(line, "fixed %u", &vr) == 1) { if (n_fixed_vr < 4096) fixed[n_fixed_vr++] = vr; continue; }
        if (sscanf(line, "tunable %u", &vr) == 1) { if (n_tunable_vr < 4096) tunable[n_tunable_vr++] = vr; continue; }
        if (sscanf(line, "%c %u %c %n", &type, &vr, &causality, &offset) < 3 || n_all >= 4096) continue;
        all[n_all].type = type;
        all[n_all].causality = causality;
        all[n_all].vr = vr;
        all[n_all].start = atof(line + offset);
        snprintf(all[n_all].text, sizeof all[n_all].text, "%s", line + offset);
        all[n_all].text[strcspn(all[n_all].text, "\r\n")] = '\0';
        ++n_all;
    }
    fclose(file);
    for (int i = 0; i < n_all; ++i) {
        const char *types = "RIBS";
        int t = (int)(strchr(types, all[i].type) - types);
        Variable *v;
        if (strchr(types, all[i].type) == NULL || n_variables[t] >= 256) continue;
        v = &variables[t][n_variables[t]++];
        v->vr = all[i].vr;
        v->causality = all[i].causality;
        snprintf(v->start, sizeof v->start, "%s", all[i].text);
        for (int k = 0; k < n_fixed_vr; ++k) v->fixed |= all[i].causality == 'p' && fixed[k] == all[i].vr;
        for (int k = 0; k < n_tunable_vr; ++k) v->tunable |= all[i].causality == 'p' && tunable[k] == all[i].vr;
    }
    for (int i = 0; i < n_all; ++i) {
        if (all[i].type != 'R') continue;
        if (all[i].causality == 'i' && n_inputs < 256) real_inputs[n_inputs++] = all[i].vr;
        if (all[i].causality == 'o' && n_outputs < 256) real_outputs[n_outputs++] = all[i].vr;
        if (all[i].causality != 'p') continue;
        for (int k = 0; k < n_fixed_vr; ++k)
            if (fixed[k] == all[i].vr && n_fixed < 256) { fixed_starts[n_fixed] = all[i].start; fixed_reals[n_fixed++] = all[i].vr; }
        for (int k = 0; k < n_tunable_vr; ++k)
            if (tunable[k] == all[i].vr && n_tunable < 256) { tunable_starts[n_tunable] = all[i].start; tunable_reals[n_tunable++] = all[i].vr; }
    }
}

/* ------------------------------------------------------------------------ the log */
static char last_message[4096] = "";
#if RULES_FMI == 2
static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    va_list args;
    (void)env; (void)name; (void)status; (void)category;
    va_start(args, message);
    vsnprintf(last_message, sizeof last_message, message, args);
    va_end(args);
}
static fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
#else
static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env; (void)status; (void)category;
    snprintf(last_message, sizeof last_message, "%s", message ? message : "");
}
#endif

/* ------------------------------------------------------------------------ a thin API over FMI 2.0 / 3.0 */
typedef struct {
    void *library;
#if RULES_FMI == 2
    fmi2InstantiateTYPE *instantiate; fmi2FreeInstanceTYPE *free_instance; fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init; fmi2ExitInitializationModeTYPE *exit_init;
    fmi2TerminateTYPE *terminate; fmi2ResetTYPE *reset; fmi2SetDebugLoggingTYPE *debug;
    fmi2GetRealTYPE *get_real; fmi2SetRealTYPE *set_real; fmi2GetIntegerTYPE *get_integer;
    fmi2SetIntegerTYPE *set_integer; fmi2GetBooleanTYPE *get_boolean; fmi2SetBooleanTYPE *set_boolean;
    fmi2GetStringTYPE *get_string; fmi2SetStringTYPE *set_string;
    fmi2GetFMUstateTYPE *get_state; fmi2SetFMUstateTYPE *set_state; fmi2FreeFMUstateTYPE *free_state;
    fmi2SerializedFMUstateSizeTYPE *state_size; fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize; fmi2DoStepTYPE *do_step;
    fmi2EnterEventModeTYPE *enter_event; fmi2NewDiscreteStatesTYPE *new_discrete;
    fmi2EnterContinuousTimeModeTYPE *enter_ct; fmi2CompletedIntegratorStepTYPE *completed;
    fmi2SetTimeTYPE *set_time; fmi2SetContinuousStatesTYPE *set_x; fmi2GetDerivativesTYPE *get_dx;
    fmi2GetContinuousStatesTYPE *get_x;
#else
    fmi3InstantiateCoSimulationTYPE *instantiate_cs; fmi3InstantiateModelExchangeTYPE *instantiate_me;
    fmi3FreeInstanceTYPE *free_instance; fmi3EnterInitializationModeTYPE *enter_init;
    fmi3ExitInitializationModeTYPE *exit_init; fmi3TerminateTYPE *terminate; fmi3ResetTYPE *reset;
    fmi3SetDebugLoggingTYPE *debug; fmi3GetFloat64TYPE *get_real; fmi3SetFloat64TYPE *set_real;
    fmi3GetInt32TYPE *get_integer; fmi3SetInt32TYPE *set_integer; fmi3GetBooleanTYPE *get_boolean;
    fmi3SetBooleanTYPE *set_boolean; fmi3GetStringTYPE *get_string; fmi3SetStringTYPE *set_string;
    fmi3GetFMUStateTYPE *get_state; fmi3SetFMUStateTYPE *set_state; fmi3FreeFMUStateTYPE *free_state;
    fmi3SerializedFMUStateSizeTYPE *state_size; fmi3SerializeFMUStateTYPE *serialize;
    fmi3DeserializeFMUStateTYPE *deserialize; fmi3DoStepTYPE *do_step; fmi3EnterEventModeTYPE *enter_event;
    fmi3UpdateDiscreteStatesTYPE *new_discrete; fmi3EnterContinuousTimeModeTYPE *enter_ct;
    fmi3CompletedIntegratorStepTYPE *completed; fmi3SetTimeTYPE *set_time;
    fmi3SetContinuousStatesTYPE *set_x; fmi3GetContinuousStateDerivativesTYPE *get_dx;
    fmi3GetContinuousStatesTYPE *get_x;
    /* the types our FMUs declare no variable of (only the unknown value reference rules use them) */
    fmi3GetFloat32TYPE *get_float32; fmi3SetFloat32TYPE *set_float32; fmi3GetInt8TYPE *get_int8;
    fmi3SetInt8TYPE *set_int8; fmi3GetUInt8TYPE *get_uint8; fmi3SetUInt8TYPE *set_uint8; fmi3GetInt16TYPE *get_int16;
    fmi3SetInt16TYPE *set_int16; fmi3GetUInt16TYPE *get_uint16; fmi3SetUInt16TYPE *set_uint16;
    fmi3GetUInt32TYPE *get_uint32; fmi3SetUInt32TYPE *set_uint32; fmi3GetInt64TYPE *get_int64;
    fmi3SetInt64TYPE *set_int64; fmi3GetUInt64TYPE *get_uint64; fmi3SetUInt64TYPE *set_uint64;
    fmi3GetBinaryTYPE *get_binary; fmi3SetBinaryTYPE *set_binary;
#endif
    const char *token, *resources;
} Api;

static Api fmu, other;

static void load(Api *api, const char *path, const char *guid, const char *resource_location)
{
    api->resources = resource_location;
    api->library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!api->library) { fprintf(stderr, "%s\n", dlerror()); exit(2); }
    api->token = guid;
#define SYM(FIELD, NAME) api->FIELD = (void *)dlsym(api->library, NAME)
#if RULES_FMI == 2
    SYM(instantiate, "fmi2Instantiate"); SYM(free_instance, "fmi2FreeInstance"); SYM(setup, "fmi2SetupExperiment");
    SYM(enter_init, "fmi2EnterInitializationMode"); SYM(exit_init, "fmi2ExitInitializationMode");
    SYM(terminate, "fmi2Terminate"); SYM(reset, "fmi2Reset"); SYM(debug, "fmi2SetDebugLogging");
    SYM(get_real, "fmi2GetReal"); SYM(set_real, "fmi2SetReal"); SYM(get_integer, "fmi2GetInteger");
    SYM(set_integer, "fmi2SetInteger"); SYM(get_boolean, "fmi2GetBoolean"); SYM(set_boolean, "fmi2SetBoolean");
    SYM(get_string, "fmi2GetString"); SYM(set_string, "fmi2SetString");
    SYM(get_state, "fmi2GetFMUstate"); SYM(set_state, "fmi2SetFMUstate"); SYM(free_state, "fmi2FreeFMUstate");
    SYM(state_size, "fmi2SerializedFMUstateSize"); SYM(serialize, "fmi2SerializeFMUstate");
    SYM(deserialize, "fmi2DeSerializeFMUstate"); SYM(do_step, "fmi2DoStep");
    SYM(enter_event, "fmi2EnterEventMode"); SYM(new_discrete, "fmi2NewDiscreteStates");
    SYM(enter_ct, "fmi2EnterContinuousTimeMode"); SYM(completed, "fmi2CompletedIntegratorStep");
    SYM(set_time, "fmi2SetTime"); SYM(set_x, "fmi2SetContinuousStates"); SYM(get_dx, "fmi2GetDerivatives");
    SYM(get_x, "fmi2GetContinuousStates");
#else
    SYM(instantiate_cs, "fmi3InstantiateCoSimulation"); SYM(instantiate_me, "fmi3InstantiateModelExchange");
    SYM(free_instance, "fmi3FreeInstance"); SYM(enter_init, "fmi3EnterInitializationMode");
    SYM(exit_init, "fmi3ExitInitializationMode"); SYM(terminate, "fmi3Terminate"); SYM(reset, "fmi3Reset");
    SYM(debug, "fmi3SetDebugLogging"); SYM(get_real, "fmi3GetFloat64"); SYM(set_real, "fmi3SetFloat64");
    SYM(get_integer, "fmi3GetInt32"); SYM(set_integer, "fmi3SetInt32"); SYM(get_boolean, "fmi3GetBoolean");
    SYM(set_boolean, "fmi3SetBoolean"); SYM(get_string, "fmi3GetString"); SYM(set_string, "fmi3SetString");
    SYM(get_state, "fmi3GetFMUState"); SYM(set_state, "fmi3SetFMUState"); SYM(free_state, "fmi3FreeFMUState");
    SYM(state_size, "fmi3SerializedFMUStateSize"); SYM(serialize, "fmi3SerializeFMUState");
    SYM(deserialize, "fmi3DeserializeFMUState"); SYM(do_step, "fmi3DoStep");
    SYM(enter_event, "fmi3EnterEventMode"); SYM(new_discrete, "fmi3UpdateDiscreteStates");
    SYM(enter_ct, "fmi3EnterContinuousTimeMode"); SYM(completed, "fmi3CompletedIntegratorStep");
    SYM(set_time, "fmi3SetTime"); SYM(set_x, "fmi3SetContinuousStates"); SYM(get_dx, "fmi3GetContinuousStateDerivatives");
    SYM(get_x, "fmi3GetContinuousStates");
    SYM(get_float32, "fmi3GetFloat32"); SYM(set_float32, "fmi3SetFloat32"); SYM(get_int8, "fmi3GetInt8");
    SYM(set_int8, "fmi3SetInt8"); SYM(get_uint8, "fmi3GetUInt8"); SYM(set_uint8, "fmi3SetUInt8");
    SYM(get_int16, "fmi3GetInt16"); SYM(set_int16, "fmi3SetInt16"); SYM(get_uint16, "fmi3GetUInt16");
    SYM(set_uint16, "fmi3SetUInt16"); SYM(get_uint32, "fmi3GetUInt32"); SYM(set_uint32, "fmi3SetUInt32");
    SYM(get_int64, "fmi3GetInt64"); SYM(set_int64, "fmi3SetInt64"); SYM(get_uint64, "fmi3GetUInt64");
    SYM(set_uint64, "fmi3SetUInt64"); SYM(get_binary, "fmi3GetBinary"); SYM(set_binary, "fmi3SetBinary");
#endif
}

static Instance instantiate(Api *api, const char *name)
{
#if RULES_FMI == 2
    return api->instantiate(name, me ? fmi2ModelExchange : fmi2CoSimulation, api->token, api->resources, &callbacks,
                            fmi2False, fmi2True);
#else
    if (me) return api->instantiate_me(name, api->token, api->resources, fmi3False, fmi3True, NULL, logger);
    return api->instantiate_cs(name, api->token, api->resources, fmi3False, fmi3True, fmi3False, fmi3False, NULL, 0, NULL,
                               logger, NULL);
#endif
}

static int enter_init(Api *api, Instance i)
{
#if RULES_FMI == 2
    int s = api->setup(i, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    return s > fmi2Warning ? s : api->enter_init(i);
#else
    return api->enter_init(i, fmi3False, 0.0, 0.0, fmi3False, 0.0);
#endif
}

static int new_discrete(Api *api, Instance i)
{
#if RULES_FMI == 2
    fmi2EventInfo info;
    return api->new_discrete(i, &info);
#else
    fmi3Boolean a, b, c, d, e;
    fmi3Float64 t;
    return api->new_discrete(i, &a, &b, &c, &d, &e, &t);
#endif
}

/* After initialization: co-simulation is in step mode; Model Exchange goes to continuous-time mode. */
static int initialize(Api *api, Instance i)
{
    int s = enter_init(api, i);
    if (s > 1) return s;
    s = api->exit_init(i);
    if (s > 1 || !me) return s;
    s = new_discrete(api, i);
    return s > 1 ? s : api->enter_ct(i);
}

static int do_step(Api *api, Instance i, double t, double h)
{
#if RULES_FMI == 2
    return api->do_step(i, t, h, fmi2True);
#else
    fmi3Boolean a, b, c;
    fmi3Float64 last;
    return api->do_step(i, t, h, fmi3True, &a, &b, &c, &last);
#endif
}

static int get_reals(Api *api, Instance i, const unsigned *vr, size_t n, double *out)
{
#if RULES_FMI == 2
    return api->get_real(i, vr, n, out);
#else
    return api->get_real(i, vr, n, out, n);
#endif
}

static int set_reals(Api *api, Instance i, const unsigned *vr, size_t n, const double *values)
{
#if RULES_FMI == 2
    return api->set_real(i, vr, n, values);
#else
    return api->set_real(i, vr, n, values, n);
#endif
}

static int completed(Api *api, Instance i)
{
#if RULES_FMI == 2
    fmi2Boolean a, b;
    return api->completed(i, fmi2True, &a, &b);
#else
    fmi3Boolean a, b;
    return api->completed(i, fmi3True, &a, &b);
#endif
}

/* ------------------------------------------------------------------------ a run to compare */
#define RUN_STEPS 20
#define STEP 1e-3
/* The values of a short run from initialization (outputs after each step; Model Exchange: the
   derivatives and outputs at a few states), into out (at most 4096); returns how many or -1. */
static int run(Api *api, Instance i, double *out)
{
    int n = 0;
    double x[256], dx[256];
    if (initialize(api, i) > 1) return -1;
    if (!me) {
        for (int k = 0; k < RUN_STEPS; ++k) {
            double u[256];
            for (int j = 0; j < n_inputs; ++j) u[j] = 0.01 * (k + 1) * (j + 1);
            if (n_inputs && set_reals(api, i, real_inputs, (size_t)n_inputs, u) > 1) return -1;
            if (do_step(api, i, k * STEP, STEP) > 1) return -1;
            if (n_outputs && get_reals(api, i, real_outputs, (size_t)n_outputs, out + n) > 1) return -1;
            n += n_outputs;
            if (n > 4096 - 256) break;
        }
        return n;
    }
    if (nx > 256 || api->get_x(i, x, nx) > 1) return -1;
    for (int k = 0; k < RUN_STEPS; ++k) {
        for (size_t j = 0; j < nx; ++j) x[j] += 0.01 * (double)(k + 1);
        if (api->set_time(i, k * STEP) > 1 || api->set_x(i, x, nx) > 1 || api->get_dx(i, dx, nx) > 1) return -1;
        memcpy(out + n, dx, nx * sizeof(double));
        n += (int)nx;
        if (n_outputs && get_reals(api, i, real_outputs, (size_t)n_outputs, out + n) > 1) return -1;
        n += n_outputs;
        if (completed(api, i) > 1) return -1;
        if (n > 4096 - 512) break;
    }
    return n;
}

static double fresh_values[4096];
static int n_fresh = -1;

/* After a refused call: fmiReset and a new run equal a fresh instance's run, bit for bit. */
static const char *reuse(Instance i)
{
    double values[4096];
    int n;
    if (n_fresh < 0 || fmu.reset == NULL || fmu.reset(i) > 1) return "no-reset";
    n = run(&fmu, i, values);
    if (n != n_fresh) return "different";
    return memcmp(values, fresh_values, (size_t)n * sizeof(double)) == 0 ? "same" : "different";
}

/* ------------------------------------------------------------------------ the rules */
typedef int (*RuleFunction)(Instance i, const char **reuse_result);

static Instance instance_for_rule;

static int rule_step_before_initialization(Instance i, const char **r)
{
    int s = do_step(&fmu, i, 0.0, STEP);
    return s;
}
static int rule_step_in_initialization_mode(Instance i, const char **r)
{
    int s;
    enter_init(&fmu, i);
    s = do_step(&fmu, i, 0.0, STEP);
    return s;
}
static int rule_step_after_terminate(Instance i, const char **r)
{
    int s;
    initialize(&fmu, i);
    do_step(&fmu, i, 0.0, STEP);
    fmu.terminate(i);
    s = do_step(&fmu, i, STEP, STEP);
    return s;
}
static int step_with(Instance i, const char **r, double t_offset, double h)
{
    int s;
    initialize(&fmu, i);
    do_step(&fmu, i, 0.0, STEP);
    s = do_step(&fmu, i, STEP + t_offset, h);
    return s;
}
static int rule_step_negative(Instance i, const char **r) { return step_with(i, r, 0.0, -STEP); }
static int rule_step_zero(Instance i, const char **r) { return step_with(i, r, 0.0, 0.0); }
static int rule_step_nan(Instance i, const char **r) { return step_with(i, r, 0.0, NAN); }
static int rule_step_inf(Instance i, const char **r) { return step_with(i, r, 0.0, INFINITY); }
static int rule_step_wrong_point(Instance i, const char **r) { return step_with(i, r, 0.5, STEP); }
static int rule_step_after_error(Instance i, const char **r)
{
    /* FMI: after a call returned Error, only reset, free, the getters and setFMUstate are allowed */
    int s;
    initialize(&fmu, i);
    do_step(&fmu, i, 0.0, -STEP);
    s = do_step(&fmu, i, 0.0, STEP);
    return s;
}
static int rule_set_fixed_after_initialization(Instance i, const char **r)
{
    int s;
    double value = fixed_starts[0];
    initialize(&fmu, i);
    s = set_reals(&fmu, i, fixed_reals, 1, &value);
    return s;
}
static int rule_set_tunable_after_initialization_is_allowed(Instance i, const char **r)
{
    /* co-simulation: in step mode; Model Exchange: in event mode */
    int s;
    double value = tunable_starts[0];
    initialize(&fmu, i);
    if (me) fmu.enter_event(i);
    s = set_reals(&fmu, i, tunable_reals, 1, &value);
    return s;
}
static int rule_set_parameter_in_continuous_time_mode(Instance i, const char **r)
{
    /* Model Exchange: only continuous inputs may change in continuous-time mode */
    int s;
    double value = tunable_starts[0];
    initialize(&fmu, i);
    s = set_reals(&fmu, i, tunable_reals, 1, &value);
    return s;
}
static int rule_set_output(Instance i, const char **r)
{
    int s;
    double value = 0.0;
    initialize(&fmu, i);
    s = set_reals(&fmu, i, real_outputs, 1, &value);
    return s;
}
static int rule_get_unknown_vr(Instance i, const char **r)
{
    int s;
    unsigned vr = 999999;
    double value;
    initialize(&fmu, i);
    s = get_reals(&fmu, i, &vr, 1, &value);
    return s;
}
static int rule_set_unknown_vr(Instance i, const char **r)
{
    int s;
    unsigned vr = 999999;
    double value = 1.0;
    initialize(&fmu, i);
    s = set_reals(&fmu, i, &vr, 1, &value);
    return s;
}
static int rule_get_null_array(Instance i, const char **r)
{
    int s;
    initialize(&fmu, i);
    s = get_reals(&fmu, i, real_outputs, 1, NULL);
    return s;
}
static int rule_enter_initialization_twice(Instance i, const char **r)
{
    int s;
    enter_init(&fmu, i);
    fmu.exit_init(i);
#if RULES_FMI == 2
    s = fmu.enter_init(i);
#else
    s = fmu.enter_init(i, fmi3False, 0.0, 0.0, fmi3False, 0.0);
#endif
    return s;
}
static int rule_set_state_null(Instance i, const char **r)
{
    int s;
    initialize(&fmu, i);
    s = fmu.set_state(i, NULL);
    return s;
}
static int rule_set_state_of_another_fmu(Instance i, const char **r)
{
    int s;
    State state = NULL;
    Instance foreign;
    if (!other.library) return -2;
    foreign = instantiate(&other, "other");
    if (!foreign || initialize(&other, foreign) > 1 || other.get_state(foreign, &state) > 1) return -3;
    initialize(&fmu, i);
    s = fmu.set_state(i, state);
    other.free_state(foreign, &state);
    other.free_instance(foreign);
    return s;
}
/* Serialized: size, then the bytes (into *bytes, malloc'd). */
static int serialized(Instance i, unsigned char **bytes, size_t *size)
{
    State state = NULL;
    initialize(&fmu, i);
    if (!me) do_step(&fmu, i, 0.0, STEP);
    if (fmu.get_state(i, &state) > 1 || fmu.state_size(i, state, size) > 1) return -3;
    *bytes = malloc(*size);
#if RULES_FMI == 2
    if (fmu.serialize(i, state, (fmi2Byte *)*bytes, *size) > 1) return -3;
#else
    if (fmu.serialize(i, state, *bytes, *size) > 1) return -3;
#endif
    fmu.free_state(i, &state);
    return 0;
}
static int deserialize(Instance i, const unsigned char *bytes, size_t size, State *state)
{
#if RULES_FMI == 2
    return fmu.deserialize(i, (const fmi2Byte *)bytes, size, state);
#else
    return fmu.deserialize(i, bytes, size, state);
#endif
}
/* Every 7th byte (at most ~300 of them) with one bit flipped (a state per flip): the worst status over all flips (all
   must be Error); the flip of the first accepted is in the log line. */
static int rule_deserialize_flipped_bit(Instance i, const char **r)
{
    unsigned char *bytes = NULL;
    size_t size = 0;
    int worst = FMI_ERROR;
    if (serialized(i, &bytes, &size)) return -3;
    size_t stride = size / 300 > 7 ? size / 300 : 7;
    for (size_t k = 0; k < size; k += stride) {
        State state = NULL;
        int s;
        bytes[k] ^= (unsigned char)(1u << (k % 8));
        s = deserialize(i, bytes, size, &state);
        bytes[k] ^= (unsigned char)(1u << (k % 8));
        if (s <= 1) {
            fmu.set_state(i, state);   /* and loaded (a sanitizer build reports what that does) */
            fmu.free_state(i, &state);
            snprintf(last_message, sizeof last_message, "byte %lu of %lu with bit %lu flipped was accepted",
                     (unsigned long)k, (unsigned long)size, (unsigned long)(k % 8));
            worst = s;
            break;
        }
        fmu.reset(i);
        initialize(&fmu, i);
    }
    free(bytes);
    return worst;
}
static int rule_deserialize_truncated(Instance i, const char **r)
{
    unsigned char *bytes = NULL;
    size_t size = 0;
    State state = NULL;
    int s;
    if (serialized(i, &bytes, &size)) return -3;
    s = deserialize(i, bytes, size - 1, &state);
    if (s <= 1) fmu.free_state(i, &state);
    free(bytes);
    return s;
}
/* Model Exchange */
static int rule_set_states_before_initialization(Instance i, const char **r)
{
    double x[256] = {0};
    int s = fmu.set_x(i, x, nx);
    return s;
}
static int rule_set_states_wrong_count(Instance i, const char **r)
{
    double x[257] = {0};
    int s;
    initialize(&fmu, i);
    s = fmu.set_x(i, x, nx + 1);
    return s;
}
static int rule_derivatives_null_array(Instance i, const char **r)
{
    int s;
    initialize(&fmu, i);
    s = fmu.get_dx(i, NULL, nx);
    return s;
}
static int rule_completed_step_in_event_mode(Instance i, const char **r)
{
    int s;
    enter_init(&fmu, i);
    fmu.exit_init(i);
    s = completed(&fmu, i);
    return s;
}
static int rule_continuous_time_mode_before_initialization(Instance i, const char **r)
{
    int s = fmu.enter_ct(i);
    return s;
}
static int rule_new_discrete_states_in_continuous_time_mode(Instance i, const char **r)
{
    int s;
    initialize(&fmu, i);
    s = new_discrete(&fmu, i);
    return s;
}

/* ------------------------------------------------------------------------ the typed rules */
static void clean_line(char *text);
/* The rules that concern a variable, checked with each type (FMI 2.0: Real, Integer, Boolean, String; FMI 3.0:
   Float64, Int32, Boolean, String), on a variable of that type with the causality and variability the rule
   needs (none: the rule is not checked with that type). For the Real type, the rules above already check
   the unknown value reference, the NULL array of a getter, an output and the fixed and tunable parameters. */
#if RULES_FMI == 2
#define N_CHECKED_TYPES N_TYPES
static const char *const type_names[N_CHECKED_TYPES] = {"Real", "Integer", "Boolean", "String"};
typedef fmi2Integer IntegerValue;
typedef fmi2Boolean BooleanValue;
typedef fmi2String StringValue;
/* 1 for the types whose variables can be continuous (settable in continuous-time mode) */
static int is_float(int type) { return type == T_REAL; }
#else
/* FMI 3.0's other types: our FMUs declare no variable of them, the unknown value reference rules check them */
enum {
    T_FLOAT32 = N_TYPES, T_INT8, T_UINT8, T_INT16, T_UINT16, T_UINT32, T_INT64, T_UINT64, T_BINARY, N_CHECKED_TYPES
};
static const char *const type_names[N_CHECKED_TYPES] = {"Float64", "Int32", "Boolean", "String", "Float32", "Int8",
                                                        "UInt8", "Int16", "UInt16", "UInt32", "Int64", "UInt64",
                                                        "Binary"};
typedef fmi3Int32 IntegerValue;
typedef fmi3Boolean BooleanValue;
typedef fmi3String StringValue;
static int is_float(int type) { return type == T_REAL || type == T_FLOAT32; }
#endif

/* The values of one call, of one type. */
typedef struct {
    double reals[256];
    IntegerValue integers[256];
    BooleanValue booleans[256];
    StringValue strings[256];
#if RULES_FMI == 3
    fmi3Float32 float32s[256];
    fmi3Int8 int8s[256];
    fmi3UInt8 uint8s[256];
    fmi3Int16 int16s[256];
    fmi3UInt16 uint16s[256];
    fmi3UInt32 uint32s[256];
    fmi3Int64 int64s[256];
    fmi3UInt64 uint64s[256];
    fmi3Binary binaries[256];
    size_t sizes[256];
#endif
} Values;

static void *values_of(Values *values, int type)
{
#if RULES_FMI == 2
    void *const arrays[N_CHECKED_TYPES] = {values->reals, values->integers, values->booleans, values->strings};
#else
    void *const arrays[N_CHECKED_TYPES] = {values->reals, values->integers, values->booleans, values->strings,
                                           values->float32s, values->int8s, values->uint8s, values->int16s,
                                           values->uint16s, values->uint32s, values->int64s, values->uint64s,
                                           values->binaries};
#endif
    return arrays[type];
}

/* values[k] = the value a spec's start text says (a missing start, "-": 0, false, ""). */
static void put_start(Values *values, int type, size_t k, const char *text)
{
    int missing = strcmp(text, "-") == 0;
    switch (type) {
    case T_REAL: values->reals[k] = missing ? 0.0 : atof(text); break;
    case T_INTEGER: values->integers[k] = missing ? 0 : (IntegerValue)atol(text); break;
    case T_BOOLEAN: values->booleans[k] = !missing && (strcmp(text, "true") == 0 || strcmp(text, "1") == 0); break;
    case T_STRING: values->strings[k] = missing ? "" : text; break;
    default: break;   /* FMI 3.0's other types: zeros (static Values) */
    }
}

static int get_typed(Api *api, Instance i, int type, const unsigned *vr, size_t n, void *values)
{
#if RULES_FMI == 2
    switch (type) {
    case T_REAL: return api->get_real(i, vr, n, values);
    case T_INTEGER: return api->get_integer(i, vr, n, values);
    case T_BOOLEAN: return api->get_boolean(i, vr, n, values);
    default: return api->get_string(i, vr, n, values);
    }
#else
    switch (type) {
    case T_REAL: return api->get_real(i, vr, n, values, n);
    case T_INTEGER: return api->get_integer(i, vr, n, values, n);
    case T_BOOLEAN: return api->get_boolean(i, vr, n, values, n);
    case T_STRING: return api->get_string(i, vr, n, values, n);
    case T_FLOAT32: return api->get_float32(i, vr, n, values, n);
    case T_INT8: return api->get_int8(i, vr, n, values, n);
    case T_UINT8: return api->get_uint8(i, vr, n, values, n);
    case T_INT16: return api->get_int16(i, vr, n, values, n);
    case T_UINT16: return api->get_uint16(i, vr, n, values, n);
    case T_UINT32: return api->get_uint32(i, vr, n, values, n);
    case T_INT64: return api->get_int64(i, vr, n, values, n);
    case T_UINT64: return api->get_uint64(i, vr, n, values, n);
    default: { static size_t sizes[256]; return api->get_binary(i, vr, n, sizes, values, n); }
    }
#endif
}

static int set_typed(Api *api, Instance i, int type, const unsigned *vr, size_t n, const void *values)
{
#if RULES_FMI == 2
    switch (type) {
    case T_REAL: return api->set_real(i, vr, n, values);
    case T_INTEGER: return api->set_integer(i, vr, n, values);
    case T_BOOLEAN: return api->set_boolean(i, vr, n, values);
    default: return api->set_string(i, vr, n, values);
    }
#else
    switch (type) {
    case T_REAL: return api->set_real(i, vr, n, values, n);
    case T_INTEGER: return api->set_integer(i, vr, n, values, n);
    case T_BOOLEAN: return api->set_boolean(i, vr, n, values, n);
    case T_STRING: return api->set_string(i, vr, n, values, n);
    case T_FLOAT32: return api->set_float32(i, vr, n, values, n);
    case T_INT8: return api->set_int8(i, vr, n, values, n);
    case T_UINT8: return api->set_uint8(i, vr, n, values, n);
    case T_INT16: return api->set_int16(i, vr, n, values, n);
    case T_UINT16: return api->set_uint16(i, vr, n, values, n);
    case T_UINT32: return api->set_uint32(i, vr, n, values, n);
    case T_INT64: return api->set_int64(i, vr, n, values, n);
    case T_UINT64: return api->set_uint64(i, vr, n, values, n);
    default: { static const size_t sizes[256]; return api->set_binary(i, vr, n, sizes, values, n); }
    }
#endif
}

/* The first variable of a type with a causality ('o', 'i', 'l', 'c', or 'p' with fixed/tunable: 'f', 't';
   's': settable before initialization, an input or a parameter; 'a': any, an output first), or NULL. */
static const Variable *variable_of(int type, char kind)
{
    const char order[] = {'o', 'p', 'i', 'l', 'c'};
    if (kind == 'a') {
        for (size_t k = 0; k < sizeof order; ++k)
            if (variable_of(type, order[k])) return variable_of(type, order[k]);
        return NULL;
    }
    if (kind == 's') return variable_of(type, 'i') ? variable_of(type, 'i') : variable_of(type, 'p');
    if (type >= N_TYPES) return NULL;
    for (int k = 0; k < n_variables[type]; ++k) {
        const Variable *v = &variables[type][k];
        int parameter_kind = kind == 'f' || kind == 't';
        if ((kind == 'f' && v->fixed) || (kind == 't' && v->tunable) || (!parameter_kind && v->causality == kind))
            return v;
    }
    return NULL;
}

/* Gets every variable of a type (the independent variable and locals aside: only what any state allows). */
static int get_all(Instance i, int type)
{
    static Values values;
    unsigned vr[256];
    size_t n = 0;
    for (int k = 0; type < N_TYPES && k < n_variables[type]; ++k)
        if (strchr("opi", variables[type][k].causality)) vr[n++] = variables[type][k].vr;
    return get_typed(&fmu, i, type, vr, n, values_of(&values, type));
}

#define NOT_CHECKED (-100)
enum {
    GET_UNKNOWN, SET_UNKNOWN, GET_NULL, SET_NULL, SET_OUTPUT, SET_LOCAL, SET_CALCULATED, SET_FIXED, SET_TUNABLE,
    SET_INPUT, SET_DISCRETE_IN_CT, GET_BEFORE_INIT, GET_IN_INIT, GET_AFTER_INIT, GET_IN_EVENT, GET_AFTER_TERMINATE,
    GET_AFTER_ERROR, N_TYPED
};
typedef struct {
    const char *id;
    int cs, me;       /* applies to co-simulation / Model Exchange */
    int real;         /* also checked with the Real type (0: a rule above checks it) */
    char needs;       /* the variable it needs (variable_of), 0: none */
} TypedRule;
static const TypedRule typed_rules[N_TYPED] = {
    {"get_unknown_value_reference", 1, 1, 0, 0},
    {"set_unknown_value_reference", 1, 1, 0, 0},
    {"get_null_array", 1, 1, 0, 'a'},
    {"set_null_array", 1, 1, 1, 's'},
    {"set_output", 1, 1, 0, 'o'},
    {"set_local", 1, 1, 1, 'l'},
    {"set_calculated_parameter", 1, 1, 1, 'c'},
    {"set_fixed_parameter_after_initialization", 1, 1, 0, 'f'},
    {"set_tunable_parameter_after_initialization", 1, 1, 0, 't'},
    {"set_input_after_initialization", 1, 1, 1, 'i'},
    {"set_discrete_input_in_continuous_time_mode", 0, 1, 0, 'i'},
    {"get_before_initialization", 1, 1, 1, 'a'},
    {"get_in_initialization_mode", 1, 1, 1, 'a'},
    {"get_after_initialization", 1, 1, 1, 'a'},
    {"get_in_event_mode", 0, 1, 1, 'a'},
    {"get_after_terminate", 1, 1, 1, 'a'},
    {"get_after_error", 1, 1, 1, 'a'},
};

/* The illegal (or, for the allowed ones, legal) call of typed rule `rule` with type `type`, on instance i as
   fmiInstantiate or fmiReset left it; its status. */
static int typed_call(int rule, int type, Instance i)
{
    static Values values;
    unsigned unknown = 999999;
    const Variable *v = typed_rules[rule].needs ? variable_of(type, typed_rules[rule].needs) : NULL;
    void *array = values_of(&values, type);
    double real = 1.0;
    if (v) put_start(&values, type, 0, v->start);
    else put_start(&values, type, 0, "-");
    switch (rule) {
    case GET_UNKNOWN: initialize(&fmu, i); return get_typed(&fmu, i, type, &unknown, 1, array);
    case SET_UNKNOWN:
        /* Model Exchange: the floating-point types in continuous-time mode, the others in event mode (each
           where its setter is allowed: what refuses the call is the value reference) */
        initialize(&fmu, i);
        if (me && !is_float(type)) fmu.enter_event(i);
        return set_typed(&fmu, i, type, &unknown, 1, array);
    case GET_NULL: initialize(&fmu, i); return get_typed(&fmu, i, type, &v->vr, 1, NULL);
    case SET_NULL: return set_typed(&fmu, i, type, &v->vr, 1, NULL);
    case SET_OUTPUT: case SET_LOCAL: case SET_CALCULATED: case SET_FIXED: case SET_TUNABLE: case SET_INPUT:
        /* co-simulation: in step mode; Model Exchange: in event mode (where every type can be set: what refuses
           the call is the variable's causality or variability, not the state) */
        initialize(&fmu, i);
        if (me) fmu.enter_event(i);
        return set_typed(&fmu, i, type, &v->vr, 1, array);
    case SET_DISCRETE_IN_CT:
        /* only continuous-time inputs change in continuous-time mode (FMI 2.0: no fmi2SetInteger/Boolean/String) */
        initialize(&fmu, i);
        return set_typed(&fmu, i, type, &v->vr, 1, array);
    case GET_BEFORE_INIT: return get_all(i, type);
    case GET_IN_INIT: enter_init(&fmu, i); return get_all(i, type);
    case GET_AFTER_INIT: initialize(&fmu, i); if (!me) do_step(&fmu, i, 0.0, STEP); return get_all(i, type);
    case GET_IN_EVENT: initialize(&fmu, i); fmu.enter_event(i); return get_all(i, type);
    case GET_AFTER_TERMINATE:
        initialize(&fmu, i);
        if (!me) do_step(&fmu, i, 0.0, STEP);
        fmu.terminate(i);
        return get_all(i, type);
    default: /* GET_AFTER_ERROR: after a refused call (an unknown value reference) */
        initialize(&fmu, i);
        set_reals(&fmu, i, &unknown, 1, &real);
        return get_all(i, type);
    }
}

/* Every typed rule with every type in one child and one instance (fmiReset before each, which FMI allows in
   every state; the reuse check after each): a line per rule and type, "RULE <rule>.<type> ...". */
static int run_typed(int start)
{
    Instance i = instantiate(&fmu, "typed");
    int first = 1;
    if (!i) { printf("RULE typed_rules status=instantiate-failed\n"); return 0; }
    for (int k = start; k < N_TYPED * N_CHECKED_TYPES; ++k) {
        int rule = k / N_CHECKED_TYPES, type = k % N_CHECKED_TYPES;
        if ((me && !typed_rules[rule].me) || (!me && !typed_rules[rule].cs)) continue;
        {
            char message[4096];
            const char *r = "-";
            int s;
            if (type == T_REAL && !typed_rules[rule].real) continue;
            if (typed_rules[rule].needs && !variable_of(type, typed_rules[rule].needs)) continue;
            printf("BEGIN %d %s.%s\n", k, typed_rules[rule].id, type_names[type]);
            fflush(stdout);
            if (!first && (fmu.reset == NULL || fmu.reset(i) > 1)) {
                printf("RULE %s.%s status=-3 reuse=- log=fmiReset failed before the rule\n", typed_rules[rule].id,
                       type_names[type]);
                continue;
            }
            first = 0;
            last_message[0] = '\0';
            s = typed_call(rule, type, i);
            snprintf(message, sizeof message, "%s", last_message);
            clean_line(message);
            r = reuse(i);
            printf("RULE %s.%s status=%d reuse=%s log=%s\n", typed_rules[rule].id, type_names[type], s, r, message);
            fflush(stdout);
        }
    }
    fmu.free_instance(i);
    return 0;
}

/* NULL instance: each function in its own child; Error (or nothing, for the void ones). */
static int null_instance_call(int which)
{
    unsigned vr = 0;
    double value = 0.0;
    State state = NULL;
    size_t size = 0;
    switch (which) {
    case 0: return do_step(&fmu, NULL, 0.0, STEP);
#if RULES_FMI == 2
    case 1: return fmu.setup(NULL, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    case 2: return fmu.enter_init(NULL);
#else
    case 1: return FMI_ERROR;   /* FMI 3.0 has no SetupExperiment */
    case 2: return fmu.enter_init(NULL, fmi3False, 0.0, 0.0, fmi3False, 0.0);
#endif
    case 3: return fmu.exit_init(NULL);
    case 4: return fmu.terminate(NULL);
    case 5: return fmu.reset(NULL);
    case 6: return fmu.debug(NULL, 1, 0, NULL);
    case 7: return get_reals(&fmu, NULL, &vr, 1, &value);
    case 8: return set_reals(&fmu, NULL, &vr, 1, &value);
    case 9: return fmu.get_state(NULL, &state);
    case 10: return fmu.set_state(NULL, state);
    case 11: return fmu.free_state(NULL, &state);
    case 12: return fmu.state_size(NULL, state, &size);
    case 13: fmu.free_instance(NULL); return FMI_ERROR;
    case 14: return me ? fmu.set_time(NULL, 0.0) : FMI_ERROR;
    case 15: return me ? fmu.set_x(NULL, &value, 1) : FMI_ERROR;
    case 16: return me ? fmu.get_dx(NULL, &value, 1) : FMI_ERROR;
    case 17: return me ? completed(&fmu, NULL) : FMI_ERROR;
    case 18: return me ? fmu.enter_ct(NULL) : FMI_ERROR;
    default: return me ? fmu.enter_event(NULL) : FMI_ERROR;
    }
}
static const char *const null_names[] = {"DoStep", "SetupExperiment", "EnterInitializationMode",
    "ExitInitializationMode", "Terminate", "Reset", "SetDebugLogging", "GetReal", "SetReal", "GetFMUstate",
    "SetFMUstate", "FreeFMUstate", "SerializedFMUstateSize", "FreeInstance", "SetTime", "SetContinuousStates",
    "GetDerivatives", "CompletedIntegratorStep", "EnterContinuousTimeMode", "EnterEventMode"};

typedef struct {
    const char *id;
    RuleFunction function;
    int cs, me;           /* applies to co-simulation / Model Exchange */
    int needs;            /* 1: a fixed Real parameter, 2: a tunable one, 3: an output, 4: a state */
} Rule;

static const Rule rules[] = {
    {"step_before_initialization", rule_step_before_initialization, 1, 0, 0},
    {"step_in_initialization_mode", rule_step_in_initialization_mode, 1, 0, 0},
    {"step_after_terminate", rule_step_after_terminate, 1, 0, 0},
    {"step_negative", rule_step_negative, 1, 0, 0},
    {"step_zero", rule_step_zero, 1, 0, 0},
    {"step_nan", rule_step_nan, 1, 0, 0},
    {"step_inf", rule_step_inf, 1, 0, 0},
    {"step_wrong_communication_point", rule_step_wrong_point, 1, 0, 0},
    {"step_after_error", rule_step_after_error, 1, 0, 0},
    {"set_fixed_parameter_after_initialization", rule_set_fixed_after_initialization, 1, 1, 1},
    {"set_tunable_parameter_after_initialization", rule_set_tunable_after_initialization_is_allowed, 1, 1, 2},
    {"set_parameter_in_continuous_time_mode", rule_set_parameter_in_continuous_time_mode, 0, 1, 2},
    {"set_output", rule_set_output, 1, 1, 3},
    {"get_unknown_value_reference", rule_get_unknown_vr, 1, 1, 0},
    {"set_unknown_value_reference", rule_set_unknown_vr, 1, 1, 0},
    {"get_null_array", rule_get_null_array, 1, 1, 3},
    {"enter_initialization_twice", rule_enter_initialization_twice, 1, 1, 0},
    {"set_state_null", rule_set_state_null, 1, 1, 0},
    {"set_state_of_another_fmu", rule_set_state_of_another_fmu, 1, 1, 0},
    {"deserialize_flipped_bit", rule_deserialize_flipped_bit, 1, 1, 0},
    {"deserialize_truncated", rule_deserialize_truncated, 1, 1, 0},
    {"set_states_before_initialization", rule_set_states_before_initialization, 0, 1, 0},
    {"set_states_wrong_count", rule_set_states_wrong_count, 0, 1, 0},
    {"derivatives_null_array", rule_derivatives_null_array, 0, 1, 4},
    {"completed_integrator_step_in_event_mode", rule_completed_step_in_event_mode, 0, 1, 0},
    {"continuous_time_mode_before_initialization", rule_continuous_time_mode_before_initialization, 0, 1, 0},
    {"new_discrete_states_in_continuous_time_mode", rule_new_discrete_states_in_continuous_time_mode, 0, 1, 0},
};

static void clean_line(char *text)
{
    for (char *c = text; *c; ++c)
        if (*c == '\n' || *c == '\r') *c = ' ';
}

/* A child still running after this many seconds hangs ($FMI_RULES_TIMEOUT, default 10). */
static unsigned hang_seconds = 10;

/* Runs body(argument) in a child (its stdout into out, at most size - 1 bytes); returns its wait status. */
static int spawn(int (*body)(int), int argument, char *out, size_t size)
{
    int pipe_ends[2], status;
    size_t length = 0;
    ssize_t n;
    pid_t pid;
    fflush(stdout);
    if (pipe(pipe_ends) != 0) { perror("pipe"); exit(2); }
    pid = fork();
    if (pid == 0) {
        close(pipe_ends[0]);
        dup2(pipe_ends[1], 1);
        alarm(hang_seconds);
        _exit(body(argument));
    }
    close(pipe_ends[1]);
    while (length < size - 1 && (n = read(pipe_ends[0], out + length, size - 1 - length)) > 0) length += (size_t)n;
    close(pipe_ends[0]);
    out[length] = '\0';
    waitpid(pid, &status, 0);
    return status;
}

/* Runs body in a child; prints the child's line, or its crash or hang. */
static void in_child(const char *id, int (*body)(int), int argument)
{
    char line[6000];
    int status = spawn(body, argument, line, sizeof line);
    if (WIFSIGNALED(status)) {
        printf("RULE %s %s=%d\n", id, WTERMSIG(status) == SIGALRM ? "hang" : "crash", WTERMSIG(status));
    } else if (WEXITSTATUS(status) != 0) {
        printf("RULE %s exit=%d %s\n", id, WEXITSTATUS(status), line);
    } else {
        fputs(line, stdout);
    }
}

/* The typed rules, all in one child (run_typed); a rule that crashes or hangs it is reported as that rule's
   result ("BEGIN <k> <id>" lines say which rule runs) and a new child goes on with the next. */
static void typed_rules_in_children(void)
{
    static char out[200000];
    int start = 0;
    while (start < N_TYPED * N_CHECKED_TYPES) {
        int status = spawn(run_typed, start, out, sizeof out), current = -1, finished = 1;
        char current_id[200] = "typed_rules";
        for (char *line = strtok(out, "\n"); line; line = strtok(NULL, "\n")) {
            int k, offset = 0;
            if (sscanf(line, "BEGIN %d %n", &k, &offset) == 1) {
                current = k;
                finished = 0;
                snprintf(current_id, sizeof current_id, "%s", line + offset);
                continue;
            }
            finished = 1;
            puts(line);
        }
        if (WIFEXITED(status) && WEXITSTATUS(status) == 0) break;
        if (WIFSIGNALED(status))
            printf("RULE %s %s=%d\n", finished ? "typed_rules" : current_id,
                   WTERMSIG(status) == SIGALRM ? "hang" : "crash", WTERMSIG(status));
        else
            printf("RULE %s exit=%d\n", finished ? "typed_rules" : current_id, WEXITSTATUS(status));
        if (current < 0 || finished) break;
        start = current + 1;
    }
}

static int run_rule(int k)
{
    const char *r = "-";
    Instance i = instantiate(&fmu, "rules");
    int s;
    if (!i) { printf("RULE %s status=instantiate-failed\n", rules[k].id); return 0; }
    instance_for_rule = i;
    last_message[0] = '\0';
    s = rules[k].function(i, &r);
    {
        /* the log line of the refusal itself: taken before reuse() logs anything */
        char message[4096];
        snprintf(message, sizeof message, "%s", last_message);
        clean_line(message);
        if (s >= 0) r = reuse(i);
        printf("RULE %s status=%d reuse=%s log=%s\n", rules[k].id, s, r, message);
    }
    fflush(stdout);
    return 0;
}

/* 1 if the function null_instance_call(which) calls is exported by the FMU. */
static int has_function(int which)
{
    void *const pointers[] = {(void *)fmu.do_step,
#if RULES_FMI == 2
                              (void *)fmu.setup,
#else
                              (void *)fmu.enter_init,
#endif
                              (void *)fmu.enter_init, (void *)fmu.exit_init, (void *)fmu.terminate,
                              (void *)fmu.reset, (void *)fmu.debug, (void *)fmu.get_real, (void *)fmu.set_real,
                              (void *)fmu.get_state, (void *)fmu.set_state, (void *)fmu.free_state,
                              (void *)fmu.state_size, (void *)fmu.free_instance, (void *)fmu.set_time,
                              (void *)fmu.set_x, (void *)fmu.get_dx, (void *)fmu.completed, (void *)fmu.enter_ct,
                              (void *)fmu.enter_event};
    return pointers[which] != NULL;
}

static int run_null(int which)
{
    int s;
    if (!has_function(which)) {
        printf("RULE null_instance_%s status=absent reuse=- log=\n", null_names[which]);
        fflush(stdout);
        return 0;
    }
    s = null_instance_call(which);
    printf("RULE null_instance_%s status=%d reuse=- log=\n", null_names[which], s);
    fflush(stdout);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc != 5 && argc != 7) {
        fprintf(stderr, "usage: %s LIBRARY TOKEN cs|me SPEC [OTHER_LIBRARY OTHER_TOKEN]\n", argv[0]);
        return 2;
    }
    token = argv[2];
    me = strcmp(argv[3], "me") == 0;
    read_spec(argv[4]);
    if (getenv("FMI_RULES_TIMEOUT")) hang_seconds = (unsigned)atoi(getenv("FMI_RULES_TIMEOUT"));
    resources = getenv("FMI_RULES_RESOURCES") ? getenv("FMI_RULES_RESOURCES") : "file:///nowhere";
    load(&fmu, argv[1], token, resources);
    if (argc == 7) load(&other, argv[5], argv[6], getenv("FMI_RULES_OTHER_RESOURCES") ? getenv("FMI_RULES_OTHER_RESOURCES") : "file:///nowhere");
    {
        Instance fresh = instantiate(&fmu, "fresh");
        if (fresh) {
            n_fresh = run(&fmu, fresh, fresh_values);
            fmu.free_instance(fresh);
        }
        printf("FRESH values=%d\n", n_fresh);
    }
    for (int k = 0; k < (int)(sizeof rules / sizeof *rules); ++k) {
        if ((me && !rules[k].me) || (!me && !rules[k].cs)) continue;
        if ((rules[k].needs == 1 && n_fixed == 0) || (rules[k].needs == 2 && n_tunable == 0) ||
            (rules[k].needs == 3 && n_outputs == 0) || (rules[k].needs == 4 && nx == 0))
            continue;
        in_child(rules[k].id, run_rule, k);
    }
    typed_rules_in_children();
    for (int k = 0; k < (int)(sizeof null_names / sizeof *null_names); ++k) {
        char id[100];
        snprintf(id, sizeof id, "null_instance_%s", null_names[k]);
        in_child(id, run_null, k);
    }
    return 0;
}
