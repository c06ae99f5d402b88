/* An FMI 2.0 FMU with BOTH interfaces, written for the test suite (not built by ftc-fmu): the
 * mass-spring-damper of msd_model.h as Model Exchange (the importer integrates der(x), der(v)) and as
 * co-simulation (fmi2DoStep: RK4 with `substeps` sub-steps, like our CS plant).
 * Value references: msd_model.h; modelDescription: msd_me2.xml.
 */
#include <math.h>
#include "fmi2Functions.h"
#include "msd_model.h"

typedef struct {
    Msd s;
    fmi2Type type;
    fmi2CallbackFunctions cb;
    char name[128];
} Instance;

static void logmsg(Instance *m, fmi2Status status, const char *msg) {
    if (m->cb.logger) m->cb.logger(m->cb.componentEnvironment, m->name, status, "logAll", msg);
}

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) { return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions* cb, fmi2Boolean visible, fmi2Boolean logging) {
    Instance *m = (Instance*)calloc(1, sizeof(Instance));
    m->cb = *cb;
    m->type = type;
    strncpy(m->name, name, sizeof(m->name) - 1);
    msd_defaults(&m->s);
    return m;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) { ((Instance*)c)->s.time = start; return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *m = (Instance*)c;
    if (!(m->s.m > 0)) { logmsg(m, fmi2Error, "msd_me2: m must be > 0"); return fmi2Error; }
    msd_initialize(&m->s);
    m->s.mode = m->type == fmi2CoSimulation ? MSD_STEP : MSD_EVENT;
    return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { Instance *m = (Instance*)c; msd_defaults(&m->s); return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Instance *m = (Instance*)c;
    for (size_t i = 0; i < n; i++) if (!msd_get_real(&m->s, vr[i], &v[i])) return fmi2Error;
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Instance *m = (Instance*)c;
    for (size_t i = 0; i < n; i++) {
        int writable;
        double *p = msd_real(&m->s, vr[i], &writable);
        if (!p || !writable) { logmsg(m, fmi2Error, "msd_me2: fmi2SetReal of a variable that cannot be set"); return fmi2Error; }
        *p = v[i];
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Instance *m = (Instance*)c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_CROSSINGS) v[i] = m->s.crossings;
        else if (vr[i] == VR_BOUNCES) v[i] = m->s.bounces;
        else if (vr[i] == VR_KICKS) v[i] = m->s.kicks;
        else if (vr[i] == VR_SUBSTEPS) v[i] = m->s.substeps;
        else return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Instance *m = (Instance*)c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_SUBSTEPS || v[i] < 1) return fmi2Error;
        m->s.substeps = v[i];
    }
    return fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    Instance *m = (Instance*)c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_LOCKED) return fmi2Error;
        v[i] = m->s.locked ? fmi2True : fmi2False;
    }
    return fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    Instance *m = (Instance*)c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_LOCKED) return fmi2Error;
        if (m->s.mode == MSD_CONTINUOUS) {
            logmsg(m, fmi2Error, "msd_me2: locked is a discrete input: it cannot be set in continuous-time mode");
            return fmi2Error;
        }
        m->s.locked = v[i] != fmi2False;
    }
    return fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return n ? fmi2Error : fmi2OK; }

/* FMU state: a copy of the model */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* state) {
    Msd *copy = *state ? (Msd*)*state : (Msd*)malloc(sizeof(Msd));
    *copy = ((Instance*)c)->s;
    *state = copy;
    return fmi2OK;
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) { ((Instance*)c)->s = *(Msd*)state; return fmi2OK; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* state) { free(*state); *state = NULL; return fmi2OK; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t* n) { return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate* s) { return fmi2Error; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference a[], size_t na, const fmi2ValueReference b[], size_t nb, const fmi2Real dv[], fmi2Real r[]) { return fmi2Error; }

/* ---- Model Exchange */
fmi2Status fmi2EnterEventMode(fmi2Component c) { ((Instance*)c)->s.mode = MSD_EVENT; return fmi2OK; }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo* info) {
    Instance *m = (Instance*)c;
    int changed = msd_update_discrete(&m->s);
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = changed ? fmi2True : fmi2False;
    double next;
    info->nextEventTimeDefined = msd_next_event(&m->s, &next) ? fmi2True : fmi2False;
    info->nextEventTime = info->nextEventTimeDefined ? next : 0.0;
    return fmi2OK;
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { ((Instance*)c)->s.mode = MSD_CONTINUOUS; return fmi2OK; }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noPrior, fmi2Boolean* enterEventMode,
                                       fmi2Boolean* terminateSimulation) {
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { ((Instance*)c)->s.time = time; return fmi2OK; }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Instance *m = (Instance*)c;
    if (nx != 2) return fmi2Error;
    m->s.x = x[0];
    m->s.v = x[1];
    return fmi2OK;
}
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    Instance *m = (Instance*)c;
    if (nx != 2) return fmi2Error;
    if (m->s.time >= m->s.fail_at) {
        char msg[160];
        snprintf(msg, sizeof msg, "msd_me2: injected failure of the derivatives at t = %g s", m->s.time);
        logmsg(m, fmi2Error, msg);
        return fmi2Error;
    }
    derivatives[0] = m->s.locked ? 0.0 : m->s.v;
    derivatives[1] = m->s.locked ? 0.0 : msd_acceleration(&m->s, m->s.x, m->s.v);
    return fmi2OK;
}
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) {
    if (nz != 2) return fmi2Error;
    msd_event_indicators(&((Instance*)c)->s, z);
    return fmi2OK;
}
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Instance *m = (Instance*)c;
    if (nx != 2) return fmi2Error;
    x[0] = m->s.x;
    x[1] = m->s.v;
    return fmi2OK;
}
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    for (size_t i = 0; i < nx; i++) x_nominal[i] = 1.0;
    return fmi2OK;
}

/* ---- Co-simulation */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Instance *m = (Instance*)c;
    msd_rk4(&m->s, h);
    msd_update_discrete(&m->s);
    m->s.time = t + h;
    return fmi2OK;
}
fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* v) { return fmi2Discard; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* v) { return fmi2Discard; }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* v) { return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* v) { return fmi2Discard; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* v) { return fmi2Discard; }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) { return fmi2Error; }
