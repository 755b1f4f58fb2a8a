/*
 * libFuzzer harness for one WormGear FMU: the fuzzer's bytes are decoded into a sequence
 * of FMI 2.0 calls with arguments (value references, values, step sizes, states,
 * serialized buffers, instance types, logging categories), in any order, on up to four
 * instances at once. Compiled together with the FMU's own sources (sources/all.c of a
 * built FMU), so the sanitizers see the whole FMU:
 *
 *   clang -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
 *         -I <fmu>/sources fuzz_fmu.c -o fuzz_<Name> -lm
 *
 * Besides crashes, leaks and undefined behaviour, the harness aborts (a finding) when
 *   - a call returns a status outside fmi2OK..fmi2Fatal;
 *   - a call on a live instance returns fmi2Discard/Error/Fatal without logging why;
 *   - a logged message or category is empty or unknown;
 *   - an FMU state that serializes does not deserialize, or a restored state does not
 *     serialize to the same bytes, or a replay from a restored state is not bit-identical;
 *   - after freeing everything, a block allocated through the callbacks is left.
 *
 * FMI 3.0 (-DFUZZ_FMI3, -I fmu/host, against sources/all3.c of an FMI 3.0 FMU): the same
 * calls reach the fmi3 functions (fuzz_fmi3.h), a message naming FMI 2.0 is a finding, and
 * one more kind of call (do_fmi3) feeds the fmi3 functions with nValues mismatches, the
 * types the FMU lacks, clocks, configuration and event modes, and Co-Simulation misuse.
 */
#ifdef FUZZ_TRACE
#define _POSIX_C_SOURCE 200809L   /* clock_gettime */
#endif
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef FUZZ_FMI3
#include "all3.c"
#include "fuzz_fmi3.h"
#else
#include "all.c"
#endif

#define N_SLOTS 4
#define N_STATES 2
#define MAX_CALLS 400
#define FUZZ_MAX_VR 8

typedef struct {
    const uint8_t *data;
    size_t size, pos;
} Bytes;

static uint8_t u8(Bytes *b)
{
    return b->pos < b->size ? b->data[b->pos++] : 0;
}

static uint32_t u32(Bytes *b)
{
    uint32_t x = 0;
    int i;
    for (i = 0; i < 4; i++) x = (x << 8) | u8(b);
    return x;
}

static double raw_double(Bytes *b)
{
    uint64_t x = 0;
    double d;
    int i;
    for (i = 0; i < 8; i++) x = (x << 8) | u8(b);
    memcpy(&d, &x, sizeof(d));
    return d;
}

static const double SPECIAL[] = {
    0.0, -0.0, 1.0, -1.0, 0.5, 2.0, 1e-3, 1e-2, 0.1, 10.0, 100.0, 1e3, 1e6, 1e9, -1e6,
    1e-300, 1e300, -1e300, DBL_MAX, -DBL_MAX, DBL_MIN, 4.9e-324, 1.5707963267948966,
    3.141592653589793, 0.3490658503988659, 0.9, 0.7, -0.5, 1.0000000000000002, 25.0, 293.15,
    500.0, 253.15, 473.15, 1e-9, 1e-12, -1e-9, 1e15, 1e-6,
};
#define N_SPECIAL (sizeof(SPECIAL) / sizeof(SPECIAL[0]))

/* A Real: mostly ordinary magnitudes, sometimes extreme, NaN, Inf or raw bits. */
static double real_value(Bytes *b)
{
    const uint8_t kind = u8(b);
    switch (kind % 8) {
    case 0: case 1: case 2:
        return ((double)(int8_t)u8(b)) / 4.0;
    case 3: case 4:
        return SPECIAL[u8(b) % N_SPECIAL];
    case 5:
        return (kind & 8) ? NAN : ((kind & 16) ? INFINITY : -INFINITY);
    case 6:
        return ((double)(int16_t)(u8(b) << 8 | u8(b))) * pow(10.0, (double)((int8_t)u8(b) % 12));
    default:
        return raw_double(b);
    }
}

static int int_value(Bytes *b)
{
    const uint8_t kind = u8(b);
    switch (kind % 4) {
    case 0: case 1:
        return (int)(kind >> 2) % 6 - 1;           /* -1..4: around the enumerations */
    case 2:
        return (int)(int8_t)u8(b);
    default:
        return (int)u32(b);
    }
}

static fmi2ValueReference value_reference(Bytes *b)
{
    const uint8_t x = u8(b);
    if (x < 240) return (fmi2ValueReference)(x % N_VARIABLES);
    if (x < 250) return (fmi2ValueReference)N_VARIABLES + (x - 240u);
    return (fmi2ValueReference)u32(b);
}

/* ------------------------------------------------------------------------ callbacks */

static long live_blocks;
static int messages_in_call, failure_messages_in_call;
static int silent;   /* the instance called has no logger: failures cannot be explained */

static void *fz_allocate(size_t n, size_t size)
{
    void *p = calloc(n ? n : 1, size ? size : 1);
    if (p) live_blocks++;
    return p;
}

static void fz_free(void *p)
{
    if (p) live_blocks--;
    free(p);
}

static void fz_logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                      fmi2String category, fmi2String message, ...)
{
    /* every category the model description declares (fmubuild.LOG_CATEGORIES) */
    static const char *const known[] = {"logEvents", "logStatusWarning", "logStatusDiscard",
                                        "logStatusError", "logStatusFatal", "logFmiCalls",
                                        "logStatistics", "logAll"};
    char text[4096];
    va_list args;
    size_t i;
    int ok = 0;
    (void)env;
    if (!instance || !category || !message) __builtin_trap();
    for (i = 0; i < sizeof(known) / sizeof(known[0]); i++) ok |= !strcmp(category, known[i]);
    if (!ok) __builtin_trap();
    va_start(args, message);
    vsnprintf(text, sizeof(text), message, args);
    va_end(args);
    if (text[0] == '\0') __builtin_trap();
#ifdef FUZZ_FMI3
    if (strstr(text, "fmi2") || strstr(category, "fmi2")) __builtin_trap();
#endif
    messages_in_call++;
    if (status >= fmi2Discard) failure_messages_in_call++;
#ifdef FUZZ_TRACE
    if (status >= fmi2Discard) fprintf(stderr, "    log: %s\n", text);
#endif
}

static const fmi2CallbackFunctions CALLBACKS = {fz_logger, fz_allocate, fz_free, NULL, NULL};

/* ------------------------------------------------------------------------ harness */

typedef struct {
    fmi2Component c;
    fmi2Type type;
    double t;                        /* the time the harness believes the instance is at */
    int silent;                      /* instantiated without a logger */
    fmi2FMUstate states[N_STATES];
} Slot;

static Slot slots[N_SLOTS];
static fmi2Byte *blob;               /* last serialized state (of any slot) */
static size_t blob_size;

/* Every call on a live instance goes through here: status range and "no silent failure". */
static fmi2Status checked(fmi2Status s)
{
    if ((int)s < (int)fmi2OK || (int)s > (int)fmi2Fatal) __builtin_trap();
    if (s >= fmi2Discard && failure_messages_in_call == 0 && !silent) __builtin_trap();
    return s;
}

#ifdef FUZZ_TRACE
/* Triage build (-DFUZZ_TRACE): every call with its status and duration on stderr. */
#include <time.h>
static double trace_t0;
static double trace_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
static fmi2Status traced(fmi2Status s, const char *what)
{
    fprintf(stderr, "%9.3f ms  %-8s %s\n", 1e3 * (trace_now() - trace_t0),
            s == fmi2OK ? "OK" : s == fmi2Warning ? "Warning" : s == fmi2Discard ? "Discard"
            : s == fmi2Error ? "Error" : "Fatal", what);
    return s;
}
#define CALL(expr) (messages_in_call = 0, failure_messages_in_call = 0, trace_t0 = trace_now(), \
                    traced(checked(expr), #expr))
#else
#define CALL(expr) (messages_in_call = 0, failure_messages_in_call = 0, checked(expr))
#endif

static void slot_free(Slot *s)
{
    int k;
    if (!s->c) return;
    for (k = 0; k < N_STATES; k++) {
        if (s->states[k]) {
            if (CALL(fmi2FreeFMUstate(s->c, &s->states[k])) != fmi2OK) __builtin_trap();
        }
    }
    fmi2FreeInstance(s->c);
    memset(s, 0, sizeof(*s));
}

static void do_instantiate(Bytes *b, Slot *s)
{
    const uint8_t x = u8(b);
    char name[64];
    fmi2CallbackFunctions cb = CALLBACKS;
    const char *guid = INSTANTIATION_TOKEN;
    fmi2Type type = (x & 1) ? fmi2ModelExchange : fmi2CoSimulation;
    fmi2Component c;
    slot_free(s);
    snprintf(name, sizeof(name), "fuzz%%s%d", x);  /* a '%' in the name must be harmless */
    if ((x & 0xe0) == 0x20) guid = "{00000000-0000-0000-0000-000000000000}";
    if ((x & 0xe0) == 0x40) type = (fmi2Type)(x >> 2);
    if ((x & 0xe0) == 0x60) cb.allocateMemory = NULL;
    if ((x & 0xe0) == 0x80) cb.logger = NULL;
    c = fmi2Instantiate((x & 0xe0) == 0xa0 ? "" : name, type, guid, NULL, &cb, fmi2False,
                        (x & 2) ? fmi2True : fmi2False);
    if ((x & 0xe0) >= 0x20 && (x & 0xe0) <= 0x60 && (x & 0xe0) != 0x40 && c) __builtin_trap();
    if (c) {
        s->c = c;
        s->type = type;
        s->t = 0.0;
        s->silent = cb.logger == NULL;
    }
}

static void do_set(Bytes *b, Slot *s, int kind)
{
    fmi2ValueReference vr[FUZZ_MAX_VR];
    fmi2Real r[FUZZ_MAX_VR];
    fmi2Integer iv[FUZZ_MAX_VR];
    const size_t n = u8(b) % (FUZZ_MAX_VR + 1);
    const int null_args = (u8(b) % 16) == 0;
    size_t i;
    for (i = 0; i < n; i++) {
        vr[i] = value_reference(b);
        if (kind == 0) r[i] = real_value(b); else iv[i] = int_value(b);
    }
    switch (kind) {
    case 0: CALL(fmi2SetReal(s->c, null_args ? NULL : vr, n, r)); break;
    case 1: CALL(fmi2SetInteger(s->c, vr, n, null_args ? NULL : iv)); break;
    case 2: CALL(fmi2SetBoolean(s->c, vr, n, iv)); break;
    default: {
        fmi2String sv[FUZZ_MAX_VR];
        for (i = 0; i < n; i++) sv[i] = (i % 2) ? "text" : NULL;
        CALL(fmi2SetString(s->c, vr, n, sv));
    }
    }
}

static void do_get(Bytes *b, Slot *s, int kind)
{
    fmi2ValueReference vr[FUZZ_MAX_VR];
    fmi2Real r[FUZZ_MAX_VR];
    fmi2Integer iv[FUZZ_MAX_VR];
    fmi2String sv[FUZZ_MAX_VR];
    const size_t n = u8(b) % (FUZZ_MAX_VR + 1);
    size_t i;
    for (i = 0; i < n; i++) vr[i] = value_reference(b);
    switch (kind) {
    case 0: CALL(fmi2GetReal(s->c, vr, n, r)); break;
    case 1: CALL(fmi2GetInteger(s->c, vr, n, iv)); break;
    case 2: CALL(fmi2GetBoolean(s->c, vr, n, iv)); break;
    default: CALL(fmi2GetString(s->c, vr, n, sv)); break;
    }
}

static double step_size(Bytes *b)
{
    static const double H[] = {1e-3, 1e-3, 1e-2, 1e-2, 0.1, 1e-4, 1e-6, 0.5, 0.0, -1e-3,
                               NAN, INFINITY, 1e-300, 5e-324, 1e-15};
    const uint8_t x = u8(b);
    double h;
    if (x < 240) return H[x % (sizeof(H) / sizeof(H[0]))];
    /* huge finite steps only cost time (the integrator's step limit answers them) */
    h = real_value(b);
    return (isfinite(h) && fabs(h) > 10.0) ? copysign(10.0, h) : h;
}

#if defined(FUZZ_FINITE_OUTPUTS) || defined(FUZZ_TRACE)
/* Every variable of an instance on stderr (triage builds only). */
static void dump_instance(Slot *s)
{
    fmi2ValueReference k;
    for (k = 0; k < (fmi2ValueReference)N_VARIABLES; k++) {
        fmi2Real y = 0.0;
        fmi2Integer iy = 0;
        if (MODEL_VARIABLES[k].type == VT_REAL) fmi2GetReal(s->c, &k, 1, &y);
        else fmi2GetInteger(s->c, &k, 1, &iy);
        fprintf(stderr, "  %-26s %.17g\n", MODEL_VARIABLES[k].name,
                MODEL_VARIABLES[k].type == VT_REAL ? y : (double)iy);
    }
}
#endif

#ifdef FUZZ_FINITE_OUTPUTS
/* After a step that returned fmi2OK, are all Real variables finite? (An optional, stricter
 * property: compile with -DFUZZ_FINITE_OUTPUTS.) */
static int all_reals_finite(Slot *s)
{
    fmi2ValueReference vr;
    for (vr = 0; vr < (fmi2ValueReference)N_VARIABLES; vr++) {
        fmi2Real x;
        if (MODEL_VARIABLES[vr].type != VT_REAL) continue;
        if (CALL(fmi2GetReal(s->c, &vr, 1, &x)) != fmi2OK) return 1;
        if (!isfinite(x)) {
            if (getenv("FUZZ_TRIAGE")) dump_instance(s);   /* the instance that got there */
            return 0;
        }
    }
    return 1;
}
#endif

static void do_step(Bytes *b, Slot *s)
{
    const uint8_t x = u8(b);
    const double h = step_size(b);
    const double tc = (x % 8 == 0) ? real_value(b) : s->t;
    const fmi2Status st = CALL(fmi2DoStep(s->c, tc, h, (x & 8) ? fmi2True : fmi2False));
    if (st == fmi2OK) s->t = tc + h;
#ifdef FUZZ_TRACE
    if (st == fmi2Discard) dump_instance(s);
#endif
#ifdef FUZZ_FINITE_OUTPUTS
    if (st == fmi2OK && !all_reals_finite(s)) __builtin_trap();
#endif
}

/* Get a state, step, restore it, step again: the second step must repeat the first. */
static void do_replay(Bytes *b, Slot *s)
{
    fmi2FMUstate st = NULL;
    fmi2Real y1[N_VARIABLES], y2[N_VARIABLES];
    fmi2ValueReference vr[N_VARIABLES];
    size_t n = 0, i;
    const double h = step_size(b);
    fmi2Status s1, s2, g1, g2;
    double t0 = s->t;
    for (i = 0; i < N_VARIABLES; i++) {
        if (MODEL_VARIABLES[i].type == VT_REAL) vr[n++] = (fmi2ValueReference)i;
    }
    if (CALL(fmi2GetFMUstate(s->c, &st)) != fmi2OK) return;
    if (!st) __builtin_trap();
    s1 = CALL(fmi2DoStep(s->c, t0, h, fmi2False));
#ifdef FUZZ_TRACE
    if (s1 == fmi2Discard) dump_instance(s);
#endif
    g1 = CALL(fmi2GetReal(s->c, vr, n, y1));
    if (CALL(fmi2SetFMUstate(s->c, st)) != fmi2OK) __builtin_trap();
    s2 = CALL(fmi2DoStep(s->c, t0, h, fmi2False));
    g2 = CALL(fmi2GetReal(s->c, vr, n, y2));
    if (s1 != s2 || g1 != g2) __builtin_trap();
    if (g1 == fmi2OK && memcmp(y1, y2, n * sizeof(double)) != 0) __builtin_trap();
    if (s1 == fmi2OK) s->t = t0 + h;
    if (CALL(fmi2FreeFMUstate(s->c, &st)) != fmi2OK || st) __builtin_trap();
}

static void do_me(Bytes *b, Slot *s)
{
    fmi2Real x[NX + 2], dx[NX + 2];
    fmi2EventInfo info;
    fmi2Boolean e1, e2;
    const uint8_t op = u8(b);
    const size_t nx = (op & 0x30) == 0x30 ? (size_t)(u8(b) % (NX + 3)) : (size_t)NX;
    size_t i;
    switch (op % 12) {
    case 0: CALL(fmi2SetTime(s->c, (op & 0x40) ? real_value(b) : s->t)); break;
    case 1:
        if (CALL(fmi2GetContinuousStates(s->c, x, nx)) == fmi2OK) {
            for (i = 0; i < nx; i++) x[i] += (u8(b) % 2) ? real_value(b) * 1e-3 : 0.0;
            CALL(fmi2SetContinuousStates(s->c, x, nx));
        }
        break;
    case 2:
        for (i = 0; i < nx; i++) x[i] = real_value(b);
        CALL(fmi2SetContinuousStates(s->c, (op & 0x40) ? NULL : x, nx));
        break;
    case 3: CALL(fmi2GetDerivatives(s->c, (op & 0x40) ? NULL : dx, nx)); break;
    case 4: CALL(fmi2GetEventIndicators(s->c, x, (size_t)(op >> 6))); break;
    case 5: CALL(fmi2GetNominalsOfContinuousStates(s->c, x, nx)); break;
    case 6: CALL(fmi2CompletedIntegratorStep(s->c, fmi2True, (op & 0x40) ? NULL : &e1, &e2)); break;
    case 7: CALL(fmi2EnterEventMode(s->c)); break;
    case 8: CALL(fmi2NewDiscreteStates(s->c, (op & 0x40) ? NULL : &info)); break;
    case 9: CALL(fmi2EnterContinuousTimeMode(s->c)); break;
    case 10: {
        /* one explicit Euler step */
        const double h = step_size(b);
        if (CALL(fmi2GetContinuousStates(s->c, x, NX)) != fmi2OK) break;
        if (CALL(fmi2GetDerivatives(s->c, dx, NX)) != fmi2OK) break;
        for (i = 0; i < NX; i++) x[i] += h * dx[i];
        if (CALL(fmi2SetTime(s->c, s->t + h)) == fmi2OK) s->t += h;
        CALL(fmi2SetContinuousStates(s->c, x, NX));
        CALL(fmi2CompletedIntegratorStep(s->c, fmi2False, &e1, &e2));
        break;
    }
    default: {
        fmi2ValueReference vr[2] = {value_reference(b), value_reference(b)};
        fmi2Integer order[2] = {1, 2};
        fmi2Real v[2] = {1.0, 2.0}, dv[2];
        CALL(fmi2GetDirectionalDerivative(s->c, vr, 1, vr + 1, 1, v, dv));
        CALL(fmi2SetRealInputDerivatives(s->c, vr, 2, order, v));
        CALL(fmi2GetRealOutputDerivatives(s->c, vr, 2, order, dv));
    }
    }
}

#ifdef FUZZ_SKIP_NONFINITE_ROUNDTRIP
/* White-box (the layer's serialized layout): does a serialized state hold a non-finite
 * Real variable? */
static int blob_has_nonfinite_value(const fmi2Byte *blob, size_t size)
{
    const size_t values = sizeof(WglSerialHeader) + strlen(INSTANTIATION_TOKEN)
                          + offsetof(WglValues, data);
    int i;
    for (i = 0; i < (int)N_VARIABLES; i++) {
        double x;
        const size_t at = values + MODEL_VARIABLES[i].offset;
        if (MODEL_VARIABLES[i].type != VT_REAL || at + sizeof(x) > size) continue;
        memcpy(&x, blob + at, sizeof(x));
        if (!isfinite(x)) return 1;
    }
    return 0;
}
#endif

static void do_state(Bytes *b, Slot *s)
{
    const uint8_t op = u8(b);
    const int k = (op >> 4) % N_STATES;
    Slot *other = &slots[(op >> 6) % N_SLOTS];
    switch (op % 8) {
    case 0: case 1: {
        const fmi2Status st = CALL(fmi2GetFMUstate(s->c, &s->states[k]));
        if (st == fmi2OK && !s->states[k]) __builtin_trap();
        break;
    }
    case 2:
        CALL(fmi2SetFMUstate(s->c, s->states[k]));
        break;
    case 3:
        /* a state of another instance (possibly of the other interface, possibly NULL) */
        if (other->c) CALL(fmi2SetFMUstate(s->c, other->states[k]));
        break;
    case 4:
        CALL(fmi2FreeFMUstate(s->c, &s->states[k]));
        break;
    case 5: {
        size_t size = 0, size2 = 0;
        fmi2FMUstate fresh = NULL;
        if (!s->states[k]) break;
        if (CALL(fmi2SerializedFMUstateSize(s->c, s->states[k], &size)) != fmi2OK) break;
        if (size == 0 || size > (1u << 20)) __builtin_trap();
        free(blob);
        blob = (fmi2Byte *)malloc(size);
        blob_size = size;
        if (CALL(fmi2SerializeFMUstate(s->c, s->states[k], blob, size)) != fmi2OK) __builtin_trap();
        /* what serializes must deserialize, and restore to the same bytes
         * (-DFUZZ_SKIP_NONFINITE_ROUNDTRIP: not for states holding an overflowed value,
         * a known FMU bug, so that a measuring run can go on past it) */
        if (CALL(fmi2DeSerializeFMUstate(s->c, blob, size, &fresh)) != fmi2OK) {
#ifdef FUZZ_SKIP_NONFINITE_ROUNDTRIP
            if (blob_has_nonfinite_value(blob, size)) break;
#endif
#ifdef FUZZ_TRACE
            {
                /* the reason, from an instance that logs (this one may have no logger) */
                fmi2FMUstate probe = NULL;
                fmi2Component c = fmi2Instantiate("probe", s->type, INSTANTIATION_TOKEN, NULL,
                                                  &CALLBACKS, fmi2False, fmi2False);
                fprintf(stderr, "serialized state refused; a logging instance says:\n");
                if (c && fmi2DeSerializeFMUstate(c, blob, size, &probe) == fmi2OK) {
                    fmi2FreeFMUstate(c, &probe);
                }
                if (c) fmi2FreeInstance(c);
                fprintf(stderr, "the instance now:\n");
                dump_instance(s);
            }
#endif
            __builtin_trap();
        }
        if (CALL(fmi2SerializedFMUstateSize(s->c, fresh, &size2)) != fmi2OK || size2 != size) {
            __builtin_trap();
        }
        {
            /* deserialization re-arms parameter validation (one int flag); every other
             * byte must come back as it was */
            fmi2Byte *again = (fmi2Byte *)malloc(size);
            size_t i, first = size, last = 0;
            if (CALL(fmi2SerializeFMUstate(s->c, fresh, again, size)) != fmi2OK) __builtin_trap();
            for (i = 0; i < size; i++) {
                if (again[i] != blob[i]) {
                    if (first == size) first = i;
                    last = i;
                }
            }
            if (first < size && last - first >= sizeof(int)) __builtin_trap();
            free(again);
        }
        if (CALL(fmi2FreeFMUstate(s->c, &fresh)) != fmi2OK) __builtin_trap();
        break;
    }
    case 6: {
        /* deserialize the last blob, mutated and/or truncated by the fuzzer */
        fmi2Byte *copy;
        size_t n = blob_size;
        if (!blob) break;
        copy = (fmi2Byte *)malloc(n ? n : 1);
        memcpy(copy, blob, n);
        while (u8(b) & 1) {
            const size_t at = (size_t)u32(b) % (n ? n : 1);
            if (n) copy[at] = u8(b);
        }
        if (op & 0x08) n = (size_t)u32(b) % (blob_size + 8);
        CALL(fmi2DeSerializeFMUstate(s->c, copy, n <= blob_size ? n : blob_size,
                                     &s->states[k]));
        free(copy);
        break;
    }
    default: {
        /* deserialize random bytes of a plausible size */
        fmi2Byte junk[512];
        size_t n = u8(b) * 2u, i;
        for (i = 0; i < n; i++) junk[i] = u8(b);
        CALL(fmi2DeSerializeFMUstate(s->c, junk, n, &s->states[k]));
    }
    }
}

/* Sets an Integer/Enumeration variable by name if the model has it. */
static void set_int_by_name(Slot *s, const char *name, int value)
{
    fmi2ValueReference vr;
    for (vr = 0; vr < (fmi2ValueReference)N_VARIABLES; vr++) {
        if (!strcmp(MODEL_VARIABLES[vr].name, name)) {
            CALL(fmi2SetInteger(s->c, &vr, 1, &value));
            return;
        }
    }
}

static void do_misc(Bytes *b, Slot *s)
{
    static const char *const CATS[] = {"logEvents", "logStatusWarning", "logStatusDiscard",
                                       "logStatusError", "logStatusFatal", "logFmiCalls",
                                       "logStatistics", "logAll", "bogus", NULL};
    const uint8_t op = u8(b);
    switch (op % 10) {
    case 0: {
        fmi2String cats[4];
        const size_t n = u8(b) % 5;
        size_t i;
        for (i = 0; i < n; i++) cats[i] = CATS[u8(b) % (sizeof(CATS) / sizeof(CATS[0]))];
        CALL(fmi2SetDebugLogging(s->c, (op & 0x10) ? fmi2True : fmi2False, n,
                                 (op & 0x20) ? NULL : cats));
        break;
    }
    case 1:
        CALL(fmi2SetupExperiment(s->c, op & 0x10, real_value(b), (op & 0x20) ? real_value(b) : 0.0,
                                 op & 0x40, real_value(b)));
        if (!(op & 0x20)) s->t = 0.0;
        break;
    case 2: CALL(fmi2EnterInitializationMode(s->c)); break;
    case 3: CALL(fmi2ExitInitializationMode(s->c)); break;
    case 4: CALL(fmi2Terminate(s->c)); break;
    case 5:
        if (CALL(fmi2Reset(s->c)) == fmi2OK) s->t = 0.0;
        break;
    case 6: CALL(fmi2CancelStep(s->c)); break;
    case 7: {
        fmi2Status st;
        fmi2Real r;
        fmi2Integer i;
        fmi2Boolean bo;
        fmi2String str;
        const fmi2StatusKind kind = (fmi2StatusKind)(u8(b) % 6);
        switch (op >> 6) {
        case 0: CALL(fmi2GetStatus(s->c, kind, (op & 0x10) ? NULL : &st)); break;
        case 1:
            if (CALL(fmi2GetRealStatus(s->c, kind, &r)) == fmi2OK && kind == fmi2LastSuccessfulTime) {
                s->t = r;
            }
            break;
        case 2: CALL(fmi2GetIntegerStatus(s->c, kind, &i)); break;
        default:
            CALL(fmi2GetBooleanStatus(s->c, kind, &bo));
            CALL(fmi2GetStringStatus(s->c, kind, &str));
        }
        break;
    }
    default:
        /* the common start: a valid variant of the model, initialized, ready to step */
        if (op & 0x10) {
            const uint8_t v = u8(b);
            set_int_by_name(s, "frictionModel", 1 + v % 3);
            set_int_by_name(s, "frictionParameterization", 1 + (v >> 2) % 2);
            set_int_by_name(s, "threadType", 1 + (v >> 3) % 2);
            set_int_by_name(s, "caseDrive", 1 + (v >> 4) % 2);
            set_int_by_name(s, "fixedSteps", (v >> 5) % 4);   /* adaptive or 1..3 fixed steps */
        }
        /* no tolerance, or a loose or a tight one */
        CALL(fmi2SetupExperiment(s->c, (op & 0x60) != 0, (op & 0x20) ? 1e-4 : 1e-12, 0.0,
                                 fmi2False, 0.0));
        CALL(fmi2EnterInitializationMode(s->c));
        CALL(fmi2ExitInitializationMode(s->c));
        if (s->type == fmi2ModelExchange) CALL(fmi2EnterContinuousTimeMode(s->c));
        s->t = 0.0;
    }
}

#ifdef FUZZ_FMI3
#define CALL3(expr) ((fmi3Status)CALL((fmi2Status)(expr)))

/* What only FMI 3.0 has, straight at the fmi3 functions of the slot's instance. */
static void do_fmi3(Bytes *b, Slot *s)
{
    const fmi3Instance inst = fmu3_instance_of(s->c);
    fmi3ValueReference vr[FUZZ_MAX_VR];
    fmi3Float64 r[FUZZ_MAX_VR + 2];
    fmi3Int32 i32[FUZZ_MAX_VR + 2];
    fmi3Int64 i64[FUZZ_MAX_VR + 2];
    fmi3Boolean bo[FUZZ_MAX_VR + 2], e1, e2, e3, e4, e5;
    fmi3UInt8 u[FUZZ_MAX_VR + 2];
    fmi3String str[FUZZ_MAX_VR + 2];
    size_t sizes[FUZZ_MAX_VR + 2];
    fmi3Binary bins[FUZZ_MAX_VR + 2];
    const uint8_t op = u8(b);
    const size_t n = u8(b) % (FUZZ_MAX_VR + 1);
    const size_t nv = (op & 0x80) ? (size_t)(u8(b) % (FUZZ_MAX_VR + 3)) : n;  /* nValues */
    const int null_args = (op & 0x40) != 0;
    size_t i;
    for (i = 0; i < FUZZ_MAX_VR + 2; i++) {
        r[i] = real_value(b), i32[i] = int_value(b), i64[i] = int_value(b), bo[i] = u8(b) & 1;
        u[i] = u8(b), str[i] = "x", sizes[i] = 1, bins[i] = u;
    }
    for (i = 0; i < n; i++) vr[i] = value_reference(b);
    switch (op % 16) {
    case 0: CALL3(fmi3GetFloat64(inst, null_args ? NULL : vr, n, r, nv)); break;
    case 1: CALL3(fmi3SetFloat64(inst, vr, n, null_args ? NULL : r, nv)); break;
    case 2: CALL3(fmi3GetInt32(inst, vr, n, null_args ? NULL : i32, nv)); break;
    case 3: CALL3(fmi3SetInt64(inst, vr, n, i64, nv)); break;
    case 4: CALL3(fmi3GetInt64(inst, vr, n, null_args ? NULL : i64, nv)); break;
    case 5: CALL3(fmi3SetBoolean(inst, vr, n, bo, nv)); break;
    case 6: CALL3(fmi3GetUInt8(inst, vr, n, u, nv)); break;
    case 7: CALL3(fmi3SetString(inst, vr, n, str, nv)); break;
    case 8: CALL3(fmi3GetBinary(inst, vr, n, sizes, bins, nv)); break;
    case 9: CALL3(fmi3SetBinary(inst, vr, n, sizes, (const fmi3Binary *)bins, nv)); break;
    case 10: CALL3(fmi3GetClock(inst, vr, n, bo)); break;
    case 11: CALL3((op & 0x20) ? fmi3EnterConfigurationMode(inst) : fmi3ExitConfigurationMode(inst)); break;
    case 12: CALL3((op & 0x20) ? fmi3EnterEventMode(inst) : fmi3EnterStepMode(inst)); break;
    case 13: CALL3(fmi3UpdateDiscreteStates(inst, &e1, &e2, &e3, &e4, &e5, r)); break;
    case 14: {
        const double h = step_size(b);
        fmi3Float64 last = 0.0;
        if (CALL3(fmi3DoStep(inst, s->t, h, fmi3True, null_args ? NULL : &e1, &e2, &e3, &last))
            == fmi3OK) {
            s->t += h;
            if (!null_args && (e1 || e3)) __builtin_trap();   /* no events, no early return */
        }
        break;
    }
    default: CALL3(fmi3Reset(inst)); s->t = 0.0; break;
    }
}
#endif

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    Bytes b = {data, size, 0};
    int calls = 0, i;
#ifdef FUZZ_FMI3
    fz3_init();
#endif
    memset(slots, 0, sizeof(slots));
    blob = NULL;
    blob_size = 0;
    live_blocks = 0;
    /* every input starts with one initialized CS instance, so that short inputs reach the
     * stepping code; the fuzzer can free or replace it */
    {
        Slot *s = &slots[0];
        s->c = fmi2Instantiate("fuzz", fmi2CoSimulation, INSTANTIATION_TOKEN, NULL, &CALLBACKS,
                               fmi2False, fmi2False);
        if (!s->c) __builtin_trap();
        s->type = fmi2CoSimulation;
    }
    while (b.pos < b.size && calls++ < MAX_CALLS) {
        const uint8_t op = u8(&b);
        Slot *s = &slots[(op >> 5) % N_SLOTS];
        const int what = op & 0x1f;
        if (what == 0) {
            do_instantiate(&b, s);
            continue;
        }
        if (what == 1) {
            slot_free(s);
            continue;
        }
        if (!s->c) continue;
        silent = s->silent;
        switch (what) {
        case 2: case 3: case 4: do_set(&b, s, 0); break;      /* Real */
        case 5: do_set(&b, s, 1); break;                      /* Integer */
        case 6: do_set(&b, s, 2); break;                      /* Boolean */
        case 7: do_set(&b, s, 3); break;                      /* String */
        case 8: case 9: case 10: case 11: do_get(&b, s, what - 8); break;
        case 12: case 13: case 14: case 15: case 16: do_step(&b, s); break;
        case 17: do_replay(&b, s); break;
        case 18: case 19: case 20: case 21: do_me(&b, s); break;
        case 22: case 23: case 24: do_state(&b, s); break;
#ifdef FUZZ_FMI3
        case 25: case 26: do_fmi3(&b, s); break;
#endif
        default: do_misc(&b, s); break;
        }
    }
    for (i = 0; i < N_SLOTS; i++) {
        silent = slots[i].silent;
        slot_free(&slots[i]);
    }
    free(blob);
    blob = NULL;
    if (live_blocks != 0) __builtin_trap();
    /* calls without an instance must not crash either */
    fmi2FreeInstance(NULL);
#ifdef FUZZ_FMI3
    if (fmi3DoStep(NULL, 0.0, 1.0, fmi3True, NULL, NULL, NULL, NULL) != fmi3Error) __builtin_trap();
#else
    if (fmi2DoStep(NULL, 0.0, 1.0, fmi2True) != fmi2Error) __builtin_trap();
#endif
    return 0;
}
