/*
 * A call-sequence fuzzer for FMUs (issue 25): drives one FMU binary through random but mostly
 * well-formed FMI calls, mixed with the illegal calls an importer makes (calls out of order, NULL
 * instances and arrays, unknown value references, NaN/Inf/huge values, steps of h <= 0 or NaN,
 * wrong communication points, wrong sizes, FMU states with flipped bits, states of a freed or
 * another instance), for a bounded number of calls from a seed.
 *
 * Built with -DFUZZ_FMI=2 or -DFUZZ_FMI=3 against that version's headers, together with an FMU
 * binary built from its sources/ under -fsanitize=address,undefined -fno-sanitize-recover=all
 * (tests/test_fmi_fuzz.py, benchmarks/fmi_fuzz.py): a sanitizer report or a crash ends the
 * process with a non-zero code. Besides that, what FMI itself demands is checked, and a violation
 * printed as "FINDING: ..." with exit code 3:
 *   - a function given a NULL instance returns Error (FMI 2.0: fmi2Error; FMI 3.0: fmi3Error);
 *   - a serialized state with one flipped bit is refused (Error), never loaded;
 *   - a call the FMU's state does not allow returns Error.
 * At the end every instance and FMU state is freed (LeakSanitizer reports what is left).
 *
 * usage: fmi_fuzz LIBRARY TOKEN cs|me SEED CALLS SPEC
 *   SPEC: a file, one variable a line: "<R|I|B|S> <vr> <p|i|o|c|l|x> <start>" (type, value
 *   reference, causality: parameter, input, output, calculated parameter, local, independent;
 *   the start value, "-" if none), and the lines "nx <n>", "nz <n>" (Model Exchange sizes).
 * Prints "calls <n> instances <n> states <n> refusals <n> steps <n>" at the end, exit code 0.
 */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if FUZZ_FMI == 2
#include "fmi2Functions.h"
#else
#include "fmi3Functions.h"
#endif

/* ------------------------------------------------------------------------ randomness */
static uint64_t rng_state;
static uint64_t next_u64(void)
{
    /* splitmix64 */
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
static unsigned below(unsigned n) { return n ? (unsigned)(next_u64() % n) : 0u; }
static int chance(unsigned percent) { return below(100) < percent; }
static double uniform(void) { return (double)(next_u64() >> 11) * (1.0 / 9007199254740992.0); }

/* A double: mostly ordinary, sometimes NaN, Inf, huge, tiny, negative zero. */
static double any_double(double start)
{
    switch (below(12)) {
    case 0: return NAN;
    case 1: return chance(50) ? INFINITY : -INFINITY;
    case 2: return chance(50) ? 1e308 : -1e308;
    case 3: return chance(50) ? 5e-324 : -0.0;
    case 4: return (double)(int64_t)next_u64();
    case 5: case 6: return start;
    default: return (uniform() - 0.5) * pow(10.0, (double)below(7) - 2.0);
    }
}
static int any_int(void)
{
    switch (below(6)) {
    case 0: return (int)0x7FFFFFFF;
    case 1: return (int)(-0x7FFFFFFF - 1);
    case 2: return -1;
    default: return (int)below(6);
    }
}

/* A string: its start value, a piece of it, numbers and separators, or garbage. */
static char string_buffers[8][512];
static int string_slot;
static const char *any_string(const char *start)
{
    static const char alphabet[] = "0123456789.-+eE;, \tnaifNAIF[]()+_xyz\x01\xff";
    char *out = string_buffers[string_slot++ % 8];
    unsigned n;
    switch (below(6)) {
    case 0: case 1: return start ? start : "";
    case 2: return "";
    case 3:
        if (start) {
            n = (unsigned)strlen(start);
            n = n ? below(n + 1) : 0;
            memcpy(out, start, n);
            out[n] = '\0';
            return out;
        }
        /* fall through */
    default:
        n = below(chance(10) ? 500 : 40);
        for (unsigned k = 0; k < n; ++k) out[k] = alphabet[below((unsigned)sizeof alphabet - 1)];
        out[n] = '\0';
        return out;
    }
}

/* ------------------------------------------------------------------------ the FMU's variables */
typedef struct {
    char type;          /* R I B S */
    unsigned vr;
    char causality;     /* p i o c l x */
    double start;
    char *start_text;   /* String start (or NULL) */
} Variable;
static Variable variables[4096];
static int n_variables;
static size_t nx, nz;

static void read_spec(const char *path)
{
    char line[70000];
    FILE *file = fopen(path, "r");
    if (!file) { perror(path); exit(2); }
    while (fgets(line, sizeof line, file)) {
        char type, causality;
        unsigned vr;
        int offset = 0;
        unsigned long n;
        line[strcspn(line, "\n")] = '\0';
        if (sscanf(line, "nx %lu", &n) == 1) { nx = n; continue; }
        if (sscanf(line, "nz %lu", &n) == 1) { nz = n; continue; }
        if (sscanf(line, "%c %u %c %n", &type, &vr, &causality, &offset) < 3 || n_variables >= 4096) continue;
        Variable *v = &variables[n_variables++];
        v->type = type;
        v->vr = vr;
        v->causality = causality;
        v->start = type == 'S' ? 0.0 : atof(line + offset);
        v->start_text = NULL;
        if (type == 'S' && strcmp(line + offset, "-") != 0) {
            v->start_text = malloc(strlen(line + offset) + 1);
            strcpy(v->start_text, line + offset);
        }
    }
    fclose(file);
}

/* Value references of type `type`: mostly real ones, sometimes unknown ones. */
static size_t pick_vrs(char type, unsigned *vrs, const Variable **of, size_t most)
{
    size_t n = below((unsigned)most + 1), k = 0;
    int of_type[4096], count = 0;
    for (int i = 0; i < n_variables; ++i)
        if (variables[i].type == type) of_type[count++] = i;
    for (k = 0; k < n; ++k) {
        if (count == 0 || chance(3)) {
            vrs[k] = chance(50) ? (unsigned)below(100000) : 0xFFFFFFFFu - below(3);
            of[k] = NULL;
        } else {
            const Variable *v = &variables[of_type[below((unsigned)count)]];
            vrs[k] = v->vr;
            of[k] = v;
        }
    }
    return n;
}

/* ------------------------------------------------------------------------ bookkeeping */
static unsigned long calls, instances_made, states_made, refusals, steps;
static const char *library_path;

static void finding(const char *what, const char *function)
{
    printf("FINDING: %s: %s (seed call %lu)\n", function, what, calls);
    fflush(stdout);
    exit(3);
}

/* The logger: formats the message (as a tool would) into a buffer. */
static char last_message[4096];
#if FUZZ_FMI == 2
static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    va_list args;
    (void)env; (void)name; (void)status; (void)category;
    va_start(args, message);
    vsnprintf(last_message, sizeof last_message, message, args);
    va_end(args);
}
#else
static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env; (void)status; (void)category;
    snprintf(last_message, sizeof last_message, "%s", message ? message : "");
}
#endif

static void *library;
static void *symbol(const char *name)
{
    void *f = dlsym(library, name);
    return f;
}
#define LOAD(NAME) NAME##TYPE *NAME = (NAME##TYPE *)symbol(#NAME)

/* Our model of the FMU's state (FMI's): what the fuzzer believes after each status. */
enum { NONE, INSTANTIATED, INIT, RUNNING, TERMINATED, ERROR_STATE };

#define N_STATES 4

int main(int argc, char **argv)
{
    if (argc != 7) {
        fprintf(stderr, "usage: %s LIBRARY TOKEN cs|me SEED CALLS SPEC\n", argv[0]);
        return 2;
    }
    library_path = argv[1];
    const char *token = argv[2];
    const int me = strcmp(argv[3], "me") == 0;
    rng_state = strtoull(argv[4], NULL, 10);
    const unsigned long budget = strtoul(argv[5], NULL, 10);
    read_spec(argv[6]);
    library = dlopen(library_path, RTLD_NOW | RTLD_LOCAL);
    if (!library) { fprintf(stderr, "%s\n", dlerror()); return 2; }

#if FUZZ_FMI == 2
    LOAD(fmi2Instantiate); LOAD(fmi2FreeInstance); LOAD(fmi2SetupExperiment); LOAD(fmi2EnterInitializationMode);
    LOAD(fmi2ExitInitializationMode); LOAD(fmi2Terminate); LOAD(fmi2Reset); LOAD(fmi2SetDebugLogging);
    LOAD(fmi2GetReal); LOAD(fmi2GetInteger); LOAD(fmi2GetBoolean); LOAD(fmi2GetString);
    LOAD(fmi2SetReal); LOAD(fmi2SetInteger); LOAD(fmi2SetBoolean); LOAD(fmi2SetString);
    LOAD(fmi2GetFMUstate); LOAD(fmi2SetFMUstate); LOAD(fmi2FreeFMUstate); LOAD(fmi2SerializedFMUstateSize);
    LOAD(fmi2SerializeFMUstate); LOAD(fmi2DeSerializeFMUstate);
    LOAD(fmi2DoStep); LOAD(fmi2GetRealStatus); LOAD(fmi2GetBooleanStatus);
    LOAD(fmi2EnterEventMode); LOAD(fmi2NewDiscreteStates); LOAD(fmi2EnterContinuousTimeMode);
    LOAD(fmi2CompletedIntegratorStep); LOAD(fmi2SetTime); LOAD(fmi2SetContinuousStates); LOAD(fmi2GetDerivatives);
    LOAD(fmi2GetEventIndicators); LOAD(fmi2GetContinuousStates); LOAD(fmi2GetNominalsOfContinuousStates);
    typedef fmi2Component Instance;
    typedef fmi2FMUstate State;
    typedef fmi2Status Status;
    const Status ERROR = fmi2Error;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
#define INSTANTIATE(NAME, TOKEN) \
    fmi2Instantiate(NAME, me ? fmi2ModelExchange : fmi2CoSimulation, TOKEN, "file:///nowhere", &callbacks, 0, 1)
#define ENTER_INIT(I, T) (fmi2SetupExperiment(I, 0, 0.0, T, 0, 0.0) <= fmi2Warning ? fmi2EnterInitializationMode(I) : fmi2Error)
#else
    LOAD(fmi3InstantiateCoSimulation); LOAD(fmi3InstantiateModelExchange); LOAD(fmi3FreeInstance);
    LOAD(fmi3EnterInitializationMode); LOAD(fmi3ExitInitializationMode); LOAD(fmi3Terminate); LOAD(fmi3Reset);
    LOAD(fmi3SetDebugLogging);
    LOAD(fmi3GetFloat64); LOAD(fmi3GetInt32); LOAD(fmi3GetBoolean); LOAD(fmi3GetString);
    LOAD(fmi3SetFloat64); LOAD(fmi3SetInt32); LOAD(fmi3SetBoolean); LOAD(fmi3SetString);
    LOAD(fmi3GetFMUState); LOAD(fmi3SetFMUState); LOAD(fmi3FreeFMUState); LOAD(fmi3SerializedFMUStateSize);
    LOAD(fmi3SerializeFMUState); LOAD(fmi3DeserializeFMUState); LOAD(fmi3DoStep);
    LOAD(fmi3EnterEventMode); LOAD(fmi3UpdateDiscreteStates); LOAD(fmi3EnterContinuousTimeMode);
    LOAD(fmi3CompletedIntegratorStep); LOAD(fmi3SetTime); LOAD(fmi3SetContinuousStates);
    LOAD(fmi3GetContinuousStateDerivatives); LOAD(fmi3GetEventIndicators); LOAD(fmi3GetContinuousStates);
    LOAD(fmi3GetNominalsOfContinuousStates);
    typedef fmi3Instance Instance;
    typedef fmi3FMUState State;
    typedef fmi3Status Status;
    const Status ERROR = fmi3Error;
#define INSTANTIATE(NAME, TOKEN)                                                                        \
    (me ? fmi3InstantiateModelExchange(NAME, TOKEN, "/nowhere/", 0, 1, NULL, logger)                    \
        : fmi3InstantiateCoSimulation(NAME, TOKEN, "/nowhere/", 0, 1, 0, 0, NULL, 0, NULL, logger, NULL))
#define ENTER_INIT(I, T) fmi3EnterInitializationMode(I, 0, 0.0, T, 0, 0.0)
#endif

    Instance instance = NULL;
    State states[N_STATES] = {NULL};
    int state_modes[N_STATES];          /* the FMI state and time each FMU state was taken in */
    double state_times[N_STATES];
    int mode = NONE;
    double time = 0.0, start_time = 0.0;
    unsigned vrs[64];
    const Variable *of[64];
    double reals[64];
    int ints[64];
    char bools[64];
    const char *texts[64];
    double x[256], dx[256], z[256];
    unsigned char *bytes = NULL;
    size_t bytes_size = 0;
    Status s;

    while (calls < budget) {
        if (instance == NULL) {
            /* sometimes a wrong token (the instance must then be NULL) */
            Instance made = INSTANTIATE("fuzz", chance(5) ? "{not-this-fmu}" : token);
            ++calls;
            if (made == NULL) continue;
            instance = made;
            ++instances_made;
            mode = INSTANTIATED;
            time = 0.0;
            continue;
        }
        unsigned action = below(100);
        /* a call with a NULL instance must be Error (and never crash) */
        if (action < 2) {
            ++calls;
            switch (below(6)) {
#if FUZZ_FMI == 2
            case 0: if (fmi2DoStep && fmi2DoStep(NULL, 0.0, 0.1, 1) != ERROR) finding("NULL instance accepted", "fmi2DoStep"); break;
            case 1: if (fmi2SetupExperiment(NULL, 0, 0, 0, 0, 0) != ERROR) finding("NULL instance accepted", "fmi2SetupExperiment"); break;
            case 2: if (fmi2SetDebugLogging(NULL, 1, 0, NULL) != ERROR) finding("NULL instance accepted", "fmi2SetDebugLogging"); break;
            case 3: if (fmi2GetReal(NULL, vrs, 0, reals) != ERROR) finding("NULL instance accepted", "fmi2GetReal"); break;
            case 4: if (fmi2Reset(NULL) != ERROR) finding("NULL instance accepted", "fmi2Reset"); break;
            default: fmi2FreeInstance(NULL); break;
#else
            case 0: {
                fmi3Boolean a, b, c; fmi3Float64 t;
                if (fmi3DoStep && fmi3DoStep(NULL, 0.0, 0.1, 1, &a, &b, &c, &t) != ERROR) finding("NULL instance accepted", "fmi3DoStep");
                break;
            }
            case 1: if (fmi3EnterInitializationMode(NULL, 0, 0, 0, 0, 0) != ERROR) finding("NULL instance accepted", "fmi3EnterInitializationMode"); break;
            case 2: if (fmi3SetDebugLogging(NULL, 1, 0, NULL) != ERROR) finding("NULL instance accepted", "fmi3SetDebugLogging"); break;
            case 3: if (fmi3GetFloat64(NULL, vrs, 0, reals, 0) != ERROR) finding("NULL instance accepted", "fmi3GetFloat64"); break;
            case 4: if (fmi3Reset(NULL) != ERROR) finding("NULL instance accepted", "fmi3Reset"); break;
            default: fmi3FreeInstance(NULL); break;
#endif
            }
            continue;
        }
        /* the life cycle: mostly the next legal call, sometimes any */
        if (action < 40) {
            unsigned which = chance(85) ? (unsigned)mode : below(6);
            ++calls;
            switch (which) {
            case INSTANTIATED:
                start_time = chance(80) ? 0.0 : any_double(0.0);
                s = ENTER_INIT(instance, start_time);
                if (mode == INSTANTIATED && s < ERROR) { mode = INIT; time = start_time; }
                else if (mode != INSTANTIATED && s != ERROR) finding("enter initialization mode accepted out of state", "EnterInitializationMode");
                else if (s >= ERROR) (void)(mode = ERROR_STATE, ++refusals);
                break;
            case INIT:
#if FUZZ_FMI == 2
                s = fmi2ExitInitializationMode(instance);
#else
                s = fmi3ExitInitializationMode(instance);
#endif
                if (mode == INIT && s < ERROR) mode = RUNNING;
                else if (mode != INIT && s != ERROR) finding("exit initialization mode accepted out of state", "ExitInitializationMode");
                else (void)(mode = ERROR_STATE, ++refusals);
                if (mode == RUNNING && me) {
#if FUZZ_FMI == 2
                    fmi2EventInfo info;
                    if (fmi2NewDiscreteStates(instance, &info) >= ERROR || fmi2EnterContinuousTimeMode(instance) >= ERROR)
                        (void)(mode = ERROR_STATE, ++refusals);
#else
                    fmi3Boolean a, b, c, d, e; fmi3Float64 t;
                    if (fmi3UpdateDiscreteStates(instance, &a, &b, &c, &d, &e, &t) >= ERROR ||
                        fmi3EnterContinuousTimeMode(instance) >= ERROR)
                        (void)(mode = ERROR_STATE, ++refusals);
#endif
                    calls += 2;
                }
                break;
            case RUNNING:
                if (chance(97)) {
                    /* a step (co-simulation) or an integrator step (Model Exchange) */
                    double h = chance(92) ? 1e-3 * (1 + below(20)) : any_double(-1.0);
                    double t = chance(95) ? time : any_double(time);
                    if (!me) {
#if FUZZ_FMI == 2
                        s = fmi2DoStep(instance, t, h, fmi2True);
#else
                        fmi3Boolean a, b, c; fmi3Float64 last;
                        s = fmi3DoStep(instance, t, h, fmi3True, &a, &b, &c, &last);
#endif
                        /* FMI lets the FMU accept a point within a small relative epsilon of its time */
                        int legal = mode == RUNNING && h > 0.0 && isfinite(h) &&
                                    !(fabs(t - time) > 1e-6 * fmax(1.0, fabs(time)));
                        if (!legal && s != ERROR) {
                            printf("doStep(t = %.17g, h = %.17g) in our state %d, time %.17g\n", t, h, mode, time);
                            finding("an illegal doStep was accepted", "DoStep");
                        }
                        if (s < ERROR) { time = t + h; ++steps; }
                        else (void)(mode = ERROR_STATE, ++refusals);
                    } else {
                        size_t n = chance(95) ? nx : below(300);
                        if (n > 256) n = 256;
                        for (size_t k = 0; k < n; ++k) x[k] = chance(97) ? uniform() - 0.5 : any_double(0.0);
#if FUZZ_FMI == 2
                        fmi2Boolean enter, stop;
                        s = fmi2SetTime(instance, time + h);
                        if (s < ERROR) s = fmi2SetContinuousStates(instance, x, n);
                        if (s < ERROR) s = fmi2GetDerivatives(instance, dx, n);
                        if (s < ERROR && nz) s = fmi2GetEventIndicators(instance, z, nz);
                        if (s < ERROR) s = fmi2CompletedIntegratorStep(instance, fmi2True, &enter, &stop);
#else
                        fmi3Boolean enter, stop;
                        s = fmi3SetTime(instance, time + h);
                        if (s < ERROR) s = fmi3SetContinuousStates(instance, x, n);
                        if (s < ERROR) s = fmi3GetContinuousStateDerivatives(instance, dx, n);
                        if (s < ERROR && nz) s = fmi3GetEventIndicators(instance, z, nz);
                        if (s < ERROR) s = fmi3CompletedIntegratorStep(instance, fmi3True, &enter, &stop);
#endif
                        calls += 4;
                        if (s < ERROR) { time += h; ++steps; }
                        else (void)(mode = ERROR_STATE, ++refusals);
                    }
                } else {
#if FUZZ_FMI == 2
                    s = fmi2Terminate(instance);
#else
                    s = fmi3Terminate(instance);
#endif
                    if (mode == RUNNING && s < ERROR) mode = TERMINATED;
                    else (void)(mode = ERROR_STATE, ++refusals);
                }
                break;
            case TERMINATED:
            case ERROR_STATE:
            default:
                if (chance(70)) {
#if FUZZ_FMI == 2
                    s = fmi2Reset(instance);
#else
                    s = fmi3Reset(instance);
#endif
                    mode = s < ERROR ? INSTANTIATED : ERROR_STATE;
                    time = 0.0;
                } else {
                    /* free the instance (its states stay valid only for it: free them first) */
                    for (int k = 0; k < N_STATES; ++k)
                        if (states[k]) {
#if FUZZ_FMI == 2
                            fmi2FreeFMUstate(instance, &states[k]);
#else
                            fmi3FreeFMUState(instance, &states[k]);
#endif
                            states[k] = NULL;
                        }
#if FUZZ_FMI == 2
                    fmi2FreeInstance(instance);
#else
                    fmi3FreeInstance(instance);
#endif
                    instance = NULL;
                    mode = NONE;
                }
                break;
            }
            continue;
        }
        /* getters and setters of every type */
        if (action < 75) {
            char type = "RIBS"[below(4)];
            int set = chance(50);
            int legal = chance(80);   /* a well-formed call: known variables, settable ones, good values */
            size_t n;
            const unsigned *vr_array = (!legal && chance(5)) ? NULL : vrs;
            ++calls;
            if (legal) {
                n = 0;
                for (int i = 0; i < n_variables && n < 8; ++i) {
                    const Variable *v = &variables[i];
                    int settable = v->causality == 'i' || (v->causality == 'p' && (mode == INSTANTIATED || mode == INIT));
                    if (v->type != type || (set && !settable) || chance(50)) continue;
                    vrs[n] = v->vr;
                    of[n++] = v;
                }
            } else {
                n = pick_vrs(type, vrs, of, chance(90) ? 4 : 64);
            }
            for (size_t k = 0; k < n; ++k) {
                double start = of[k] ? of[k]->start : 0.0;
                int input = of[k] && of[k]->causality == 'i';
                if (legal) {
                    reals[k] = input ? start + (uniform() - 0.5) * 0.2 : start;
                    ints[k] = (int)start;
                    bools[k] = (char)(input ? below(2) : start != 0.0);
                    texts[k] = of[k]->start_text ? of[k]->start_text : "";
                    continue;
                }
                reals[k] = chance(70) ? start + (chance(50) ? 0.0 : (uniform() - 0.5) * 0.1) : any_double(start);
                ints[k] = chance(60) ? (int)start : any_int();
                bools[k] = (char)below(2);
                texts[k] = chance(3) ? NULL : any_string(of[k] ? of[k]->start_text : NULL);
            }
#if FUZZ_FMI == 2
            fmi2Boolean b2[64];
            for (size_t k = 0; k < n; ++k) b2[k] = bools[k];
            switch (type + (set ? 256 : 0)) {
            case 'R': s = fmi2GetReal(instance, vr_array, n, reals); break;
            case 'I': s = fmi2GetInteger(instance, vr_array, n, ints); break;
            case 'B': s = fmi2GetBoolean(instance, vr_array, n, b2); break;
            case 'S': s = fmi2GetString(instance, vr_array, n, texts); break;
            case 'R' + 256: s = fmi2SetReal(instance, vr_array, n, reals); break;
            case 'I' + 256: s = fmi2SetInteger(instance, vr_array, n, ints); break;
            case 'B' + 256: s = fmi2SetBoolean(instance, vr_array, n, b2); break;
            default: s = fmi2SetString(instance, vr_array, n, texts); break;
            }
            if (!set && type == 'S' && s < ERROR)
                for (size_t k = 0; k < n; ++k) if (texts[k]) (void)strlen(texts[k]);  /* must be readable */
#else
            fmi3Boolean b3[64];
            for (size_t k = 0; k < n; ++k) b3[k] = bools[k];
            switch (type + (set ? 256 : 0)) {
            case 'R': s = fmi3GetFloat64(instance, vr_array, n, reals, n); break;
            case 'I': s = fmi3GetInt32(instance, vr_array, n, ints, n); break;
            case 'B': s = fmi3GetBoolean(instance, vr_array, n, b3, n); break;
            case 'S': s = fmi3GetString(instance, vr_array, n, texts, n); break;
            case 'R' + 256: s = fmi3SetFloat64(instance, vr_array, n, reals, n); break;
            case 'I' + 256: s = fmi3SetInt32(instance, vr_array, n, ints, n); break;
            case 'B' + 256: s = fmi3SetBoolean(instance, vr_array, n, b3, n); break;
            default: s = fmi3SetString(instance, vr_array, n, texts, n); break;
            }
            if (!set && type == 'S' && s < ERROR)
                for (size_t k = 0; k < n; ++k) if (texts[k]) (void)strlen(texts[k]);
#endif
            if (s >= ERROR) (void)(mode = ERROR_STATE, ++refusals);
            if (mode == NONE || mode == TERMINATED) { /* nothing */ }
            continue;
        }
        /* Model Exchange calls in any state, with any sizes */
        if (me && action < 80) {
            size_t n = chance(80) ? nx : below(300);
            if (n > 256) n = 256;
            ++calls;
            for (size_t k = 0; k < n; ++k) x[k] = any_double(0.0);
            switch (below(7)) {
#if FUZZ_FMI == 2
            case 0: s = fmi2GetContinuousStates(instance, x, n); break;
            case 1: s = fmi2GetNominalsOfContinuousStates(instance, x, n); break;
            case 2: s = fmi2GetDerivatives(instance, dx, n); break;
            case 3: s = fmi2GetEventIndicators(instance, z, chance(80) ? nz : n); break;
            case 4: s = fmi2SetContinuousStates(instance, chance(3) ? NULL : x, n); break;
            case 5: s = fmi2SetTime(instance, any_double(time)); break;
            default: s = chance(50) ? fmi2EnterEventMode(instance) : fmi2EnterContinuousTimeMode(instance); break;
#else
            case 0: s = fmi3GetContinuousStates(instance, x, n); break;
            case 1: s = fmi3GetNominalsOfContinuousStates(instance, x, n); break;
            case 2: s = fmi3GetContinuousStateDerivatives(instance, dx, n); break;
            case 3: s = fmi3GetEventIndicators(instance, z, chance(80) ? nz : n); break;
            case 4: s = fmi3SetContinuousStates(instance, chance(3) ? NULL : x, n); break;
            case 5: s = fmi3SetTime(instance, any_double(time)); break;
            default: s = chance(50) ? fmi3EnterEventMode(instance) : fmi3EnterContinuousTimeMode(instance); break;
#endif
            }
            if (s >= ERROR) (void)(mode = ERROR_STATE, ++refusals);
            continue;
        }
        /* FMU states: get, set, serialize (and flip a bit), free */
        {
            unsigned slot = below(N_STATES);
            ++calls;
            switch (below(6)) {
            case 0: case 1:
#if FUZZ_FMI == 2
                s = fmi2GetFMUstate(instance, &states[slot]);
#else
                s = fmi3GetFMUState(instance, &states[slot]);
#endif
                if (s < ERROR) {
                    ++states_made;
                    state_modes[slot] = mode;
                    state_times[slot] = time;
                } else {
                    (void)(mode = ERROR_STATE, ++refusals);
                }
                break;
            case 2:
                if (states[slot] || chance(10)) {
#if FUZZ_FMI == 2
                    s = fmi2SetFMUstate(instance, states[slot]);
#else
                    s = fmi3SetFMUState(instance, states[slot]);
#endif
                    /* the state's FMI state and time are restored with it */
                    if (s < ERROR && states[slot]) {
                        mode = state_modes[slot];
                        time = state_times[slot];
                    } else {
                        (void)(mode = ERROR_STATE, ++refusals);
                    }
                }
                break;
            case 3:
#if FUZZ_FMI == 2
                s = fmi2FreeFMUstate(instance, &states[slot]);
#else
                s = fmi3FreeFMUState(instance, &states[slot]);
#endif
                states[slot] = NULL;
                break;
            default:
                if (states[slot]) {
                    size_t size = 0;
#if FUZZ_FMI == 2
                    s = fmi2SerializedFMUstateSize(instance, states[slot], &size);
#else
                    s = fmi3SerializedFMUStateSize(instance, states[slot], &size);
#endif
                    if (s >= ERROR || size == 0 || size > (1u << 26)) { (void)(mode = ERROR_STATE, ++refusals); break; }
                    if (size > bytes_size) {
                        free(bytes);
                        bytes = malloc(size);
                        bytes_size = size;
                    }
#if FUZZ_FMI == 2
                    s = fmi2SerializeFMUstate(instance, states[slot], (fmi2Byte *)bytes, size);
#else
                    s = fmi3SerializeFMUState(instance, states[slot], bytes, size);
#endif
                    calls += 2;
                    if (s >= ERROR) { (void)(mode = ERROR_STATE, ++refusals); break; }
                    int flipped = chance(60);
                    size_t length = chance(90) ? size : below((unsigned)size);
                    if (flipped && length > 0) bytes[below((unsigned)length)] ^= (unsigned char)(1u << below(8));
                    State loaded = NULL;
#if FUZZ_FMI == 2
                    s = fmi2DeSerializeFMUstate(instance, (const fmi2Byte *)bytes, length, &loaded);
#else
                    s = fmi3DeserializeFMUState(instance, bytes, length, &loaded);
#endif
                    if (flipped && length == size && s != ERROR)
                        finding("a serialized state with a flipped bit was loaded", "DeserializeFMUstate");
                    if (length != size && s != ERROR)
                        finding("a truncated serialized state was loaded", "DeserializeFMUstate");
                    if (s < ERROR) {
#if FUZZ_FMI == 2
                        fmi2FreeFMUstate(instance, &states[slot]);
#else
                        fmi3FreeFMUState(instance, &states[slot]);
#endif
                        states[slot] = loaded;  /* the same FMI state and time as the one serialized */
                        ++states_made;
                    } else {
                        (void)(mode = ERROR_STATE, ++refusals);
                    }
                }
                break;
            }
        }
    }
    for (int k = 0; k < N_STATES; ++k)
        if (states[k] && instance) {
#if FUZZ_FMI == 2
            fmi2FreeFMUstate(instance, &states[k]);
#else
            fmi3FreeFMUState(instance, &states[k]);
#endif
        }
    if (instance) {
#if FUZZ_FMI == 2
        fmi2FreeInstance(instance);
#else
        fmi3FreeInstance(instance);
#endif
    }
    free(bytes);
    for (int i = 0; i < n_variables; ++i) free(variables[i].start_text);
    printf("calls %lu instances %lu states %lu refusals %lu steps %lu\n", calls, instances_made, states_made, refusals,
           steps);
    return 0;
}
