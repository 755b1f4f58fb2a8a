/*
 * What the FMI 2.0 benchmark hosts share (bench_fmu.c, bench_latency.c,
 * bench_precision.c, bench_jacobian.c): the status check, and an unzipped FMU opened with
 * the value references of the variables its options name. Header-only, C99 + POSIX; a
 * driver defines BENCH_NAME (its name in messages) before including it.
 */
#ifndef WORMGEAR_BENCH_HOST_H
#define WORMGEAR_BENCH_HOST_H

#include "bench_common.h"

#include "fmu_host.h"

#ifndef BENCH_NAME
#define BENCH_NAME "bench"
#endif

/* Exits on any status worse than fmi2Warning, naming the call. */
#define CHECK(call)                                                                  \
    do {                                                                             \
        fmi2Status s_ = (call);                                                      \
        if (s_ > fmi2Warning) {                                                      \
            fprintf(stderr, BENCH_NAME ": %s returned status %d\n", #call, (int)s_); \
            exit(1);                                                                 \
        }                                                                            \
    } while (0)

typedef struct {
    FmuApi api;
    const char *dir;
    char guid[128];
    char resources[4200];
    const BenchOptions *o;
    fmi2ValueReference real_vr[BENCH_MAX_VARS], int_vr[BENCH_MAX_VARS];
    fmi2ValueReference in_vr[BENCH_MAX_VARS], out_vr[BENCH_MAX_VARS];
    fmi2ValueReference sweep_vr;
} Bench;

static inline fmi2ValueReference bench_vr(const Bench *b, const char *name)
{
    fmi2ValueReference vr;
    if (fmu_host_value_reference(b->dir, name, &vr) != 0) bench_die("no such variable", name);
    return vr;
}

/* Loads the FMU in dir (an absolute path: some FMUs need their resource location whole). */
static inline void bench_open(Bench *b, const char *dir, const char *id, const BenchOptions *o)
{
    int i;
    memset(b, 0, sizeof(*b));
    b->dir = dir;
    b->o = o;
    if (fmu_api_load(&b->api, dir, id) != 0) exit(1);
    if (fmu_host_guid(dir, b->guid, sizeof(b->guid)) != 0) bench_die("no guid in", dir);
    snprintf(b->resources, sizeof(b->resources), "file://%s/resources", dir);
    for (i = 0; i < o->n_reals; i++) b->real_vr[i] = bench_vr(b, o->reals[i].name);
    for (i = 0; i < o->n_ints; i++) b->int_vr[i] = bench_vr(b, o->ints[i].name);
    for (i = 0; i < o->n_inputs; i++) b->in_vr[i] = bench_vr(b, o->inputs[i].name);
    for (i = 0; i < o->n_outputs; i++) b->out_vr[i] = bench_vr(b, o->outputs[i]);
    if (o->sweep_name) b->sweep_vr = bench_vr(b, o->sweep_name);
}

/* A driver "NAME DIR ID <positional - 2 more> [options]": checks the count, parses the
 * options after the positional arguments and opens the FMU (DIR, model identifier ID). */
static inline void bench_open_from_args(Bench *b, BenchOptions *o, int argc, char **argv,
                                        int positional, const char *usage)
{
    if (argc < positional + 1) {
        fprintf(stderr, "usage: %s\n", usage);
        exit(2);
    }
    bench_parse(argc, argv, positional + 1, o);
    bench_open(b, argv[1], argv[2], o);
}

/* The Real (-p) and Integer or enumeration (-e) values, before initialization. */
static inline void bench_set_parameters(const Bench *b, fmi2Component c)
{
    const BenchOptions *o = b->o;
    int i;
    for (i = 0; i < o->n_reals; i++) CHECK(b->api.SetReal(c, &b->real_vr[i], 1, &o->reals[i].value));
    for (i = 0; i < o->n_ints; i++) {
        fmi2Integer v = (fmi2Integer)o->ints[i].value;
        CHECK(b->api.SetInteger(c, &b->int_vr[i], 1, &v));
    }
}

#endif
