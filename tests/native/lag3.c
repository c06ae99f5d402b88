/* A small native FMI 3.0 co-simulation FMU written for the test suite (not built by ftc-fmu): the
 * first-order lag of native_lag.c (FMI 2.0), same equations and same operations,
 *     T y' = K u - y, integrated exactly over each step with u held,
 * plus variables of most FMI 3.0 value types, so that the importer's type mapping is exercised:
 *   hold  (Boolean input): while true, y is held
 *   level (Int8 input): added to the target K u when not 0
 *   steps (UInt16 output), count (Int64 output = count_start + doSteps done), positive (Boolean output: y > 0),
 *   ku    (Float32 output, direct feedthrough of u: (float)(K u)), label (String parameter)
 * and failure injection: fail_at (s): doStep at t >= fail_at logs and returns fail_status (2, 3 or 4);
 * terminate_at (s): doStep at t >= terminate_at returns fmi3Discard with terminateSimulation = true.
 * Value references: 0 u, 1 y, 2 K, 3 T, 4 fail_at, 6 y0, 7 fail_status (Int32), 8 terminate_at, 10 hold,
 * 11 steps, 12 positive, 13 ku, 14 label, 15 count_start (Int64), 16 count, 17 level, 100 time.
 * modelDescription: lag3.xml.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3_stubs.h"

typedef struct {
    fmi3Float64 u, y, K, T, fail_at, y0, terminate_at, time;
    fmi3Int32 fail_status;
    fmi3Boolean hold;
    fmi3Int8 level;
    fmi3Int64 count_start, count;
    char label[64];
} LagState;

typedef struct {
    LagState s;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Lag;

static void logmsg(Lag *m, fmi3Status status, const char *msg) {
    if (m->log) m->log(m->env, status, "logAll", msg);
}

static void defaults(LagState *s) {
    memset(s, 0, sizeof *s);
    s->K = 2.0; s->T = 0.5; s->fail_at = 1e300; s->y0 = 0.0; s->fail_status = 3; s->terminate_at = 1e300;
    strcpy(s->label, "lag3");
}

const char* fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cats[]) { return fmi3OK; }

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback intermediateUpdate) {
    if (eventModeUsed) {
        if (log) log(env, fmi3Error, "logAll", "lag3: event mode is not supported");
        return NULL;
    }
    Lag *m = (Lag*)calloc(1, sizeof(Lag));
    m->env = env;
    m->log = log;
    defaults(&m->s);
    return m;
}
fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3InstanceEnvironment env, fmi3LogMessageCallback log) { return NULL; }
void fmi3FreeInstance(fmi3Instance c) { free(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tolDef, fmi3Float64 tol, fmi3Float64 start,
                                       fmi3Boolean stopDef, fmi3Float64 stop) { ((Lag*)c)->s.time = start; return fmi3OK; }
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Lag *m = (Lag*)c;
    if (!(m->s.T > 0)) { logmsg(m, fmi3Error, "lag3: T must be > 0"); return fmi3Error; }
    m->s.y = m->s.y0;
    m->s.count = m->s.count_start;
    return fmi3OK;
}
fmi3Status fmi3EnterEventMode(fmi3Instance c) { return fmi3Error; }
fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { defaults(&((Lag*)c)->s); return fmi3OK; }

static fmi3Float64* real(LagState *s, fmi3ValueReference vr) {
    switch (vr) { case 0: return &s->u; case 1: return &s->y; case 2: return &s->K; case 3: return &s->T;
                  case 4: return &s->fail_at; case 6: return &s->y0; case 8: return &s->terminate_at;
                  case 100: return &s->time; default: return NULL; }
}
fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 v[], size_t nv) {
    Lag *m = (Lag*)c;
    if (nv != nvr) return fmi3Error;
    for (size_t i = 0; i < nvr; i++) { fmi3Float64 *p = real(&m->s, vr[i]); if (!p) return fmi3Error; v[i] = *p; }
    return fmi3OK;
}
fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 v[], size_t nv) {
    Lag *m = (Lag*)c;
    if (nv != nvr) return fmi3Error;
    for (size_t i = 0; i < nvr; i++) {
        fmi3Float64 *p = real(&m->s, vr[i]);
        if (!p || vr[i] == 1 || vr[i] == 100) { logmsg(m, fmi3Error, "lag3: this Float64 cannot be set"); return fmi3Error; }
        *p = v[i];
    }
    return fmi3OK;
}
fmi3Status fmi3GetFloat32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float32 v[], size_t nv) {
    Lag *m = (Lag*)c;
    for (size_t i = 0; i < nvr; i++) { if (vr[i] != 13) return fmi3Error; v[i] = (fmi3Float32)(m->s.K * m->s.u); }
    return fmi3OK;
}
fmi3Status fmi3SetFloat32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float32 v[], size_t nv) { return nvr ? fmi3Error : fmi3OK; }
fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 v[], size_t nv) {
    for (size_t i = 0; i < nvr; i++) { if (vr[i] != 7) return fmi3Error; v[i] = ((Lag*)c)->s.fail_status; }
    return fmi3OK;
}
fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 v[], size_t nv) {
    Lag *m = (Lag*)c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != 7) return fmi3Error;
        if (v[i] < 2 || v[i] > 4) { logmsg(m, fmi3Error, "lag3: fail_status must be 2, 3 or 4"); return fmi3Error; }
        m->s.fail_status = v[i];
    }
    return fmi3OK;
}
fmi3Status fmi3GetInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int64 v[], size_t nv) {
    Lag *m = (Lag*)c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == 15) v[i] = m->s.count_start; else if (vr[i] == 16) v[i] = m->s.count; else return fmi3Error;
    }
    return fmi3OK;
}
fmi3Status fmi3SetInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int64 v[], size_t nv) {
    for (size_t i = 0; i < nvr; i++) { if (vr[i] != 15) return fmi3Error; ((Lag*)c)->s.count_start = v[i]; }
    return fmi3OK;
}
fmi3Status fmi3GetUInt16(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3UInt16 v[], size_t nv) {
    for (size_t i = 0; i < nvr; i++) { if (vr[i] != 11) return fmi3Error; v[i] = (fmi3UInt16)(((Lag*)c)->s.count & 0xFFFF); }
    return fmi3OK;
}
fmi3Status fmi3SetUInt16(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt16 v[], size_t nv) { return nvr ? fmi3Error : fmi3OK; }
fmi3Status fmi3GetInt8(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int8 v[], size_t nv) {
    for (size_t i = 0; i < nvr; i++) { if (vr[i] != 17) return fmi3Error; v[i] = ((Lag*)c)->s.level; }
    return fmi3OK;
}
fmi3Status fmi3SetInt8(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int8 v[], size_t nv) {
    for (size_t i = 0; i < nvr; i++) { if (vr[i] != 17) return fmi3Error; ((Lag*)c)->s.level = v[i]; }
    return fmi3OK;
}
fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean v[], size_t nv) {
    Lag *m = (Lag*)c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == 10) v[i] = m->s.hold; else if (vr[i] == 12) v[i] = m->s.y > 0.0; else return fmi3Error;
    }
    return fmi3OK;
}
fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean v[], size_t nv) {
    for (size_t i = 0; i < nvr; i++) { if (vr[i] != 10) return fmi3Error; ((Lag*)c)->s.hold = v[i]; }
    return fmi3OK;
}
fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3String v[], size_t nv) {
    for (size_t i = 0; i < nvr; i++) { if (vr[i] != 14) return fmi3Error; v[i] = ((Lag*)c)->s.label; }
    return fmi3OK;
}
fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3String v[], size_t nv) {
    Lag *m = (Lag*)c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != 14) return fmi3Error;
        strncpy(m->s.label, v[i], sizeof(m->s.label) - 1);
        m->s.label[sizeof(m->s.label) - 1] = 0;
    }
    return fmi3OK;
}
FMI3_UNSUPPORTED_GET_SET(UInt8)
FMI3_UNSUPPORTED_GET_SET(Int16)
FMI3_UNSUPPORTED_GET_SET(UInt32)
FMI3_UNSUPPORTED_GET_SET(UInt64)

/* FMU state: a copy of the model */
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState* state) {
    LagState *copy = *state ? (LagState*)*state : (LagState*)malloc(sizeof(LagState));
    *copy = ((Lag*)c)->s;
    *state = copy;
    return fmi3OK;
}
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) { ((Lag*)c)->s = *(LagState*)state; return fmi3OK; }
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState* state) { free(*state); *state = NULL; return fmi3OK; }

fmi3Status fmi3EnterStepMode(fmi3Instance c) { return fmi3Error; }
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                      fmi3Boolean* eventHandlingNeeded, fmi3Boolean* terminateSimulation, fmi3Boolean* earlyReturn,
                      fmi3Float64* lastSuccessfulTime) {
    Lag *m = (Lag*)c;
    LagState *s = &m->s;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = t;
    if (t >= s->fail_at) {
        char msg[160];
        snprintf(msg, sizeof msg, "lag3: injected failure in doStep at t = %g s", t);
        logmsg(m, (fmi3Status)s->fail_status, msg);
        return (fmi3Status)s->fail_status;
    }
    if (t >= s->terminate_at) {
        logmsg(m, fmi3OK, "lag3: end of the simulation requested (terminateSimulation)");
        *terminateSimulation = fmi3True;
        return fmi3Discard;
    }
    if (!s->hold) {
        fmi3Float64 target = s->K * s->u;
        if (s->level) target += s->level;
        s->y = target + (s->y - target) * exp(-h / s->T);
    }
    s->count += 1;
    s->time = t + h;
    *lastSuccessfulTime = s->time;
    return fmi3OK;
}

/* Model Exchange: not offered */
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean* a, fmi3Boolean* b, fmi3Boolean* d, fmi3Boolean* e,
                                    fmi3Boolean* f, fmi3Float64* g) { return fmi3Error; }
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) { return fmi3Error; }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noPrior, fmi3Boolean* enterEventMode,
                                       fmi3Boolean* terminateSimulation) { return fmi3Error; }
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time) { return fmi3Error; }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx) { return fmi3Error; }
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t nx) { return fmi3Error; }
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t nz) { return fmi3Error; }
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx) { return fmi3Error; }
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 n[], size_t nx) { return fmi3Error; }
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t* n) { *n = 0; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t* n) { *n = 0; return fmi3OK; }
