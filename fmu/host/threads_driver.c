/*
 * threads_driver: many FMU instances stepped from many threads must give results
 * bit-identical to the same instances run one after the other in one thread.
 *
 * Instance i uses FMU i % (number of FMUs given), friction variant i / nfmu % 4 and input
 * signals seeded by i. Every step's outputs (all Reals, Integers, Booleans) are folded
 * into a hash per instance, and the final values are kept.
 *   1. sequential: each instance from instantiation to free, one after the other;
 *   2. threaded: the steps are cut into phases; in phase p, thread t steps the instances
 *      with (i + p) % threads == t, round-robin one step each, so every instance migrates
 *      across threads and all threads work at once (instantiation and freeing included).
 * Both must agree bit for bit for every instance; a mismatch fails (exit code 1).
 *
 * Usage: threads_driver [--instances N] [--threads T] [--steps S] UNZIPPED_FMU_DIR...
 * Build: cc -std=c11 -O2 -pthread -I<fmi2 headers> threads_driver.c -ldl -lm
 */
#define _POSIX_C_SOURCE 200809L
#include <pthread.h>
#include <time.h>

#include "fmu_host.h"
#include "driver_util.h"
#include "driver_fmu.h"

#define MAX_FMUS 8
#define MAX_INSTANCES 1024
#define MAX_THREADS 64
#define N_PHASES 8
#define STEP 1e-3

typedef struct {
    Fmu *fmu;
    fmi2Component c;
    int index;
    int steps_done;
    double t;
    unsigned long long hash;
    double final[3 * MAX_VARS];
    size_t n_final;
} Run;

static Fmu fmus[MAX_FMUS];
static int n_fmus, n_instances = 64, n_threads = 8, n_steps = 2000;
static Run sequential[MAX_INSTANCES], threaded[MAX_INSTANCES];
static pthread_barrier_t barrier;

static void run_start(Run *r, int i)
{
    char name[64];
    memset(r, 0, sizeof(*r));
    r->fmu = &fmus[i % n_fmus];
    r->index = i;
    r->hash = DU_HASH_SEED;
    snprintf(name, sizeof(name), "thread-test %d", i);
    r->c = instantiate(r->fmu, fmi2CoSimulation, name, 0);
    if (!r->c) return;
    set_variant(r->fmu, r->c, &VARIANTS[(i / n_fmus) % N_VARIANTS]);
    EXPECT_OK(r->fmu->api.SetupExperiment(r->c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    EXPECT_OK(r->fmu->api.EnterInitializationMode(r->c));
    EXPECT_OK(r->fmu->api.ExitInitializationMode(r->c));
}

static void run_step(Run *r)
{
    unsigned long long h;
    if (!r->c) return;
    h = cs_run(r->fmu, r->c, &r->t, STEP, 1, r->index);
    r->hash = du_hash(r->hash, &h, sizeof(h));
    r->steps_done++;
}

static void run_finish(Run *r)
{
    if (!r->c) return;
    r->n_final = read_all(r->fmu, r->c, r->final);
    EXPECT_OK(r->fmu->api.Terminate(r->c));
    r->fmu->api.FreeInstance(r->c);
    r->c = NULL;
}

static void *worker(void *arg)
{
    const int t = (int)(size_t)arg;
    int p, i;
    for (p = 0; p < N_PHASES; p++) {
        const int first = n_steps * p / N_PHASES, last = n_steps * (p + 1) / N_PHASES;
        int k;
        for (i = 0; i < n_instances; i++) {
            if ((i + p) % n_threads == t && p == 0) run_start(&threaded[i], i);
        }
        for (k = first; k < last; k++) {
            for (i = 0; i < n_instances; i++) {
                if ((i + p) % n_threads == t) run_step(&threaded[i]);
            }
        }
        if (p == N_PHASES - 1) {
            for (i = 0; i < n_instances; i++) {
                if ((i + p) % n_threads == t) run_finish(&threaded[i]);
            }
        }
        pthread_barrier_wait(&barrier);
    }
    return NULL;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    pthread_t threads[MAX_THREADS];
    int a, i, k, mismatches = 0;
    double t0, t_seq, t_par;
    du_init();
    for (a = 1; a < argc; a++) {
        if (driver_fmi_option(argc, argv, &a)) continue;
        if (!strcmp(argv[a], "--instances") && a + 1 < argc) n_instances = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--threads") && a + 1 < argc) n_threads = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--steps") && a + 1 < argc) n_steps = atoi(argv[++a]);
        else if (n_fmus < MAX_FMUS) {
            if (fmu_open(&fmus[n_fmus], argv[a])) return 1;
            n_fmus++;
        }
    }
    if (n_fmus == 0 || n_instances < 1 || n_instances > MAX_INSTANCES || n_threads < 1
        || n_threads > MAX_THREADS || n_steps < N_PHASES) {
        fprintf(stderr, "usage: %s [--instances N<=%d] [--threads T<=%d] [--steps S>=%d] "
                "UNZIPPED_FMU_DIR...\n", argv[0], MAX_INSTANCES, MAX_THREADS, N_PHASES);
        return 2;
    }

    t0 = now();
    for (i = 0; i < n_instances; i++) {
        run_start(&sequential[i], i);
        for (k = 0; k < n_steps; k++) run_step(&sequential[i]);
        run_finish(&sequential[i]);
    }
    t_seq = now() - t0;

    t0 = now();
    pthread_barrier_init(&barrier, NULL, (unsigned)n_threads);
    for (i = 0; i < n_threads; i++) {
        if (pthread_create(&threads[i], NULL, worker, (void *)(size_t)i) != 0) {
            fprintf(stderr, "threads: cannot create thread %d\n", i);
            return 1;
        }
    }
    for (i = 0; i < n_threads; i++) pthread_join(threads[i], NULL);
    pthread_barrier_destroy(&barrier);
    t_par = now() - t0;

    for (i = 0; i < n_instances; i++) {
        const Run *s = &sequential[i], *p = &threaded[i];
        int same = s->steps_done == n_steps && p->steps_done == n_steps && s->hash == p->hash
                   && s->n_final == p->n_final && du_same_bits(s->final, p->final, s->n_final);
        if (!same) {
            mismatches++;
            fprintf(stderr, "threads: instance %d (%s) differs: steps %d/%d, hash %016llx vs "
                    "%016llx\n", i, s->fmu->id, s->steps_done, p->steps_done, s->hash, p->hash);
        }
    }
    CHECK(atomic_load(&du_live_blocks) == 0, "%ld blocks never freed",
          atomic_load(&du_live_blocks));
    printf("threads: %d instances of %d FMU(s), %d steps each, %d threads: %d mismatches; "
           "sequential %.3f s, threaded %.3f s\n", n_instances, n_fmus, n_steps, n_threads,
           mismatches, t_seq, t_par);
    for (i = 0; i < n_fmus; i++) fmu_close(&fmus[i]);
    if (mismatches || atomic_load(&du_failures)) {
        printf("threads: FAILED\n");
        return 1;
    }
    printf("threads: all %d instances bit-identical\n", n_instances);
    return 0;
}
