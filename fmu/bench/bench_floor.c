/*
 * The arithmetic floor of one FMU: its model and physics alone, no FMI layer, no
 * integrator. Compiled against the sources an FMU carries (its sources/ folder):
 *
 *   cc -O2 -I <unzipped>/sources bench_floor.c -lm
 *
 * Per step it does the least any host-driven time step needs: write the inputs into the
 * model's values, evaluate the model once (model_evaluate: the mesh law, and for the
 * benches the Newton solve of the mesh torque), advance the states by one explicit Euler
 * step and read the outputs. For the massless gear this is the whole exact answer (its
 * derivatives do not depend on its states); for the benches it is a lower bound.
 *
 *   bench_floor [options]   (-p -e -u -o -h -n -r of bench_common.h); prints "rep <wall> <cpu>" in ns per step
 */
#include "bench_common.h"

#include <stdarg.h>

#include "model_data.c"
#include "model.c"
#include "wormgear_physics.c"

struct ModelEnv {
    int errors;
};

void model_error(ModelEnv *env, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    fputs("bench_floor: ", stderr);
    vfprintf(stderr, format, args);
    fputc('\n', stderr);
    va_end(args);
    if (env) env->errors++;
}

void model_info(ModelEnv *env, const char *format, ...)
{
    (void)env, (void)format;   /* the floor measures the physics, not its log */
}

static const VariableInfo *floor_variable(const char *name)
{
    int i;
    for (i = 0; i < (int)N_VARIABLES; i++) {
        if (strcmp(MODEL_VARIABLES[i].name, name) == 0) return &MODEL_VARIABLES[i];
    }
    bench_die("no such variable", name);
    return NULL;
}

#define FLOOR_NX (NX > 0 ? NX : 1)

typedef struct {
    size_t in_offset[BENCH_MAX_VARS], out_offset[BENCH_MAX_VARS];
    int n_in, n_out;
} FloorMap;

static double floor_loop(ModelEnv *env, ModelData *m, const FloorMap *map, const double *table,
                         long n, double h)
{
    char *base = (char *)m;
    double x[FLOOR_NX], dx[FLOOR_NX], sink = 0.0;
    long k;
    int i;
    for (k = 0; k < n; k++) {
        const double *u = &table[(size_t)(k & (BENCH_PERIOD - 1)) * (size_t)map->n_in];
        for (i = 0; i < map->n_in; i++) memcpy(base + map->in_offset[i], &u[i], sizeof(double));
        if (model_evaluate(env, m) != 0) bench_die("model_evaluate failed", NULL);
        model_get_states(m, x);
        model_get_derivatives(m, dx);
        for (i = 0; i < NX; i++) x[i] += h * dx[i];
        model_set_states(m, x);
        for (i = 0; i < map->n_out; i++) {
            double y;
            memcpy(&y, base + map->out_offset[i], sizeof(double));
            sink += y;
        }
    }
    return sink;
}

int main(int argc, char **argv)
{
    BenchOptions o;
    ModelEnv env = {0};
    ModelData m;
    FloorMap map;
    double *table, sink = 0.0;
    int i, r;

    bench_parse(argc, argv, 1, &o);
    memset(&m, 0, sizeof(m));
    model_set_start_values(&m);
    for (i = 0; i < o.n_reals; i++) {
        const VariableInfo *v = floor_variable(o.reals[i].name);
        if (v->type != VT_REAL) bench_die("not a Real", o.reals[i].name);
        memcpy((char *)&m + v->offset, &o.reals[i].value, sizeof(double));
    }
    for (i = 0; i < o.n_ints; i++) {
        const VariableInfo *v = floor_variable(o.ints[i].name);
        const int value = (int)o.ints[i].value;
        if (v->type == VT_REAL) bench_die("not an Integer", o.ints[i].name);
        memcpy((char *)&m + v->offset, &value, sizeof(int));
    }
    map.n_in = o.n_inputs;
    map.n_out = o.n_outputs;
    for (i = 0; i < o.n_inputs; i++) map.in_offset[i] = floor_variable(o.inputs[i].name)->offset;
    for (i = 0; i < o.n_outputs; i++) map.out_offset[i] = floor_variable(o.outputs[i])->offset;
    table = bench_input_table(&o);
    for (i = 0; i < o.n_inputs; i++) {
        memcpy((char *)&m + map.in_offset[i], &table[i], sizeof(double));
    }
    if (model_validate(&env, &m) != 0 || model_initialize(&env, &m) != 0) {
        bench_die("invalid parameters", NULL);
    }

    sink += floor_loop(&env, &m, &map, table, o.steps / 10 + 1, o.h);   /* warm-up */
    for (r = 0; r < o.reps; r++) {
        const BenchClock t0 = bench_start();
        sink += floor_loop(&env, &m, &map, table, o.steps, o.h);
        bench_report(t0, (double)o.steps);
    }
    for (i = 0; i < o.n_outputs; i++) {
        double y;
        memcpy(&y, (char *)&m + map.out_offset[i], sizeof(double));
        printf("final %s %.17g\n", o.outputs[i], y);
    }
    printf("sink %.6g\n", sink);
    free(table);
    return 0;
}
