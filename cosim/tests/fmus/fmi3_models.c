/*
 * FMI 3.0 test FMUs with known answers, one C source for every model
 * (chosen with -DMODEL_...), built by the tests (cosim/tests/support/
 * fmi3_fmus.rs, tests/python/fmi3_fmus.py) with the descriptions in
 * cosim/tests/fmus/fmi3/. The C types are declared here from the standard
 * (fmi3PlatformTypes.h, fmi3FunctionTypes.h): no header is needed.
 *
 * The framework is table-driven: every variable (value reference, type,
 * causality, size) is a row of VARS; the typed get/set functions check the
 * type, the number of values (arrays: every element) and the state the
 * instance is in (a strict FMI 3.0 state machine: a call out of order is
 * fmi3Error with a message), then copy values. Co-Simulation steps use
 * each model's exact solution (so a master's result can be compared to
 * the analytic one to round-off); Model Exchange gives the equations.
 *
 *   MODEL_DECAY      x' = -k x, x(0) = x0 (CS: x(t+h) = x exp(-k h)).
 *   MODEL_OSCILLATOR x'' = -w^2 x + u (input u held over a step).
 *   MODEL_BALL       h' = v, v' = -g; at h = 0 (event indicator z = h):
 *                    v := -e v (rests once the rebound is below v_min).
 *   MODEL_STAIR      counter = 1, +1 at t = 1, 2, ... (time events); asks
 *                    to stop (terminateSimulation) when it reaches 10, at
 *                    t = 9, like the Reference-FMUs' Stair.
 *   MODEL_ARRAYS     structural parameter n (UInt64, 3): x[n]' = -k[n] x,
 *                    y[n] = x + u (input u[n]), total = sum(y); a fixed
 *                    2x2 parameter M and Mu = M (u[1], u[2]).
 *   MODEL_TYPES      every type T of FMI 3.0: input u_T, parameter p_T,
 *                    outputs y_T = u_T (direct feedthrough), q_T = p_T.
 *   MODEL_STUB       the hardening stub: input u, outputs y = 0.5 - u
 *                    (feedthrough), z = 2 y, count (Int32, the number of
 *                    steps); BAD selects one misbehaviour from step FAIL_AT:
 *                    1 fmi3Discard from doStep (no terminateSimulation),
 *                    2 calls out of order (ExitInitializationMode leaves the
 *                    instance in InitializationMode, so doStep is refused),
 *                    3 fmi3Error from doStep, 4 y NaN, 5 y +inf, 6 doStep
 *                    hangs, 7 SIGSEGV, 8 abort, 9 z (not y) NaN.
 *
 * OMIT_DO_STEP, OMIT_GET_FLOAT64 leave one function out (missing symbols);
 * TOKEN overrides the instantiation token the binary checks.
 */
#include <math.h>
#include <signal.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* ---------------------------------------------------- FMI 3.0 C types */
typedef int fmi3Status; /* fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal */
#define fmi3OK 0
#define fmi3Warning 1
#define fmi3Discard 2
#define fmi3Error 3
#define fmi3Fatal 4
typedef void (*fmi3LogMessageCallback)(void *env, fmi3Status status, const char *category, const char *message);
typedef void (*fmi3IntermediateUpdateCallback)(void *, double, bool, bool, bool, bool, bool *, double *);
#define EXPORT __attribute__((visibility("default")))

enum { T_F32, T_F64, T_I8, T_U8, T_I16, T_U16, T_I32, T_U32, T_I64, T_U64, T_BOOL, T_STR, T_BIN, T_ENUM };
enum { C_PARAM, C_STRUCT, C_INPUT, C_OUTPUT, C_LOCAL, C_INDEP };
enum { S_INSTANTIATED, S_CONFIGURATION, S_INIT, S_STEP, S_EVENT, S_CT, S_TERMINATED };
static const char *STATE_NAMES[] = {"Instantiated", "ConfigurationMode", "InitializationMode", "StepMode",
                                    "EventMode", "ContinuousTimeMode", "Terminated"};

#define MAXN 8
typedef union {
    double f64;
    float f32;
    int64_t i;
    uint64_t u;
    bool b;
} scalar_t;

/* One variable: value reference, type, causality; its size: `fixed`, or
 * the value of the variable `size_vr` (a structural parameter) when
 * size_vr != 0. */
typedef struct {
    unsigned vr;
    int type;
    int causality;
    unsigned size_vr;
    size_t fixed;
} var_t;

#define NVMAX 64
typedef struct {
    double time;
    int state;
    bool me;
    int steps;
    scalar_t v[NVMAX][MAXN];
    char s[NVMAX][MAXN][64];
    uint8_t bin[NVMAX][MAXN][32];
    size_t binlen[NVMAX][MAXN];
    double next_event;
    bool next_event_defined;
    bool terminate;
    fmi3Status refuse; /* the stub's deliberate doStep status, if not OK */
    char name[64];
    void *env;
    fmi3LogMessageCallback log;
} inst_t;

static void logf_(inst_t *c, fmi3Status status, const char *fmt, ...) __attribute__((format(printf, 3, 4)));

#include <stdarg.h>
static void logf_(inst_t *c, fmi3Status status, const char *fmt, ...) {
    char buf[512];
    va_list args;
    va_start(args, fmt);
    vsnprintf(buf, sizeof buf, fmt, args);
    va_end(args);
    if (c && c->log) c->log(c->env, status, status >= fmi3Error ? "logStatusError" : "logEvents", buf);
}

/* ------------------------------------------------------------------ models */
#define V(vr) (c->v[index_of(vr)])
static int index_of(unsigned vr);

#if defined(MODEL_DECAY)
#define TOKEN_DEFAULT "{fmi3-decay}"
/* 0 time, 1 x, 2 der(x), 3 k, 4 x0 */
static const var_t VARS[] = {{0, T_F64, C_INDEP, 0, 1}, {1, T_F64, C_OUTPUT, 0, 1}, {2, T_F64, C_LOCAL, 0, 1},
                             {3, T_F64, C_PARAM, 0, 1}, {4, T_F64, C_PARAM, 0, 1}};
static const unsigned STATES[] = {1}, DERIVATIVES[] = {2};
#define NSTATEVARS 1
#define NEVENTVARS 0
static const unsigned EVENTS[] = {0};
static void model_start(inst_t *c) { V(3)[0].f64 = 1.0; V(4)[0].f64 = 1.0; }
static void model_initialize(inst_t *c) { V(1)[0].f64 = V(4)[0].f64; }
static void model_derivatives(inst_t *c) { V(2)[0].f64 = -V(3)[0].f64 * V(1)[0].f64; }
static void model_outputs(inst_t *c) { (void)c; }
static void model_indicators(inst_t *c) { (void)c; }
static void model_event(inst_t *c) { (void)c; }
static bool model_step(inst_t *c, double t, double h, double *last) {
    (void)t; (void)last;
    V(1)[0].f64 *= exp(-V(3)[0].f64 * h);
    return false;
}

#elif defined(MODEL_OSCILLATOR)
#define TOKEN_DEFAULT "{fmi3-oscillator}"
/* 0 time, 1 x, 2 v, 3 der(x), 4 der(v), 5 w, 6 u, 7 x0, 8 v0 */
static const var_t VARS[] = {{0, T_F64, C_INDEP, 0, 1}, {1, T_F64, C_OUTPUT, 0, 1}, {2, T_F64, C_OUTPUT, 0, 1},
                             {3, T_F64, C_LOCAL, 0, 1}, {4, T_F64, C_LOCAL, 0, 1}, {5, T_F64, C_PARAM, 0, 1},
                             {6, T_F64, C_INPUT, 0, 1}, {7, T_F64, C_PARAM, 0, 1}, {8, T_F64, C_PARAM, 0, 1}};
static const unsigned STATES[] = {1, 2}, DERIVATIVES[] = {3, 4};
#define NSTATEVARS 2
#define NEVENTVARS 0
static const unsigned EVENTS[] = {0};
static void model_start(inst_t *c) { V(5)[0].f64 = 3.0; V(7)[0].f64 = 1.0; }
static void model_initialize(inst_t *c) { V(1)[0].f64 = V(7)[0].f64; V(2)[0].f64 = V(8)[0].f64; }
static void model_derivatives(inst_t *c) {
    double w = V(5)[0].f64;
    V(3)[0].f64 = V(2)[0].f64;
    V(4)[0].f64 = -w * w * V(1)[0].f64 + V(6)[0].f64;
}
static void model_outputs(inst_t *c) { (void)c; }
static void model_indicators(inst_t *c) { (void)c; }
static void model_event(inst_t *c) { (void)c; }
static bool model_step(inst_t *c, double t, double h, double *last) {
    /* exact: x = u/w^2 + (x - u/w^2) cos(w h) + v/w sin(w h) */
    (void)t; (void)last;
    double w = V(5)[0].f64, u = V(6)[0].f64, xs = u / (w * w);
    double x = V(1)[0].f64 - xs, v = V(2)[0].f64;
    V(1)[0].f64 = xs + x * cos(w * h) + v / w * sin(w * h);
    V(2)[0].f64 = -x * w * sin(w * h) + v * cos(w * h);
    return false;
}

#elif defined(MODEL_BALL)
#define TOKEN_DEFAULT "{fmi3-ball}"
/* 0 time, 1 h, 2 v, 3 der(h), 4 der(v), 5 g, 6 e, 7 h0, 8 bounces (Int32), 9 z, 10 v_min */
static const var_t VARS[] = {{0, T_F64, C_INDEP, 0, 1}, {1, T_F64, C_OUTPUT, 0, 1}, {2, T_F64, C_OUTPUT, 0, 1},
                             {3, T_F64, C_LOCAL, 0, 1}, {4, T_F64, C_LOCAL, 0, 1}, {5, T_F64, C_PARAM, 0, 1},
                             {6, T_F64, C_PARAM, 0, 1}, {7, T_F64, C_PARAM, 0, 1}, {8, T_I32, C_OUTPUT, 0, 1},
                             {9, T_F64, C_LOCAL, 0, 1}, {10, T_F64, C_PARAM, 0, 1}};
static const unsigned STATES[] = {1, 2}, DERIVATIVES[] = {3, 4};
#define NSTATEVARS 2
#define NEVENTVARS 1
static const unsigned EVENTS[] = {9};
static double ball_g;
static void model_start(inst_t *c) { V(5)[0].f64 = 9.81; V(6)[0].f64 = 0.7; V(7)[0].f64 = 1.0; V(10)[0].f64 = 0.1; }
static void model_initialize(inst_t *c) { V(1)[0].f64 = V(7)[0].f64; V(2)[0].f64 = 0; V(8)[0].i = 0; ball_g = V(5)[0].f64; }
static void model_derivatives(inst_t *c) { V(3)[0].f64 = V(2)[0].f64; V(4)[0].f64 = -ball_g; }
static void model_outputs(inst_t *c) { (void)c; }
static void model_indicators(inst_t *c) { V(9)[0].f64 = V(1)[0].f64; }
static void bounce(inst_t *c) {
    V(2)[0].f64 = -V(6)[0].f64 * V(2)[0].f64;
    V(1)[0].f64 = 0;
    V(8)[0].i += 1;
    if (V(2)[0].f64 < V(10)[0].f64) { V(2)[0].f64 = 0; ball_g = 0; }
}
static void model_event(inst_t *c) {
    if (V(1)[0].f64 <= 0 && V(2)[0].f64 < 0) bounce(c);
}
static bool model_step(inst_t *c, double t, double h, double *last) {
    /* exact parabolas, bounce by bounce */
    (void)t; (void)last;
    double left = h;
    while (left > 0) {
        double y = V(1)[0].f64, v = V(2)[0].f64, g = ball_g;
        double hit = g > 0 ? (v + sqrt(v * v + 2 * g * y)) / g : INFINITY;
        if (hit > left || !(hit > 0)) {
            V(1)[0].f64 = y + v * left - 0.5 * g * left * left;
            V(2)[0].f64 = v - g * left;
            break;
        }
        V(2)[0].f64 = v - g * hit;
        V(1)[0].f64 = 0;
        bounce(c);
        left -= hit;
    }
    return false;
}

#elif defined(MODEL_STAIR)
#define TOKEN_DEFAULT "{fmi3-stair}"
/* 0 time, 1 counter (Int32) */
static const var_t VARS[] = {{0, T_F64, C_INDEP, 0, 1}, {1, T_I32, C_OUTPUT, 0, 1}};
static const unsigned STATES[] = {0}, DERIVATIVES[] = {0};
#define NSTATEVARS 0
#define NEVENTVARS 0
static const unsigned EVENTS[] = {0};
static void model_start(inst_t *c) { V(1)[0].i = 1; }
static void model_initialize(inst_t *c) { c->next_event = 1; c->next_event_defined = true; }
static void model_derivatives(inst_t *c) { (void)c; }
static void model_outputs(inst_t *c) { (void)c; }
static void model_indicators(inst_t *c) { (void)c; }
static void model_event(inst_t *c) {
    if (c->next_event_defined && fabs(c->time - c->next_event) < 1e-9) {
        V(1)[0].i += 1;
        c->next_event += 1;
    }
    c->terminate = V(1)[0].i >= 10;
}
static bool model_step(inst_t *c, double t, double h, double *last) {
    double end = t + h;
    while (c->next_event <= end + 1e-9 * (1 + fabs(end))) {
        c->time = c->next_event;
        model_event(c);
        if (c->terminate) { *last = c->time; return true; }
    }
    return false;
}

#elif defined(MODEL_ARRAYS)
#define TOKEN_DEFAULT "{fmi3-arrays}"
/* 0 time, 1 n (UInt64, structural), 2 k[n], 3 x0[n], 4 u[n], 5 x[n], 6 der(x)[n], 7 y[n], 8 total, 9 M[2,2], 10 Mu[2] */
static const var_t VARS[] = {{0, T_F64, C_INDEP, 0, 1}, {1, T_U64, C_STRUCT, 0, 1}, {2, T_F64, C_PARAM, 1, 0},
                             {3, T_F64, C_PARAM, 1, 0}, {4, T_F64, C_INPUT, 1, 0}, {5, T_F64, C_LOCAL, 1, 0},
                             {6, T_F64, C_LOCAL, 1, 0}, {7, T_F64, C_OUTPUT, 1, 0}, {8, T_F64, C_OUTPUT, 0, 1},
                             {9, T_F64, C_PARAM, 0, 4}, {10, T_F64, C_OUTPUT, 0, 2}};
static const unsigned STATES[] = {5}, DERIVATIVES[] = {6};
#define NSTATEVARS 1
#define NEVENTVARS 0
static const unsigned EVENTS[] = {0};
static size_t size_of(inst_t *c, int i);
/* The array size n, as the arrays hold it (at most MAXN). */
static size_t n_of(inst_t *c) { return size_of(c, index_of(5)); }
static void model_start(inst_t *c) {
    V(1)[0].u = 3;
    for (int i = 0; i < MAXN; i++) { V(2)[i].f64 = 1.0 + i; V(3)[i].f64 = 1.0; }
    for (int i = 0; i < 4; i++) V(9)[i].f64 = i + 1;
}
static void model_initialize(inst_t *c) {
    for (size_t i = 0; i < n_of(c); i++) V(5)[i].f64 = V(3)[i].f64;
}
static void model_derivatives(inst_t *c) {
    for (size_t i = 0; i < n_of(c); i++) V(6)[i].f64 = -V(2)[i].f64 * V(5)[i].f64;
}
static void model_outputs(inst_t *c) {
    double total = 0;
    for (size_t i = 0; i < n_of(c); i++) { V(7)[i].f64 = V(5)[i].f64 + V(4)[i].f64; total += V(7)[i].f64; }
    V(8)[0].f64 = total;
    double u1 = V(4)[0].f64, u2 = n_of(c) > 1 ? V(4)[1].f64 : 0;
    V(10)[0].f64 = V(9)[0].f64 * u1 + V(9)[1].f64 * u2;
    V(10)[1].f64 = V(9)[2].f64 * u1 + V(9)[3].f64 * u2;
}
static void model_indicators(inst_t *c) { (void)c; }
static void model_event(inst_t *c) { (void)c; }
static bool model_step(inst_t *c, double t, double h, double *last) {
    (void)t; (void)last;
    for (size_t i = 0; i < n_of(c); i++) V(5)[i].f64 *= exp(-V(2)[i].f64 * h);
    return false;
}

#elif defined(MODEL_TYPES)
#define TOKEN_DEFAULT "{fmi3-types}"
/* for type T (t = 0 .. 13): u_T = 1 + 4 t, p_T = 2 + 4 t, y_T = 3 + 4 t, q_T = 4 + 4 t */
#define TYPE_ROWS(t) {1 + 4 * t, t, C_INPUT, 0, 1}, {2 + 4 * t, t, C_PARAM, 0, 1}, \
                     {3 + 4 * t, t, C_OUTPUT, 0, 1}, {4 + 4 * t, t, C_OUTPUT, 0, 1}
static const var_t VARS[] = {{0, T_F64, C_INDEP, 0, 1}, TYPE_ROWS(0), TYPE_ROWS(1), TYPE_ROWS(2), TYPE_ROWS(3),
                             TYPE_ROWS(4), TYPE_ROWS(5), TYPE_ROWS(6), TYPE_ROWS(7), TYPE_ROWS(8), TYPE_ROWS(9),
                             TYPE_ROWS(10), TYPE_ROWS(11), TYPE_ROWS(12), TYPE_ROWS(13)};
static const unsigned STATES[] = {0}, DERIVATIVES[] = {0};
#define NSTATEVARS 0
#define NEVENTVARS 0
static const unsigned EVENTS[] = {0};
static void copy_value(inst_t *c, unsigned from, unsigned to) {
    int a = index_of(from), b = index_of(to);
    c->v[b][0] = c->v[a][0];
    memcpy(c->s[b][0], c->s[a][0], sizeof c->s[a][0]);
    memcpy(c->bin[b][0], c->bin[a][0], sizeof c->bin[a][0]);
    c->binlen[b][0] = c->binlen[a][0];
}
static void model_start(inst_t *c) {
    (void)c; /* zeros, "" and no bytes; Enumeration 1 */
    V(1 + 4 * T_ENUM)[0].i = 1;
    V(2 + 4 * T_ENUM)[0].i = 1;
}
static void model_initialize(inst_t *c) { (void)c; }
static void model_derivatives(inst_t *c) { (void)c; }
static void model_outputs(inst_t *c) {
    for (unsigned t = 0; t <= T_ENUM; t++) { copy_value(c, 1 + 4 * t, 3 + 4 * t); copy_value(c, 2 + 4 * t, 4 + 4 * t); }
}
static void model_indicators(inst_t *c) { (void)c; }
static void model_event(inst_t *c) { (void)c; }
static bool model_step(inst_t *c, double t, double h, double *last) { (void)c; (void)t; (void)h; (void)last; return false; }

#elif defined(MODEL_STUB)
#ifndef TOKEN_DEFAULT
#define TOKEN_DEFAULT "{fmi3-hardening-stub}"
#endif
#ifndef BAD
#define BAD 0
#endif
#ifndef FAIL_AT
#define FAIL_AT 5
#endif
/* 0 time, 1 u, 2 y, 3 z, 4 count (Int32) */
static const var_t VARS[] = {{0, T_F64, C_INDEP, 0, 1}, {1, T_F64, C_INPUT, 0, 1}, {2, T_F64, C_OUTPUT, 0, 1},
                             {3, T_F64, C_OUTPUT, 0, 1}, {4, T_I32, C_OUTPUT, 0, 1}};
static const unsigned STATES[] = {0}, DERIVATIVES[] = {0};
#define NSTATEVARS 0
#define NEVENTVARS 0
static const unsigned EVENTS[] = {0};
static void model_start(inst_t *c) { (void)c; }
static void model_initialize(inst_t *c) { (void)c; }
static void model_derivatives(inst_t *c) { (void)c; }
static void model_outputs(inst_t *c) {
    double y = 0.5 - V(1)[0].f64, z = 2 * y;
#if BAD == 4
    if (c->steps >= FAIL_AT) y = z = NAN;
#elif BAD == 5
    if (c->steps >= FAIL_AT) y = z = INFINITY;
#elif BAD == 9
    if (c->steps >= FAIL_AT) z = NAN;
#endif
    V(2)[0].f64 = y;
    V(3)[0].f64 = z;
    V(4)[0].i = c->steps;
}
static void model_indicators(inst_t *c) { (void)c; }
static void model_event(inst_t *c) { (void)c; }
static bool model_step(inst_t *c, double t, double h, double *last) {
    (void)t; (void)h; (void)last;
    if (c->steps == FAIL_AT) {
#if BAD == 1
        logf_(c, fmi3Discard, "deliberate fmi3Discard in the step from sample %d (t = %g)", c->steps, t);
        c->refuse = fmi3Discard;
#elif BAD == 3
        logf_(c, fmi3Error, "deliberate fmi3Error in the step from sample %d (t = %g)", c->steps, t);
        c->refuse = fmi3Error;
#elif BAD == 6
        for (;;) sleep(1);
#elif BAD == 7
        { volatile int *p = NULL; *p = 1; } /* a real fault: Rust's handler swallows one raise(SIGSEGV) */
#elif BAD == 8
        abort();
#endif
    }
    return false;
}

#else
#error "choose a model: -DMODEL_DECAY, MODEL_OSCILLATOR, MODEL_BALL, MODEL_STAIR, MODEL_ARRAYS, MODEL_TYPES, MODEL_STUB"
#endif

#ifndef TOKEN
#define TOKEN TOKEN_DEFAULT
#endif

#define NV (sizeof VARS / sizeof VARS[0])

static int index_of(unsigned vr) {
    for (size_t i = 0; i < NV; i++)
        if (VARS[i].vr == vr) return (int)i;
    return 0;
}

static int find(unsigned vr) {
    for (size_t i = 0; i < NV; i++)
        if (VARS[i].vr == vr) return (int)i;
    return -1;
}

static size_t size_of(inst_t *c, int i) {
    if (VARS[i].size_vr == 0) return VARS[i].fixed;
    uint64_t n = c->v[index_of(VARS[i].size_vr)][0].u;
    return n > MAXN ? MAXN : (size_t)n;
}

/* ------------------------------------------------------------ the framework */
static bool in(inst_t *c, const char *f, int allowed) {
    if (allowed & (1 << c->state)) return true;
    logf_(c, fmi3Error, "%s is not allowed in %s", f, STATE_NAMES[c->state]);
    return false;
}
#define ANY_INITIALIZED ((1 << S_INIT) | (1 << S_STEP) | (1 << S_EVENT) | (1 << S_CT) | (1 << S_TERMINATED))

static bool settable(inst_t *c, int i, const char *f) {
    int cause = VARS[i].causality, s = c->state;
    bool ok = cause == C_STRUCT   ? s == S_CONFIGURATION
              : cause == C_PARAM  ? (s == S_INSTANTIATED || s == S_INIT)
              : cause == C_INPUT  ? (s == S_INSTANTIATED || s == S_INIT || s == S_STEP || s == S_EVENT || s == S_CT)
                                  : false;
    if (!ok) logf_(c, fmi3Error, "%s: variable %u cannot be set in %s", f, VARS[i].vr, STATE_NAMES[s]);
    return ok;
}

/* Checks vrs against `type` and counts the values; -1 on an error. */
static long count_values(inst_t *c, const char *f, const unsigned *vr, size_t nvr, int type, size_t nvalues) {
    size_t total = 0;
    for (size_t k = 0; k < nvr; k++) {
        int i = find(vr[k]);
        if (i < 0) { logf_(c, fmi3Error, "%s: no variable with value reference %u", f, vr[k]); return -1; }
        if (VARS[i].type != type) { logf_(c, fmi3Error, "%s: variable %u is of another type", f, vr[k]); return -1; }
        total += size_of(c, i);
    }
    if (total != nvalues) {
        logf_(c, fmi3Error, "%s: nValues = %zu, but the variables have %zu values", f, nvalues, total);
        return -1;
    }
    return (long)total;
}

#define GETSET(NAME, CTYPE, TYPE, FIELD)                                                                           \
    EXPORT fmi3Status fmi3Get##NAME(void *inst, const unsigned vr[], size_t nvr, CTYPE values[], size_t n) {      \
        inst_t *c = inst;                                                                                          \
        if (!in(c, "fmi3Get" #NAME, ANY_INITIALIZED | (1 << S_CONFIGURATION))) return fmi3Error;                 \
        if (count_values(c, "fmi3Get" #NAME, vr, nvr, TYPE, n) < 0) return fmi3Error;                            \
        model_outputs(c);                                                                                          \
        size_t k = 0;                                                                                              \
        for (size_t j = 0; j < nvr; j++) {                                                                         \
            int i = find(vr[j]);                                                                                   \
            for (size_t e = 0; e < size_of(c, i); e++) values[k++] = (CTYPE)c->v[i][e].FIELD;                     \
        }                                                                                                          \
        return fmi3OK;                                                                                             \
    }                                                                                                              \
    EXPORT fmi3Status fmi3Set##NAME(void *inst, const unsigned vr[], size_t nvr, const CTYPE values[], size_t n) { \
        inst_t *c = inst;                                                                                          \
        if (count_values(c, "fmi3Set" #NAME, vr, nvr, TYPE, n) < 0) return fmi3Error;                            \
        size_t k = 0;                                                                                              \
        for (size_t j = 0; j < nvr; j++) {                                                                         \
            int i = find(vr[j]);                                                                                   \
            if (!settable(c, i, "fmi3Set" #NAME)) return fmi3Error;                                               \
            for (size_t e = 0; e < size_of(c, i); e++) c->v[i][e].FIELD = values[k++];                            \
        }                                                                                                          \
        return fmi3OK;                                                                                             \
    }

GETSET(Float32, float, T_F32, f32)
#ifndef OMIT_GET_FLOAT64
GETSET(Float64, double, T_F64, f64)
#else
EXPORT fmi3Status fmi3SetFloat64(void *inst, const unsigned vr[], size_t nvr, const double values[], size_t n) {
    (void)inst; (void)vr; (void)nvr; (void)values; (void)n; return fmi3Error;
}
#endif
GETSET(Int8, int8_t, T_I8, i)
GETSET(UInt8, uint8_t, T_U8, u)
GETSET(Int16, int16_t, T_I16, i)
GETSET(UInt16, uint16_t, T_U16, u)
GETSET(Int32, int32_t, T_I32, i)
GETSET(UInt32, uint32_t, T_U32, u)
GETSET(UInt64, uint64_t, T_U64, u)
GETSET(Boolean, bool, T_BOOL, b)

/* Int64 serves Int64 and Enumeration variables. */
EXPORT fmi3Status fmi3GetInt64(void *inst, const unsigned vr[], size_t nvr, int64_t values[], size_t n) {
    inst_t *c = inst;
    if (!in(c, "fmi3GetInt64", ANY_INITIALIZED | (1 << S_CONFIGURATION))) return fmi3Error;
    size_t k = 0;
    model_outputs(c);
    for (size_t j = 0; j < nvr; j++) {
        int i = find(vr[j]);
        if (i < 0 || (VARS[i].type != T_I64 && VARS[i].type != T_ENUM) || k + size_of(c, i) > n) {
            logf_(c, fmi3Error, "fmi3GetInt64: bad value reference %u or too few values", vr[j]);
            return fmi3Error;
        }
        for (size_t e = 0; e < size_of(c, i); e++) values[k++] = c->v[i][e].i;
    }
    return k == n ? fmi3OK : fmi3Error;
}
EXPORT fmi3Status fmi3SetInt64(void *inst, const unsigned vr[], size_t nvr, const int64_t values[], size_t n) {
    inst_t *c = inst;
    size_t k = 0;
    for (size_t j = 0; j < nvr; j++) {
        int i = find(vr[j]);
        if (i < 0 || (VARS[i].type != T_I64 && VARS[i].type != T_ENUM) || k + size_of(c, i) > n) {
            logf_(c, fmi3Error, "fmi3SetInt64: bad value reference %u or too few values", vr[j]);
            return fmi3Error;
        }
        if (!settable(c, i, "fmi3SetInt64")) return fmi3Error;
        for (size_t e = 0; e < size_of(c, i); e++) c->v[i][e].i = values[k++];
    }
    return k == n ? fmi3OK : fmi3Error;
}

EXPORT fmi3Status fmi3GetString(void *inst, const unsigned vr[], size_t nvr, const char *values[], size_t n) {
    inst_t *c = inst;
    if (!in(c, "fmi3GetString", ANY_INITIALIZED)) return fmi3Error;
    if (count_values(c, "fmi3GetString", vr, nvr, T_STR, n) < 0) return fmi3Error;
    model_outputs(c);
    size_t k = 0;
    for (size_t j = 0; j < nvr; j++) {
        int i = find(vr[j]);
        for (size_t e = 0; e < size_of(c, i); e++) values[k++] = c->s[i][e];
    }
    return fmi3OK;
}
EXPORT fmi3Status fmi3SetString(void *inst, const unsigned vr[], size_t nvr, const char *const values[], size_t n) {
    inst_t *c = inst;
    if (count_values(c, "fmi3SetString", vr, nvr, T_STR, n) < 0) return fmi3Error;
    size_t k = 0;
    for (size_t j = 0; j < nvr; j++) {
        int i = find(vr[j]);
        if (!settable(c, i, "fmi3SetString")) return fmi3Error;
        for (size_t e = 0; e < size_of(c, i); e++) {
            strncpy(c->s[i][e], values[k++], sizeof c->s[i][e] - 1);
            c->s[i][e][sizeof c->s[i][e] - 1] = 0;
        }
    }
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetBinary(void *inst, const unsigned vr[], size_t nvr, size_t sizes[], const uint8_t *values[],
                                size_t n) {
    inst_t *c = inst;
    if (!in(c, "fmi3GetBinary", ANY_INITIALIZED)) return fmi3Error;
    if (count_values(c, "fmi3GetBinary", vr, nvr, T_BIN, n) < 0) return fmi3Error;
    model_outputs(c);
    size_t k = 0;
    for (size_t j = 0; j < nvr; j++) {
        int i = find(vr[j]);
        for (size_t e = 0; e < size_of(c, i); e++, k++) { values[k] = c->bin[i][e]; sizes[k] = c->binlen[i][e]; }
    }
    return fmi3OK;
}
EXPORT fmi3Status fmi3SetBinary(void *inst, const unsigned vr[], size_t nvr, const size_t sizes[],
                                const uint8_t *const values[], size_t n) {
    inst_t *c = inst;
    if (count_values(c, "fmi3SetBinary", vr, nvr, T_BIN, n) < 0) return fmi3Error;
    size_t k = 0;
    for (size_t j = 0; j < nvr; j++) {
        int i = find(vr[j]);
        if (!settable(c, i, "fmi3SetBinary")) return fmi3Error;
        for (size_t e = 0; e < size_of(c, i); e++, k++) {
            size_t len = sizes[k] > sizeof c->bin[i][e] ? sizeof c->bin[i][e] : sizes[k];
            memcpy(c->bin[i][e], values[k], len);
            c->binlen[i][e] = len;
        }
    }
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetClock(void *inst, const unsigned vr[], size_t nvr, bool values[]) {
    (void)inst; (void)vr; (void)nvr; (void)values; return fmi3Error;
}
EXPORT fmi3Status fmi3SetClock(void *inst, const unsigned vr[], size_t nvr, const bool values[]) {
    (void)inst; (void)vr; (void)nvr; (void)values; return fmi3Error;
}
/* Clocks and Scheduled Execution are not offered; FMI 3.0 still asks for
 * every function to be exported (fmpy binds them all when it loads). */
EXPORT fmi3Status fmi3GetIntervalDecimal(void *inst, const unsigned vr[], size_t nvr, double intervals[],
                                         int qualifiers[]) {
    (void)inst; (void)vr; (void)nvr; (void)intervals; (void)qualifiers; return fmi3Error;
}
EXPORT fmi3Status fmi3GetIntervalFraction(void *inst, const unsigned vr[], size_t nvr, uint64_t counters[],
                                          uint64_t resolutions[], int qualifiers[]) {
    (void)inst; (void)vr; (void)nvr; (void)counters; (void)resolutions; (void)qualifiers; return fmi3Error;
}
EXPORT fmi3Status fmi3GetShiftDecimal(void *inst, const unsigned vr[], size_t nvr, double shifts[]) {
    (void)inst; (void)vr; (void)nvr; (void)shifts; return fmi3Error;
}
EXPORT fmi3Status fmi3GetShiftFraction(void *inst, const unsigned vr[], size_t nvr, uint64_t counters[],
                                       uint64_t resolutions[]) {
    (void)inst; (void)vr; (void)nvr; (void)counters; (void)resolutions; return fmi3Error;
}
EXPORT fmi3Status fmi3SetIntervalDecimal(void *inst, const unsigned vr[], size_t nvr, const double intervals[]) {
    (void)inst; (void)vr; (void)nvr; (void)intervals; return fmi3Error;
}
EXPORT fmi3Status fmi3SetIntervalFraction(void *inst, const unsigned vr[], size_t nvr, const uint64_t counters[],
                                          const uint64_t resolutions[]) {
    (void)inst; (void)vr; (void)nvr; (void)counters; (void)resolutions; return fmi3Error;
}
EXPORT fmi3Status fmi3SetShiftDecimal(void *inst, const unsigned vr[], size_t nvr, const double shifts[]) {
    (void)inst; (void)vr; (void)nvr; (void)shifts; return fmi3Error;
}
EXPORT fmi3Status fmi3SetShiftFraction(void *inst, const unsigned vr[], size_t nvr, const uint64_t counters[],
                                       const uint64_t resolutions[]) {
    (void)inst; (void)vr; (void)nvr; (void)counters; (void)resolutions; return fmi3Error;
}
EXPORT fmi3Status fmi3ActivateModelPartition(void *inst, unsigned clock, double time) {
    (void)inst; (void)clock; (void)time; return fmi3Error;
}

EXPORT const char *fmi3GetVersion(void) {
#ifdef WRONG_VERSION
    return "2.0";
#else
    return "3.0";
#endif
}
EXPORT fmi3Status fmi3SetDebugLogging(void *inst, bool on, size_t n, const char *const categories[]) {
    (void)inst; (void)on; (void)n; (void)categories; return fmi3OK;
}

static void *instantiate(const char *name, const char *token, void *env, fmi3LogMessageCallback log, bool me) {
    if (strcmp(token, TOKEN) != 0) {
        inst_t tmp = {0};
        tmp.env = env;
        tmp.log = log;
        logf_(&tmp, fmi3Error, "wrong instantiationToken %s: this binary is %s", token, TOKEN);
        return NULL;
    }
    inst_t *c = calloc(1, sizeof(inst_t));
    if (!c) return NULL;
    strncpy(c->name, name, sizeof c->name - 1);
    c->env = env;
    c->log = log;
    c->me = me;
    c->state = S_INSTANTIATED;
    model_start(c);
    return c;
}

EXPORT void *fmi3InstantiateModelExchange(const char *name, const char *token, const char *resources, bool visible,
                                          bool logging, void *env, fmi3LogMessageCallback log) {
    (void)resources; (void)visible; (void)logging;
#if NSTATEVARS == 0 && !defined(MODEL_STAIR)
    (void)name; (void)token; (void)env; (void)log;
    return NULL;
#else
    return instantiate(name, token, env, log, true);
#endif
}
EXPORT void *fmi3InstantiateCoSimulation(const char *name, const char *token, const char *resources, bool visible,
                                         bool logging, bool event_mode, bool early_return, const unsigned req[],
                                         size_t nreq, void *env, fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback update) {
    (void)resources; (void)visible; (void)logging; (void)req; (void)nreq; (void)update;
    if (event_mode || early_return) return NULL; /* Basic Co-Simulation only */
    return instantiate(name, token, env, log, false);
}
EXPORT void *fmi3InstantiateScheduledExecution(void) { return NULL; }
EXPORT void fmi3FreeInstance(void *inst) { free(inst); }

EXPORT fmi3Status fmi3EnterConfigurationMode(void *inst) {
    inst_t *c = inst;
    if (!in(c, "fmi3EnterConfigurationMode", 1 << S_INSTANTIATED)) return fmi3Error;
    c->state = S_CONFIGURATION;
    return fmi3OK;
}
EXPORT fmi3Status fmi3ExitConfigurationMode(void *inst) {
    inst_t *c = inst;
    if (!in(c, "fmi3ExitConfigurationMode", 1 << S_CONFIGURATION)) return fmi3Error;
    c->state = S_INSTANTIATED;
    return fmi3OK;
}
EXPORT fmi3Status fmi3EnterInitializationMode(void *inst, bool tol_defined, double tol, double start,
                                              bool stop_defined, double stop) {
    inst_t *c = inst;
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    if (!in(c, "fmi3EnterInitializationMode", 1 << S_INSTANTIATED)) return fmi3Error;
    c->time = start;
    c->state = S_INIT;
    return fmi3OK;
}
EXPORT fmi3Status fmi3ExitInitializationMode(void *inst) {
    inst_t *c = inst;
    if (!in(c, "fmi3ExitInitializationMode", 1 << S_INIT)) return fmi3Error;
    model_initialize(c);
    c->state = c->me ? S_EVENT : S_STEP;
#if defined(MODEL_STUB) && BAD == 2
    c->state = S_INIT; /* forgets to leave: every later call is out of order */
#endif
    return fmi3OK;
}
EXPORT fmi3Status fmi3EnterEventMode(void *inst) {
    inst_t *c = inst;
    if (!in(c, "fmi3EnterEventMode", (1 << S_CT) | (1 << S_STEP))) return fmi3Error;
    c->state = S_EVENT;
    return fmi3OK;
}
EXPORT fmi3Status fmi3Terminate(void *inst) {
    inst_t *c = inst;
    c->state = S_TERMINATED;
    return fmi3OK;
}
EXPORT fmi3Status fmi3Reset(void *inst) {
    inst_t *c = inst;
    char name[64];
    void *env = c->env;
    fmi3LogMessageCallback log = c->log;
    bool me = c->me;
    memcpy(name, c->name, sizeof name);
    memset(c, 0, sizeof *c);
    memcpy(c->name, name, sizeof name);
    c->env = env;
    c->log = log;
    c->me = me;
    c->state = S_INSTANTIATED;
    model_start(c);
    return fmi3OK;
}

EXPORT fmi3Status fmi3UpdateDiscreteStates(void *inst, bool *need, bool *terminate, bool *nominals, bool *values,
                                           bool *next_defined, double *next) {
    inst_t *c = inst;
    if (!in(c, "fmi3UpdateDiscreteStates", 1 << S_EVENT)) return fmi3Error;
    double h_before = NSTATEVARS > 0 ? c->v[index_of(STATES[0])][0].f64 : 0;
    double v_before = NSTATEVARS > 1 ? c->v[index_of(STATES[1])][0].f64 : 0;
    model_event(c);
    *need = false;
    *terminate = c->terminate;
    *nominals = false;
    *values = (NSTATEVARS > 0 && c->v[index_of(STATES[0])][0].f64 != h_before) ||
              (NSTATEVARS > 1 && c->v[index_of(STATES[1])][0].f64 != v_before);
    *next_defined = c->next_event_defined;
    *next = c->next_event;
    return fmi3OK;
}
EXPORT fmi3Status fmi3EnterContinuousTimeMode(void *inst) {
    inst_t *c = inst;
    if (!in(c, "fmi3EnterContinuousTimeMode", 1 << S_EVENT)) return fmi3Error;
    c->state = S_CT;
    return fmi3OK;
}
EXPORT fmi3Status fmi3CompletedIntegratorStep(void *inst, bool no_set, bool *enter, bool *terminate) {
    inst_t *c = inst;
    (void)no_set;
    if (!in(c, "fmi3CompletedIntegratorStep", 1 << S_CT)) return fmi3Error;
    *enter = false;
    *terminate = false;
    return fmi3OK;
}
EXPORT fmi3Status fmi3SetTime(void *inst, double time) {
    inst_t *c = inst;
    if (!in(c, "fmi3SetTime", (1 << S_CT) | (1 << S_EVENT))) return fmi3Error;
    c->time = time;
    return fmi3OK;
}

/* The state vector: the elements of the STATES variables in order. */
static size_t nstates(inst_t *c) {
    size_t n = 0;
    for (int s = 0; s < NSTATEVARS; s++) n += size_of(c, index_of(STATES[s]));
    return n;
}
EXPORT fmi3Status fmi3GetNumberOfContinuousStates(void *inst, size_t *n) { *n = nstates(inst); return fmi3OK; }
EXPORT fmi3Status fmi3GetNumberOfEventIndicators(void *inst, size_t *n) { (void)inst; *n = NEVENTVARS; return fmi3OK; }

static fmi3Status vector(inst_t *c, const char *f, const unsigned *vars, int nvars, double *x, size_t n, bool set) {
    size_t k = 0;
    for (int s = 0; s < nvars; s++) {
        int i = index_of(vars[s]);
        for (size_t e = 0; e < size_of(c, i); e++, k++) {
            if (k >= n) break;
            if (set) c->v[i][e].f64 = x[k]; else x[k] = c->v[i][e].f64;
        }
    }
    if (k != n) { logf_(c, fmi3Error, "%s: n = %zu, but the model has %zu", f, n, k); return fmi3Error; }
    return fmi3OK;
}
EXPORT fmi3Status fmi3SetContinuousStates(void *inst, const double x[], size_t n) {
    inst_t *c = inst;
    if (!in(c, "fmi3SetContinuousStates", 1 << S_CT)) return fmi3Error;
    return vector(c, "fmi3SetContinuousStates", STATES, NSTATEVARS, (double *)x, n, true);
}
EXPORT fmi3Status fmi3GetContinuousStates(void *inst, double x[], size_t n) {
    return vector(inst, "fmi3GetContinuousStates", STATES, NSTATEVARS, x, n, false);
}
EXPORT fmi3Status fmi3GetContinuousStateDerivatives(void *inst, double dx[], size_t n) {
    inst_t *c = inst;
    model_derivatives(c);
    return vector(c, "fmi3GetContinuousStateDerivatives", DERIVATIVES, NSTATEVARS, dx, n, false);
}
EXPORT fmi3Status fmi3GetEventIndicators(void *inst, double z[], size_t n) {
    inst_t *c = inst;
    model_indicators(c);
    return vector(c, "fmi3GetEventIndicators", EVENTS, NEVENTVARS, z, n, false);
}
EXPORT fmi3Status fmi3GetNominalsOfContinuousStates(void *inst, double nominals[], size_t n) {
    (void)inst;
    for (size_t i = 0; i < n; i++) nominals[i] = 1.0;
    return fmi3OK;
}

#ifndef OMIT_DO_STEP
EXPORT fmi3Status fmi3DoStep(void *inst, double t, double h, bool no_set, bool *event, bool *terminate, bool *early,
                             double *last) {
    inst_t *c = inst;
    (void)no_set;
    *event = false;
    *terminate = false;
    *early = false;
    *last = t + h;
    if (!in(c, "fmi3DoStep", 1 << S_STEP)) return fmi3Error;
    if (fabs(t - c->time) > 1e-9 * (1 + fabs(t))) {
        logf_(c, fmi3Error, "fmi3DoStep from t = %.17g, but the instance is at %.17g", t, c->time);
        return fmi3Error;
    }
    c->terminate = false;
    c->refuse = fmi3OK;
    bool stop = model_step(c, t, h, last);
    if (c->refuse != fmi3OK) return c->refuse; /* the stub's deliberate status */
    c->steps++;
    if (stop) {
        *terminate = true;
        c->time = *last;
        return fmi3OK;
    }
    c->time = t + h;
    return fmi3OK;
}
#endif
EXPORT fmi3Status fmi3EnterStepMode(void *inst) {
    inst_t *c = inst;
    if (!in(c, "fmi3EnterStepMode", 1 << S_EVENT)) return fmi3Error;
    c->state = S_STEP;
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetOutputDerivatives(void *inst, const unsigned vr[], size_t nvr, const int orders[],
                                           double values[], size_t n) {
    (void)inst; (void)vr; (void)nvr; (void)orders; (void)values; (void)n; return fmi3Error;
}

/* FMU states: a copy of the instance. */
EXPORT fmi3Status fmi3GetFMUState(void *inst, void **state) {
    if (!*state) *state = malloc(sizeof(inst_t));
    if (!*state) return fmi3Error;
    memcpy(*state, inst, sizeof(inst_t));
    return fmi3OK;
}
EXPORT fmi3Status fmi3SetFMUState(void *inst, void *state) { memcpy(inst, state, sizeof(inst_t)); return fmi3OK; }
EXPORT fmi3Status fmi3FreeFMUState(void *inst, void **state) { (void)inst; free(*state); *state = NULL; return fmi3OK; }
EXPORT fmi3Status fmi3SerializedFMUStateSize(void *inst, void *state, size_t *size) {
    (void)inst; (void)state; *size = sizeof(inst_t); return fmi3OK;
}
EXPORT fmi3Status fmi3SerializeFMUState(void *inst, void *state, uint8_t bytes[], size_t size) {
    (void)inst; if (size != sizeof(inst_t)) return fmi3Error; memcpy(bytes, state, size); return fmi3OK;
}
EXPORT fmi3Status fmi3DeserializeFMUState(void *inst, const uint8_t bytes[], size_t size, void **state) {
    (void)inst;
    if (size != sizeof(inst_t)) return fmi3Error;
    *state = malloc(size);
    if (!*state) return fmi3Error;
    memcpy(*state, bytes, size);
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetDirectionalDerivative(void *inst, const unsigned unknowns[], size_t nu, const unsigned knowns[],
                                               size_t nk, const double seed[], size_t ns, double sensitivity[],
                                               size_t nsens) {
    (void)inst; (void)unknowns; (void)nu; (void)knowns; (void)nk; (void)seed; (void)ns; (void)sensitivity; (void)nsens;
    return fmi3Error;
}
EXPORT fmi3Status fmi3GetAdjointDerivative(void *inst, const unsigned unknowns[], size_t nu, const unsigned knowns[],
                                           size_t nk, const double seed[], size_t ns, double sensitivity[],
                                           size_t nsens) {
    (void)inst; (void)unknowns; (void)nu; (void)knowns; (void)nk; (void)seed; (void)ns; (void)sensitivity; (void)nsens;
    return fmi3Error;
}
EXPORT fmi3Status fmi3EvaluateDiscreteStates(void *inst) { (void)inst; return fmi3OK; }
EXPORT fmi3Status fmi3GetNumberOfVariableDependencies(void *inst, unsigned vr, size_t *n) {
    (void)inst; (void)vr; *n = 0; return fmi3Error;
}
EXPORT fmi3Status fmi3GetVariableDependencies(void *inst, unsigned dependent, size_t e1[], unsigned independents[],
                                              size_t e2[], int kinds[], size_t n) {
    (void)inst; (void)dependent; (void)e1; (void)independents; (void)e2; (void)kinds; (void)n; return fmi3Error;
}
