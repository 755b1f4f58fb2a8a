/*
 * A minimal FMI 2.0 host for our C drivers (benchmark, memcheck, concurrency, long runs):
 * loads an FMU's shared library (from an unzipped FMU) and resolves every fmi2 function,
 * and reads what a driver needs from modelDescription.xml (GUID, value references, the
 * list of scalar variables).
 * Header-only; dlopen on POSIX (link with -ldl), LoadLibrary on Windows. The binary is
 * looked for in binaries/FMU_HOST_PLATFORM (default: this build's own platform). Every
 * function is static inline, so a driver that uses only some of them compiles
 * warning-free with -Wall -Wextra.
 */
#ifndef WORMGEAR_FMU_HOST_H
#define WORMGEAR_FMU_HOST_H

#ifdef _WIN32
#include <windows.h>
#define FMU_HOST_SUFFIX ".dll"
#ifndef FMU_HOST_PLATFORM
#define FMU_HOST_PLATFORM "win64"
#endif
#else
#include <dlfcn.h>
#define FMU_HOST_SUFFIX ".so"
#ifndef FMU_HOST_PLATFORM
#if defined(__aarch64__)
#define FMU_HOST_PLATFORM "aarch64-linux"
#else
#define FMU_HOST_PLATFORM "linux64"
#endif
#endif
#endif
#include <stdarg.h>
#include <stdint.h>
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

#ifdef _WIN32
static inline void *fmu_host_open(const char *path) { return (void *)LoadLibraryA(path); }
static inline void *fmu_host_symbol(void *lib, const char *name)
{
    return (void *)(intptr_t)GetProcAddress((HMODULE)lib, name);
}
static inline void fmu_host_close(void *lib) { FreeLibrary((HMODULE)lib); }
static inline const char *fmu_host_load_error(void) { return "LoadLibrary failed"; }
#else
static inline void *fmu_host_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static inline void *fmu_host_symbol(void *lib, const char *name) { return dlsym(lib, name); }
static inline void fmu_host_close(void *lib) { dlclose(lib); }
static inline const char *fmu_host_load_error(void) { return dlerror(); }
#endif

/* Opens <unzipped>/binaries/<platform>/<identifier>.<so|dll>, its path in path; NULL (after
 * a message) if it cannot be loaded. */
static inline void *fmu_host_open_binary(const char *unzipped_dir, const char *platform,
                                         const char *identifier, char *path, size_t path_size)
{
    void *library;
    snprintf(path, path_size, "%s/binaries/%s/%s%s", unzipped_dir, platform, identifier,
             FMU_HOST_SUFFIX);
    library = fmu_host_open(path);
    if (!library) fprintf(stderr, "fmu_host: cannot load %s: %s\n", path, fmu_host_load_error());
    return library;
}

/* Loads <unzipped>/binaries/<FMU_HOST_PLATFORM>/<identifier>.<so|dll>. 0 on success. */
static inline int fmu_api_load(FmuApi *api, const char *unzipped_dir, const char *identifier)
{
    char path[4096];
    memset(api, 0, sizeof(*api));
    api->library = fmu_host_open_binary(unzipped_dir, FMU_HOST_PLATFORM, identifier, path,
                                        sizeof(path));
    if (!api->library) return 1;
#define FMU_HOST_RESOLVE(name)                                                        \
    *(void **)(&api->name) = fmu_host_symbol(api->library, "fmi2" #name);             \
    if (!api->name) {                                                                 \
        fprintf(stderr, "fmu_host: %s lacks fmi2%s\n", path, #name);                  \
        fmu_host_close(api->library);                                                 \
        api->library = NULL;                                                          \
        return 1;                                                                     \
    }
    FMU_HOST_FUNCTIONS(FMU_HOST_RESOLVE)
#undef FMU_HOST_RESOLVE
    return 0;
}

static inline void fmu_api_unload(FmuApi *api)
{
    if (api->library) fmu_host_close(api->library);
    api->library = NULL;
}

/* Logger: prints errors (always) and other messages when FMU_HOST_VERBOSE is set. */
static inline void fmu_host_logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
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
static inline int fmu_host_value_reference(const char *unzipped_dir, const char *name, fmi2ValueReference *vr)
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
    /* the attribute may follow on the next line (as other tools write it) */
    snprintf(needle, sizeof(needle), "name=\"%s\"", name);
    for (hit = strstr(text, needle); hit; hit = strstr(hit + 1, needle)) {
        const char *end = strchr(hit, '>'), *ref = strstr(hit, "valueReference=\"");
        if (hit > text && (hit[-1] == ' ' || hit[-1] == '\n' || hit[-1] == '\t')
            && ref && (!end || ref < end)) {
            *vr = (fmi2ValueReference)strtoul(ref + strlen("valueReference=\""), NULL, 10);
            break;
        }
    }
    free(text);
    return hit ? 0 : 1;
}

/* The guid attribute of modelDescription.xml, copied into guid (size >= 64). */
static inline int fmu_host_guid(const char *unzipped_dir, char *guid, size_t size)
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

/* The whole of <unzipped>/modelDescription.xml as a string (free it), or NULL. */
static inline char *fmu_host_read_model_description(const char *unzipped_dir)
{
    char path[4096], *text;
    long size;
    FILE *f;
    snprintf(path, sizeof(path), "%s/modelDescription.xml", unzipped_dir);
    f = fopen(path, "rb");
    if (!f) return NULL;
    if (fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return NULL;
    }
    text = (char *)malloc((size_t)size + 1);
    if (!text || fread(text, 1, (size_t)size, f) != (size_t)size) {
        fclose(f);
        free(text);
        return NULL;
    }
    fclose(f);
    text[size] = '\0';
    return text;
}

/* Copies the value of attribute `name` of the tag that starts at `tag` (up to its '>')
 * into out. Returns 0 if found. */
static inline int fmu_host_tag_attribute(const char *tag, const char *name, char *out, size_t size)
{
    const char *end = strchr(tag, '>'), *p = tag;
    size_t len = strlen(name);
    if (!end) return 1;
    while ((p = strstr(p, name)) != NULL && p < end) {
        if (p > tag && p[-1] == ' ' && p[len] == '=' && p[len + 1] == '"') {
            const char *v = p + len + 2, *q = strchr(v, '"');
            if (!q || q > end || (size_t)(q - v) >= size) return 1;
            memcpy(out, v, (size_t)(q - v));
            out[q - v] = '\0';
            return 0;
        }
        p += len;
    }
    return 1;
}

/* An attribute of the root element fmiModelDescription, or of the first element that
 * has it (e.g. "modelIdentifier", "numberOfEventIndicators"). Returns 0 if found. */
static inline int fmu_host_attribute(const char *unzipped_dir, const char *name, char *out,
                                     size_t size)
{
    char *text = fmu_host_read_model_description(unzipped_dir), needle[128];
    const char *hit;
    int rc = 1;
    if (!text) return 1;
    snprintf(needle, sizeof(needle), " %s=\"", name);
    hit = strstr(text, needle);
    if (hit) {
        const char *tag = hit;
        while (tag > text && *tag != '<') tag--;
        rc = fmu_host_tag_attribute(tag, name, out, size);
    }
    free(text);
    return rc;
}

/* One ScalarVariable of the model description. */
typedef struct {
    char name[128];
    fmi2ValueReference vr;
    char type;              /* 'R' Real, 'I' Integer, 'B' Boolean, 'E' Enumeration, 'S' String */
    char causality[24];     /* parameter, calculatedParameter, input, output, local, independent */
    char variability[16];   /* constant, fixed, tunable, discrete, continuous */
    int has_start;
    double start;           /* Real, Integer, Enumeration and Boolean (0/1) start values */
    int derivative_of;      /* der(x): 1-based index of x in the list, else 0 */
    int is_state;           /* 1 if some variable is its derivative */
} FmuVariable;

/* Every ScalarVariable in document order; *vars is malloc'ed (free it). Returns 0 on
 * success. States are recognized by the derivative="" attribute of their derivatives. */
static inline int fmu_host_variables(const char *unzipped_dir, FmuVariable **vars, size_t *n)
{
    char *text = fmu_host_read_model_description(unzipped_dir), buf[256];
    const char *p;
    size_t count = 0, cap = 64;
    FmuVariable *list;
    *vars = NULL;
    *n = 0;
    if (!text) return 1;
    list = (FmuVariable *)calloc(cap, sizeof(FmuVariable));
    if (!list) {
        free(text);
        return 1;
    }
    for (p = strstr(text, "<ScalarVariable "); p; p = strstr(p + 1, "<ScalarVariable ")) {
        FmuVariable *v;
        const char *type_tag;
        if (count == cap) {
            FmuVariable *bigger = (FmuVariable *)realloc(list, 2 * cap * sizeof(FmuVariable));
            if (!bigger) {
                free(list);
                free(text);
                return 1;
            }
            memset(bigger + cap, 0, cap * sizeof(FmuVariable));
            list = bigger;
            cap *= 2;
        }
        v = &list[count++];
        if (fmu_host_tag_attribute(p, "name", v->name, sizeof(v->name))
            || fmu_host_tag_attribute(p, "valueReference", buf, sizeof(buf))) {
            free(list);
            free(text);
            return 1;
        }
        v->vr = (fmi2ValueReference)strtoul(buf, NULL, 10);
        if (fmu_host_tag_attribute(p, "causality", v->causality, sizeof(v->causality)))
            strcpy(v->causality, "local");
        if (fmu_host_tag_attribute(p, "variability", v->variability, sizeof(v->variability)))
            strcpy(v->variability, "continuous");
        type_tag = strchr(p, '>');
        type_tag = type_tag ? strchr(type_tag, '<') : NULL;
        v->type = '?';
        if (type_tag) {
            if (!strncmp(type_tag, "<Real", 5)) v->type = 'R';
            else if (!strncmp(type_tag, "<Integer", 8)) v->type = 'I';
            else if (!strncmp(type_tag, "<Boolean", 8)) v->type = 'B';
            else if (!strncmp(type_tag, "<Enumeration", 12)) v->type = 'E';
            else if (!strncmp(type_tag, "<String", 7)) v->type = 'S';
            if (!fmu_host_tag_attribute(type_tag, "derivative", buf, sizeof(buf)))
                v->derivative_of = (int)strtol(buf, NULL, 10);
            if (v->type != 'S' && !fmu_host_tag_attribute(type_tag, "start", buf, sizeof(buf))) {
                v->has_start = 1;
                v->start = !strcmp(buf, "true") ? 1.0 : !strcmp(buf, "false") ? 0.0
                                                                                 : strtod(buf, NULL);
            }
        }
    }
    {
        size_t i;
        for (i = 0; i < count; i++) {
            int j = list[i].derivative_of;
            if (j >= 1 && (size_t)j <= count) list[j - 1].is_state = 1;
        }
    }
    free(text);
    *vars = list;
    *n = count;
    return 0;
}

/* Value references of the variables of one type ('R', 'I' with 'E', 'B') whose causality
 * is `causality` (NULL: any). Returns how many were written (at most max). */
static inline size_t fmu_host_select(const FmuVariable *vars, size_t n, char type,
                                     const char *causality, fmi2ValueReference *out, size_t max)
{
    size_t i, k = 0;
    for (i = 0; i < n && k < max; i++) {
        const char t = vars[i].type == 'E' ? 'I' : vars[i].type;
        if (t != type) continue;
        if (causality && strcmp(vars[i].causality, causality) != 0) continue;
        out[k++] = vars[i].vr;
    }
    return k;
}

/* The variable named `name`, or NULL. */
static inline const FmuVariable *fmu_host_find(const FmuVariable *vars, size_t n, const char *name)
{
    size_t i;
    for (i = 0; i < n; i++) {
        if (!strcmp(vars[i].name, name)) return &vars[i];
    }
    return NULL;
}

#endif
