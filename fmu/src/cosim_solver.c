/*
 * Co-simulation integrator: Dormand-Prince 5(4) with error and step size control.
 *
 * The 5th-order solution is propagated (local extrapolation); the embedded 4th-order one
 * only estimates the error. The method is exact for solutions that are polynomials of
 * degree <= 4 in time (constant acceleration, constant power), because then both
 * solutions are exact and the error estimate is pure round-off, so the first trial step
 * (the whole communication interval) is accepted. Stiffer problems are kept stable by the
 * error control shrinking the step.
 *
 * The model is autonomous over a communication step (inputs held constant), so stage
 * times are not needed; time is bookkeeping only.
 */
#include <float.h>
#include <math.h>
#include <string.h>

#include "model.h"
#include "cosim_solver.h"

/* Butcher tableau: row s gives the weights of k[0..s-1] for stage s; row 6 is also the
 * 5th-order solution, so k[6] is the derivative at the new point (first same as last). */
static const double cosim_a[7][6] = {
    { 0.0, 0.0, 0.0, 0.0, 0.0, 0.0 },
    { 1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0 },
    { 3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0 },
    { 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0 },
    { 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0 },
    { 9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0 },
    { 35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0 }
};

/* Difference of the 5th- and 4th-order weights, over k[0..6]. */
static const double cosim_e[7] = {
    71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0,
    -1.0 / 40.0
};

/* Step size controller (a PI controller on the error norm). */
#define COSIM_SAFETY     0.9
#define COSIM_ALPHA      0.17    /* 1/5 - 0.75*beta */
#define COSIM_BETA       0.04
#define COSIM_FAC_MIN    0.2
#define COSIM_FAC_MAX    10.0
#define COSIM_FAC_FAIL   0.25    /* after a failed or non-finite stage */
#define COSIM_ERR_FLOOR  1.0e-4

static int cosim_all_finite(const double v[], int n, int *bad)
{
    int i;
    for (i = 0; i < n; i++) {
        if (!isfinite(v[i])) {
            if (bad) *bad = i;
            return 0;
        }
    }
    return 1;
}

/* Evaluate the stages 1..6 of a step of size h from w->y0, w->k[0].
 * Returns 0 on success, 1 if the model failed, 2 if a state or derivative was not finite. */
static int cosim_stages(ModelEnv *env, ModelData *m, double h, CosimWork *w)
{
    int s, j, i;
    for (s = 1; s < 7; s++) {
        double *y = (s == 6) ? w->y1 : w->ys;
        for (i = 0; i < NX; i++) {
            double acc = 0.0;
            for (j = 0; j < s; j++) acc += cosim_a[s][j] * w->k[j][i];
            y[i] = w->y0[i] + h * acc;
        }
        /* finite derivatives can still carry a state past DBL_MAX */
        if (!cosim_all_finite(y, NX, NULL)) return 2;
        model_set_states(m, y);
        if (model_evaluate(env, m) != 0) return 1;
        model_get_derivatives(m, w->k[s]);
        if (!cosim_all_finite(w->k[s], NX, NULL)) return 2;
    }
    return 0;
}

/* Max-norm of the error estimate, scaled by the tolerances; NaN if not computable. */
static double cosim_error_norm(double h, const CosimWork *w)
{
    double err = 0.0;
    int i, j;
    for (i = 0; i < NX; i++) {
        double e = 0.0, scale, r;
        for (j = 0; j < 7; j++) e += cosim_e[j] * w->k[j][i];
        e *= h;
        scale = COSIM_ATOL * w->nominal[i]
              + COSIM_RTOL * fmax(fabs(w->y0[i]), fabs(w->y1[i]));
        r = fabs(e) / scale;
        if (!(r <= err)) err = r;   /* also propagates NaN */
    }
    return err;
}

CosimResult cosim_integrate(ModelEnv *env, ModelData *m, double t0, double t_end,
                            double *h_hint, CosimWork *w, CosimReport *report,
                            int *consistent)
{
    const double span = t_end - t0;
    double t = t0, h, h_asked, err_prev = COSIM_ERR_FLOOR;
    int rejected_before = 0, model_failed_last = 0, i;
    long n_steps = 0;
    CosimResult result = COSIM_OK;

    memset(report, 0, sizeof(*report));
    report->t_reached = t0;
    report->bad_state = -1;
    *consistent = 1;

    model_get_states(m, w->y0);
    model_get_derivatives(m, w->k[0]);
    if (!cosim_all_finite(w->k[0], NX, &report->bad_state)) {
        *h_hint = 0.0;
        return COSIM_NOT_FINITE;
    }
    model_get_nominals(m, w->nominal);
    for (i = 0; i < NX; i++) {
        double n = fabs(w->nominal[i]);
        w->nominal[i] = (isfinite(n) && n > 0.0) ? n : 1.0;
    }

    if (model_derivatives_state_free(m)) {
        /* constant derivatives over the step: Euler is exact, and m stays evaluated */
        for (i = 0; i < NX; i++) w->y1[i] = w->y0[i] + span * w->k[0][i];
        if (cosim_all_finite(w->y1, NX, &report->bad_state)) {
            model_set_states(m, w->y1);
            report->n_accepted = 1;
            report->t_reached = t_end;
            report->h_last = span;
            return COSIM_OK;
        }
        report->bad_state = -1;  /* overflow: let the adaptive steps find how far it gets */
    }

    h = (isfinite(*h_hint) && *h_hint > 0.0 && *h_hint < span) ? *h_hint : span;

    for (;;) {
        /* below 16 ulps of t the step cannot advance time reliably; the second floor
         * bounds the work on a communication step that starts at t = 0 */
        double h_min = 16.0 * DBL_EPSILON * fabs(t);
        double err, fac;
        int last = 0, stage_result;

        if (h_min < 1.0e-15 * span) h_min = 1.0e-15 * span;
        if (!(h >= h_min)) {
            result = model_failed_last ? COSIM_MODEL_FAILED : COSIM_STEP_UNDERFLOW;
            break;
        }
        if (n_steps >= COSIM_MAX_STEPS) {
            result = COSIM_TOO_MANY_STEPS;
            break;
        }
        n_steps++;

        h_asked = h;
        if (t + 1.01 * h >= t_end) {    /* land on t_end, stretching by at most 1 % */
            h = t_end - t;
            last = 1;
        }
        report->h_last = h;

        stage_result = cosim_stages(env, m, h, w);
        if (stage_result != 0) {
            model_failed_last = (stage_result == 1);
            rejected_before = 1;
            report->n_rejected++;
            h *= COSIM_FAC_FAIL;
            continue;
        }
        model_failed_last = 0;

        err = cosim_error_norm(h, w);
        if (!(err <= 1.0)) {
            fac = isfinite(err) ? fmax(COSIM_FAC_MIN, COSIM_SAFETY * pow(err, -0.2))
                                : COSIM_FAC_FAIL;
            rejected_before = 1;
            report->n_rejected++;
            h *= fac;
            continue;
        }

        /* accepted: the stage-6 evaluation of m is the one at the new point */
        t = last ? t_end : t + h;
        memcpy(w->y0, w->y1, sizeof(w->y0));
        memcpy(w->k[0], w->k[6], sizeof(w->k[0]));
        report->n_accepted++;
        report->t_reached = t;

        if (err == 0.0) {
            fac = COSIM_FAC_MAX;
        } else {
            fac = COSIM_SAFETY * pow(err, -COSIM_ALPHA) * pow(err_prev, COSIM_BETA);
            if (fac < COSIM_FAC_MIN) fac = COSIM_FAC_MIN;
            if (fac > COSIM_FAC_MAX) fac = COSIM_FAC_MAX;
        }
        if (rejected_before && fac > 1.0) fac = 1.0;
        err_prev = fmax(err, COSIM_ERR_FLOOR);
        rejected_before = 0;

        if (last) {
            /* a step cut short to land on t_end says little about the next one */
            *h_hint = fmax(h * fac, h_asked);
            return COSIM_OK;
        }
        h *= fac;
    }

    /* failure: go back to the last accepted point and make m consistent there */
    *h_hint = 0.0;
    model_set_states(m, w->y0);
    *consistent = (model_evaluate(env, m) == 0);
    return result;
}
