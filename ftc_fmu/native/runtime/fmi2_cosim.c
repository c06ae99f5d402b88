/*
 * ftc-fmu native runtime: the FMI 2.0 co-simulation interface, written once for every model.
 *
 * It behaves as the Python FMU of the same block (ftc_fmu/fmi/slave.py) does:
 *  - a refused parameter or input value keeps the old value, logs an error naming the variable,
 *    the value and what is allowed, returns fmi2Error, and makes the next fmi2DoStep return
 *    fmi2Discard with the same message;
 *  - parameter relations are checked when initialization ends (or at the first output read);
 *  - direct-feedthrough outputs are evaluated when read, from the inputs set last;
 *  - after fmi2DoStep(t, h) the outputs refer to t + h.
 * The model (variable table, defaults, kernels) comes from the generated model.c.
 */
#include <stdarg.h>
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
/* The message goes as the logger's format string with every '%' doubled (a host that formats it
   prints the text; the Python FMUs' binary does the same). */
static void ftc_log(ftc_instance *inst, fmi2Status status, const char *category, const char *message)
{
    char escaped[2 * FTC_MESSAGE_SIZE + 1024];
    size_t k = 0;
    if (inst->functions == NULL || inst->functions->logger == NULL) return;
    for (const char *c = message; *c && k + 2 < sizeof escaped; ++c) {
        if (*c == '%') escaped[k++] = '%';
        escaped[k++] = *c;
    }
    escaped[k] = '\0';
    inst->functions->logger(inst->functions->componentEnvironment, inst->instance_name, status, category, escaped);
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
    ftc_log(inst, fmi2Error, "logStatusError", text);
    snprintf(inst->message, sizeof inst->message, "%s", text);
}

/* Logs "<Block> (instance '<name>') refused <what>". */
static void ftc_refuse(ftc_instance *inst, const char *what)
{
    char text[1024], name[300];
    ftc_instance_repr(inst, name, sizeof name);
    snprintf(text, sizeof text, "%s (instance %s) refused %s", FTC_BLOCK_NAME, name, what);
    ftc_log(inst, fmi2Error, "logStatusError", text);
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

/* The state of a new instance: defaults, inputs at their start values, reset at t = 0. */
static void ftc_new_block(ftc_instance *inst)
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

static int ftc_evaluate_outputs(ftc_instance *inst)
{
    const char *action = "evaluating outputs";
    if (!inst->state.outputs_stale) return 0;
    if (inst->state.needs_reset) {
        inst->state.time = inst->state.start_time;
        if (ftc_reset_block(inst, action)) return 1;
        inst->state.needs_reset = 0;
    }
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

static fmi2Status ftc_set_value(ftc_instance *inst, fmi2ValueReference vr, ftc_type type, double value,
                                const char *string_value)
{
    static const char *const type_names[] = {"Real", "Integer", "Boolean", "String"};
    char what[200];
    const ftc_variable *v;
    double converted = value;
    if (vr >= FTC_N_VALUES || ftc_variables[vr].type != type || ftc_variables[vr].causality == FTC_OUTPUT) {
        snprintf(what, sizeof what, "setting value reference %u: it is not a settable %s variable of this FMU",
                 (unsigned)vr, type_names[type]);
        ftc_refuse(inst, what);
        return fmi2Error;
    }
    v = &ftc_variables[vr];
    if (v->causality == FTC_PARAMETER) {
        if (!ftc_check_parameter(inst, v, value, string_value, &converted)) return fmi2Error;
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
            return fmi2Error;
        }
        if (type == FTC_STRING) {
            int found = -1;
            for (int k = 0; k < v->n_spellings; ++k)
                if (string_value != NULL && strcmp(string_value, v->spellings[k]) == 0) found = v->spelling_codes[k];
            if (found < 0) return fmi2Error;
            converted = (double)found;
        }
        inst->state.values[vr] = converted;
    }
    inst->state.outputs_stale = 1;
    return fmi2OK;
}

/* Reads vr[0..nvr) of one type into values (doubles); outputs are evaluated first if stale. */
static fmi2Status ftc_get_values(ftc_instance *inst, const fmi2ValueReference vr[], size_t nvr, ftc_type type,
                                 double *values)
{
    static const char *const type_names[] = {"Real", "Integer", "Boolean", "String"};
    fmi2Status status = fmi2OK;
    int reads_output = 0;
    for (size_t i = 0; i < nvr; ++i)
        if (vr[i] < FTC_N_VALUES && ftc_variables[vr[i]].causality == FTC_OUTPUT) reads_output = 1;
    if (reads_output && inst->state.outputs_stale && ftc_evaluate_outputs(inst)) status = fmi2Error;
    {
        char bad[600];
        size_t length = 0;
        bad[0] = '\0';
        for (size_t i = 0; i < nvr; ++i) {
            if (vr[i] >= FTC_N_VALUES || ftc_variables[vr[i]].type != type) {
                int written = snprintf(bad + length, sizeof bad - length, "%s%u", length ? ", " : "", (unsigned)vr[i]);
                if (written > 0 && length + (size_t)written < sizeof bad) length += (size_t)written;
            }
        }
        if (length) {
            char what[800];
            snprintf(what, sizeof what, "reading value reference(s) %s: not %s variables of this FMU", bad,
                     type_names[type]);
            ftc_refuse(inst, what);
            return fmi2Error;
        }
    }
    for (size_t i = 0; i < nvr; ++i)
        values[i] = (status == fmi2OK || type != FTC_REAL) ? inst->state.values[vr[i]] : NAN;
    return status;
}

/* ------------------------------------------------------------------------------ FMI 2.0 */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    (void)nCategories; (void)categories;
    ((ftc_instance *)c)->logging_on = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    ftc_instance *inst;
    (void)fmuResourceLocation; (void)visible;
    if (fmuType != fmi2CoSimulation) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              FTC_BLOCK_NAME " is a co-simulation FMU: fmi2Instantiate needs fmi2CoSimulation");
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, FTC_GUID) != 0) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              "fmi2Instantiate: the GUID does not match this FMU's modelDescription.xml");
        return NULL;
    }
    inst = (ftc_instance *)calloc(1, sizeof(ftc_instance));
    if (inst == NULL) return NULL;
    inst->values = inst->state.values;
    inst->states = inst->state.states;
    inst->rngs = inst->state.rngs;
    inst->functions = functions;
    inst->logging_on = loggingOn;
    inst->instance_name = (char *)malloc(strlen(instanceName ? instanceName : "") + 1);
    if (inst->instance_name == NULL) { free(inst); return NULL; }
    strcpy(inst->instance_name, instanceName ? instanceName : "");
    ftc_new_block(inst);
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    ftc_instance *inst = (ftc_instance *)c;
    if (inst == NULL) return;
    free(inst->instance_name);
    free(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    ((ftc_instance *)c)->state.start_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ftc_instance *inst = (ftc_instance *)c;
    inst->state.initialized = 0;
    inst->state.needs_reset = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    ftc_instance *inst = (ftc_instance *)c;
    inst->state.needs_reset = 0;
    inst->state.outputs_stale = 1;
    if (ftc_reset_block(inst, "initializing")) {
        ftc_remember(inst, inst->message);
        return fmi2Error;
    }
    inst->state.initialized = 1;
    inst->state.has_failure = 0;
    inst->state.failure[0] = '\0';
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c)
{
    ftc_new_block((ftc_instance *)c);
    return fmi2OK;
}

#define FTC_GETTER(NAME, FMI_TYPE, FTC_KIND, CONVERT)                                                      \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, FMI_TYPE value[])          \
    {                                                                                                      \
        ftc_instance *inst = (ftc_instance *)c;                                                            \
        double buffer[64], *values = nvr <= 64 ? buffer : (double *)malloc(nvr * sizeof(double));          \
        fmi2Status status;                                                                                 \
        if (values == NULL) return fmi2Error;                                                              \
        status = ftc_get_values(inst, vr, nvr, FTC_KIND, values);                                          \
        if (status != fmi2Error || FTC_KIND == FTC_REAL)                                                   \
            for (size_t i = 0; i < nvr; ++i) { double x = values[i]; value[i] = CONVERT; }                 \
        if (values != buffer) free(values);                                                                \
        return status;                                                                                     \
    }
FTC_GETTER(fmi2GetReal, fmi2Real, FTC_REAL, x)
FTC_GETTER(fmi2GetInteger, fmi2Integer, FTC_INTEGER, (fmi2Integer)x)
FTC_GETTER(fmi2GetBoolean, fmi2Boolean, FTC_BOOLEAN, (x != 0.0) ? fmi2True : fmi2False)

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    ftc_instance *inst = (ftc_instance *)c;
    double buffer[64], *values = nvr <= 64 ? buffer : (double *)malloc(nvr * sizeof(double));
    fmi2Status status;
    if (values == NULL) return fmi2Error;
    status = ftc_get_values(inst, vr, nvr, FTC_STRING, values);
    if (status == fmi2OK) {
        for (size_t i = 0; i < nvr; ++i) {
            const ftc_variable *v = &ftc_variables[vr[i]];
            int code = (int)values[i];
            value[i] = "";
            if (v->numbers_slot >= 0) value[i] = inst->state.numbers[v->numbers_slot].text;
            else if (code >= 0 && code < v->n_choices) value[i] = v->choices[code];
        }
    }
    if (values != buffer) free(values);
    return status;
}

#define FTC_SETTER(NAME, FMI_TYPE, FTC_KIND)                                                               \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const FMI_TYPE value[])    \
    {                                                                                                      \
        ftc_instance *inst = (ftc_instance *)c;                                                            \
        fmi2Status status = fmi2OK;                                                                        \
        for (size_t i = 0; i < nvr; ++i) {                                                                 \
            fmi2Status s = ftc_set_value(inst, vr[i], FTC_KIND, (double)value[i], NULL);                   \
            if (s > status) status = s;                                                                    \
        }                                                                                                  \
        return status;                                                                                     \
    }
FTC_SETTER(fmi2SetReal, fmi2Real, FTC_REAL)
FTC_SETTER(fmi2SetInteger, fmi2Integer, FTC_INTEGER)

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    ftc_instance *inst = (ftc_instance *)c;
    fmi2Status status = fmi2OK;
    for (size_t i = 0; i < nvr; ++i) {
        fmi2Status s = ftc_set_value(inst, vr[i], FTC_BOOLEAN, value[i] ? 1.0 : 0.0, NULL);
        if (s > status) status = s;
    }
    return status;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    ftc_instance *inst = (ftc_instance *)c;
    fmi2Status status = fmi2OK;
    for (size_t i = 0; i < nvr; ++i) {
        fmi2Status s = ftc_set_value(inst, vr[i], FTC_STRING, 0.0, value[i]);
        if (s > status) status = s;
    }
    return status;
}

/* ---- FMU state: a copy of the instance's ftc_state ------------------------------------ */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    ftc_instance *inst = (ftc_instance *)c;
    ftc_state *copy = (ftc_state *)(*FMUstate != NULL ? *FMUstate : malloc(sizeof(ftc_state)));
    if (copy == NULL) return fmi2Error;
    memcpy(copy, &inst->state, sizeof(ftc_state));
    *FMUstate = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    ftc_instance *inst = (ftc_instance *)c;
    if (FMUstate == NULL) return fmi2Error;
    memcpy(&inst->state, FMUstate, sizeof(ftc_state));
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)c;
    if (FMUstate != NULL) {
        free(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    (void)c; (void)FMUstate;
    *size = sizeof(ftc_serial_header) + sizeof(ftc_state);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    ftc_serial_header header;
    (void)c;
    if (FMUstate == NULL || size < sizeof header + sizeof(ftc_state)) return fmi2Error;
    memset(&header, 0, sizeof header);
    header.magic = FTC_SERIAL_MAGIC;
    header.version = FTC_SERIAL_VERSION;
    header.size = sizeof(ftc_state);
    snprintf(header.guid, sizeof header.guid, "%s", FTC_GUID);
    memcpy(serializedState, &header, sizeof header);
    memcpy(serializedState + sizeof header, FMUstate, sizeof(ftc_state));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    ftc_instance *inst = (ftc_instance *)c;
    ftc_serial_header header;
    ftc_state *copy;
    if (size != sizeof header + sizeof(ftc_state)) {
        ftc_refuse(inst, "a serialized FMU state: its size does not match this FMU's state");
        return fmi2Error;
    }
    memcpy(&header, serializedState, sizeof header);
    if (header.magic != FTC_SERIAL_MAGIC || header.version != FTC_SERIAL_VERSION ||
        header.size != sizeof(ftc_state) || strncmp(header.guid, FTC_GUID, sizeof header.guid) != 0) {
        ftc_refuse(inst, "a serialized FMU state: it was not written by this FMU (header, version or GUID differ)");
        return fmi2Error;
    }
    copy = (ftc_state *)(*FMUstate != NULL ? *FMUstate : malloc(sizeof(ftc_state)));
    if (copy == NULL) return fmi2Error;
    memcpy(copy, serializedState + sizeof header, sizeof(ftc_state));
    *FMUstate = copy;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    ftc_refuse((ftc_instance *)c, "fmi2GetDirectionalDerivative: providesDirectionalDerivative is false");
    return fmi2Error;
}

/* ---- co-simulation ---------------------------------------------------------------------- */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    ftc_refuse((ftc_instance *)c, "fmi2SetRealInputDerivatives: canInterpolateInputs is false");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    ftc_refuse((ftc_instance *)c, "fmi2GetRealOutputDerivatives: maxOutputDerivativeOrder is 0");
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    ftc_instance *inst = (ftc_instance *)c;
    char text[2 * FTC_MESSAGE_SIZE + 512], name[300];
    (void)noSetFMUStatePriorToCurrentPoint;
    ftc_instance_repr(inst, name, sizeof name);
    if (inst->state.has_failure) {
        snprintf(text, sizeof text, "%s (instance %s) refusing doStep at t = %.9g s after an earlier error: %s",
                 FTC_BLOCK_NAME, name, currentCommunicationPoint, inst->state.failure);
        ftc_log(inst, fmi2Error, "logStatusError", text);
        return fmi2Error;
    }
    ftc_message_begin(inst);
    if (ftc_model_advance(inst, currentCommunicationPoint, communicationStepSize)) {
        snprintf(text, sizeof text, "%s (instance %s) failed in doStep at t = %.9g s with h = %.9g s: %s: %s",
                 FTC_BLOCK_NAME, name, currentCommunicationPoint, communicationStepSize, inst->failed_error,
                 inst->message);
        ftc_log(inst, fmi2Error, "logStatusError", text);
        ftc_remember(inst, text);
        return fmi2Error;
    }
    inst->state.time = currentCommunicationPoint + communicationStepSize;
    inst->state.outputs_stale = 1;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)c; (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    ftc_instance *inst = (ftc_instance *)c;
    if (s == fmi2LastSuccessfulTime) {
        *value = inst->state.time;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)c; (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    (void)c;
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)c; (void)s; (void)value;
    return fmi2Discard;
}

/* ---- randomness ------------------------------------------------------------------------- */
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
