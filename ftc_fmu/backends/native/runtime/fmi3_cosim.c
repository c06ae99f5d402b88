/*
 * ftc-fmu native runtime: the FMI 3.0 co-simulation interface, written once for every model.
 *
 * Each function maps FMI 3.0 onto the version-independent instance of ftc_instance.c, the one
 * the FMI 2.0 interface (fmi2_cosim.c) uses too: the same refusals with the same messages, the
 * same parameter checks at fmi3ExitInitializationMode, the same evaluation of outputs when read,
 * the same steps and FMU states. What is FMI 3.0's own stays here:
 *  - fmi3InstantiateCoSimulation (the instantiation token is the model's GUID) and a logger that
 *    takes the message as it is (FMI 3.0 messages are not format strings);
 *  - fmi3EnterInitializationMode carries the start time (FMI 2.0: fmi2SetupExperiment);
 *  - the variable types: Real is Float64, Integer is Int32; the independent variable "time" has
 *    value reference FTC_N_VALUES and reads the time the outputs refer to; there are no
 *    variables of the other types, nor arrays (nValues must equal nValueReferences);
 *  - fmi3DoStep never returns early, never asks for event handling or termination;
 *  - Model Exchange, Scheduled Execution, event mode, clocks, configuration mode and
 *    derivatives are refused (the capability flags say so), each with a message.
 * The model (variable table, defaults, kernels) comes from the generated model.c.
 *
 * fmi3_me.c includes this file with FTC_FMI3_MODEL_EXCHANGE defined: the functions both interfaces
 * have, without the co-simulation ones (instantiation, event mode, stepping).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "ftc_runtime.h"

/* The value references of fmi3ValueReference arrays are read as unsigned int arrays. */
typedef char ftc_fmi3_value_reference_is_unsigned_int[sizeof(fmi3ValueReference) == sizeof(unsigned int) ? 1 : -1];

#define FTC_TIME_VR ((long)FTC_N_VALUES)

static const char *const ftc_fmi3_type_names[] = {"Float64", "Int32", "Boolean", "String"};
/* FMI 3.0's names of the states (3.0, 4.2 co-simulation, 3.2 Model Exchange), by ftc_mode. */
static const char *const ftc_fmi3_mode_names[] = {"instantiated", "initialization mode", "step mode", "event mode",
                                                  "continuous-time mode", "terminated", "error"};
static const ftc_api ftc_fmi3_api = {
    ftc_fmi3_type_names, ftc_fmi3_mode_names, "fmi3EnterInitializationMode", "fmi3ExitInitializationMode",
#ifdef FTC_FMI3_MODEL_EXCHANGE
    "fmi3EnterEventMode", "fmi3EnterContinuousTimeMode",
#else
    NULL, NULL,
#endif
    "fmi3Terminate", "fmi3Reset", "fmi3SetFMUState",
#ifdef FTC_FMI3_MODEL_EXCHANGE
    FTC_EVENT_MODE
#else
    FTC_STEP_MODE
#endif
};

/* The states each function is allowed in (FMI 3.0; after an error only what FMI allows then:
   the getters for diagnosis, the FMU state functions, fmi3Reset, fmi3FreeInstance). */
#define FTC_ERR FTC_IN(FTC_ERROR_STATE)
#define FTC_ANY FTC_ANY_MODE
#define FTC_INST FTC_IN(FTC_INSTANTIATED)
#define FTC_INIT FTC_IN(FTC_INITIALIZATION_MODE)
#define FTC_STEP FTC_IN(FTC_STEP_MODE)
#define FTC_EVENT FTC_IN(FTC_EVENT_MODE)
#define FTC_CONT FTC_IN(FTC_CONTINUOUS_TIME_MODE)
#define FTC_TERM FTC_IN(FTC_TERMINATED)
#define FTC_MODES_GET (FTC_INST | FTC_INIT | FTC_RUNNING | FTC_TERM | FTC_ERR)
#define FTC_MODES_SET_FLOAT (FTC_INST | FTC_INIT | FTC_STEP | FTC_EVENT | FTC_CONT)
#define FTC_MODES_SET_DISCRETE (FTC_INST | FTC_INIT | FTC_STEP | FTC_EVENT)
#define FTC_MODES_TERMINATE (FTC_STEP | FTC_EVENT | FTC_CONT)

/* The first lines of every function of an instance: a NULL instance is an error (nothing to log
   it with), a call in a state the function is not allowed in too. */
#define FTC_BEGIN(NAME, MODES)                                                                                   \
    ftc_instance *inst = (ftc_instance *)instance;                                                               \
    static const char *const ftc_function = NAME;                                                                \
    if (inst == NULL) return fmi3Error;                                                                          \
    if (!ftc_allowed(inst, ftc_function, (MODES))) return fmi3Error
#define FTC_RETURN(STATUS) return (fmi3Status)ftc_end(inst, (STATUS))

/* An FMI 3.0 instance: the generic one and the host's logger. */
typedef struct {
    ftc_instance base;                  /* first: an fmi3Instance is also an ftc_instance * */
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log_message;
} ftc_fmi3_instance;

static void ftc_fmi3_log(ftc_instance *inst, ftc_status status, const char *category, const char *message)
{
    ftc_fmi3_instance *fmi3 = (ftc_fmi3_instance *)inst;
    if (fmi3->log_message != NULL) fmi3->log_message(fmi3->environment, (fmi3Status)status, category, message);
}

/* Refuses a call the capability flags exclude: logs "<Block> (instance ...) refused <what>" (an
   error: the instance is then in the error state). */
static fmi3Status ftc_fmi3_refuse(fmi3Instance instance, const char *what)
{
    if (instance == NULL) return fmi3Error;
    ftc_refuse((ftc_instance *)instance, what);
    return (fmi3Status)ftc_end((ftc_instance *)instance, FTC_ERROR);
}

/* Refuses a call with arrays of values: nValues must equal nValueReferences (scalars only). */
static int ftc_fmi3_sizes_differ(fmi3Instance instance, const char *function, size_t nValueReferences, size_t nValues)
{
    char what[300];
    if (nValues == nValueReferences) return 0;
    snprintf(what, sizeof what, "%lu value reference(s) and %lu value(s): this FMU has scalar variables "
             "only, nValues must equal nValueReferences", (unsigned long)nValueReferences, (unsigned long)nValues);
    ftc_refuse_call((ftc_instance *)instance, function, what);
    return 1;
}

/* ------------------------------------------------------------------------------ common */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    FTC_BEGIN("fmi3SetDebugLogging", FTC_ANY);
    if (ftc_null_array(inst, ftc_function, "categories", categories, "nCategories", nCategories)) FTC_RETURN(FTC_ERROR);
    inst->logging_on = loggingOn;
    FTC_RETURN(FTC_OK);
}

#ifndef FTC_FMI3_MODEL_EXCHANGE
fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    ftc_fmi3_instance *inst;
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (instantiationToken == NULL || strcmp(instantiationToken, FTC_GUID) != 0) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: the instantiation token does not match this FMU's "
                       "modelDescription.xml");
        return NULL;
    }
    if (eventModeUsed) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       FTC_BLOCK_NAME " has no event mode (hasEventMode is false): fmi3InstantiateCoSimulation "
                       "needs eventModeUsed = fmi3False");
        return NULL;
    }
    inst = (ftc_fmi3_instance *)calloc(1, sizeof(ftc_fmi3_instance));
    if (inst == NULL) return NULL;
    inst->environment = instanceEnvironment;
    inst->log_message = logMessage;
    if (ftc_instance_init(&inst->base, instanceName, ftc_fmi3_log, &ftc_fmi3_api, loggingOn)) {
        free(inst);
        return NULL;
    }
    return inst;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   FTC_BLOCK_NAME " is a co-simulation FMU: use fmi3InstantiateCoSimulation");
    return NULL;
}

#endif /* FTC_FMI3_MODEL_EXCHANGE */
fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
#ifdef FTC_FMI3_MODEL_EXCHANGE
                   FTC_BLOCK_NAME " is a Model Exchange FMU: use fmi3InstantiateModelExchange");
#else
                   FTC_BLOCK_NAME " is a co-simulation FMU: use fmi3InstantiateCoSimulation");
#endif
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    if (instance == NULL) return;
    ftc_instance_release((ftc_instance *)instance);
    free(instance);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    FTC_BEGIN("fmi3EnterInitializationMode", FTC_INST);
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    inst->state.start_time = startTime;
    ftc_enter_initialization(inst);
    FTC_RETURN(FTC_OK);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    FTC_BEGIN("fmi3ExitInitializationMode", FTC_INIT);
    FTC_RETURN(ftc_exit_initialization(inst));
}

#ifndef FTC_FMI3_MODEL_EXCHANGE
fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    return ftc_fmi3_refuse(instance, "fmi3EnterEventMode: hasEventMode is false");
}

#endif /* FTC_FMI3_MODEL_EXCHANGE */
fmi3Status fmi3Terminate(fmi3Instance instance)
{
    FTC_BEGIN("fmi3Terminate", FTC_MODES_TERMINATE);
    FTC_RETURN(ftc_terminate(inst));
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    FTC_BEGIN("fmi3Reset", FTC_ANY);
    ftc_reset(inst);
    FTC_RETURN(FTC_OK);
}

/* ---- values: each type's conversion from and to the doubles of ftc_state ------------------ */
static void ftc_store_float64(ftc_instance *inst, unsigned int vr, double x, void *values, size_t i)
{
    (void)inst; (void)vr;
    ((fmi3Float64 *)values)[i] = x;
}
static void ftc_store_int32(ftc_instance *inst, unsigned int vr, double x, void *values, size_t i)
{
    (void)inst; (void)vr;
    ((fmi3Int32 *)values)[i] = (fmi3Int32)x;
}
static void ftc_store_boolean(ftc_instance *inst, unsigned int vr, double x, void *values, size_t i)
{
    (void)inst; (void)vr;
    ((fmi3Boolean *)values)[i] = (x != 0.0) ? fmi3True : fmi3False;
}
static void ftc_store_string(ftc_instance *inst, unsigned int vr, double x, void *values, size_t i)
{
    ((fmi3String *)values)[i] = ftc_string_value(inst, vr, x);
}
static double ftc_load_float64(const void *values, size_t i) { return (double)((const fmi3Float64 *)values)[i]; }
static double ftc_load_int32(const void *values, size_t i) { return (double)((const fmi3Int32 *)values)[i]; }
static double ftc_load_boolean(const void *values, size_t i) { return ((const fmi3Boolean *)values)[i] ? 1.0 : 0.0; }

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues)
{
    FTC_BEGIN("fmi3GetFloat64", FTC_MODES_GET);
    if (ftc_null_array(inst, ftc_function, "valueReferences", valueReferences, "nValueReferences", nValueReferences) ||
        ftc_null_array(inst, ftc_function, "values", values, "nValues", nValues) ||
        ftc_fmi3_sizes_differ(instance, ftc_function, nValueReferences, nValues))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_get(inst, ftc_function, valueReferences, nValueReferences, FTC_REAL, FTC_TIME_VR, values, ftc_store_float64));
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Int32 values[], size_t nValues)
{
    FTC_BEGIN("fmi3GetInt32", FTC_MODES_GET);
    if (ftc_null_array(inst, ftc_function, "valueReferences", valueReferences, "nValueReferences", nValueReferences) ||
        ftc_null_array(inst, ftc_function, "values", values, "nValues", nValues) ||
        ftc_fmi3_sizes_differ(instance, ftc_function, nValueReferences, nValues))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_get(inst, ftc_function, valueReferences, nValueReferences, FTC_INTEGER, -1, values, ftc_store_int32));
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Boolean values[], size_t nValues)
{
    FTC_BEGIN("fmi3GetBoolean", FTC_MODES_GET);
    if (ftc_null_array(inst, ftc_function, "valueReferences", valueReferences, "nValueReferences", nValueReferences) ||
        ftc_null_array(inst, ftc_function, "values", values, "nValues", nValues) ||
        ftc_fmi3_sizes_differ(instance, ftc_function, nValueReferences, nValues))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_get(inst, ftc_function, valueReferences, nValueReferences, FTC_BOOLEAN, -1, values, ftc_store_boolean));
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         fmi3String values[], size_t nValues)
{
    FTC_BEGIN("fmi3GetString", FTC_MODES_GET);
    if (ftc_null_array(inst, ftc_function, "valueReferences", valueReferences, "nValueReferences", nValueReferences) ||
        ftc_null_array(inst, ftc_function, "values", values, "nValues", nValues) ||
        ftc_fmi3_sizes_differ(instance, ftc_function, nValueReferences, nValues))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_get(inst, ftc_function, valueReferences, nValueReferences, FTC_STRING, -1, (void *)values, ftc_store_string));
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues)
{
    FTC_BEGIN("fmi3SetFloat64", FTC_MODES_SET_FLOAT);
    if (ftc_null_array(inst, ftc_function, "valueReferences", valueReferences, "nValueReferences", nValueReferences) ||
        ftc_null_array(inst, ftc_function, "values", values, "nValues", nValues) ||
        ftc_fmi3_sizes_differ(instance, ftc_function, nValueReferences, nValues))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_set(inst, ftc_function, valueReferences, nValueReferences, FTC_REAL, values, ftc_load_float64));
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Int32 values[], size_t nValues)
{
    FTC_BEGIN("fmi3SetInt32", FTC_MODES_SET_DISCRETE);
    if (ftc_null_array(inst, ftc_function, "valueReferences", valueReferences, "nValueReferences", nValueReferences) ||
        ftc_null_array(inst, ftc_function, "values", values, "nValues", nValues) ||
        ftc_fmi3_sizes_differ(instance, ftc_function, nValueReferences, nValues))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_set(inst, ftc_function, valueReferences, nValueReferences, FTC_INTEGER, values, ftc_load_int32));
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Boolean values[], size_t nValues)
{
    FTC_BEGIN("fmi3SetBoolean", FTC_MODES_SET_DISCRETE);
    if (ftc_null_array(inst, ftc_function, "valueReferences", valueReferences, "nValueReferences", nValueReferences) ||
        ftc_null_array(inst, ftc_function, "values", values, "nValues", nValues) ||
        ftc_fmi3_sizes_differ(instance, ftc_function, nValueReferences, nValues))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_set(inst, ftc_function, valueReferences, nValueReferences, FTC_BOOLEAN, values, ftc_load_boolean));
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const fmi3String values[], size_t nValues)
{
    FTC_BEGIN("fmi3SetString", FTC_MODES_SET_DISCRETE);
    if (ftc_null_array(inst, ftc_function, "valueReferences", valueReferences, "nValueReferences", nValueReferences) ||
        ftc_null_array(inst, ftc_function, "values", values, "nValues", nValues) ||
        ftc_fmi3_sizes_differ(instance, ftc_function, nValueReferences, nValues))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_set(inst, ftc_function, valueReferences, nValueReferences, FTC_STRING, values, NULL));
}

/* The types this FMU has no variables of: any value reference is refused, in the states `modes` the
   function is allowed in (the getters' FTC_MODES_GET; fmi3SetFloat32 is allowed where fmi3SetFloat64
   is, in continuous-time mode too; the other setters where the discrete ones are). */
static fmi3Status ftc_fmi3_no_such_type(fmi3Instance instance, const char *function, unsigned int modes,
                                        const char *type, const fmi3ValueReference valueReferences[],
                                        size_t nValueReferences)
{
    char what[300];
    ftc_instance *inst = (ftc_instance *)instance;
    if (inst == NULL) return fmi3Error;
    if (!ftc_allowed(inst, function, modes)) return fmi3Error;
    if (nValueReferences == 0) return fmi3OK;
    if (ftc_null_array(inst, function, "valueReferences", valueReferences, "nValueReferences", nValueReferences))
        return fmi3Error;
    snprintf(what, sizeof what, "no %s variable of this FMU has value reference %u (it has no %s variables)", type,
             (unsigned)valueReferences[0], type);
    ftc_refuse_call(inst, function, what);
    return (fmi3Status)ftc_end(inst, FTC_ERROR);
}

#define FTC_NO_SUCH_TYPE(TYPE, SET_MODES)                                                                      \
    fmi3Status fmi3Get##TYPE(fmi3Instance instance, const fmi3ValueReference valueReferences[],                \
                             size_t nValueReferences, fmi3##TYPE values[], size_t nValues)                     \
    {                                                                                                          \
        (void)values; (void)nValues;                                                                           \
        return ftc_fmi3_no_such_type(instance, "fmi3Get" #TYPE, FTC_MODES_GET, #TYPE, valueReferences,         \
                                      nValueReferences);                                                       \
    }                                                                                                          \
    fmi3Status fmi3Set##TYPE(fmi3Instance instance, const fmi3ValueReference valueReferences[],                \
                             size_t nValueReferences, const fmi3##TYPE values[], size_t nValues)               \
    {                                                                                                          \
        (void)values; (void)nValues;                                                                           \
        return ftc_fmi3_no_such_type(instance, "fmi3Set" #TYPE, SET_MODES, #TYPE, valueReferences,             \
                                      nValueReferences);                                                       \
    }
FTC_NO_SUCH_TYPE(Float32, FTC_MODES_SET_FLOAT)
FTC_NO_SUCH_TYPE(Int8, FTC_MODES_SET_DISCRETE)
FTC_NO_SUCH_TYPE(UInt8, FTC_MODES_SET_DISCRETE)
FTC_NO_SUCH_TYPE(Int16, FTC_MODES_SET_DISCRETE)
FTC_NO_SUCH_TYPE(UInt16, FTC_MODES_SET_DISCRETE)
FTC_NO_SUCH_TYPE(UInt32, FTC_MODES_SET_DISCRETE)
FTC_NO_SUCH_TYPE(Int64, FTC_MODES_SET_DISCRETE)
FTC_NO_SUCH_TYPE(UInt64, FTC_MODES_SET_DISCRETE)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    (void)valueSizes; (void)values; (void)nValues;
    return ftc_fmi3_no_such_type(instance, "fmi3GetBinary", FTC_MODES_GET, "Binary", valueReferences, nValueReferences);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)valueSizes; (void)values; (void)nValues;
    return ftc_fmi3_no_such_type(instance, "fmi3SetBinary", FTC_MODES_SET_DISCRETE, "Binary", valueReferences,
                                  nValueReferences);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[])
{
    (void)values;
    return ftc_fmi3_no_such_type(instance, "fmi3GetClock", FTC_MODES_GET, "Clock", valueReferences, nValueReferences);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[])
{
    (void)values;
    return ftc_fmi3_no_such_type(instance, "fmi3SetClock", FTC_MODES_SET_DISCRETE, "Clock", valueReferences,
                                  nValueReferences);
}

/* ---- variable dependencies: in modelDescription.xml only ---------------------------------- */
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference; (void)nDependencies;
    return ftc_fmi3_refuse(instance, "fmi3GetNumberOfVariableDependencies: providesPerElementDependencies is false");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies;
    return ftc_fmi3_refuse(instance, "fmi3GetVariableDependencies: providesPerElementDependencies is false");
}

/* ---- FMU state: a copy of the instance's ftc_state ------------------------------------ */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    FTC_BEGIN("fmi3GetFMUState", FTC_ANY);
    FTC_RETURN(ftc_get_state(inst, ftc_function, FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    FTC_BEGIN("fmi3SetFMUState", FTC_ANY);
    FTC_RETURN(ftc_set_state(inst, ftc_function, FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    FTC_BEGIN("fmi3FreeFMUState", FTC_ANY);
    FTC_RETURN(ftc_free_state(inst, ftc_function, FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    FTC_BEGIN("fmi3SerializedFMUStateSize", FTC_ANY);
    FTC_RETURN(ftc_serialized_state_size(inst, ftc_function, FMUState, size));
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size)
{
    FTC_BEGIN("fmi3SerializeFMUState", FTC_ANY);
    FTC_RETURN(ftc_serialize_state(inst, ftc_function, FMUState, serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    FTC_BEGIN("fmi3DeserializeFMUState", FTC_ANY);
    FTC_RETURN(ftc_deserialize_state(inst, ftc_function, serializedState, size, FMUState));
}

/* ---- what the capability flags exclude ---------------------------------------------------- */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    return ftc_fmi3_refuse(instance, "fmi3GetDirectionalDerivative: providesDirectionalDerivatives is false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    return ftc_fmi3_refuse(instance, "fmi3GetAdjointDerivative: providesAdjointDerivatives is false");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return ftc_fmi3_refuse(instance, "fmi3EnterConfigurationMode: this FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return ftc_fmi3_refuse(instance, "fmi3ExitConfigurationMode: this FMU has no structural parameters");
}

#define FTC_NO_CLOCKS(NAME, PARAMETERS, UNUSED)                                                                 \
    fmi3Status NAME PARAMETERS                                                                                \
    {                                                                                                         \
        UNUSED;                                                                                               \
        return ftc_fmi3_refuse(instance, #NAME ": this FMU has no clocks");                                  \
    }
FTC_NO_CLOCKS(fmi3GetIntervalDecimal,
              (fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
               fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[]),
              (void)valueReferences; (void)nValueReferences; (void)intervals; (void)qualifiers)
FTC_NO_CLOCKS(fmi3GetIntervalFraction,
              (fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
               fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[]),
              (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions; (void)qualifiers)
FTC_NO_CLOCKS(fmi3GetShiftDecimal,
              (fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
               fmi3Float64 shifts[]),
              (void)valueReferences; (void)nValueReferences; (void)shifts)
FTC_NO_CLOCKS(fmi3GetShiftFraction,
              (fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
               fmi3UInt64 counters[], fmi3UInt64 resolutions[]),
              (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions)
FTC_NO_CLOCKS(fmi3SetIntervalDecimal,
              (fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
               const fmi3Float64 intervals[]),
              (void)valueReferences; (void)nValueReferences; (void)intervals)
FTC_NO_CLOCKS(fmi3SetIntervalFraction,
              (fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
               const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]),
              (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions)
FTC_NO_CLOCKS(fmi3SetShiftDecimal,
              (fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
               const fmi3Float64 shifts[]),
              (void)valueReferences; (void)nValueReferences; (void)shifts)
FTC_NO_CLOCKS(fmi3SetShiftFraction,
              (fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
               const fmi3UInt64 counters[], const fmi3UInt64 resolutions[]),
              (void)valueReferences; (void)nValueReferences; (void)counters; (void)resolutions)
FTC_NO_CLOCKS(fmi3ActivateModelPartition,
              (fmi3Instance instance, fmi3ValueReference clockReference, fmi3Float64 activationTime),
              (void)clockReference; (void)activationTime)

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return ftc_fmi3_refuse(instance, "fmi3EvaluateDiscreteStates: providesEvaluateDiscreteStates is false");
}

#ifndef FTC_FMI3_MODEL_EXCHANGE
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate; (void)terminateSimulation; (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged; (void)nextEventTimeDefined; (void)nextEventTime;
    return ftc_fmi3_refuse(instance, "fmi3UpdateDiscreteStates: hasEventMode is false");
}

#endif /* FTC_FMI3_MODEL_EXCHANGE */
#ifndef FTC_FMI3_MODEL_EXCHANGE
/* ---- Model Exchange: not this FMU's interface ---------------------------------------------- */
#define FTC_NOT_MODEL_EXCHANGE(NAME, PARAMETERS, UNUSED)                                                        \
    fmi3Status NAME PARAMETERS                                                                                \
    {                                                                                                         \
        UNUSED;                                                                                               \
        return ftc_fmi3_refuse(instance, #NAME ": this is a co-simulation FMU (no Model Exchange)");         \
    }
FTC_NOT_MODEL_EXCHANGE(fmi3EnterContinuousTimeMode, (fmi3Instance instance), (void)0)
FTC_NOT_MODEL_EXCHANGE(fmi3CompletedIntegratorStep,
                       (fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                        fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation),
                       (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation)
FTC_NOT_MODEL_EXCHANGE(fmi3SetTime, (fmi3Instance instance, fmi3Float64 time), (void)time)
FTC_NOT_MODEL_EXCHANGE(fmi3SetContinuousStates,
                       (fmi3Instance instance, const fmi3Float64 continuousStates[], size_t nContinuousStates),
                       (void)continuousStates; (void)nContinuousStates)
FTC_NOT_MODEL_EXCHANGE(fmi3GetContinuousStateDerivatives,
                       (fmi3Instance instance, fmi3Float64 derivatives[], size_t nContinuousStates),
                       (void)derivatives; (void)nContinuousStates)
FTC_NOT_MODEL_EXCHANGE(fmi3GetEventIndicators,
                       (fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators),
                       (void)eventIndicators; (void)nEventIndicators)
FTC_NOT_MODEL_EXCHANGE(fmi3GetContinuousStates,
                       (fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates),
                       (void)continuousStates; (void)nContinuousStates)
FTC_NOT_MODEL_EXCHANGE(fmi3GetNominalsOfContinuousStates,
                       (fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates),
                       (void)nominals; (void)nContinuousStates)
FTC_NOT_MODEL_EXCHANGE(fmi3GetNumberOfEventIndicators, (fmi3Instance instance, size_t *nEventIndicators),
                       (void)nEventIndicators)
FTC_NOT_MODEL_EXCHANGE(fmi3GetNumberOfContinuousStates, (fmi3Instance instance, size_t *nContinuousStates),
                       (void)nContinuousStates)

/* ---- co-simulation ---------------------------------------------------------------------- */
fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return ftc_fmi3_refuse(instance, "fmi3EnterStepMode: hasEventMode is false (the FMU is in step mode after "
                                     "fmi3ExitInitializationMode)");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues)
{
    (void)valueReferences; (void)nValueReferences; (void)orders; (void)values; (void)nValues;
    return ftc_fmi3_refuse(instance, "fmi3GetOutputDerivatives: maxOutputDerivativeOrder is 0");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    ftc_status status;
    FTC_BEGIN("fmi3DoStep", FTC_STEP);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (ftc_null_argument(inst, ftc_function, "eventHandlingNeeded", eventHandlingNeeded) ||
        ftc_null_argument(inst, ftc_function, "terminateSimulation", terminateSimulation) ||
        ftc_null_argument(inst, ftc_function, "earlyReturn", earlyReturn) ||
        ftc_null_argument(inst, ftc_function, "lastSuccessfulTime", lastSuccessfulTime))
        FTC_RETURN(FTC_ERROR);
    status = ftc_do_step(inst, ftc_function, currentCommunicationPoint, communicationStepSize);
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = inst->state.time;
    FTC_RETURN(status);
}
#endif /* FTC_FMI3_MODEL_EXCHANGE */
