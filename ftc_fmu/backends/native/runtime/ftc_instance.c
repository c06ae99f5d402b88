/*
 * ftc-fmu native runtime: one FMU instance, whatever the FMI version that drives it.
 *
 * It behaves as the Python FMU of the same block (ftc_fmu/backends/python/slave.py) does:
 *  - a refused parameter or input value keeps the old value, logs an error naming the variable,
 *    the value and what is allowed, and the setter returns an error;
 *  - parameter relations are checked when initialization ends (or at the first output read);
 *  - direct-feedthrough outputs are evaluated when read, from the inputs set last;
 *  - after a step from t with size h the outputs refer to t + h; an error in a step is
 *    remembered and refuses every later step until an FMU state is restored or the instance reset;
 *  - an FMU state is a copy of the ftc_state struct; serialized, it carries a header with the
 *    GUID (FMI 3.0: the instantiation token) of the FMU that wrote it.
 * fmi2_cosim.c and fmi3_cosim.c map their FMI version's functions onto these.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ftc_runtime.h"

#define FTC_SERIAL_MAGIC 0x46544331u  /* "FTC1" */
#define FTC_SERIAL_VERSION 1u

typedef struct {
    uint32_t magic;
    uint32_t version;
    uint64_t size;
    char guid[64];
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

/* Remember an error that makes every later doStep fail (until a state is restored). */
static void ftc_remember(ftc_instance *inst, const char *message)
{
    snprintf(inst->state.failure, sizeof inst->state.failure, "%s", message);
    inst->state.has_failure = 1;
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
    if (ftc_model_check(inst) == 0) ftc_model_init(inst);   /* defaults pass their checks */
}

int ftc_instance_init(ftc_instance *inst, const char *instance_name, ftc_log_function log,
                      const char *const *type_names, int logging_on)
{
    inst->values = inst->state.values;
    inst->states = inst->state.states;
    inst->rngs = inst->state.rngs;
    inst->log = log;
    inst->type_names = type_names;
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
    inst->state.initialized = 0;
    inst->state.needs_reset = 1;
}

ftc_status ftc_exit_initialization(ftc_instance *inst)
{
    inst->state.needs_reset = 0;
    inst->state.outputs_stale = 1;
    if (ftc_reset_block(inst, "initializing")) {
        ftc_remember(inst, inst->message);
        return FTC_ERROR;
    }
    inst->state.initialized = 1;
    inst->state.has_failure = 0;
    inst->state.failure[0] = '\0';
    return FTC_OK;
}

ftc_status ftc_do_step(ftc_instance *inst, double t, double h)
{
    char text[2 * FTC_MESSAGE_SIZE + 512], name[300];
    ftc_instance_repr(inst, name, sizeof name);
    if (inst->state.has_failure) {
        snprintf(text, sizeof text, "%s (instance %s) refusing doStep at t = %.9g s after an earlier error: %s",
                 FTC_BLOCK_NAME, name, t, inst->state.failure);
        ftc_log(inst, FTC_ERROR, "logStatusError", text);
        return FTC_ERROR;
    }
    ftc_message_begin(inst);
    if (ftc_model_advance(inst, t, h)) {
        snprintf(text, sizeof text, "%s (instance %s) failed in doStep at t = %.9g s with h = %.9g s: %s: %s",
                 FTC_BLOCK_NAME, name, t, h, inst->failed_error, inst->message);
        ftc_log(inst, FTC_ERROR, "logStatusError", text);
        ftc_remember(inst, text);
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

ftc_status ftc_set_value(ftc_instance *inst, unsigned int vr, ftc_type type, double value, const char *string_value)
{
    char what[200];
    const ftc_variable *v;
    double converted = value;
    if (vr >= FTC_N_VALUES || ftc_variables[vr].type != type || ftc_variables[vr].causality == FTC_OUTPUT) {
        snprintf(what, sizeof what, "setting value reference %u: it is not a settable %s variable of this FMU",
                 vr, inst->type_names[type]);
        ftc_refuse(inst, what);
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

ftc_status ftc_set(ftc_instance *inst, const unsigned int vr[], size_t nvr, ftc_type type, const void *values,
                   ftc_load load)
{
    ftc_status status = FTC_OK;
    for (size_t i = 0; i < nvr; ++i) {
        ftc_status s = type == FTC_STRING
            ? ftc_set_value(inst, vr[i], type, 0.0, ((const char *const *)values)[i])
            : ftc_set_value(inst, vr[i], type, load(values, i), NULL);
        if (s > status) status = s;
    }
    return status;
}

/* Reads vr[0..nvr) of one type into values (doubles); outputs are evaluated first if stale. */
static ftc_status ftc_get_values(ftc_instance *inst, const unsigned int vr[], size_t nvr, ftc_type type,
                                 long time_vr, double *values)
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
            snprintf(what, sizeof what, "reading value reference(s) %s: not %s variables of this FMU", bad,
                     inst->type_names[type]);
            ftc_refuse(inst, what);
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

ftc_status ftc_get(ftc_instance *inst, const unsigned int vr[], size_t nvr, ftc_type type, long time_vr,
                   void *values, ftc_store store)
{
    double buffer[64], *read = nvr <= 64 ? buffer : (double *)malloc(nvr * sizeof(double));
    ftc_status status;
    if (read == NULL) return FTC_ERROR;
    status = ftc_get_values(inst, vr, nvr, type, time_vr, read);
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
ftc_status ftc_get_state(ftc_instance *inst, void **state)
{
    ftc_state *copy = (ftc_state *)(*state != NULL ? *state : malloc(sizeof(ftc_state)));
    if (copy == NULL) return FTC_ERROR;
    memcpy(copy, &inst->state, sizeof(ftc_state));
    *state = copy;
    return FTC_OK;
}

ftc_status ftc_set_state(ftc_instance *inst, const void *state)
{
    if (state == NULL) return FTC_ERROR;
    memcpy(&inst->state, state, sizeof(ftc_state));
    return FTC_OK;
}

void ftc_free_state(void **state)
{
    if (state != NULL) {
        free(*state);
        *state = NULL;
    }
}

size_t ftc_serialized_state_size(void) { return sizeof(ftc_serial_header) + sizeof(ftc_state); }

ftc_status ftc_serialize_state(const void *state, unsigned char *serialized, size_t size)
{
    ftc_serial_header header;
    if (state == NULL || size < sizeof header + sizeof(ftc_state)) return FTC_ERROR;
    memset(&header, 0, sizeof header);
    header.magic = FTC_SERIAL_MAGIC;
    header.version = FTC_SERIAL_VERSION;
    header.size = sizeof(ftc_state);
    snprintf(header.guid, sizeof header.guid, "%s", FTC_GUID);
    memcpy(serialized, &header, sizeof header);
    memcpy(serialized + sizeof header, state, sizeof(ftc_state));
    return FTC_OK;
}

ftc_status ftc_deserialize_state(ftc_instance *inst, const unsigned char *serialized, size_t size, void **state)
{
    ftc_serial_header header;
    ftc_state *copy;
    if (size != sizeof header + sizeof(ftc_state)) {
        ftc_refuse(inst, "a serialized FMU state: its size does not match this FMU's state");
        return FTC_ERROR;
    }
    memcpy(&header, serialized, sizeof header);
    if (header.magic != FTC_SERIAL_MAGIC || header.version != FTC_SERIAL_VERSION ||
        header.size != sizeof(ftc_state) || strncmp(header.guid, FTC_GUID, sizeof header.guid) != 0) {
        ftc_refuse(inst, "a serialized FMU state: it was not written by this FMU (header, version or GUID differ)");
        return FTC_ERROR;
    }
    copy = (ftc_state *)(*state != NULL ? *state : malloc(sizeof(ftc_state)));
    if (copy == NULL) return FTC_ERROR;
    memcpy(copy, serialized + sizeof header, sizeof(ftc_state));
    *state = copy;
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
