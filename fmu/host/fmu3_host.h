/*
 * FMI 3.0 for the C drivers: loads an FMU's FMI 3.0 binary, reads its model description,
 * and puts an FMI 2.0-shaped face (FmuApi of fmu_host.h) in front of it, so that every
 * scenario the drivers run on FMI 2.0 runs on FMI 3.0 unchanged and reaches the FMU's
 * FMI 3.0 entry points: fmi3InstantiateCoSimulation/ModelExchange, fmi3GetFloat64,
 * fmi3GetInt32/Int64 (by the variable's type), fmi3UpdateDiscreteStates, fmi3DoStep, the
 * FMU state calls... What FMI 3.0 does not have (fmi2GetStatus and its kin except the
 * last successful time, fmi2CancelStep, fmi2SetRealInputDerivatives) answers fmi2Error.
 * The raw FMI 3.0 functions stay reachable (fmu3_api_of) for FMI 3.0-only misuse.
 *
 * Header-only; include after fmu_host.h. Needs fmi3FunctionTypes.h (fmpy's c-code).
 */
#ifndef WORMGEAR_FMU3_HOST_H
#define WORMGEAR_FMU3_HOST_H

#include <stdbool.h>

#include "fmi3FunctionTypes.h"

#ifndef FMU3_HOST_PLATFORM
#if defined(_WIN32)
#define FMU3_HOST_PLATFORM "x86_64-windows"
#elif defined(__aarch64__)
#define FMU3_HOST_PLATFORM "aarch64-linux"
#else
#define FMU3_HOST_PLATFORM "x86_64-linux"
#endif
#endif

#define FMU3_FUNCTIONS(X)                                                                    \
    X(GetVersion) X(SetDebugLogging) X(InstantiateModelExchange) X(InstantiateCoSimulation)   \
    X(FreeInstance) X(EnterInitializationMode) X(ExitInitializationMode) X(EnterEventMode)    \
    X(Terminate) X(Reset) X(GetFloat64) X(SetFloat64) X(GetInt32) X(SetInt32) X(GetInt64)     \
    X(SetInt64) X(GetBoolean) X(SetBoolean) X(GetString) X(SetString) X(GetBinary)            \
    X(SetBinary) X(GetFloat32) X(SetUInt8) X(GetClock) X(SetClock) X(GetFMUState)             \
    X(SetFMUState) X(FreeFMUState) X(SerializedFMUStateSize) X(SerializeFMUState)              \
    X(DeserializeFMUState) X(GetDirectionalDerivative) X(GetAdjointDerivative)                \
    X(EnterConfigurationMode) X(ExitConfigurationMode) X(GetIntervalDecimal)                  \
    X(EvaluateDiscreteStates) X(UpdateDiscreteStates) X(EnterContinuousTimeMode)              \
    X(CompletedIntegratorStep) X(SetTime) X(SetContinuousStates)                              \
    X(GetContinuousStateDerivatives) X(GetEventIndicators) X(GetContinuousStates)             \
    X(GetNominalsOfContinuousStates) X(GetNumberOfEventIndicators)                            \
    X(GetNumberOfContinuousStates) X(EnterStepMode) X(GetOutputDerivatives) X(DoStep)         \
    X(InstantiateScheduledExecution) X(ActivateModelPartition)

typedef struct {
    void *library;
    char token[128];
    const FmuVariable *vars;   /* the FMU's variables (for the type of an integer) */
    size_t nvars;
#define FMU3_FIELD(name) fmi3##name##TYPE *name;
    FMU3_FUNCTIONS(FMU3_FIELD)
#undef FMU3_FIELD
} Fmu3Api;

/* The loaded FMI 3.0 libraries: fmi2Instantiate finds its own by the token it is given
 * (the last one loaded for a token nobody has, which the FMU then refuses). */
#define FMU3_MAX_LOADED 16
static Fmu3Api fmu3_loaded[FMU3_MAX_LOADED];
static int fmu3_n_loaded;

/* One instance as the FMI 2.0 face hands it out. */
typedef struct {
    fmi3Instance inst;
    const Fmu3Api *api;
    fmi2CallbackFunctions cb;
    char name[256];
    int me;
    fmi3Boolean tolerance_defined, stop_defined;
    double tolerance, start, stop;
    double last_successful_time;
    fmi3Boolean terminate;
} Fmu3Component;

#define F3(c) ((Fmu3Component *)(c))
#define B3(x) ((x) ? fmi3True : fmi3False)

static inline void fmu3_log(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                            fmi3String message)
{
    Fmu3Component *c = (Fmu3Component *)env;
    if (c && c->cb.logger) {
        c->cb.logger(c->cb.componentEnvironment, c->name, (fmi2Status)status,
                     category ? category : "(NULL)", "%s", message ? message : "(NULL message)");
    }
}

/* A call FMI 3.0 does not have: refused here, with a message as the FMU would give. */
static inline fmi2Status fmu3_refuse(fmi2Component c, const char *what)
{
    if (c && F3(c)->cb.logger) {
        F3(c)->cb.logger(F3(c)->cb.componentEnvironment, F3(c)->name, fmi2Error, "logStatusError",
                         "%s is not a function of FMI 3.0 (refused by the test host)", what);
    }
    return fmi2Error;
}

static inline const char *fmu3_types_platform(void) { return "default"; }
static inline const char *fmu3_version(void) { return "3.0"; }

static inline char fmu3_type_of(const Fmu3Api *api, fmi2ValueReference vr)
{
    size_t i;
    for (i = 0; i < api->nvars; i++) {
        if (api->vars[i].vr == vr) return api->vars[i].type;
    }
    return '?';
}

static inline fmi2Component fmu3_instantiate(fmi2String name, fmi2Type type, fmi2String token,
                                             fmi2String location, const fmi2CallbackFunctions *cb,
                                             fmi2Boolean visible, fmi2Boolean logging)
{
    const Fmu3Api *api = NULL;
    Fmu3Component *c;
    int i;
    if (cb == NULL || cb->allocateMemory == NULL || cb->freeMemory == NULL) return NULL;
    if (type != fmi2ModelExchange && type != fmi2CoSimulation) return NULL;
    for (i = 0; i < fmu3_n_loaded; i++) {
        if (!fmu3_loaded[i].library) continue;
        if (api == NULL || (token && !strcmp(fmu3_loaded[i].token, token))) api = &fmu3_loaded[i];
    }
    if (api == NULL) return NULL;
    c = (Fmu3Component *)calloc(1, sizeof(*c));
    if (c == NULL) return NULL;
    c->api = api;
    c->cb = *cb;
    c->me = type == fmi2ModelExchange;
    snprintf(c->name, sizeof(c->name), "%s", name ? name : "(NULL)");
    c->inst = c->me ? api->InstantiateModelExchange(name, token, location, B3(visible), B3(logging),
                                                    c, fmu3_log)
                    : api->InstantiateCoSimulation(name, token, location, B3(visible), B3(logging),
                                                   fmi3False, fmi3False, NULL, 0, c, fmu3_log, NULL);
    if (c->inst == NULL) {
        free(c);
        return NULL;
    }
    return c;
}

static inline void fmu3_free_instance(fmi2Component c)
{
    if (c == NULL) return;
    F3(c)->api->FreeInstance(F3(c)->inst);
    free(c);
}

static inline fmi2Status fmu3_set_debug_logging(fmi2Component c, fmi2Boolean on, size_t n,
                                                const fmi2String categories[])
{
    return (fmi2Status)F3(c)->api->SetDebugLogging(F3(c)->inst, B3(on), n, categories);
}

/* FMI 3.0 takes the experiment with fmi3EnterInitializationMode: kept until then. */
static inline fmi2Status fmu3_setup_experiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol,
                                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop)
{
    F3(c)->tolerance_defined = B3(tol_defined), F3(c)->tolerance = tol, F3(c)->start = start;
    F3(c)->stop_defined = B3(stop_defined), F3(c)->stop = stop;
    return fmi2OK;
}

static inline fmi2Status fmu3_enter_initialization_mode(fmi2Component c)
{
    Fmu3Component *k = F3(c);
    return (fmi2Status)k->api->EnterInitializationMode(k->inst, k->tolerance_defined, k->tolerance,
                                                       k->start, k->stop_defined, k->stop);
}

static inline fmi2Status fmu3_exit_initialization_mode(fmi2Component c)
{
    return (fmi2Status)F3(c)->api->ExitInitializationMode(F3(c)->inst);
}

static inline fmi2Status fmu3_terminate(fmi2Component c)
{
    return (fmi2Status)F3(c)->api->Terminate(F3(c)->inst);
}

static inline fmi2Status fmu3_reset(fmi2Component c)
{
    Fmu3Component *k = F3(c);
    k->tolerance_defined = k->stop_defined = fmi3False;
    k->start = k->tolerance = k->stop = 0.0;
    return (fmi2Status)k->api->Reset(k->inst);
}

/* Real and String: the FMI 3.0 call of the same values, nValues = nValueReferences. */
#define FMU3_VALUES(fn, T, constness, call)                                                   \
    static inline fmi2Status fn(fmi2Component c, const fmi2ValueReference vr[], size_t n,    \
                                constness T v[])                                             \
    {                                                                                        \
        return (fmi2Status)F3(c)->api->call(F3(c)->inst, vr, n, v, n);                       \
    }
FMU3_VALUES(fmu3_get_real, fmi2Real, , GetFloat64)
FMU3_VALUES(fmu3_set_real, fmi2Real, const, SetFloat64)
FMU3_VALUES(fmu3_get_string, fmi2String, , GetString)
FMU3_VALUES(fmu3_set_string, fmi2String, const, SetString)
#undef FMU3_VALUES

/* FMI 2.0 Integer is FMI 3.0 Int32 or (an enumeration) Int64: one call of each kind for
 * the value references of that kind. */
#define FMU3_MAX_INTS 512
static inline fmi2Status fmu3_integers(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       fmi2Integer v[], int set)
{
    fmi3ValueReference r32[FMU3_MAX_INTS], r64[FMU3_MAX_INTS];
    fmi3Int32 v32[FMU3_MAX_INTS];
    fmi3Int64 v64[FMU3_MAX_INTS];
    size_t i, n32 = 0, n64 = 0;
    fmi3Status s = fmi3OK;
    const Fmu3Api *a = F3(c)->api;
    if (n > 0 && (vr == NULL || v == NULL)) {   /* the FMU's own answer to NULL arrays */
        return (fmi2Status)(set ? a->SetInt32(F3(c)->inst, vr, n, v, n)
                                : a->GetInt32(F3(c)->inst, vr, n, v, n));
    }
    if (n > FMU3_MAX_INTS) return fmu3_refuse(c, "an Integer call of so many values");
    for (i = 0; i < n; i++) {
        if (fmu3_type_of(a, vr[i]) == 'E') r64[n64] = vr[i], v64[n64++] = set ? v[i] : 0;
        else r32[n32] = vr[i], v32[n32++] = set ? v[i] : 0;
    }
    if (set) {
        if (n32) s = a->SetInt32(F3(c)->inst, r32, n32, v32, n32);
        if (n64 && s == fmi3OK) s = a->SetInt64(F3(c)->inst, r64, n64, v64, n64);
        return (fmi2Status)s;
    }
    if (n32) s = a->GetInt32(F3(c)->inst, r32, n32, v32, n32);
    if (n64 && s == fmi3OK) s = a->GetInt64(F3(c)->inst, r64, n64, v64, n64);
    for (i = n32 = n64 = 0; s == fmi3OK && i < n; i++) {
        v[i] = fmu3_type_of(a, vr[i]) == 'E' ? (fmi2Integer)v64[n64++] : v32[n32++];
    }
    return (fmi2Status)s;
}

static inline fmi2Status fmu3_get_integer(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                          fmi2Integer v[])
{
    return fmu3_integers(c, vr, n, v, 0);
}

static inline fmi2Status fmu3_set_integer(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                          const fmi2Integer v[])
{
    return fmu3_integers(c, vr, n, (fmi2Integer *)(uintptr_t)v, 1);   /* not written */
}

#define FMU3_MAX_BOOLS 512
static inline fmi2Status fmu3_get_boolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                          fmi2Boolean v[])
{
    fmi3Boolean b[FMU3_MAX_BOOLS];
    fmi3Status s;
    size_t i;
    if (n > FMU3_MAX_BOOLS) return fmu3_refuse(c, "GetBoolean of so many values");
    s = F3(c)->api->GetBoolean(F3(c)->inst, vr, n, v ? b : NULL, n);
    if (s == fmi3OK) for (i = 0; i < n; i++) v[i] = b[i] ? fmi2True : fmi2False;
    return (fmi2Status)s;
}

static inline fmi2Status fmu3_set_boolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                          const fmi2Boolean v[])
{
    fmi3Boolean b[FMU3_MAX_BOOLS];
    size_t i;
    if (n > FMU3_MAX_BOOLS) return fmu3_refuse(c, "SetBoolean of so many values");
    for (i = 0; v && i < n; i++) b[i] = B3(v[i]);
    return (fmi2Status)F3(c)->api->SetBoolean(F3(c)->inst, vr, n, v ? b : NULL, n);
}

static inline fmi2Status fmu3_get_state(fmi2Component c, fmi2FMUstate *s)
{
    return (fmi2Status)F3(c)->api->GetFMUState(F3(c)->inst, (fmi3FMUState *)s);
}

static inline fmi2Status fmu3_set_state(fmi2Component c, fmi2FMUstate s)
{
    return (fmi2Status)F3(c)->api->SetFMUState(F3(c)->inst, (fmi3FMUState)s);
}

static inline fmi2Status fmu3_free_state(fmi2Component c, fmi2FMUstate *s)
{
    return (fmi2Status)F3(c)->api->FreeFMUState(F3(c)->inst, (fmi3FMUState *)s);
}

static inline fmi2Status fmu3_serialized_size(fmi2Component c, fmi2FMUstate s, size_t *size)
{
    return (fmi2Status)F3(c)->api->SerializedFMUStateSize(F3(c)->inst, (fmi3FMUState)s, size);
}

static inline fmi2Status fmu3_serialize(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size)
{
    return (fmi2Status)F3(c)->api->SerializeFMUState(F3(c)->inst, (fmi3FMUState)s, (fmi3Byte *)b, size);
}

static inline fmi2Status fmu3_deserialize(fmi2Component c, const fmi2Byte b[], size_t size,
                                          fmi2FMUstate *s)
{
    return (fmi2Status)F3(c)->api->DeserializeFMUState(F3(c)->inst, (const fmi3Byte *)b, size,
                                                       (fmi3FMUState *)s);
}

static inline fmi2Status fmu3_directional(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                          const fmi2ValueReference z[], size_t nz,
                                          const fmi2Real dz[], fmi2Real du[])
{
    return (fmi2Status)F3(c)->api->GetDirectionalDerivative(F3(c)->inst, u, nu, z, nz, dz, nz, du, nu);
}

static inline fmi2Status fmu3_enter_event_mode(fmi2Component c)
{
    return (fmi2Status)F3(c)->api->EnterEventMode(F3(c)->inst);
}

static inline fmi2Status fmu3_new_discrete_states(fmi2Component c, fmi2EventInfo *info)
{
    fmi3Boolean update = fmi3False, stop = fmi3False, nominals = fmi3False, values = fmi3False,
                defined = fmi3False;
    fmi3Float64 next = 0.0;
    fmi3Status s = F3(c)->api->UpdateDiscreteStates(F3(c)->inst, &update, &stop, &nominals,
                                                    &values, &defined, &next);
    if (info) {
        info->newDiscreteStatesNeeded = update, info->terminateSimulation = stop;
        info->nominalsOfContinuousStatesChanged = nominals;
        info->valuesOfContinuousStatesChanged = values;
        info->nextEventTimeDefined = defined, info->nextEventTime = next;
    }
    return (fmi2Status)s;
}

static inline fmi2Status fmu3_enter_continuous_time_mode(fmi2Component c)
{
    return (fmi2Status)F3(c)->api->EnterContinuousTimeMode(F3(c)->inst);
}

static inline fmi2Status fmu3_completed_integrator_step(fmi2Component c, fmi2Boolean no_set,
                                                        fmi2Boolean *enter, fmi2Boolean *stop)
{
    fmi3Boolean e = fmi3False, t = fmi3False;
    fmi3Status s = F3(c)->api->CompletedIntegratorStep(F3(c)->inst, B3(no_set), enter ? &e : NULL,
                                                       stop ? &t : NULL);
    if (enter) *enter = e;
    if (stop) *stop = t;
    return (fmi2Status)s;
}

static inline fmi2Status fmu3_set_time(fmi2Component c, fmi2Real t)
{
    return (fmi2Status)F3(c)->api->SetTime(F3(c)->inst, t);
}

static inline fmi2Status fmu3_set_states(fmi2Component c, const fmi2Real x[], size_t n)
{
    return (fmi2Status)F3(c)->api->SetContinuousStates(F3(c)->inst, x, n);
}

static inline fmi2Status fmu3_get_derivatives(fmi2Component c, fmi2Real dx[], size_t n)
{
    return (fmi2Status)F3(c)->api->GetContinuousStateDerivatives(F3(c)->inst, dx, n);
}

static inline fmi2Status fmu3_get_event_indicators(fmi2Component c, fmi2Real z[], size_t n)
{
    return (fmi2Status)F3(c)->api->GetEventIndicators(F3(c)->inst, z, n);
}

static inline fmi2Status fmu3_get_states(fmi2Component c, fmi2Real x[], size_t n)
{
    return (fmi2Status)F3(c)->api->GetContinuousStates(F3(c)->inst, x, n);
}

static inline fmi2Status fmu3_get_nominals(fmi2Component c, fmi2Real x[], size_t n)
{
    return (fmi2Status)F3(c)->api->GetNominalsOfContinuousStates(F3(c)->inst, x, n);
}

static inline fmi2Status fmu3_set_input_derivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                    size_t n, const fmi2Integer order[],
                                                    const fmi2Real v[])
{
    (void)vr, (void)n, (void)order, (void)v;
    return fmu3_refuse(c, "SetRealInputDerivatives");
}

static inline fmi2Status fmu3_get_output_derivatives(fmi2Component c, const fmi2ValueReference vr[],
                                                     size_t n, const fmi2Integer order[], fmi2Real v[])
{
    return (fmi2Status)F3(c)->api->GetOutputDerivatives(F3(c)->inst, vr, n, order, v, n);
}

static inline fmi2Status fmu3_do_step(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_set)
{
    fmi3Boolean event = fmi3False, early = fmi3False;
    fmi3Status s = F3(c)->api->DoStep(F3(c)->inst, t, h, B3(no_set), &event, &F3(c)->terminate,
                                      &early, &F3(c)->last_successful_time);
    return (fmi2Status)s;
}

static inline fmi2Status fmu3_cancel_step(fmi2Component c) { return fmu3_refuse(c, "CancelStep"); }

/* The status of a step, of which FMI 3.0 keeps only two answers (those of fmi3DoStep):
 * the last successful time and whether to terminate. */
static inline fmi2Status fmu3_status(fmi2Component c, const fmi2StatusKind k, void *v, int kind)
{
    if (v != NULL && kind == 'R' && k == fmi2LastSuccessfulTime) {
        *(fmi2Real *)v = F3(c)->last_successful_time;
        return fmi2OK;
    }
    if (v != NULL && kind == 'B' && k == fmi2Terminated) {
        *(fmi2Boolean *)v = F3(c)->terminate;
        return fmi2OK;
    }
    return fmu3_refuse(c, "GetStatus of this kind");
}

#define FMU3_STATUS(fn, T, kind)                                                   \
    static inline fmi2Status fn(fmi2Component c, const fmi2StatusKind k, T *v)     \
    {                                                                              \
        return fmu3_status(c, k, v, kind);                                         \
    }
FMU3_STATUS(fmu3_get_status, fmi2Status, 'S')
FMU3_STATUS(fmu3_get_real_status, fmi2Real, 'R')
FMU3_STATUS(fmu3_get_integer_status, fmi2Integer, 'I')
FMU3_STATUS(fmu3_get_boolean_status, fmi2Boolean, 'B')
FMU3_STATUS(fmu3_get_string_status, fmi2String, 'T')
#undef FMU3_STATUS

/* The raw FMI 3.0 functions and instance behind a component of the FMI 2.0 face. */
static inline const Fmu3Api *fmu3_api_of(fmi2Component c) { return F3(c)->api; }
static inline fmi3Instance fmu3_instance_of(fmi2Component c) { return F3(c)->inst; }

/* Loads <dir>/binaries/<FMU3_HOST_PLATFORM>/<identifier> and fills api with the FMI 2.0
 * face. vars (kept, not copied) and token come from the model description. 0 on success. */
static inline int fmu_api_load3(FmuApi *api, const char *dir, const char *identifier,
                                const char *token, const FmuVariable *vars, size_t nvars)
{
    char path[4096];
    Fmu3Api *a;
    if (fmu3_n_loaded >= FMU3_MAX_LOADED) return 1;
    a = &fmu3_loaded[fmu3_n_loaded];
    memset(a, 0, sizeof(*a));
    a->library = fmu_host_open_binary(dir, FMU3_HOST_PLATFORM, identifier, path, sizeof(path));
    if (!a->library) return 1;
#define FMU3_RESOLVE(name)                                                             \
    *(void **)(&a->name) = fmu_host_symbol(a->library, "fmi3" #name);                  \
    if (!a->name) {                                                                    \
        fprintf(stderr, "fmu_host: %s lacks fmi3%s\n", path, #name);                   \
        fmu_host_close(a->library);                                                    \
        return 1;                                                                      \
    }
    FMU3_FUNCTIONS(FMU3_RESOLVE)
#undef FMU3_RESOLVE
    snprintf(a->token, sizeof(a->token), "%s", token);
    a->vars = vars, a->nvars = nvars;
    fmu3_n_loaded++;
    memset(api, 0, sizeof(*api));
    api->library = NULL;   /* owned by the registry: unloaded by fmu_api_unload3 */
    api->GetTypesPlatform = fmu3_types_platform;
    api->GetVersion = fmu3_version;
    api->SetDebugLogging = fmu3_set_debug_logging;
    api->Instantiate = fmu3_instantiate;
    api->FreeInstance = fmu3_free_instance;
    api->SetupExperiment = fmu3_setup_experiment;
    api->EnterInitializationMode = fmu3_enter_initialization_mode;
    api->ExitInitializationMode = fmu3_exit_initialization_mode;
    api->Terminate = fmu3_terminate;
    api->Reset = fmu3_reset;
    api->GetReal = fmu3_get_real;
    api->GetInteger = fmu3_get_integer;
    api->GetBoolean = fmu3_get_boolean;
    api->GetString = fmu3_get_string;
    api->SetReal = fmu3_set_real;
    api->SetInteger = fmu3_set_integer;
    api->SetBoolean = fmu3_set_boolean;
    api->SetString = fmu3_set_string;
    api->GetFMUstate = fmu3_get_state;
    api->SetFMUstate = fmu3_set_state;
    api->FreeFMUstate = fmu3_free_state;
    api->SerializedFMUstateSize = fmu3_serialized_size;
    api->SerializeFMUstate = fmu3_serialize;
    api->DeSerializeFMUstate = fmu3_deserialize;
    api->GetDirectionalDerivative = fmu3_directional;
    api->EnterEventMode = fmu3_enter_event_mode;
    api->NewDiscreteStates = fmu3_new_discrete_states;
    api->EnterContinuousTimeMode = fmu3_enter_continuous_time_mode;
    api->CompletedIntegratorStep = fmu3_completed_integrator_step;
    api->SetTime = fmu3_set_time;
    api->SetContinuousStates = fmu3_set_states;
    api->GetDerivatives = fmu3_get_derivatives;
    api->GetEventIndicators = fmu3_get_event_indicators;
    api->GetContinuousStates = fmu3_get_states;
    api->GetNominalsOfContinuousStates = fmu3_get_nominals;
    api->SetRealInputDerivatives = fmu3_set_input_derivatives;
    api->GetRealOutputDerivatives = fmu3_get_output_derivatives;
    api->DoStep = fmu3_do_step;
    api->CancelStep = fmu3_cancel_step;
    api->GetStatus = fmu3_get_status;
    api->GetRealStatus = fmu3_get_real_status;
    api->GetIntegerStatus = fmu3_get_integer_status;
    api->GetBooleanStatus = fmu3_get_boolean_status;
    api->GetStringStatus = fmu3_get_string_status;
    return 0;
}

static inline void fmu_api_unload3(void)
{
    int i;
    for (i = 0; i < fmu3_n_loaded; i++) {
        if (fmu3_loaded[i].library) fmu_host_close(fmu3_loaded[i].library);
        fmu3_loaded[i].library = NULL;
    }
    fmu3_n_loaded = 0;
}

/* The variables of an FMI 3.0 model description (<Float64 .../>, <Int32 .../>,
 * <Enumeration .../>, <Boolean .../>, <String .../>), the independent time left out; states
 * are the variables some derivative="vr" names. *vars is malloc'ed. 0 on success. */
static inline int fmu_host_variables3(const char *dir, FmuVariable **vars, size_t *n)
{
    static const struct { const char *tag; char type; } kinds[] = {
        {"<Float64 ", 'R'}, {"<Int32 ", 'I'}, {"<Enumeration ", 'E'}, {"<Boolean ", 'B'},
        {"<String ", 'S'}, {"<Int64 ", 'I'}};
    char *text = fmu_host_read_model_description(dir), buf[256];
    const char *p, *end;
    size_t count = 0, cap = 256, i, j;
    FmuVariable *list;
    *vars = NULL, *n = 0;
    if (!text) return 1;
    p = strstr(text, "<ModelVariables>");
    end = p ? strstr(p, "</ModelVariables>") : NULL;
    list = (FmuVariable *)calloc(cap, sizeof(FmuVariable));
    if (!p || !end || !list) {
        free(text), free(list);
        return 1;
    }
    for (; (p = strchr(p + 1, '<')) != NULL && p < end;) {
        FmuVariable *v;
        char type = 0;
        for (i = 0; i < sizeof(kinds) / sizeof(kinds[0]); i++) {
            if (!strncmp(p, kinds[i].tag, strlen(kinds[i].tag))) type = kinds[i].type;
        }
        if (!type || count == cap) continue;
        v = &list[count];
        memset(v, 0, sizeof(*v));
        if (fmu_host_tag_attribute(p, "name", v->name, sizeof(v->name))
            || fmu_host_tag_attribute(p, "valueReference", buf, sizeof(buf))) continue;
        v->vr = (fmi2ValueReference)strtoul(buf, NULL, 10);
        v->type = type;
        if (fmu_host_tag_attribute(p, "causality", v->causality, sizeof(v->causality)))
            strcpy(v->causality, "local");
        if (!strcmp(v->causality, "independent")) continue;
        if (fmu_host_tag_attribute(p, "variability", v->variability, sizeof(v->variability)))
            strcpy(v->variability, "continuous");
        if (!fmu_host_tag_attribute(p, "derivative", buf, sizeof(buf)))
            v->derivative_of = 1 + (int)strtol(buf, NULL, 10);   /* 1 + the state's vr */
        if (type != 'S' && !fmu_host_tag_attribute(p, "start", buf, sizeof(buf))) {
            v->has_start = 1;
            v->start = !strcmp(buf, "true") ? 1.0 : !strcmp(buf, "false") ? 0.0 : strtod(buf, NULL);
        }
        count++;
    }
    for (i = 0; i < count; i++) {
        if (!list[i].derivative_of) continue;
        for (j = 0; j < count; j++) {
            if ((int)list[j].vr + 1 == list[i].derivative_of) list[j].is_state = 1;
        }
    }
    free(text);
    *vars = list, *n = count;
    return 0;
}

/* numberOfEventIndicators of FMI 3.0: the <EventIndicator> elements. */
static inline size_t fmu_host_event_indicators3(const char *dir)
{
    char *text = fmu_host_read_model_description(dir);
    const char *p;
    size_t k = 0;
    if (!text) return 0;
    for (p = strstr(text, "<EventIndicator "); p; p = strstr(p + 1, "<EventIndicator ")) k++;
    free(text);
    return k;
}

#endif
