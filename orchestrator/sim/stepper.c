/* The orchestrator's fixed-step loop in C (orchestrator/sim/stepper.py compiles and loads it).
 *
 * ftc_steps runs steps k0 .. k1 - 1 of a run exactly as the master's generated Python function
 * does (orchestrator/sim/master.py, Master._compile): per step the exchange (the FMI get/set calls of
 * the components due at k, in schedule order), the finite test of the Reals read, the row of the
 * recorder's pending block when k is a multiple of the decimation, then the doSteps of the
 * components due. Every call is the same FMI call with the same arguments as from Python; the
 * time t = t0 + k h is computed with the same double operations (built with -ffp-contract=off).
 * It stops at the first call whose status is above fmi2Warning, or at the first step whose
 * Reals are not finite (that row not recorded), and says which.
 */
#include <math.h>
#include <stddef.h>
#include <string.h>

typedef int (*ftc_call4)(void *instance, const unsigned int *vr, size_t count, void *values);
typedef int (*ftc_do_step)(void *instance, double t, double h, int no_set_prior_state);

typedef struct {
    void *function;           /* fmi2Get/Set{Real,Integer,Boolean} or fmi2DoStep */
    void *instance;
    const unsigned int *vr;   /* value references (get/set) */
    size_t count;             /* how many (get/set) */
    void *values;             /* the values a get writes / a set passes */
    const long *gather;       /* a set of non-consecutive slots: their indexes in source; else NULL */
    const void *source;       /* the buffer gathered from */
    int is_real;              /* element type of values (and source): double, else int */
    int is_do_step;
    long rate;                /* the call is made when k % rate == 0 */
    double step;              /* doStep: the communication step size */
} ftc_op;

typedef struct {
    long n;      /* rows in the pending block */
    long k;      /* the step at which it stopped (what != 0), else -1 */
    int what;    /* 0: done; 1: operation `op` returned `status`; 2: Reals not finite at k */
    int op;
    int status;
} ftc_result;

#if defined(_WIN32)
#define FTC_EXPORT __declspec(dllexport)
#else
#define FTC_EXPORT __attribute__((visibility("default")))
#endif

static int run_op(const ftc_op *op, double t) {
    if (op->is_do_step)
        return ((ftc_do_step)op->function)(op->instance, t, op->step, 1);
    if (op->gather != NULL) {
        size_t i;
        if (op->is_real) {
            const double *from = (const double *)op->source;
            double *to = (double *)op->values;
            for (i = 0; i < op->count; i++) to[i] = from[op->gather[i]];
        } else {
            const int *from = (const int *)op->source;
            int *to = (int *)op->values;
            for (i = 0; i < op->count; i++) to[i] = from[op->gather[i]];
        }
    }
    return ((ftc_call4)op->function)(op->instance, op->vr, op->count, op->values);
}

FTC_EXPORT void ftc_steps(const ftc_op *exchange, int n_exchange, const ftc_op *advance, int n_advance,
                          long k0, long k1, double t0, double h,
                          const double *reals, long n_reals, int check_finite, long decimation,
                          double *times, double *real_rows, const int *ints, long n_ints, double *int_rows,
                          long n, ftc_result *result) {
    long k, i;
    int j, status;
    result->what = 0;
    result->k = -1;
    for (k = k0; k < k1; k++) {
        double t = t0 + (double)k * h;
        for (j = 0; j < n_exchange; j++) {
            const ftc_op *op = &exchange[j];
            if (op->rate != 1 && k % op->rate != 0) continue;
            status = run_op(op, t);
            if (status > 1) {
                result->what = 1; result->op = j; result->status = status; result->k = k; result->n = n;
                return;
            }
        }
        if (check_finite) {
            for (i = 0; i < n_reals; i++) {
                if (!isfinite(reals[i])) {
                    result->what = 2; result->k = k; result->n = n;
                    return;
                }
            }
        }
        if (decimation == 1 || k % decimation == 0) {
            times[n] = t;
            if (n_reals) memcpy(real_rows + n * n_reals, reals, (size_t)n_reals * sizeof(double));
            for (i = 0; i < n_ints; i++) int_rows[n * n_ints + i] = (double)ints[i];
            n++;
        }
        for (j = 0; j < n_advance; j++) {
            const ftc_op *op = &advance[j];
            if (op->rate != 1 && k % op->rate != 0) continue;
            status = run_op(op, t);
            if (status > 1) {
                result->what = 1; result->op = n_exchange + j; result->status = status; result->k = k;
                result->n = n;
                return;
            }
        }
    }
    result->n = n;
}
