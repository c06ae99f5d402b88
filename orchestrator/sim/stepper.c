/* The orchestrator's fixed-step loop in C (orchestrator/sim/stepper.py compiles and loads it).
 *
 * ftc_steps runs steps k0 .. k1 - 1 of a run exactly as the master's generated Python function
 * does (orchestrator/sim/master.py, Master._compile): per step the exchange (the FMI get/set calls of
 * the components due at k, in schedule order), the finite test of the Reals read, the row of the
 * recorder's pending block when k is a multiple of the decimation, then the steps of the
 * components due. Every call is the same FMI call with the same arguments as from Python; the
 * time t = t0 + k h is computed with the same double operations (built with -ffp-contract=off).
 * It stops at the first call whose status is above Warning, or at the first step whose Reals are
 * not finite (that row not recorded), and says which.
 *
 * The calls (ftc_op.kind):
 *   FTC_CALL2      fmi2Get/Set{Real,Integer,Boolean}(instance, vr, count, values)
 *   FTC_CALL3      fmi3Get/Set<Type>(instance, vr, count, values, count); a group of a type the
 *                  master's buffers do not hold is staged: read into (or written from) `stage`, an
 *                  array of the FMU's own type, whose element m is slot positions[m] of `values`
 *                  (as component_fmi3.py's ndarray.put / take, with the same C conversions)
 *   FTC_DO_STEP2   fmi2DoStep(instance, t, step, fmi2True)
 *   FTC_DO_STEP3   fmi3DoStep(instance, t, step, true, ...): terminateSimulation = true makes the
 *                  status at least fmi3Discard (the master ends the run as "terminated")
 *   FTC_ME         a Model Exchange component's integration over [t, t + step] (ftc_me)
 */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

enum { FTC_CALL2 = 0, FTC_CALL3 = 1, FTC_DO_STEP2 = 2, FTC_DO_STEP3 = 3, FTC_ME = 4 };
/* the FMI 3.0 type of a staged group (FTC_CALL3 with a stage) */
enum { FTC_DIRECT = 0, FTC_FLOAT32, FTC_INT8, FTC_UINT8, FTC_INT16, FTC_UINT16, FTC_UINT32, FTC_INT64,
       FTC_UINT64, FTC_BOOLEAN, FTC_FLOAT64, FTC_INT32 };
/* the status of a staged get whose value does not fit the master's 32-bit integers (stepper.py) */
#define FTC_OUT_OF_RANGE 0x100

typedef int (*ftc_call4)(void *instance, const unsigned int *vr, size_t count, void *values);
typedef int (*ftc_call5)(void *instance, const unsigned int *vr, size_t count, void *values, size_t n_values);
typedef int (*ftc_do_step2)(void *instance, double t, double h, int no_set_prior_state);
typedef int (*ftc_do_step3)(void *instance, double t, double h, bool no_set_prior_state, bool *event_needed,
                            bool *terminate, bool *early_return, double *last_successful_time);

typedef struct {
    int kind;                 /* FTC_CALL2 ... FTC_ME */
    void *function;           /* the FMI function */
    void *instance;
    const unsigned int *vr;   /* value references (get/set) */
    size_t count;             /* how many (get/set) */
    void *values;             /* the values a get writes / a set passes (staged: the group's slots) */
    const long *gather;       /* a set of non-consecutive slots: their indexes in source; else NULL */
    size_t n_gather;          /* how many gathered */
    const void *source;       /* the buffer gathered from */
    int is_real;              /* element type of values (and source): double, else int */
    long rate;                /* the call is made when k % rate == 0 */
    double step;              /* doStep: the communication step size */
    int stage_type;           /* FTC_DIRECT, or the FMI 3.0 type of `stage` */
    int is_get;               /* staged: a get (else a set) */
    int check_range;          /* staged get of a 64-bit or unsigned 32-bit type: refuse what int cannot hold */
    void *stage;              /* staged: count values of the FMU's type */
    const long *positions;    /* staged: the slot in values of each staged value */
    bool *event_needed;       /* fmi3DoStep's output arguments */
    bool *terminate;
    bool *early_return;
    double *last_time;
    void *me;                 /* FTC_ME: the component's ftc_me */
} ftc_op;

typedef struct {
    long n;      /* rows in the pending block */
    long k;      /* the step at which it stopped (what != 0), else -1 */
    int what;    /* 0: done; 1: operation `op` returned `status`; 2: Reals not finite at k;
                    3: operation `op` (a Model Exchange step) is to be made by Python */
    int op;
    int status;
} ftc_result;

#if defined(_WIN32)
#define FTC_EXPORT __declspec(dllexport)
#else
#define FTC_EXPORT __attribute__((visibility("default")))
#endif

/* staged get: the FMU's values in stage -> slots positions[] of values (range-checked if asked) */
static int put_stage(const ftc_op *op) {
    size_t m;
    const long *at = op->positions;
    if (op->check_range) {
        for (m = 0; m < op->count; m++) {
            switch (op->stage_type) {
            case FTC_UINT32: if (((const uint32_t *)op->stage)[m] > INT32_MAX) return FTC_OUT_OF_RANGE; break;
            case FTC_UINT64: if (((const uint64_t *)op->stage)[m] > INT32_MAX) return FTC_OUT_OF_RANGE; break;
            case FTC_INT64: {
                int64_t v = ((const int64_t *)op->stage)[m];
                if (v < INT32_MIN || v > INT32_MAX) return FTC_OUT_OF_RANGE;
                break;
            }
            default: break;
            }
        }
    }
    if (op->is_real) {
        double *to = (double *)op->values;
        if (op->stage_type == FTC_FLOAT64)
            for (m = 0; m < op->count; m++) to[at[m]] = ((const double *)op->stage)[m];
        else
            for (m = 0; m < op->count; m++) to[at[m]] = (double)((const float *)op->stage)[m];
        return 0;
    }
    int *to = (int *)op->values;
    for (m = 0; m < op->count; m++) {
        switch (op->stage_type) {
        case FTC_INT32: to[at[m]] = ((const int32_t *)op->stage)[m]; break;
        case FTC_INT8: to[at[m]] = ((const int8_t *)op->stage)[m]; break;
        case FTC_UINT8: to[at[m]] = ((const uint8_t *)op->stage)[m]; break;
        case FTC_INT16: to[at[m]] = ((const int16_t *)op->stage)[m]; break;
        case FTC_UINT16: to[at[m]] = ((const uint16_t *)op->stage)[m]; break;
        case FTC_UINT32: to[at[m]] = (int)((const uint32_t *)op->stage)[m]; break;
        case FTC_INT64: to[at[m]] = (int)((const int64_t *)op->stage)[m]; break;
        case FTC_UINT64: to[at[m]] = (int)((const uint64_t *)op->stage)[m]; break;
        case FTC_BOOLEAN: to[at[m]] = ((const bool *)op->stage)[m] ? 1 : 0; break;
        default: break;
        }
    }
    return 0;
}

/* staged set: slots positions[] of values -> stage, converted as numpy's take(out=) casts */
static void take_stage(const ftc_op *op) {
    size_t m;
    const long *at = op->positions;
    if (op->is_real) {
        const double *from = (const double *)op->values;
        if (op->stage_type == FTC_FLOAT64)
            for (m = 0; m < op->count; m++) ((double *)op->stage)[m] = from[at[m]];
        else
            for (m = 0; m < op->count; m++) ((float *)op->stage)[m] = (float)from[at[m]];
        return;
    }
    const int *from = (const int *)op->values;
    for (m = 0; m < op->count; m++) {
        int v = from[at[m]];
        switch (op->stage_type) {
        case FTC_INT32: ((int32_t *)op->stage)[m] = (int32_t)v; break;
        case FTC_INT8: ((int8_t *)op->stage)[m] = (int8_t)v; break;
        case FTC_UINT8: ((uint8_t *)op->stage)[m] = (uint8_t)v; break;
        case FTC_INT16: ((int16_t *)op->stage)[m] = (int16_t)v; break;
        case FTC_UINT16: ((uint16_t *)op->stage)[m] = (uint16_t)v; break;
        case FTC_UINT32: ((uint32_t *)op->stage)[m] = (uint32_t)v; break;
        case FTC_INT64: ((int64_t *)op->stage)[m] = (int64_t)v; break;
        case FTC_UINT64: ((uint64_t *)op->stage)[m] = (uint64_t)(int64_t)v; break;
        case FTC_BOOLEAN: ((bool *)op->stage)[m] = v != 0; break;
        default: break;
        }
    }
}

static int me_step(void *me, double t, double h, int *needs_python);

static int run_op(const ftc_op *op, double t, int *needs_python) {
    int status;
    switch (op->kind) {
    case FTC_DO_STEP2:
        return ((ftc_do_step2)op->function)(op->instance, t, op->step, 1);
    case FTC_DO_STEP3:
        status = ((ftc_do_step3)op->function)(op->instance, t, op->step, true, op->event_needed, op->terminate,
                                              op->early_return, op->last_time);
        if (*op->terminate && status < 2) status = 2;
        return status;
    case FTC_ME:
        return me_step(op->me, t, op->step, needs_python);
    default:
        break;
    }
    if (op->gather != NULL) {
        size_t i;
        if (op->is_real) {
            const double *from = (const double *)op->source;
            double *to = (double *)op->values;
            for (i = 0; i < op->n_gather; i++) to[i] = from[op->gather[i]];
        } else {
            const int *from = (const int *)op->source;
            int *to = (int *)op->values;
            for (i = 0; i < op->n_gather; i++) to[i] = from[op->gather[i]];
        }
    }
    if (op->kind == FTC_CALL2)
        return ((ftc_call4)op->function)(op->instance, op->vr, op->count, op->values);
    if (op->stage_type == FTC_DIRECT)
        return ((ftc_call5)op->function)(op->instance, op->vr, op->count, op->values, op->count);
    if (op->is_get) {
        status = ((ftc_call5)op->function)(op->instance, op->vr, op->count, op->stage, op->count);
        if (status > 1) return status;
        return put_stage(op);
    }
    take_stage(op);
    return ((ftc_call5)op->function)(op->instance, op->vr, op->count, op->stage, op->count);
}

/* A Model Exchange component (orchestrator/fmu/model_exchange.py, MeState): its FMU's functions and
 * buffers, its solver and where its integration stands. Each function below is the Python
 * method of model_exchange.py it names, with the same FMI calls in the same order. */
typedef struct {
    void *instance;
    void *set_time, *set_x, *get_dx, *get_z, *completed, *get_x, *get_nominals;
    void *enter_event_mode, *enter_continuous_time_mode, *update_discrete_states;
    int fmi_major;            /* 2: fmi2Boolean (int) arguments, fmi2EventInfo; 3: bool arguments */
    int needs_completed;      /* call completedIntegratorStep after each (sub-)step */
    int solver;               /* FTC_RK4 or FTC_CVODE */
    int python_steps;         /* 1: each step is Python's (CVode with inputs it cannot read here) */
    int event_points;         /* discrete inputs: each step starts and ends in event mode */
    long nx, nz;
    double *x, *dx, *z;       /* the component's buffers of states, derivatives, event indicators */
    double *scratch;          /* 5 nx + nz doubles */
    long substeps;            /* RK4 sub-steps per communication step */
    double time;              /* where the integration stands (s) */
    int next_event_defined;
    double next_event_time;   /* the FMU's next time event (s), if defined */
    int terminate_requested;
    int failed_call;          /* a call that failed (FTC_ME_...), else 0; Python logs it */
    int failed_status;
    double failed_time;
    long failed_input;
    /* CVode (SUNDIALS, the library FMPy ships; set up by model_exchange.py as FMPy's CVodeSolver) */
    void *cvode_mem;
    void *cvode, *cvode_reinit, *cvode_root_info;   /* CVode, CVodeReInit, CVodeGetRootInfo */
    void *y;                  /* the N_Vector CVode returns its states in */
    double *y_data, *abstol_data;
    double reltol;
    int discrete;             /* no continuous states: one dummy state of derivative 0 (as FMPy) */
    int stale;                /* re-initialize CVode at the next step */
    long n_inputs;            /* the inputs: a change at a communication point re-initializes CVode */
    const unsigned int *input_vr;
    void *const *input_get;   /* each input's getter (fmi2GetReal, fmi3GetBoolean, ...) */
    const int *input_type;    /* FTC_INPUT_FLOAT64, _INT32 (also fmi2Boolean), _BOOL (fmi3Boolean) */
    double *inputs, *last_inputs;
    int *roots;
    int error_code;           /* CVode's error handler: what it said last */
    char error_function[128], error_file[256], error_message[512];
} ftc_me;

enum { FTC_RK4 = 0, FTC_CVODE = 1 };
enum { FTC_INPUT_FLOAT64 = 0, FTC_INPUT_INT32 = 1, FTC_INPUT_BOOL = 2 };
/* failed_call: a call checked as model_exchange.py's _check checks it ("<solver>: <call> returned ..."),
 * CVode's own failure, the event iteration's end, or (>= 100) a call FMPy makes there, which raises
 * FMICallException ("fmi2<Call> failed with status ...") */
enum { FTC_ME_SET_TIME = 1, FTC_ME_SET_X, FTC_ME_GET_DX, FTC_ME_COMPLETED, FTC_ME_GET_Z, FTC_ME_CVODE,
       FTC_ME_GET_X, FTC_ME_ITERATIONS = 10,
       FTC_FMPY_GET_X = 100, FTC_FMPY_SET_X, FTC_FMPY_GET_NOMINALS, FTC_FMPY_ENTER_EVENT_MODE,
       FTC_FMPY_ENTER_CONTINUOUS_TIME_MODE, FTC_FMPY_UPDATE_DISCRETE_STATES, FTC_FMPY_GET_INPUT };

typedef int (*ftc_set_time)(void *instance, double time);
typedef int (*ftc_vector)(void *instance, double *values, size_t count);
typedef int (*ftc_instance_call)(void *instance);
typedef int (*ftc_completed2)(void *instance, int no_set_prior_state, int *enter_event_mode, int *terminate);
typedef int (*ftc_completed3)(void *instance, bool no_set_prior_state, bool *enter_event_mode, bool *terminate);
typedef struct {
    int new_discrete_states_needed, terminate_simulation, nominals_changed, values_changed, next_event_time_defined;
    double next_event_time;
} ftc_event_info2;            /* fmi2EventInfo */
typedef int (*ftc_new_discrete_states2)(void *instance, ftc_event_info2 *info);
typedef int (*ftc_update_discrete_states3)(void *instance, bool *needed, bool *terminate, bool *nominals_changed,
                                           bool *values_changed, bool *next_time_defined, double *next_time);

/* a failed call of the integration: remembered for Python's log line; the step's status is Error */
static int me_failed(ftc_me *me, int call, int status, double time) {
    me->failed_call = call;
    me->failed_status = status;
    me->failed_time = time;
    return 3;
}

/* _event_iteration: newDiscreteStates / updateDiscreteStates until no update is needed; the next
 * time event; *changed: the FMU changed its continuous states (or their nominals) */
static int me_event_iteration(ftc_me *me, int *changed) {
    int iteration, status;
    me->next_event_defined = 0;
    me->next_event_time = 0.0;
    *changed = 0;
    for (iteration = 0; iteration < 1000; iteration++) {
        int needed, terminate, nominals, values, defined;
        double next_time;
        if (me->fmi_major == 2) {
            ftc_event_info2 info = {0, 0, 0, 0, 0, 0.0};
            status = ((ftc_new_discrete_states2)me->update_discrete_states)(me->instance, &info);
            needed = info.new_discrete_states_needed != 0; terminate = info.terminate_simulation != 0;
            nominals = info.nominals_changed != 0; values = info.values_changed != 0;
            defined = info.next_event_time_defined != 0; next_time = info.next_event_time;
        } else {
            bool needed3 = false, terminate3 = false, nominals3 = false, values3 = false, defined3 = false;
            next_time = 0.0;
            status = ((ftc_update_discrete_states3)me->update_discrete_states)(
                me->instance, &needed3, &terminate3, &nominals3, &values3, &defined3, &next_time);
            needed = needed3; terminate = terminate3; nominals = nominals3; values = values3; defined = defined3;
        }
        if (status > 1) return me_failed(me, FTC_FMPY_UPDATE_DISCRETE_STATES, status, me->time);
        *changed = *changed || nominals || values;
        if (terminate) {
            me->terminate_requested = 1;
            return 0;
        }
        me->next_event_defined = defined;
        me->next_event_time = defined ? next_time : 0.0;
        if (!needed) return 0;
    }
    return me_failed(me, FTC_ME_ITERATIONS, 3, me->time);
}

/* back to continuous-time mode with the FMU's states and event indicators */
static int me_continuous_time_mode(ftc_me *me) {
    int status = ((ftc_instance_call)me->enter_continuous_time_mode)(me->instance);
    if (status > 1) return me_failed(me, FTC_FMPY_ENTER_CONTINUOUS_TIME_MODE, status, me->time);
    status = ((ftc_vector)me->get_x)(me->instance, me->x, (size_t)me->nx);
    if (status > 1) return me_failed(me, FTC_ME_GET_X, status, me->time);
    if (me->nz) {
        status = ((ftc_vector)me->get_z)(me->instance, me->z, (size_t)me->nz);
        if (status > 1) return me_failed(me, FTC_ME_GET_Z, status, me->time);
    }
    return 0;
}

static int me_enter_event_mode(ftc_me *me) {
    int status = ((ftc_instance_call)me->enter_event_mode)(me->instance);
    return status > 1 ? me_failed(me, FTC_FMPY_ENTER_EVENT_MODE, status, me->time) : 0;
}

/* _handle_event */
static int me_handle_event(ftc_me *me) {
    int status, changed;
    if ((status = me_enter_event_mode(me)) != 0) return status;
    if ((status = me_event_iteration(me, &changed)) != 0) return status;
    if (me->terminate_requested) return 0;
    return me_continuous_time_mode(me);
}

/* the derivatives at (time, me->x) into me->dx, as _rk4's f */
static int me_derivatives(ftc_me *me, double time) {
    int status = ((ftc_set_time)me->set_time)(me->instance, time);
    if (status > 1) return me_failed(me, FTC_ME_SET_TIME, status, time);
    status = ((ftc_vector)me->set_x)(me->instance, me->x, (size_t)me->nx);
    if (status > 1) return me_failed(me, FTC_ME_SET_X, status, time);
    status = ((ftc_vector)me->get_dx)(me->instance, me->dx, (size_t)me->nx);
    if (status > 1) return me_failed(me, FTC_ME_GET_DX, status, time);
    return 0;
}

/* _after_step at the end of a (sub-)step at `time` (root: CVode located a state event there):
 * 0 (no event), 1 (an event, handled), 2 (the FMU asks to terminate), 3 (a call failed) */
static int me_after_step(ftc_me *me, double time, int root) {
    int step_event = 0, state_event = 0, time_event, status;
    long i;
    if (me->needs_completed) {
        int enter, stop;
        if (me->fmi_major == 2) {
            status = ((ftc_completed2)me->completed)(me->instance, 1, &enter, &stop);
        } else {
            bool enter3 = false, stop3 = false;
            status = ((ftc_completed3)me->completed)(me->instance, true, &enter3, &stop3);
            enter = enter3; stop = stop3;
        }
        if (status > 1) return me_failed(me, FTC_ME_COMPLETED, status, me->time);
        if (stop) {
            me->terminate_requested = 1;
            return 2;
        }
        step_event = enter != 0;
    }
    if (me->nz) {
        double *before = me->scratch + 5 * me->nx;
        memcpy(before, me->z, (size_t)me->nz * sizeof(double));
        status = ((ftc_vector)me->get_z)(me->instance, me->z, (size_t)me->nz);
        if (status > 1) return me_failed(me, FTC_ME_GET_Z, status, me->time);
        state_event = root;
        for (i = 0; i < me->nz && !state_event; i++)
            if ((before[i] > 0) != (me->z[i] > 0)) state_event = 1;
    }
    time_event = me->next_event_defined &&
                 time >= me->next_event_time - 1e-12 * (fabs(time) > 1.0 ? fabs(time) : 1.0);
    if (!(step_event || state_event || time_event)) return 0;
    if ((status = me_handle_event(me)) != 0) return status;
    return me->terminate_requested ? 2 : 1;
}

/* _rk4: RK4 over the component's sub-steps, the operations in _rk4's order (so the same doubles) */
static int me_rk4(ftc_me *me, double t, double h) {
    long n = me->nx, substeps = me->substeps, j, i;
    double dt = h / (double)substeps, half = 0.5 * dt, sixth = dt / 6.0;
    double *x = me->scratch, *k1 = x + n, *k2 = k1 + n, *k3 = k2 + n, *k4 = k3 + n;
    int status;
    memcpy(x, me->x, (size_t)n * sizeof(double));
    for (j = 0; j < substeps; j++) {
        double tj = t + (double)j * dt, end;
        memcpy(me->x, x, (size_t)n * sizeof(double));
        if ((status = me_derivatives(me, tj)) != 0) return status;
        memcpy(k1, me->dx, (size_t)n * sizeof(double));
        for (i = 0; i < n; i++) me->x[i] = x[i] + half * k1[i];
        if ((status = me_derivatives(me, tj + half)) != 0) return status;
        memcpy(k2, me->dx, (size_t)n * sizeof(double));
        for (i = 0; i < n; i++) me->x[i] = x[i] + half * k2[i];
        if ((status = me_derivatives(me, tj + half)) != 0) return status;
        memcpy(k3, me->dx, (size_t)n * sizeof(double));
        for (i = 0; i < n; i++) me->x[i] = x[i] + dt * k3[i];
        if ((status = me_derivatives(me, tj + dt)) != 0) return status;
        memcpy(k4, me->dx, (size_t)n * sizeof(double));
        for (i = 0; i < n; i++) x[i] = x[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        end = j == substeps - 1 ? t + h : tj + dt;
        me->time = end;
        status = ((ftc_set_time)me->set_time)(me->instance, end);
        if (status > 1) return me_failed(me, FTC_ME_SET_TIME, status, end);
        memcpy(me->x, x, (size_t)n * sizeof(double));
        status = ((ftc_vector)me->set_x)(me->instance, me->x, (size_t)n);
        if (status > 1) return me_failed(me, FTC_ME_SET_X, status, end);
        status = me_after_step(me, end, 0);
        if (status > 1) return status;
        if (status == 1) memcpy(x, me->x, (size_t)n * sizeof(double));  /* an event may have changed them */
    }
    return 0;
}

/* ---------------------------------------------------------------- CVode */
typedef int (*ftc_cvode_fn)(void *mem, double tout, void *yout, double *tret, int itask);
typedef int (*ftc_cvode_reinit_fn)(void *mem, double t0, void *y0);
typedef int (*ftc_cvode_root_info_fn)(void *mem, int *roots_found);
typedef int (*ftc_get_double2)(void *instance, const unsigned int *vr, size_t count, double *values);
typedef int (*ftc_get_double3)(void *instance, const unsigned int *vr, size_t count, double *values, size_t n);
typedef int (*ftc_get_int2)(void *instance, const unsigned int *vr, size_t count, int *values);
typedef int (*ftc_get_int3)(void *instance, const unsigned int *vr, size_t count, int *values, size_t n);
typedef int (*ftc_get_bool3)(void *instance, const unsigned int *vr, size_t count, bool *values, size_t n);
#define FTC_CV_NORMAL 1

/* the data of a serial N_Vector (NV_DATA_S of nvector_serial.h, as FMPy reads it) */
typedef struct { int64_t length; int own_data; double *data; } ftc_serial_content;
static double *nv_data(void *vector) { return ((ftc_serial_content *)(*(void **)vector))->data; }

/* CVode's right-hand side and root functions, as FMPy's CVodeSolver.f and .g: an FMI call that fails
 * raises FMPy's FMICallException there, which ends the callback (ctypes then returns -1 to CVode,
 * an unrecoverable failure); so here */
FTC_EXPORT int ftc_cvode_rhs(double t, void *y, void *ydot, void *user_data) {
    ftc_me *me = (ftc_me *)user_data;
    if (((ftc_set_time)me->set_time)(me->instance, t) > 1) return -1;
    if (me->discrete) {
        nv_data(ydot)[0] = 0.0;
        return 0;
    }
    if (((ftc_vector)me->set_x)(me->instance, nv_data(y), (size_t)me->nx) > 1) return -1;
    if (((ftc_vector)me->get_dx)(me->instance, nv_data(ydot), (size_t)me->nx) > 1) return -1;
    return 0;
}

FTC_EXPORT int ftc_cvode_root(double t, void *y, double *gout, void *user_data) {
    ftc_me *me = (ftc_me *)user_data;
    if (((ftc_set_time)me->set_time)(me->instance, t) > 1) return -1;
    if (!me->discrete && ((ftc_vector)me->set_x)(me->instance, nv_data(y), (size_t)me->nx) > 1) return -1;
    if (((ftc_vector)me->get_z)(me->instance, gout, (size_t)me->nz) > 1) return -1;
    return 0;
}

static void copy_text(char *to, size_t size, const char *from) {
    if (from == NULL) from = "";
    strncpy(to, from, size - 1);
    to[size - 1] = '\0';
}

FTC_EXPORT void ftc_cvode_error(int line, const char *function, const char *file, const char *message, int code,
                                void *user_data, void *context) {
    ftc_me *me = (ftc_me *)user_data;
    (void)line; (void)context;
    me->error_code = code;
    copy_text(me->error_function, sizeof me->error_function, function);
    copy_text(me->error_file, sizeof me->error_file, file);
    copy_text(me->error_message, sizeof me->error_message, message);
}

/* CVodeSolver.reset: the FMU's states and nominals (abstol = nominal x reltol), CVodeReInit */
static int cvode_reset(ftc_me *me, double time) {
    int status;
    long i;
    if (!me->discrete) {
        status = ((ftc_vector)me->get_x)(me->instance, me->y_data, (size_t)me->nx);
        if (status > 1) return me_failed(me, FTC_FMPY_GET_X, status, time);
        status = ((ftc_vector)me->get_nominals)(me->instance, me->abstol_data, (size_t)me->nx);
        if (status > 1) return me_failed(me, FTC_FMPY_GET_NOMINALS, status, time);
        for (i = 0; i < me->nx; i++) me->abstol_data[i] *= me->reltol;
    }
    ((ftc_cvode_reinit_fn)me->cvode_reinit)(me->cvode_mem, time, me->y);
    return 0;
}

/* the inputs, one call each (as _cvode_step's get_value) */
static int read_inputs(ftc_me *me, double *values) {
    long i;
    int status;
    for (i = 0; i < me->n_inputs; i++) {
        const unsigned int *vr = &me->input_vr[i];
        void *get = me->input_get[i];
        if (me->input_type[i] == FTC_INPUT_FLOAT64) {
            status = me->fmi_major == 2 ? ((ftc_get_double2)get)(me->instance, vr, 1, &values[i])
                                        : ((ftc_get_double3)get)(me->instance, vr, 1, &values[i], 1);
        } else if (me->input_type[i] == FTC_INPUT_INT32) {
            int value = 0;
            status = me->fmi_major == 2 ? ((ftc_get_int2)get)(me->instance, vr, 1, &value)
                                        : ((ftc_get_int3)get)(me->instance, vr, 1, &value, 1);
            values[i] = (double)value;
        } else {
            bool value = false;
            status = ((ftc_get_bool3)get)(me->instance, vr, 1, &value, 1);
            values[i] = value ? 1.0 : 0.0;
        }
        if (status > 1) {
            me->failed_input = i;
            return me_failed(me, FTC_FMPY_GET_INPUT, status, me->time);
        }
    }
    return 0;
}

/* math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-15), as CPython computes it */
static int close_to(double a, double b) {
    double difference;
    if (a == b) return 1;
    if (isinf(a) || isinf(b)) return 0;
    difference = fabs(b - a);
    return difference <= fabs(1e-12 * b) || difference <= fabs(1e-12 * a) || difference <= 1e-15;
}

/* _cvode_step */
static int me_cvode(ftc_me *me, double t, double h) {
    double end = t + h, time = t;
    int status, changed = 0;
    long i;
    if ((status = read_inputs(me, me->inputs)) != 0) return status;
    for (i = 0; i < me->n_inputs; i++)
        if (me->inputs[i] != me->last_inputs[i]) changed = 1;
    if (me->stale || changed) {
        if ((status = cvode_reset(me, t)) != 0) return status;
        memcpy(me->last_inputs, me->inputs, (size_t)me->n_inputs * sizeof(double));
        me->stale = 0;
    }
    while (time < end && !close_to(time, end)) {
        double target = end, reached = 0.0;
        int flag;
        if (me->next_event_defined && time < me->next_event_time && me->next_event_time < end)
            target = me->next_event_time;
        if (!me->discrete) {  /* CVodeSolver.step */
            status = ((ftc_vector)me->get_x)(me->instance, me->y_data, (size_t)me->nx);
            if (status > 1) return me_failed(me, FTC_FMPY_GET_X, status, time);
        }
        flag = ((ftc_cvode_fn)me->cvode)(me->cvode_mem, target, me->y, &reached, FTC_CV_NORMAL);
        if (!me->discrete) {
            status = ((ftc_vector)me->set_x)(me->instance, me->y_data, (size_t)me->nx);
            if (status > 1) return me_failed(me, FTC_FMPY_SET_X, status, time);
        }
        if (flag == 2) {  /* CV_ROOT_RETURN */
            ((ftc_cvode_root_info_fn)me->cvode_root_info)(me->cvode_mem, me->roots);
        } else if (flag < 0) {
            return me_failed(me, FTC_ME_CVODE, flag, time);
        }
        time = close_to(reached, end) ? end : (end < reached ? end : reached);
        me->time = time;
        status = ((ftc_set_time)me->set_time)(me->instance, time);
        if (status > 1) return me_failed(me, FTC_ME_SET_TIME, status, time);
        status = me_after_step(me, time, flag > 0);
        if (status > 1) return status;
        if (status == 1) {  /* an event: CVode starts afresh there */
            if ((status = cvode_reset(me, time)) != 0) return status;
            if ((status = read_inputs(me, me->last_inputs)) != 0) return status;
        }
    }
    return 0;
}

/* _cvode_step, for Python: a step of this run's CVode that Python makes (the rest of a step after
 * another component asked to end the run) is made by it too, so it goes on with its history */
FTC_EXPORT int ftc_me_cvode_step(ftc_me *me, double t, double h) {
    me->failed_call = 0;
    return me_cvode(me, t, h);
}

/* _integrate: the step (t, h) of the component */
static int me_step(void *state, double t, double h, int *needs_python) {
    ftc_me *me = (ftc_me *)state;
    int status;
    me->failed_call = 0;
    if (me->python_steps) {
        *needs_python = 1;
        return 0;
    }
    if (me->event_points) {  /* the inputs set at t (discrete ones in event mode) take effect */
        int changed;
        if ((status = me_event_iteration(me, &changed)) != 0) return status;
        if (me->terminate_requested) return 2;
        if ((status = me_continuous_time_mode(me)) != 0) return status;
        if (changed) me->stale = 1;
    }
    status = me->solver == FTC_CVODE ? me_cvode(me, t, h) : me_rk4(me, t, h);
    if (status > 2) return status;
    if (me->terminate_requested) return 2;
    if (me->event_points && (status = me_enter_event_mode(me)) != 0) return status;  /* for the next inputs */
    return 0;
}

/* Steps k0 .. k1 - 1; with resume >= 0, step k0 starts at its advance operation `resume` (after
 * Python made operation resume - 1 of that step: its exchange and row are done). */
FTC_EXPORT void ftc_steps(const ftc_op *exchange, int n_exchange, const ftc_op *advance, int n_advance,
                          long k0, long k1, double t0, double h,
                          const double *reals, long n_reals, int check_finite, long decimation,
                          double *times, double *real_rows, const int *ints, long n_ints, double *int_rows,
                          long n, int resume, ftc_result *result) {
    long k, i;
    int j, status, first;
    result->what = 0;
    result->k = -1;
    for (k = k0; k < k1; k++) {
        double t = t0 + (double)k * h;
        first = 0;
        if (resume >= 0 && k == k0) {
            first = resume;
        } else {
            for (j = 0; j < n_exchange; j++) {
                const ftc_op *op = &exchange[j];
                if (op->rate != 1 && k % op->rate != 0) continue;
                status = run_op(op, t, NULL);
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
        }
        for (j = first; j < n_advance; j++) {
            const ftc_op *op = &advance[j];
            int needs_python = 0;
            if (op->rate != 1 && k % op->rate != 0) continue;
            status = run_op(op, t, &needs_python);
            if (needs_python || status > 1) {
                result->what = needs_python ? 3 : 1; result->op = n_exchange + j; result->status = status;
                result->k = k; result->n = n;
                return;
            }
        }
    }
    result->n = n;
}

/* The sizes of the structures, which stepper.py compares with its ctypes mirrors before any use. */
FTC_EXPORT size_t ftc_struct_size(int which) {
    switch (which) {
    case 0: return sizeof(ftc_op);
    case 1: return sizeof(ftc_result);
    case 2: return sizeof(ftc_me);
    default: return 0;
    }
}
