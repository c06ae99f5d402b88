/* The mass-spring-damper  m x'' + c x' + k x = f  of the test suite's Model Exchange FMUs
 * (msd_me2.c: FMI 2.0 ME + CS, msd_me3.c: FMI 3.0 ME), written for the test suite (not built by ftc-fmu).
 *
 * The derivatives are computed with the operations, in the order, of the kernel of our CS plant
 * (ftc_fmu/plants/mass_spring_damper.py, kernel_advance): der(x) = v, der(v) = (f - c v - k x) / m.
 * A classical RK4 of these derivatives over `substeps` sub-steps with f held, done by the importer,
 * therefore gives the CS plant's states bit for bit.
 *
 * Two state events (event indicators):
 *   z[0] = x          each sign change counts one `crossings` (no effect on the states)
 *   z[1] = x - wall   x falling below `wall`: v := -e v (`bounces`; the continuous states change)
 * With the default wall = -1e300 the second never fires.
 * One time event: at t = kick_at (nextEventTime), v := v + kick (`kicks` counts it; default never).
 */
#ifndef MSD_MODEL_H
#define MSD_MODEL_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    double m, c, k, x0, v0, wall, e;   /* parameters: kg, N.s/m, N/m, m, m/s, m, 1 */
    double f;                          /* input: N */
    double x, v;                       /* continuous states: m, m/s */
    double time;                       /* s */
    int substeps;                      /* the CS interface's RK4 sub-steps per doStep (FMI 2.0 only) */
    int crossings, bounces;            /* discrete outputs */
    int above_zero, above_wall;        /* discrete states: the signs of z at the last event */
    double fail_at;                    /* s; test hook: the derivatives fail from time >= fail_at */
    double kick_at, kick;              /* s, m/s: the time event */
    int kicks;                         /* discrete output: time events handled */
    int locked;                        /* discrete (Boolean) input, Model Exchange only: der(x) = der(v) = 0 */
    int mode;                          /* MSD_INIT, MSD_EVENT, MSD_CONTINUOUS or MSD_STEP (co-simulation) */
} Msd;

/* The interface state: a discrete input may be set in initialization and event mode only (FMI 2.0
 * and 3.0 Model Exchange), and the test FMUs refuse it in continuous-time mode. */
enum { MSD_INIT = 0, MSD_EVENT = 1, MSD_CONTINUOUS = 2, MSD_STEP = 3 };

static void msd_defaults(Msd *s) {
    memset(s, 0, sizeof *s);
    s->m = 1.0; s->c = 0.4; s->k = 4.0; s->x0 = 1.0; s->v0 = 0.0; s->wall = -1e300; s->e = 0.8;
    s->substeps = 10; s->fail_at = 1e300; s->kick_at = 1e300; s->kick = 0.0;
}

/* Initialization: the states from x0, v0 and the discrete states from the signs of z. */
static void msd_initialize(Msd *s) {
    s->x = s->x0;
    s->v = s->v0;
    s->crossings = 0;
    s->bounces = 0;
    s->kicks = 0;
    s->above_zero = s->x > 0.0;
    s->above_wall = s->x - s->wall > 0.0;
}

/* der(v): the acceleration, exactly as the CS plant's kernel computes it. */
static double msd_acceleration(const Msd *s, double x, double v) {
    return (s->f - s->c * v - s->k * x) / s->m;
}

static void msd_event_indicators(const Msd *s, double z[2]) {
    z[0] = s->x;
    z[1] = s->x - s->wall;
}

/* One event iteration step at the current states; returns 1 if the continuous states changed. */
static int msd_update_discrete(Msd *s) {
    int changed = 0;
    int above_zero = s->x > 0.0;
    int above_wall = s->x - s->wall > 0.0;
    if (above_zero != s->above_zero) {
        s->crossings += 1;
        s->above_zero = above_zero;
    }
    if (!above_wall && s->above_wall) {
        s->v = -s->e * s->v;
        s->bounces += 1;
        changed = 1;
    }
    s->above_wall = above_wall;
    if (!s->kicks && s->time >= s->kick_at) {  /* the time event (also when reached late) */
        s->v += s->kick;
        s->kicks = 1;
        changed = 1;
    }
    return changed;
}

/* The next time event: 1 and its time while the kick is still to come. */
static int msd_next_event(const Msd *s, double *time) {
    *time = s->kick_at;
    return !s->kicks && s->kick_at < 1e299;
}

/* The CS interface's doStep: classical RK4, `substeps` sub-steps, f held (the CS plant's kernel). */
static inline void msd_rk4(Msd *s, double h) {
    double dt = h / s->substeps;
    double x = s->x, v = s->v;
    for (int j = 0; j < s->substeps; j++) {
        double a1 = (s->f - s->c * v - s->k * x) / s->m;
        double x2 = x + 0.5 * dt * v, v2 = v + 0.5 * dt * a1;
        double a2 = (s->f - s->c * v2 - s->k * x2) / s->m;
        double x3 = x + 0.5 * dt * v2, v3 = v + 0.5 * dt * a2;
        double a3 = (s->f - s->c * v3 - s->k * x3) / s->m;
        double x4 = x + dt * v3, v4 = v + dt * a3;
        double a4 = (s->f - s->c * v4 - s->k * x4) / s->m;
        double xn = x + dt / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4);
        double vn = v + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        x = xn;
        v = vn;
    }
    s->x = x;
    s->v = v;
}

/* Value references shared by both FMI versions. */
enum {
    VR_M = 0, VR_C = 1, VR_K = 2, VR_X0 = 3, VR_V0 = 4, VR_F = 5, VR_X = 6, VR_V = 7, VR_DER_X = 8,
    VR_DER_V = 9, VR_A = 10, VR_CROSSINGS = 11, VR_BOUNCES = 12, VR_WALL = 13, VR_E = 14,
    VR_SUBSTEPS = 15, VR_FAIL_AT = 16, VR_Z_ZERO = 17, VR_Z_WALL = 18, VR_TIME = 19, VR_KICK_AT = 20,
    VR_KICK = 21, VR_KICKS = 22, VR_LOCKED = 23
};

/* The Real (Float64) variable behind `vr`, or NULL; `writable` is set for parameters and inputs. */
static double *msd_real(Msd *s, unsigned vr, int *writable) {
    *writable = 1;
    switch (vr) {
        case VR_M: return &s->m;
        case VR_C: return &s->c;
        case VR_K: return &s->k;
        case VR_X0: return &s->x0;
        case VR_V0: return &s->v0;
        case VR_F: return &s->f;
        case VR_WALL: return &s->wall;
        case VR_E: return &s->e;
        case VR_FAIL_AT: return &s->fail_at;
        case VR_KICK_AT: return &s->kick_at;
        case VR_KICK: return &s->kick;
        case VR_X: *writable = 0; return &s->x;
        case VR_V: *writable = 0; return &s->v;
        default: *writable = 0; return NULL;
    }
}

/* Read a Real (Float64) variable: states, derivatives, outputs, parameters; returns 0 if unknown. */
static int msd_get_real(const Msd *s, unsigned vr, double *value) {
    int writable;
    double *p = msd_real((Msd*)s, vr, &writable);
    if (p) { *value = *p; return 1; }
    double z[2];
    msd_event_indicators(s, z);
    switch (vr) {
        case VR_DER_X: *value = s->v; return 1;
        case VR_DER_V: case VR_A: *value = msd_acceleration(s, s->x, s->v); return 1;
        case VR_Z_ZERO: *value = z[0]; return 1;
        case VR_Z_WALL: *value = z[1]; return 1;
        case VR_TIME: *value = s->time; return 1;
        default: return 0;
    }
}

#endif
