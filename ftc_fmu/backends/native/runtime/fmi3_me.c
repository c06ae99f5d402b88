/*
 * ftc-fmu native runtime: the FMI 3.0 Model Exchange interface, written once for every plant.
 *
 * The functions both interfaces have (values, FMU states, refusals of clocks and configuration
 * mode, ...) are those of fmi3_cosim.c, included here without its co-simulation part; the Model
 * Exchange functions map onto ftc_me.c. The right-hand side is the plant's kernel_derivatives.
 */
#define FTC_FMI3_MODEL_EXCHANGE 1
#include "ftc_me.h"
#include "fmi3_cosim.c"

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    ftc_fmi3_instance *inst;
    (void)resourcePath; (void)visible;
    if (instantiationToken == NULL || strcmp(instantiationToken, FTC_GUID) != 0) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateModelExchange: the instantiation token does not match this FMU's "
                       "modelDescription.xml");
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
    ftc_me_init(&inst->base);
    return inst;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)eventModeUsed; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   FTC_BLOCK_NAME " is a Model Exchange FMU: use fmi3InstantiateModelExchange");
    return NULL;
}

/* FMI 3.0, 3.2: the Model Exchange functions and the states they are allowed in. */
#define FTC_MODES_ME_GET (FTC_INIT | FTC_EVENT | FTC_CONT | FTC_TERM | FTC_ERR)

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    FTC_BEGIN("fmi3EnterEventMode", FTC_EVENT | FTC_CONT);
    inst->state.mode = FTC_EVENT_MODE;
    FTC_RETURN(FTC_OK);
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    ftc_status status;
    FTC_BEGIN("fmi3UpdateDiscreteStates", FTC_EVENT);
    if (ftc_null_argument(inst, ftc_function, "discreteStatesNeedUpdate", discreteStatesNeedUpdate) ||
        ftc_null_argument(inst, ftc_function, "terminateSimulation", terminateSimulation) ||
        ftc_null_argument(inst, ftc_function, "nominalsOfContinuousStatesChanged", nominalsOfContinuousStatesChanged) ||
        ftc_null_argument(inst, ftc_function, "valuesOfContinuousStatesChanged", valuesOfContinuousStatesChanged) ||
        ftc_null_argument(inst, ftc_function, "nextEventTimeDefined", nextEventTimeDefined) ||
        ftc_null_argument(inst, ftc_function, "nextEventTime", nextEventTime))
        FTC_RETURN(FTC_ERROR);
    status = ftc_me_event_update(inst);
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    FTC_RETURN(status);
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    FTC_BEGIN("fmi3EnterContinuousTimeMode", FTC_EVENT);
    inst->state.mode = FTC_CONTINUOUS_TIME_MODE;
    FTC_RETURN(FTC_OK);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    FTC_BEGIN("fmi3CompletedIntegratorStep", FTC_CONT);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (ftc_null_argument(inst, ftc_function, "enterEventMode", enterEventMode) ||
        ftc_null_argument(inst, ftc_function, "terminateSimulation", terminateSimulation))
        FTC_RETURN(FTC_ERROR);
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    FTC_RETURN(FTC_OK);
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    FTC_BEGIN("fmi3SetTime", FTC_EVENT | FTC_CONT);
    FTC_RETURN(ftc_me_set_time(inst, ftc_function, time));
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    FTC_BEGIN("fmi3SetContinuousStates", FTC_CONT);
    if (ftc_null_array(inst, ftc_function, "continuousStates", continuousStates, "nContinuousStates",
                       nContinuousStates))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_me_set_states(inst, ftc_function, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    FTC_BEGIN("fmi3GetContinuousStateDerivatives", FTC_MODES_ME_GET);
    if (ftc_null_array(inst, ftc_function, "derivatives", derivatives, "nContinuousStates", nContinuousStates))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_me_get_derivatives(inst, ftc_function, derivatives, nContinuousStates));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators)
{
    FTC_BEGIN("fmi3GetEventIndicators", FTC_MODES_ME_GET);
    if (ftc_null_array(inst, ftc_function, "eventIndicators", eventIndicators, "nEventIndicators", nEventIndicators))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_me_get_event_indicators(inst, ftc_function, eventIndicators, nEventIndicators));
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    FTC_BEGIN("fmi3GetContinuousStates", FTC_MODES_ME_GET);
    if (ftc_null_array(inst, ftc_function, "continuousStates", continuousStates, "nContinuousStates",
                       nContinuousStates))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_me_get_states(inst, ftc_function, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates)
{
    FTC_BEGIN("fmi3GetNominalsOfContinuousStates", FTC_INST | FTC_MODES_ME_GET);
    if (ftc_null_array(inst, ftc_function, "nominals", nominals, "nContinuousStates", nContinuousStates))
        FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_me_get_nominals(inst, ftc_function, nominals, nContinuousStates));
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    FTC_BEGIN("fmi3GetNumberOfEventIndicators", FTC_ANY);
    if (ftc_null_argument(inst, ftc_function, "nEventIndicators", nEventIndicators)) FTC_RETURN(FTC_ERROR);
    *nEventIndicators = FTC_N_EVENT_INDICATORS;
    FTC_RETURN(FTC_OK);
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    FTC_BEGIN("fmi3GetNumberOfContinuousStates", FTC_ANY);
    if (ftc_null_argument(inst, ftc_function, "nContinuousStates", nContinuousStates)) FTC_RETURN(FTC_ERROR);
    *nContinuousStates = FTC_N_CONTINUOUS;
    FTC_RETURN(FTC_OK);
}

/* ---- co-simulation: not this FMU's interface ---------------------------------------------- */
fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return ftc_fmi3_refuse(instance, "fmi3EnterStepMode: this is a Model Exchange FMU (no co-simulation)");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues)
{
    (void)valueReferences; (void)nValueReferences; (void)orders; (void)values; (void)nValues;
    return ftc_fmi3_refuse(instance, "fmi3GetOutputDerivatives: this is a Model Exchange FMU (no co-simulation)");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    (void)currentCommunicationPoint; (void)communicationStepSize; (void)noSetFMUStatePriorToCurrentPoint;
    (void)eventHandlingNeeded; (void)terminateSimulation; (void)earlyReturn; (void)lastSuccessfulTime;
    return ftc_fmi3_refuse(instance, "fmi3DoStep: this is a Model Exchange FMU (no co-simulation)");
}
