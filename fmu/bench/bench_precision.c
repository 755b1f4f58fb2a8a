/*
 * Work-precision host: one Co-Simulation run of any FMI 2.0 FMU (ours or another tool's),
 * timed from instantiation to fmi2FreeInstance, its outputs written on a coarse grid.
 *
 *   bench_precision DIR ID TOL HOLD GRID [options]   (-p -e -u -o -h -T -r -w of bench_common.h)
 *
 * TOL > 0 is passed to fmi2SetupExperiment as the tolerance (0: none is defined). The
 * inputs are held piecewise constant over intervals of HOLD seconds: at a communication
 * point t, input i (-u name=off,amp) is off + amp*sin(2*pi*j*HOLD/INPUT_PERIOD),
 * j = floor(t/HOLD), so with amp = 0 it is constant and otherwise it changes every HOLD
 * seconds (the communication step -h must divide HOLD). The outputs (-o) of the last
 * repetition are written (-w, CSV) at every communication point that is a multiple of
 * GRID. Each repetition prints "rep <wall> <cpu>" in ns per run.
 */
#include "bench_common.h"

#include "fmu_host.h"

#define INPUT_PERIOD 1.0   /* seconds: period of the changing inputs */

#define CHECK(call)                                                                     \
    do {                                                                                \
        fmi2Status s_ = (call);                                                         \
        if (s_ > fmi2Warning) {                                                         \
            fprintf(stderr, "bench_precision: %s returned status %d\n", #call, (int)s_); \
            exit(1);                                                                    \
        }                                                                               \
    } while (0)

typedef struct {
    FmuApi api;
    const char *dir;
    const BenchOptions *o;
    char guid[128], resources[4200];
    double tol, hold, grid;
    fmi2ValueReference real_vr[BENCH_MAX_VARS], int_vr[BENCH_MAX_VARS];
    fmi2ValueReference in_vr[BENCH_MAX_VARS], out_vr[BENCH_MAX_VARS];
} Precision;

static void held_inputs(const Precision *b, double t, double *u)
{
    const double j = floor(t / b->hold + 1e-9);
    int i;
    for (i = 0; i < b->o->n_inputs; i++) {
        u[i] = b->o->inputs[i].value
            + b->o->inputs[i].amplitude * sin(BENCH_TWO_PI * j * b->hold / INPUT_PERIOD);
    }
}

/* One run; the outputs at the grid points go to y (rows of n_outputs), their count to *rows. */
static void precision_run(const Precision *b, double *y, long *rows)
{
    const BenchOptions *o = b->o;
    const FmuApi *api = &b->api;
    const size_t ny = (size_t)o->n_outputs;
    const long n = (long)floor(o->t_end / o->h + 0.5);
    const long every = (long)floor(b->grid / o->h + 0.5);
    double u[BENCH_MAX_VARS], t = 0.0;
    fmi2Component c = api->Instantiate("precision", fmi2CoSimulation, b->guid, b->resources,
                                       &FMU_HOST_CALLBACKS, fmi2False, fmi2False);
    long k;
    int i;
    if (!c) bench_die("fmi2Instantiate failed for", b->dir);
    for (i = 0; i < o->n_reals; i++) CHECK(api->SetReal(c, &b->real_vr[i], 1, &o->reals[i].value));
    for (i = 0; i < o->n_ints; i++) {
        fmi2Integer v = (fmi2Integer)o->ints[i].value;
        CHECK(api->SetInteger(c, &b->int_vr[i], 1, &v));
    }
    held_inputs(b, 0.0, u);
    if (o->n_inputs) CHECK(api->SetReal(c, b->in_vr, (size_t)o->n_inputs, u));
    CHECK(api->SetupExperiment(c, b->tol > 0.0 ? fmi2True : fmi2False, b->tol, 0.0, fmi2True,
                               o->t_end));
    CHECK(api->EnterInitializationMode(c));
    CHECK(api->ExitInitializationMode(c));
    *rows = 0;
    if (ny) CHECK(api->GetReal(c, b->out_vr, ny, y));
    (*rows)++;
    for (k = 1; k <= n; k++) {
        CHECK(api->DoStep(c, t, o->h, fmi2True));
        t = (double)k * o->h;   /* no drift of the grid over many small steps */
        held_inputs(b, t, u);
        if (o->n_inputs) CHECK(api->SetReal(c, b->in_vr, (size_t)o->n_inputs, u));
        if (k % every == 0) {
            if (ny) CHECK(api->GetReal(c, b->out_vr, ny, y + (size_t)*rows * ny));
            (*rows)++;
        }
    }
    CHECK(api->Terminate(c));
    api->FreeInstance(c);
}

static fmi2ValueReference precision_vr(const Precision *b, const char *name)
{
    fmi2ValueReference vr;
    if (fmu_host_value_reference(b->dir, name, &vr) != 0) bench_die("no such variable", name);
    return vr;
}

int main(int argc, char **argv)
{
    BenchOptions o;
    Precision b;
    double *y;
    long rows = 0, k, max_rows;
    int i, r;
    if (argc < 6) {
        fprintf(stderr, "usage: bench_precision UNZIPPED_DIR IDENTIFIER TOL HOLD GRID [options]\n");
        return 2;
    }
    (void)bench_input_table;   /* a helper of bench_common.h this driver does not need */
    memset(&b, 0, sizeof(b));
    bench_parse(argc, argv, 6, &o);
    b.dir = argv[1];
    b.o = &o;
    b.tol = atof(argv[3]);
    b.hold = atof(argv[4]);
    b.grid = atof(argv[5]);
    if (!(b.hold > 0.0) || !(b.grid >= o.h)) bench_die("need HOLD > 0 and GRID >= -h", NULL);
    if (fabs(b.hold / o.h - floor(b.hold / o.h + 0.5)) > 1e-6) bench_die("-h must divide HOLD", NULL);
    if (fmu_api_load(&b.api, b.dir, argv[2]) != 0) return 1;
    if (fmu_host_guid(b.dir, b.guid, sizeof(b.guid)) != 0) bench_die("no guid in", b.dir);
    snprintf(b.resources, sizeof(b.resources), "file://%s/resources", b.dir);
    for (i = 0; i < o.n_reals; i++) b.real_vr[i] = precision_vr(&b, o.reals[i].name);
    for (i = 0; i < o.n_ints; i++) b.int_vr[i] = precision_vr(&b, o.ints[i].name);
    for (i = 0; i < o.n_inputs; i++) b.in_vr[i] = precision_vr(&b, o.inputs[i].name);
    for (i = 0; i < o.n_outputs; i++) b.out_vr[i] = precision_vr(&b, o.outputs[i]);
    max_rows = (long)(o.t_end / b.grid) + 2;
    y = (double *)malloc(sizeof(double) * (size_t)(o.n_outputs ? o.n_outputs : 1) * (size_t)max_rows);
    if (!y) bench_die("out of memory", NULL);
    for (r = 0; r < o.reps; r++) {
        const BenchClock t0 = bench_start();
        precision_run(&b, y, &rows);
        bench_report(t0, 1.0);
    }
    if (o.write_path) {
        FILE *f = fopen(o.write_path, "w");
        if (!f) bench_die("cannot write", o.write_path);
        fprintf(f, "time");
        for (i = 0; i < o.n_outputs; i++) fprintf(f, ",%s", o.outputs[i]);
        fputc('\n', f);
        for (k = 0; k < rows; k++) {
            fprintf(f, "%.17g", (double)k * b.grid);
            for (i = 0; i < o.n_outputs; i++) fprintf(f, ",%.17g", y[(size_t)k * (size_t)o.n_outputs + (size_t)i]);
            fputc('\n', f);
        }
        fclose(f);
    }
    free(y);
    fmu_api_unload(&b.api);
    return 0;
}
