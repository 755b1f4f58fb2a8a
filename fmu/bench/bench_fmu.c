/*
 * Benchmark driver: loads one unzipped FMU through fmu/host/fmu_host.h and times it.
 *
 *   bench_fmu step     DIR ID [options]  Co-Simulation: fmi2SetReal(inputs), fmi2DoStep,
 *                                         fmi2GetReal(outputs); prints ns per step
 *   bench_fmu derivs   DIR ID [options]  Model Exchange: fmi2SetTime, fmi2SetReal(inputs),
 *                                         fmi2SetContinuousStates, fmi2GetDerivatives, then
 *                                         an explicit Euler update; prints ns per evaluation
 *   bench_fmu scenario DIR ID [options]  one Co-Simulation run on the grid 0, h, ..., T with
 *                                         constant inputs, instantiation to free instance;
 *                                         prints ns per run, writes the outputs (-w)
 *   bench_fmu sweep    DIR ID [options]  N such runs (-N), one parameter swept (-s), on -j
 *                                         threads (thread j pinned to the j-th usable
 *                                         CPU, Linux); prints ns per sweep
 *
 * DIR is the unzipped FMU, ID its model identifier; options as in bench_common.h. Every
 * repetition prints one line "rep <wall> <cpu>" (ns); the caller takes the medians. Exits
 * nonzero on any FMI status worse than fmi2Warning.
 */
#define _GNU_SOURCE   /* CPU affinity of the sweep threads (Linux) */
#include <pthread.h>
#include <sched.h>

#define BENCH_NAME "bench_fmu"
#include "bench_host.h"

/* An initialized instance: parameters, inputs (values of step 0), the swept value. */
static fmi2Component bench_instance(const Bench *b, fmi2Type type, const double *inputs,
                                    int sweep, double sweep_value)
{
    const BenchOptions *o = b->o;
    const FmuApi *api = &b->api;
    fmi2Component c = api->Instantiate("bench", type, b->guid, b->resources,
                                       &FMU_HOST_CALLBACKS, fmi2False, fmi2False);
    if (!c) bench_die("fmi2Instantiate failed for", b->dir);
    bench_set_parameters(b, c);
    if (o->n_inputs > 0) CHECK(api->SetReal(c, b->in_vr, (size_t)o->n_inputs, inputs));
    if (sweep) CHECK(api->SetReal(c, &b->sweep_vr, 1, &sweep_value));
    CHECK(api->SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(api->EnterInitializationMode(c));
    CHECK(api->ExitInitializationMode(c));
    if (type == fmi2ModelExchange) {
        fmi2EventInfo info;
        memset(&info, 0, sizeof(info));
        info.newDiscreteStatesNeeded = fmi2True;
        while (info.newDiscreteStatesNeeded && !info.terminateSimulation) {
            CHECK(api->NewDiscreteStates(c, &info));
        }
        CHECK(api->EnterContinuousTimeMode(c));
    }
    return c;
}

/* The constant inputs of a scenario: the offsets. */
static void bench_constant_inputs(const BenchOptions *o, double *u)
{
    int i;
    for (i = 0; i < o->n_inputs; i++) u[i] = o->inputs[i].value;
}

static void bench_print_final(const Bench *b, fmi2Component c)
{
    double y[BENCH_MAX_VARS];
    int i;
    if (b->o->n_outputs == 0) return;
    CHECK(b->api.GetReal(c, b->out_vr, (size_t)b->o->n_outputs, y));
    for (i = 0; i < b->o->n_outputs; i++) printf("final %s %.17g\n", b->o->outputs[i], y[i]);
}

/* ------------------------------------------------------------------ per-step costs */

static double bench_step_loop(const Bench *b, fmi2Component c, const double *table, long n,
                              double *t)
{
    const FmuApi *api = &b->api;
    const BenchOptions *o = b->o;
    const size_t nu = (size_t)o->n_inputs, ny = (size_t)o->n_outputs;
    double y[BENCH_MAX_VARS], sink = 0.0, time = *t;
    const double h = o->h;
    long k;
    for (k = 0; k < n; k++) {
        if (nu) CHECK(api->SetReal(c, b->in_vr, nu, &table[(size_t)(k & (BENCH_PERIOD - 1)) * nu]));
        CHECK(api->DoStep(c, time, h, fmi2True));
        time += h;
        if (ny) CHECK(api->GetReal(c, b->out_vr, ny, y));
        if (ny) sink += y[0];
    }
    *t = time;
    return sink;
}

static int mode_step(const Bench *b)
{
    const BenchOptions *o = b->o;
    double *table = bench_input_table(o), t = 0.0;
    fmi2Component c = bench_instance(b, fmi2CoSimulation, table, 0, 0.0);
    int r;
    bench_step_loop(b, c, table, o->steps / 10 + 1, &t);   /* warm-up */
    for (r = 0; r < o->reps; r++) {
        const BenchClock t0 = bench_start();
        bench_step_loop(b, c, table, o->steps, &t);
        bench_report(t0, (double)o->steps);
    }
    bench_print_final(b, c);
    b->api.FreeInstance(c);
    free(table);
    return 0;
}

static void bench_derivs_loop(const Bench *b, fmi2Component c, const double *table, long n,
                              double *t, double *x)
{
    const FmuApi *api = &b->api;
    const BenchOptions *o = b->o;
    const size_t nu = (size_t)o->n_inputs, nx = (size_t)o->nx;
    double dx[BENCH_MAX_VARS], time = *t;
    const double h = o->h;
    long k;
    size_t i;
    for (k = 0; k < n; k++) {
        CHECK(api->SetTime(c, time));
        if (nu) CHECK(api->SetReal(c, b->in_vr, nu, &table[(size_t)(k & (BENCH_PERIOD - 1)) * nu]));
        CHECK(api->SetContinuousStates(c, x, nx));
        CHECK(api->GetDerivatives(c, dx, nx));
        for (i = 0; i < nx; i++) x[i] += h * dx[i];
        time += h;
    }
    *t = time;
}

static int mode_derivs(const Bench *b)
{
    const BenchOptions *o = b->o;
    double *table = bench_input_table(o), t = 0.0, x[BENCH_MAX_VARS];
    fmi2Component c = bench_instance(b, fmi2ModelExchange, table, 0, 0.0);
    int r;
    if (o->nx < 1 || o->nx > BENCH_MAX_VARS) bench_die("derivs needs -x (number of states)", NULL);
    CHECK(b->api.GetContinuousStates(c, x, (size_t)o->nx));
    bench_derivs_loop(b, c, table, o->steps / 10 + 1, &t, x);
    for (r = 0; r < o->reps; r++) {
        const BenchClock t0 = bench_start();
        bench_derivs_loop(b, c, table, o->steps, &t, x);
        bench_report(t0, (double)o->steps);
    }
    bench_print_final(b, c);
    b->api.FreeInstance(c);
    free(table);
    return 0;
}

/* ------------------------------------------------------------------ scenarios */

static long bench_grid_points(const BenchOptions *o)
{
    return (long)floor(o->t_end / o->h + 0.5);
}

/* One run from instantiation to fmi2FreeInstance. If y is given, it receives the outputs
 * at the n+1 grid points, row-major; final (if given) the outputs at the end. */
static void bench_run(const Bench *b, int sweep, double sweep_value, double *y, double *final)
{
    const BenchOptions *o = b->o;
    const FmuApi *api = &b->api;
    const size_t ny = (size_t)o->n_outputs;
    const long n = bench_grid_points(o);
    double u[BENCH_MAX_VARS], last[BENCH_MAX_VARS], t = 0.0;
    fmi2Component c;
    long k;
    bench_constant_inputs(o, u);
    c = bench_instance(b, fmi2CoSimulation, u, sweep, sweep_value);
    if (y && ny) CHECK(api->GetReal(c, b->out_vr, ny, y));
    for (k = 1; k <= n; k++) {
        CHECK(api->DoStep(c, t, o->h, fmi2True));
        t += o->h;
        if (ny) CHECK(api->GetReal(c, b->out_vr, ny, y ? y + (size_t)k * ny : last));
    }
    if (final && ny) memcpy(final, y ? y + (size_t)n * ny : last, sizeof(double) * ny);
    CHECK(api->Terminate(c));
    api->FreeInstance(c);
}

static int mode_scenario(const Bench *b)
{
    const BenchOptions *o = b->o;
    const long n = bench_grid_points(o);
    const size_t ny = (size_t)o->n_outputs;
    double *y = (double *)malloc(sizeof(double) * (ny ? ny : 1) * (size_t)(n + 1));
    int r;
    long k;
    size_t i;
    if (!y) bench_die("out of memory", NULL);
    bench_run(b, 0, 0.0, y, NULL);   /* warm-up */
    for (r = 0; r < o->reps; r++) {
        const BenchClock t0 = bench_start();
        bench_run(b, 0, 0.0, y, NULL);
        bench_report(t0, 1.0);
    }
    if (o->write_path) {
        FILE *f = fopen(o->write_path, "w");
        if (!f) bench_die("cannot write", o->write_path);
        fprintf(f, "time");
        for (i = 0; i < ny; i++) fprintf(f, ",%s", o->outputs[i]);
        fputc('\n', f);
        for (k = 0; k <= n; k++) {
            fprintf(f, "%.17g", (double)k * o->h);
            for (i = 0; i < ny; i++) fprintf(f, ",%.17g", y[(size_t)k * ny + i]);
            fputc('\n', f);
        }
        fclose(f);
    }
    free(y);
    return 0;
}

typedef struct {
    const Bench *b;
    int first, stride;
    double *finals;   /* scenarios x outputs */
} SweepPart;

static double bench_sweep_value(const BenchOptions *o, int i)
{
    if (o->scenarios < 2) return o->sweep_lo;
    return o->sweep_lo + (o->sweep_hi - o->sweep_lo) * (double)i / (double)(o->scenarios - 1);
}

static void *bench_sweep_part(void *arg)
{
    const SweepPart *p = (const SweepPart *)arg;
    const BenchOptions *o = p->b->o;
    int i;
    for (i = p->first; i < o->scenarios; i += p->stride) {
        bench_run(p->b, o->sweep_name != NULL, bench_sweep_value(o, i), NULL,
                  p->finals + (size_t)i * (size_t)o->n_outputs);
    }
    return NULL;
}

#ifdef __linux__
/* The CPUs this process may use, read once (pinning the calling thread narrows it). */
static cpu_set_t bench_cpus;
static int bench_cpus_known = 0;

/* Thread j runs on the j-th usable CPU (round robin), so the threads of a sweep start on
 * different cores at once instead of waiting for the scheduler to spread them. */
static void bench_cpu_of(int j, cpu_set_t *one)
{
    int cpu, k = -1, n;
    if (!bench_cpus_known) {
        if (sched_getaffinity(0, sizeof(bench_cpus), &bench_cpus) != 0) CPU_ZERO(&bench_cpus);
        bench_cpus_known = 1;
    }
    n = CPU_COUNT(&bench_cpus);
    CPU_ZERO(one);
    if (n == 0) return;
    for (cpu = 0; cpu < CPU_SETSIZE; cpu++) {
        if (CPU_ISSET(cpu, &bench_cpus) && ++k == j % n) {
            CPU_SET(cpu, one);
            return;
        }
    }
}
#endif

static void bench_sweep_once(const Bench *b, double *finals)
{
    const BenchOptions *o = b->o;
    pthread_t threads[64];
    SweepPart parts[64];
    int j, nt = o->threads > 64 ? 64 : o->threads;
#ifdef __linux__
    cpu_set_t one;
    if (nt > 1) {
        bench_cpu_of(0, &one);
        if (CPU_COUNT(&one)) pthread_setaffinity_np(pthread_self(), sizeof(one), &one);
    }
#endif
    for (j = 0; j < nt; j++) {
        pthread_attr_t attr;
        parts[j].b = b;
        parts[j].first = j;
        parts[j].stride = nt;
        parts[j].finals = finals;
        if (j == 0) continue;
        pthread_attr_init(&attr);
#ifdef __linux__
        bench_cpu_of(j, &one);
        if (CPU_COUNT(&one)) pthread_attr_setaffinity_np(&attr, sizeof(one), &one);
#endif
        if (pthread_create(&threads[j], &attr, bench_sweep_part, &parts[j]) != 0) {
            bench_die("cannot start a thread", NULL);
        }
        pthread_attr_destroy(&attr);
    }
    bench_sweep_part(&parts[0]);   /* the calling thread takes the first share */
    for (j = 1; j < nt; j++) pthread_join(threads[j], NULL);
#ifdef __linux__
    if (nt > 1 && bench_cpus_known && CPU_COUNT(&bench_cpus)) {
        pthread_setaffinity_np(pthread_self(), sizeof(bench_cpus), &bench_cpus);
    }
#endif
}

static int mode_sweep(const Bench *b)
{
    const BenchOptions *o = b->o;
    const size_t ny = (size_t)(o->n_outputs ? o->n_outputs : 1);
    double *finals = (double *)calloc((size_t)o->scenarios * ny, sizeof(double));
    int r, i;
    if (!finals) bench_die("out of memory", NULL);
    bench_sweep_once(b, finals);   /* warm-up */
    for (r = 0; r < o->reps; r++) {
        const BenchClock t0 = bench_start();
        bench_sweep_once(b, finals);
        bench_report(t0, 1.0);
    }
    if (o->n_outputs) {
        /* first and last scenario, so the caller can see the sweep did sweep */
        for (i = 0; i < o->n_outputs; i++) {
            printf("first %s %.17g\n", o->outputs[i], finals[i]);
            printf("last %s %.17g\n", o->outputs[i], finals[(size_t)(o->scenarios - 1) * ny + (size_t)i]);
        }
    }
    free(finals);
    return 0;
}

int main(int argc, char **argv)
{
    BenchOptions o;
    Bench b;
    int result = 2;
    if (argc < 4) {
        fprintf(stderr, "usage: bench_fmu step|derivs|scenario|sweep UNZIPPED_DIR IDENTIFIER "
                        "[options]\n");
        return 2;
    }
    bench_parse(argc, argv, 4, &o);
    bench_open(&b, argv[2], argv[3], &o);
    if (strcmp(argv[1], "step") == 0) result = mode_step(&b);
    else if (strcmp(argv[1], "derivs") == 0) result = mode_derivs(&b);
    else if (strcmp(argv[1], "scenario") == 0) result = mode_scenario(&b);
    else if (strcmp(argv[1], "sweep") == 0) result = mode_sweep(&b);
    else bench_die("unknown mode", argv[1]);
    fmu_api_unload(&b.api);
    return result;
}
