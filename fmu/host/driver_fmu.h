/*
 * One FMU as the reliability drivers see it: loaded through fmu_host.h, with its value
 * references sorted by type and causality, and the few things every driver does with it
 * (instantiate with the counting callbacks, set parameters by name, feed smooth inputs,
 * read every value, run co-simulation steps while hashing the outputs).
 * FMI 2.0 by default; FMI 3.0 (driver_fmi = 3, a driver's --fmi 3) through the FMI 2.0
 * face of fmu3_host.h, so the same scenarios reach the FMI 3.0 entry points.
 * Header-only, C11; include after fmu_host.h and driver_util.h.
 */
#ifndef WORMGEAR_DRIVER_FMU_H
#define WORMGEAR_DRIVER_FMU_H

#include <math.h>

#include "fmu_host.h"
#include "fmu3_host.h"
#include "driver_util.h"

#define MAX_VARS 512
#define MAX_NX 64

typedef struct {
    const char *dir;
    char id[128];
    char guid[128];
    FmuApi api;
    FmuVariable *vars;
    size_t nvars;
    fmi2ValueReference reals[MAX_VARS], ints[MAX_VARS], bools[MAX_VARS], inputs[MAX_VARS];
    size_t n_reals, n_ints, n_bools, n_inputs;
    size_t nx;
    size_t nz;            /* numberOfEventIndicators */
    int slot3;            /* FMI 3.0: the library's place in fmu3_loaded, else -1 */
    atomic_long instances;
} Fmu;

static int driver_fmi = 2;   /* the FMI version the drivers run */

/* "--fmi 2" or "--fmi 3" at argv[*a] (advanced past it): 1 if it was that option. */
static inline int driver_fmi_option(int argc, char **argv, int *a)
{
    if (strcmp(argv[*a], "--fmi") != 0 || *a + 1 >= argc) return 0;
    driver_fmi = atoi(argv[++*a]);
    if (driver_fmi != 2 && driver_fmi != 3) {
        fprintf(stderr, "driver: --fmi %s: the FMI version is 2 or 3\n", argv[*a]);
        exit(2);
    }
    return 1;
}

static inline int fmu_open(Fmu *f, const char *dir)
{
    size_t i;
    memset(f, 0, sizeof(*f));
    f->dir = dir;
    f->slot3 = -1;
    if (driver_fmi == 3) {
        if (fmu_host_attribute(dir, "modelIdentifier", f->id, sizeof(f->id))
            || fmu_host_attribute(dir, "instantiationToken", f->guid, sizeof(f->guid))
            || fmu_host_variables3(dir, &f->vars, &f->nvars)) {
            fprintf(stderr, "driver: cannot read the FMI 3.0 model description in %s\n", dir);
            return 1;
        }
        f->slot3 = fmu3_n_loaded;
        if (fmu_api_load3(&f->api, dir, f->id, f->guid, f->vars, f->nvars)) return 1;
    } else if (fmu_host_attribute(dir, "modelIdentifier", f->id, sizeof(f->id))
        || fmu_host_guid(dir, f->guid, sizeof(f->guid))
        || fmu_host_variables(dir, &f->vars, &f->nvars) || fmu_api_load(&f->api, dir, f->id)) {
        fprintf(stderr, "driver: cannot open the FMU in %s\n", dir);
        return 1;
    }
    f->n_reals = fmu_host_select(f->vars, f->nvars, 'R', NULL, f->reals, MAX_VARS);
    f->n_ints = fmu_host_select(f->vars, f->nvars, 'I', NULL, f->ints, MAX_VARS);
    f->n_bools = fmu_host_select(f->vars, f->nvars, 'B', NULL, f->bools, MAX_VARS);
    f->n_inputs = fmu_host_select(f->vars, f->nvars, 'R', "input", f->inputs, MAX_VARS);
    for (i = 0; i < f->nvars; i++) f->nx += f->vars[i].is_state ? 1u : 0u;
    if (driver_fmi == 3) {
        f->nz = fmu_host_event_indicators3(dir);
    } else {
        char nz[32];
        f->nz = fmu_host_attribute(dir, "numberOfEventIndicators", nz, sizeof(nz)) == 0
              ? (size_t)strtoul(nz, NULL, 10) : 0u;
    }
    if (f->nx > MAX_NX || f->nz > MAX_NX) {
        fprintf(stderr, "driver: %s has more than %d states\n", f->id, MAX_NX);
        return 1;
    }
    return 0;
}

static inline void fmu_close(Fmu *f)
{
    fmu_api_unload(&f->api);
    if (f->slot3 >= 0 && fmu3_loaded[f->slot3].library) {
        fmu_host_close(fmu3_loaded[f->slot3].library);
        fmu3_loaded[f->slot3].library = NULL;
    }
    free(f->vars);
}

static inline fmi2Component instantiate(Fmu *f, fmi2Type type, const char *name, int logging)
{
    fmi2Component c = f->api.Instantiate(name, type, f->guid, "file:///nonexistent", &DU_CALLBACKS,
                                         fmi2False, logging ? fmi2True : fmi2False);
    CHECK(c != NULL, "%s: instantiation (FMI %d) of %s returned NULL", f->id, driver_fmi, name);
    atomic_fetch_add(&f->instances, 1);
    return c;
}

static inline const FmuVariable *var(const Fmu *f, const char *name)
{
    return fmu_host_find(f->vars, f->nvars, name);
}

/* Sets a variable by name if the FMU has it; returns the status (fmi2OK if absent). */
static inline fmi2Status set_value(Fmu *f, fmi2Component c, const char *name, double value)
{
    const FmuVariable *v = var(f, name);
    if (!v) return fmi2OK;
    if (v->type == 'R') return f->api.SetReal(c, &v->vr, 1, &value);
    if (v->type == 'B') {
        fmi2Boolean b = value != 0.0;
        return f->api.SetBoolean(c, &v->vr, 1, &b);
    }
    {
        fmi2Integer i = (fmi2Integer)value;
        return f->api.SetInteger(c, &v->vr, 1, &i);
    }
}

/* Smooth, bounded input signals, different per input and per seed. */
static inline void set_inputs(Fmu *f, fmi2Component c, double t, int seed)
{
    double u[MAX_VARS];
    size_t j;
    for (j = 0; j < f->n_inputs; j++) {
        u[j] = 8.0 * sin(0.7 * (double)(j + 1) * t + 0.3 * seed + (double)j)
               + 2.0 * cos(2.3 * t + (double)seed);
    }
    if (f->n_inputs) EXPECT_OK(f->api.SetReal(c, f->inputs, f->n_inputs, u));
}

/* Every Real (and Integer, Boolean) value; returns the number of doubles written. */
static inline size_t read_all(Fmu *f, fmi2Component c, double *out)
{
    fmi2Integer iv[MAX_VARS];
    fmi2Boolean bv[MAX_VARS];
    size_t k, n = f->n_reals;
    EXPECT_OK(f->api.GetReal(c, f->reals, f->n_reals, out));
    if (f->n_ints) {
        EXPECT_OK(f->api.GetInteger(c, f->ints, f->n_ints, iv));
        for (k = 0; k < f->n_ints; k++) out[n++] = iv[k];
    }
    if (f->n_bools) {
        EXPECT_OK(f->api.GetBoolean(c, f->bools, f->n_bools, bv));
        for (k = 0; k < f->n_bools; k++) out[n++] = bv[k];
    }
    return n;
}

/* The friction variants every scenario runs with (names absent from an FMU are skipped). */
typedef struct {
    const char *label;
    int frictionModel, frictionParameterization, threadType;
} Variant;

static const Variant VARIANTS[] = {
    {"constant efficiencies", 2, 2, 1},
    {"geometry, left-hand", 2, 1, 2},
    {"no meshing losses", 1, 2, 1},
    {"temperature-dependent", 3, 2, 1},
};
#define N_VARIANTS (sizeof(VARIANTS) / sizeof(VARIANTS[0]))

static inline void set_variant(Fmu *f, fmi2Component c, const Variant *v)
{
    EXPECT_OK(set_value(f, c, "frictionModel", v->frictionModel));
    EXPECT_OK(set_value(f, c, "frictionParameterization", v->frictionParameterization));
    EXPECT_OK(set_value(f, c, "threadType", v->threadType));
    EXPECT_OK(set_value(f, c, "mu_WC", 0.01));
    EXPECT_OK(set_value(f, c, "mu_SC", 0.02));
}

/* n CS steps of size h from time t (inputs set before each); hashes every output. */
static inline unsigned long long cs_run(Fmu *f, fmi2Component c, double *t, double h, int n, int seed)
{
    double values[3 * MAX_VARS];
    unsigned long long hash = DU_HASH_SEED;
    int k;
    for (k = 0; k < n; k++) {
        size_t m;
        set_inputs(f, c, *t, seed);
        EXPECT_OK(f->api.DoStep(c, *t, h, fmi2True));
        *t += h;
        m = read_all(f, c, values);
        hash = du_hash(hash, values, m * sizeof(double));
    }
    return hash;
}

#endif
