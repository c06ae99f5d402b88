/* A small native FMI 2.0 co-simulation FMU written for the test suite (not built by ftc-fmu):
 * a first-order lag  T y' = K u - y  integrated exactly over each step with u held,
 * plus failure injection for the orchestrator's robustness tests:
 *   fail_at  (s): doStep starting at t >= fail_at returns fail_status (2 discard, 3 error, 4 fatal)
 *   nan_at   (s): from t >= nan_at on, y is NaN
 *   terminate_at (s): doStep starting at t >= terminate_at returns fmi2Discard and the FMU asks to end the
 *                 simulation: fmi2GetBooleanStatus(fmi2Terminated) is then true, fmi2LastSuccessfulTime = t
 *   busy     (s): wall time each doStep spends busy-waiting (a slow model for the streaming tests)
 * Value references: 0 u (input), 1 y (output), 2 K, 3 T, 4 fail_at, 5 nan_at, 6 y0, 7 fail_status (Integer),
 * 8 terminate_at, 9 busy
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "fmi2Functions.h"

#ifndef TERMINATE_AT
#define TERMINATE_AT 1e300  /* the default of terminate_at (tests compile FMUs that end early) */
#endif

typedef struct {
    fmi2Real u, y, K, T, fail_at, nan_at, y0, time, terminate_at, busy;
    fmi2Integer fail_status;
    fmi2Boolean terminated;
    fmi2CallbackFunctions cb;
    char name[128];
} Lag;

static void logmsg(Lag *m, fmi2Status s, const char *msg) {
    if (m->cb.logger) m->cb.logger(m->cb.componentEnvironment, m->name, s, "logAll", msg);
}

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) { return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions* cb, fmi2Boolean visible, fmi2Boolean logging) {
    if (type != fmi2CoSimulation) return NULL;
    Lag *m = (Lag*)calloc(1, sizeof(Lag));
    m->cb = *cb;
    strncpy(m->name, name, sizeof(m->name) - 1);
    m->K = 2.0; m->T = 0.5; m->fail_at = 1e300; m->nan_at = 1e300; m->y0 = 0.0; m->fail_status = 3;
    m->terminate_at = TERMINATE_AT; m->busy = 0.0;
    return m;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) { ((Lag*)c)->time = start; return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Lag *m = (Lag*)c;
    if (!(m->T > 0)) { logmsg(m, fmi2Error, "T must be > 0"); return fmi2Error; }
    m->y = m->y0; return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { Lag *m = (Lag*)c; m->y = m->y0; m->time = 0; m->terminated = fmi2False; return fmi2OK; }

static fmi2Real* ref(Lag *m, fmi2ValueReference vr) {
    switch (vr) { case 0: return &m->u; case 1: return &m->y; case 2: return &m->K; case 3: return &m->T;
                  case 4: return &m->fail_at; case 5: return &m->nan_at; case 6: return &m->y0;
                  case 8: return &m->terminate_at; case 9: return &m->busy; default: return NULL; }
}
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Lag *m = (Lag*)c;
    for (size_t i = 0; i < n; i++) {
        fmi2Real *p = ref(m, vr[i]);
        if (!p) return fmi2Error;
        v[i] = (vr[i] == 1 && m->time >= m->nan_at) ? NAN : *p;
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Lag *m = (Lag*)c;
    for (size_t i = 0; i < n; i++) { fmi2Real *p = ref(m, vr[i]); if (!p || vr[i] == 1) return fmi2Error; *p = v[i]; }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 7) return fmi2Error; v[i] = ((Lag*)c)->fail_status; } return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 7) return fmi2Error; ((Lag*)c)->fail_status = v[i]; } return fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return n ? fmi2Error : fmi2OK; }

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Lag *m = (Lag*)c;
    if (t >= m->fail_at) {
        char msg[160];
        snprintf(msg, sizeof msg, "native_lag: injected failure in doStep at t = %g s", t);
        logmsg(m, (fmi2Status)m->fail_status, msg);
        return (fmi2Status)m->fail_status;
    }
    if (t >= m->terminate_at) {
        logmsg(m, fmi2OK, "native_lag: end of the simulation requested (fmi2Terminated)");
        m->terminated = fmi2True;
        return fmi2Discard;
    }
    if (m->busy > 0) {
        struct timespec start, now;
        clock_gettime(CLOCK_MONOTONIC, &start);
        do { clock_gettime(CLOCK_MONOTONIC, &now); }
        while ((now.tv_sec - start.tv_sec) + 1e-9 * (now.tv_nsec - start.tv_nsec) < m->busy);
    }
    fmi2Real target = m->K * m->u;
    m->y = target + (m->y - target) * exp(-h / m->T);
    m->time = t + h;
    return fmi2OK;
}
fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* v) { return fmi2Error; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* v) {
    Lag *m = (Lag*)c;
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = m->time; return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* v) { return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* v) {
    if (s != fmi2Terminated) return fmi2Discard;
    *v = ((Lag*)c)->terminated; return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* v) { return fmi2Error; }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* s) { return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* s) { return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t* n) { return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate* s) { return fmi2Error; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference a[], size_t na, const fmi2ValueReference b[], size_t nb, const fmi2Real dv[], fmi2Real r[]) { return fmi2Error; }
