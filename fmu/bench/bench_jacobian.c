/*
 * Benchmark driver: the cost of a full Jacobian of one unzipped FMU (Model Exchange), at a
 * fresh point each time (the states move a little between repetitions of the loop):
 *
 *   bench_jacobian exact       DIR ID [options]  fmi2SetContinuousStates, then one
 *                                                fmi2GetDirectionalDerivative per known
 *                                                (n states + m inputs), all unknowns each
 *   bench_jacobian differences DIR ID [options]  fmi2SetContinuousStates, fmi2GetReal of the
 *                                                unknowns, then per known: move it, get the
 *                                                unknowns, move it back (forward
 *                                                differences: n + m + 1 evaluations)
 *
 *   bench_jacobian both        DIR ID [options]  the two alternately, repetition by
 *                                                repetition (a ratio that the load of a
 *                                                shared machine disturbs less)
 *
 * The unknowns are the -o names; those written der(X) make X a known state; the -u inputs
 * (their offsets set at initialization) are the other knowns. Options as in
 * bench_common.h; -n Jacobians per repetition; each repetition prints "rep <wall> <cpu>"
 * in ns per Jacobian (mode both: exact and differences alternately, exact first).
 */
#define BENCH_NAME "bench_jacobian"
#include "bench_host.h"

typedef struct {
    FmuApi api;
    fmi2Component c;
    size_t nx, nu, ny, nk;
    fmi2ValueReference unknown_vr[BENCH_MAX_VARS], known_vr[2 * BENCH_MAX_VARS];
    double x[BENCH_MAX_VARS];
} JacobianBench;

static fmi2ValueReference vr_of(const char *dir, const char *name)
{
    fmi2ValueReference vr;
    if (fmu_host_value_reference(dir, name, &vr) != 0) bench_die("no such variable", name);
    return vr;
}

static void open_bench(JacobianBench *b, const char *dir, const char *id, const BenchOptions *o)
{
    char guid[128], resources[4200], state[128];
    fmi2EventInfo info;
    int i;
    memset(b, 0, sizeof(*b));
    if (fmu_api_load(&b->api, dir, id) != 0) exit(1);
    if (fmu_host_guid(dir, guid, sizeof(guid)) != 0) bench_die("no guid in", dir);
    snprintf(resources, sizeof(resources), "file://%s/resources", dir);
    b->nx = (size_t)o->nx;
    b->nu = (size_t)o->n_inputs;
    b->ny = (size_t)o->n_outputs;
    for (i = 0; i < o->n_outputs; i++) {
        const char *name = o->outputs[i];
        b->unknown_vr[i] = vr_of(dir, name);
        if (strncmp(name, "der(", 4) == 0 && strlen(name) < sizeof(state) + 5) {
            snprintf(state, sizeof(state), "%.*s", (int)(strlen(name) - 5), name + 4);
            b->known_vr[b->nk++] = vr_of(dir, state);
        }
    }
    if (b->nk != b->nx) bench_die("give every state's derivative der(X) with -o (and -x n)", NULL);
    for (i = 0; i < o->n_inputs; i++) b->known_vr[b->nk++] = vr_of(dir, o->inputs[i].name);
    b->c = b->api.Instantiate("bench", fmi2ModelExchange, guid, resources, &FMU_HOST_CALLBACKS,
                              fmi2False, fmi2False);
    if (!b->c) bench_die("fmi2Instantiate failed for", dir);
    for (i = 0; i < o->n_reals; i++) {
        const fmi2ValueReference vr = vr_of(dir, o->reals[i].name);
        CHECK(b->api.SetReal(b->c, &vr, 1, &o->reals[i].value));
    }
    for (i = 0; i < o->n_ints; i++) {
        const fmi2ValueReference vr = vr_of(dir, o->ints[i].name);
        const fmi2Integer v = (fmi2Integer)o->ints[i].value;
        CHECK(b->api.SetInteger(b->c, &vr, 1, &v));
    }
    for (i = 0; i < o->n_inputs; i++) {
        CHECK(b->api.SetReal(b->c, &b->known_vr[b->nx + (size_t)i], 1, &o->inputs[i].value));
    }
    CHECK(b->api.SetupExperiment(b->c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(b->api.EnterInitializationMode(b->c));
    CHECK(b->api.ExitInitializationMode(b->c));
    memset(&info, 0, sizeof(info));
    info.newDiscreteStatesNeeded = fmi2True;
    while (info.newDiscreteStatesNeeded && !info.terminateSimulation) {
        CHECK(b->api.NewDiscreteStates(b->c, &info));
    }
    CHECK(b->api.EnterContinuousTimeMode(b->c));
    CHECK(b->api.GetContinuousStates(b->c, b->x, b->nx));
}

/* A fresh point: the states moved by a relative 1e-12, back and forth. */
static void fresh_point(JacobianBench *b, long k)
{
    double x[BENCH_MAX_VARS];
    size_t i;
    for (i = 0; i < b->nx; i++) x[i] = b->x[i] * (1.0 + ((k & 1) ? 1e-12 : -1e-12));
    CHECK(b->api.SetContinuousStates(b->c, x, b->nx));
}

static double exact_loop(JacobianBench *b, long n)
{
    double column[BENCH_MAX_VARS], sum = 0.0;
    const double one = 1.0;
    long k;
    size_t j;
    for (k = 0; k < n; k++) {
        fresh_point(b, k);
        for (j = 0; j < b->nk; j++) {
            CHECK(b->api.GetDirectionalDerivative(b->c, b->unknown_vr, b->ny, &b->known_vr[j], 1,
                                                  &one, column));
            sum += column[0];
        }
    }
    return sum;
}

static double differences_loop(JacobianBench *b, long n)
{
    double base[BENCH_MAX_VARS], moved[BENCH_MAX_VARS], x[BENCH_MAX_VARS], sum = 0.0;
    long k;
    size_t j, i;
    for (k = 0; k < n; k++) {
        fresh_point(b, k);
        CHECK(b->api.GetContinuousStates(b->c, x, b->nx));
        CHECK(b->api.GetReal(b->c, b->unknown_vr, b->ny, base));
        for (j = 0; j < b->nk; j++) {
            double u = 0.0, h;
            if (j < b->nx) {
                h = 1e-7 * (fabs(x[j]) + 1.0);
                x[j] += h;
                CHECK(b->api.SetContinuousStates(b->c, x, b->nx));
            } else {
                CHECK(b->api.GetReal(b->c, &b->known_vr[j], 1, &u));
                h = 1e-7 * (fabs(u) + 1.0);
                u += h;
                CHECK(b->api.SetReal(b->c, &b->known_vr[j], 1, &u));
            }
            CHECK(b->api.GetReal(b->c, b->unknown_vr, b->ny, moved));
            for (i = 0; i < b->ny; i++) sum += (moved[i] - base[i]) / h;
            if (j < b->nx) {
                x[j] -= h;
                CHECK(b->api.SetContinuousStates(b->c, x, b->nx));
            } else {
                u -= h;
                CHECK(b->api.SetReal(b->c, &b->known_vr[j], 1, &u));
            }
        }
    }
    return sum;
}

/* One repetition of a loop, reported as "rep <wall> <cpu>" (ns per Jacobian). */
static double timed(JacobianBench *b, double (*loop)(JacobianBench *, long), long n)
{
    const BenchClock t0 = bench_start();
    const double sum = loop(b, n);
    bench_report(t0, (double)n);
    return sum;
}

int main(int argc, char **argv)
{
    BenchOptions o;
    JacobianBench b;
    const int both = argc >= 2 && strcmp(argv[1], "both") == 0;
    double (*loop)(JacobianBench *, long) = differences_loop;
    volatile double sink = 0.0;
    int r;
    if (argc < 4) {
        fprintf(stderr, "usage: bench_jacobian exact|differences|both DIR ID [options]\n");
        return 2;
    }
    if (strcmp(argv[1], "exact") == 0) loop = exact_loop;
    else if (strcmp(argv[1], "differences") != 0 && !both) bench_die("unknown mode", argv[1]);
    bench_parse(argc, argv, 4, &o);
    if (o.nx < 1 || o.nx > BENCH_MAX_VARS) bench_die("needs -x (number of states)", NULL);
    open_bench(&b, argv[2], argv[3], &o);
    sink += loop(&b, o.steps / 10 + 1);   /* warm up */
    if (both) sink += exact_loop(&b, o.steps / 10 + 1);
    for (r = 0; r < o.reps; r++) {
        if (both) {
            sink += timed(&b, exact_loop, o.steps);
            sink += timed(&b, differences_loop, o.steps);
        } else {
            sink += timed(&b, loop, o.steps);
        }
    }
    printf("knowns %lu unknowns %lu\n", (unsigned long)b.nk, (unsigned long)b.ny);
    b.api.FreeInstance(b.c);
    (void)sink;
    return 0;
}
