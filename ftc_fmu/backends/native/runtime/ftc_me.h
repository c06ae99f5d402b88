/*
 * ftc-fmu native runtime: Model Exchange, whatever the FMI version (fmi2_me.c, fmi3_me.c).
 *
 * A plant's continuous states are kernel states (ftc_continuous_slots); its right-hand side,
 * event indicators and event update are kernels traced from the block (kernel_derivatives,
 * kernel_event_indicators, kernel_event_update) that write their results into the kernel
 * states appended after the block's (FTC_DERIVATIVE_SLOT, FTC_INDICATOR_SLOT). The same
 * right-hand side is what the co-simulation step integrates with RK4.
 */
#ifndef FTC_ME_H
#define FTC_ME_H

#include "ftc_runtime.h"

#ifndef FTC_MODEL_EXCHANGE
#error "ftc_me.c needs the model.h of a Model Exchange model (ftc-fmu build --interface me)"
#endif

/* ---- the model (generated) ---------------------------------------------------------- */
extern const int ftc_continuous_slots[FTC_N_CONTINUOUS];
int ftc_model_derivatives(ftc_instance *inst, double t);
int ftc_model_event_indicators(ftc_instance *inst, double t);
int ftc_model_event_update(ftc_instance *inst, double t);

/* ---- Model Exchange (ftc_me.c) ------------------------------------------------------ */
void ftc_me_init(ftc_instance *inst);                 /* after ftc_instance_init */
/* Each in FMI function `function` (its name in the messages); a wrong count is refused. */
ftc_status ftc_me_set_time(ftc_instance *inst, const char *function, double time);
ftc_status ftc_me_set_states(ftc_instance *inst, const char *function, const double x[], size_t n);
ftc_status ftc_me_get_states(ftc_instance *inst, const char *function, double x[], size_t n);
ftc_status ftc_me_get_nominals(ftc_instance *inst, const char *function, double nominals[], size_t n);
ftc_status ftc_me_get_derivatives(ftc_instance *inst, const char *function, double dx[], size_t n);
ftc_status ftc_me_get_event_indicators(ftc_instance *inst, const char *function, double z[], size_t n);
/* The event update (discrete states, e.g. a latched flag); at an event and after initialization. */
ftc_status ftc_me_event_update(ftc_instance *inst);

#endif
