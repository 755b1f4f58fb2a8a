/*
 * A minimal FMI 2.0 host for our C drivers (benchmark, memcheck, concurrency, long runs):
 * loads an FMU's shared library (from an unzipped FMU) and resolves every fmi2 function.
 * Header-only; POSIX (dlopen). Link with -ldl.
 */
#ifndef WORMGEAR_FMU_HOST_H
#define WORMGEAR_FMU_HOST_H

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define FMU_HOST_FUNCTIONS(X)                                                            \
    X(GetTypesPlatform) X(GetVersion) X(SetDebugLogging) X(Instantiate) X(FreeInstance)  \
    X(SetupExperiment) X(EnterInitializationMode) X(ExitInitializationMode) X(Terminate) \
    X(Reset) X(GetReal) X(GetInteger) X(GetBoolean) X(GetString) X(SetReal)              \
    X(SetInteger) X(SetBoolean) X(SetString) X(GetFMUstate) X(SetFMUstate)               \
    X(FreeFMUstate) X(SerializedFMUstateSize) X(SerializeFMUstate)                       \
    X(DeSerializeFMUstate) X(GetDirectionalDerivative) X(EnterEventMode)                 \
    X(NewDiscreteStates) X(EnterContinuousTimeMode) X(CompletedIntegratorStep)           \
    X(SetTime) X(SetContinuousStates) X(GetDerivatives) X(GetEventIndicators)            \
    X(GetContinuousStates) X(GetNominalsOfContinuousStates) X(SetRealInputDerivatives)   \
    X(GetRealOutputDerivatives) X(DoStep) X(CancelStep) X(GetStatus) X(GetRealStatus)    \
    X(GetIntegerStatus) X(GetBooleanStatus) X(GetStringStatus)

typedef struct {
    void *library;
#define FMU_HOST_FIELD(name) fmi2##name##TYPE *name;
    FMU_HOST_FUNCTIONS(FMU_HOST_FIELD)
#undef FMU_HOST_FIELD
} FmuApi;

/* Loads <unzipped>/binaries/linux64/<identifier>.so. Returns 0 on success. */
static int fmu_api_load(FmuApi *api, const char *unzipped_dir, const char *identifier)
{
    char path[4096];
    memset(api, 0, sizeof(*api));
    snprintf(path, sizeof(path), "%s/binaries/linux64/%s.so", unzipped_dir, identifier);
    api->library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!api->library) {
        fprintf(stderr, "fmu_host: cannot load %s: %s\n", path, dlerror());
        return 1;
    }
#define FMU_HOST_RESOLVE(name)                                                        \
    *(void **)(&api->name) = dlsym(api->library, "fmi2" #name);                       \
    if (!api->name) {                                                                 \
        fprintf(stderr, "fmu_host: %s lacks fmi2%s\n", path, #name);                  \
        dlclose(api->library);                                                        \
        return 1;                                                                     \
    }
    FMU_HOST_FUNCTIONS(FMU_HOST_RESOLVE)
#undef FMU_HOST_RESOLVE
    return 0;
}

static void fmu_api_unload(FmuApi *api)
{
    if (api->library) dlclose(api->library);
    api->library = NULL;
}

/* Logger: prints errors (always) and other messages when FMU_HOST_VERBOSE is set. */
static void fmu_host_logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                            fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env;
    if (status < fmi2Error && !getenv("FMU_HOST_VERBOSE")) return;
    fprintf(stderr, "[%s] %s: ", instance ? instance : "?", category ? category : "?");
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static const fmi2CallbackFunctions FMU_HOST_CALLBACKS = {
    fmu_host_logger, calloc, free, NULL, NULL
};

/* Value reference of a variable by name, read from modelDescription.xml (small files). */
static int fmu_host_value_reference(const char *unzipped_dir, const char *name, fmi2ValueReference *vr)
{
    char path[4096], needle[512], *text, *hit;
    long size;
    FILE *f;
    snprintf(path, sizeof(path), "%s/modelDescription.xml", unzipped_dir);
    f = fopen(path, "rb");
    if (!f) return 1;
    fseek(f, 0, SEEK_END);
    size = ftell(f);
    fseek(f, 0, SEEK_SET);
    text = (char *)malloc((size_t)size + 1);
    if (!text || fread(text, 1, (size_t)size, f) != (size_t)size) {
        fclose(f);
        free(text);
        return 1;
    }
    fclose(f);
    text[size] = '\0';
    snprintf(needle, sizeof(needle), "name=\"%s\" valueReference=\"", name);
    hit = strstr(text, needle);
    if (hit) *vr = (fmi2ValueReference)strtoul(hit + strlen(needle), NULL, 10);
    free(text);
    return hit ? 0 : 1;
}

/* The guid attribute of modelDescription.xml, copied into guid (size >= 64). */
static int fmu_host_guid(const char *unzipped_dir, char *guid, size_t size)
{
    char path[4096], line[1024];
    FILE *f;
    snprintf(path, sizeof(path), "%s/modelDescription.xml", unzipped_dir);
    f = fopen(path, "rb");
    if (!f) return 1;
    while (fgets(line, sizeof(line), f)) {
        char *g = strstr(line, "guid=\"");
        if (g) {
            char *end = strchr(g + 6, '"');
            if (end && (size_t)(end - g - 6) < size) {
                memcpy(guid, g + 6, (size_t)(end - g - 6));
                guid[end - g - 6] = '\0';
                fclose(f);
                return 0;
            }
        }
    }
    fclose(f);
    return 1;
}

#endif
