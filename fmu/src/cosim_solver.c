/*
 * Co-simulation integrator: Dormand-Prince 5(4) for non-stiff motion, SDIRK4 for stiff
 * motion, both with error and step size control, and state events (cosim_solver.h).
 *
 * The model is autonomous over a communication step (inputs held constant), so stage
 * times are not needed; time is bookkeeping only.
 */
#include <float.h>
#include <math.h>
#include <string.h>

#include "model.h"
#include "cosim_solver.h"

/* ------------------------------------------------------------------ Dormand-Prince 5(4) */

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

/* ------------------------------------------------------------------ SDIRK4 */

/* Hairer & Wanner, Solving ODEs II, Table IV.6.5 (gamma = 1/4). The last row is the
 * solution (stiffly accurate); sdirk_e is it minus the embedded order-3 weights. */
#define SDIRK_GAMMA 0.25
static const double sdirk_a[5][4] = {
    { 0.0, 0.0, 0.0, 0.0 },
    { 1.0 / 2.0, 0.0, 0.0, 0.0 },
    { 17.0 / 50.0, -1.0 / 25.0, 0.0, 0.0 },
    { 371.0 / 1360.0, -137.0 / 2720.0, 15.0 / 544.0, 0.0 },
    { 25.0 / 24.0, -49.0 / 48.0, 125.0 / 16.0, -85.0 / 12.0 }
};
static const double sdirk_e[5] = {
    25.0 / 24.0 - 59.0 / 48.0, -49.0 / 48.0 + 17.0 / 96.0, 125.0 / 16.0 - 225.0 / 32.0, 0.0,
    0.25
};

/* ------------------------------------------------------------------ control */

#define COSIM_SAFETY      0.9
#define COSIM_ALPHA       0.17    /* Dormand-Prince PI controller: 1/5 - 0.75*beta */
#define COSIM_BETA        0.04
#define COSIM_FAC_MIN     0.2
#define COSIM_FAC_MAX     10.0
#define COSIM_FAC_FAIL    0.25    /* after a failed or non-finite stage */
#define COSIM_ERR_FLOOR   1.0e-4
#define COSIM_STIFF_HL    3.25    /* h*|lambda| beyond which Dormand-Prince is held by stability */
#ifndef COSIM_STIFF_STEPS
#define COSIM_STIFF_STEPS 15
#endif
#define COSIM_CALM_STEPS  6       /* non-stiff explicit steps in a row that clear the count */
#define COSIM_CALM_BASE   100     /* the stiff count and the calm run share one int */
#define COSIM_EASY_HJ     2.0     /* h*|J| below which the explicit method would do */
#define COSIM_EASY_STEPS  20
#define COSIM_NEWTON_MAX  10
#define COSIM_EVENT_RTOL  1.0e-12
#define COSIM_TINY_SPAN   (16.0 * DBL_EPSILON)  /* relative to max(1, |t|): the Euler step */

enum { STEP_OK = 0, STEP_MODEL_FAILED = 1, STEP_NOT_FINITE = 2, STEP_NO_CONVERGENCE = 3 };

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

/* dy = f(y): set the states, evaluate the model, read the derivatives. A trial stage may
 * start the model's inner solve from the previous one; an accepted point (cold) may not,
 * so the state a step ends in, and the next step, depend on the states and inputs only. */
enum { EVAL_TRIAL = 0, EVAL_COLD = 1 };

/* model_evaluate at the states m holds, counted in the work statistics. */
static int cosim_evaluate(ModelEnv *env, ModelData *m, CosimWork *w)
{
    w->n_evaluations++;
    return model_evaluate(env, m);
}

static int cosim_eval(ModelEnv *env, ModelData *m, CosimWork *w, const double y[], double dy[],
                      int cold)
{
    /* finite derivatives can still carry a state past DBL_MAX */
    if (!cosim_all_finite(y, NX, NULL)) return STEP_NOT_FINITE;
    model_set_states(m, y);
    w->n_evaluations++;
    if ((cold ? model_evaluate(env, m) : model_evaluate_trial(env, m)) != 0) return STEP_MODEL_FAILED;
    model_get_derivatives(m, dy);
    return cosim_all_finite(dy, NX, NULL) ? STEP_OK : STEP_NOT_FINITE;
}

static double cosim_scale(const CosimWork *w, int i, double a, double b)
{
    return w->atol * w->nominal[i] + w->rtol * fmax(fabs(a), fabs(b));
}

/* Max-norm of v scaled by the tolerances at y0 and y1; NaN if not computable. */
static double cosim_norm(const CosimWork *w, const double v[])
{
    double norm = 0.0;
    int i;
    for (i = 0; i < NX; i++) {
        const double r = fabs(v[i]) / cosim_scale(w, i, w->y0[i], w->y1[i]);
        if (!(r <= norm)) norm = r;   /* also propagates NaN */
    }
    return norm;
}

/* One Dormand-Prince step of size h from y0 (derivative k[0]); on STEP_OK y1 holds the
 * solution, k[6] = f(y1), m is evaluated at y1 and *err is the scaled error estimate. */
static int dp5_step(ModelEnv *env, ModelData *m, double h, CosimWork *w, double *err)
{
    double e[NX];
    int s, j, i, r;
    for (s = 1; s < 7; s++) {
        double *y = (s == 6) ? w->y1 : w->ys;
        for (i = 0; i < NX; i++) {
            double acc = 0.0;
            for (j = 0; j < s; j++) acc += cosim_a[s][j] * w->k[j][i];
            y[i] = w->y0[i] + h * acc;
        }
        r = cosim_eval(env, m, w, y, w->k[s], s == 6 ? EVAL_COLD : EVAL_TRIAL);
        if (r != STEP_OK) return r;
    }
    for (i = 0; i < NX; i++) {
        double acc = 0.0;
        for (j = 0; j < 7; j++) acc += cosim_e[j] * w->k[j][i];
        e[i] = h * acc;
    }
    *err = cosim_norm(w, e);
    return STEP_OK;
}

/* h*|lambda| of the step just taken, from its last two stages (Hairer's test): ys holds
 * the stage-6 point, k[5] its derivative. */
static double dp5_stiffness(double h, const CosimWork *w)
{
    double num = 0.0, den = 0.0;
    int i;
    for (i = 0; i < NX; i++) {
        const double dk = w->k[6][i] - w->k[5][i], dy = w->y1[i] - w->ys[i];
        const double s = cosim_scale(w, i, w->y0[i], w->y1[i]);
        num += (dk / s) * (dk / s);
        den += (dy / s) * (dy / s);
    }
    return den > 0.0 ? h * sqrt(num / den) : 0.0;
}

/* Forward-difference Jacobian of f at y0 (f(y0) = k[0]). */
static int cosim_jacobian(ModelEnv *env, ModelData *m, CosimWork *w)
{
    double y[NX], f[NX];
    int i, j, r;
    memcpy(y, w->y0, sizeof(y));
    for (j = 0; j < NX; j++) {
        double delta = sqrt(DBL_EPSILON) * fmax(fabs(w->y0[j]), w->nominal[j]);
        y[j] = w->y0[j] + delta;
        r = cosim_eval(env, m, w, y, f, EVAL_TRIAL);
        if (r != STEP_OK) {               /* the other side may be inside the domain */
            delta = -delta;
            y[j] = w->y0[j] + delta;
            r = cosim_eval(env, m, w, y, f, EVAL_TRIAL);
            if (r != STEP_OK) return r;
        }
        delta = y[j] - w->y0[j];          /* the increment actually represented */
        for (i = 0; i < NX; i++) w->jac[i][j] = (f[i] - w->k[0][i]) / delta;
        y[j] = w->y0[j];
    }
    return STEP_OK;
}

/* Factor I - c*J with partial pivoting; 1 if singular. */
static int cosim_factor(CosimWork *w, double c)
{
    int i, j, k;
    for (i = 0; i < NX; i++) {
        for (j = 0; j < NX; j++) w->lu[i][j] = (i == j ? 1.0 : 0.0) - c * w->jac[i][j];
    }
    for (k = 0; k < NX; k++) {
        int p = k;
        for (i = k + 1; i < NX; i++) {
            if (fabs(w->lu[i][k]) > fabs(w->lu[p][k])) p = i;
        }
        w->piv[k] = p;
        if (!(fabs(w->lu[p][k]) > 0.0) || !isfinite(w->lu[p][k])) return 1;
        if (p != k) {
            for (j = 0; j < NX; j++) {
                const double t = w->lu[k][j];
                w->lu[k][j] = w->lu[p][j];
                w->lu[p][j] = t;
            }
        }
        for (i = k + 1; i < NX; i++) {
            const double l = w->lu[i][k] / w->lu[k][k];
            w->lu[i][k] = l;
            for (j = k + 1; j < NX; j++) w->lu[i][j] -= l * w->lu[k][j];
        }
    }
    return 0;
}

static void cosim_solve(const CosimWork *w, double b[])
{
    int i, j;
    for (i = 0; i < NX; i++) {
        const int p = w->piv[i];
        if (p != i) {
            const double t = b[i];
            b[i] = b[p];
            b[p] = t;
        }
        for (j = 0; j < i; j++) b[i] -= w->lu[i][j] * b[j];
    }
    for (i = NX - 1; i >= 0; i--) {
        for (j = i + 1; j < NX; j++) b[i] -= w->lu[i][j] * b[j];
        b[i] /= w->lu[i][i];
    }
}

/* One SDIRK4 step of size h from y0, with the Jacobian in w->jac. Same results as
 * dp5_step. Newton on each stage with the factored I - h*gamma*J; the stage derivative is
 * taken from the converged stage value, which keeps stiff components exact. *slow is set
 * when Newton contracted slowly (rate > 0.2): the Jacobian is then renewed. */
static int sdirk_step(ModelEnv *env, ModelData *m, double h, CosimWork *w, double *err,
                      int *slow)
{
    /* Newton is converged well below the tolerance (as in Hairer's RADAU5) */
    const double newton_tol = fmax(10.0 * DBL_EPSILON / w->rtol, fmin(0.03, sqrt(w->rtol)));
    const double hg = h * SDIRK_GAMMA;
    double base[NX], y[NX], f[NX], dy[NX], e[NX];
    int s, j, i, it, r;

    if (cosim_factor(w, hg) != 0) return STEP_NO_CONVERGENCE;
    for (s = 0; s < 5; s++) {
        const double *guess = (s == 0) ? w->k[0] : w->stage[s - 1];
        double norm_prev = 0.0;
        int converged = 0;
        for (i = 0; i < NX; i++) {
            double acc = 0.0;
            for (j = 0; j < s; j++) acc += sdirk_a[s][j] * w->stage[j][i];
            base[i] = w->y0[i] + h * acc;
            y[i] = base[i] + hg * guess[i];
        }
        for (it = 0; it < COSIM_NEWTON_MAX && !converged; it++) {
            double norm = 0.0;
            r = cosim_eval(env, m, w, y, f, EVAL_TRIAL);
            if (r != STEP_OK) return r;
            for (i = 0; i < NX; i++) dy[i] = base[i] + hg * f[i] - y[i];
            cosim_solve(w, dy);
            for (i = 0; i < NX; i++) {
                const double q = fabs(dy[i]) / cosim_scale(w, i, w->y0[i], y[i]);
                y[i] += dy[i];
                if (!(q <= norm)) norm = q;
            }
            if (!isfinite(norm)) return STEP_NOT_FINITE;
            if (it > 0) {
                const double rate = norm / norm_prev;
                if (rate > 0.2) *slow = 1;
                if (rate >= 0.9) return STEP_NO_CONVERGENCE;
                converged = rate / (1.0 - rate) * norm <= newton_tol;
            } else {
                converged = norm <= newton_tol * 1e-3;
            }
            norm_prev = norm;
        }
        if (!converged) return STEP_NO_CONVERGENCE;
        for (i = 0; i < NX; i++) w->stage[s][i] = (y[i] - base[i]) / hg;
    }
    memcpy(w->y1, y, sizeof(y));
    r = cosim_eval(env, m, w, w->y1, w->k[6], EVAL_COLD);
    if (r != STEP_OK) return r;
    /* the embedded estimate, filtered by (I - h*gamma*J)^-1 so that stiff components do
     * not inflate it (Shampine) */
    for (i = 0; i < NX; i++) {
        double acc = 0.0;
        for (j = 0; j < 5; j++) acc += sdirk_e[j] * w->stage[j][i];
        e[i] = h * acc;
    }
    cosim_solve(w, e);
    *err = cosim_norm(w, e);
    return STEP_OK;
}

static double cosim_jacobian_norm(const CosimWork *w)
{
    double norm = 0.0;
    int i, j;
    for (i = 0; i < NX; i++) {
        double row = 0.0;
        for (j = 0; j < NX; j++) row += fabs(w->jac[i][j]);
        norm = fmax(norm, row);
    }
    return norm;
}

/* ------------------------------------------------------------------ events */

/* FMI 2.0 domains of an indicator: z > 0 and z <= 0. */
static int cosim_domain_changed(const double z0[], const double z1[])
{
    int i;
    for (i = 0; i < NZ; i++) {
        if ((z0[i] > 0.0) != (z1[i] > 0.0)) return 1;
    }
    return 0;
}

static int cosim_step(ModelEnv *env, ModelData *m, int implicit, double h, CosimWork *w,
                      double *err, int *slow)
{
    return implicit ? sdirk_step(env, m, h, w, err, slow) : dp5_step(env, m, h, w, err);
}

/* An indicator changed its domain within the accepted step of size h: find the earliest
 * point where one did, by bisection on the step size (each trial a fresh step from y0, so
 * the result depends on y0 and h only). On return y1 and m are at that point, just past
 * the change; *h holds the step to it. */
static int cosim_locate(ModelEnv *env, ModelData *m, int implicit, double t, double *h,
                        CosimWork *w)
{
    const double tol = COSIM_EVENT_RTOL * fmax(1.0, fabs(t) + *h);
    double lo = 0.0, hi = *h, err;
    int r, at_hi = 1, slow = 0;
    while (hi - lo > tol) {
        const double mid = 0.5 * (lo + hi);
        r = cosim_step(env, m, implicit, mid, w, &err, &slow);
        if (r != STEP_OK) break;
        model_event_indicators(m, w->z1);
        if (cosim_domain_changed(w->z0, w->z1)) {
            hi = mid, at_hi = 1;
        } else {
            lo = mid, at_hi = 0;
        }
    }
    if (!at_hi) {
        r = cosim_step(env, m, implicit, hi, w, &err, &slow);
        if (r != STEP_OK) return r;
        model_event_indicators(m, w->z1);
    }
    *h = hi;
    return STEP_OK;
}

/* ------------------------------------------------------------------ the real-time method */

/* Alexander's SDIRK2: two stages, order 2, L-stable and stiffly accurate (the second stage
 * is the solution). Each stage is solved by Newton's method with the exact Jacobian, at
 * most COSIM_FIXED_NEWTON updates: it evaluates the derivatives at the end of the step, so
 * it takes a stiff band of the mesh law (a start from rest at a small p_th) in one step,
 * where a linearly implicit method would stay inside the band. */
#define SDIRK2_GAMMA (1.0 - 0.70710678118654752440)

/* The exact Jacobian of the derivatives with respect to the states at the point m is
 * evaluated at (NX directional derivatives, inputs held), factored as I - c*J. */
static int cosim_exact_jacobian(ModelEnv *env, const ModelData *m, CosimWork *w, double c)
{
    double unit[NX], column[NX];
    int i, j;
    for (j = 0; j < NX; j++) {
        for (i = 0; i < NX; i++) unit[i] = (i == j) ? 1.0 : 0.0;
        memset(&w->seed, 0, sizeof(w->seed));
        model_set_states(&w->seed, unit);
        w->n_tangents++;
        if (model_tangent(env, m, &w->seed) != 0) return STEP_MODEL_FAILED;
        model_get_derivatives(&w->seed, column);
        for (i = 0; i < NX; i++) w->jac[i][j] = column[i];
    }
    if (!cosim_all_finite(&w->jac[0][0], NX * NX, NULL)) return STEP_NOT_FINITE;
    return cosim_factor(w, c) == 0 ? STEP_OK : STEP_NOT_FINITE;
}

/* One implicit stage Y = base + c*f(Y) from the guess in y; on return y holds Y and f the
 * stage derivative (Y - base)/c. The first update uses the Jacobian factors w holds (of the
 * step start, or those the previous stage ended with); each further one renews them. */
static int cosim_fixed_stage(ModelEnv *env, ModelData *m, CosimWork *w, const double base[],
                             double c, double y[], double f[])
{
    double r[NX];
    int it, i, status, fresh = 1;
    for (it = 0;; it++) {
        double norm = 0.0;
        status = cosim_eval(env, m, w, y, f, EVAL_TRIAL);
        if (status != STEP_OK) return status;
        for (i = 0; i < NX; i++) {
            r[i] = base[i] + c * f[i] - y[i];
            norm = fmax(norm, fabs(r[i]) / cosim_scale(w, i, base[i], y[i]));
        }
        if (!isfinite(norm)) return STEP_NOT_FINITE;
        if (norm <= 1.0 || it == COSIM_FIXED_NEWTON) break;
        if (!fresh) {
            status = cosim_exact_jacobian(env, m, w, c);
            if (status != STEP_OK) return status;
        }
        fresh = 0;
        cosim_solve(w, r);
        for (i = 0; i < NX; i++) y[i] += r[i];
    }
    for (i = 0; i < NX; i++) f[i] = (y[i] - base[i]) / c;
    return STEP_OK;
}

/* fixed_steps equal SDIRK2 steps over span, from the evaluated point m (states y0,
 * derivatives k[0], indicators z0). A mode change shows as an indicator domain change over
 * an internal step: the modes are updated at its end, without locating the change. */
static CosimResult cosim_fixed(ModelEnv *env, ModelData *m, double t0, double span,
                               int fixed_steps, CosimWork *w, CosimReport *report,
                               int *consistent)
{
    const double h = span / fixed_steps, c = SDIRK2_GAMMA * h;
    int n, i, r = STEP_OK;
    report->h_last = h;
    for (n = 0; n < fixed_steps; n++) {
        double base[NX], f1[NX], f2[NX];
        r = cosim_exact_jacobian(env, m, w, c);
        if (r != STEP_OK) break;
        /* stage 1 from the explicit guess, stage 2 from stage 1's extrapolation */
        for (i = 0; i < NX; i++) w->ys[i] = w->y0[i] + c * w->k[0][i];
        r = cosim_fixed_stage(env, m, w, w->y0, c, w->ys, f1);
        if (r != STEP_OK) break;
        for (i = 0; i < NX; i++) {
            base[i] = w->y0[i] + (1.0 - SDIRK2_GAMMA) * h * f1[i];
            w->y1[i] = base[i] + c * f1[i];
        }
        r = cosim_fixed_stage(env, m, w, base, c, w->y1, f2);
        if (r != STEP_OK) break;
        r = cosim_eval(env, m, w, w->y1, w->k[6], EVAL_COLD);
        if (r != STEP_OK) break;
        report->n_accepted++;
        report->t_reached = (n + 1 == fixed_steps) ? t0 + span : t0 + (n + 1) * h;
        memcpy(w->y0, w->y1, sizeof(w->y0));
        memcpy(w->k[0], w->k[6], sizeof(w->k[0]));
        if (NZ > 0) {
            model_event_indicators(m, w->z1);
            if (cosim_domain_changed(w->z0, w->z1)) {
                const int changed = model_event_update(env, m);
                report->n_events++;
                if (changed < 0) {
                    *consistent = 0;
                    return COSIM_MODEL_FAILED;
                }
                if (changed) {
                    if (cosim_evaluate(env, m, w) != 0) {
                        *consistent = 0;
                        return COSIM_MODEL_FAILED;
                    }
                    model_get_states(m, w->y0);
                    model_get_derivatives(m, w->k[0]);
                }
                model_event_indicators(m, w->z1);
            }
            memcpy(w->z0, w->z1, sizeof(w->z0));
        }
    }
    if (r == STEP_OK) return COSIM_OK;
    /* back to the last completed internal step, evaluated there */
    model_set_states(m, w->y0);
    *consistent = (cosim_evaluate(env, m, w) == 0);
    return r == STEP_MODEL_FAILED ? COSIM_MODEL_FAILED : COSIM_DIVERGED;
}

/* ------------------------------------------------------------------ the integrator */

static CosimResult cosim_run(ModelEnv *env, ModelData *m, double t0, double span,
                             const CosimConfig *config, double *h_hint, int *stiff,
                             int *streak_carried, CosimWork *w, CosimReport *report,
                             int *consistent)
{
    /* tau: the time elapsed in this call. The model is autonomous over the step, so the
     * states are integrated in tau, whose resolution is the span's, not the absolute time's:
     * a step far below one ulp of t0 is taken like any other. */
    double tau = 0.0, h, h_asked, err_prev = COSIM_ERR_FLOOR;
    int rejected_before = 0, model_failed_last = 0, have_jacobian = 0, i;
    /* the method and the run of steps that argue for a switch carry over from the last
     * call: a steady stiff motion over short communication steps (fewer internal steps per
     * call than a switch needs) would otherwise stay on the explicit method for ever */
    int implicit = (*stiff != 0), streak = *streak_carried;
    long n_steps = 0;
    CosimResult result = COSIM_OK;

    memset(report, 0, sizeof(*report));
    report->t_reached = t0;
    report->bad_state = -1;
    *consistent = 1;
    /* a closed form, where the model has one (the real-time method keeps its N steps) */
    if (config->fixed_steps == 0 && model_exact_step(env, m, span)) {
        w->n_evaluations++;                  /* its end point, evaluated in closed form */
        report->n_accepted = 1;
        report->t_reached = t0 + span;
        report->h_last = span;
        return COSIM_OK;
    }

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
    if (NZ > 0) model_event_indicators(m, w->z0);

    if (NZ == 0 && model_derivatives_state_free(m)) {
        /* constant derivatives over the step: Euler is exact, and m stays evaluated */
        for (i = 0; i < NX; i++) w->y1[i] = w->y0[i] + span * w->k[0][i];
        if (cosim_all_finite(w->y1, NX, &report->bad_state)) {
            model_set_states(m, w->y1);
            report->n_accepted = 1;
            report->t_reached = t0 + span;
            report->h_last = span;
            return COSIM_OK;
        }
        report->bad_state = -1;  /* overflow: let the adaptive steps find how far it gets */
    }

    if (span <= COSIM_TINY_SPAN * fmax(1.0, fabs(t0))) {
        /* below the resolution of the time: one Euler step, exact to round-off (its error,
         * span^2/2*|f'|, is far below an ulp of the states); the step proposal is kept for
         * the steps that follow */
        for (i = 0; i < NX; i++) w->y1[i] = w->y0[i] + span * w->k[0][i];
        if (cosim_eval(env, m, w, w->y1, w->k[6], EVAL_COLD) == STEP_OK) {
            report->n_accepted = 1;
            report->t_reached = t0 + span;
            report->h_last = span;
            if (NZ > 0) {
                model_event_indicators(m, w->z1);
                if (cosim_domain_changed(w->z0, w->z1)) {
                    report->n_events = 1;
                    if (model_event_update(env, m) < 0 || cosim_evaluate(env, m, w) != 0) {
                        *consistent = 0;
                        return COSIM_MODEL_FAILED;
                    }
                }
            }
            return COSIM_OK;
        }
        model_set_states(m, w->y0);    /* overflow: the adaptive steps find how far it gets */
        if (cosim_evaluate(env, m, w) != 0) {
            *consistent = 0;
            return COSIM_MODEL_FAILED;
        }
    }

    if (config->fixed_steps > 0) {
        return cosim_fixed(env, m, t0, span, config->fixed_steps, w, report, consistent);
    }

    h = (isfinite(*h_hint) && *h_hint > 0.0 && *h_hint < span) ? *h_hint : span;

    for (;;) {
        /* below 16 ulps of tau the step cannot advance tau reliably; the second floor
         * bounds the work at the start (tau = 0) */
        double h_min = 16.0 * DBL_EPSILON * tau;
        double err = 0.0, fac;
        int last = 0, step_result, slow = 0;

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
        if (tau + 1.01 * h >= span) {    /* land on the end, stretching by at most 1 % */
            h = span - tau;
            last = 1;
        }
        report->h_last = h;

        if (implicit && !have_jacobian) {
            step_result = cosim_jacobian(env, m, w);
            have_jacobian = (step_result == STEP_OK);
        } else {
            step_result = STEP_OK;
        }
        if (step_result == STEP_OK) step_result = cosim_step(env, m, implicit, h, w, &err, &slow);
        if (slow) have_jacobian = 0;
        if (step_result != STEP_OK) {
            model_failed_last = (step_result == STEP_MODEL_FAILED);
            rejected_before = 1;
            report->n_rejected++;
            h *= COSIM_FAC_FAIL;
            have_jacobian = 0;
            continue;
        }
        model_failed_last = 0;

        if (!(err <= 1.0)) {
            fac = isfinite(err) ? fmax(COSIM_FAC_MIN,
                                       COSIM_SAFETY * pow(err, implicit ? -0.25 : -0.2))
                                : COSIM_FAC_FAIL;
            rejected_before = 1;
            report->n_rejected++;
            h *= fac;
            continue;
        }

        if (NZ > 0) {
            model_event_indicators(m, w->z1);
            if (cosim_domain_changed(w->z0, w->z1)) {
                int changed;
                if (cosim_locate(env, m, implicit, t0 + tau, &h, w) != STEP_OK) {
                    model_failed_last = 1;
                    rejected_before = 1;
                    report->n_rejected++;
                    h *= COSIM_FAC_FAIL;
                    continue;
                }
                tau += h;
                if (tau > span) tau = span;
                report->n_accepted++;
                report->n_events++;
                report->t_reached = t0 + tau;
                changed = model_event_update(env, m);
                if (changed < 0 || cosim_evaluate(env, m, w) != 0) {
                    memcpy(w->y0, w->y1, sizeof(w->y0));
                    result = COSIM_MODEL_FAILED;
                    break;
                }
                model_get_states(m, w->y0);
                model_get_derivatives(m, w->k[0]);
                model_event_indicators(m, w->z0);
                have_jacobian = 0;
                err_prev = COSIM_ERR_FLOOR;
                rejected_before = 0;
                if (span - tau <= 16.0 * DBL_EPSILON * fmax(1.0, fabs(t0 + span))) {
                    *h_hint = h_asked;
                    return COSIM_OK;
                }
                h = fmin(h_asked, span - tau);
                continue;
            }
            memcpy(w->z0, w->z1, sizeof(w->z0));
        }

        /* accepted: m is evaluated at the new point */
        tau = last ? span : tau + h;
        memcpy(w->y0, w->y1, sizeof(w->y0));
        memcpy(w->k[0], w->k[6], sizeof(w->k[0]));
        report->n_accepted++;
        report->t_reached = t0 + tau;

        /* which method for the next step */
        if (!implicit) {
            /* Hairer's test (DOPRI5): the stiff steps need not follow each other; six calm
             * ones in a row clear the count (carried in its tens digit) */
            if (dp5_stiffness(h, w) > COSIM_STIFF_HL) {
                streak = streak % COSIM_CALM_BASE + 1;
            } else {
                streak += COSIM_CALM_BASE;
                if (streak / COSIM_CALM_BASE >= COSIM_CALM_STEPS) streak = 0;
            }
            if (streak % COSIM_CALM_BASE >= COSIM_STIFF_STEPS) implicit = 1, streak = 0, err_prev = COSIM_ERR_FLOOR;
        } else {
            streak = h * cosim_jacobian_norm(w) < COSIM_EASY_HJ ? streak + 1 : 0;
            if (streak >= COSIM_EASY_STEPS) implicit = 0, streak = 0, err_prev = COSIM_ERR_FLOOR;
        }

        if (err == 0.0) {
            fac = COSIM_FAC_MAX;
        } else if (implicit) {
            fac = fmin(5.0, fmax(COSIM_FAC_MIN, COSIM_SAFETY * pow(err, -0.25)));
        } else {
            fac = COSIM_SAFETY * pow(err, -COSIM_ALPHA) * pow(err_prev, COSIM_BETA);
            if (fac < COSIM_FAC_MIN) fac = COSIM_FAC_MIN;
            if (fac > COSIM_FAC_MAX) fac = COSIM_FAC_MAX;
        }
        if (rejected_before && fac > 1.0) fac = 1.0;
        err_prev = fmax(err, COSIM_ERR_FLOOR);
        rejected_before = 0;

        if (last) {
            /* a step cut short to land on the end says little about the next one */
            *h_hint = fmax(h * fac, h_asked);
            *stiff = implicit;
            *streak_carried = streak;
            return COSIM_OK;
        }
        h *= fac;
    }

    /* failure: go back to the last accepted point and make m consistent there */
    *h_hint = 0.0;
    *stiff = implicit;
    *streak_carried = 0;
    model_set_states(m, w->y0);
    *consistent = (cosim_evaluate(env, m, w) == 0);
    return result;
}

CosimResult cosim_integrate(ModelEnv *env, ModelData *m, double t0, double span,
                            const CosimConfig *config, double *h_hint, int *stiff, int *streak,
                            CosimWork *w, CosimReport *report, int *consistent)
{
    CosimResult result;
    w->rtol = w->atol = config->tolerance;
    w->n_evaluations = 0;
    w->n_tangents = 0;
    result = cosim_run(env, m, t0, span, config, h_hint, stiff, streak, w, report, consistent);
    report->n_evaluations = w->n_evaluations;
    report->n_tangents = w->n_tangents;
    return result;
}
