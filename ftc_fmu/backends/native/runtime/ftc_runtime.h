/*
 * ftc-fmu native runtime: what the generic FMI code and a model's generated kernels share.
 *
 * A model is described by the generated "model.h" (sizes, identifier, GUID) and "model.c"
 * (the variable table, default values and the four kernels traced from the Python block).
 * Everything an FMU instance holds between calls lives in one ftc_state struct, so that
 * getting and setting the FMU state are copies and serialization is the struct's bytes.
 *
 * The instance logic (the FMI state machine, checks of arguments and values, reports, reset,
 * evaluation, stepping, FMU states) is written once in ftc_instance.c; fmi2_cosim.c and
 * fmi3_cosim.c only map an FMI version's API onto it. Nothing here depends on an FMI version's
 * headers.
 *
 * Numbers: every value (Real, Integer, Boolean, the index of a String choice) is a double.
 */
#ifndef FTC_RUNTIME_H
#define FTC_RUNTIME_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "model.h"
#include "ftc_libm.h"
#include "ftc_rng.h"

/* No fused multiply-add in the kernels: every operation rounds as Python's does. The build passes
 * -ffp-contract=off (gcc ignores this pragma); the pragma keeps an importer's rebuild from the
 * FMU's sources (clang contracts by default, e.g. on arm64 macOS; MSVC) exact as well. It holds to
 * the end of each file that includes this header. */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(_MSC_VER)
#pragma fp_contract(off)
#endif

#ifndef FTC_MESSAGE_SIZE
#define FTC_MESSAGE_SIZE 2048
#endif

#ifndef FTC_N_NUMBERS
#define FTC_N_NUMBERS 0
#define FTC_NUMBERS_MAX_ROWS 1
#define FTC_NUMBERS_MAX_COLUMNS 1
#define FTC_NUMBERS_TEXT 1
#endif

#ifndef FTC_N_DELAYS
#define FTC_N_DELAYS 0
#endif
#if FTC_N_DELAYS > 0
#define FTC_DELAY_CAPACITY 65536   /* == ftc_fmu.core.kernels.DelayLine.CAPACITY */
#else
#define FTC_DELAY_CAPACITY 1
#endif

typedef enum { FTC_REAL = 0, FTC_INTEGER = 1, FTC_BOOLEAN = 2, FTC_STRING = 3 } ftc_type;
/* The status of a call: the values of fmi2Status and of fmi3Status alike. */
typedef enum { FTC_OK = 0, FTC_WARNING = 1, FTC_DISCARD = 2, FTC_ERROR = 3, FTC_FATAL = 4 } ftc_status;
struct ftc_instance;
/* Hands one message to the host, the way an FMI version's logger takes it. */
typedef void (*ftc_log_function)(struct ftc_instance *inst, ftc_status status, const char *category,
                                 const char *message);

/* A transport delay line: the last FTC_DELAY_CAPACITY pushed values (kernels.DelayLine). */
typedef struct {
    double values[FTC_DELAY_CAPACITY];
    long count;
} ftc_delay;

/* The parsed numbers of a NumberRows string parameter (ftc_fmu/core/formats.py). */
typedef struct {
    int rows, columns;
    double cells[FTC_NUMBERS_MAX_ROWS * FTC_NUMBERS_MAX_COLUMNS];
    char text[FTC_NUMBERS_TEXT + 1];
} ftc_numbers;

/* A StageSet string format: names joined by '+', at most one per group, some stand alone. */
typedef struct {
    int n_names;                        /* every groupable name, groups in canonical order */
    const char *const *names;
    const int *groups;                  /* the group of each name                          */
    int n_groups;
    int n_solo;
    const char *const *solo;
    int n_aliases;
    const char *const *alias_from;
    const char *const *alias_to;
    const char *allowed;                /* what the refusals say is allowed                */
} ftc_stage_set;
typedef enum { FTC_PARAMETER = 0, FTC_INPUT = 1, FTC_OUTPUT = 2 } ftc_causality;
/* A variable's variability (modelDescription.xml): a fixed parameter cannot be set once
   initialization mode has ended, a tunable one can. */
typedef enum { FTC_FIXED = 0, FTC_TUNABLE = 1, FTC_DISCRETE = 2, FTC_CONTINUOUS = 3 } ftc_variability;

/* ---- the FMI state machine ------------------------------------------------------------ */
/* The state of an instance (FMI 2.0's and FMI 3.0's, named by the FMI version's layer). A call
   made in a state its function does not allow returns Error and logs which state it is in and
   what to call first; every Error leaves the instance in FTC_ERROR_STATE, where only the calls
   FMI allows then are accepted (the getters, for diagnosis; the FMU state functions; reset; free). */
typedef enum {
    FTC_INSTANTIATED = 0,
    FTC_INITIALIZATION_MODE = 1,
    FTC_STEP_MODE = 2,               /* co-simulation: FMI 2.0's "step complete", FMI 3.0's Step Mode */
    FTC_EVENT_MODE = 3,              /* Model Exchange */
    FTC_CONTINUOUS_TIME_MODE = 4,    /* Model Exchange */
    FTC_TERMINATED = 5,
    FTC_ERROR_STATE = 6,
    FTC_N_MODES = 7
} ftc_mode;
#define FTC_IN(mode) (1u << (mode))
#define FTC_ANY_MODE ((1u << FTC_N_MODES) - 1u)
/* After initialization: the modes where a co-simulation or Model Exchange FMU computes. */
#define FTC_RUNNING (FTC_IN(FTC_STEP_MODE) | FTC_IN(FTC_EVENT_MODE) | FTC_IN(FTC_CONTINUOUS_TIME_MODE))

/* What an FMI version's layer tells the instance: the names its messages use. */
typedef struct {
    const char *const *type_names;      /* Real, Integer, Boolean, String (FMI 3.0: Float64, Int32, ...) */
    const char *const *mode_names;      /* by ftc_mode, as that FMI version names its states        */
    /* the calls that lead from one state to the next (the hints of the refusals) */
    const char *enter_initialization, *exit_initialization, *enter_event_mode, *enter_continuous_time_mode,
        *terminate, *reset, *set_state;
    ftc_mode after_initialization;      /* FTC_STEP_MODE (co-simulation) or FTC_EVENT_MODE        */
} ftc_api;

/* One FMI variable; its value reference is its index in ftc_variables and in ftc_state.values. */
typedef struct {
    const char *name;
    ftc_type type;
    ftc_causality causality;
    int has_min, has_max;
    double min, max;              /* inclusive range of numeric parameters                  */
    const char *unit_text;        /* " kg" for messages ("" when dimensionless)            */
    const char *allowed_text;     /* "a finite float in [1e-09, 1e+09]", as Python writes it */
    int n_choices;                /* String (and enumerated Integer) parameters            */
    const char *const *choices;   /* canonical spellings, by code                          */
    int n_spellings;              /* every accepted spelling and its code                  */
    const char *const *spellings;
    const int *spelling_codes;
    int allow_nonfinite;          /* Real inputs: accept NaN/Inf                           */
    const ftc_stage_set *stage_set;   /* String parameters with a StageSet format          */
    int numbers_slot;             /* String parameters with a NumberRows format, else -1   */
    const char *numbers_what;
    int numbers_max_rows, numbers_max_columns, numbers_max_length;
    int (*numbers_check)(struct ftc_instance *inst, const ftc_numbers *candidate);
    const char *default_text;     /* the default of a NumberRows parameter                 */
    ftc_variability variability;  /* fixed or tunable (parameters), discrete or continuous  */
} ftc_variable;

typedef struct {
    double time;                  /* s: outputs refer to it                                */
    double start_time;            /* s: fmi2SetupExperiment, fmi3EnterInitializationMode  */
    ftc_mode mode;                /* the FMI state (restored with an FMU state)            */
    int initialized;              /* initialization mode has ended (fixed parameters stay) */
    int needs_reset;              /* parameters changed before initialization              */
    int outputs_stale;
    double values[FTC_N_VALUES];
    double states[FTC_N_STATES > 0 ? FTC_N_STATES : 1];
    ftc_rng rngs[FTC_N_RNGS > 0 ? FTC_N_RNGS : 1];
    ftc_numbers numbers[FTC_N_NUMBERS > 0 ? FTC_N_NUMBERS : 1];
    ftc_delay delays[FTC_N_DELAYS > 0 ? FTC_N_DELAYS : 1];
} ftc_state;

typedef struct ftc_instance {
    ftc_state state;
    double *values;               /* == state.values (the kernels' names)                  */
    double *states;
    ftc_rng *rngs;
    ftc_log_function log;             /* the FMI version's logger (NULL: no logging)       */
    const ftc_api *api;               /* the FMI version's names of types, states and calls */
    const char *const *type_names;    /* == api->type_names                                 */
    char *instance_name;
    int logging_on;
    char message[FTC_MESSAGE_SIZE];   /* a kernel's failure message being written          */
    size_t message_length;
    const char *failed_error;         /* the error class name of the kernel's failure      */
    /* Model Exchange (ftc_me.c): the Real variables past the block's (states, derivatives, event
       indicators). With value NULL: 1 if vr is one of them, else 0. Otherwise stores its value
       and returns 1, or 0 if evaluating it failed (logged). NULL in co-simulation FMUs. */
    int (*extra_real)(struct ftc_instance *inst, unsigned int vr, double *value);
} ftc_instance;

/* ---- the model (generated) ---------------------------------------------------------- */
extern const ftc_variable ftc_variables[FTC_N_VALUES];
extern const double ftc_defaults[FTC_N_VALUES];
int ftc_model_check(ftc_instance *inst);
int ftc_model_init(ftc_instance *inst);
int ftc_model_outputs(ftc_instance *inst);
int ftc_model_advance(ftc_instance *inst, double t, double h);

/* ---- the instance (ftc_instance.c): what every FMI version's API does ------------------ */
/* Sets up a zeroed instance: its name, logger, the FMI version's names, and the state of a new
   block (FTC_INSTANTIATED). Returns 1 if memory ran out. */
int ftc_instance_init(ftc_instance *inst, const char *instance_name, ftc_log_function log,
                      const ftc_api *api, int logging_on);
void ftc_instance_release(ftc_instance *inst);      /* frees what ftc_instance_init allocated */
void ftc_log(ftc_instance *inst, ftc_status status, const char *category, const char *message);
/* Logs "<Block> (instance '<name>') refused <what>" as an error. */
void ftc_refuse(ftc_instance *inst, const char *what);
/* ---- the state machine and the checks of arguments (every FMI function begins with them) */
/* 1 if `function` may be called in the instance's state (a mask of FTC_IN(mode)); otherwise logs
   "<function>: not allowed in state '<state>' (call ... first)", enters FTC_ERROR_STATE, 0. */
int ftc_allowed(ftc_instance *inst, const char *function, unsigned int modes);
/* A call's status, after which an Error leaves the instance in FTC_ERROR_STATE. */
ftc_status ftc_end(ftc_instance *inst, ftc_status status);
/* 1 (logged "<function>: argument <name> is NULL", error state) if pointer is NULL, else 0. */
int ftc_null_argument(ftc_instance *inst, const char *function, const char *name, const void *pointer);
/* 1 (logged, error state) if an array argument is NULL while its count n > 0, else 0. */
int ftc_null_array(ftc_instance *inst, const char *function, const char *name, const void *array,
                   const char *count_name, size_t n);
/* Logs "<function>: <what>" as an error (the instance's state is left to ftc_end). */
void ftc_refuse_call(ftc_instance *inst, const char *function, const char *what);

/* ---- the block ------------------------------------------------------------------------- */
/* The state of a new instance: defaults, inputs at their start values, reset at t = 0. */
void ftc_new_block(ftc_instance *inst);
/* fmi2Reset, fmi3Reset: a new block in FTC_INSTANTIATED. */
void ftc_reset(ftc_instance *inst);
void ftc_enter_initialization(ftc_instance *inst);
/* Checks the parameter relations and resets the block at the start time. */
ftc_status ftc_exit_initialization(ftc_instance *inst);
/* fmi2Terminate, fmi3Terminate. */
ftc_status ftc_terminate(ftc_instance *inst);
/* Before initialization ends: resets the block if parameters changed (as reading an output does).
   Returns 1 (logged) if the reset failed. */
int ftc_ensure_reset(ftc_instance *inst, const char *action);
/* Logs "<Block> (instance '<name>') failed <action> at t = <t> s: <error>: <inst->message>". */
void ftc_report_kernel_failure(ftc_instance *inst, const char *action);
/* Sets one value (value reference = index) in `function`; a refused value keeps the old value.
   Refused: unknown value references, outputs and locals, fixed parameters after initialization,
   values outside what the variable allows. */
ftc_status ftc_set_value(ftc_instance *inst, const char *function, unsigned int vr, ftc_type type, double value,
                         const char *string_value);
/* Stores value i (read at value reference vr) into an FMI version's array. */
typedef void (*ftc_store)(ftc_instance *inst, unsigned int vr, double value, void *values, size_t i);
/* Reads vr[0..nvr) of one type (outputs evaluated first if stale) and stores each with store.
   time_vr: a value reference that reads the time as a Real (FMI 3.0's independent variable),
   or -1. */
ftc_status ftc_get(ftc_instance *inst, const char *function, const unsigned int vr[], size_t nvr, ftc_type type,
                   long time_vr, void *values, ftc_store store);
/* Value i of an FMI version's array of values to set. */
typedef double (*ftc_load)(const void *values, size_t i);
/* Sets vr[0..nvr): numbers through load, strings (type FTC_STRING) from a const char * array. */
ftc_status ftc_set(ftc_instance *inst, const char *function, const unsigned int vr[], size_t nvr, ftc_type type,
                   const void *values, ftc_load load);
/* The text of String variable vr whose stored code is value. */
const char *ftc_string_value(const ftc_instance *inst, unsigned int vr, double value);
/* One communication step from t to t + h (outputs then refer to t + h). Refused: h <= 0, NaN or
   Inf, and a t that is not the FMU's time (the end of the last step, or the start time). */
ftc_status ftc_do_step(ftc_instance *inst, const char *function, double t, double h);
/* FMU states: copies of the instance's ftc_state in a box that names the FMU (its GUID), so a
   state of another FMU, or anything else, is refused rather than copied (*state reused when it
   is one of this FMU's). */
ftc_status ftc_get_state(ftc_instance *inst, const char *function, void **state);
ftc_status ftc_set_state(ftc_instance *inst, const char *function, const void *state);
ftc_status ftc_free_state(ftc_instance *inst, const char *function, void **state);
/* Serialized: a header (magic, format version, size, CRC-32, GUID) and the state's bytes; a state
   of the wrong size, version or FMU, or with a flipped bit, is refused by the deserialization. */
ftc_status ftc_serialized_state_size(ftc_instance *inst, const char *function, const void *state, size_t *size);
ftc_status ftc_serialize_state(ftc_instance *inst, const char *function, const void *state,
                               unsigned char *serialized, size_t size);
ftc_status ftc_deserialize_state(ftc_instance *inst, const char *function, const unsigned char *serialized,
                                 size_t size, void **state);

/* ---- messages (ftc_format.c) ---------------------------------------------------------- */
/* Python's repr() of a float (shortest round-trip digits); of an int when integer != 0. */
void ftc_python_repr(double value, int integer, char *out, size_t size);
void ftc_message_begin(ftc_instance *inst);
void ftc_message_text(ftc_instance *inst, const char *text);
void ftc_message_number(ftc_instance *inst, double value, const char *printf_format);
void ftc_message_repr(ftc_instance *inst, double value, int integer);
/* a string value of a message: as it is, or quoted as Python's repr (formats.shown) */
void ftc_message_string(ftc_instance *inst, const char *text, int quoted);
/* Ends a kernel's failure: remembers the error class name, returns 1. */
int ftc_kernel_failure(ftc_instance *inst, const char *error);

/* ---- string formats (ftc_strings.c) ----------------------------------------------------- */
void ftc_python_string_repr(const char *text, char *out, size_t size);
/* 1 with the canonical text in out, or 0 with the refusal in error. */
int ftc_stage_set_canonical(const ftc_stage_set *set, const char *where, const char *text, char *out, size_t size,
                            char *error, size_t error_size);
/* 1 with the numbers parsed (error then holds the prefix a failing check follows), or 0. */
int ftc_parse_numbers(const ftc_variable *v, const char *where, const char *text, ftc_numbers *numbers,
                      char *error, size_t error_size);
/* cell (row, column) of parsed numbers, 0 outside */
double ftc_cell(const ftc_numbers *numbers, double row, double column);

/* ---- Python semantics the kernels use ------------------------------------------------- */
/* Python's float % (the sign of the divisor; CPython's float_rem). */
static inline double ftc_pymod(double a, double b)
{
    double m = ftc_libm_fmod(a, b);
    if (m != 0.0) {
        if ((b < 0.0) != (m < 0.0)) m += b;
    } else {
        m = ftc_libm_copysign(0.0, b);
    }
    return m;
}
/* Python's min(a, b) and max(a, b): the first argument unless the second compares beyond it. */
static inline double ftc_min(double a, double b) { return (b < a) ? b : a; }
static inline double ftc_max(double a, double b) { return (b > a) ? b : a; }
static inline double ftc_sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }
static inline double ftc_isfinite(double x) { return isfinite(x) ? 1.0 : 0.0; }
static inline void ftc_delay_push(ftc_delay *line, double value)
{
    line->values[line->count % FTC_DELAY_CAPACITY] = value;
    ++line->count;
}
/* table[(long)index] of a constant table of n values; NaN for an index outside it (a value
   restored from a forged FMU state, say): never a read outside the table. The same value as
   table[(long)index] for every index in (-1, n). */
static inline double ftc_table_at(const double *table, long n, double index)
{
    return (index > -1.0 && index < (double)n) ? table[(long)index] : NAN;
}
/* The text of choice `code` of a String (or enumerated) variable; "" outside its choices. */
static inline const char *ftc_choice_text(const ftc_variable *v, double code)
{
    return (code > -1.0 && code < (double)v->n_choices) ? v->choices[(long)code] : "";
}
/* the value pushed n pushes ago (1 <= n <= min(count, capacity)), else 0 */
static inline double ftc_delay_read(const ftc_delay *line, double pushes_ago)
{
    long n = (long)pushes_ago;
    if (n < 1 || n > line->count || n > FTC_DELAY_CAPACITY) return 0.0;
    return line->values[(line->count - n) % FTC_DELAY_CAPACITY];
}

/* numpy.random.default_rng(seed) / default_rng([s0, s1, ...]) from kernel values. */
void ftc_seed_rng(ftc_rng *rng, const double *seeds, int n);

#endif
