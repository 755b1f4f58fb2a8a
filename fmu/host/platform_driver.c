/*
 * One scenario through an FMU's binary for one platform: the same source is compiled for
 * linux64, win64 (mingw-w64, run under wine) and aarch64-linux (run under qemu-aarch64),
 * and the outputs of the three are compared (tests/test_platforms.py).
 *
 *   platform_driver UNZIPPED_DIR IDENTIFIER cs|me H N [-p name=value]... [-u name=value]...
 *                   [-o name]...
 *
 * cs: N calls of fmi2DoStep(h); me: N explicit Euler steps of h through the Model
 * Exchange interface (events left to the modes in place). After initialization and after
 * every step it prints the time and each -o output with 17 significant digits.
 */
#include <math.h>

#include "fmu_host.h"

#define MAX_ITEMS 64

typedef struct {
    const FmuVariable *var;
    double value;
} Assignment;

static int parse_assignment(const FmuVariable *vars, size_t n, const char *arg, Assignment *a)
{
    char name[128];
    const char *eq = strchr(arg, '=');
    size_t len = eq ? (size_t)(eq - arg) : 0;
    if (!eq || len == 0 || len >= sizeof(name)) return 1;
    memcpy(name, arg, len);
    name[len] = '\0';
    a->var = fmu_host_find(vars, n, name);
    a->value = strtod(eq + 1, NULL);
    if (!a->var) fprintf(stderr, "platform_driver: no variable %s\n", name);
    return a->var == NULL;
}

static int set_value(FmuApi *api, fmi2Component c, const Assignment *a)
{
    const fmi2ValueReference vr = a->var->vr;
    if (a->var->type == 'R') return api->SetReal(c, &vr, 1, &a->value) > fmi2Warning;
    if (a->var->type == 'B') {
        const fmi2Boolean b = a->value != 0.0;
        return api->SetBoolean(c, &vr, 1, &b) > fmi2Warning;
    }
    {
        const fmi2Integer i = (fmi2Integer)a->value;
        return api->SetInteger(c, &vr, 1, &i) > fmi2Warning;
    }
}

static void print_outputs(FmuApi *api, fmi2Component c, double t, const FmuVariable **out, int n)
{
    int i;
    printf("%.17g", t);
    for (i = 0; i < n; i++) {
        const fmi2ValueReference vr = out[i]->vr;
        double v = NAN;
        if (out[i]->type == 'R') {
            api->GetReal(c, &vr, 1, &v);
        } else if (out[i]->type == 'B') {
            fmi2Boolean b = 0;
            api->GetBoolean(c, &vr, 1, &b);
            v = b;
        } else {
            fmi2Integer k = 0;
            api->GetInteger(c, &vr, 1, &k);
            v = k;
        }
        printf(" %.17g", v);
    }
    putchar('\n');
}

int main(int argc, char **argv)
{
    Assignment params[MAX_ITEMS], inputs[MAX_ITEMS];
    const FmuVariable *out[MAX_ITEMS];
    int n_params = 0, n_inputs = 0, n_out = 0, i, k, me, steps;
    FmuVariable *vars = NULL;
    size_t n_vars = 0, nx = 0;
    char guid[128];
    double h, t = 0.0;
    FmuApi api;
    fmi2Component c;

    if (argc < 6) {
        fprintf(stderr, "usage: %s UNZIPPED_DIR IDENTIFIER cs|me H N [-p n=v] [-u n=v] [-o n]\n",
                argv[0]);
        return 2;
    }
    me = strcmp(argv[3], "me") == 0;
    h = strtod(argv[4], NULL);
    steps = atoi(argv[5]);
    if (fmu_host_guid(argv[1], guid, sizeof(guid)) || fmu_host_variables(argv[1], &vars, &n_vars)
        || fmu_api_load(&api, argv[1], argv[2])) {
        return 2;
    }
    for (i = 6; i + 1 < argc; i += 2) {
        if (strcmp(argv[i], "-p") == 0 && n_params < MAX_ITEMS) {
            if (parse_assignment(vars, n_vars, argv[i + 1], &params[n_params++])) return 2;
        } else if (strcmp(argv[i], "-u") == 0 && n_inputs < MAX_ITEMS) {
            if (parse_assignment(vars, n_vars, argv[i + 1], &inputs[n_inputs++])) return 2;
        } else if (strcmp(argv[i], "-o") == 0 && n_out < MAX_ITEMS) {
            out[n_out] = fmu_host_find(vars, n_vars, argv[i + 1]);
            if (!out[n_out++]) {
                fprintf(stderr, "platform_driver: no variable %s\n", argv[i + 1]);
                return 2;
            }
        } else {
            fprintf(stderr, "platform_driver: bad option %s\n", argv[i]);
            return 2;
        }
    }
    for (i = 0; i < (int)n_vars; i++) nx += vars[i].is_state ? 1u : 0u;

    c = api.Instantiate("platform", me ? fmi2ModelExchange : fmi2CoSimulation, guid, "",
                        &FMU_HOST_CALLBACKS, fmi2False, fmi2False);
    if (!c) return 3;
    for (i = 0; i < n_params; i++) if (set_value(&api, c, &params[i])) return 3;
    for (i = 0; i < n_inputs; i++) if (set_value(&api, c, &inputs[i])) return 3;
    if (api.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning
        || api.EnterInitializationMode(c) > fmi2Warning
        || api.ExitInitializationMode(c) > fmi2Warning) {
        return 3;
    }
    if (me) {
        fmi2EventInfo info;
        memset(&info, 0, sizeof(info));
        if (api.NewDiscreteStates(c, &info) > fmi2Warning || api.EnterContinuousTimeMode(c) > fmi2Warning) {
            return 3;
        }
    }
    print_outputs(&api, c, t, out, n_out);
    for (k = 0; k < steps; k++) {
        if (me) {
            double x[64], dx[64];
            fmi2Boolean enter = fmi2False, stop = fmi2False;
            size_t j;
            if (nx > 64 || api.GetContinuousStates(c, x, nx) > fmi2Warning
                || api.GetDerivatives(c, dx, nx) > fmi2Warning) {
                return 4;
            }
            for (j = 0; j < nx; j++) x[j] += h * dx[j];
            t = (k + 1) * h;
            if (api.SetTime(c, t) > fmi2Warning || api.SetContinuousStates(c, x, nx) > fmi2Warning
                || api.CompletedIntegratorStep(c, fmi2True, &enter, &stop) > fmi2Warning) {
                return 4;
            }
        } else {
            if (api.DoStep(c, k * h, h, fmi2True) > fmi2Warning) return 4;
            t = (k + 1) * h;
        }
        print_outputs(&api, c, t, out, n_out);
    }
    api.Terminate(c);
    api.FreeInstance(c);
    fmu_api_unload(&api);
    free(vars);
    return 0;
}
