/*
 * ftc-fmu native runtime: the FMI 2.0 co-simulation interface, written once for every model.
 *
 * Each function maps FMI 2.0 onto the version-independent instance of ftc_instance.c (which
 * behaves as the Python FMU of the same block, ftc_fmu/backends/python/slave.py, does). What is FMI 2.0's
 * own stays here: the logger (a format string), fmi2Instantiate's checks, the status inquiries,
 * and the refusals of the functions the capability flags exclude.
 * The model (variable table, defaults, kernels) comes from the generated model.c.
 * fmi2_me.c includes this file with FTC_FMI2_MODEL_EXCHANGE defined: the functions both interfaces
 * have, without the co-simulation ones.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "ftc_runtime.h"

static const char *const ftc_fmi2_type_names[] = {"Real", "Integer", "Boolean", "String"};
/* FMI 2.0's names of the states (2.1.3 co-simulation, 3.2.3 Model Exchange), by ftc_mode. */
static const char *const ftc_fmi2_mode_names[] = {"instantiated", "initialization mode", "step complete", "event mode",
                                                  "continuous-time mode", "terminated", "error"};
static const ftc_api ftc_fmi2_api = {
    ftc_fmi2_type_names, ftc_fmi2_mode_names, "fmi2EnterInitializationMode", "fmi2ExitInitializationMode",
#ifdef FTC_FMI2_MODEL_EXCHANGE
    "fmi2EnterEventMode", "fmi2EnterContinuousTimeMode",
#else
    NULL, NULL,
#endif
    "fmi2Terminate", "fmi2Reset", "fmi2SetFMUstate",
#ifdef FTC_FMI2_MODEL_EXCHANGE
    FTC_EVENT_MODE
#else
    FTC_STEP_MODE
#endif
};

/* The states each function is allowed in (FMI 2.0, 2.1.3 and 3.2.3; after an error only what
   FMI allows then: the getters for diagnosis, the FMU state functions, fmi2Reset, fmi2FreeInstance). */
#define FTC_ERR FTC_IN(FTC_ERROR_STATE)
#define FTC_ANY FTC_ANY_MODE
#define FTC_INST FTC_IN(FTC_INSTANTIATED)
#define FTC_INIT FTC_IN(FTC_INITIALIZATION_MODE)
#define FTC_STEP FTC_IN(FTC_STEP_MODE)
#define FTC_EVENT FTC_IN(FTC_EVENT_MODE)
#define FTC_CONT FTC_IN(FTC_CONTINUOUS_TIME_MODE)
#define FTC_TERM FTC_IN(FTC_TERMINATED)
#define FTC_MODES_GET (FTC_INIT | FTC_RUNNING | FTC_TERM | FTC_ERR)
#define FTC_MODES_SET_REAL (FTC_INST | FTC_INIT | FTC_STEP | FTC_EVENT | FTC_CONT)
#define FTC_MODES_SET_DISCRETE (FTC_INST | FTC_INIT | FTC_STEP | FTC_EVENT)
#define FTC_MODES_TERMINATE (FTC_STEP | FTC_EVENT | FTC_CONT)

/* The first lines of every function of an instance: a NULL instance is an error (nothing to log
   it with), a call in a state the function is not allowed in too. */
#define FTC_BEGIN(NAME, MODES)                                                                                   \
    ftc_instance *inst = (ftc_instance *)c;                                                                      \
    static const char *const ftc_function = NAME;                                                                \
    if (inst == NULL) return fmi2Error;                                                                          \
    if (!ftc_allowed(inst, ftc_function, (MODES))) return fmi2Error
#define FTC_RETURN(STATUS) return (fmi2Status)ftc_end(inst, (STATUS))

/* An FMI 2.0 instance: the generic one and the host's callbacks. */
typedef struct {
    ftc_instance base;                      /* first: an fmi2Component is also an ftc_instance * */
    const fmi2CallbackFunctions *functions;
} ftc_fmi2_instance;

/* The message goes as the logger's format string with every '%' doubled (a host that formats it
   prints the text; the Python FMUs' binary does the same). */
static void ftc_fmi2_log(ftc_instance *inst, ftc_status status, const char *category, const char *message)
{
    const fmi2CallbackFunctions *functions = ((ftc_fmi2_instance *)inst)->functions;
    char escaped[2 * FTC_MESSAGE_SIZE + 1024];
    size_t k = 0;
    if (functions == NULL || functions->logger == NULL) return;
    for (const char *c = message; *c && k + 2 < sizeof escaped; ++c) {
        if (*c == '%') escaped[k++] = '%';
        escaped[k++] = *c;
    }
    escaped[k] = '\0';
    functions->logger(functions->componentEnvironment, inst->instance_name, (fmi2Status)status, category, escaped);
}

/* ------------------------------------------------------------------------------ FMI 2.0 */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    FTC_BEGIN("fmi2SetDebugLogging", FTC_ANY);
    if (ftc_null_array(inst, ftc_function, "categories", categories, "nCategories", nCategories)) FTC_RETURN(FTC_ERROR);
    inst->logging_on = loggingOn;
    FTC_RETURN(FTC_OK);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    ftc_fmi2_instance *inst;
    (void)fmuResourceLocation; (void)visible;
#ifdef FTC_FMI2_MODEL_EXCHANGE
    if (fmuType != fmi2ModelExchange) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              FTC_BLOCK_NAME " is a Model Exchange FMU: fmi2Instantiate needs fmi2ModelExchange");
        return NULL;
    }
#else
    if (fmuType != fmi2CoSimulation) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              FTC_BLOCK_NAME " is a co-simulation FMU: fmi2Instantiate needs fmi2CoSimulation");
        return NULL;
    }
#endif
    if (fmuGUID == NULL || strcmp(fmuGUID, FTC_GUID) != 0) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              "fmi2Instantiate: the GUID does not match this FMU's modelDescription.xml");
        return NULL;
    }
    inst = (ftc_fmi2_instance *)calloc(1, sizeof(ftc_fmi2_instance));
    if (inst == NULL) return NULL;
    inst->functions = functions;
    if (ftc_instance_init(&inst->base, instanceName, ftc_fmi2_log, &ftc_fmi2_api, loggingOn)) {
        free(inst);
        return NULL;
    }
#ifdef FTC_FMI2_MODEL_EXCHANGE
    ftc_me_init(&inst->base);
#endif
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    if (c == NULL) return;
    ftc_instance_release((ftc_instance *)c);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    FTC_BEGIN("fmi2SetupExperiment", FTC_INST);
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    inst->state.start_time = startTime;
    FTC_RETURN(FTC_OK);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    FTC_BEGIN("fmi2EnterInitializationMode", FTC_INST);
    ftc_enter_initialization(inst);
    FTC_RETURN(FTC_OK);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    FTC_BEGIN("fmi2ExitInitializationMode", FTC_INIT);
    FTC_RETURN(ftc_exit_initialization(inst));
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    FTC_BEGIN("fmi2Terminate", FTC_MODES_TERMINATE);
    FTC_RETURN(ftc_terminate(inst));
}

fmi2Status fmi2Reset(fmi2Component c)
{
    FTC_BEGIN("fmi2Reset", FTC_ANY);
    ftc_reset(inst);
    FTC_RETURN(FTC_OK);
}

/* ---- values: each type's conversion from and to the doubles of ftc_state ------------------ */
static void ftc_store_real(ftc_instance *inst, unsigned int vr, double x, void *values, size_t i)
{
    (void)inst; (void)vr;
    ((fmi2Real *)values)[i] = x;
}
static void ftc_store_integer(ftc_instance *inst, unsigned int vr, double x, void *values, size_t i)
{
    (void)inst; (void)vr;
    ((fmi2Integer *)values)[i] = (fmi2Integer)x;
}
static void ftc_store_boolean(ftc_instance *inst, unsigned int vr, double x, void *values, size_t i)
{
    (void)inst; (void)vr;
    ((fmi2Boolean *)values)[i] = (x != 0.0) ? fmi2True : fmi2False;
}
static void ftc_store_string(ftc_instance *inst, unsigned int vr, double x, void *values, size_t i)
{
    ((fmi2String *)values)[i] = ftc_string_value(inst, vr, x);
}
static double ftc_load_real(const void *values, size_t i) { return (double)((const fmi2Real *)values)[i]; }
static double ftc_load_integer(const void *values, size_t i) { return (double)((const fmi2Integer *)values)[i]; }
static double ftc_load_boolean(const void *values, size_t i) { return ((const fmi2Boolean *)values)[i] ? 1.0 : 0.0; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    FTC_BEGIN("fmi2GetReal", FTC_MODES_GET);
    if (ftc_null_array(inst, ftc_function, "vr", vr, "nvr", nvr) ||
        ftc_null_array(inst, ftc_function, "value", value, "nvr", nvr))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_get(inst, ftc_function, vr, nvr, FTC_REAL, -1, value, ftc_store_real));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    FTC_BEGIN("fmi2GetInteger", FTC_MODES_GET);
    if (ftc_null_array(inst, ftc_function, "vr", vr, "nvr", nvr) ||
        ftc_null_array(inst, ftc_function, "value", value, "nvr", nvr))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_get(inst, ftc_function, vr, nvr, FTC_INTEGER, -1, value, ftc_store_integer));
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    FTC_BEGIN("fmi2GetBoolean", FTC_MODES_GET);
    if (ftc_null_array(inst, ftc_function, "vr", vr, "nvr", nvr) ||
        ftc_null_array(inst, ftc_function, "value", value, "nvr", nvr))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_get(inst, ftc_function, vr, nvr, FTC_BOOLEAN, -1, value, ftc_store_boolean));
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    FTC_BEGIN("fmi2GetString", FTC_MODES_GET);
    if (ftc_null_array(inst, ftc_function, "vr", vr, "nvr", nvr) ||
        ftc_null_array(inst, ftc_function, "value", value, "nvr", nvr))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_get(inst, ftc_function, vr, nvr, FTC_STRING, -1, (void *)value, ftc_store_string));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    FTC_BEGIN("fmi2SetReal", FTC_MODES_SET_REAL);
    if (ftc_null_array(inst, ftc_function, "vr", vr, "nvr", nvr) ||
        ftc_null_array(inst, ftc_function, "value", value, "nvr", nvr))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_set(inst, ftc_function, vr, nvr, FTC_REAL, value, ftc_load_real));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    FTC_BEGIN("fmi2SetInteger", FTC_MODES_SET_DISCRETE);
    if (ftc_null_array(inst, ftc_function, "vr", vr, "nvr", nvr) ||
        ftc_null_array(inst, ftc_function, "value", value, "nvr", nvr))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_set(inst, ftc_function, vr, nvr, FTC_INTEGER, value, ftc_load_integer));
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    FTC_BEGIN("fmi2SetBoolean", FTC_MODES_SET_DISCRETE);
    if (ftc_null_array(inst, ftc_function, "vr", vr, "nvr", nvr) ||
        ftc_null_array(inst, ftc_function, "value", value, "nvr", nvr))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_set(inst, ftc_function, vr, nvr, FTC_BOOLEAN, value, ftc_load_boolean));
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    FTC_BEGIN("fmi2SetString", FTC_MODES_SET_DISCRETE);
    if (ftc_null_array(inst, ftc_function, "vr", vr, "nvr", nvr) ||
        ftc_null_array(inst, ftc_function, "value", value, "nvr", nvr))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_set(inst, ftc_function, vr, nvr, FTC_STRING, value, NULL));
}

/* ---- FMU state: a copy of the instance's ftc_state ------------------------------------ */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    FTC_BEGIN("fmi2GetFMUstate", FTC_ANY);
    FTC_RETURN(ftc_get_state(inst, ftc_function, FMUstate));
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    FTC_BEGIN("fmi2SetFMUstate", FTC_ANY);
    FTC_RETURN(ftc_set_state(inst, ftc_function, FMUstate));
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    FTC_BEGIN("fmi2FreeFMUstate", FTC_ANY);
    FTC_RETURN(ftc_free_state(inst, ftc_function, FMUstate));
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    FTC_BEGIN("fmi2SerializedFMUstateSize", FTC_ANY);
    FTC_RETURN(ftc_serialized_state_size(inst, ftc_function, FMUstate, size));
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    FTC_BEGIN("fmi2SerializeFMUstate", FTC_ANY);
    FTC_RETURN(ftc_serialize_state(inst, ftc_function, FMUstate, (unsigned char *)serializedState, size));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    FTC_BEGIN("fmi2DeSerializeFMUstate", FTC_ANY);
    FTC_RETURN(ftc_deserialize_state(inst, ftc_function, (const unsigned char *)serializedState, size, FMUstate));
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    FTC_BEGIN("fmi2GetDirectionalDerivative", FTC_ANY);
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    ftc_refuse_call(inst, ftc_function, "not provided (providesDirectionalDerivative is false)");
    FTC_RETURN(FTC_ERROR);
}

/* ---- co-simulation (fmi2_me.c includes this file for everything above) ------------------- */
#ifndef FTC_FMI2_MODEL_EXCHANGE
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    FTC_BEGIN("fmi2SetRealInputDerivatives", FTC_ANY);
    (void)vr; (void)nvr; (void)order; (void)value;
    ftc_refuse_call(inst, ftc_function, "not provided (canInterpolateInputs is false)");
    FTC_RETURN(FTC_ERROR);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    FTC_BEGIN("fmi2GetRealOutputDerivatives", FTC_ANY);
    (void)vr; (void)nvr; (void)order; (void)value;
    ftc_refuse_call(inst, ftc_function, "not provided (maxOutputDerivativeOrder is 0)");
    FTC_RETURN(FTC_ERROR);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    FTC_BEGIN("fmi2DoStep", FTC_STEP);
    (void)noSetFMUStatePriorToCurrentPoint;
    FTC_RETURN(ftc_do_step(inst, ftc_function, currentCommunicationPoint, communicationStepSize));
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    FTC_BEGIN("fmi2CancelStep", FTC_ANY);
    ftc_refuse_call(inst, ftc_function, "no step is in progress (fmi2DoStep never returns fmi2Pending)");
    FTC_RETURN(FTC_ERROR);
}

/* The status inquiries: fmi2Discard for what this FMU never has (an asynchronous step, a
   discarded step), as FMI 2.0 asks; the last successful time and "not terminated" are known. */
#define FTC_MODES_STATUS (FTC_STEP | FTC_TERM | FTC_ERR)

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    FTC_BEGIN("fmi2GetStatus", FTC_MODES_STATUS);
    (void)s;
    if (ftc_null_argument(inst, ftc_function, "value", value)) FTC_RETURN(FTC_ERROR);
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    FTC_BEGIN("fmi2GetRealStatus", FTC_MODES_STATUS);
    if (ftc_null_argument(inst, ftc_function, "value", value)) FTC_RETURN(FTC_ERROR);
    if (s == fmi2LastSuccessfulTime) {
        *value = inst->state.time;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    FTC_BEGIN("fmi2GetIntegerStatus", FTC_MODES_STATUS);
    (void)s;
    if (ftc_null_argument(inst, ftc_function, "value", value)) FTC_RETURN(FTC_ERROR);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    FTC_BEGIN("fmi2GetBooleanStatus", FTC_MODES_STATUS);
    if (ftc_null_argument(inst, ftc_function, "value", value)) FTC_RETURN(FTC_ERROR);
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    FTC_BEGIN("fmi2GetStringStatus", FTC_MODES_STATUS);
    (void)s;
    if (ftc_null_argument(inst, ftc_function, "value", value)) FTC_RETURN(FTC_ERROR);
    return fmi2Discard;
}
#endif /* FTC_FMI2_MODEL_EXCHANGE */
