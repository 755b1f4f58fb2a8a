/*
 * Shared by the benchmark drivers (bench_fmu.c, bench_floor.c): the command line, the
 * input signals and the clock. Header-only, C99 + POSIX.
 *
 * Options (every driver reads the same set; each uses what its mode needs):
 *   -p name=value     Real parameter or start value, set before initialization
 *   -e name=value     Integer or enumeration parameter, set before initialization
 *   -u name=off[,amp] input: off + amp*sin(2*pi*k/BENCH_PERIOD) at step k (amp default 0)
 *   -o name           output read after every step (repeatable)
 *   -h seconds        communication (or Euler) step size
 *   -n count          steps per repetition
 *   -T seconds        end time of a scenario
 *   -r count          repetitions (each is reported on its own line)
 *   -N count          scenarios in a sweep
 *   -j count          threads of a sweep
 *   -s name=lo,hi     sweep: scenario i of N sets the Real name to lo + (hi-lo)*i/(N-1)
 *   -w path           scenario: write the outputs of the last repetition there (CSV)
 *   -x count          number of continuous states (Model Exchange mode)
 */
#ifndef WORMGEAR_BENCH_COMMON_H
#define WORMGEAR_BENCH_COMMON_H

#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define BENCH_MAX_VARS 64
#define BENCH_PERIOD 4096   /* steps per period of the input sinusoids (a power of two) */
#define BENCH_TWO_PI 6.283185307179586

typedef struct {
    const char *name;
    double value, amplitude;
} BenchValue;

typedef struct {
    BenchValue reals[BENCH_MAX_VARS];
    int n_reals;
    BenchValue ints[BENCH_MAX_VARS];
    int n_ints;
    BenchValue inputs[BENCH_MAX_VARS];
    int n_inputs;
    const char *outputs[BENCH_MAX_VARS];
    int n_outputs;
    double h, t_end;
    long steps;
    int reps, scenarios, threads;
    const char *sweep_name;
    double sweep_lo, sweep_hi;
    const char *write_path;
    int nx;
} BenchOptions;

static inline void bench_die(const char *what, const char *arg)
{
    fprintf(stderr, "bench: %s%s%s\n", what, arg ? ": " : "", arg ? arg : "");
    exit(2);
}

/* "name=a[,b]" -> name (modified in place), a, b (b defaults to 0). */
static inline void bench_split(char *arg, BenchValue *out)
{
    char *eq = strchr(arg, '='), *comma, *end;
    if (!eq || eq == arg) bench_die("expected name=value", arg);
    *eq = '\0';
    out->name = arg;
    out->value = strtod(eq + 1, &end);
    if (end == eq + 1) bench_die("not a number", eq + 1);
    out->amplitude = 0.0;
    comma = strchr(eq + 1, ',');
    if (comma) {
        out->amplitude = strtod(comma + 1, &end);
        if (end == comma + 1) bench_die("not a number", comma + 1);
    }
}

static inline void bench_push(BenchValue *list, int *n, char *arg)
{
    if (*n >= BENCH_MAX_VARS) bench_die("too many values", arg);
    bench_split(arg, &list[(*n)++]);
}

/* Parses argv[first..argc-1]. */
static inline void bench_parse(int argc, char **argv, int first, BenchOptions *o)
{
    int i;
    memset(o, 0, sizeof(*o));
    o->h = 1e-3;
    o->steps = 1000000;
    o->t_end = 1.0;
    o->reps = 5;
    o->scenarios = 1;
    o->threads = 1;
    for (i = first; i < argc; i++) {
        const char *flag = argv[i];
        char *arg;
        if (flag[0] != '-' || flag[1] == '\0' || flag[2] != '\0') bench_die("unknown option", flag);
        if (i + 1 >= argc) bench_die("option needs an argument", flag);
        arg = argv[++i];
        switch (flag[1]) {
        case 'p': bench_push(o->reals, &o->n_reals, arg); break;
        case 'e': bench_push(o->ints, &o->n_ints, arg); break;
        case 'u': bench_push(o->inputs, &o->n_inputs, arg); break;
        case 'o':
            if (o->n_outputs >= BENCH_MAX_VARS) bench_die("too many outputs", arg);
            o->outputs[o->n_outputs++] = arg;
            break;
        case 'h': o->h = atof(arg); break;
        case 'n': o->steps = atol(arg); break;
        case 'T': o->t_end = atof(arg); break;
        case 'r': o->reps = atoi(arg); break;
        case 'N': o->scenarios = atoi(arg); break;
        case 'j': o->threads = atoi(arg); break;
        case 's': {
            BenchValue v;
            bench_split(arg, &v);
            o->sweep_name = v.name;
            o->sweep_lo = v.value;
            o->sweep_hi = v.amplitude;
            break;
        }
        case 'w': o->write_path = arg; break;
        case 'x': o->nx = atoi(arg); break;
        default: bench_die("unknown option", flag);
        }
    }
    if (!(o->h > 0.0) || o->steps < 1 || o->reps < 1 || o->scenarios < 1 || o->threads < 1) {
        bench_die("bad -h, -n, -r, -N or -j", NULL);
    }
}

/* Input signals, step-major: table[k*n_inputs + i] is input i at step k (mod BENCH_PERIOD),
 * so one step's inputs are one contiguous fmi2SetReal array. Each input has its own
 * phase, so the inputs do not move in lockstep. */
static inline double *bench_input_table(const BenchOptions *o)
{
    const int n = o->n_inputs > 0 ? o->n_inputs : 1;
    double *table = (double *)malloc(sizeof(double) * (size_t)n * BENCH_PERIOD);
    int i, k;
    if (!table) bench_die("out of memory", NULL);
    for (k = 0; k < BENCH_PERIOD; k++) {
        for (i = 0; i < o->n_inputs; i++) {
            table[k * o->n_inputs + i] = o->inputs[i].value + o->inputs[i].amplitude
                * sin(BENCH_TWO_PI * (double)k / BENCH_PERIOD + 0.7 * i);
        }
    }
    return table;
}

/* Wall-clock and process CPU time (all threads), in ns. On a machine shared with other
 * work the two part: the caller reports wall time and uses CPU time to judge the noise. */
typedef struct {
    double wall, cpu;
} BenchClock;

static inline double bench_clock_ns(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return 1e9 * (double)ts.tv_sec + (double)ts.tv_nsec;
}

static inline BenchClock bench_start(void)
{
    BenchClock c;
    c.wall = bench_clock_ns(CLOCK_MONOTONIC);
    c.cpu = bench_clock_ns(CLOCK_PROCESS_CPUTIME_ID);
    return c;
}

/* Prints "rep <wall> <cpu>", both divided by per (ns per step, or per run with per = 1). */
static inline void bench_report(BenchClock start, double per)
{
    const double wall = bench_clock_ns(CLOCK_MONOTONIC) - start.wall;
    const double cpu = bench_clock_ns(CLOCK_PROCESS_CPUTIME_ID) - start.cpu;
    printf("rep %.3f %.3f\n", wall / per, cpu / per);
    fflush(stdout);
}

#endif
