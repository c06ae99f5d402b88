/*
 * ftc-fmu native runtime: one FMU instance, whatever the FMI version that drives it.
 *
 * It behaves as the Python FMU of the same block (ftc_fmu/backends/python/slave.py with the
 * binary ftc_fmu/backends/python/wrapper/fmi2_python.c) does:
 *  - the FMI state machine: each function is allowed in some states only (the FMI version's
 *    layer says which); a call in another state, a NULL argument, an unknown value reference, a
 *    value that is refused, a step of h <= 0, NaN or Inf or from a point that is not the FMU's
 *    time returns Error with a message naming the function, and leaves the instance in the error
 *    state, where only the getters (for diagnosis), the FMU state functions, reset and free are
 *    allowed (FMI 2.0, 2.1.3; FMI 3.0, 2.2.3);
 *  - a refused parameter or input value keeps the old value, logs an error naming the variable,
 *    the value and what is allowed, and the setter returns an error;
 *  - parameter relations are checked when initialization ends (or at the first output read);
 *  - direct-feedthrough outputs are evaluated when read, from the inputs set last;
 *  - after a step from t with size h the outputs refer to t + h;
 *  - an FMU state is a copy of the ftc_state struct (the FMI state included) in a box that
 *    names this FMU; serialized, it carries a header with the format version, its size, a CRC-32
 *    and the GUID (FMI 3.0: the instantiation token) of the FMU that wrote it, so a state of
 *    another FMU, of another size or version, or with a flipped bit is refused, never loaded.
 * fmi2_cosim.c and fmi3_cosim.c map their FMI version's functions onto these.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ftc_runtime.h"

/* The FMU state box and the serialized header: the same first fields as the Python FMUs' binary
   writes (fmi2_python.c), so a state of either kind given to the other is refused by name. */
#define FTC_STATE_MAGIC 0x53435446u        /* "FTCS" */
#define FTC_RUNTIME_NATIVE 1u              /* the payload is an ftc_state (the Python FMUs: 2) */
#define FTC_SERIAL_MAGIC "FTCSTATE"
#define FTC_SERIAL_VERSION 2u
#define FTC_GUID_SIZE 64

typedef struct {
    uint32_t magic;                        /* FTC_STATE_MAGIC while the box is alive */
    uint32_t runtime;
    uint64_t size;                         /* sizeof(ftc_state) */
    char guid[FTC_GUID_SIZE];
    ftc_state state;
} ftc_state_box;

typedef struct {
    char magic[8];                         /* FTC_SERIAL_MAGIC, not NUL-terminated */
    uint32_t version;
    uint32_t runtime;
    uint64_t size;                         /* bytes after the header */
    uint32_t crc;                          /* CRC-32 of header (this field 0) and payload */
    uint32_t reserved;
    char guid[FTC_GUID_SIZE];
} ftc_serial_header;

/* ------------------------------------------------------------------------------ logging */
void ftc_log(ftc_instance *inst, ftc_status status, const char *category, const char *message)
{
    if (inst->log != NULL) inst->log(inst, status, category, message);
}

/* Python's repr() of the instance name, as the Python FMU writes it in its messages. */
static void ftc_instance_repr(const ftc_instance *inst, char *out, size_t size)
{
    const char *name = inst->instance_name ? inst->instance_name : "";
    char quote = (strchr(name, '\'') != NULL && strchr(name, '"') == NULL) ? '"' : '\'';
    snprintf(out, size, "%c%s%c", quote, name, quote);
}

/* Logs "<Block> (instance '<name>') failed <action> at t = <t> s: <Error>: <detail>"; the text
   stays in inst->message for a caller that remembers it. */
static void ftc_report(ftc_instance *inst, const char *action, const char *error, const char *detail)
{
    char text[2 * FTC_MESSAGE_SIZE + 512], name[300];
    ftc_instance_repr(inst, name, sizeof name);
    snprintf(text, sizeof text, "%s (instance %s) failed %s at t = %.9g s: %s: %s", FTC_BLOCK_NAME, name, action,
             inst->state.time, error, detail);
    ftc_log(inst, FTC_ERROR, "logStatusError", text);
    snprintf(inst->message, sizeof inst->message, "%s", text);
}

void ftc_refuse(ftc_instance *inst, const char *what)
{
    char text[1024], name[300];
    ftc_instance_repr(inst, name, sizeof name);
    snprintf(text, sizeof text, "%s (instance %s) refused %s", FTC_BLOCK_NAME, name, what);
    ftc_log(inst, FTC_ERROR, "logStatusError", text);
}

void ftc_refuse_call(ftc_instance *inst, const char *function, const char *what)
{
    char text[FTC_MESSAGE_SIZE + 256];
    snprintf(text, sizeof text, "%s: %s", function, what);
    ftc_log(inst, FTC_ERROR, "logStatusError", text);
}

/* ------------------------------------------------------------------------------ the state machine */
/* The calls that lead from one state to another (the hints of a refusal): state, call, next state. */
typedef struct {
    ftc_mode from;
    const char *call;
    ftc_mode to;
} ftc_transition;

static int ftc_transitions(const ftc_api *api, ftc_transition out[16])
{
    int n = 0;
    out[n++] = (ftc_transition){FTC_INSTANTIATED, api->enter_initialization, FTC_INITIALIZATION_MODE};
    out[n++] = (ftc_transition){FTC_INITIALIZATION_MODE, api->exit_initialization, api->after_initialization};
    if (api->enter_continuous_time_mode != NULL) {
        out[n++] = (ftc_transition){FTC_EVENT_MODE, api->enter_continuous_time_mode, FTC_CONTINUOUS_TIME_MODE};
        out[n++] = (ftc_transition){FTC_CONTINUOUS_TIME_MODE, api->enter_event_mode, FTC_EVENT_MODE};
    }
    for (int m = FTC_STEP_MODE; m <= FTC_CONTINUOUS_TIME_MODE; ++m)
        out[n++] = (ftc_transition){(ftc_mode)m, api->terminate, FTC_TERMINATED};
    for (int m = FTC_INITIALIZATION_MODE; m < FTC_ERROR_STATE; ++m)
        out[n++] = (ftc_transition){(ftc_mode)m, api->reset, FTC_INSTANTIATED};
    return n;
}

/* "call A first", "call A and B first", ...: the shortest sequence of calls from the instance's
   state to one of `modes` (breadth first over ftc_transitions), or "" if there is none. */
static void ftc_hint(const ftc_instance *inst, unsigned int modes, char *out, size_t size)
{
    ftc_transition edges[16];
    int n_edges = ftc_transitions(inst->api, edges);
    int previous[FTC_N_MODES], via[FTC_N_MODES], queue[FTC_N_MODES], head = 0, tail = 0, found = -1;
    const char *calls[FTC_N_MODES];
    int n_calls = 0;
    size_t length = 0;
    for (int m = 0; m < FTC_N_MODES; ++m) previous[m] = -2;
    previous[inst->state.mode] = -1;
    queue[tail++] = (int)inst->state.mode;
    while (head < tail && found < 0) {
        int m = queue[head++];
        for (int e = 0; e < n_edges; ++e) {
            int next = (int)edges[e].to;
            if ((int)edges[e].from != m || previous[next] != -2) continue;
            previous[next] = m;
            via[next] = e;
            if (modes & FTC_IN(next)) { found = next; break; }
            queue[tail++] = next;
        }
    }
    out[0] = '\0';
    if (found < 0) return;
    for (int m = found; m != (int)inst->state.mode; m = previous[m]) calls[n_calls++] = edges[via[m]].call;
    length += (size_t)snprintf(out, size, "call ");
    for (int k = n_calls - 1; k >= 0 && length < size; --k)
        length += (size_t)snprintf(out + length, size - length, "%s%s", calls[k],
                                   k == 0 ? "" : (k == 1 ? " and " : ", "));
    if (length < size) snprintf(out + length, size - length, " first");
}

int ftc_allowed(ftc_instance *inst, const char *function, unsigned int modes)
{
    char text[600], hint[400];
    ftc_mode mode = inst->state.mode;
    if (modes & FTC_IN(mode)) return 1;
    if (mode == FTC_ERROR_STATE)
        snprintf(hint, sizeof hint, "an earlier call returned an error: call %s or %s first", inst->api->reset,
                 inst->api->set_state);
    else
        ftc_hint(inst, modes, hint, sizeof hint);
    snprintf(text, sizeof text, "not allowed in state '%s'%s%s%s", inst->api->mode_names[mode], *hint ? " (" : "",
             hint, *hint ? ")" : "");
    ftc_refuse_call(inst, function, text);
    inst->state.mode = FTC_ERROR_STATE;
    return 0;
}

ftc_status ftc_end(ftc_instance *inst, ftc_status status)
{
    if (status >= FTC_ERROR) inst->state.mode = FTC_ERROR_STATE;
    return status;
}

int ftc_null_argument(ftc_instance *inst, const char *function, const char *name, const void *pointer)
{
    char text[200];
    if (pointer != NULL) return 0;
    snprintf(text, sizeof text, "argument %s is NULL", name);
    ftc_refuse_call(inst, function, text);
    inst->state.mode = FTC_ERROR_STATE;
    return 1;
}

int ftc_null_array(ftc_instance *inst, const char *function, const char *name, const void *array,
                   const char *count_name, size_t n)
{
    char text[300];
    if (array != NULL || n == 0) return 0;
    snprintf(text, sizeof text, "argument %s is NULL with %s = %lu", name, count_name, (unsigned long)n);
    ftc_refuse_call(inst, function, text);
    inst->state.mode = FTC_ERROR_STATE;
    return 1;
}

/* ------------------------------------------------------------------------------ the block */
/* Block.reset(start_time): check the parameter relations, then the initial state. */
static int ftc_reset_block(ftc_instance *inst, const char *action)
{
    char detail[FTC_MESSAGE_SIZE + 64];
    ftc_message_begin(inst);
    if (ftc_model_check(inst)) {
        snprintf(detail, sizeof detail, "%s: %s", FTC_BLOCK_NAME, inst->message);
        ftc_report(inst, action, "ParameterError", detail);
        return 1;
    }
    inst->state.time = inst->state.start_time;
    ftc_message_begin(inst);
    if (ftc_model_init(inst)) {
        snprintf(detail, sizeof detail, "%s", inst->message);
        ftc_report(inst, action, inst->failed_error, detail);
        return 1;
    }
    return 0;
}

void ftc_new_block(ftc_instance *inst)
{
    char error[FTC_MESSAGE_SIZE];
    memset(&inst->state, 0, sizeof inst->state);
    memcpy(inst->state.values, ftc_defaults, sizeof inst->state.values);
    for (int vr = 0; vr < FTC_N_VALUES; ++vr)   /* the defaults' numbers */
        if (ftc_variables[vr].numbers_slot >= 0)
            ftc_parse_numbers(&ftc_variables[vr], ftc_variables[vr].name, ftc_variables[vr].default_text,
                              &inst->state.numbers[ftc_variables[vr].numbers_slot], error, sizeof error);
    inst->state.start_time = FTC_DEFAULT_START_TIME;
    inst->state.outputs_stale = 1;
    inst->state.time = 0.0;
    inst->state.mode = FTC_INSTANTIATED;
    if (ftc_model_check(inst) == 0) ftc_model_init(inst);   /* defaults pass their checks */
}

void ftc_reset(ftc_instance *inst)
{
    ftc_new_block(inst);   /* FTC_INSTANTIATED */
}

int ftc_instance_init(ftc_instance *inst, const char *instance_name, ftc_log_function log,
                      const ftc_api *api, int logging_on)
{
    inst->values = inst->state.values;
    inst->states = inst->state.states;
    inst->rngs = inst->state.rngs;
    inst->log = log;
    inst->api = api;
    inst->type_names = api->type_names;
    inst->logging_on = logging_on;
    inst->instance_name = (char *)malloc(strlen(instance_name ? instance_name : "") + 1);
    if (inst->instance_name == NULL) return 1;
    strcpy(inst->instance_name, instance_name ? instance_name : "");
    ftc_new_block(inst);
    return 0;
}

void ftc_instance_release(ftc_instance *inst)
{
    free(inst->instance_name);
    inst->instance_name = NULL;
}

int ftc_ensure_reset(ftc_instance *inst, const char *action)
{
    if (inst->state.needs_reset) {
        inst->state.time = inst->state.start_time;
        if (ftc_reset_block(inst, action)) return 1;
        inst->state.needs_reset = 0;
    }
    return 0;
}

void ftc_report_kernel_failure(ftc_instance *inst, const char *action)
{
    char detail[FTC_MESSAGE_SIZE];
    snprintf(detail, sizeof detail, "%s", inst->message);
    ftc_report(inst, action, inst->failed_error, detail);
}

static int ftc_evaluate_outputs(ftc_instance *inst)
{
    const char *action = "evaluating outputs";
    if (!inst->state.outputs_stale) return 0;
    if (ftc_ensure_reset(inst, action)) return 1;
    ftc_message_begin(inst);
    if (ftc_model_outputs(inst)) {
        char detail[FTC_MESSAGE_SIZE];
        snprintf(detail, sizeof detail, "%s", inst->message);
        ftc_report(inst, action, inst->failed_error, detail);
        return 1;
    }
    inst->state.outputs_stale = 0;
    return 0;
}

void ftc_enter_initialization(ftc_instance *inst)
{
    inst->state.mode = FTC_INITIALIZATION_MODE;
    inst->state.initialized = 0;
    inst->state.needs_reset = 1;
}

ftc_status ftc_exit_initialization(ftc_instance *inst)
{
    inst->state.needs_reset = 0;
    inst->state.outputs_stale = 1;
    if (ftc_reset_block(inst, "initializing")) return FTC_ERROR;
    inst->state.initialized = 1;
    inst->state.mode = inst->api->after_initialization;
    return FTC_OK;
}

ftc_status ftc_terminate(ftc_instance *inst)
{
    inst->state.mode = FTC_TERMINATED;
    return FTC_OK;
}

/* The relative tolerance of a communication point: t is the FMU's time if it differs by at most
   FTC_TIME_TOLERANCE * max(1 s, |time|) (a master's t0 + k h against the FMU's sum of steps). */
#define FTC_TIME_TOLERANCE 1e-9

ftc_status ftc_do_step(ftc_instance *inst, const char *function, double t, double h)
{
    char text[2 * FTC_MESSAGE_SIZE + 512], name[300], shown[64], expected[64];
    double time = inst->state.time;
    if (!(h > 0.0) || !isfinite(h)) {
        ftc_python_repr(h, 0, shown, sizeof shown);
        snprintf(text, sizeof text, "communicationStepSize = %s s is not allowed: expected a finite step > 0 s", shown);
        ftc_refuse_call(inst, function, text);
        return FTC_ERROR;
    }
    double scale = ftc_libm_fabs(time) > 1.0 ? ftc_libm_fabs(time) : 1.0;  /* the vendored libm: no -lm */
    if (!(ftc_libm_fabs(t - time) <= FTC_TIME_TOLERANCE * scale)) {
        ftc_python_repr(t, 0, shown, sizeof shown);
        ftc_python_repr(time, 0, expected, sizeof expected);
        snprintf(text, sizeof text, "currentCommunicationPoint = %s s is not the FMU's time: expected %s s", shown,
                 expected);
        ftc_refuse_call(inst, function, text);
        return FTC_ERROR;
    }
    ftc_message_begin(inst);
    if (ftc_model_advance(inst, t, h)) {
        ftc_instance_repr(inst, name, sizeof name);
        snprintf(text, sizeof text, "%s (instance %s) failed in doStep at t = %.9g s with h = %.9g s: %s: %s",
                 FTC_BLOCK_NAME, name, t, h, inst->failed_error, inst->message);
        ftc_log(inst, FTC_ERROR, "logStatusError", text);
        return FTC_ERROR;
    }
    inst->state.time = t + h;
    inst->state.outputs_stale = 1;
    return FTC_OK;
}

/* ------------------------------------------------------------------------------ checks of values */
static void ftc_value_text(const ftc_variable *v, double value, const char *string_value, char *out, size_t size)
{
    if (v->type == FTC_STRING) {
        ftc_python_string_repr(string_value ? string_value : "", out, size);
    } else if (v->type == FTC_BOOLEAN) {
        snprintf(out, size, "%s", value != 0.0 ? "True" : "False");
    } else {
        ftc_python_repr(value, v->type == FTC_INTEGER, out, size);
    }
}

/* Parameter.check: the converted value in *result, or 0 with the refusal in message. */
static int ftc_check_parameter(ftc_instance *inst, const ftc_variable *v, double value, const char *string_value,
                               double *result)
{
    char shown[FTC_MESSAGE_SIZE], detail[2 * FTC_MESSAGE_SIZE], action[300], where[300];
    char canonical[FTC_MESSAGE_SIZE];
    int ok = 1;
    snprintf(action, sizeof action, "setting parameter '%s'", v->name);
    snprintf(where, sizeof where, "%s.%s", FTC_BLOCK_NAME, v->name);
    if (v->type == FTC_STRING && string_value != NULL && v->stage_set != NULL) {
        if (!ftc_stage_set_canonical(v->stage_set, where, string_value, canonical, sizeof canonical, detail,
                                     sizeof detail)) {
            ftc_report(inst, action, "ParameterError", detail);
            return 0;
        }
        string_value = canonical;
    }
    if (v->type == FTC_STRING && string_value != NULL && v->numbers_slot >= 0) {
        ftc_numbers candidate;
        if (!ftc_parse_numbers(v, where, string_value, &candidate, detail, sizeof detail)) {
            ftc_report(inst, action, "ParameterError", detail);
            return 0;
        }
        if (v->numbers_check != NULL) {
            ftc_message_begin(inst);
            if (v->numbers_check(inst, &candidate)) {
                size_t length = strlen(detail);
                snprintf(detail + length, sizeof detail - length, "%s", inst->message);
                ftc_report(inst, action, "ParameterError", detail);
                return 0;
            }
        }
        inst->state.numbers[v->numbers_slot] = candidate;
        *result = 0.0;
        return 1;
    }
    if (v->type == FTC_STRING) {
        ok = 0;
        for (int k = 0; k < v->n_spellings; ++k) {
            if (string_value != NULL && strcmp(string_value, v->spellings[k]) == 0) {
                *result = (double)v->spelling_codes[k];
                ok = 1;
                break;
            }
        }
    } else {
        if (v->type == FTC_REAL && !isfinite(value)) ok = 0;
        if (v->n_choices > 0) {
            int found = 0;
            for (int k = 0; k < v->n_choices; ++k)
                if (atof(v->choices[k]) == value) found = 1;
            if (!found) ok = 0;
        }
        if ((v->has_min && value < v->min) || (v->has_max && value > v->max)) ok = 0;
        *result = value;
    }
    if (ok) return 1;
    ftc_value_text(v, value, string_value, shown, sizeof shown);
    snprintf(detail, sizeof detail, "parameter %s = %s%s is not allowed: expected %s%s", where,
             shown, v->unit_text, v->allowed_text, v->unit_text);
    ftc_report(inst, action, "ParameterError", detail);
    return 0;
}

ftc_status ftc_set_value(ftc_instance *inst, const char *function, unsigned int vr, ftc_type type, double value,
                         const char *string_value)
{
    char what[400];
    const ftc_variable *v;
    double converted = value;
    if (vr >= FTC_N_VALUES || ftc_variables[vr].type != type) {
        int known = vr >= FTC_N_VALUES && type == FTC_REAL && inst->extra_real != NULL && inst->extra_real(inst, vr, NULL);
        if (known)
            snprintf(what, sizeof what, "value reference %u is a local variable (a continuous state or a derivative): "
                     "it cannot be set", vr);
        else
            snprintf(what, sizeof what, "no %s variable of this FMU has value reference %u", inst->type_names[type], vr);
        ftc_refuse_call(inst, function, what);
        return FTC_ERROR;
    }
    if (ftc_variables[vr].causality == FTC_OUTPUT) {
        snprintf(what, sizeof what, "value reference %u ('%s') is an output: it cannot be set", vr,
                 ftc_variables[vr].name);
        ftc_refuse_call(inst, function, what);
        return FTC_ERROR;
    }
    if (ftc_variables[vr].causality == FTC_PARAMETER && ftc_variables[vr].variability == FTC_FIXED &&
        inst->state.initialized) {
        snprintf(what, sizeof what, "value reference %u ('%s') is a fixed parameter: it cannot be set after %s", vr,
                 ftc_variables[vr].name, inst->api->exit_initialization);
        ftc_refuse_call(inst, function, what);
        return FTC_ERROR;
    }
    if (ftc_variables[vr].causality == FTC_PARAMETER && inst->state.mode == FTC_CONTINUOUS_TIME_MODE) {
        /* FMI 2.0, 3.2.3; FMI 3.0, 3.2: in continuous-time mode only continuous inputs change */
        snprintf(what, sizeof what, "value reference %u ('%s') is a parameter: it cannot be set in state '%s' "
                 "(call %s first)", vr, ftc_variables[vr].name, inst->api->mode_names[FTC_CONTINUOUS_TIME_MODE],
                 inst->api->enter_event_mode);
        ftc_refuse_call(inst, function, what);
        return FTC_ERROR;
    }
    v = &ftc_variables[vr];
    if (v->causality == FTC_PARAMETER) {
        if (!ftc_check_parameter(inst, v, value, string_value, &converted)) return FTC_ERROR;
        inst->state.values[vr] = converted;
        if (!inst->state.initialized) inst->state.needs_reset = 1;
    } else {
        if (type == FTC_REAL && !v->allow_nonfinite && !isfinite(value)) {
            char shown[64], detail[600], action[300];
            ftc_python_repr(value, 0, shown, sizeof shown);
            snprintf(detail, sizeof detail, "input %s.%s = %s is not allowed: expected a finite number",
                     FTC_BLOCK_NAME, v->name, shown);
            snprintf(action, sizeof action, "setting input '%s'", v->name);
            ftc_report(inst, action, "InputValueError", detail);
            return FTC_ERROR;
        }
        if (type == FTC_STRING) {
            int found = -1;
            for (int k = 0; k < v->n_spellings; ++k)
                if (string_value != NULL && strcmp(string_value, v->spellings[k]) == 0) found = v->spelling_codes[k];
            if (found < 0) return FTC_ERROR;
            converted = (double)found;
        }
        inst->state.values[vr] = converted;
    }
    inst->state.outputs_stale = 1;
    return FTC_OK;
}

ftc_status ftc_set(ftc_instance *inst, const char *function, const unsigned int vr[], size_t nvr, ftc_type type,
                   const void *values, ftc_load load)
{
    ftc_status status = FTC_OK;
    for (size_t i = 0; i < nvr; ++i) {
        ftc_status s = type == FTC_STRING
            ? ftc_set_value(inst, function, vr[i], type, 0.0, ((const char *const *)values)[i])
            : ftc_set_value(inst, function, vr[i], type, load(values, i), NULL);
        if (s > status) status = s;
    }
    return status;
}

/* Reads vr[0..nvr) of one type into values (doubles); outputs are evaluated first if stale. */
static ftc_status ftc_get_values(ftc_instance *inst, const char *function, const unsigned int vr[], size_t nvr,
                                 ftc_type type, long time_vr, double *values)
{
    ftc_status status = FTC_OK;
    int reads_output = 0;
    for (size_t i = 0; i < nvr; ++i)
        if (vr[i] < FTC_N_VALUES && ftc_variables[vr[i]].causality == FTC_OUTPUT) reads_output = 1;
    if (reads_output && inst->state.outputs_stale && ftc_evaluate_outputs(inst)) status = FTC_ERROR;
    {
        char bad[600];
        size_t length = 0;
        bad[0] = '\0';
        for (size_t i = 0; i < nvr; ++i) {
            int is_time = type == FTC_REAL && time_vr >= 0 && vr[i] == (unsigned long)time_vr;
            int is_extra = type == FTC_REAL && vr[i] >= FTC_N_VALUES && inst->extra_real != NULL &&
                           inst->extra_real(inst, vr[i], NULL);
            if (!is_time && !is_extra && (vr[i] >= FTC_N_VALUES || ftc_variables[vr[i]].type != type)) {
                int written = snprintf(bad + length, sizeof bad - length, "%s%u", length ? ", " : "", vr[i]);
                if (written > 0 && length + (size_t)written < sizeof bad) length += (size_t)written;
            }
        }
        if (length) {
            char what[800];
            snprintf(what, sizeof what, "no %s variable of this FMU has value reference%s %s", inst->type_names[type],
                     strchr(bad, ',') ? "s" : "", bad);
            ftc_refuse_call(inst, function, what);
            return FTC_ERROR;
        }
    }
    for (size_t i = 0; i < nvr; ++i) {
        if (type == FTC_REAL && time_vr >= 0 && vr[i] == (unsigned long)time_vr) values[i] = inst->state.time;
        else if (vr[i] >= FTC_N_VALUES) {  /* a Model Exchange state, derivative or event indicator */
            if (inst->extra_real(inst, vr[i], &values[i]) != 1) {
                values[i] = NAN;
                status = FTC_ERROR;
            }
        }
        else values[i] = (status == FTC_OK || type != FTC_REAL) ? inst->state.values[vr[i]] : NAN;
    }
    return status;
}

ftc_status ftc_get(ftc_instance *inst, const char *function, const unsigned int vr[], size_t nvr, ftc_type type,
                   long time_vr, void *values, ftc_store store)
{
    double buffer[64], *read = nvr <= 64 ? buffer : (double *)malloc(nvr * sizeof(double));
    ftc_status status;
    if (read == NULL) return FTC_ERROR;
    status = ftc_get_values(inst, function, vr, nvr, type, time_vr, read);
    if (status != FTC_ERROR || type == FTC_REAL)
        for (size_t i = 0; i < nvr; ++i) store(inst, vr[i], read[i], values, i);
    if (read != buffer) free(read);
    return status;
}

const char *ftc_string_value(const ftc_instance *inst, unsigned int vr, double value)
{
    const ftc_variable *v = &ftc_variables[vr];
    int code = (int)value;
    if (v->numbers_slot >= 0) return inst->state.numbers[v->numbers_slot].text;
    if (code >= 0 && code < v->n_choices) return v->choices[code];
    return "";
}

/* ------------------------------------------------------------------------------ FMU states */
/* The box of `state` if it is an FMU state of this FMU, else NULL (after logging why). */
static ftc_state_box *ftc_own_box(ftc_instance *inst, const char *function, const void *state)
{
    const ftc_state_box *box = (const ftc_state_box *)state;
    if (box->magic != FTC_STATE_MAGIC) {
        ftc_refuse_call(inst, function, "the FMU state is not one of this FMU's (not a state its get or "
                                        "deserialize function returned, or one freed)");
        return NULL;
    }
    if (box->runtime != FTC_RUNTIME_NATIVE || box->size != sizeof(ftc_state) ||
        strncmp(box->guid, FTC_GUID, FTC_GUID_SIZE) != 0) {
        ftc_refuse_call(inst, function, "the FMU state is not one of this FMU's (it was taken from another FMU)");
        return NULL;
    }
    return (ftc_state_box *)box;
}

static ftc_state_box *ftc_new_box(void)
{
    ftc_state_box *box = (ftc_state_box *)calloc(1, sizeof(ftc_state_box));
    if (box == NULL) return NULL;
    box->magic = FTC_STATE_MAGIC;
    box->runtime = FTC_RUNTIME_NATIVE;
    box->size = sizeof(ftc_state);
    snprintf(box->guid, sizeof box->guid, "%s", FTC_GUID);
    return box;
}

/* The values a state's fields may have, read from a payload of sizeof(ftc_state) bytes (it passed
   its checksum; this keeps a forged one from indexing outside the instance's arrays). */
static int ftc_payload_is_sound(const unsigned char *payload)
{
    ftc_mode mode;
    memcpy(&mode, payload + offsetof(ftc_state, mode), sizeof mode);
    if ((unsigned)mode >= FTC_N_MODES) return 0;
    for (int k = 0; k < FTC_N_DELAYS; ++k) {
        long count;
        memcpy(&count, payload + offsetof(ftc_state, delays) + k * sizeof(ftc_delay) + offsetof(ftc_delay, count),
               sizeof count);
        if (count < 0) return 0;
    }
    for (int k = 0; k < FTC_N_NUMBERS; ++k) {
        const unsigned char *numbers = payload + offsetof(ftc_state, numbers) + k * sizeof(ftc_numbers);
        int rows, columns;
        memcpy(&rows, numbers + offsetof(ftc_numbers, rows), sizeof rows);
        memcpy(&columns, numbers + offsetof(ftc_numbers, columns), sizeof columns);
        if (rows < 0 || rows > FTC_NUMBERS_MAX_ROWS || columns < 0 || columns > FTC_NUMBERS_MAX_COLUMNS ||
            memchr(numbers + offsetof(ftc_numbers, text), '\0', FTC_NUMBERS_TEXT + 1) == NULL)
            return 0;
    }
    return 1;
}

ftc_status ftc_get_state(ftc_instance *inst, const char *function, void **state)
{
    ftc_state_box *box;
    if (ftc_null_argument(inst, function, "FMUstate", state)) return FTC_ERROR;
    if (*state != NULL) {
        box = ftc_own_box(inst, function, *state);
        if (box == NULL) return FTC_ERROR;
    } else {
        box = ftc_new_box();
        if (box == NULL) {
            ftc_refuse_call(inst, function, "out of memory");
            return FTC_ERROR;
        }
    }
    memcpy(&box->state, &inst->state, sizeof(ftc_state));
    *state = box;
    return FTC_OK;
}

ftc_status ftc_set_state(ftc_instance *inst, const char *function, const void *state)
{
    const ftc_state_box *box;
    if (ftc_null_argument(inst, function, "FMUstate", state)) return FTC_ERROR;
    box = ftc_own_box(inst, function, state);
    if (box == NULL) return FTC_ERROR;
    memcpy(&inst->state, &box->state, sizeof(ftc_state));
    return FTC_OK;
}

ftc_status ftc_free_state(ftc_instance *inst, const char *function, void **state)
{
    ftc_state_box *box;
    if (state == NULL || *state == NULL) return FTC_OK;   /* FMI: a NULL state is ignored */
    box = ftc_own_box(inst, function, *state);
    if (box == NULL) return FTC_ERROR;
    box->magic = 0;
    free(box);
    *state = NULL;
    return FTC_OK;
}

/* The little-endian 64-bit word at bytes[0..8), the same on every platform (one load: memcpy). */
static uint64_t ftc_le64(const unsigned char *bytes)
{
    uint64_t word;
    memcpy(&word, bytes, sizeof word);
#if defined(__BYTE_ORDER__) && defined(__ORDER_BIG_ENDIAN__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    word = ((word & 0x00000000000000FFull) << 56) | ((word & 0x000000000000FF00ull) << 40) |
           ((word & 0x0000000000FF0000ull) << 24) | ((word & 0x00000000FF000000ull) << 8) |
           ((word & 0x000000FF00000000ull) >> 8) | ((word & 0x0000FF0000000000ull) >> 24) |
           ((word & 0x00FF000000000000ull) >> 40) | ((word & 0xFF00000000000000ull) >> 56);
#endif
    return word;
}

/* CRC-32 (ISO-HDLC, zlib's crc32) of bytes[0..n), continuing from crc (0 to start).

   Slicing by 8 (eight bytes per round through eight tables, the byte-wise loop for the rest): a
   state with delay lines is megabytes, and the byte-wise loop made its checksum most of the cost of
   fmi2SerializeFMUstate. The tables are built on each call (2,048 entries, microseconds), so the
   function keeps no static state two instances could race on. */
static uint32_t ftc_crc32(uint32_t crc, const unsigned char *bytes, size_t n)
{
    uint32_t table[8][256];
    for (uint32_t k = 0; k < 256; ++k) {
        uint32_t c = k;
        for (int bit = 0; bit < 8; ++bit) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        table[0][k] = c;
    }
    for (uint32_t k = 0; k < 256; ++k)
        for (int slice = 1; slice < 8; ++slice)
            table[slice][k] = (table[slice - 1][k] >> 8) ^ table[0][table[slice - 1][k] & 0xFFu];
    crc = ~crc;
    for (; n >= 8; bytes += 8, n -= 8) {
        uint64_t word = ftc_le64(bytes);
        uint32_t low = crc ^ (uint32_t)word, high = (uint32_t)(word >> 32);
        crc = table[7][low & 0xFFu] ^ table[6][(low >> 8) & 0xFFu] ^ table[5][(low >> 16) & 0xFFu] ^
              table[4][low >> 24] ^ table[3][high & 0xFFu] ^ table[2][(high >> 8) & 0xFFu] ^
              table[1][(high >> 16) & 0xFFu] ^ table[0][high >> 24];
    }
    for (; n > 0; ++bytes, --n) crc = table[0][(crc ^ *bytes) & 0xFFu] ^ (crc >> 8);
    return ~crc;
}

ftc_status ftc_serialized_state_size(ftc_instance *inst, const char *function, const void *state, size_t *size)
{
    if (ftc_null_argument(inst, function, "FMUstate", state) || ftc_null_argument(inst, function, "size", size))
        return FTC_ERROR;
    if (ftc_own_box(inst, function, state) == NULL) return FTC_ERROR;
    *size = sizeof(ftc_serial_header) + sizeof(ftc_state);
    return FTC_OK;
}

ftc_status ftc_serialize_state(ftc_instance *inst, const char *function, const void *state,
                               unsigned char *serialized, size_t size)
{
    ftc_serial_header header;
    const ftc_state_box *box;
    char what[300];
    if (ftc_null_argument(inst, function, "FMUstate", state) ||
        ftc_null_argument(inst, function, "serializedState", serialized))
        return FTC_ERROR;
    box = ftc_own_box(inst, function, state);
    if (box == NULL) return FTC_ERROR;
    if (size != sizeof header + sizeof(ftc_state)) {
        snprintf(what, sizeof what, "size = %lu: the serialized state has %lu bytes", (unsigned long)size,
                 (unsigned long)(sizeof header + sizeof(ftc_state)));
        ftc_refuse_call(inst, function, what);
        return FTC_ERROR;
    }
    memset(&header, 0, sizeof header);
    memcpy(header.magic, FTC_SERIAL_MAGIC, sizeof header.magic);
    header.version = FTC_SERIAL_VERSION;
    header.runtime = FTC_RUNTIME_NATIVE;
    header.size = sizeof(ftc_state);
    snprintf(header.guid, sizeof header.guid, "%s", FTC_GUID);
    memcpy(serialized, &header, sizeof header);
    memcpy(serialized + sizeof header, &box->state, sizeof(ftc_state));
    header.crc = ftc_crc32(0, serialized, size);
    memcpy(serialized, &header, sizeof header);
    return FTC_OK;
}

ftc_status ftc_deserialize_state(ftc_instance *inst, const char *function, const unsigned char *serialized,
                                 size_t size, void **state)
{
    ftc_serial_header header;
    ftc_state_box *box;
    char what[500], detail[300];
    const char *problem = NULL;
    const unsigned char *payload = serialized + sizeof header;
    if (ftc_null_argument(inst, function, "FMUstate", state) ||
        ftc_null_array(inst, function, "serializedState", serialized, "size", size))
        return FTC_ERROR;
    if (size < sizeof header) {
        snprintf(detail, sizeof detail, "%lu bytes are fewer than its %lu-byte header", (unsigned long)size,
                 (unsigned long)sizeof header);
        problem = detail;
    } else {
        memcpy(&header, serialized, sizeof header);
        if (memcmp(header.magic, FTC_SERIAL_MAGIC, sizeof header.magic) != 0) {
            problem = "it has no ftc-fmu state header";
        } else if (header.version != FTC_SERIAL_VERSION) {
            snprintf(detail, sizeof detail, "format version %lu, this FMU reads version %u",
                     (unsigned long)header.version, FTC_SERIAL_VERSION);
            problem = detail;
        } else if (header.size != size - sizeof header) {
            snprintf(detail, sizeof detail, "%lu bytes, its header says %llu", (unsigned long)size,
                     (unsigned long long)header.size + sizeof header);
            problem = detail;
        } else {
            uint32_t crc = header.crc;
            header.crc = 0;
            if (ftc_crc32(ftc_crc32(0, (const unsigned char *)&header, sizeof header), payload, size - sizeof header)
                != crc)
                problem = "its checksum does not match (the bytes were changed or damaged)";
            else if (header.runtime != FTC_RUNTIME_NATIVE || strncmp(header.guid, FTC_GUID, sizeof header.guid) != 0)
                problem = "it was written by another FMU";
            else if (header.size != sizeof(ftc_state) || !ftc_payload_is_sound(payload))
                problem = "its fields are not those of this FMU's state";
        }
    }
    if (problem != NULL) {
        snprintf(what, sizeof what, "not a serialized state of this FMU: %s", problem);
        ftc_refuse_call(inst, function, what);
        return FTC_ERROR;
    }
    if (*state != NULL) {
        box = ftc_own_box(inst, function, *state);
        if (box == NULL) return FTC_ERROR;
    } else {
        box = ftc_new_box();
        if (box == NULL) {
            ftc_refuse_call(inst, function, "out of memory");
            return FTC_ERROR;
        }
    }
    memcpy(&box->state, payload, sizeof(ftc_state));
    *state = box;
    return FTC_OK;
}

/* ------------------------------------------------------------------------------ randomness */
void ftc_seed_rng(ftc_rng *rng, const double *seeds, int n)
{
#if FTC_N_RNGS > 0
    if (n == 1) {
        ftc_rng_seed(rng, (uint64_t)seeds[0]);
    } else {
        uint64_t words[8];
        for (int k = 0; k < n && k < 8; ++k) words[k] = (uint64_t)seeds[k];
        ftc_rng_seed_sequence(rng, words, (size_t)(n < 8 ? n : 8));
    }
#else
    (void)rng; (void)seeds; (void)n;
#endif
}
