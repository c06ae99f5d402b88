/*
 * ftc-fmu native runtime: the FMI 2.0 Model Exchange interface, written once for every plant.
 *
 * The functions both interfaces have (instantiation, values, FMU states, ...) are those of
 * fmi2_cosim.c, included here without its co-simulation part; the Model Exchange functions map
 * onto ftc_me.c. The FMU's right-hand side is the plant's kernel_derivatives, traced to C.
 */
#define FTC_FMI2_MODEL_EXCHANGE 1
#include "ftc_me.h"
#include "fmi2_cosim.c"

/* FMI 2.0, 3.2.3: the Model Exchange functions and the states they are allowed in. */
#define FTC_MODES_ME_GET (FTC_INIT | FTC_EVENT | FTC_CONT | FTC_TERM | FTC_ERR)

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    FTC_BEGIN("fmi2EnterEventMode", FTC_EVENT | FTC_CONT);
    inst->state.mode = FTC_EVENT_MODE;
    FTC_RETURN(FTC_OK);
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo)
{
    ftc_status status;
    FTC_BEGIN("fmi2NewDiscreteStates", FTC_EVENT);
    if (ftc_null_argument(inst, ftc_function, "eventInfo", eventInfo)) FTC_RETURN(FTC_ERROR);
    status = ftc_me_event_update(inst);
    eventInfo->newDiscreteStatesNeeded = fmi2False;
    eventInfo->terminateSimulation = fmi2False;
    eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    eventInfo->nextEventTimeDefined = fmi2False;
    eventInfo->nextEventTime = 0.0;
    FTC_RETURN(status);
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    FTC_BEGIN("fmi2EnterContinuousTimeMode", FTC_EVENT);
    inst->state.mode = FTC_CONTINUOUS_TIME_MODE;
    FTC_RETURN(FTC_OK);
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    FTC_BEGIN("fmi2CompletedIntegratorStep", FTC_CONT);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (ftc_null_argument(inst, ftc_function, "enterEventMode", enterEventMode) ||
        ftc_null_argument(inst, ftc_function, "terminateSimulation", terminateSimulation))
        FTC_RETURN(FTC_ERROR);
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    FTC_RETURN(FTC_OK);
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    FTC_BEGIN("fmi2SetTime", FTC_EVENT | FTC_CONT);
    FTC_RETURN(ftc_me_set_time(inst, ftc_function, time));
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    FTC_BEGIN("fmi2SetContinuousStates", FTC_CONT);
    if (ftc_null_array(inst, ftc_function, "x", x, "nx", nx)) FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_me_set_states(inst, ftc_function, x, nx));
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    FTC_BEGIN("fmi2GetDerivatives", FTC_MODES_ME_GET);
    if (ftc_null_array(inst, ftc_function, "derivatives", derivatives, "nx", nx)) FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_me_get_derivatives(inst, ftc_function, derivatives, nx));
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    FTC_BEGIN("fmi2GetEventIndicators", FTC_MODES_ME_GET);
    if (ftc_null_array(inst, ftc_function, "eventIndicators", eventIndicators, "ni", ni)) FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_me_get_event_indicators(inst, ftc_function, eventIndicators, ni));
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    FTC_BEGIN("fmi2GetContinuousStates", FTC_MODES_ME_GET);
    if (ftc_null_array(inst, ftc_function, "x", x, "nx", nx)) FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_me_get_states(inst, ftc_function, x, nx));
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    FTC_BEGIN("fmi2GetNominalsOfContinuousStates", FTC_INST | FTC_MODES_ME_GET);
    if (ftc_null_array(inst, ftc_function, "x_nominal", x_nominal, "nx", nx)) FTC_RETURN(FTC_ERROR);
    FTC_RETURN(ftc_me_get_nominals(inst, ftc_function, x_nominal, nx));
}
