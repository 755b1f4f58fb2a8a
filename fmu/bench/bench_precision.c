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
#define BENCH_NAME "bench_precision"
#include "bench_host.h"

#define INPUT_PERIOD 1.0   /* seconds: period of the changing inputs */

typedef struct {
    Bench fmu;
    double tol, hold, grid;
} Precision;

static void held_inputs(const Precision *b, double t, double *u)
{
    const double j = floor(t / b->hold + 1e-9);
    int i;
    for (i = 0; i < b->fmu.o->n_inputs; i++) {
        u[i] = b->fmu.o->inputs[i].value
            + b->fmu.o->inputs[i].amplitude * sin(BENCH_TWO_PI * j * b->hold / INPUT_PERIOD);
    }
}

/* One run; the outputs at the grid points go to y (rows of n_outputs), their count to *rows. */
static void precision_run(const Precision *b, double *y, long *rows)
{
    const Bench *f = &b->fmu;
    const BenchOptions *o = f->o;
    const FmuApi *api = &f->api;
    const size_t ny = (size_t)o->n_outputs;
    const long n = (long)floor(o->t_end / o->h + 0.5);
    const long every = (long)floor(b->grid / o->h + 0.5);
    double u[BENCH_MAX_VARS], t = 0.0;
    fmi2Component c = api->Instantiate("precision", fmi2CoSimulation, f->guid, f->resources,
                                       &FMU_HOST_CALLBACKS, fmi2False, fmi2False);
    long k;
    if (!c) bench_die("fmi2Instantiate failed for", f->dir);
    bench_set_parameters(f, c);
    held_inputs(b, 0.0, u);
    if (o->n_inputs) CHECK(api->SetReal(c, f->in_vr, (size_t)o->n_inputs, u));
    CHECK(api->SetupExperiment(c, b->tol > 0.0 ? fmi2True : fmi2False, b->tol, 0.0, fmi2True,
                               o->t_end));
    CHECK(api->EnterInitializationMode(c));
    CHECK(api->ExitInitializationMode(c));
    *rows = 0;
    if (ny) CHECK(api->GetReal(c, f->out_vr, ny, y));
    (*rows)++;
    for (k = 1; k <= n; k++) {
        CHECK(api->DoStep(c, t, o->h, fmi2True));
        t = (double)k * o->h;   /* no drift of the grid over many small steps */
        held_inputs(b, t, u);
        if (o->n_inputs) CHECK(api->SetReal(c, f->in_vr, (size_t)o->n_inputs, u));
        if (k % every == 0) {
            if (ny) CHECK(api->GetReal(c, f->out_vr, ny, y + (size_t)*rows * ny));
            (*rows)++;
        }
    }
    CHECK(api->Terminate(c));
    api->FreeInstance(c);
}

int main(int argc, char **argv)
{
    BenchOptions o;
    Precision b;
    double *y;
    long rows = 0, k, max_rows;
    int i, r;
    bench_open_from_args(&b.fmu, &o, argc, argv, 5,
                         "bench_precision UNZIPPED_DIR IDENTIFIER TOL HOLD GRID [options]");
    b.tol = atof(argv[3]);
    b.hold = atof(argv[4]);
    b.grid = atof(argv[5]);
    if (!(b.hold > 0.0) || !(b.grid >= o.h)) bench_die("need HOLD > 0 and GRID >= -h", NULL);
    if (fabs(b.hold / o.h - floor(b.hold / o.h + 0.5)) > 1e-6) bench_die("-h must divide HOLD", NULL);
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
    fmu_api_unload(&b.fmu.api);
    return 0;
}
