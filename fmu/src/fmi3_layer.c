/*
 * The FMI 3.0 layer of the WormGear FMUs: every fmi3 function of Model Exchange and
 * Co-Simulation, on top of the FMI 2.0 layer (fmi2_layer.c, compiled into the same
 * translation unit under the prefix wg2_, see all3.c). The model contract, the physics, the
 * integrator, the state machine and the FMU state are the FMI 2.0 layer's; this file maps
 * the calls, types and callbacks of FMI 3.0 onto it:
 *   Float64 <-> Real, Int32 <-> Integer, Int64 <-> Enumeration, Boolean (bool) <-> Boolean;
 *   the independent variable time (value reference N_VARIABLES) reads the instance's time;
 *   the FMI 3.0 logger (no varargs, no instance name) behind an FMI 2.0 logger;
 *   fmi3EnterInitializationMode = fmi2SetupExperiment + fmi2EnterInitializationMode,
 *   fmi3UpdateDiscreteStates = fmi2NewDiscreteStates,
 *   fmi3GetDirectionalDerivative = fmi2GetDirectionalDerivative (exact, model_tangent), and
 *   fmi3GetAdjointDerivative from one of those per known.
 * Not provided (fmi3Error with a message): configuration mode, clocks, scheduled execution,
 * event mode in Co-Simulation, output derivatives, and
 * the variable types the FMUs do not have (Float32, Int8..UInt64 but Int32/Int64, String,
 * Binary).
 */
#include "fmi3Functions.h"

#define WG3_TIME_VR ((fmi3ValueReference)N_VARIABLES)
#define WG3_MAGIC 0x57474933u   /* "WGI3" */

typedef struct {
    uint32_t magic;
    fmi2Component c2;                 /* the FMI 2.0 instance that does the work */
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    const char *call;                 /* the fmi3 function in progress, for the log */
    WglValues before_step;            /* Co-Simulation: the values a discarded step restores */
} Wg3Instance;

/* FMI 2.0 words in the FMI 2.0 layer's messages and what an FMI 3.0 user knows them as.
 * A NULL replacement drops the word with the ", " before it (a state FMI 3.0 lacks, in a
 * list of states). Any other fmi2 name becomes its fmi3 namesake. */
static const char *const wg3_terms[][2] = {
    {"fmi2SetupExperiment", "fmi3EnterInitializationMode"},
    {"fmi2GetReal", "fmi3GetFloat64"}, {"fmi2SetReal", "fmi3SetFloat64"},
    {"fmi2GetInteger", "fmi3GetInt32"}, {"fmi2SetInteger", "fmi3SetInt32"},
    {"fmi2GetFMUstate", "fmi3GetFMUState"}, {"fmi2SetFMUstate", "fmi3SetFMUState"},
    {"fmi2FreeFMUstate", "fmi3FreeFMUState"},
    {"fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"},
    {"fmi2SerializeFMUstate", "fmi3SerializeFMUState"},
    {"fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"},
    {"fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates"},
    {"fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives"},
    {"fmi2GetRealOutputDerivatives", "fmi3GetOutputDerivatives"},
    {"fmi2Instantiate", "fmi3Instantiate"},
    {"GUID", "instantiation token"},
    {"StepComplete", "StepMode"}, {"StepFailed", "StepDiscarded"},
    {"StepInProgress", NULL}, {"StepCanceled", NULL},
};

static int wg3_word_char(char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

/* Rewrites one message of the FMI 2.0 layer in FMI 3.0 terms into out. The name before
 * the first ':' is the reporting function: that is the fmi3 call in progress. */
static void wg3_translate(const Wg3Instance *w, const char *in, char *out, size_t size)
{
    size_t i = 0, j = 0;
    if (size == 0) return;
    while (in[i] != '\0' && j + 1 < size) {
        size_t len = 0, k;
        const char *with = NULL;
        int known = 0;
        if ((i > 0 && wg3_word_char(in[i - 1])) || !wg3_word_char(in[i])) {
            out[j++] = in[i++];
            continue;
        }
        while (wg3_word_char(in[i + len])) len++;
        for (k = 0; k < sizeof(wg3_terms) / sizeof(wg3_terms[0]); k++) {
            if (strlen(wg3_terms[k][0]) == len && strncmp(in + i, wg3_terms[k][0], len) == 0) {
                with = wg3_terms[k][1];
                known = 1;
                break;
            }
        }
        if (i == 0 && in[len] == ':' && strncmp(in, "fmi2", 4) == 0 && w->call) {
            with = w->call, known = 1;
        }
        if (known && with == NULL) {            /* drop ", Word" */
            if (j >= 2 && out[j - 2] == ',' && out[j - 1] == ' ') j -= 2;
            i += len;
        } else if (known) {
            j += (size_t)snprintf(out + j, size - j, "%s", with);
            i += len;
        } else if (len > 4 && strncmp(in + i, "fmi2", 4) == 0) {
            j += (size_t)snprintf(out + j, size - j, "fmi3%.*s", (int)(len - 4), in + i + 4);
            i += len;
        } else {
            for (k = 0; k < len && j + 1 < size; k++) out[j++] = in[i++];
            i += len - k;
        }
        if (j >= size) j = size - 1;
    }
    out[j] = '\0';
}

/* The FMI 2.0 layer formats its messages (and doubles '%', since FMI 2.0 loggers treat the
 * message as a format): undo that, put it in FMI 3.0 terms, and hand it to the FMI 3.0
 * logger. */
static void wg3_logger(fmi2ComponentEnvironment env, fmi2String instanceName, fmi2Status status,
                       fmi2String category, fmi2String message, ...)
{
    const Wg3Instance *w = (const Wg3Instance *)env;
    char text[2 * WGL_MSG_LEN], text3[2 * WGL_MSG_LEN];
    va_list args;
    (void)instanceName;
    if (w == NULL || w->log == NULL) return;
    va_start(args, message);
    vsnprintf(text, sizeof(text), message, args);
    va_end(args);
    wg3_translate(w, text, text3, sizeof(text3));
    w->log(w->env, (fmi3Status)status, category, text3);
}

static void *wg3_calloc(size_t n, size_t size) { return calloc(n ? n : 1, size ? size : 1); }

static Wg3Instance *wg3(fmi3Instance instance)
{
    Wg3Instance *w = (Wg3Instance *)instance;
    return (w != NULL && w->magic == WG3_MAGIC) ? w : NULL;
}

/* A message for a call that does not reach the FMI 2.0 layer. */
static fmi3Status wg3_error(const Wg3Instance *w, const char *format, ...)
{
    char text[WGL_MSG_LEN];
    va_list args;
    if (w == NULL || w->log == NULL) return fmi3Error;
    va_start(args, format);
    vsnprintf(text, sizeof(text), format, args);
    va_end(args);
    w->log(w->env, fmi3Error, "logStatusError", text);
    return fmi3Error;
}

/* Common prologue: the instance, or fmi3Error for a handle this layer did not create. */
#define WG3_BEGIN(fn)                                                           \
    Wg3Instance *w = wg3(instance);                                             \
    if (w == NULL) return fmi3Error;                                            \
    w->call = (fn)

static fmi3Status wg3_status(fmi2Status s)
{
    return s == fmi2Pending ? fmi3Error : (fmi3Status)s;
}

/* ------------------------------------------------------------------ life cycle */

const char *fmi3GetVersion(void)
{
    return fmi3Version;
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    WG3_BEGIN("fmi3SetDebugLogging");
    return wg3_status(wg2_fmi2SetDebugLogging(w->c2, loggingOn ? fmi2True : fmi2False,
                                              nCategories, categories));
}

static fmi3Instance wg3_instantiate(const char *fn, fmi2Type type, fmi3String instanceName,
                                    fmi3String instantiationToken, fmi3Boolean visible,
                                    fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                                    fmi3LogMessageCallback logMessage)
{
    fmi2CallbackFunctions cb;
    Wg3Instance *w = (Wg3Instance *)calloc(1, sizeof(Wg3Instance));
    if (w == NULL) return NULL;
    w->magic = WG3_MAGIC;
    w->env = env;
    w->log = logMessage;
    w->call = fn;
    cb.logger = wg3_logger;
    cb.allocateMemory = wg3_calloc;
    cb.freeMemory = free;
    cb.stepFinished = NULL;
    cb.componentEnvironment = w;
    w->c2 = wg2_fmi2Instantiate(instanceName, type, instantiationToken, "", &cb,
                                visible ? fmi2True : fmi2False, loggingOn ? fmi2True : fmi2False);
    if (w->c2 == NULL) {
        free(w);
        return NULL;
    }
    return w;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)resourcePath;
    return wg3_instantiate("fmi3InstantiateModelExchange", fmi2ModelExchange, instanceName,
                           instantiationToken, visible, loggingOn, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)resourcePath, (void)earlyReturnAllowed, (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables, (void)intermediateUpdate;
    if (eventModeUsed) {
        if (logMessage) {
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "fmi3InstantiateCoSimulation: eventModeUsed = true, but this FMU has no "
                       "event mode in Co-Simulation (hasEventMode = false): its events are "
                       "handled inside fmi3DoStep.");
        }
        return NULL;
    }
    return wg3_instantiate("fmi3InstantiateCoSimulation", fmi2CoSimulation, instanceName,
                           instantiationToken, visible, loggingOn, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    if (logMessage) {
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: this FMU provides Model Exchange and "
                   "Co-Simulation only.");
    }
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Wg3Instance *w = wg3(instance);
    if (w == NULL) return;
    w->call = "fmi3FreeInstance";
    wg2_fmi2FreeInstance(w->c2);
    w->magic = 0;
    free(w);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    fmi2Status s;
    WG3_BEGIN("fmi3EnterInitializationMode");
    s = wg2_fmi2SetupExperiment(w->c2, toleranceDefined ? fmi2True : fmi2False, tolerance,
                                startTime, stopTimeDefined ? fmi2True : fmi2False, stopTime);
    if (s > fmi2Warning) return wg3_status(s);
    return wg3_status(wg2_fmi2EnterInitializationMode(w->c2));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    WG3_BEGIN("fmi3ExitInitializationMode");
    return wg3_status(wg2_fmi2ExitInitializationMode(w->c2));
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    WG3_BEGIN("fmi3EnterEventMode");
    return wg3_status(wg2_fmi2EnterEventMode(w->c2));
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    WG3_BEGIN("fmi3Terminate");
    return wg3_status(wg2_fmi2Terminate(w->c2));
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    WG3_BEGIN("fmi3Reset");
    return wg3_status(wg2_fmi2Reset(w->c2));
}

/* ------------------------------------------------------------------ variables */

static const char *wg3_type_name(VariableType type)
{
    switch (type) {
    case VT_REAL: return "Float64";
    case VT_INTEGER: return "Int32";
    case VT_ENUMERATION: return "Int64 (an enumeration)";
    case VT_BOOLEAN: return "Boolean";
    }
    return "(unknown)";
}

/* 1 if the arrays are there, nValues fits and every value reference names a variable of
 * the FMI 3.0 type asked for (Float64 also: the independent variable time). */
static int wg3_types_match(Wg3Instance *w, const char *fn, const fmi3ValueReference vr[], size_t n,
                           VariableType type, const void *values, size_t nValues)
{
    size_t i;
    if (n > 0 && vr == NULL) return wg3_error(w, "%s: valueReferences must not be NULL.", fn), 0;
    if (n > 0 && values == NULL) return wg3_error(w, "%s: values must not be NULL.", fn), 0;
    if (nValues != n) {
        wg3_error(w, "%s: nValues = %lu differs from nValueReferences = %lu (the FMU has "
                  "scalar variables only).", fn, (unsigned long)nValues, (unsigned long)n);
        return 0;
    }
    for (i = 0; i < n; i++) {
        if (type == VT_REAL && vr[i] == WG3_TIME_VR) continue;
        if (vr[i] > WG3_TIME_VR) {
            wg3_error(w, "%s: value reference %u is out of range (the model has 0..%u).", fn,
                      (unsigned)vr[i], (unsigned)WG3_TIME_VR);
            return 0;
        }
        if (vr[i] == WG3_TIME_VR || MODEL_VARIABLES[vr[i]].type != type) {
            wg3_error(w, "%s: variable '%s' (value reference %u) is of type %s, not %s.", fn,
                      vr[i] == WG3_TIME_VR ? "time" : MODEL_VARIABLES[vr[i]].name,
                      (unsigned)vr[i], vr[i] == WG3_TIME_VR ? "Float64"
                                                           : wg3_type_name(MODEL_VARIABLES[vr[i]].type),
                      wg3_type_name(type));
            return 0;
        }
    }
    return 1;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{
    size_t i;
    WG3_BEGIN("fmi3GetFloat64");
    if (!wg3_types_match(w, "fmi3GetFloat64", valueReferences, nValueReferences, VT_REAL, values,
                         nValues)) {
        return fmi3Error;
    }
    for (i = 0; i < nValueReferences;) {
        size_t run = 0;
        fmi2Status s;
        if (valueReferences[i] == WG3_TIME_VR) {
            values[i++] = ((ModelEnv *)w->c2)->v.time;
            continue;
        }
        /* a run of model variables in one call: one trace line in the log, not one each */
        while (i + run < nValueReferences && valueReferences[i + run] != WG3_TIME_VR) run++;
        s = wg2_fmi2GetReal(w->c2, &valueReferences[i], run, &values[i]);
        if (s != fmi2OK) return wg3_status(s);
        i += run;
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{
    size_t i;
    WG3_BEGIN("fmi3SetFloat64");
    if (!wg3_types_match(w, "fmi3SetFloat64", valueReferences, nValueReferences, VT_REAL, values,
                         nValues)) {
        return fmi3Error;
    }
    for (i = 0; i < nValueReferences; i++) {
        if (valueReferences[i] == WG3_TIME_VR) {
            return wg3_error(w, "fmi3SetFloat64: the independent variable time cannot be set "
                             "(Model Exchange: fmi3SetTime).");
        }
    }
    return wg3_status(wg2_fmi2SetReal(w->c2, valueReferences, nValueReferences, values));
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues)
{
    WG3_BEGIN("fmi3GetInt32");
    if (!wg3_types_match(w, "fmi3GetInt32", valueReferences, nValueReferences, VT_INTEGER, values,
                         nValues)) {
        return fmi3Error;
    }
    return wg3_status(wg2_fmi2GetInteger(w->c2, valueReferences, nValueReferences, values));
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues)
{
    WG3_BEGIN("fmi3SetInt32");
    if (!wg3_types_match(w, "fmi3SetInt32", valueReferences, nValueReferences, VT_INTEGER, values,
                         nValues)) {
        return fmi3Error;
    }
    return wg3_status(wg2_fmi2SetInteger(w->c2, valueReferences, nValueReferences, values));
}

/* Enumerations are Int64 in FMI 3.0. */
fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int64 values[], size_t nValues)
{
    size_t i;
    WG3_BEGIN("fmi3GetInt64");
    if (!wg3_types_match(w, "fmi3GetInt64", valueReferences, nValueReferences, VT_ENUMERATION, values,
                         nValues)) {
        return fmi3Error;
    }
    for (i = 0; i < nValueReferences; i++) {
        fmi2Integer v;
        const fmi2Status s = wg2_fmi2GetInteger(w->c2, &valueReferences[i], 1, &v);
        if (s != fmi2OK) return wg3_status(s);
        values[i] = v;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int64 values[], size_t nValues)
{
    size_t i;
    WG3_BEGIN("fmi3SetInt64");
    if (!wg3_types_match(w, "fmi3SetInt64", valueReferences, nValueReferences, VT_ENUMERATION, values,
                         nValues)) {
        return fmi3Error;
    }
    for (i = 0; i < nValueReferences; i++) {
        fmi2Integer v;
        fmi2Status s;
        if (values[i] < INT32_MIN || values[i] > INT32_MAX) {
            return wg3_error(w, "fmi3SetInt64: %s = %lld is not a value of its enumeration.",
                             MODEL_VARIABLES[valueReferences[i]].name, (long long)values[i]);
        }
        v = (fmi2Integer)values[i];
        s = wg2_fmi2SetInteger(w->c2, &valueReferences[i], 1, &v);
        if (s != fmi2OK) return wg3_status(s);
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Boolean values[], size_t nValues)
{
    size_t i;
    WG3_BEGIN("fmi3GetBoolean");
    if (!wg3_types_match(w, "fmi3GetBoolean", valueReferences, nValueReferences, VT_BOOLEAN, values,
                         nValues)) {
        return fmi3Error;
    }
    for (i = 0; i < nValueReferences; i++) {
        fmi2Boolean v;
        const fmi2Status s = wg2_fmi2GetBoolean(w->c2, &valueReferences[i], 1, &v);
        if (s != fmi2OK) return wg3_status(s);
        values[i] = v != fmi2False;
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Boolean values[], size_t nValues)
{
    size_t i;
    WG3_BEGIN("fmi3SetBoolean");
    if (!wg3_types_match(w, "fmi3SetBoolean", valueReferences, nValueReferences, VT_BOOLEAN, values,
                         nValues)) {
        return fmi3Error;
    }
    for (i = 0; i < nValueReferences; i++) {
        const fmi2Boolean v = values[i] ? fmi2True : fmi2False;
        const fmi2Status s = wg2_fmi2SetBoolean(w->c2, &valueReferences[i], 1, &v);
        if (s != fmi2OK) return wg3_status(s);
    }
    return fmi3OK;
}

/* The types the FMUs have no variables of. */
#define WG3_NO_SUCH_TYPE(fn, T, constness)                                                       \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference valueReferences[],          \
                  size_t nValueReferences, constness T values[], size_t nValues)              \
    {                                                                                        \
        WG3_BEGIN(#fn);                                                                      \
        (void)valueReferences, (void)values, (void)nValues;                                  \
        if (nValueReferences == 0) return fmi3OK;                                            \
        return wg3_error(w, "%s: this FMU has no variables of this type.", #fn);             \
    }

WG3_NO_SUCH_TYPE(fmi3GetFloat32, fmi3Float32, )
WG3_NO_SUCH_TYPE(fmi3GetInt8, fmi3Int8, )
WG3_NO_SUCH_TYPE(fmi3GetUInt8, fmi3UInt8, )
WG3_NO_SUCH_TYPE(fmi3GetInt16, fmi3Int16, )
WG3_NO_SUCH_TYPE(fmi3GetUInt16, fmi3UInt16, )
WG3_NO_SUCH_TYPE(fmi3GetUInt32, fmi3UInt32, )
WG3_NO_SUCH_TYPE(fmi3GetUInt64, fmi3UInt64, )
WG3_NO_SUCH_TYPE(fmi3GetString, fmi3String, )
WG3_NO_SUCH_TYPE(fmi3SetFloat32, fmi3Float32, const)
WG3_NO_SUCH_TYPE(fmi3SetInt8, fmi3Int8, const)
WG3_NO_SUCH_TYPE(fmi3SetUInt8, fmi3UInt8, const)
WG3_NO_SUCH_TYPE(fmi3SetInt16, fmi3Int16, const)
WG3_NO_SUCH_TYPE(fmi3SetUInt16, fmi3UInt16, const)
WG3_NO_SUCH_TYPE(fmi3SetUInt32, fmi3UInt32, const)
WG3_NO_SUCH_TYPE(fmi3SetUInt64, fmi3UInt64, const)
WG3_NO_SUCH_TYPE(fmi3SetString, fmi3String, const)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues)
{
    WG3_BEGIN("fmi3GetBinary");
    (void)valueReferences, (void)valueSizes, (void)values, (void)nValues;
    return nValueReferences == 0 ? fmi3OK
                                 : wg3_error(w, "fmi3GetBinary: this FMU has no Binary variables.");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    WG3_BEGIN("fmi3SetBinary");
    (void)valueReferences, (void)valueSizes, (void)values, (void)nValues;
    return nValueReferences == 0 ? fmi3OK
                                 : wg3_error(w, "fmi3SetBinary: this FMU has no Binary variables.");
}

/* ------------------------------------------------------------------ what is not provided */

static fmi3Status wg3_unsupported(fmi3Instance instance, const char *fn, const char *why)
{
    WG3_BEGIN(fn);
    return wg3_error(w, "%s: not provided by this FMU (%s).", fn, why);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[])
{
    (void)valueReferences, (void)nValueReferences, (void)values;
    return wg3_unsupported(instance, "fmi3GetClock", "it has no clocks");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[])
{
    (void)valueReferences, (void)nValueReferences, (void)values;
    return wg3_unsupported(instance, "fmi3SetClock", "it has no clocks");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference, (void)nDependencies;
    return wg3_unsupported(instance, "fmi3GetNumberOfVariableDependencies",
                           "the model description lists no dependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies)
{
    (void)dependent, (void)elementIndicesOfDependent, (void)independents;
    (void)elementIndicesOfIndependents, (void)dependencyKinds, (void)nDependencies;
    return wg3_unsupported(instance, "fmi3GetVariableDependencies",
                           "the model description lists no dependencies");
}

/* The seed and sensitivity vectors must match the unknowns and knowns they belong to. */
static int wg3_derivative_sizes_ok(Wg3Instance *w, const char *fn, size_t nSeed, size_t nSeedWant,
                                   size_t nSensitivity, size_t nSensitivityWant)
{
    if (nSeed == nSeedWant && nSensitivity == nSensitivityWant) return 1;
    wg3_error(w, "%s: nSeed = %lu and nSensitivity = %lu must be %lu and %lu (scalar "
              "variables only).", fn, (unsigned long)nSeed, (unsigned long)nSensitivity,
              (unsigned long)nSeedWant, (unsigned long)nSensitivityWant);
    return 0;
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    WG3_BEGIN("fmi3GetDirectionalDerivative");
    if (!wg3_derivative_sizes_ok(w, "fmi3GetDirectionalDerivative", nSeed, nKnowns,
                                 nSensitivity, nUnknowns)) return fmi3Error;
    return wg3_status(wg2_fmi2GetDirectionalDerivative(w->c2, unknowns, nUnknowns, knowns,
                                                       nKnowns, seed, sensitivity));
}

/* sensitivity = J^T*seed, one exact forward derivative per known: the FMUs have a handful
 * of knowns, so the transpose costs no more than the Jacobian itself. */
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    static const char fn[] = "fmi3GetAdjointDerivative";
    fmi3Float64 column[N_VARIABLES];
    size_t i, j;
    WG3_BEGIN(fn);
    if (!wg3_derivative_sizes_ok(w, fn, nSeed, nUnknowns, nSensitivity, nKnowns)) return fmi3Error;
    if (nUnknowns > N_VARIABLES) {
        return wg3_error(w, "%s: nUnknowns = %lu exceeds the %d variables of the model.", fn,
                         (unsigned long)nUnknowns, (int)N_VARIABLES);
    }
    if ((nKnowns > 0 && (knowns == NULL || sensitivity == NULL))
        || (nUnknowns > 0 && (unknowns == NULL || seed == NULL))) {
        return wg3_error(w, "%s: the arguments unknowns, seed (nUnknowns = %lu) and knowns, "
                         "sensitivity (nKnowns = %lu) must not be NULL.", fn,
                         (unsigned long)nUnknowns, (unsigned long)nKnowns);
    }
    for (j = 0; j < nKnowns; j++) {
        const fmi3Float64 one = 1.0;
        const fmi2Status s = wg2_fmi2GetDirectionalDerivative(w->c2, unknowns, nUnknowns,
                                                              knowns + j, 1, &one, column);
        if (s != fmi2OK) return wg3_status(s);
        sensitivity[j] = 0.0;
        for (i = 0; i < nUnknowns; i++) sensitivity[j] += seed[i] * column[i];
    }
    return fmi3OK;
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return wg3_unsupported(instance, "fmi3EnterConfigurationMode", "it has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return wg3_unsupported(instance, "fmi3ExitConfigurationMode", "it has no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences, (void)nValueReferences, (void)intervals, (void)qualifiers;
    return wg3_unsupported(instance, "fmi3GetIntervalDecimal", "it has no clocks");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions, (void)qualifiers;
    return wg3_unsupported(instance, "fmi3GetIntervalFraction", "it has no clocks");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[])
{
    (void)valueReferences, (void)nValueReferences, (void)shifts;
    return wg3_unsupported(instance, "fmi3GetShiftDecimal", "it has no clocks");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[])
{
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    return wg3_unsupported(instance, "fmi3GetShiftFraction", "it has no clocks");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[])
{
    (void)valueReferences, (void)nValueReferences, (void)intervals;
    return wg3_unsupported(instance, "fmi3SetIntervalDecimal", "it has no clocks");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[])
{
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    return wg3_unsupported(instance, "fmi3SetIntervalFraction", "it has no clocks");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[])
{
    (void)valueReferences, (void)nValueReferences, (void)shifts;
    return wg3_unsupported(instance, "fmi3SetShiftDecimal", "it has no clocks");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[])
{
    (void)valueReferences, (void)nValueReferences, (void)counters, (void)resolutions;
    return wg3_unsupported(instance, "fmi3SetShiftFraction", "it has no clocks");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return wg3_unsupported(instance, "fmi3EvaluateDiscreteStates", "it has no clocks");
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return wg3_unsupported(instance, "fmi3EnterStepMode", "hasEventMode = false: the instance "
                           "is in step mode after initialization");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues)
{
    (void)valueReferences, (void)nValueReferences, (void)orders, (void)values, (void)nValues;
    return wg3_unsupported(instance, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder = 0");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference, (void)activationTime;
    return wg3_unsupported(instance, "fmi3ActivateModelPartition", "no scheduled execution");
}

/* ------------------------------------------------------------------ FMU state */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    WG3_BEGIN("fmi3GetFMUState");
    return wg3_status(wg2_fmi2GetFMUstate(w->c2, (fmi2FMUstate *)FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    WG3_BEGIN("fmi3SetFMUState");
    return wg3_status(wg2_fmi2SetFMUstate(w->c2, (fmi2FMUstate)FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    WG3_BEGIN("fmi3FreeFMUState");
    return wg3_status(wg2_fmi2FreeFMUstate(w->c2, (fmi2FMUstate *)FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    WG3_BEGIN("fmi3SerializedFMUStateSize");
    return wg3_status(wg2_fmi2SerializedFMUstateSize(w->c2, (fmi2FMUstate)FMUState, size));
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    WG3_BEGIN("fmi3SerializeFMUState");
    return wg3_status(wg2_fmi2SerializeFMUstate(w->c2, (fmi2FMUstate)FMUState,
                                                (fmi2Byte *)serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    WG3_BEGIN("fmi3DeserializeFMUState");
    return wg3_status(wg2_fmi2DeSerializeFMUstate(w->c2, (const fmi2Byte *)serializedState, size,
                                                  (fmi2FMUstate *)FMUState));
}

/* ------------------------------------------------------------------ Model Exchange */

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
{
    fmi2EventInfo info;
    fmi2Status s;
    WG3_BEGIN("fmi3UpdateDiscreteStates");
    memset(&info, 0, sizeof(info));
    s = wg2_fmi2NewDiscreteStates(w->c2, &info);
    if (s > fmi2Warning) return wg3_status(s);
    if (discreteStatesNeedUpdate) *discreteStatesNeedUpdate = info.newDiscreteStatesNeeded != fmi2False;
    if (terminateSimulation) *terminateSimulation = info.terminateSimulation != fmi2False;
    if (nominalsOfContinuousStatesChanged) {
        *nominalsOfContinuousStatesChanged = info.nominalsOfContinuousStatesChanged != fmi2False;
    }
    if (valuesOfContinuousStatesChanged) {
        *valuesOfContinuousStatesChanged = info.valuesOfContinuousStatesChanged != fmi2False;
    }
    if (nextEventTimeDefined) *nextEventTimeDefined = info.nextEventTimeDefined != fmi2False;
    if (nextEventTime) *nextEventTime = info.nextEventTime;
    return wg3_status(s);
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    WG3_BEGIN("fmi3EnterContinuousTimeMode");
    return wg3_status(wg2_fmi2EnterContinuousTimeMode(w->c2));
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    fmi2Boolean enter = fmi2False, stop = fmi2False;
    fmi2Status s;
    WG3_BEGIN("fmi3CompletedIntegratorStep");
    if (enterEventMode == NULL || terminateSimulation == NULL) {
        return wg3_error(w, "fmi3CompletedIntegratorStep: enterEventMode and terminateSimulation "
                         "must not be NULL.");
    }
    s = wg2_fmi2CompletedIntegratorStep(w->c2, noSetFMUStatePriorToCurrentPoint ? fmi2True : fmi2False,
                                        &enter, &stop);
    *enterEventMode = enter != fmi2False;
    *terminateSimulation = stop != fmi2False;
    return wg3_status(s);
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    WG3_BEGIN("fmi3SetTime");
    return wg3_status(wg2_fmi2SetTime(w->c2, time));
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    WG3_BEGIN("fmi3SetContinuousStates");
    return wg3_status(wg2_fmi2SetContinuousStates(w->c2, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    WG3_BEGIN("fmi3GetContinuousStateDerivatives");
    return wg3_status(wg2_fmi2GetDerivatives(w->c2, derivatives, nContinuousStates));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators)
{
    WG3_BEGIN("fmi3GetEventIndicators");
    return wg3_status(wg2_fmi2GetEventIndicators(w->c2, eventIndicators, nEventIndicators));
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    WG3_BEGIN("fmi3GetContinuousStates");
    return wg3_status(wg2_fmi2GetContinuousStates(w->c2, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates)
{
    WG3_BEGIN("fmi3GetNominalsOfContinuousStates");
    return wg3_status(wg2_fmi2GetNominalsOfContinuousStates(w->c2, nominals, nContinuousStates));
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    WG3_BEGIN("fmi3GetNumberOfEventIndicators");
    if (nEventIndicators == NULL) return wg3_error(w, "fmi3GetNumberOfEventIndicators: NULL argument.");
    *nEventIndicators = NZ_DECLARED;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    WG3_BEGIN("fmi3GetNumberOfContinuousStates");
    if (nContinuousStates == NULL) return wg3_error(w, "fmi3GetNumberOfContinuousStates: NULL argument.");
    *nContinuousStates = NX;
    return fmi3OK;
}

/* ------------------------------------------------------------------ Co-Simulation */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    fmi2Status s;
    ModelEnv *env;
    WG3_BEGIN("fmi3DoStep");
    env = (ModelEnv *)w->c2;
    w->before_step = env->v;
    s = wg2_fmi2DoStep(w->c2, currentCommunicationPoint, communicationStepSize,
                       noSetFMUStatePriorToCurrentPoint ? fmi2True : fmi2False);
    if (s == fmi2Discard) {
        /* FMI 3.0 2.2.3: after fmi3Discard the FMU is in the same state as before the call,
         * and the importer may retry (FMI 2.0 instead keeps the part of the step it reached,
         * in its state stepFailed) */
        env->v = w->before_step;
    }
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = env->v.last_successful_time;
    return wg3_status(s);
}
