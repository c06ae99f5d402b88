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
    (void)nCategories; (void)categories;
    ((ftc_instance *)c)->logging_on = loggingOn;
    return fmi2OK;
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
    if (ftc_instance_init(&inst->base, instanceName, ftc_fmi2_log, ftc_fmi2_type_names, loggingOn)) {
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
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    ((ftc_instance *)c)->state.start_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ftc_enter_initialization((ftc_instance *)c);
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    return (fmi2Status)ftc_exit_initialization((ftc_instance *)c);
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c)
{
    ftc_new_block((ftc_instance *)c);
    return fmi2OK;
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
    return (fmi2Status)ftc_get((ftc_instance *)c, vr, nvr, FTC_REAL, -1, value, ftc_store_real);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    return (fmi2Status)ftc_get((ftc_instance *)c, vr, nvr, FTC_INTEGER, -1, value, ftc_store_integer);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    return (fmi2Status)ftc_get((ftc_instance *)c, vr, nvr, FTC_BOOLEAN, -1, value, ftc_store_boolean);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    return (fmi2Status)ftc_get((ftc_instance *)c, vr, nvr, FTC_STRING, -1, (void *)value, ftc_store_string);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    return (fmi2Status)ftc_set((ftc_instance *)c, vr, nvr, FTC_REAL, value, ftc_load_real);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    return (fmi2Status)ftc_set((ftc_instance *)c, vr, nvr, FTC_INTEGER, value, ftc_load_integer);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    return (fmi2Status)ftc_set((ftc_instance *)c, vr, nvr, FTC_BOOLEAN, value, ftc_load_boolean);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    return (fmi2Status)ftc_set((ftc_instance *)c, vr, nvr, FTC_STRING, value, NULL);
}

/* ---- FMU state: a copy of the instance's ftc_state ------------------------------------ */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    return (fmi2Status)ftc_get_state((ftc_instance *)c, FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    return (fmi2Status)ftc_set_state((ftc_instance *)c, FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)c;
    ftc_free_state(FMUstate);
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    (void)c; (void)FMUstate;
    *size = ftc_serialized_state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    (void)c;
    return (fmi2Status)ftc_serialize_state(FMUstate, (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    return (fmi2Status)ftc_deserialize_state((ftc_instance *)c, (const unsigned char *)serializedState, size,
                                             FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    ftc_refuse((ftc_instance *)c, "fmi2GetDirectionalDerivative: providesDirectionalDerivative is false");
    return fmi2Error;
}

/* ---- co-simulation (fmi2_me.c includes this file for everything above) ------------------- */
#ifndef FTC_FMI2_MODEL_EXCHANGE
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
    (void)noSetFMUStatePriorToCurrentPoint;
    return (fmi2Status)ftc_do_step((ftc_instance *)c, currentCommunicationPoint, communicationStepSize);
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
#endif /* FTC_FMI2_MODEL_EXCHANGE */
