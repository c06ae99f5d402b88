/*
 * ftc-fmu native runtime: the Model Exchange part of an instance (see ftc_me.h).
 *
 * States are set and read directly in the kernel states; derivatives and event indicators are
 * evaluated when asked for, at the time of the last fmi2SetTime/fmi3SetTime, from the inputs set
 * last. Errors are logged as the co-simulation runtime logs a failing kernel.
 */
#include <stdio.h>
#include <string.h>

#include "ftc_me.h"

static int ftc_me_count(ftc_instance *inst, const char *function, const char *what, size_t given, size_t expected)
{
    char text[300];
    if (given == expected) return 0;
    snprintf(text, sizeof text, "%lu %s: this FMU has %lu", (unsigned long)given, what, (unsigned long)expected);
    ftc_refuse_call(inst, function, text);
    return 1;
}

static int ftc_me_run(ftc_instance *inst, int (*kernel)(ftc_instance *, double), const char *action)
{
    if (ftc_ensure_reset(inst, action)) return 1;
    ftc_message_begin(inst);
    if (kernel(inst, inst->state.time)) {
        ftc_report_kernel_failure(inst, action);
        return 1;
    }
    return 0;
}

/* The Real variables after the block's: states, derivatives, (FMI 3.0) event indicators. */
static int ftc_me_extra_real(ftc_instance *inst, unsigned int vr, double *value)
{
    long v = (long)vr;
    if (v >= FTC_STATE_VR && v < FTC_STATE_VR + FTC_N_CONTINUOUS) {
        if (value != NULL) {
            if (ftc_ensure_reset(inst, "reading a continuous state")) return 0;
            *value = inst->state.states[ftc_continuous_slots[v - FTC_STATE_VR]];
        }
        return 1;
    }
    if (v >= FTC_DERIVATIVE_VR && v < FTC_DERIVATIVE_VR + FTC_N_CONTINUOUS) {
        if (value != NULL) {
            if (ftc_me_run(inst, ftc_model_derivatives, "evaluating the derivatives")) return 0;
            *value = inst->state.states[FTC_DERIVATIVE_SLOT + (v - FTC_DERIVATIVE_VR)];
        }
        return 1;
    }
#if FTC_N_EVENT_INDICATORS > 0
    if (FTC_INDICATOR_VR >= 0 && v >= FTC_INDICATOR_VR && v < FTC_INDICATOR_VR + FTC_N_EVENT_INDICATORS) {
        if (value != NULL) {
            if (ftc_me_run(inst, ftc_model_event_indicators, "evaluating the event indicators")) return 0;
            *value = inst->state.states[FTC_INDICATOR_SLOT + (v - FTC_INDICATOR_VR)];
        }
        return 1;
    }
#endif
    return 0;
}

void ftc_me_init(ftc_instance *inst) { inst->extra_real = ftc_me_extra_real; }

ftc_status ftc_me_set_time(ftc_instance *inst, const char *function, double time)
{
    if (!isfinite(time)) {
        char shown[64], text[200];
        ftc_python_repr(time, 0, shown, sizeof shown);
        snprintf(text, sizeof text, "time = %s s is not allowed: expected a finite time", shown);
        ftc_refuse_call(inst, function, text);
        return FTC_ERROR;
    }
    inst->state.time = time;
    inst->state.outputs_stale = 1;
    return FTC_OK;
}

ftc_status ftc_me_set_states(ftc_instance *inst, const char *function, const double x[], size_t n)
{
    if (ftc_me_count(inst, function, "continuous states", n, FTC_N_CONTINUOUS)) return FTC_ERROR;
    if (ftc_ensure_reset(inst, "setting the continuous states")) return FTC_ERROR;
    for (size_t k = 0; k < n; ++k) inst->state.states[ftc_continuous_slots[k]] = x[k];
    inst->state.outputs_stale = 1;
    return FTC_OK;
}

ftc_status ftc_me_get_states(ftc_instance *inst, const char *function, double x[], size_t n)
{
    if (ftc_me_count(inst, function, "continuous states", n, FTC_N_CONTINUOUS)) return FTC_ERROR;
    if (ftc_ensure_reset(inst, "reading the continuous states")) return FTC_ERROR;
    for (size_t k = 0; k < n; ++k) x[k] = inst->state.states[ftc_continuous_slots[k]];
    return FTC_OK;
}

ftc_status ftc_me_get_nominals(ftc_instance *inst, const char *function, double nominals[], size_t n)
{
    if (ftc_me_count(inst, function, "continuous states", n, FTC_N_CONTINUOUS)) return FTC_ERROR;
    for (size_t k = 0; k < n; ++k) nominals[k] = 1.0;
    return FTC_OK;
}

ftc_status ftc_me_get_derivatives(ftc_instance *inst, const char *function, double dx[], size_t n)
{
    if (ftc_me_count(inst, function, "continuous states", n, FTC_N_CONTINUOUS)) return FTC_ERROR;
    if (ftc_me_run(inst, ftc_model_derivatives, "evaluating the derivatives")) return FTC_ERROR;
    for (size_t k = 0; k < n; ++k) dx[k] = inst->state.states[FTC_DERIVATIVE_SLOT + k];
    return FTC_OK;
}

ftc_status ftc_me_get_event_indicators(ftc_instance *inst, const char *function, double z[], size_t n)
{
    if (ftc_me_count(inst, function, "event indicators", n, FTC_N_EVENT_INDICATORS)) return FTC_ERROR;
    if (n == 0) return FTC_OK;
    if (ftc_me_run(inst, ftc_model_event_indicators, "evaluating the event indicators")) return FTC_ERROR;
    for (size_t k = 0; k < n; ++k) z[k] = inst->state.states[FTC_INDICATOR_SLOT + k];
    return FTC_OK;
}

ftc_status ftc_me_event_update(ftc_instance *inst)
{
    if (ftc_me_run(inst, ftc_model_event_update, "updating discrete states at an event")) return FTC_ERROR;
    inst->state.outputs_stale = 1;
    return FTC_OK;
}
