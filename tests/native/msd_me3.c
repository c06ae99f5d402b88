/* An FMI 3.0 Model Exchange FMU (only) written for the test suite (not built by ftc-fmu): the
 * mass-spring-damper of msd_model.h, its two event indicators declared as variables z_zero, z_wall.
 * Value references: msd_model.h; modelDescription: msd_me3.xml.
 */
#include <math.h>
#include "fmi3_stubs.h"
#include "msd_model.h"

typedef struct {
    Msd s;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Instance;

static void logmsg(Instance *m, fmi3Status status, const char *msg) {
    if (m->log) m->log(m->env, status, "logAll", msg);
}

const char* fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cats[]) { return fmi3OK; }

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3InstanceEnvironment env, fmi3LogMessageCallback log) {
    Instance *m = (Instance*)calloc(1, sizeof(Instance));
    m->env = env;
    m->log = log;
    msd_defaults(&m->s);
    return m;
}
fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback intermediateUpdate) { return NULL; }
void fmi3FreeInstance(fmi3Instance c) { free(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tolDef, fmi3Float64 tol, fmi3Float64 start,
                                       fmi3Boolean stopDef, fmi3Float64 stop) { ((Instance*)c)->s.time = start; return fmi3OK; }
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Instance *m = (Instance*)c;
    if (!(m->s.m > 0)) { logmsg(m, fmi3Error, "msd_me3: m must be > 0"); return fmi3Error; }
    msd_initialize(&m->s);
    m->s.mode = MSD_EVENT;
    return fmi3OK;
}
fmi3Status fmi3EnterEventMode(fmi3Instance c) { ((Instance*)c)->s.mode = MSD_EVENT; return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { msd_defaults(&((Instance*)c)->s); return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 v[], size_t nv) {
    Instance *m = (Instance*)c;
    if (nv != nvr) return fmi3Error;
    for (size_t i = 0; i < nvr; i++) if (!msd_get_real(&m->s, vr[i], &v[i])) return fmi3Error;
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 v[], size_t nv) {
    Instance *m = (Instance*)c;
    if (nv != nvr) return fmi3Error;
    for (size_t i = 0; i < nvr; i++) {
        int writable;
        double *p = msd_real(&m->s, vr[i], &writable);
        if (!p || !writable) { logmsg(m, fmi3Error, "msd_me3: fmi3SetFloat64 of a variable that cannot be set"); return fmi3Error; }
        *p = v[i];
    }
    return fmi3OK;
}
fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 v[], size_t nv) {
    Instance *m = (Instance*)c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == VR_CROSSINGS) v[i] = m->s.crossings;
        else if (vr[i] == VR_BOUNCES) v[i] = m->s.bounces;
        else if (vr[i] == VR_KICKS) v[i] = m->s.kicks;
        else return fmi3Error;
    }
    return fmi3OK;
}
fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 v[], size_t nv) { return nvr ? fmi3Error : fmi3OK; }
FMI3_UNSUPPORTED_GET_SET(Float32)
FMI3_UNSUPPORTED_GET_SET(Int8)
FMI3_UNSUPPORTED_GET_SET(UInt8)
FMI3_UNSUPPORTED_GET_SET(Int16)
FMI3_UNSUPPORTED_GET_SET(UInt16)
FMI3_UNSUPPORTED_GET_SET(UInt32)
FMI3_UNSUPPORTED_GET_SET(Int64)
FMI3_UNSUPPORTED_GET_SET(UInt64)
fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean v[], size_t nv) {
    Instance *m = (Instance*)c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_LOCKED) return fmi3Error;
        v[i] = m->s.locked ? fmi3True : fmi3False;
    }
    return fmi3OK;
}
fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean v[], size_t nv) {
    Instance *m = (Instance*)c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_LOCKED) return fmi3Error;
        if (m->s.mode == MSD_CONTINUOUS) {
            logmsg(m, fmi3Error, "msd_me3: locked is a discrete input: it cannot be set in continuous-time mode");
            return fmi3Error;
        }
        m->s.locked = v[i] ? 1 : 0;
    }
    return fmi3OK;
}
FMI3_UNSUPPORTED_GET_SET(String)

/* FMU state: a copy of the model */
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState* state) {
    Msd *copy = *state ? (Msd*)*state : (Msd*)malloc(sizeof(Msd));
    *copy = ((Instance*)c)->s;
    *state = copy;
    return fmi3OK;
}
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) { ((Instance*)c)->s = *(Msd*)state; return fmi3OK; }
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState* state) { free(*state); *state = NULL; return fmi3OK; }

/* ---- Model Exchange */
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean* discreteStatesNeedUpdate, fmi3Boolean* terminateSimulation,
    fmi3Boolean* nominalsChanged, fmi3Boolean* valuesChanged, fmi3Boolean* nextEventTimeDefined,
    fmi3Float64* nextEventTime) {
    Instance *m = (Instance*)c;
    int changed = msd_update_discrete(&m->s);
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsChanged = fmi3False;
    *valuesChanged = changed ? fmi3True : fmi3False;
    double next;
    *nextEventTimeDefined = msd_next_event(&m->s, &next) ? fmi3True : fmi3False;
    *nextEventTime = *nextEventTimeDefined ? next : 0.0;
    return fmi3OK;
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) { ((Instance*)c)->s.mode = MSD_CONTINUOUS; return fmi3OK; }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noPrior, fmi3Boolean* enterEventMode,
                                       fmi3Boolean* terminateSimulation) {
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time) { ((Instance*)c)->s.time = time; return fmi3OK; }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx) {
    Instance *m = (Instance*)c;
    if (nx != 2) return fmi3Error;
    m->s.x = x[0];
    m->s.v = x[1];
    return fmi3OK;
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t nx) {
    Instance *m = (Instance*)c;
    if (nx != 2) return fmi3Error;
    if (m->s.time >= m->s.fail_at) {
        char msg[160];
        snprintf(msg, sizeof msg, "msd_me3: injected failure of the derivatives at t = %g s", m->s.time);
        logmsg(m, fmi3Error, msg);
        return fmi3Error;
    }
    dx[0] = m->s.locked ? 0.0 : m->s.v;
    dx[1] = m->s.locked ? 0.0 : msd_acceleration(&m->s, m->s.x, m->s.v);
    return fmi3OK;
}
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t nz) {
    if (nz != 2) return fmi3Error;
    msd_event_indicators(&((Instance*)c)->s, z);
    return fmi3OK;
}
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) {
    Instance *m = (Instance*)c;
    if (nx != 2) return fmi3Error;
    x[0] = m->s.x;
    x[1] = m->s.v;
    return fmi3OK;
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 n[], size_t nx) {
    for (size_t i = 0; i < nx; i++) n[i] = 1.0;
    return fmi3OK;
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t* n) { *n = 2; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t* n) { *n = 2; return fmi3OK; }

/* ---- Co-simulation: not offered */
fmi3Status fmi3EnterStepMode(fmi3Instance c) { return fmi3Error; }
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                      fmi3Boolean* eventHandlingNeeded, fmi3Boolean* terminateSimulation, fmi3Boolean* earlyReturn,
                      fmi3Float64* lastSuccessfulTime) { return fmi3Error; }
