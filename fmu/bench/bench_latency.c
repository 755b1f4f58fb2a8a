/*
 * Step-time distribution of one FMU in Co-Simulation, as a real-time host sees it.
 *
 *   bench_latency DIR ID HALF [options]      (-p -e -u -o -h -n of bench_common.h)
 *
 * Pins itself to one CPU (the last one this process may use), instantiates the unzipped
 * FMU in DIR (model identifier ID) with the parameters, and runs -n steps of -h seconds,
 * each one timed in thread CPU time: set the inputs, fmi2DoStep, get the first output
 * (-o). The inputs alternate: input i is off + amp while floor(k / HALF) is even and
 * off - amp while it is odd (k: the step; -u name=off,amp), so the load reverses every
 * HALF steps and the worst steps (power-flow reversals, mode events) recur. One input
 * period of steps runs untimed first.
 *
 * After each timed step, a fixed arithmetic loop (about a microsecond, no memory traffic,
 * no system call) is timed the same way: its quantiles (noise_median ... noise_max) are
 * what the machine itself adds to a step's tail over the same stretch of time.
 *
 * Prints, one "key value" a line: the per-step time quantiles in ns (median, p99, p99.9,
 * p99.99, max, mean), the clock's own cost (median of an empty timed interval), the
 * memory allocations and frees made through the callback functions during the timed
 * loop, and, from a second, untimed run with the FMU's logStatistics category on (when
 * it has one), the most model evaluations any step took.
 */
#define _GNU_SOURCE   /* sched_setaffinity, CLOCK_THREAD_CPUTIME_ID */
#include <sched.h>
#include <stdarg.h>

#define BENCH_NAME "bench_latency"
#include "bench_host.h"

/* Allocations are counted only while the timed loop runs: instantiation may allocate. */
static int counting = 0;
static long n_allocations = 0, n_frees = 0;
/* Largest "<N> model evaluations" in a logStatistics message; -1: none seen. */
static long max_evaluations = -1;

static void *counting_allocate(size_t n, size_t size)
{
    if (counting) n_allocations++;
    return calloc(n, size);
}

static void counting_free(void *p)
{
    if (counting && p) n_frees++;
    free(p);
}

static void statistics_logger(fmi2ComponentEnvironment env, fmi2String instance,
                              fmi2Status status, fmi2String category, fmi2String message, ...)
{
    char text[1024];
    const char *hit, *key = " model evaluations";
    va_list args;
    (void)env;
    va_start(args, message);
    vsnprintf(text, sizeof(text), message, args);
    va_end(args);
    if (status >= fmi2Error) {
        fprintf(stderr, "[%s] %s: %s\n", instance ? instance : "?", category ? category : "?", text);
    }
    if (!category || strcmp(category, "logStatistics") != 0) return;
    for (hit = strstr(text, key); hit; hit = strstr(hit + 1, key)) {
        const char *start = hit;
        while (start > text && start[-1] >= '0' && start[-1] <= '9') start--;
        if (start < hit) {
            const long n = strtol(start, NULL, 10);
            if (n > max_evaluations) max_evaluations = n;
        }
    }
}

static const fmi2CallbackFunctions CALLBACKS = {
    statistics_logger, counting_allocate, counting_free, NULL, NULL
};

typedef struct {
    Bench fmu;
    long half;   /* steps between input reversals */
} Latency;

/* The inputs of step k: the square wave of the header. */
static void latency_inputs(const Latency *b, long k, double *u)
{
    const double sign = ((k / b->half) % 2 == 0) ? 1.0 : -1.0;
    int i;
    for (i = 0; i < b->fmu.o->n_inputs; i++) {
        u[i] = b->fmu.o->inputs[i].value + sign * b->fmu.o->inputs[i].amplitude;
    }
}

static fmi2Component latency_instance(const Latency *b, int statistics)
{
    const Bench *f = &b->fmu;
    const FmuApi *api = &f->api;
    double u[BENCH_MAX_VARS];
    fmi2Component c = api->Instantiate("latency", fmi2CoSimulation, f->guid, f->resources,
                                       &CALLBACKS, fmi2False, fmi2False);
    if (!c) bench_die("fmi2Instantiate failed for", f->dir);
    if (statistics) {
        fmi2String category = "logStatistics";
        /* an FMU without the category answers with an error: then there is no figure */
        if (api->SetDebugLogging(c, fmi2True, 1, &category) > fmi2Warning) {
            api->FreeInstance(c);
            return NULL;
        }
    }
    bench_set_parameters(f, c);
    latency_inputs(b, 0, u);
    if (f->o->n_inputs) CHECK(api->SetReal(c, f->in_vr, (size_t)f->o->n_inputs, u));
    CHECK(api->SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    CHECK(api->EnterInitializationMode(c));
    CHECK(api->ExitInitializationMode(c));
    return c;
}

static int compare_doubles(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The q-quantile of sorted values (nearest rank). */
static double quantile(const double *sorted, long n, double q)
{
    long i = (long)ceil(q * (double)n) - 1;
    if (i < 0) i = 0;
    if (i >= n) i = n - 1;
    return sorted[i];
}

static void print_quantiles(const char *prefix, double *times, long n)
{
    qsort(times, (size_t)n, sizeof(double), compare_doubles);
    printf("%smedian %.1f\n", prefix, quantile(times, n, 0.5));
    printf("%sp99 %.1f\n", prefix, quantile(times, n, 0.99));
    printf("%sp99.9 %.1f\n", prefix, quantile(times, n, 0.999));
    printf("%sp99.99 %.1f\n", prefix, quantile(times, n, 0.9999));
    printf("%smax %.1f\n", prefix, times[n - 1]);
}

/* The machine's own tail: fixed work, timed as a step is. */
static double noise_interval(void)
{
    static volatile double x = 1.0;
    const double c0 = bench_clock_ns(CLOCK_THREAD_CPUTIME_ID);
    double y = x;
    int i;
    for (i = 0; i < 400; i++) y = y * 0.9999999 + 1e-9;
    x = y;
    return bench_clock_ns(CLOCK_THREAD_CPUTIME_ID) - c0;
}

static void pin_to_one_cpu(void)
{
#ifdef __linux__
    cpu_set_t usable, one;
    int cpu, last = -1;
    if (sched_getaffinity(0, sizeof(usable), &usable) != 0) return;
    for (cpu = 0; cpu < CPU_SETSIZE; cpu++) {
        if (CPU_ISSET(cpu, &usable)) last = cpu;
    }
    if (last < 0) return;
    CPU_ZERO(&one);
    CPU_SET(last, &one);
    if (sched_setaffinity(0, sizeof(one), &one) == 0) printf("cpu %d\n", last);
#endif
}

int main(int argc, char **argv)
{
    BenchOptions o;
    Latency b;
    const FmuApi *api;
    const fmi2ValueReference *in_vr, *out_vr;
    fmi2Component c;
    double *times, *noise, u[BENCH_MAX_VARS], y, sink = 0.0, t = 0.0, sum = 0.0, clock_cost[1000];
    long k, warm;
    bench_open_from_args(&b.fmu, &o, argc, argv, 3,
                         "bench_latency UNZIPPED_DIR IDENTIFIER HALF_PERIOD_STEPS [options]");
    b.half = atol(argv[3]);
    if (b.half < 1) bench_die("HALF_PERIOD_STEPS must be >= 1", argv[3]);
    if (o.n_outputs < 1) bench_die("give the output to read with -o", NULL);
    api = &b.fmu.api;
    in_vr = b.fmu.in_vr;
    out_vr = &b.fmu.out_vr[0];
    times = (double *)malloc(sizeof(double) * (size_t)o.steps);
    noise = (double *)malloc(sizeof(double) * (size_t)o.steps);
    if (!times || !noise) bench_die("out of memory", NULL);
    pin_to_one_cpu();

    for (k = 0; k < 1000; k++) {   /* what timing an empty interval costs */
        const double c0 = bench_clock_ns(CLOCK_THREAD_CPUTIME_ID);
        clock_cost[k] = bench_clock_ns(CLOCK_THREAD_CPUTIME_ID) - c0;
    }
    qsort(clock_cost, 1000, sizeof(double), compare_doubles);

    c = latency_instance(&b, 0);
    warm = 2 * b.half;
    for (k = 0; k < warm; k++) {
        latency_inputs(&b, k, u);
        if (o.n_inputs) CHECK(api->SetReal(c, in_vr, (size_t)o.n_inputs, u));
        CHECK(api->DoStep(c, t, o.h, fmi2True));
        t += o.h;
        CHECK(api->GetReal(c, out_vr, 1, &y));
    }
    counting = 1;
    for (k = 0; k < o.steps; k++) {
        double c0;
        latency_inputs(&b, warm + k, u);   /* the table lookup is the host's, not timed */
        c0 = bench_clock_ns(CLOCK_THREAD_CPUTIME_ID);
        if (o.n_inputs) CHECK(api->SetReal(c, in_vr, (size_t)o.n_inputs, u));
        CHECK(api->DoStep(c, t, o.h, fmi2True));
        CHECK(api->GetReal(c, out_vr, 1, &y));
        times[k] = bench_clock_ns(CLOCK_THREAD_CPUTIME_ID) - c0;
        noise[k] = noise_interval();
        t += o.h;
        sink += y;
    }
    counting = 0;
    CHECK(api->Terminate(c));
    api->FreeInstance(c);
    if (!isfinite(sink)) bench_die("the output is not finite", o.outputs[0]);

    for (k = 0; k < o.steps; k++) sum += times[k];
    printf("steps %ld\n", o.steps);
    print_quantiles("", times, o.steps);
    print_quantiles("noise_", noise, o.steps);
    printf("mean %.1f\n", sum / (double)o.steps);
    printf("clock %.1f\n", quantile(clock_cost, 1000, 0.5));
    printf("allocations %ld\n", n_allocations);
    printf("frees %ld\n", n_frees);

    /* the same run again, untimed, with the statistics messages on */
    c = latency_instance(&b, 1);
    if (c) {
        t = 0.0;
        for (k = 0; k < warm + o.steps; k++) {
            latency_inputs(&b, k, u);
            if (o.n_inputs) CHECK(api->SetReal(c, in_vr, (size_t)o.n_inputs, u));
            CHECK(api->DoStep(c, t, o.h, fmi2True));
            t += o.h;
        }
        CHECK(api->Terminate(c));
        api->FreeInstance(c);
    }
    printf("evaluations %ld\n", max_evaluations);
    free(times);
    free(noise);
    fmu_api_unload(&b.fmu.api);
    return 0;
}
