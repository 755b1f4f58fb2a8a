/*
 * The shared FMI 2.0 layer of the WormGear FMUs: every fmi2 function of Model Exchange and
 * Co-Simulation, implemented once against the model contract of fmu/include/model.h.
 *
 * What lives here:
 *   - the instance (struct ModelEnv) and its life cycle, with the FMI 2.0 state machine
 *     enforced by a bit mask of allowed states per function;
 *   - logging through the host's logger callback, filtered by the debug categories;
 *   - generic get/set by value reference through MODEL_VARIABLES, with the causality and
 *     variability rules and lazy re-evaluation of the model;
 *   - FMU state get/set/serialize (plain copies of value fields, never of pointers);
 *   - fmi2DoStep on top of the integrator in cosim_solver.c.
 *
 * Conventions: a call that is rejected (illegal in the current state, bad argument) returns
 * fmi2Error, logs why, and changes nothing, so the instance stays usable. A failure of the
 * model itself (invalid parameters, evaluation failed) puts the instance into the error
 * state, from which fmi2Reset, fmi2SetFMUstate, the getters and fmi2FreeInstance remain.
 * There is no global mutable state: everything belongs to an instance.
 */
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"
#include "cosim_solver.h"

/* ------------------------------------------------------------------------------------ */
/* Instance states (one bit each) and the sets of states in which a function is legal     */
/* ------------------------------------------------------------------------------------ */

enum {
    WGL_START_END          = 1 << 0,
    WGL_INSTANTIATED       = 1 << 1,
    WGL_INITIALIZATION     = 1 << 2,
    WGL_EVENT_MODE         = 1 << 3,   /* Model Exchange */
    WGL_CONTINUOUS_TIME    = 1 << 4,   /* Model Exchange */
    WGL_STEP_COMPLETE      = 1 << 5,   /* Co-Simulation */
    WGL_STEP_IN_PROGRESS   = 1 << 6,   /* Co-Simulation (never entered: steps are synchronous) */
    WGL_STEP_FAILED        = 1 << 7,   /* Co-Simulation, after fmi2DoStep returned fmi2Discard */
    WGL_STEP_CANCELED      = 1 << 8,   /* Co-Simulation (never entered) */
    WGL_TERMINATED         = 1 << 9,
    WGL_ERROR              = 1 << 10
};

#define WGL_N_STATE_BITS 11

static const char *const wgl_state_names[WGL_N_STATE_BITS] = {
    "StartAndEnd", "Instantiated", "InitializationMode", "EventMode", "ContinuousTimeMode",
    "StepComplete", "StepInProgress", "StepFailed", "StepCanceled", "Terminated", "Error"
};

/* every state in which an instance exists and is usable */
#define WGL_ALIVE (WGL_INSTANTIATED | WGL_INITIALIZATION | WGL_EVENT_MODE | WGL_CONTINUOUS_TIME \
                   | WGL_STEP_COMPLETE | WGL_STEP_FAILED | WGL_STEP_CANCELED | WGL_TERMINATED \
                   | WGL_ERROR)

#define WGL_MASK_GET (WGL_INITIALIZATION | WGL_EVENT_MODE | WGL_CONTINUOUS_TIME \
                      | WGL_STEP_COMPLETE | WGL_STEP_FAILED | WGL_STEP_CANCELED \
                      | WGL_TERMINATED | WGL_ERROR)
#define WGL_MASK_SET_REAL (WGL_INSTANTIATED | WGL_INITIALIZATION | WGL_EVENT_MODE \
                           | WGL_CONTINUOUS_TIME | WGL_STEP_COMPLETE)
#define WGL_MASK_SET_DISCRETE (WGL_INSTANTIATED | WGL_INITIALIZATION | WGL_EVENT_MODE \
                               | WGL_STEP_COMPLETE)
#define WGL_MASK_TERMINATE (WGL_EVENT_MODE | WGL_CONTINUOUS_TIME | WGL_STEP_COMPLETE \
                            | WGL_STEP_FAILED | WGL_STEP_CANCELED)
#define WGL_MASK_ME_EVAL (WGL_INITIALIZATION | WGL_EVENT_MODE | WGL_CONTINUOUS_TIME \
                          | WGL_TERMINATED | WGL_ERROR)
#define WGL_MASK_CS_STATUS (WGL_STEP_COMPLETE | WGL_STEP_IN_PROGRESS | WGL_STEP_FAILED \
                            | WGL_STEP_CANCELED | WGL_TERMINATED)

/* the states an instance of each interface can be in (checked when a state is restored) */
#define WGL_ME_STATES (WGL_INSTANTIATED | WGL_INITIALIZATION | WGL_EVENT_MODE \
                       | WGL_CONTINUOUS_TIME | WGL_TERMINATED | WGL_ERROR)
#define WGL_CS_STATES (WGL_INSTANTIATED | WGL_INITIALIZATION | WGL_STEP_COMPLETE \
                       | WGL_STEP_FAILED | WGL_STEP_CANCELED | WGL_TERMINATED | WGL_ERROR)

/* which interface a function belongs to */
enum { WGL_FOR_BOTH, WGL_FOR_ME, WGL_FOR_CS };

/* ------------------------------------------------------------------------------------ */
/* Log categories (the model description declares exactly these)                         */
/* ------------------------------------------------------------------------------------ */

enum {
    WGL_LOG_EVENTS, WGL_LOG_WARNING, WGL_LOG_DISCARD, WGL_LOG_ERROR, WGL_LOG_FATAL, WGL_LOG_CALLS,
    WGL_LOG_STATISTICS, WGL_LOG_ALL,
    WGL_N_CATEGORIES
};

static const char *const wgl_category_names[WGL_N_CATEGORIES] = {
    "logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal",
    "logFmiCalls", "logStatistics", "logAll"
};

#define WGL_ALL_CATEGORIES ((1u << WGL_N_CATEGORIES) - 1u)
/* what loggingOn = true at instantiation enables: events and statuses, not the per-call
 * messages (a host asks for those by name, logFmiCalls and logStatistics, or with logAll) */
#define WGL_DEFAULT_CATEGORIES (WGL_ALL_CATEGORIES & ~((1u << WGL_LOG_CALLS) \
                                | (1u << WGL_LOG_STATISTICS) | (1u << WGL_LOG_ALL)))
#define WGL_MSG_LEN 1024

/* ------------------------------------------------------------------------------------ */
/* The instance                                                                           */
/* ------------------------------------------------------------------------------------ */

#define WGL_INSTANCE_MAGIC 0x57474931u   /* "WGI1" */
#define WGL_STATE_MAGIC    0x57475331u   /* "WGS1" */
#define WGL_SERIAL_VERSION 5u

/* The value part of an instance: everything that determines its future, and nothing else.
 * An FMU state is a copy of exactly this. */
typedef struct {
    unsigned int mode;            /* one WGL_* state bit */
    int dirty;                    /* inputs, states, time or parameters changed since the
                                     last model_evaluate */
    int params_valid;             /* parameters passed model_validate since they changed */
    int stiff;                    /* Co-Simulation: 1 while the integrator uses its implicit
                                     method (it switches by itself) */
    double time;
    double last_successful_time;  /* Co-Simulation: end of the last completed step */
    double h_hint;                /* Co-Simulation: the integrator's next step proposal */
    double tolerance;             /* Co-Simulation: the integrator's error tolerance */
    ModelData data;
    /* Model Exchange: the Real inputs when the current integrator step began, and whether
     * the integrator's evaluations within it saw them change (a host that sets inputs
     * continuously) or not (a host that holds them and changes them between steps) */
    double step_inputs[N_REAL_INPUTS > 0 ? N_REAL_INPUTS : 1];
    int inputs_varied;
    int restart_due;              /* a step event for an input jump awaits its event update */
    int stiff_streak;             /* Co-Simulation: the integrator's count of steps towards a
                                     change of method, carried across calls */
} WglValues;

struct ModelEnv {
    uint32_t magic;
    fmi2Type type;
    fmi2CallbackFunctions cb;     /* a copy: the host's struct need not outlive the call */
    char *name;
    unsigned int log_mask;        /* enabled categories, bit i for wgl_category_names[i] */
    int capture;                  /* 1 while the integrator runs: hold model_error messages */
    int captured;
    char captured_msg[WGL_MSG_LEN];
    WglValues v;
    CosimWork work;
    /* Co-Simulation work statistics (logStatistics), since instantiation or reset */
    long stat_steps;
    long stat_max_evaluations;    /* the most model evaluations one fmi2DoStep took */
    double stat_max_evaluations_time;
};

/* An FMU state handed to the host. */
typedef struct {
    uint32_t magic;
    uint32_t type;
    uint64_t token_hash;
    uint64_t values_size;
    WglValues v;
} WglState;

/* Header of a serialized FMU state; followed by the instantiation token (token_len bytes,
 * no terminator) and then the bytes of WglValues. */
typedef struct {
    char magic[8];                /* "WGFMI2S" */
    uint32_t version;
    uint32_t type;
    uint64_t total_size;
    uint64_t values_size;
    uint32_t n_states;
    uint32_t n_variables;
    uint32_t token_len;
    uint32_t reserved;
} WglSerialHeader;

static const char wgl_serial_magic[8] = { 'W', 'G', 'F', 'M', 'I', '2', 'S', '\0' };

/* ------------------------------------------------------------------------------------ */
/* Logging                                                                                */
/* ------------------------------------------------------------------------------------ */

/* Pass one finished message to the logger. The logger treats its message as a printf
 * format, so a literal '%' is doubled. */
static void wgl_emit(const fmi2CallbackFunctions *cb, const char *name, fmi2Status status,
                     int category, const char *text)
{
    char escaped[2 * WGL_MSG_LEN];
    size_t i, j = 0;
    if (cb == NULL || cb->logger == NULL) return;
    for (i = 0; text[i] != '\0' && j + 2 < sizeof(escaped); i++) {
        if (text[i] == '%') escaped[j++] = '%';
        escaped[j++] = text[i];
    }
    escaped[j] = '\0';
    cb->logger(cb->componentEnvironment, name != NULL ? name : "?", status,
               wgl_category_names[category], escaped);
}

/* A message that explains a failing status (discard, error, fatal) always goes out;
 * others only when their category is enabled. */
static int wgl_logs(const ModelEnv *inst, fmi2Status status, int category)
{
    if (inst->cb.logger == NULL) return 0;
    if (status >= fmi2Discard) return 1;
    return (inst->log_mask & ((1u << category) | (1u << WGL_LOG_ALL))) != 0;
}

static void wgl_vlog(ModelEnv *inst, fmi2Status status, int category, const char *format,
                     va_list args)
{
    char text[WGL_MSG_LEN];
    if (!wgl_logs(inst, status, category)) return;
    vsnprintf(text, sizeof(text), format, args);
    wgl_emit(&inst->cb, inst->name, status, category, text);
}

static void wgl_log(ModelEnv *inst, fmi2Status status, int category, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

static void wgl_log(ModelEnv *inst, fmi2Status status, int category, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    wgl_vlog(inst, status, category, format, args);
    va_end(args);
}

/* Log an error and return fmi2Error (the instance state is left as it is). */
static fmi2Status wgl_error(ModelEnv *inst, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

static fmi2Status wgl_error(ModelEnv *inst, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    wgl_vlog(inst, fmi2Error, WGL_LOG_ERROR, format, args);
    va_end(args);
    return fmi2Error;
}

void model_error(ModelEnv *env, const char *format, ...)
{
    va_list args;
    if (env == NULL || env->magic != WGL_INSTANCE_MAGIC) return;
    va_start(args, format);
    if (env->capture) {
        /* inside the integrator a failed trial stage may be cured by a smaller step:
         * keep the latest message and decide later whether it is reported */
        vsnprintf(env->captured_msg, sizeof(env->captured_msg), format, args);
        env->captured = 1;
    } else {
        wgl_vlog(env, fmi2Error, WGL_LOG_ERROR, format, args);
    }
    va_end(args);
}

void model_info(ModelEnv *env, const char *format, ...)
{
    va_list args;
    if (env == NULL || env->magic != WGL_INSTANCE_MAGIC || env->capture) return;
    va_start(args, format);
    wgl_vlog(env, fmi2OK, WGL_LOG_EVENTS, format, args);
    va_end(args);
}

static const char *wgl_state_name(unsigned int mode)
{
    int i;
    for (i = 0; i < WGL_N_STATE_BITS; i++) {
        if (mode == (1u << i)) return wgl_state_names[i];
    }
    return "(invalid)";
}

/* Entry check of every function with an instance: interface and call sequence. */
static int wgl_enter(ModelEnv *inst, const char *fn, unsigned int allowed, int iface)
{
    if (wgl_logs(inst, fmi2OK, WGL_LOG_CALLS)) {
        wgl_log(inst, fmi2OK, WGL_LOG_CALLS, "%s (state %s)", fn, wgl_state_name(inst->v.mode));
    }
    if (iface == WGL_FOR_ME && inst->type != fmi2ModelExchange) {
        wgl_error(inst, "%s: only available for Model Exchange; this is a Co-Simulation "
                  "instance.", fn);
        return 0;
    }
    if (iface == WGL_FOR_CS && inst->type != fmi2CoSimulation) {
        wgl_error(inst, "%s: only available for Co-Simulation; this is a Model Exchange "
                  "instance.", fn);
        return 0;
    }
    if ((inst->v.mode & allowed) == 0) {
        char list[512];
        size_t len = 0;
        int i;
        unsigned int shown = allowed
            & (inst->type == fmi2ModelExchange ? WGL_ME_STATES : WGL_CS_STATES);
        list[0] = '\0';
        for (i = 0; i < WGL_N_STATE_BITS; i++) {
            if ((shown & (1u << i)) && len + 32 < sizeof(list)) {
                len += (size_t)snprintf(list + len, sizeof(list) - len, "%s%s",
                                        len ? ", " : "", wgl_state_names[i]);
            }
        }
        wgl_error(inst, "%s: illegal call sequence: not allowed in state %s (allowed in: %s).",
                  fn, wgl_state_name(inst->v.mode), len ? list : "no reachable state");
        return 0;
    }
    return 1;
}

static ModelEnv *wgl_instance(fmi2Component c)
{
    ModelEnv *inst = (ModelEnv *)c;
    if (inst == NULL || inst->magic != WGL_INSTANCE_MAGIC) return NULL;
    return inst;
}

/* Common prologue: resolve the instance and check the call sequence. */
#define WGL_BEGIN(fn, allowed, iface) \
    ModelEnv *inst = wgl_instance(c); \
    if (inst == NULL) return fmi2Error; \
    if (!wgl_enter(inst, fn, allowed, iface)) return fmi2Error

/* ------------------------------------------------------------------------------------ */
/* Model evaluation                                                                       */
/* ------------------------------------------------------------------------------------ */

static void wgl_reset_values(ModelEnv *inst)
{
    memset(&inst->v, 0, sizeof(inst->v));
    model_set_start_values(&inst->v.data);
    inst->v.tolerance = COSIM_DEFAULT_TOLERANCE;
    inst->stat_steps = 0;
    inst->stat_max_evaluations = 0;
    inst->stat_max_evaluations_time = 0.0;
    inst->v.mode = WGL_INSTANTIATED;
    inst->v.dirty = 1;
    inst->v.params_valid = 0;
}

/* The model failed: the instance enters the error state. */
static fmi2Status wgl_model_failed(ModelEnv *inst, const char *fn, const char *what)
{
    inst->v.mode = WGL_ERROR;
    return wgl_error(inst, "%s: %s at t = %.17g; the instance is now in the error state "
                     "(fmi2Reset, fmi2SetFMUstate or fmi2FreeInstance).", fn, what,
                     inst->v.time);
}

/* Model Exchange, in event or continuous-time mode: the model has no solution at the
 * time, states and inputs the host gave (an integrator's trial point, say). The instance
 * stays as it was, so the host can retry elsewhere (FMI 2.0: fmi2Discard). */
static fmi2Status wgl_model_discarded(ModelEnv *inst, const char *fn)
{
    wgl_log(inst, fmi2Discard, WGL_LOG_DISCARD, "%s: the model has no solution at t = %.17g "
            "with the states and inputs given (see above); try another point, e.g. a "
            "smaller integrator step.", fn, inst->v.time);
    return fmi2Discard;
}

/* 1 if a Real input differs from its value when the current integrator step began. */
static int wgl_inputs_moved(const WglValues *v)
{
    int i;
    for (i = 0; i < N_REAL_INPUTS; i++) {
        const double u = *(const double *)((const char *)&v->data + MODEL_REAL_INPUTS[i]);
        if (u != v->step_inputs[i]) return 1;
    }
    return 0;
}

/* A new integrator step begins (after an event, or a completed step) with these inputs. */
static void wgl_begin_integrator_step(WglValues *v)
{
    int i;
    for (i = 0; i < N_REAL_INPUTS; i++) {
        v->step_inputs[i] = *(const double *)((const char *)&v->data + MODEL_REAL_INPUTS[i]);
    }
    v->inputs_varied = 0;
}

/* The parameters: the model's, and the one of the co-simulation integrator. */
static int wgl_validate(ModelEnv *inst)
{
    int bad = model_validate(inst, &inst->v.data);
    const int steps = inst->v.data.fixedSteps;
    if (!(steps >= 0 && steps <= COSIM_FIXED_STEPS_MAX)) {
        model_error(inst, "Parameter fixedSteps = %d is out of range: 0 (the adaptive, "
                    "error-controlled integrator) or 1 to %d (internal steps per communication "
                    "step of the fixed-step real-time method).", steps, COSIM_FIXED_STEPS_MAX);
        bad++;
    }
    return bad;
}

/* Bring every output, local and derivative up to date (lazy evaluation). The model is
 * never evaluated with parameters that have not passed model_validate. */
static fmi2Status wgl_update(ModelEnv *inst, const char *fn)
{
    if (!inst->v.params_valid) {
        if (wgl_validate(inst) != 0) {
            return wgl_model_failed(inst, fn, "invalid parameter values (see above)");
        }
        inst->v.params_valid = 1;
    }
    if (!inst->v.dirty) return fmi2OK;
    if (inst->v.mode & (WGL_INSTANTIATED | WGL_INITIALIZATION)) {
        /* before initialization is complete the states follow from the parameters */
        if (model_initialize(inst, &inst->v.data) != 0) {
            return wgl_model_failed(inst, fn, "the model could not be initialized");
        }
    }
    if ((inst->v.mode & WGL_CONTINUOUS_TIME) && !inst->v.inputs_varied) {
        inst->v.inputs_varied = wgl_inputs_moved(&inst->v);
    }
    if (model_evaluate(inst, &inst->v.data) != 0) {
        if (inst->v.mode & (WGL_EVENT_MODE | WGL_CONTINUOUS_TIME)) {
            return wgl_model_discarded(inst, fn);
        }
        return wgl_model_failed(inst, fn, "the model could not be evaluated");
    }
    inst->v.dirty = 0;
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------ */
/* Value references                                                                       */
/* ------------------------------------------------------------------------------------ */

enum { WGL_KIND_REAL, WGL_KIND_INTEGER, WGL_KIND_BOOLEAN };

static const char *const wgl_kind_names[3] = { "Real", "Integer", "Boolean" };

static const char *wgl_type_name(VariableType t)
{
    switch (t) {
    case VT_REAL: return "Real";
    case VT_INTEGER: return "Integer";
    case VT_BOOLEAN: return "Boolean";
    case VT_ENUMERATION: return "Enumeration";
    }
    return "(unknown)";
}

static int wgl_kind_matches(VariableType t, int kind)
{
    switch (kind) {
    case WGL_KIND_REAL: return t == VT_REAL;
    case WGL_KIND_INTEGER: return t == VT_INTEGER || t == VT_ENUMERATION;
    case WGL_KIND_BOOLEAN: return t == VT_BOOLEAN;
    }
    return 0;
}

/* The variable of a value reference, or NULL (logged) if out of range or of another type. */
static const VariableInfo *wgl_variable(ModelEnv *inst, const char *fn,
                                        fmi2ValueReference vr, int kind)
{
    const VariableInfo *v;
    if (vr >= (fmi2ValueReference)N_VARIABLES) {
        wgl_error(inst, "%s: value reference %u is out of range (the model has %d variables, "
                  "0..%d).", fn, vr, (int)N_VARIABLES, (int)N_VARIABLES - 1);
        return NULL;
    }
    v = &MODEL_VARIABLES[vr];
    if (!wgl_kind_matches(v->type, kind)) {
        wgl_error(inst, "%s: variable '%s' (value reference %u) is of type %s, not %s.",
                  fn, v->name, vr, wgl_type_name(v->type), wgl_kind_names[kind]);
        return NULL;
    }
    return v;
}

/* The check of wgl_variable without its message, cheap enough for every element of a get
 * or set: wgl_variable logs the error where this fails. */
static int wgl_variable_ok(fmi2ValueReference vr, int kind)
{
    static const int kind_of_type[4] = {   /* indexed by VariableType */
        WGL_KIND_REAL, WGL_KIND_INTEGER, WGL_KIND_BOOLEAN, WGL_KIND_INTEGER };
    return vr < (fmi2ValueReference)N_VARIABLES && kind_of_type[MODEL_VARIABLES[vr].type] == kind;
}

/* Why the host may not set v now, or NULL if it may. */
static const char *wgl_not_settable(const ModelEnv *inst, const VariableInfo *v)
{
    const unsigned int mode = inst->v.mode;
    if (v->variability == VA_CONSTANT) return "it is a constant";
    switch (v->causality) {
    case CA_PARAMETER:
        if (v->variability == VA_TUNABLE) {
            if (mode & (WGL_INSTANTIATED | WGL_INITIALIZATION | WGL_EVENT_MODE
                        | WGL_STEP_COMPLETE)) return NULL;
            return "a tunable parameter can only be set before initialization ends, in event "
                   "mode or between communication steps";
        }
        if (mode & (WGL_INSTANTIATED | WGL_INITIALIZATION)) return NULL;
        return "a fixed parameter can only be set before fmi2ExitInitializationMode";
    case CA_INPUT:
        if (mode & (WGL_INSTANTIATED | WGL_INITIALIZATION | WGL_EVENT_MODE
                    | WGL_CONTINUOUS_TIME | WGL_STEP_COMPLETE)) return NULL;
        return "inputs cannot be set in this state";
    case CA_CALCULATED_PARAMETER:
        return "it is a calculated parameter";
    case CA_OUTPUT:
        /* FMI 2.0.4 3.2.3 (the table's footnote) and FMI 3.0 3.2.1: a Model Exchange host
         * may set a continuous-time state in Continuous-Time Mode, as with
         * fmi2SetContinuousStates */
        if (v->is_state && inst->type == fmi2ModelExchange && (mode & WGL_CONTINUOUS_TIME)) {
            return NULL;
        }
        if (v->is_state) {
            return "it is an output (a state: Model Exchange hosts set it in Continuous-Time "
                   "Mode, or with fmi2SetContinuousStates)";
        }
        return "it is an output";
    case CA_LOCAL:
        return v->is_derivative ? "it is a state derivative" : "it is a local variable";
    }
    return "its causality is unknown";
}

static fmi2Status wgl_get(ModelEnv *inst, const char *fn, const fmi2ValueReference vr[],
                          size_t nvr, void *values, int kind)
{
    size_t i;
    fmi2Status status;
    const char *base;
    if (nvr == 0) return fmi2OK;
    if (vr == NULL || values == NULL) {
        return wgl_error(inst, "%s: the arguments vr and value must not be NULL when nvr = %lu.",
                         fn, (unsigned long)nvr);
    }
    for (i = 0; i < nvr; i++) {
        if (!wgl_variable_ok(vr[i], kind)) {
            wgl_variable(inst, fn, vr[i], kind);
            return fmi2Error;
        }
    }
    status = wgl_update(inst, fn);
    if (status != fmi2OK) return status;
    base = (const char *)&inst->v.data;
    if (kind == WGL_KIND_REAL) {
        for (i = 0; i < nvr; i++) {
            memcpy((fmi2Real *)values + i, base + MODEL_VARIABLES[vr[i]].offset, sizeof(double));
        }
        return fmi2OK;
    }
    for (i = 0; i < nvr; i++) {
        int x;
        memcpy(&x, base + MODEL_VARIABLES[vr[i]].offset, sizeof(int));
        if (kind == WGL_KIND_BOOLEAN) x = x ? fmi2True : fmi2False;
        ((fmi2Integer *)values)[i] = x;
    }
    return fmi2OK;
}

static fmi2Status wgl_set(ModelEnv *inst, const char *fn, const fmi2ValueReference vr[],
                          size_t nvr, const void *values, int kind)
{
    size_t i;
    char *base;
    if (nvr == 0) return fmi2OK;
    if (vr == NULL || values == NULL) {
        return wgl_error(inst, "%s: the arguments vr and value must not be NULL when nvr = %lu.",
                         fn, (unsigned long)nvr);
    }
    /* check everything first, so that a rejected call changes nothing */
    for (i = 0; i < nvr; i++) {
        const VariableInfo *v = wgl_variable_ok(vr[i], kind) ? &MODEL_VARIABLES[vr[i]]
                                                             : wgl_variable(inst, fn, vr[i], kind);
        const char *why;
        if (v == NULL) return fmi2Error;
        why = wgl_not_settable(inst, v);
        if (why != NULL) {
            return wgl_error(inst, "%s: variable '%s' (value reference %u) cannot be set in "
                             "state %s: %s.", fn, v->name, vr[i],
                             wgl_state_name(inst->v.mode), why);
        }
        if (kind == WGL_KIND_REAL && !isfinite(((const fmi2Real *)values)[i])) {
            return wgl_error(inst, "%s: variable '%s' (value reference %u) cannot be set to %g: "
                             "the value must be finite.", fn, v->name, vr[i],
                             ((const fmi2Real *)values)[i]);
        }
    }
    base = (char *)&inst->v.data;
    for (i = 0; i < nvr; i++) {
        const VariableInfo *v = &MODEL_VARIABLES[vr[i]];
        if (kind == WGL_KIND_REAL) {
            double x = ((const fmi2Real *)values)[i];
            memcpy(base + v->offset, &x, sizeof(double));
            if (wgl_logs(inst, fmi2OK, WGL_LOG_CALLS)) {
                wgl_log(inst, fmi2OK, WGL_LOG_CALLS, "%s: %s = %.17g", fn, v->name, x);
            }
        } else {
            int x = ((const fmi2Integer *)values)[i];
            if (kind == WGL_KIND_BOOLEAN) x = x ? 1 : 0;
            memcpy(base + v->offset, &x, sizeof(int));
            if (wgl_logs(inst, fmi2OK, WGL_LOG_CALLS)) {
                wgl_log(inst, fmi2OK, WGL_LOG_CALLS, "%s: %s = %d", fn, v->name, x);
            }
        }
        if (v->causality == CA_PARAMETER) inst->v.params_valid = 0;
    }
    inst->v.dirty = 1;
    return fmi2OK;
}

/* A sanity check of the generated variable table, once per instantiation. */
static const char *wgl_table_problem(void)
{
    int i;
    for (i = 0; i < (int)N_VARIABLES; i++) {
        const VariableInfo *v = &MODEL_VARIABLES[i];
        size_t size = (v->type == VT_REAL) ? sizeof(double) : sizeof(int);
        if (v->vr != (unsigned int)i) return "a value reference differs from its row index";
        if (v->offset > sizeof(ModelData) || sizeof(ModelData) - v->offset < size) {
            return "a field offset lies outside ModelData";
        }
        if (v->offset % size != 0) return "a field offset is misaligned";
    }
    return NULL;
}

/* ------------------------------------------------------------------------------------ */
/* Common functions                                                                       */
/* ------------------------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void)
{
    return fmi2TypesPlatform;
}

const char *fmi2GetVersion(void)
{
    return fmi2Version;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    size_t i;
    unsigned int mask;
    WGL_BEGIN("fmi2SetDebugLogging", WGL_ALIVE, WGL_FOR_BOTH);
    if (nCategories == 0) {
        inst->log_mask = loggingOn ? WGL_ALL_CATEGORIES : 0u;
        return fmi2OK;
    }
    if (categories == NULL) {
        return wgl_error(inst, "fmi2SetDebugLogging: categories must not be NULL when "
                         "nCategories = %lu.", (unsigned long)nCategories);
    }
    mask = inst->log_mask;
    for (i = 0; i < nCategories; i++) {
        int k, found = -1;
        if (categories[i] == NULL) {
            return wgl_error(inst, "fmi2SetDebugLogging: categories[%lu] is NULL.",
                             (unsigned long)i);
        }
        for (k = 0; k < WGL_N_CATEGORIES; k++) {
            if (strcmp(categories[i], wgl_category_names[k]) == 0) found = k;
        }
        if (found < 0) {
            return wgl_error(inst, "fmi2SetDebugLogging: unknown log category '%s' (known: "
                             "logEvents, logStatusWarning, logStatusDiscard, logStatusError, "
                             "logStatusFatal, logFmiCalls, logStatistics, logAll).", categories[i]);
        }
        {
            unsigned int bits = (found == WGL_LOG_ALL) ? WGL_ALL_CATEGORIES : (1u << found);
            if (loggingOn) mask |= bits; else mask &= ~bits;
        }
    }
    inst->log_mask = mask;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    const char *problem;
    ModelEnv *inst;
    size_t len;
    char text[WGL_MSG_LEN];

    (void)fmuResourceLocation;   /* the FMUs need no resources */
    (void)visible;
    if (functions == NULL) return NULL;   /* no logger to tell */

    if (functions->allocateMemory == NULL || functions->freeMemory == NULL) {
        wgl_emit(functions, instanceName, fmi2Error, WGL_LOG_ERROR,
                 "fmi2Instantiate: the callbacks allocateMemory and freeMemory must not be "
                 "NULL.");
        return NULL;
    }
    if (instanceName == NULL || instanceName[0] == '\0') {
        wgl_emit(functions, instanceName, fmi2Error, WGL_LOG_ERROR,
                 "fmi2Instantiate: instanceName must be a non-empty string.");
        return NULL;
    }
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        snprintf(text, sizeof(text), "fmi2Instantiate: unknown fmuType %d (expected "
                 "fmi2ModelExchange = 0 or fmi2CoSimulation = 1).", (int)fmuType);
        wgl_emit(functions, instanceName, fmi2Error, WGL_LOG_ERROR, text);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, INSTANTIATION_TOKEN) != 0) {
        snprintf(text, sizeof(text), "fmi2Instantiate: the GUID '%.200s' does not match "
                 "this FMU (%s, GUID %s).", fmuGUID ? fmuGUID : "(NULL)",
                 MODEL_IDENTIFIER_STRING, INSTANTIATION_TOKEN);
        wgl_emit(functions, instanceName, fmi2Error, WGL_LOG_ERROR, text);
        return NULL;
    }
    problem = wgl_table_problem();
    if (problem != NULL) {
        snprintf(text, sizeof(text), "fmi2Instantiate: the variable table of this FMU is "
                 "inconsistent: %s.", problem);
        wgl_emit(functions, instanceName, fmi2Fatal, WGL_LOG_FATAL, text);
        return NULL;
    }

    inst = (ModelEnv *)functions->allocateMemory(1, sizeof(ModelEnv));
    if (inst == NULL) {
        wgl_emit(functions, instanceName, fmi2Error, WGL_LOG_ERROR,
                 "fmi2Instantiate: out of memory.");
        return NULL;
    }
    memset(inst, 0, sizeof(*inst));
    len = strlen(instanceName);
    inst->name = (char *)functions->allocateMemory(len + 1, 1);
    if (inst->name == NULL) {
        functions->freeMemory(inst);
        wgl_emit(functions, instanceName, fmi2Error, WGL_LOG_ERROR,
                 "fmi2Instantiate: out of memory.");
        return NULL;
    }
    memcpy(inst->name, instanceName, len + 1);
    inst->magic = WGL_INSTANCE_MAGIC;
    inst->type = fmuType;
    inst->cb = *functions;
    inst->log_mask = loggingOn ? WGL_DEFAULT_CATEGORIES : 0u;
    wgl_reset_values(inst);
    wgl_log(inst, fmi2OK, WGL_LOG_EVENTS, "fmi2Instantiate: %s instance of %s created.",
            fmuType == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation",
            MODEL_IDENTIFIER_STRING);
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    ModelEnv *inst = wgl_instance(c);
    fmi2CallbackFreeMemory release;
    if (inst == NULL) return;
    wgl_log(inst, fmi2OK, WGL_LOG_CALLS, "fmi2FreeInstance (state %s)",
            wgl_state_name(inst->v.mode));
    release = inst->cb.freeMemory;
    release(inst->name);
    inst->magic = 0;
    release(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    WGL_BEGIN("fmi2SetupExperiment", WGL_INSTANTIATED, WGL_FOR_BOTH);
    if (!isfinite(startTime)) {
        return wgl_error(inst, "fmi2SetupExperiment: startTime = %g must be finite.",
                         startTime);
    }
    if (stopTimeDefined && !(stopTime >= startTime)) {
        return wgl_error(inst, "fmi2SetupExperiment: stopTime = %g must not be less than "
                         "startTime = %g.", stopTime, startTime);
    }
    if (toleranceDefined) {
        if (!(tolerance >= 0.0 && tolerance < COSIM_TOLERANCE_MAX)) {
            return wgl_error(inst, "fmi2SetupExperiment: tolerance = %g is out of range: it "
                             "must be >= 0 and < %g (a relative tolerance).", tolerance,
                             COSIM_TOLERANCE_MAX);
        }
        inst->v.tolerance = fmax(tolerance, COSIM_TOLERANCE_FLOOR);
        if (inst->type == fmi2CoSimulation) {
            wgl_log(inst, fmi2OK, WGL_LOG_EVENTS, "fmi2SetupExperiment: the co-simulation "
                    "integrator uses the tolerance %g%s.", inst->v.tolerance,
                    tolerance < COSIM_TOLERANCE_FLOOR ? " (the least it can reach)" : "");
        }
    }
    inst->v.time = startTime;
    inst->v.last_successful_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    WGL_BEGIN("fmi2EnterInitializationMode", WGL_INSTANTIATED, WGL_FOR_BOTH);
    inst->v.mode = WGL_INITIALIZATION;
    inst->v.dirty = 1;
    wgl_log(inst, fmi2OK, WGL_LOG_EVENTS, "Entered initialization mode at t = %.17g.",
            inst->v.time);
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    static const char fn[] = "fmi2ExitInitializationMode";
    WGL_BEGIN(fn, WGL_INITIALIZATION, WGL_FOR_BOTH);
    if (wgl_validate(inst) != 0) {
        inst->v.params_valid = 0;
        return wgl_model_failed(inst, fn, "invalid parameter values (see above)");
    }
    inst->v.params_valid = 1;
    if (model_initialize(inst, &inst->v.data) != 0) {
        return wgl_model_failed(inst, fn, "the model could not be initialized");
    }
    if (model_evaluate(inst, &inst->v.data) != 0) {
        inst->v.dirty = 1;
        return wgl_model_failed(inst, fn, "the model could not be evaluated");
    }
    inst->v.dirty = 0;
    inst->v.last_successful_time = inst->v.time;
    inst->v.mode = (inst->type == fmi2ModelExchange) ? WGL_EVENT_MODE : WGL_STEP_COMPLETE;
    wgl_log(inst, fmi2OK, WGL_LOG_EVENTS, "Initialization complete at t = %.17g; now in %s.",
            inst->v.time, wgl_state_name(inst->v.mode));
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    WGL_BEGIN("fmi2Terminate", WGL_MASK_TERMINATE, WGL_FOR_BOTH);
    inst->v.mode = WGL_TERMINATED;
    wgl_log(inst, fmi2OK, WGL_LOG_EVENTS, "Terminated at t = %.17g.", inst->v.time);
    if (inst->type == fmi2CoSimulation) {
        wgl_log(inst, fmi2OK, WGL_LOG_STATISTICS, "fmi2Terminate: %ld communication steps; the "
                "most model evaluations in one step: %ld (the step from t = %.17g); method: %s.",
                inst->stat_steps, inst->stat_max_evaluations, inst->stat_max_evaluations_time,
                inst->v.data.fixedSteps > 0 ? "fixed-step SDIRK2 (fixedSteps)"
                                            : "adaptive, error-controlled");
    }
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    WGL_BEGIN("fmi2Reset", WGL_ALIVE, WGL_FOR_BOTH);
    wgl_reset_values(inst);
    wgl_log(inst, fmi2OK, WGL_LOG_EVENTS, "Reset: back to the start values.");
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------ */
/* Getting and setting variable values                                                   */
/* ------------------------------------------------------------------------------------ */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    WGL_BEGIN("fmi2GetReal", WGL_MASK_GET, WGL_FOR_BOTH);
    return wgl_get(inst, "fmi2GetReal", vr, nvr, value, WGL_KIND_REAL);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    WGL_BEGIN("fmi2GetInteger", WGL_MASK_GET, WGL_FOR_BOTH);
    return wgl_get(inst, "fmi2GetInteger", vr, nvr, value, WGL_KIND_INTEGER);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    WGL_BEGIN("fmi2GetBoolean", WGL_MASK_GET, WGL_FOR_BOTH);
    return wgl_get(inst, "fmi2GetBoolean", vr, nvr, value, WGL_KIND_BOOLEAN);
}

/* There are no String variables: any value reference names a variable of another type. */
static fmi2Status wgl_no_strings(ModelEnv *inst, const char *fn, const fmi2ValueReference vr[],
                                 size_t nvr, const void *value)
{
    if (nvr == 0) return fmi2OK;
    if (vr == NULL || value == NULL) {
        return wgl_error(inst, "%s: the arguments vr and value must not be NULL when nvr = %lu.",
                         fn, (unsigned long)nvr);
    }
    if (vr[0] >= (fmi2ValueReference)N_VARIABLES) {
        return wgl_error(inst, "%s: value reference %u is out of range (the model has %d "
                         "variables, 0..%d).", fn, vr[0], (int)N_VARIABLES,
                         (int)N_VARIABLES - 1);
    }
    return wgl_error(inst, "%s: variable '%s' (value reference %u) is of type %s, not String "
                     "(this FMU has no String variables).", fn, MODEL_VARIABLES[vr[0]].name,
                     vr[0], wgl_type_name(MODEL_VARIABLES[vr[0]].type));
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    WGL_BEGIN("fmi2GetString", WGL_MASK_GET, WGL_FOR_BOTH);
    return wgl_no_strings(inst, "fmi2GetString", vr, nvr, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    WGL_BEGIN("fmi2SetReal", WGL_MASK_SET_REAL, WGL_FOR_BOTH);
    return wgl_set(inst, "fmi2SetReal", vr, nvr, value, WGL_KIND_REAL);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    WGL_BEGIN("fmi2SetInteger", WGL_MASK_SET_DISCRETE, WGL_FOR_BOTH);
    return wgl_set(inst, "fmi2SetInteger", vr, nvr, value, WGL_KIND_INTEGER);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    WGL_BEGIN("fmi2SetBoolean", WGL_MASK_SET_DISCRETE, WGL_FOR_BOTH);
    return wgl_set(inst, "fmi2SetBoolean", vr, nvr, value, WGL_KIND_BOOLEAN);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    WGL_BEGIN("fmi2SetString", WGL_MASK_SET_DISCRETE, WGL_FOR_BOTH);
    return wgl_no_strings(inst, "fmi2SetString", vr, nvr, value);
}

/* ------------------------------------------------------------------------------------ */
/* FMU state                                                                              */
/* ------------------------------------------------------------------------------------ */

/* FNV-1a hash of the instantiation token: tells states of different FMUs apart. */
static uint64_t wgl_token_hash(void)
{
    const char *p = INSTANTIATION_TOKEN;
    uint64_t h = 14695981039346656037u;
    while (*p) {
        h ^= (uint64_t)(unsigned char)*p++;
        h *= 1099511628211u;
    }
    return h;
}

/* Is s an FMU state of this FMU and of this instance's interface? */
static int wgl_state_ok(ModelEnv *inst, const char *fn, const WglState *s)
{
    if (s == NULL) {
        wgl_error(inst, "%s: the FMU state must not be NULL.", fn);
        return 0;
    }
    if (s->magic != WGL_STATE_MAGIC || s->token_hash != wgl_token_hash()
        || s->values_size != (uint64_t)sizeof(WglValues)) {
        wgl_error(inst, "%s: the pointer is not an FMU state of %s (freed, or from another "
                  "FMU).", fn, MODEL_IDENTIFIER_STRING);
        return 0;
    }
    if (s->type != (uint32_t)inst->type) {
        wgl_error(inst, "%s: the FMU state belongs to a %s instance, this is a %s instance.",
                  fn, s->type == (uint32_t)fmi2ModelExchange ? "Model Exchange"
                                                             : "Co-Simulation",
                  inst->type == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
        return 0;
    }
    return 1;
}

/* Get a state object to write into: the host's previous one, or a new one. */
static WglState *wgl_state_for_output(ModelEnv *inst, const char *fn, fmi2FMUstate *FMUstate)
{
    WglState *s;
    if (FMUstate == NULL) {
        wgl_error(inst, "%s: the argument FMUstate must not be NULL.", fn);
        return NULL;
    }
    s = (WglState *)*FMUstate;
    if (s != NULL) return wgl_state_ok(inst, fn, s) ? s : NULL;
    s = (WglState *)inst->cb.allocateMemory(1, sizeof(WglState));
    if (s == NULL) {
        wgl_error(inst, "%s: out of memory.", fn);
        return NULL;
    }
    memset(s, 0, sizeof(*s));
    s->magic = WGL_STATE_MAGIC;
    s->type = (uint32_t)inst->type;
    s->token_hash = wgl_token_hash();
    s->values_size = (uint64_t)sizeof(WglValues);
    return s;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    WglState *s;
    WGL_BEGIN("fmi2GetFMUstate", WGL_ALIVE, WGL_FOR_BOTH);
    s = wgl_state_for_output(inst, "fmi2GetFMUstate", FMUstate);
    if (s == NULL) return fmi2Error;
    memcpy(&s->v, &inst->v, sizeof(WglValues));
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    const WglState *s = (const WglState *)FMUstate;
    WGL_BEGIN("fmi2SetFMUstate", WGL_ALIVE, WGL_FOR_BOTH);
    if (!wgl_state_ok(inst, "fmi2SetFMUstate", s)) return fmi2Error;
    memcpy(&inst->v, &s->v, sizeof(WglValues));
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    WglState *s;
    WGL_BEGIN("fmi2FreeFMUstate", WGL_ALIVE, WGL_FOR_BOTH);
    if (FMUstate == NULL || *FMUstate == NULL) return fmi2OK;
    s = (WglState *)*FMUstate;
    if (s->magic != WGL_STATE_MAGIC || s->token_hash != wgl_token_hash()) {
        return wgl_error(inst, "fmi2FreeFMUstate: the pointer is not an FMU state of %s.",
                         MODEL_IDENTIFIER_STRING);
    }
    s->magic = 0;
    inst->cb.freeMemory(s);
    *FMUstate = NULL;
    return fmi2OK;
}

static size_t wgl_serialized_size(void)
{
    return sizeof(WglSerialHeader) + strlen(INSTANTIATION_TOKEN) + sizeof(WglValues);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    WGL_BEGIN("fmi2SerializedFMUstateSize", WGL_ALIVE, WGL_FOR_BOTH);
    if (!wgl_state_ok(inst, "fmi2SerializedFMUstateSize", (const WglState *)FMUstate)) {
        return fmi2Error;
    }
    if (size == NULL) {
        return wgl_error(inst, "fmi2SerializedFMUstateSize: the argument size must not be "
                         "NULL.");
    }
    *size = wgl_serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    const WglState *s = (const WglState *)FMUstate;
    const size_t needed = wgl_serialized_size();
    const size_t token_len = strlen(INSTANTIATION_TOKEN);
    WglSerialHeader h;
    WGL_BEGIN("fmi2SerializeFMUstate", WGL_ALIVE, WGL_FOR_BOTH);
    if (!wgl_state_ok(inst, "fmi2SerializeFMUstate", s)) return fmi2Error;
    if (serializedState == NULL) {
        return wgl_error(inst, "fmi2SerializeFMUstate: the buffer must not be NULL.");
    }
    if (size < needed) {
        return wgl_error(inst, "fmi2SerializeFMUstate: the buffer holds %lu bytes, the state "
                         "needs %lu (see fmi2SerializedFMUstateSize).", (unsigned long)size,
                         (unsigned long)needed);
    }
    memset(&h, 0, sizeof(h));
    memcpy(h.magic, wgl_serial_magic, sizeof(h.magic));
    h.version = WGL_SERIAL_VERSION;
    h.type = s->type;
    h.total_size = (uint64_t)needed;
    h.values_size = (uint64_t)sizeof(WglValues);
    h.n_states = (uint32_t)NX;
    h.n_variables = (uint32_t)N_VARIABLES;
    h.token_len = (uint32_t)token_len;
    memcpy(serializedState, &h, sizeof(h));
    memcpy(serializedState + sizeof(h), INSTANTIATION_TOKEN, token_len);
    memcpy(serializedState + sizeof(h) + token_len, &s->v, sizeof(WglValues));
    return fmi2OK;
}

/* Check the value part of a serialized state before it is trusted. */
static const char *wgl_values_problem(const ModelEnv *inst, const WglValues *v)
{
    const unsigned int legal = (inst->type == fmi2ModelExchange) ? WGL_ME_STATES
                                                                 : WGL_CS_STATES;
    int i;
    if ((v->mode & legal) == 0 || (v->mode & (v->mode - 1u)) != 0) {
        return "its instance state is invalid";
    }
    if (!isfinite(v->time) || !isfinite(v->last_successful_time) || !isfinite(v->h_hint)) {
        return "its time is not finite";
    }
    if (v->stiff != 0 && v->stiff != 1) return "its integrator method is invalid";
    if (v->stiff_streak < 0 || v->stiff_streak > 1000) return "its integrator method is invalid";
    if (!(v->tolerance >= COSIM_TOLERANCE_FLOOR && v->tolerance < COSIM_TOLERANCE_MAX)) {
        return "its integrator tolerance is out of range";
    }
    if ((v->inputs_varied != 0 && v->inputs_varied != 1)
        || (v->restart_due != 0 && v->restart_due != 1)) {
        return "its step-event flags are invalid";
    }
    for (i = 0; i < N_REAL_INPUTS; i++) {
        if (!isfinite(v->step_inputs[i])) return "it holds a non-finite input value";
    }
    for (i = 0; i < (int)N_VARIABLES; i++) {
        const VariableInfo *var = &MODEL_VARIABLES[i];
        double x;
        if (var->type != VT_REAL) continue;
        /* A state saved before its outputs were (re)computed, e.g. after an evaluation
         * that failed on an overflowing output, may hold anything there: they are
         * recomputed before use. What the model reads must be finite. */
        if (v->dirty && !var->is_state &&
            (var->causality == CA_OUTPUT || var->causality == CA_LOCAL)) continue;
        memcpy(&x, (const char *)&v->data + var->offset, sizeof(double));
        if (!isfinite(x)) return "it holds a non-finite variable value";
    }
    return NULL;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    static const char fn[] = "fmi2DeSerializeFMUstate";
    const size_t token_len = strlen(INSTANTIATION_TOKEN);
    const size_t expected = wgl_serialized_size();
    WglSerialHeader h;
    WglState *s;
    const char *problem;
    int fresh;
    WGL_BEGIN(fn, WGL_ALIVE, WGL_FOR_BOTH);
    if (serializedState == NULL) {
        return wgl_error(inst, "%s: the buffer must not be NULL.", fn);
    }
    if (FMUstate == NULL) {
        return wgl_error(inst, "%s: the argument FMUstate must not be NULL.", fn);
    }
    if (size < sizeof(h)) {
        return wgl_error(inst, "%s: the buffer holds %lu bytes, less than a state header.", fn,
                         (unsigned long)size);
    }
    memcpy(&h, serializedState, sizeof(h));
    if (memcmp(h.magic, wgl_serial_magic, sizeof(h.magic)) != 0) {
        return wgl_error(inst, "%s: the buffer is not a serialized FMU state.", fn);
    }
    if (h.version != WGL_SERIAL_VERSION) {
        return wgl_error(inst, "%s: serialization format version %u is not supported (this FMU "
                         "writes version %u).", fn, (unsigned)h.version,
                         (unsigned)WGL_SERIAL_VERSION);
    }
    if (h.token_len != (uint32_t)token_len || size < sizeof(h) + token_len
        || memcmp(serializedState + sizeof(h), INSTANTIATION_TOKEN, token_len) != 0
        || h.values_size != (uint64_t)sizeof(WglValues) || h.n_states != (uint32_t)NX
        || h.n_variables != (uint32_t)N_VARIABLES) {
        return wgl_error(inst, "%s: the state was serialized by another FMU (its "
                         "instantiation token or layout differs from %s).", fn,
                         MODEL_IDENTIFIER_STRING);
    }
    if (h.type != (uint32_t)inst->type) {
        return wgl_error(inst, "%s: the state belongs to a %s instance, this is a %s "
                         "instance.", fn,
                         h.type == (uint32_t)fmi2ModelExchange ? "Model Exchange"
                                                                : "Co-Simulation",
                         inst->type == fmi2ModelExchange ? "Model Exchange" : "Co-Simulation");
    }
    if (h.total_size != (uint64_t)expected || size != expected) {
        return wgl_error(inst, "%s: the buffer holds %lu bytes, its header says %lu, a state "
                         "of this FMU has %lu.", fn, (unsigned long)size,
                         (unsigned long)h.total_size, (unsigned long)expected);
    }

    fresh = (*FMUstate == NULL);
    s = wgl_state_for_output(inst, fn, FMUstate);
    if (s == NULL) return fmi2Error;
    {
        /* validate a copy before touching the host's state object */
        WglState tmp;
        memcpy(&tmp, s, sizeof(tmp));
        memcpy(&tmp.v, serializedState + sizeof(h) + token_len, sizeof(WglValues));
        problem = wgl_values_problem(inst, &tmp.v);
        if (problem != NULL) {
            if (fresh) {
                s->magic = 0;
                inst->cb.freeMemory(s);
            }
            return wgl_error(inst, "%s: the serialized state is corrupt: %s.", fn, problem);
        }
        tmp.v.dirty = tmp.v.dirty ? 1 : 0;
        tmp.v.params_valid = 0;   /* re-validated before the model is evaluated */
        memcpy(s, &tmp, sizeof(tmp));
    }
    *FMUstate = s;
    return fmi2OK;
}

/* Why v cannot be a known (a seeded variable) of a directional derivative, or NULL. */
static const char *wgl_not_known(const VariableInfo *v)
{
    if (v->is_state || v->causality == CA_INPUT) return NULL;
    return "knowns must be continuous states or inputs (derivatives with respect to "
           "parameters are not provided)";
}

/* Why v cannot be an unknown of a directional derivative, or NULL. */
static const char *wgl_not_unknown(const VariableInfo *v)
{
    if (v->causality == CA_OUTPUT || v->is_derivative) return NULL;
    return "unknowns must be outputs or state derivatives";
}

/* 1 if every value reference names a Real variable that can be a known (known = 1) or
 * an unknown (known = 0); else 0, logged. */
static int wgl_derivative_roles_ok(ModelEnv *inst, const char *fn, const fmi2ValueReference vr[],
                                   size_t n, int known)
{
    size_t i;
    for (i = 0; i < n; i++) {
        const VariableInfo *v = wgl_variable(inst, fn, vr[i], WGL_KIND_REAL);
        const char *why;
        if (v == NULL) return 0;
        why = known ? wgl_not_known(v) : wgl_not_unknown(v);
        if (why != NULL) {
            wgl_error(inst, "%s: variable '%s' (value reference %u) cannot be %s: %s.", fn,
                      v->name, vr[i], known ? "a known" : "an unknown", why);
            return 0;
        }
    }
    return 1;
}

/* The exact directional derivative (model_tangent) of the unknowns along the direction
 * dvKnown of the knowns, at the instance's current point. */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c,
                                        const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    static const char fn[] = "fmi2GetDirectionalDerivative";
    ModelData dm;
    fmi2Status status;
    size_t i;
    WGL_BEGIN(fn, WGL_MASK_GET, WGL_FOR_BOTH);
    if ((nUnknown > 0 && (vUnknown_ref == NULL || dvUnknown == NULL))
        || (nKnown > 0 && (vKnown_ref == NULL || dvKnown == NULL))) {
        return wgl_error(inst, "%s: the arguments vUnknown_ref, dvUnknown (nUnknown = %lu) and "
                         "vKnown_ref, dvKnown (nKnown = %lu) must not be NULL.", fn,
                         (unsigned long)nUnknown, (unsigned long)nKnown);
    }
    if (!wgl_derivative_roles_ok(inst, fn, vKnown_ref, nKnown, 1)
        || !wgl_derivative_roles_ok(inst, fn, vUnknown_ref, nUnknown, 0)) return fmi2Error;
    for (i = 0; i < nKnown; i++) {
        if (!isfinite(dvKnown[i])) {
            return wgl_error(inst, "%s: dvKnown[%lu] = %g for '%s' must be finite.", fn,
                             (unsigned long)i, dvKnown[i], MODEL_VARIABLES[vKnown_ref[i]].name);
        }
    }
    status = wgl_update(inst, fn);
    if (status != fmi2OK) return status;
    memset(&dm, 0, sizeof(dm));
    for (i = 0; i < nKnown; i++) {
        double *seed = (double *)((char *)&dm + MODEL_VARIABLES[vKnown_ref[i]].offset);
        *seed += dvKnown[i];   /* a known listed twice adds up, as a sum of directions */
    }
    if (model_tangent(inst, &inst->v.data, &dm) != 0) {
        return wgl_error(inst, "%s: the derivative could not be evaluated (see above).", fn);
    }
    for (i = 0; i < nUnknown; i++) {
        memcpy(dvUnknown + i, (const char *)&dm + MODEL_VARIABLES[vUnknown_ref[i]].offset,
               sizeof(double));
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------ */
/* Model Exchange                                                                         */
/* ------------------------------------------------------------------------------------ */

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    WGL_BEGIN("fmi2EnterEventMode", WGL_EVENT_MODE | WGL_CONTINUOUS_TIME, WGL_FOR_ME);
    inst->v.mode = WGL_EVENT_MODE;
    wgl_log(inst, fmi2OK, WGL_LOG_EVENTS, "Entered event mode at t = %.17g.", inst->v.time);
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *eventInfo)
{
    WGL_BEGIN("fmi2NewDiscreteStates", WGL_EVENT_MODE, WGL_FOR_ME);
    if (eventInfo == NULL) {
        return wgl_error(inst, "fmi2NewDiscreteStates: eventInfo must not be NULL.");
    }
    {
        /* the modes follow from the states and inputs at once: one update settles them */
        double before[NX > 0 ? NX : 1], after[NX > 0 ? NX : 1];
        int changed, mode_changed, jumped, i;
        fmi2Status status = wgl_update(inst, "fmi2NewDiscreteStates");   /* model.h */
        if (status != fmi2OK) return status;
        model_get_states(&inst->v.data, before);
        mode_changed = model_event_update(inst, &inst->v.data);
        if (mode_changed < 0) {
            return wgl_model_failed(inst, "fmi2NewDiscreteStates", "the modes could not be updated");
        }
        model_get_states(&inst->v.data, after);
        changed = 0;
        for (i = 0; i < NX; i++) changed |= (before[i] != after[i]);
        /* FMI 2.0.4 3.2.2 (FMI 3.0 3.2.3 the same): valuesOfContinuousStatesChanged must be
         * false where no state value changed, even where the right-hand side jumped (a new
         * mode, inputs moved since the integrator step began); the log says so instead. */
        jumped = mode_changed || inst->v.restart_due || wgl_inputs_moved(&inst->v);
        inst->v.restart_due = 0;
        inst->v.dirty = 1;
        eventInfo->newDiscreteStatesNeeded = fmi2False;
        eventInfo->terminateSimulation = fmi2False;
        eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
        eventInfo->valuesOfContinuousStatesChanged = changed ? fmi2True : fmi2False;
        eventInfo->nextEventTimeDefined = fmi2False;
        eventInfo->nextEventTime = 0.0;
        if (changed || jumped) {
            wgl_log(inst, fmi2OK, WGL_LOG_EVENTS, "fmi2NewDiscreteStates: %s at t = %.17g: "
                    "restart the integrator.", changed ? "the states changed"
                    : "the mode or the inputs changed (no state did)", inst->v.time);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    WGL_BEGIN("fmi2EnterContinuousTimeMode", WGL_EVENT_MODE, WGL_FOR_ME);
    inst->v.mode = WGL_CONTINUOUS_TIME;
    wgl_begin_integrator_step(&inst->v);
    wgl_log(inst, fmi2OK, WGL_LOG_EVENTS, "Entered continuous-time mode at t = %.17g.",
            inst->v.time);
    return fmi2OK;
}

/*
 * Step events: the FMU asks for event mode (hosts restart their integrator there) when
 *  - the inputs jumped: the integrator's evaluations within the step all saw the inputs
 *    the step began with, and now they differ (a host that holds its inputs between
 *    communication points, as fmpy and fmusim do: without a restart, an implicit multistep
 *    integrator carries the old inputs' history across the jump); a host that sets its
 *    inputs at every evaluation never triggers this;
 *  - the current mode is no longer consistent (a mode indicator < 0): a lock whose friction
 *    reserve is used up, a slip past zero. This is how the modes switch in Model Exchange
 *    when the indicators are not declared, and it also catches a mode that leaves its
 *    indicator's boundary at once (a lock reserve that starts at exactly 0 and falls),
 *    which no host could detect as a sign change.
 */
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    {
        static const char fn[] = "fmi2CompletedIntegratorStep";
        int jumped, inconsistent = 0;
        fmi2Status status;
        WGL_BEGIN(fn, WGL_CONTINUOUS_TIME, WGL_FOR_ME);
        if (enterEventMode == NULL || terminateSimulation == NULL) {
            return wgl_error(inst, "fmi2CompletedIntegratorStep: enterEventMode and "
                             "terminateSimulation must not be NULL.");
        }
        *enterEventMode = fmi2False;
        *terminateSimulation = fmi2False;
        jumped = !inst->v.inputs_varied && wgl_inputs_moved(&inst->v);
        status = wgl_update(inst, fn);
        if (status != fmi2OK) return status;
        if (NZ > 0) {
            double z[NZ > 0 ? NZ : 1];
            int i;
            model_event_indicators(&inst->v.data, z);
            for (i = 0; i < NZ; i++) inconsistent |= (z[i] < 0.0);
        }
        wgl_begin_integrator_step(&inst->v);
        if (jumped || inconsistent) {
            *enterEventMode = fmi2True;
            inst->v.restart_due = 1;
            wgl_log(inst, fmi2OK, WGL_LOG_EVENTS, "%s: step event at t = %.17g (%s).", fn,
                    inst->v.time, inconsistent ? "the mode no longer holds"
                                               : "the inputs changed since the step began");
        }
        return fmi2OK;
    }
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    WGL_BEGIN("fmi2SetTime", WGL_EVENT_MODE | WGL_CONTINUOUS_TIME, WGL_FOR_ME);
    if (!isfinite(time)) {
        return wgl_error(inst, "fmi2SetTime: time = %g must be finite.", time);
    }
    inst->v.time = time;
    inst->v.dirty = 1;
    return fmi2OK;
}

static fmi2Status wgl_check_nx(ModelEnv *inst, const char *fn, const void *x, size_t nx)
{
    if (nx != (size_t)NX) {
        return wgl_error(inst, "%s: nx = %lu, but the model has %d continuous states.", fn,
                         (unsigned long)nx, (int)NX);
    }
    if (x == NULL) return wgl_error(inst, "%s: the array argument must not be NULL.", fn);
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    int i;
    WGL_BEGIN("fmi2SetContinuousStates", WGL_CONTINUOUS_TIME, WGL_FOR_ME);
    if (wgl_check_nx(inst, "fmi2SetContinuousStates", x, nx) != fmi2OK) return fmi2Error;
    for (i = 0; i < NX; i++) {
        if (!isfinite(x[i])) {
            return wgl_error(inst, "fmi2SetContinuousStates: x[%d] = %g is not finite.", i,
                             x[i]);
        }
    }
    model_set_states(&inst->v.data, x);
    inst->v.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    fmi2Status status;
    WGL_BEGIN("fmi2GetDerivatives", WGL_MASK_ME_EVAL, WGL_FOR_ME);
    if (wgl_check_nx(inst, "fmi2GetDerivatives", derivatives, nx) != fmi2OK) return fmi2Error;
    status = wgl_update(inst, "fmi2GetDerivatives");
    if (status != fmi2OK) return status;
    model_get_derivatives(&inst->v.data, derivatives);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    fmi2Status status;
    WGL_BEGIN("fmi2GetEventIndicators", WGL_MASK_ME_EVAL, WGL_FOR_ME);
    if (ni != (size_t)NZ_DECLARED) {
        return wgl_error(inst, "fmi2GetEventIndicators: ni = %lu, but the model has %d event "
                         "indicators.", (unsigned long)ni, (int)NZ_DECLARED);
    }
    if (NZ_DECLARED == 0) return fmi2OK;
    if (eventIndicators == NULL) {
        return wgl_error(inst, "fmi2GetEventIndicators: the array argument must not be NULL.");
    }
    status = wgl_update(inst, "fmi2GetEventIndicators");
    if (status != fmi2OK) return status;
    model_event_indicators(&inst->v.data, eventIndicators);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    WGL_BEGIN("fmi2GetContinuousStates", WGL_MASK_ME_EVAL, WGL_FOR_ME);
    if (wgl_check_nx(inst, "fmi2GetContinuousStates", x, nx) != fmi2OK) return fmi2Error;
    if (inst->v.mode == WGL_INITIALIZATION) {
        /* the initial states follow from the parameters set so far */
        fmi2Status status = wgl_update(inst, "fmi2GetContinuousStates");
        if (status != fmi2OK) return status;
    }
    model_get_states(&inst->v.data, x);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[],
                                             size_t nx)
{
    int i;
    WGL_BEGIN("fmi2GetNominalsOfContinuousStates", WGL_INSTANTIATED | WGL_MASK_ME_EVAL,
              WGL_FOR_ME);
    if (wgl_check_nx(inst, "fmi2GetNominalsOfContinuousStates", x_nominal, nx) != fmi2OK) {
        return fmi2Error;
    }
    model_get_nominals(&inst->v.data, x_nominal);
    for (i = 0; i < NX; i++) {
        double n = fabs(x_nominal[i]);
        x_nominal[i] = (isfinite(n) && n > 0.0) ? n : 1.0;
    }
    return fmi2OK;
}

/* ------------------------------------------------------------------------------------ */
/* Co-Simulation                                                                          */
/* ------------------------------------------------------------------------------------ */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    {
        WGL_BEGIN("fmi2SetRealInputDerivatives",
                  WGL_INSTANTIATED | WGL_INITIALIZATION | WGL_STEP_COMPLETE, WGL_FOR_CS);
        return wgl_error(inst, "fmi2SetRealInputDerivatives: not supported "
                         "(canInterpolateInputs = false).");
    }
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    {
        WGL_BEGIN("fmi2GetRealOutputDerivatives",
                  WGL_STEP_COMPLETE | WGL_STEP_FAILED | WGL_STEP_CANCELED | WGL_TERMINATED
                  | WGL_ERROR, WGL_FOR_CS);
        return wgl_error(inst, "fmi2GetRealOutputDerivatives: not supported "
                         "(maxOutputDerivativeOrder = 0).");
    }
}

/* The work of one fmi2DoStep, for logStatistics: per step when the category is enabled,
 * and the largest over the run at fmi2Terminate. */
static void wgl_step_statistics(ModelEnv *inst, const char *fn, double tc,
                                const CosimReport *report, int begin_evaluations)
{
    const long evaluations = report->n_evaluations + begin_evaluations;
    inst->stat_steps++;
    if (evaluations > inst->stat_max_evaluations) {
        inst->stat_max_evaluations = evaluations;
        inst->stat_max_evaluations_time = tc;
    }
    if (wgl_logs(inst, fmi2OK, WGL_LOG_STATISTICS)) {
        wgl_log(inst, fmi2OK, WGL_LOG_STATISTICS, "%s at t = %.17g: %ld model evaluations, "
                "%ld directional derivatives; %ld internal steps (%ld rejected), %ld events.",
                fn, tc, evaluations, report->n_tangents, report->n_accepted,
                report->n_rejected, report->n_events);
    }
}

/* Largest accepted mismatch between currentCommunicationPoint and the FMU's time. */
static double wgl_time_tolerance(double t)
{
    return 1.0e-10 * fmax(1.0, fabs(t));
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    static const char fn[] = "fmi2DoStep";
    const double tc = currentCommunicationPoint, h = communicationStepSize;
    double t_end;
    fmi2Status status;
    CosimResult result;
    CosimReport report;
    CosimConfig config;
    int consistent, begin_evaluations = 0;
    (void)noSetFMUStatePriorToCurrentPoint;
    {
        WGL_BEGIN(fn, WGL_STEP_COMPLETE, WGL_FOR_CS);
        if (wgl_logs(inst, fmi2OK, WGL_LOG_CALLS)) {
            wgl_log(inst, fmi2OK, WGL_LOG_CALLS, "%s: t = %.17g, h = %.17g", fn, tc, h);
        }
        if (!isfinite(h) || !(h > 0.0)) {
            return wgl_error(inst, "%s: the communication step size h = %g must be finite and "
                             "> 0.", fn, h);
        }
        if (!isfinite(tc) || fabs(tc - inst->v.time) > wgl_time_tolerance(inst->v.time)) {
            return wgl_error(inst, "%s: currentCommunicationPoint = %.17g differs from the "
                             "time of the FMU, %.17g (the previous step ended there).", fn,
                             tc, inst->v.time);
        }
        t_end = tc + h;   /* rounds to tc for h below half an ulp of tc: still a step */
        if (!isfinite(t_end)) {
            return wgl_error(inst, "%s: t + h = %g + %g overflows.", fn, tc, h);
        }
        begin_evaluations = inst->v.dirty;   /* new inputs: wgl_update evaluates once */
        status = wgl_update(inst, fn);   /* validates the parameters if they changed */
        if (status != fmi2OK) return status;
        /* the inputs of this step may change what the step follows and the modes (an
         * input event): then the model is evaluated anew */
        {
            const int followed = model_begin_step(&inst->v.data);
            const int changed = model_event_update(inst, &inst->v.data);
            if (changed < 0) return wgl_model_failed(inst, fn, "the modes could not be updated");
            if (followed || changed) {
                inst->v.dirty = 1;
                begin_evaluations++;
                status = wgl_update(inst, fn);
                if (status != fmi2OK) return status;
            }
        }

        inst->capture = 1;
        inst->captured = 0;
        config.tolerance = inst->v.tolerance;
        config.fixed_steps = inst->v.data.fixedSteps;
        result = cosim_integrate(inst, &inst->v.data, tc, h, &config, &inst->v.h_hint,
                                 &inst->v.stiff, &inst->v.stiff_streak, &inst->work, &report,
                                 &consistent);
        inst->capture = 0;
        wgl_step_statistics(inst, fn, tc, &report, begin_evaluations);

        inst->v.time = (result == COSIM_OK) ? t_end : report.t_reached;
        inst->v.last_successful_time = inst->v.time;
        inst->v.dirty = consistent ? 0 : 1;
        if (result == COSIM_OK) {
            if (wgl_logs(inst, fmi2OK, WGL_LOG_CALLS)) {
                wgl_log(inst, fmi2OK, WGL_LOG_CALLS, "%s: reached t = %.17g in %ld steps "
                        "(%ld rejected).", fn, t_end, report.n_accepted, report.n_rejected);
            }
            return fmi2OK;
        }
        if (result == COSIM_MODEL_FAILED) {
            if (inst->captured) {
                wgl_log(inst, fmi2Error, WGL_LOG_ERROR, "%s", inst->captured_msg);
            }
            inst->v.mode = WGL_ERROR;
            return wgl_error(inst, "%s: the model could not be evaluated in the step from "
                             "t = %.17g to %.17g, even with an internal step of %g; stopped at "
                             "t = %.17g. The instance is now in the error state.", fn, tc,
                             t_end, report.h_last, report.t_reached);
        }
        inst->v.mode = WGL_STEP_FAILED;
        switch (result) {
        case COSIM_NOT_FINITE:
            wgl_log(inst, fmi2Discard, WGL_LOG_DISCARD, "%s: the derivative of state %d is not "
                    "finite at t = %.17g.", fn, report.bad_state, tc);
            break;
        case COSIM_TOO_MANY_STEPS:
            wgl_log(inst, fmi2Discard, WGL_LOG_DISCARD, "%s: %ld internal steps did not reach "
                    "t = %.17g; stopped at t = %.17g (last step %g). Use shorter "
                    "communication steps.", fn, report.n_accepted + report.n_rejected, t_end,
                    report.t_reached, report.h_last);
            break;
        case COSIM_DIVERGED:
            wgl_log(inst, fmi2Discard, WGL_LOG_DISCARD, "%s: the fixed-step method (fixedSteps = "
                    "%d, internal step %g) gave states that are not finite at t = %.17g; use "
                    "more fixed steps or the adaptive integrator (fixedSteps = 0).", fn,
                    inst->v.data.fixedSteps, report.h_last, report.t_reached);
            break;
        default:
            wgl_log(inst, fmi2Discard, WGL_LOG_DISCARD, "%s: the internal step size fell to %g "
                    "at t = %.17g without meeting the error tolerance; stopped there.", fn,
                    report.h_last, report.t_reached);
            break;
        }
        return fmi2Discard;
    }
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    WGL_BEGIN("fmi2CancelStep", WGL_STEP_IN_PROGRESS, WGL_FOR_CS);
    return wgl_error(inst, "fmi2CancelStep: no step is in progress (fmi2DoStep is "
                     "synchronous).");
}

static const char *wgl_status_kind_name(fmi2StatusKind s)
{
    switch (s) {
    case fmi2DoStepStatus: return "fmi2DoStepStatus";
    case fmi2PendingStatus: return "fmi2PendingStatus";
    case fmi2LastSuccessfulTime: return "fmi2LastSuccessfulTime";
    case fmi2Terminated: return "fmi2Terminated";
    }
    return NULL;
}

/* Status kinds a getter does not provide: fmi2Discard, or fmi2Error for no kind at all. */
static fmi2Status wgl_status_unavailable(ModelEnv *inst, const char *fn, fmi2StatusKind s)
{
    const char *name = wgl_status_kind_name(s);
    if (name == NULL) {
        return wgl_error(inst, "%s: %d is not an fmi2StatusKind.", fn, (int)s);
    }
    wgl_log(inst, fmi2Discard, WGL_LOG_DISCARD, "%s: status %s is not available here%s.", fn,
            name, (s == fmi2DoStepStatus || s == fmi2PendingStatus)
                      ? " (fmi2DoStep is synchronous and never returns fmi2Pending)" : "");
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    WGL_BEGIN("fmi2GetStatus", WGL_MASK_CS_STATUS, WGL_FOR_CS);
    if (value == NULL) return wgl_error(inst, "fmi2GetStatus: value must not be NULL.");
    return wgl_status_unavailable(inst, "fmi2GetStatus", s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    WGL_BEGIN("fmi2GetRealStatus", WGL_MASK_CS_STATUS, WGL_FOR_CS);
    if (value == NULL) return wgl_error(inst, "fmi2GetRealStatus: value must not be NULL.");
    if (s == fmi2LastSuccessfulTime) {
        *value = inst->v.last_successful_time;
        return fmi2OK;
    }
    return wgl_status_unavailable(inst, "fmi2GetRealStatus", s);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    WGL_BEGIN("fmi2GetIntegerStatus", WGL_MASK_CS_STATUS, WGL_FOR_CS);
    if (value == NULL) return wgl_error(inst, "fmi2GetIntegerStatus: value must not be NULL.");
    return wgl_status_unavailable(inst, "fmi2GetIntegerStatus", s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    WGL_BEGIN("fmi2GetBooleanStatus", WGL_MASK_CS_STATUS, WGL_FOR_CS);
    if (value == NULL) return wgl_error(inst, "fmi2GetBooleanStatus: value must not be NULL.");
    if (s == fmi2Terminated) {
        /* the FMU never asks to end the simulation; after a discarded step the host may
         * restore an earlier state and retry with a shorter step */
        *value = fmi2False;
        return fmi2OK;
    }
    return wgl_status_unavailable(inst, "fmi2GetBooleanStatus", s);
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    WGL_BEGIN("fmi2GetStringStatus", WGL_MASK_CS_STATUS, WGL_FOR_CS);
    if (value == NULL) return wgl_error(inst, "fmi2GetStringStatus: value must not be NULL.");
    *value = "";
    return wgl_status_unavailable(inst, "fmi2GetStringStatus", s);
}
