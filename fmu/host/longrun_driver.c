/*
 * longrun_driver: a long co-simulation of the TorsenT1 FMU, checking two energy balances
 * along the way:
 *   thermal:     C_th*(T - T_start)  =  E_loss + E_heat
 *   mechanical:  W_in                =  (E_kin - E_kin(0)) + E_loss
 * Their relative drift, |lhs - rhs| / (sum of the magnitudes of the terms), is tracked at
 * every checkpoint from 10 % of the run on (before, the energies are so small that the
 * resolution of T, C_th*ulp(T), dominates); the largest and the final value are reported
 * and must stay below --max-drift.
 *
 * The scenario keeps the differential busy for the whole run: temperature-dependent
 * friction (the thermal model on) with viscous bearing losses; the case is driven by a
 * torque that swings through zero (drive and overrun); the axles carry speed-proportional
 * road loads, the right one nearly free, so the worm gears slip and dissipate; the heat
 * port is cooled towards ambient. Loads and cooling are fed back by the host from the
 * outputs of the previous step, as a real co-simulation master would.
 *
 * Usage: longrun_driver UNZIPPED_TorsenT1_DIR [--steps N] [--h H] [--checkpoints K]
 *                       [--max-drift D]
 * Output: one JSON object on stdout. Exit code 1 if a step fails or the drift exceeds D.
 */
#define _POSIX_C_SOURCE 200809L
#include <time.h>

#include "fmu_host.h"
#include "driver_util.h"
#include "driver_fmu.h"

#define T_AMBIENT 293.15

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static fmi2ValueReference vr_of(Fmu *f, const char *name)
{
    const FmuVariable *v = var(f, name);
    if (!v) {
        fprintf(stderr, "longrun: %s has no variable %s\n", f->id, name);
        exit(1);
    }
    return v->vr;
}

enum { O_T, O_E_LOSS, O_E_HEAT, O_W_IN, O_E_KIN, O_W_L, O_W_R, O_W_C, O_P_LOSS, N_OUT };
static const char *const OUTPUTS[N_OUT] = {"T", "E_loss", "E_heat", "W_in", "E_kin", "w_L",
                                           "w_R", "w_C", "P_loss"};
enum { I_TAU_CASE, I_TAU_LEFT, I_TAU_RIGHT, I_Q_FLOW, N_IN };
static const char *const INPUTS[N_IN] = {"tau_case", "tau_left", "tau_right", "Q_flow"};

int main(int argc, char **argv)
{
    const char *dir = NULL;
    long steps = 10000000L, checkpoints = 1000, k, failed_steps = 0;
    double h = 1e-3, max_drift = 1e-9;
    double C_th = 500.0, T_start = T_AMBIENT, G_cool = 25.0, c_left = 1.0, c_right = 0.05;
    double y[N_OUT], u[N_IN], E_kin0, t = 0.0, t0, wall;
    double drift_th = 0.0, drift_mech = 0.0, drift_th_final, drift_mech_final;
    double T_min = 1e300, T_max = -1e300, w_d_max = 0.0;
    fmi2ValueReference vo[N_OUT], vi[N_IN];
    fmi2Component c;
    Fmu f;
    int a, ok;

    du_init();
    for (a = 1; a < argc; a++) {
        if (driver_fmi_option(argc, argv, &a)) continue;
        if (!strcmp(argv[a], "--steps") && a + 1 < argc) steps = atol(argv[++a]);
        else if (!strcmp(argv[a], "--h") && a + 1 < argc) h = atof(argv[++a]);
        else if (!strcmp(argv[a], "--checkpoints") && a + 1 < argc) checkpoints = atol(argv[++a]);
        else if (!strcmp(argv[a], "--max-drift") && a + 1 < argc) max_drift = atof(argv[++a]);
        else dir = argv[a];
    }
    if (!dir || steps < 1 || checkpoints < 1 || !(h > 0.0)) {
        fprintf(stderr, "usage: %s UNZIPPED_TorsenT1_DIR [--steps N] [--h H] "
                "[--checkpoints K] [--max-drift D]\n", argv[0]);
        return 2;
    }
    if (fmu_open(&f, dir)) return 1;
    for (a = 0; a < N_OUT; a++) vo[a] = vr_of(&f, OUTPUTS[a]);
    for (a = 0; a < N_IN; a++) vi[a] = vr_of(&f, INPUTS[a]);

    c = instantiate(&f, fmi2CoSimulation, "long run", 0);
    if (!c) return 1;
    EXPECT_OK(set_value(&f, c, "frictionModel", 3));  /* temperature-dependent efficiency */
    EXPECT_OK(set_value(&f, c, "caseDrive", 1));      /* torque drive */
    EXPECT_OK(set_value(&f, c, "C_th", C_th));
    EXPECT_OK(set_value(&f, c, "T_start", T_start));
    EXPECT_OK(set_value(&f, c, "mu_WC", 0.002));
    EXPECT_OK(set_value(&f, c, "mu_SC", 0.01));
    EXPECT_OK(f.api.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    EXPECT_OK(f.api.EnterInitializationMode(c));
    EXPECT_OK(f.api.ExitInitializationMode(c));
    EXPECT_OK(f.api.GetReal(c, vo, N_OUT, y));
    E_kin0 = y[O_E_KIN];

    t0 = now();
    for (k = 1; k <= steps; k++) {
        /* inputs from the previous outputs (zero-order hold over the step) */
        u[I_TAU_CASE] = 15.0 + 30.0 * sin(0.05 * t) + 8.0 * sin(0.31 * t);
        u[I_TAU_LEFT] = -c_left * y[O_W_L];
        u[I_TAU_RIGHT] = -c_right * y[O_W_R];
        u[I_Q_FLOW] = -G_cool * (y[O_T] - T_AMBIENT);
        if (f.api.SetReal(c, vi, N_IN, u) != fmi2OK
            || f.api.DoStep(c, t, h, fmi2True) != fmi2OK) {
            failed_steps++;
            fprintf(stderr, "longrun: step %ld at t = %.17g failed\n", k, t);
            break;
        }
        t = (double)k * h;
        if (f.api.GetReal(c, vo, N_OUT, y) != fmi2OK) {
            failed_steps++;
            break;
        }
        if (y[O_T] < T_min) T_min = y[O_T];
        if (y[O_T] > T_max) T_max = y[O_T];
        if (fabs(y[O_W_L] - y[O_W_R]) > w_d_max) w_d_max = fabs(y[O_W_L] - y[O_W_R]);
        if (k % (steps / checkpoints > 0 ? steps / checkpoints : 1) == 0 || k == steps) {
            const double lhs_th = C_th * (y[O_T] - T_start), rhs_th = y[O_E_LOSS] + y[O_E_HEAT];
            const double scale_th = fabs(y[O_E_LOSS]) + fabs(y[O_E_HEAT]);
            const double dE_kin = y[O_E_KIN] - E_kin0;
            const double scale_mech = fabs(y[O_W_IN]) + fabs(dE_kin) + fabs(y[O_E_LOSS]);
            const double d_th = scale_th > 0.0 ? fabs(lhs_th - rhs_th) / scale_th : 0.0;
            const double d_mech = scale_mech > 0.0
                                      ? fabs(y[O_W_IN] - dE_kin - y[O_E_LOSS]) / scale_mech : 0.0;
            if (k >= steps / 10) {   /* once the energies dwarf the resolution of T */
                if (!(d_th <= drift_th)) drift_th = d_th;      /* NaN propagates */
                if (!(d_mech <= drift_mech)) drift_mech = d_mech;
            }
        }
    }
    wall = now() - t0;
    {
        const double dE_kin = y[O_E_KIN] - E_kin0;
        drift_th_final = fabs(C_th * (y[O_T] - T_start) - y[O_E_LOSS] - y[O_E_HEAT])
                         / (fabs(y[O_E_LOSS]) + fabs(y[O_E_HEAT]));
        drift_mech_final = fabs(y[O_W_IN] - dE_kin - y[O_E_LOSS])
                           / (fabs(y[O_W_IN]) + fabs(dE_kin) + fabs(y[O_E_LOSS]));
    }
    EXPECT_OK(f.api.Terminate(c));
    f.api.FreeInstance(c);
    fmu_close(&f);

    ok = failed_steps == 0 && drift_th < max_drift && drift_mech < max_drift
         && atomic_load(&du_failures) == 0 && atomic_load(&du_live_blocks) == 0
         && y[O_E_LOSS] > 0.0;
    printf("{\"steps\": %ld, \"h\": %g, \"t_end\": %.17g, \"wall_s\": %.3f, "
           "\"us_per_step\": %.3f, \"failed_steps\": %ld,\n"
           " \"E_loss\": %.17g, \"E_heat\": %.17g, \"W_in\": %.17g, \"E_kin\": %.17g,\n"
           " \"T_final\": %.17g, \"T_min\": %.17g, \"T_max\": %.17g, \"max_abs_w_L_minus_w_R\": %.6g,\n"
           " \"drift_thermal_max\": %.6g, \"drift_mechanical_max\": %.6g,\n"
           " \"drift_thermal_final\": %.6g, \"drift_mechanical_final\": %.6g,\n"
           " \"max_drift\": %g, \"ok\": %s}\n",
           steps, h, t, wall, 1e6 * wall / (double)steps, failed_steps, y[O_E_LOSS],
           y[O_E_HEAT], y[O_W_IN], y[O_E_KIN], y[O_T], T_min, T_max, w_d_max, drift_th,
           drift_mech, drift_th_final, drift_mech_final, max_drift, ok ? "true" : "false");
    return ok ? 0 : 1;
}
