/*
 * memcheck_driver: drives every FMI 2.0 function of one or more unzipped FMUs through the
 * paths a host can take, for valgrind memcheck (and the sanitizers) to watch:
 *   - Co-Simulation and Model Exchange runs, with every friction model;
 *   - FMU state get/set/free and serialize/deserialize, with bit-exact replay checks;
 *   - fmi2Reset and re-initialization; fmi2Terminate; logging on and off;
 *   - bad parameters (the instance enters the error state, then is reset or freed);
 *   - bad calls (NULL pointers, value references out of range, wrong types, illegal call
 *     sequence, bad step sizes, non-finite values, corrupt serialized states);
 *   - many instances alive at once, freed in a scrambled order.
 * It counts the FMU's allocations through the callbacks and fails if any block is left,
 * and fails on every broken expectation (exit code 1).
 *
 * With --fmi 3 the same scenarios run on the FMUs' FMI 3.0 binaries (through fmu3_host.h),
 * and the bad calls are those of FMI 3.0 (bad_call3_scenario).
 *
 * Usage: memcheck_driver [--quick] [--fmi 2|3] UNZIPPED_FMU_DIR...
 * Build: cc -std=c11 -g -O1 -I<fmi2 headers> memcheck_driver.c -ldl -lm
 */
#include <math.h>

#include "fmu_host.h"
#include "driver_util.h"
#include "driver_fmu.h"

static int quick;

#define EXPECT_NOT_OK(call)                                                               \
    do {                                                                                  \
        fmi2Status du_s_ = (call);                                                        \
        CHECK(du_s_ == fmi2Error || du_s_ == fmi2Discard, "%s returned %s, expected "     \
              "fmi2Error (or fmi2Discard)", #call, du_status_name(du_s_));                \
    } while (0)

static void cs_scenario(Fmu *f, const Variant *variant, int seed)
{
    const char *categories[] = {"logStatusError", "logEvents"};
    const int n = quick ? 20 : 100;
    const double h = 1e-3;
    fmi2FMUstate s = NULL, s2 = NULL, s3 = NULL;
    fmi2Byte *buffer;
    size_t size = 0;
    double t = 0.0, t_mid;
    unsigned long long h1, h2;
    fmi2Component c = instantiate(f, fmi2CoSimulation, "memcheck CS", seed % 2);
    if (!c) return;

    EXPECT_OK(f->api.SetDebugLogging(c, fmi2True, 2, categories));
    EXPECT_OK(f->api.SetDebugLogging(c, fmi2True, 0, NULL));
    set_variant(f, c, variant);
    EXPECT_OK(f->api.SetupExperiment(c, fmi2True, 1e-6, 0.0, fmi2True, 100.0));
    EXPECT_OK(f->api.EnterInitializationMode(c));
    set_inputs(f, c, 0.0, seed);
    EXPECT_OK(f->api.ExitInitializationMode(c));

    cs_run(f, c, &t, h, n, seed);

    /* state at t_mid, kept three ways: in memory, and serialized into a fresh object and
     * into an existing one */
    EXPECT_OK(f->api.GetFMUstate(c, &s));
    EXPECT_OK(f->api.GetFMUstate(c, &s));  /* reuses the same object */
    EXPECT_OK(f->api.SerializedFMUstateSize(c, s, &size));
    CHECK(size > 0 && size < (1u << 24), "%s: serialized size %lu", f->id, (unsigned long)size);
    buffer = (fmi2Byte *)malloc(size);
    EXPECT_OK(f->api.SerializeFMUstate(c, s, buffer, size));
    t_mid = t;
    h1 = cs_run(f, c, &t, h, n, seed);
    EXPECT_OK(f->api.GetFMUstate(c, &s3));

    t = t_mid;
    EXPECT_OK(f->api.SetFMUstate(c, s));
    h2 = cs_run(f, c, &t, h, n, seed);
    CHECK(h1 == h2, "%s (%s): CS replay after fmi2SetFMUstate differs", f->id, variant->label);

    EXPECT_OK(f->api.DeSerializeFMUstate(c, buffer, size, &s2));
    t = t_mid;
    EXPECT_OK(f->api.SetFMUstate(c, s2));
    h2 = cs_run(f, c, &t, h, n, seed);
    CHECK(h1 == h2, "%s (%s): CS replay after deserialization differs", f->id, variant->label);

    EXPECT_OK(f->api.DeSerializeFMUstate(c, buffer, size, &s3));  /* into an existing one */
    t = t_mid;
    EXPECT_OK(f->api.SetFMUstate(c, s3));
    h2 = cs_run(f, c, &t, h, n, seed);
    CHECK(h1 == h2, "%s (%s): replay after deserializing into a used state object differs",
          f->id, variant->label);

    EXPECT_OK(f->api.FreeFMUstate(c, &s));
    CHECK(s == NULL, "%s: fmi2FreeFMUstate did not clear the pointer", f->id);
    EXPECT_OK(f->api.FreeFMUstate(c, &s2));
    EXPECT_OK(f->api.FreeFMUstate(c, &s)); /* NULL: nothing to do */
    free(buffer);

    {
        fmi2Status st;
        fmi2Real r;
        fmi2Boolean b;
        fmi2Integer i;
        f->api.GetStatus(c, fmi2DoStepStatus, &st);  /* only meaningful after fmi2Pending */
        EXPECT_OK(f->api.GetRealStatus(c, fmi2LastSuccessfulTime, &r));
        CHECK(fabs(r - t) < 1e-9, "%s: last successful time %g, expected %g", f->id, r, t);
        f->api.GetBooleanStatus(c, fmi2Terminated, &b);
        EXPECT_NOT_OK(f->api.GetIntegerStatus(c, fmi2DoStepStatus, &i));
    }
    EXPECT_OK(f->api.Terminate(c));
    EXPECT_OK(f->api.Reset(c));

    /* after reset: a fresh run, with the state captured before the reset left to free */
    set_variant(f, c, variant);
    EXPECT_OK(f->api.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    EXPECT_OK(f->api.EnterInitializationMode(c));
    EXPECT_OK(f->api.ExitInitializationMode(c));
    t = 0.0;
    cs_run(f, c, &t, 2e-3, n / 2, seed + 1);
    EXPECT_OK(f->api.SetFMUstate(c, s3));  /* a state taken before the reset */
    EXPECT_OK(f->api.FreeFMUstate(c, &s3));
    EXPECT_OK(f->api.Terminate(c));
    f->api.FreeInstance(c);
}

/* Explicit Euler through the Model Exchange interface; hashes states and outputs. */
static unsigned long long me_run(Fmu *f, fmi2Component c, double *t, double h, int n, int seed)
{
    double x[MAX_NX], dx[MAX_NX], values[3 * MAX_VARS];
    unsigned long long hash = DU_HASH_SEED;
    int k;
    size_t i;
    for (k = 0; k < n; k++) {
        fmi2Boolean enter_event = fmi2True, terminate = fmi2True;
        size_t m;
        EXPECT_OK(f->api.SetTime(c, *t));
        set_inputs(f, c, *t, seed);
        EXPECT_OK(f->api.GetContinuousStates(c, x, f->nx));
        EXPECT_OK(f->api.GetDerivatives(c, dx, f->nx));
        for (i = 0; i < f->nx; i++) x[i] += h * dx[i];
        *t += h;
        EXPECT_OK(f->api.SetTime(c, *t));
        EXPECT_OK(f->api.SetContinuousStates(c, x, f->nx));
        EXPECT_OK(f->api.CompletedIntegratorStep(c, fmi2True, &enter_event, &terminate));
        CHECK(!terminate, "%s: CompletedIntegratorStep asks to terminate", f->id);
        if (enter_event) {  /* a step event: a mode no longer holds, or the inputs jumped */
            fmi2EventInfo info;
            EXPECT_OK(f->api.EnterEventMode(c));
            EXPECT_OK(f->api.NewDiscreteStates(c, &info));
            EXPECT_OK(f->api.EnterContinuousTimeMode(c));
        }
        m = read_all(f, c, values);
        hash = du_hash(hash, values, m * sizeof(double));
        hash = du_hash(hash, x, f->nx * sizeof(double));
    }
    return hash;
}

static void me_scenario(Fmu *f, const Variant *variant, int seed)
{
    const int n = quick ? 20 : 100;
    const double h = 1e-4;
    fmi2EventInfo info;
    fmi2FMUstate s = NULL, s2 = NULL;
    fmi2Byte *buffer;
    size_t size = 0;
    double t = 0.0, t_mid, nominal[MAX_NX];
    unsigned long long h1, h2;
    size_t i;
    fmi2Component c = instantiate(f, fmi2ModelExchange, "memcheck ME", seed % 2);
    if (!c) return;

    set_variant(f, c, variant);
    EXPECT_OK(f->api.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    EXPECT_OK(f->api.EnterInitializationMode(c));
    set_inputs(f, c, 0.0, seed);
    EXPECT_OK(f->api.ExitInitializationMode(c));
    memset(&info, 0, sizeof(info));
    info.newDiscreteStatesNeeded = fmi2True;
    while (info.newDiscreteStatesNeeded) {
        EXPECT_OK(f->api.NewDiscreteStates(c, &info));
        if (info.terminateSimulation) break;
    }
    EXPECT_OK(f->api.EnterContinuousTimeMode(c));
    EXPECT_OK(f->api.GetNominalsOfContinuousStates(c, nominal, f->nx));
    for (i = 0; i < f->nx; i++) {
        CHECK(nominal[i] > 0.0 && isfinite(nominal[i]), "%s: nominal %lu = %g", f->id,
              (unsigned long)i, nominal[i]);
    }
    {
        double z[MAX_NX];
        EXPECT_OK(f->api.GetEventIndicators(c, f->nz ? z : NULL, f->nz));
    }
    {   /* exact Jacobian columns: every Real output along each input */
        fmi2ValueReference outputs[MAX_VARS];
        double column[MAX_VARS];
        const double one = 1.0;
        const size_t ny = fmu_host_select(f->vars, f->nvars, 'R', "output", outputs, MAX_VARS);
        size_t j;
        for (j = 0; j < f->n_inputs; j++) {
            EXPECT_OK(f->api.GetDirectionalDerivative(c, outputs, ny, &f->inputs[j], 1, &one, column));
        }
    }

    me_run(f, c, &t, h, n, seed);
    EXPECT_OK(f->api.GetFMUstate(c, &s));
    EXPECT_OK(f->api.SerializedFMUstateSize(c, s, &size));
    buffer = (fmi2Byte *)malloc(size);
    EXPECT_OK(f->api.SerializeFMUstate(c, s, buffer, size));
    t_mid = t;
    h1 = me_run(f, c, &t, h, n, seed);

    t = t_mid;
    EXPECT_OK(f->api.SetFMUstate(c, s));
    h2 = me_run(f, c, &t, h, n, seed);
    CHECK(h1 == h2, "%s (%s): ME replay after fmi2SetFMUstate differs", f->id, variant->label);

    EXPECT_OK(f->api.DeSerializeFMUstate(c, buffer, size, &s2));
    t = t_mid;
    EXPECT_OK(f->api.SetFMUstate(c, s2));
    h2 = me_run(f, c, &t, h, n, seed);
    CHECK(h1 == h2, "%s (%s): ME replay after deserialization differs", f->id, variant->label);
    EXPECT_OK(f->api.FreeFMUstate(c, &s));
    EXPECT_OK(f->api.FreeFMUstate(c, &s2));
    free(buffer);

    /* an event iteration in the middle of the run */
    EXPECT_OK(f->api.EnterEventMode(c));
    EXPECT_OK(f->api.NewDiscreteStates(c, &info));
    EXPECT_OK(f->api.EnterContinuousTimeMode(c));
    me_run(f, c, &t, h, 5, seed);

    EXPECT_OK(f->api.Terminate(c));
    EXPECT_OK(f->api.Reset(c));
    EXPECT_OK(f->api.EnterInitializationMode(c));
    EXPECT_OK(f->api.ExitInitializationMode(c));
    EXPECT_OK(f->api.EnterContinuousTimeMode(c));
    t = 0.0;
    me_run(f, c, &t, h, 5, seed);
    /* freed without fmi2Terminate: must release everything as well */
    f->api.FreeInstance(c);
}

/* Parameter values every FMU must reject (those of parameters it lacks are skipped). */
typedef struct {
    const char *name;
    double value;
    int frictionModel, frictionParameterization;  /* 0: default */
} BadParameter;

static const BadParameter BAD[] = {
    {"ratio", 0.0, 0, 0},
    {"ratio", -2.0, 0, 0},
    {"threadType", 3, 0, 0},
    {"frictionModel", 0, 0, 0},
    {"frictionModel", 4, 0, 0},
    {"frictionParameterization", 7, 2, 0},
    {"alpha", 0.0, 2, 1},
    {"lambda", 2.0, 2, 1},
    {"k", -0.1, 2, 1},
    {"eta_WG", 1.5, 2, 2},
    {"eta_GW", -2.0, 2, 2},
    {"p_th", 0.0, 2, 2},
    {"mu_WC", -1.0, 0, 0},
    {"nTable", 1, 3, 0},
    {"nTable", 1000000, 3, 0},
    {"nTable", -5, 3, 0},
    {"T_table[2]", 1.0, 3, 0},
    {"eta_WG_table[1]", 0.0, 3, 0},
    {"C_th", 0.0, 3, 0},
    {"T_start", -1.0, 3, 0},
    {"J_P", 0.0, 0, 0},
    {"J_S", -1.0, 0, 0},
    {"caseDrive", 9, 0, 0},
    {"J_C", 0.0, 0, 0},
    {"J_L", -1.0, 0, 0},
    {"J_R", 0.0, 0, 0},
};
#define N_BAD (sizeof(BAD) / sizeof(BAD[0]))

static void bad_parameter_scenario(Fmu *f)
{
    size_t b;
    int count = 0;
    for (b = 0; b < N_BAD; b++) {
        const BadParameter *p = &BAD[b];
        int kind;
        if (!var(f, p->name)) continue;
        count++;
        for (kind = 0; kind < 2; kind++) {
            const fmi2Type type = kind ? fmi2ModelExchange : fmi2CoSimulation;
            fmi2Component c = instantiate(f, type, "bad parameter", (int)(b % 2));
            double values[3 * MAX_VARS];
            if (!c) continue;
            if (p->frictionModel) EXPECT_OK(set_value(f, c, "frictionModel", p->frictionModel));
            if (p->frictionParameterization) {
                EXPECT_OK(set_value(f, c, "frictionParameterization",
                                    p->frictionParameterization));
            }
            EXPECT_OK(set_value(f, c, p->name, p->value));
            EXPECT_OK(f->api.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
            EXPECT_OK(f->api.EnterInitializationMode(c));
            {
                fmi2Status st = f->api.ExitInitializationMode(c);
                CHECK(st == fmi2Error, "%s: %s = %g accepted by fmi2ExitInitializationMode (%s)",
                      f->id, p->name, p->value, du_status_name(st));
            }
            /* in the error state: reads answer (with whatever status), no step is allowed */
            f->api.GetReal(c, f->reals, f->n_reals, values);
            if (kind == 0) EXPECT_NOT_OK(f->api.DoStep(c, 0.0, 1e-3, fmi2True));
            if (b % 3 == 0) {
                f->api.FreeInstance(c);  /* straight from the error state */
                continue;
            }
            EXPECT_OK(f->api.Reset(c));
            EXPECT_OK(f->api.EnterInitializationMode(c));
            EXPECT_OK(f->api.ExitInitializationMode(c));
            if (kind == 0) {
                EXPECT_OK(f->api.DoStep(c, 0.0, 1e-3, fmi2True));
                EXPECT_OK(f->api.Terminate(c));
            }
            f->api.FreeInstance(c);
        }
    }
    CHECK(count >= 10, "%s: only %d of the bad-parameter cases apply", f->id, count);
}

static void bad_call_scenario(Fmu *f)
{
    fmi2CallbackFunctions no_alloc = DU_CALLBACKS;
    fmi2Component cs, me;
    fmi2ValueReference vr_bad[2] = {0, 1u << 30}, vr_param = 0;
    fmi2Real r[4] = {0}, nan = NAN;
    fmi2Integer iv[4] = {0};
    fmi2Boolean bv[4] = {0};
    fmi2String sv[2] = {"x", NULL};
    fmi2FMUstate s = NULL, s_me = NULL, junk = NULL;
    fmi2Byte *buffer, garbage[64];
    size_t size = 0, k;
    char long_name[3000];
    double x[MAX_NX];
    fmi2Boolean e1, e2;

    /* fmi2Instantiate refuses */
    no_alloc.allocateMemory = NULL;
    CHECK(f->api.Instantiate("x", fmi2CoSimulation, "{wrong-guid}", NULL, &DU_CALLBACKS,
                             fmi2False, fmi2False) == NULL, "%s: accepted a wrong GUID", f->id);
    CHECK(f->api.Instantiate("x", fmi2CoSimulation, NULL, NULL, &DU_CALLBACKS, fmi2False,
                             fmi2True) == NULL, "%s: accepted a NULL GUID", f->id);
    CHECK(f->api.Instantiate(NULL, fmi2CoSimulation, f->guid, NULL, &DU_CALLBACKS, fmi2False,
                             fmi2False) == NULL, "%s: accepted a NULL name", f->id);
    CHECK(f->api.Instantiate("x", (fmi2Type)7, f->guid, NULL, &DU_CALLBACKS, fmi2False,
                             fmi2False) == NULL, "%s: accepted fmuType 7", f->id);
    CHECK(f->api.Instantiate("x", fmi2CoSimulation, f->guid, NULL, NULL, fmi2False,
                             fmi2False) == NULL, "%s: accepted NULL callbacks", f->id);
    CHECK(f->api.Instantiate("x", fmi2CoSimulation, f->guid, NULL, &no_alloc, fmi2False,
                             fmi2False) == NULL, "%s: accepted a NULL allocator", f->id);
    f->api.FreeInstance(NULL);

    /* a long instance name with printf directives in it */
    for (k = 0; k + 1 < sizeof(long_name); k++) long_name[k] = "%s%n%d "[k % 7];
    long_name[sizeof(long_name) - 1] = '\0';
    cs = instantiate(f, fmi2CoSimulation, long_name, 1);
    me = instantiate(f, fmi2ModelExchange, "bad calls ME", 1);
    if (!cs || !me) return;

    /* before initialization */
    EXPECT_NOT_OK(f->api.DoStep(cs, 0.0, 1e-3, fmi2True));
    EXPECT_NOT_OK(f->api.GetDerivatives(cs, x, f->nx));
    EXPECT_NOT_OK(f->api.GetReal(cs, f->reals, 1, r));
    EXPECT_NOT_OK(f->api.ExitInitializationMode(cs));
    EXPECT_NOT_OK(f->api.SetReal(cs, vr_bad, 2, r));
    EXPECT_NOT_OK(f->api.SetReal(cs, NULL, 1, r));
    EXPECT_NOT_OK(f->api.SetReal(cs, &vr_param, 1, NULL));
    EXPECT_NOT_OK(f->api.SetReal(cs, &vr_param, 1, &nan));
    EXPECT_OK(f->api.SetReal(cs, NULL, 0, NULL));
    if (f->n_ints) {
        EXPECT_NOT_OK(f->api.SetReal(cs, f->ints, 1, r));        /* wrong type */
        EXPECT_NOT_OK(f->api.SetBoolean(cs, f->ints, 1, bv));
    }
    EXPECT_NOT_OK(f->api.SetInteger(cs, f->reals, 1, iv));
    EXPECT_NOT_OK(f->api.SetString(cs, &vr_param, 1, sv));
    EXPECT_NOT_OK(f->api.SetDebugLogging(cs, fmi2True, 1, sv + 1));  /* NULL category */
    sv[0] = "noSuchCategory";
    EXPECT_NOT_OK(f->api.SetDebugLogging(cs, fmi2True, 1, sv));
    EXPECT_NOT_OK(f->api.SetDebugLogging(cs, fmi2True, 3, NULL));
    EXPECT_NOT_OK(f->api.Terminate(cs));

    EXPECT_OK(f->api.SetupExperiment(cs, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    EXPECT_OK(f->api.EnterInitializationMode(cs));
    EXPECT_NOT_OK(f->api.EnterInitializationMode(cs));
    EXPECT_OK(f->api.ExitInitializationMode(cs));
    EXPECT_OK(f->api.SetupExperiment(me, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    EXPECT_OK(f->api.EnterInitializationMode(me));
    EXPECT_OK(f->api.ExitInitializationMode(me));

    /* after initialization */
    EXPECT_NOT_OK(f->api.SetReal(cs, &vr_param, 1, r));           /* fixed parameter */
    EXPECT_NOT_OK(f->api.DoStep(cs, 0.0, 0.0, fmi2True));
    EXPECT_NOT_OK(f->api.DoStep(cs, 0.0, -1.0, fmi2True));
    EXPECT_NOT_OK(f->api.DoStep(cs, 0.0, NAN, fmi2True));
    EXPECT_NOT_OK(f->api.DoStep(cs, 0.0, INFINITY, fmi2True));
    EXPECT_NOT_OK(f->api.DoStep(cs, 5.0, 1e-3, fmi2True));        /* not the FMU's time */
    EXPECT_NOT_OK(f->api.DoStep(cs, NAN, 1e-3, fmi2True));
    EXPECT_NOT_OK(f->api.GetReal(cs, vr_bad, 2, r));
    EXPECT_NOT_OK(f->api.GetInteger(cs, f->reals, 1, iv));
    EXPECT_NOT_OK(f->api.GetReal(cs, f->reals, 1, NULL));
    EXPECT_NOT_OK(f->api.GetString(cs, &vr_param, 1, sv));
    EXPECT_NOT_OK(f->api.GetDirectionalDerivative(cs, &vr_param, 1, &vr_param, 1, r, r));
    EXPECT_NOT_OK(f->api.SetRealInputDerivatives(cs, f->inputs, 1, iv, r));
    EXPECT_NOT_OK(f->api.GetRealOutputDerivatives(cs, f->reals, 1, iv, r));
    EXPECT_NOT_OK(f->api.CancelStep(cs));
    EXPECT_NOT_OK(f->api.GetDerivatives(cs, x, f->nx));
    EXPECT_NOT_OK(f->api.SetTime(cs, 1.0));
    EXPECT_NOT_OK(f->api.DoStep(me, 0.0, 1e-3, fmi2True));
    EXPECT_NOT_OK(f->api.SetContinuousStates(me, x, f->nx + 1));
    EXPECT_NOT_OK(f->api.GetContinuousStates(me, NULL, f->nx));
    EXPECT_NOT_OK(f->api.CompletedIntegratorStep(me, fmi2True, NULL, &e2));
    EXPECT_OK(f->api.EnterContinuousTimeMode(me));
    EXPECT_NOT_OK(f->api.SetTime(me, NAN));
    EXPECT_NOT_OK(f->api.CompletedIntegratorStep(me, fmi2True, &e1, NULL));
    for (k = 0; k < f->nx; k++) x[k] = NAN;
    EXPECT_NOT_OK(f->api.SetContinuousStates(me, x, f->nx));
    EXPECT_NOT_OK(f->api.GetDerivatives(me, x, f->nx + 3));

    /* FMU states that are not, or not of this instance's kind */
    EXPECT_NOT_OK(f->api.SetFMUstate(cs, NULL));
    EXPECT_NOT_OK(f->api.GetFMUstate(cs, NULL));
    EXPECT_OK(f->api.GetFMUstate(cs, &s));
    EXPECT_OK(f->api.GetFMUstate(me, &s_me));
    EXPECT_NOT_OK(f->api.SetFMUstate(cs, s_me));
    EXPECT_NOT_OK(f->api.SetFMUstate(me, s));
    EXPECT_NOT_OK(f->api.GetFMUstate(cs, &s_me));  /* an existing ME state, into CS */
    memset(garbage, 0x5a, sizeof(garbage));
    junk = garbage;
    EXPECT_NOT_OK(f->api.SetFMUstate(cs, junk));
    EXPECT_NOT_OK(f->api.SerializedFMUstateSize(cs, junk, &size));
    EXPECT_NOT_OK(f->api.SerializedFMUstateSize(cs, s, NULL));
    EXPECT_OK(f->api.SerializedFMUstateSize(cs, s, &size));
    buffer = (fmi2Byte *)malloc(size + 16);
    EXPECT_NOT_OK(f->api.SerializeFMUstate(cs, s, buffer, size - 1));
    EXPECT_NOT_OK(f->api.SerializeFMUstate(cs, s, NULL, size));
    EXPECT_OK(f->api.SerializeFMUstate(cs, s, buffer, size));
    junk = NULL;
    EXPECT_NOT_OK(f->api.DeSerializeFMUstate(me, buffer, size, &junk)); /* CS state into ME */
    CHECK(junk == NULL, "%s: a refused deserialization returned a state", f->id);
    EXPECT_NOT_OK(f->api.DeSerializeFMUstate(cs, buffer, size - 1, &junk));
    EXPECT_NOT_OK(f->api.DeSerializeFMUstate(cs, buffer, size + 16, &junk));
    EXPECT_NOT_OK(f->api.DeSerializeFMUstate(cs, buffer, 3, &junk));
    EXPECT_NOT_OK(f->api.DeSerializeFMUstate(cs, NULL, size, &junk));
    EXPECT_NOT_OK(f->api.DeSerializeFMUstate(cs, buffer, size, NULL));
    EXPECT_NOT_OK(f->api.DeSerializeFMUstate(cs, garbage, sizeof(garbage), &junk));
    /* corrupt value bytes: NaN in every double-aligned slot after the header */
    {
        fmi2Byte *bad = (fmi2Byte *)malloc(size);
        memcpy(bad, buffer, size);
        for (k = size - 64; k + sizeof(double) <= size; k += sizeof(double)) {
            memcpy(bad + k, &nan, sizeof(double));
        }
        EXPECT_NOT_OK(f->api.DeSerializeFMUstate(cs, bad, size, &junk));
        CHECK(junk == NULL, "%s: a corrupt deserialization returned a state", f->id);
        memset(bad + size / 2, 0xff, size - size / 2);  /* NaN payloads in the second half */
        EXPECT_NOT_OK(f->api.DeSerializeFMUstate(cs, bad, size, &junk));
        EXPECT_NOT_OK(f->api.DeSerializeFMUstate(cs, bad, size, &s));  /* s must survive */
        free(bad);
    }
    EXPECT_OK(f->api.SetFMUstate(cs, s));
    EXPECT_OK(f->api.DoStep(cs, 0.0, 1e-3, fmi2True));
    free(buffer);

    /* a step the model cannot take: huge inputs overflow outputs or derivatives (fmi2Error
     * or fmi2Discard); the state saved before restores the instance either way */
    if (f->n_inputs) {
        double huge[MAX_VARS];
        fmi2Status st;
        for (k = 0; k < f->n_inputs; k++) huge[k] = 1e300;
        EXPECT_OK(f->api.SetReal(cs, f->inputs, f->n_inputs, huge));
        st = f->api.DoStep(cs, 1e-3, 1e-3, fmi2True);
        f->api.GetReal(cs, f->reals, 1, r);
        if (st == fmi2Discard || st == fmi2Error) {
            EXPECT_NOT_OK(f->api.DoStep(cs, 1e-3, 1e-3, fmi2True));
            EXPECT_OK(f->api.SetFMUstate(cs, s));  /* rollback */
            EXPECT_OK(f->api.DoStep(cs, 0.0, 1e-3, fmi2True));
        }
    }
    EXPECT_OK(f->api.FreeFMUstate(cs, &s));
    EXPECT_OK(f->api.FreeFMUstate(me, &s_me));
    EXPECT_OK(f->api.Terminate(cs));
    EXPECT_NOT_OK(f->api.DoStep(cs, 0.0, 1e-3, fmi2True));
    EXPECT_NOT_OK(f->api.Terminate(cs));
    f->api.FreeInstance(cs);
    f->api.FreeInstance(me);
}

#define EXPECT3_ERROR(call)                                                               \
    do {                                                                                  \
        fmi3Status du_s3_ = (call);                                                       \
        CHECK(du_s3_ == fmi3Error, "%s returned %d, expected fmi3Error", #call, (int)du_s3_); \
    } while (0)
#define EXPECT3_OK(call)                                                                  \
    do {                                                                                  \
        fmi3Status du_s3_ = (call);                                                       \
        CHECK(du_s3_ == fmi3OK, "%s returned %d, expected fmi3OK", #call, (int)du_s3_);   \
    } while (0)

/* FMI 3.0 misuse, straight at the FMI 3.0 functions: every refusal must be fmi3Error
 * (with a message: counted by the logger), never a crash and never a silent fmi3OK. */
static void bad_call3_scenario(Fmu *f)
{
    fmi2Component cs2 = instantiate(f, fmi2CoSimulation, "bad calls 3 CS", 1);
    fmi2Component me2 = instantiate(f, fmi2ModelExchange, "bad calls 3 ME", 1);
    const Fmu3Api *a;
    fmi3Instance cs, me;
    fmi3ValueReference vr_bad[2] = {0, 1u << 30}, vr_param = 0, vr_int = f->n_ints ? f->ints[0] : 0;
    fmi3Float64 r[8] = {0}, nan = NAN, last = 0.0;
    fmi3Int32 i32[4] = {0};
    fmi3Int64 i64[4] = {0};
    fmi3Boolean b[4] = {0}, e1, e2, e3;
    fmi3String sv[2] = {"noSuchCategory", NULL};
    fmi3Byte *buffer, garbage[64];
    fmi3FMUState s = NULL, s_me = NULL, junk = NULL;
    size_t size = 0, sizes[1] = {4};
    fmi3Binary bins[1] = {garbage};
    fmi3Clock clocks[1] = {fmi3False};
    double x[MAX_NX];
    long errors_before = atomic_load(&du_log_count[3]);
    int refusals = 0;
    if (!cs2 || !me2) return;
    a = fmu3_api_of(cs2);
    cs = fmu3_instance_of(cs2), me = fmu3_instance_of(me2);

    CHECK(a->InstantiateCoSimulation("x", "{wrong-token}", NULL, fmi3False, fmi3False, fmi3False,
                                     fmi3False, NULL, 0, NULL, NULL, NULL) == NULL,
          "%s: accepted a wrong instantiation token", f->id);
    CHECK(a->InstantiateCoSimulation("x", f->guid, NULL, fmi3False, fmi3False, fmi3True, fmi3False,
                                     NULL, 0, NULL, NULL, NULL) == NULL,
          "%s: accepted eventModeUsed without event mode", f->id);
    CHECK(a->InstantiateScheduledExecution("x", f->guid, NULL, fmi3False, fmi3False, NULL, NULL,
                                           NULL, NULL, NULL) == NULL,
          "%s: instantiated Scheduled Execution", f->id);
    a->FreeInstance(NULL);

    /* before initialization */
#define REFUSE(call) do { EXPECT3_ERROR(call); refusals++; } while (0)
    REFUSE(a->DoStep(cs, 0.0, 1e-3, fmi3True, &e1, &e2, &e3, &last));
    REFUSE(a->GetFloat64(cs, &vr_param, 1, r, 1));
    REFUSE(a->ExitInitializationMode(cs));
    REFUSE(a->Terminate(cs));
    REFUSE(a->SetFloat64(cs, vr_bad, 2, r, 2));
    REFUSE(a->SetFloat64(cs, NULL, 1, r, 1));
    REFUSE(a->SetFloat64(cs, &vr_param, 1, NULL, 1));
    REFUSE(a->SetFloat64(cs, &vr_param, 1, r, 2));                 /* nValues mismatch */
    REFUSE(a->SetFloat64(cs, &vr_param, 1, &nan, 1));
    EXPECT3_OK(a->SetFloat64(cs, NULL, 0, NULL, 0));
    REFUSE(a->SetInt32(cs, &vr_param, 1, i32, 1));                 /* wrong type */
    REFUSE(a->SetInt64(cs, &vr_param, 1, i64, 1));
    REFUSE(a->SetBoolean(cs, &vr_param, 1, b, 1));
    REFUSE(a->SetInt32(cs, &vr_int, 1, i32, 3));
    REFUSE(a->SetString(cs, &vr_param, 1, sv, 1));
    REFUSE(a->SetBinary(cs, &vr_param, 1, sizes, bins, 1));
    REFUSE(a->SetClock(cs, &vr_param, 1, clocks));
    REFUSE(a->SetUInt8(cs, &vr_param, 1, (const fmi3UInt8 *)garbage, 1));
    REFUSE(a->SetDebugLogging(cs, fmi3True, 1, sv));
    REFUSE(a->SetDebugLogging(cs, fmi3True, 1, sv + 1));
    REFUSE(a->SetDebugLogging(cs, fmi3True, 3, NULL));
    REFUSE(a->EnterConfigurationMode(cs));
    REFUSE(a->ExitConfigurationMode(cs));
    REFUSE(a->EnterStepMode(cs));
    REFUSE(a->EnterEventMode(cs));
    REFUSE(a->EnterInitializationMode(cs, fmi3False, 0.0, 0.0, fmi3True, -1.0)); /* stop < start */
    REFUSE(a->EnterInitializationMode(cs, fmi3False, 0.0, nan, fmi3False, 0.0));

    EXPECT3_OK(a->EnterInitializationMode(cs, fmi3False, 0.0, 0.0, fmi3False, 0.0));
    REFUSE(a->EnterInitializationMode(cs, fmi3False, 0.0, 0.0, fmi3False, 0.0));
    EXPECT3_OK(a->ExitInitializationMode(cs));
    EXPECT3_OK(a->EnterInitializationMode(me, fmi3False, 0.0, 0.0, fmi3False, 0.0));
    EXPECT3_OK(a->ExitInitializationMode(me));

    /* Co-Simulation in step mode */
    REFUSE(a->SetFloat64(cs, &vr_param, 1, r, 1));                 /* fixed parameter */
    REFUSE(a->DoStep(cs, 0.0, 0.0, fmi3True, &e1, &e2, &e3, &last));
    REFUSE(a->DoStep(cs, 0.0, -1.0, fmi3True, &e1, &e2, &e3, &last));
    REFUSE(a->DoStep(cs, 0.0, NAN, fmi3True, &e1, &e2, &e3, &last));
    REFUSE(a->DoStep(cs, 0.0, INFINITY, fmi3True, &e1, &e2, &e3, &last));
    REFUSE(a->DoStep(cs, 5.0, 1e-3, fmi3True, &e1, &e2, &e3, &last));
    REFUSE(a->GetFloat64(cs, vr_bad, 2, r, 2));
    REFUSE(a->GetFloat64(cs, NULL, 1, r, 1));
    REFUSE(a->GetFloat64(cs, &vr_param, 1, NULL, 1));
    REFUSE(a->GetFloat64(cs, &vr_param, 1, r, 0));
    REFUSE(a->GetInt32(cs, &vr_param, 1, i32, 1));
    REFUSE(a->GetInt64(cs, &vr_param, 1, NULL, 1));
    REFUSE(a->GetBoolean(cs, &vr_param, 1, b, 1));
    REFUSE(a->GetString(cs, &vr_param, 1, sv, 1));
    REFUSE(a->GetBinary(cs, &vr_param, 1, sizes, bins, 1));
    REFUSE(a->GetFloat32(cs, &vr_param, 1, (fmi3Float32 *)r, 1));
    REFUSE(a->GetClock(cs, &vr_param, 1, clocks));
    REFUSE(a->GetIntervalDecimal(cs, &vr_param, 1, r, NULL));
    REFUSE(a->EvaluateDiscreteStates(cs));
    REFUSE(a->UpdateDiscreteStates(cs, &e1, &e2, &e3, &e1, &e2, r));
    REFUSE(a->GetContinuousStateDerivatives(cs, x, f->nx));
    REFUSE(a->SetTime(cs, 1.0));
    REFUSE(a->GetAdjointDerivative(cs, &vr_param, 1, &vr_param, 1, r, 1, r, 1));
    REFUSE(a->GetOutputDerivatives(cs, &vr_param, 1, i32, r, 1));
    REFUSE(a->ActivateModelPartition(cs, 0, 0.0));
    EXPECT3_OK(a->DoStep(cs, 0.0, 1e-3, fmi3True, NULL, NULL, NULL, NULL));
    EXPECT3_OK(a->DoStep(cs, 1e-3, 1e-300, fmi3True, &e1, &e2, &e3, &last)); /* a tiny step */

    /* Model Exchange */
    REFUSE(a->DoStep(me, 0.0, 1e-3, fmi3True, &e1, &e2, &e3, &last));
    REFUSE(a->SetContinuousStates(me, x, f->nx + 1));
    REFUSE(a->GetContinuousStates(me, NULL, f->nx));
    REFUSE(a->GetNumberOfContinuousStates(me, NULL));
    REFUSE(a->CompletedIntegratorStep(me, fmi3True, NULL, &e2));
    EXPECT3_OK(a->EnterContinuousTimeMode(me));
    REFUSE(a->EnterContinuousTimeMode(me));
    REFUSE(a->UpdateDiscreteStates(me, &e1, &e2, &e3, &e1, &e2, r));
    REFUSE(a->SetTime(me, NAN));
    for (size = 0; size < f->nx; size++) x[size] = NAN;
    REFUSE(a->SetContinuousStates(me, x, f->nx));
    REFUSE(a->GetContinuousStateDerivatives(me, x, f->nx + 3));
    REFUSE(a->GetEventIndicators(me, x, f->nz + 1));
    REFUSE(a->GetNominalsOfContinuousStates(me, x, f->nx + 1));

    /* FMU states that are not, or not of this instance's kind, or truncated */
    REFUSE(a->SetFMUState(cs, NULL));
    REFUSE(a->GetFMUState(cs, NULL));
    EXPECT3_OK(a->GetFMUState(cs, &s));
    EXPECT3_OK(a->GetFMUState(me, &s_me));
    REFUSE(a->SetFMUState(cs, s_me));
    REFUSE(a->SetFMUState(me, s));
    memset(garbage, 0x5a, sizeof(garbage));
    REFUSE(a->SetFMUState(cs, (fmi3FMUState)garbage));
    REFUSE(a->SerializedFMUStateSize(cs, s, NULL));
    EXPECT3_OK(a->SerializedFMUStateSize(cs, s, &size));
    buffer = (fmi3Byte *)malloc(size + 16);
    REFUSE(a->SerializeFMUState(cs, s, buffer, size - 1));
    REFUSE(a->SerializeFMUState(cs, s, NULL, size));
    EXPECT3_OK(a->SerializeFMUState(cs, s, buffer, size));
    REFUSE(a->DeserializeFMUState(me, buffer, size, &junk));       /* CS state into ME */
    CHECK(junk == NULL, "%s: a refused deserialization returned a state", f->id);
    REFUSE(a->DeserializeFMUState(cs, buffer, size - 1, &junk));
    REFUSE(a->DeserializeFMUState(cs, buffer, size / 2, &junk));
    REFUSE(a->DeserializeFMUState(cs, buffer, size + 16, &junk));
    REFUSE(a->DeserializeFMUState(cs, buffer, 3, &junk));
    REFUSE(a->DeserializeFMUState(cs, NULL, size, &junk));
    REFUSE(a->DeserializeFMUState(cs, buffer, size, NULL));
    REFUSE(a->DeserializeFMUState(cs, garbage, sizeof(garbage), &junk));
    memset(buffer + size / 2, 0xff, size - size / 2);              /* NaN payloads */
    REFUSE(a->DeserializeFMUState(cs, buffer, size, &junk));
    CHECK(junk == NULL, "%s: a corrupt deserialization returned a state", f->id);
    EXPECT3_OK(a->SetFMUState(cs, s));
    EXPECT3_OK(a->DoStep(cs, 1e-3, 1e-3, fmi3True, &e1, &e2, &e3, &last));
    free(buffer);
    EXPECT3_OK(a->FreeFMUState(cs, &s));
    EXPECT3_OK(a->FreeFMUState(me, &s_me));
    EXPECT3_OK(a->FreeFMUState(cs, &s));                            /* NULL: nothing to do */

    /* after fmi3Terminate; fmi3Reset from there and a whole run again */
    EXPECT3_OK(a->Terminate(cs));
    REFUSE(a->DoStep(cs, 1e-3, 1e-3, fmi3True, &e1, &e2, &e3, &last));
    REFUSE(a->Terminate(cs));
    if (f->n_inputs) REFUSE(a->SetFloat64(cs, f->inputs, 1, r, 1));
    EXPECT3_OK(a->Reset(cs));
    EXPECT3_OK(a->EnterInitializationMode(cs, fmi3False, 0.0, 0.0, fmi3False, 0.0));
    EXPECT3_OK(a->ExitInitializationMode(cs));
    EXPECT3_OK(a->DoStep(cs, 0.0, 1e-3, fmi3True, &e1, &e2, &e3, &last));
#undef REFUSE
    CHECK(atomic_load(&du_log_count[3]) - errors_before >= refusals,
          "%s: %d refusals but only %ld error messages", f->id, refusals,
          atomic_load(&du_log_count[3]) - errors_before);
    f->api.FreeInstance(cs2);
    f->api.FreeInstance(me2);
}

/* Many instances alive together (both interfaces), stepped interleaved, freed scrambled. */
static void many_instances_scenario(Fmu *f)
{
    enum { N = 96 };
    fmi2Component c[N];
    fmi2FMUstate states[N];
    double t[N];
    int i, k;
    char name[64];
    for (i = 0; i < N; i++) {
        snprintf(name, sizeof(name), "instance %d", i);
        c[i] = instantiate(f, i % 3 == 0 ? fmi2ModelExchange : fmi2CoSimulation, name, i % 5 == 0);
        states[i] = NULL;
        t[i] = 0.0;
        if (!c[i]) return;
        set_variant(f, c[i], &VARIANTS[i % N_VARIANTS]);
        EXPECT_OK(f->api.EnterInitializationMode(c[i]));
        EXPECT_OK(f->api.ExitInitializationMode(c[i]));
        if (i % 3 == 0) EXPECT_OK(f->api.EnterContinuousTimeMode(c[i]));
    }
    for (k = 0; k < (quick ? 3 : 10); k++) {
        for (i = 0; i < N; i++) {
            if (i % 3 == 0) {
                me_run(f, c[i], &t[i], 1e-4, 1, i);
            } else {
                cs_run(f, c[i], &t[i], 1e-3, 1, i);
            }
            if (k == 2 && i % 4 == 1) EXPECT_OK(f->api.GetFMUstate(c[i], &states[i]));
        }
    }
    for (k = 0; k < N; k++) {
        i = (k * 37) % N;  /* 37 is prime to N: every instance once */
        if (states[i]) EXPECT_OK(f->api.FreeFMUstate(c[i], &states[i]));
        if (k % 2) EXPECT_OK(f->api.Terminate(c[i]));
        f->api.FreeInstance(c[i]);
    }
}

int main(int argc, char **argv)
{
    int a, first = 1, rc = 0;
    du_init();
    for (; first < argc; first++) {
        if (!strcmp(argv[first], "--quick")) quick = 1;
        else if (!driver_fmi_option(argc, argv, &first)) break;
    }
    if (argc <= first) {
        fprintf(stderr, "usage: %s [--quick] [--fmi 2|3] UNZIPPED_FMU_DIR...\n", argv[0]);
        return 2;
    }
    for (a = first; a < argc; a++) {
        Fmu f;
        size_t v;
        long failures_before = atomic_load(&du_failures);
        long blocks_before = atomic_load(&du_total_blocks);
        long messages_before = 0, errors_before = atomic_load(&du_log_count[3]);
        int s;
        for (s = 0; s < 5; s++) messages_before += atomic_load(&du_log_count[s]);
        if (fmu_open(&f, argv[a])) {
            rc = 1;
            continue;
        }
        for (v = 0; v < N_VARIANTS; v++) {
            cs_scenario(&f, &VARIANTS[v], (int)v);
            me_scenario(&f, &VARIANTS[v], (int)v);
        }
        bad_parameter_scenario(&f);
        if (driver_fmi == 3) bad_call3_scenario(&f);
        else bad_call_scenario(&f);
        many_instances_scenario(&f);
        CHECK(atomic_load(&du_live_blocks) == 0, "%s: %ld blocks allocated through the "
              "callbacks were never freed", f.id, atomic_load(&du_live_blocks));
        {
            long messages = -messages_before;
            for (s = 0; s < 5; s++) messages += atomic_load(&du_log_count[s]);
            printf("memcheck: %s: %ld instances, %ld allocations, %ld messages (%ld errors), "
                   "%ld failed checks\n", f.id, atomic_load(&f.instances),
                   atomic_load(&du_total_blocks) - blocks_before, messages,
                   atomic_load(&du_log_count[3]) - errors_before,
                   atomic_load(&du_failures) - failures_before);
        }
        fmu_close(&f);
    }
    if (atomic_load(&du_failures)) rc = 1;
    printf("memcheck: %s (FMI %d)\n", rc ? "FAILED" : "all checks passed", driver_fmi);
    return rc;
}
