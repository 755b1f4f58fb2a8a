/* The sun-planet worm gear of physics.md: efficiencies, the smooth mesh law, validation. */
#include <math.h>
#include "wormgear_physics.h"

#define WG_HALF_PI 1.5707963267948966

int wg_thermal(const WgParameters *g)
{
    return g->frictionModel == FrictionModel_TemperatureDependentEfficiency;
}

double wg_signed_ratio(const WgParameters *g)
{
    return g->threadType == ThreadType_LeftHand ? -g->ratio : g->ratio;
}

void wg_geometry_efficiencies(double alpha, double lambda, double k,
                              double *eta_WG, double *eta_GW)
{
    const double c = cos(alpha), t = tan(lambda);
    *eta_WG = (c - k * t) / (c + k / t);
    *eta_GW = (c - k / t) / (c + k * t);
}

double wg_interpolate_held(const double *x, const double *y, int n, double xq)
{
    int i;
    if (xq <= x[0]) return y[0];
    if (xq >= x[n - 1]) return y[n - 1];
    for (i = 1; i < n - 1 && xq > x[i]; i++) {
    }
    return y[i - 1] + (y[i] - y[i - 1]) * (xq - x[i - 1]) / (x[i] - x[i - 1]);
}

/* d/dxq of wg_interpolate_held: the slope of the segment it interpolates on (the left one
 * at a breakpoint, as the interpolation chooses), zero where it holds an end value. */
double wg_interpolate_held_slope(const double *x, const double *y, int n, double xq)
{
    int i;
    if (xq <= x[0] || xq >= x[n - 1]) return 0.0;
    for (i = 1; i < n - 1 && xq > x[i]; i++) {
    }
    return (y[i] - y[i - 1]) / (x[i] - x[i - 1]);
}

WgMesh wg_mesh(const WgParameters *g, double T)
{
    WgMesh mesh;
    mesh.R_WG = wg_signed_ratio(g);
    /* Without meshing losses f = 1 for any p_th > 0; p_th is then not validated (not in
     * effect), so a placeholder keeps tanh(4*p/p_th) from becoming 0/0 at p = 0. */
    mesh.p_th = g->frictionModel == FrictionModel_NoMeshingLosses ? 1.0 : g->p_th;
    mesh.mu_WC = g->mu_WC;
    mesh.mu_SC = g->mu_SC;
    mesh.eta_WG = 1.0;
    mesh.eta_GW = 1.0;
    if (g->frictionModel == FrictionModel_ConstantEfficiency) {
        if (g->frictionParameterization == FrictionParameterization_FrictionCoefficientAndGeometry) {
            wg_geometry_efficiencies(g->alpha, g->lambda, g->k, &mesh.eta_WG, &mesh.eta_GW);
        } else {
            mesh.eta_WG = g->eta_WG;
            mesh.eta_GW = g->eta_GW;
        }
    } else if (wg_thermal(g)) {
        mesh.eta_WG = wg_interpolate_held(g->T_table, g->eta_WG_table, g->nTable, T);
        mesh.eta_GW = wg_interpolate_held(g->T_table, g->eta_GW_table, g->nTable, T);
    }
    return mesh;
}

/* Only the temperature moves the mesh: the efficiencies of the thermal model follow it. */
WgMesh wg_mesh_tangent(const WgParameters *g, double T, double dT)
{
    WgMesh dmesh = { 0.0, 0.0, 0.0, 0.0, 0.0, 0.0 };
    if (wg_thermal(g) && dT != 0.0) {
        dmesh.eta_WG = dT * wg_interpolate_held_slope(g->T_table, g->eta_WG_table, g->nTable, T);
        dmesh.eta_GW = dT * wg_interpolate_held_slope(g->T_table, g->eta_GW_table, g->nTable, T);
    }
    return dmesh;
}

/* f = 1 + ((A + B)*h + (A - B)*h^2)/2, h = tanh(4*p/p_th): f(0) = 1, f(+inf) = 1/eta_WG,
 * f(-inf) = eta_GW, and p*(f - 1) >= 0 for every p. */
double wg_mesh_factor(const WgMesh *mesh, double p, double *df_dp)
{
    const double A = 1.0 / mesh->eta_WG - 1.0, B = 1.0 - mesh->eta_GW;
    const double h = tanh(4.0 * p / mesh->p_th);
    if (df_dp) {
        *df_dp = 0.5 * ((A + B) + 2.0 * (A - B) * h) * (4.0 / mesh->p_th) * (1.0 - h * h);
    }
    return 1.0 + 0.5 * ((A + B) * h + (A - B) * h * h);
}

/* df along (dp, and the efficiencies' tangents in dmesh) */
double wg_mesh_factor_tangent(const WgMesh *mesh, const WgMesh *dmesh, double p, double dp)
{
    const double A = 1.0 / mesh->eta_WG - 1.0, B = 1.0 - mesh->eta_GW;
    const double dA = -dmesh->eta_WG / (mesh->eta_WG * mesh->eta_WG), dB = -dmesh->eta_GW;
    const double h = tanh(4.0 * p / mesh->p_th);
    const double dh = (1.0 - h * h) * 4.0 * dp / mesh->p_th;
    return 0.5 * ((dA + dB) * h + (dA - dB) * h * h) + 0.5 * ((A + B) + 2.0 * (A - B) * h) * dh;
}

/* tanh(u) rounds to +-1 from |u| = 19.06 on */
#define WG_SATURATED_U 20.0

int wg_mesh_same_limit(const WgMesh *mesh, double p_ref, double p)
{
    const double A = 1.0 / mesh->eta_WG - 1.0, B = 1.0 - mesh->eta_GW;
    const double u_ref = 4.0 * p_ref / mesh->p_th, u = 4.0 * p / mesh->p_th;
    if (A == 0.0 && B == 0.0) return 1;
    return (u_ref >= WG_SATURATED_U && u >= WG_SATURATED_U)
        || (u_ref <= -WG_SATURATED_U && u <= -WG_SATURATED_U);
}

void wg_linear_ode_integrals(double z, double *phi1, double *phi2, double *psi)
{
    if (fabs(z) < 1.0) {
        /* phi1 = sum z^k/(k+1)!, phi2 = sum z^k/(k+2)!, psi = sum (2^(k+2) - 2) z^k/(k+3)!:
         * below round-off within the table (psi's terms, the slowest, by k = 26) */
        static const double inverse_factorial[32] = {
            1.0, 1.0, 1.0 / 2.0, 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0, 1.0 / 720.0,
            1.0 / 5040.0, 1.0 / 40320.0, 1.0 / 362880.0, 1.0 / 3628800.0, 1.0 / 39916800.0,
            1.0 / 479001600.0, 1.0 / 6227020800.0, 1.0 / 87178291200.0,
            1.0 / 1307674368000.0, 1.0 / 20922789888000.0, 1.0 / 355687428096000.0,
            1.0 / 6402373705728000.0, 1.0 / 121645100408832000.0,
            1.0 / 2432902008176640000.0, 1.0 / 51090942171709440000.0,
            1.0 / 1124000727777607680000.0, 1.0 / 25852016738884976640000.0,
            1.0 / 620448401733239439360000.0, 1.0 / 15511210043330985984000000.0,
            1.0 / 403291461126605635584000000.0, 1.0 / 10888869450418352160768000000.0,
            1.0 / 304888344611713860501504000000.0, 1.0 / 8841761993739701954543616000000.0,
            1.0 / 265252859812191058636308480000000.0,
            1.0 / 8222838654177922817725562880000000.0 };
        double zk = 1.0, p1 = 0.0, p2 = 0.0, q = 0.0, two = 4.0;   /* zk = z^k, two = 2^(k+2) */
        int k;
        for (k = 0; k + 3 < 32; k++) {
            const double d1 = zk * inverse_factorial[k + 1];
            const double dq = (two - 2.0) * zk * inverse_factorial[k + 3];
            p1 += d1;
            p2 += zk * inverse_factorial[k + 2];
            q += dq;
            if (fabs(d1) <= 1e-17 * p1 && fabs(dq) <= 1e-17 * q) break;   /* p1, q > 0 */
            zk *= z;
            two *= 2.0;
        }
        *phi1 = p1, *phi2 = p2, *psi = q;
    } else {
        const double e1 = expm1(z), e2 = expm1(2.0 * z);
        *phi1 = e1 / z;
        *phi2 = (e1 - z) / (z * z);
        *psi = (0.5 * e2 - 2.0 * e1 + z) / (z * z * z);
    }
}

/* g(u) = d(p*f)/dp at u = 4*p/p_th: the slope, with respect to the mesh torque, of the
 * torque the mesh passes on. p_th drops out, so g depends on the efficiencies only. */
static double wg_mesh_slope_at(double A, double B, double u)
{
    const double h = tanh(u);
    return 1.0 + 0.5 * ((A + B) * h + (A - B) * h * h)
         + u * (0.5 * (A + B) + (A - B) * h) * (1.0 - h * h);
}

double wg_mesh_slope_min(double eta_WG, double eta_GW)
{
    const double A = 1.0 / eta_WG - 1.0, B = 1.0 - eta_GW;
    const double du = 0.05;
    /* beyond |u| = 16 the slope equals its limits eta_GW and 1/eta_WG to 1e-13 */
    double g_min = fmin(eta_GW, 1.0 / eta_WG), u_best = 0.0, g_best = HUGE_VAL;
    double lo, hi, x1, x2, g1, g2;
    int i;
    for (i = -320; i <= 320; i++) {
        const double g = wg_mesh_slope_at(A, B, i * du);
        if (g < g_best) g_best = g, u_best = i * du;
    }
    /* golden-section refinement around the best sample (g is smooth, unimodal there) */
    lo = u_best - du, hi = u_best + du;
    x1 = hi - 0.6180339887498949 * (hi - lo), x2 = lo + 0.6180339887498949 * (hi - lo);
    g1 = wg_mesh_slope_at(A, B, x1), g2 = wg_mesh_slope_at(A, B, x2);
    for (i = 0; i < 80; i++) {
        if (g1 < g2) {
            hi = x2, x2 = x1, g2 = g1;
            x1 = hi - 0.6180339887498949 * (hi - lo), g1 = wg_mesh_slope_at(A, B, x1);
        } else {
            lo = x1, x1 = x2, g1 = g2;
            x2 = lo + 0.6180339887498949 * (hi - lo), g2 = wg_mesh_slope_at(A, B, x2);
        }
    }
    g_best = fmin(g_best, fmin(g1, g2));
    return fmin(g_min, g_best);
}

double wg_reachable_slope_min(const WgParameters *g)
{
    const WgMesh mesh = wg_mesh(g, g->T_start);
    double s_min;
    int i, j;
    if (!wg_thermal(g)) return wg_mesh_slope_min(mesh.eta_WG, mesh.eta_GW);
    /* the tables are linear between their points and held beyond: sample each segment */
    s_min = HUGE_VAL;
    for (i = 0; i + 1 < g->nTable; i++) {
        for (j = 0; j <= 16; j++) {
            const double w = j / 16.0;
            const double eWG = (1.0 - w) * g->eta_WG_table[i] + w * g->eta_WG_table[i + 1];
            const double eGW = (1.0 - w) * g->eta_GW_table[i] + w * g->eta_GW_table[i + 1];
            s_min = fmin(s_min, wg_mesh_slope_min(eWG, eGW));
        }
    }
    return s_min;
}

void wg_gear_from_mesh_torque(const WgMesh *mesh, double w_rel, double tau_Sm, WgGear *out)
{
    wg_gear_with_factor(mesh, w_rel, tau_Sm, wg_mesh_factor(mesh, -tau_Sm * w_rel, NULL), out);
}

void wg_gear_from_mesh_torque_tangent(const WgMesh *mesh, const WgMesh *dmesh, const WgGear *gear,
                                      double dw_rel, double dtau_Sm, WgGear *dgear)
{
    const double dp = -(dtau_Sm * gear->w_rel + gear->tau_Sm * dw_rel);
    wg_gear_with_factor_tangent(mesh, gear, dw_rel, dtau_Sm,
                                wg_mesh_factor_tangent(mesh, dmesh, gear->p, dp), dgear);
}

void wg_gear_with_factor(const WgMesh *mesh, double w_rel, double tau_Sm, double f, WgGear *out)
{
    const double w_P = mesh->R_WG * w_rel;
    out->w_rel = w_rel;
    out->tau_Sm = tau_Sm;
    out->p = -tau_Sm * w_rel;
    out->f = f;
    out->tau_Pm = -tau_Sm * out->f / mesh->R_WG;
    out->tau_S = tau_Sm + mesh->mu_SC * w_rel;
    out->tau_P = out->tau_Pm + mesh->mu_WC * w_P;
    out->tau_C = -out->tau_S;
    out->P_loss = out->p * (out->f - 1.0) + mesh->mu_SC * w_rel * w_rel + mesh->mu_WC * w_P * w_P;
}

void wg_gear_with_factor_tangent(const WgMesh *mesh, const WgGear *gear, double dw_rel,
                                 double dtau_Sm, double df, WgGear *dgear)
{
    const double w_P = mesh->R_WG * gear->w_rel, dw_P = mesh->R_WG * dw_rel;
    dgear->w_rel = dw_rel;
    dgear->tau_Sm = dtau_Sm;
    dgear->p = -(dtau_Sm * gear->w_rel + gear->tau_Sm * dw_rel);
    dgear->f = df;
    dgear->tau_Pm = -(dtau_Sm * gear->f + gear->tau_Sm * df) / mesh->R_WG;
    dgear->tau_S = dtau_Sm + mesh->mu_SC * dw_rel;
    dgear->tau_P = dgear->tau_Pm + mesh->mu_WC * dw_P;
    dgear->tau_C = -dgear->tau_S;
    dgear->P_loss = dgear->p * (gear->f - 1.0) + gear->p * df
                  + 2.0 * (mesh->mu_SC * gear->w_rel * dw_rel + mesh->mu_WC * w_P * dw_P);
}

void wg_gear_from_sun_torque(const WgMesh *mesh, double w_P, double w_C, double tau_S,
                             WgGear *out)
{
    const double w_rel = w_P / mesh->R_WG;
    (void)w_C;  /* the mesh sees only the motion relative to the carrier */
    wg_gear_from_mesh_torque(mesh, w_rel, tau_S - mesh->mu_SC * w_rel, out);
}

void wg_gear_from_sun_torque_tangent(const WgMesh *mesh, const WgMesh *dmesh, const WgGear *gear,
                                     double dw_P, double dtau_S, WgGear *dgear)
{
    const double dw_rel = dw_P / mesh->R_WG;
    wg_gear_from_mesh_torque_tangent(mesh, dmesh, gear, dw_rel, dtau_S - mesh->mu_SC * dw_rel, dgear);
}

int wg_outputs_finite(ModelEnv *env, const ModelData *m)
{
    int i, j;
    for (i = 0; i < N_REAL_OUTPUTS; i++) {
        const double value = *(const double *)((const char *)m + MODEL_REAL_OUTPUTS[i]);
        if (!isfinite(value)) {
            for (j = 0; MODEL_VARIABLES[j].offset != MODEL_REAL_OUTPUTS[i]; j++) {
            }
            model_error(env, "Output %s = %g is not finite: the motion or energy overflows "
                        "(check the inputs, start values and parameters).",
                        MODEL_VARIABLES[j].name, value);
            return 1;
        }
    }
    return 0;
}

/* ------------------------------------------------------------------ validation */

#define WG_CHECK(cond, ...)                    \
    do {                                       \
        if (!(cond)) {                         \
            model_error(env, __VA_ARGS__);     \
            bad++;                             \
        }                                      \
    } while (0)

int wg_validate(ModelEnv *env, const WgParameters *g)
{
    int bad = 0, i;
    WG_CHECK(isfinite(g->ratio) && g->ratio > 0.0,
             "Parameter ratio = %g is out of range: the gear ratio must be > 0.", g->ratio);
    WG_CHECK(g->threadType == ThreadType_RightHand || g->threadType == ThreadType_LeftHand,
             "Parameter threadType = %d is out of range: it must be 1 (RightHand) or 2 (LeftHand).",
             g->threadType);
    WG_CHECK(g->frictionModel >= FrictionModel_NoMeshingLosses &&
                 g->frictionModel <= FrictionModel_TemperatureDependentEfficiency,
             "Parameter frictionModel = %d is out of range: it must be 1 (NoMeshingLosses), "
             "2 (ConstantEfficiency) or 3 (TemperatureDependentEfficiency).", g->frictionModel);
    WG_CHECK(g->mu_WC >= 0.0 && isfinite(g->mu_WC),
             "Parameter mu_WC = %g is out of range: the viscous coefficient must be >= 0.", g->mu_WC);
    WG_CHECK(g->mu_SC >= 0.0 && isfinite(g->mu_SC),
             "Parameter mu_SC = %g is out of range: the viscous coefficient must be >= 0.", g->mu_SC);
    if (g->frictionModel != FrictionModel_NoMeshingLosses) {
        WG_CHECK(g->p_th > 0.0 && isfinite(g->p_th),
                 "Parameter p_th = %g is out of range: the power threshold must be > 0.", g->p_th);
    }
    if (g->frictionModel == FrictionModel_ConstantEfficiency) {
        WG_CHECK(g->frictionParameterization == FrictionParameterization_FrictionCoefficientAndGeometry ||
                     g->frictionParameterization == FrictionParameterization_Efficiencies,
                 "Parameter frictionParameterization = %d is out of range: it must be 1 "
                 "(FrictionCoefficientAndGeometry) or 2 (Efficiencies).", g->frictionParameterization);
        if (g->frictionParameterization == FrictionParameterization_FrictionCoefficientAndGeometry) {
            int geometry_ok = 1;
            if (!(g->alpha > 0.0 && g->alpha < WG_HALF_PI)) {
                model_error(env, "Parameter alpha = %g rad (%g deg) is out of range: the normal "
                            "pressure angle must be in (0, 90) deg.", g->alpha, WG_DEG(g->alpha));
                bad++, geometry_ok = 0;
            }
            if (!(g->lambda > 0.0 && g->lambda < WG_HALF_PI)) {
                model_error(env, "Parameter lambda = %g rad (%g deg) is out of range: the lead "
                            "angle must be in (0, 90) deg.", g->lambda, WG_DEG(g->lambda));
                bad++, geometry_ok = 0;
            }
            if (!(g->k > 0.0 && isfinite(g->k))) {
                model_error(env, "Parameter k = %g is out of range: the friction coefficient "
                            "must be > 0.", g->k);
                bad++, geometry_ok = 0;
            }
            if (geometry_ok) {
                double eta_WG, eta_GW;
                wg_geometry_efficiencies(g->alpha, g->lambda, g->k, &eta_WG, &eta_GW);
                WG_CHECK(eta_WG > 0.0,
                         "Parameters k = %g, lambda = %g deg, alpha = %g deg give eta_WG = %g <= 0: "
                         "the worm cannot drive the sun; k*tan(lambda) must be < cos(alpha).",
                         g->k, WG_DEG(g->lambda), WG_DEG(g->alpha), eta_WG);
            }
        } else if (g->frictionParameterization == FrictionParameterization_Efficiencies) {
            WG_CHECK(g->eta_WG > 0.0 && g->eta_WG <= 1.0,
                     "Parameter eta_WG = %g is out of range: it must be in (0, 1].", g->eta_WG);
            WG_CHECK(g->eta_GW >= -1.0 && g->eta_GW <= 1.0,
                     "Parameter eta_GW = %g is out of range: it must be in [-1, 1] "
                     "(negative: self-locking).", g->eta_GW);
        }
    }
    if (wg_thermal(g)) {
        if (g->nTable < 2 || g->nTable > WG_TABLE_CAPACITY) {
            model_error(env, "Parameter nTable = %d is out of range: the temperature tables "
                        "need 2 to %d points.", g->nTable, WG_TABLE_CAPACITY);
            bad++;
        } else {
            for (i = 0; i < g->nTable; i++) {
                WG_CHECK(isfinite(g->T_table[i]) && g->T_table[i] > 0.0,
                         "Parameter T_table[%d] = %g is out of range: temperatures must be > 0 K.",
                         i + 1, g->T_table[i]);
                WG_CHECK(i == 0 || g->T_table[i] > g->T_table[i - 1],
                         "Parameter T_table must be strictly increasing: T_table[%d] = %g is not "
                         "greater than T_table[%d] = %g.", i + 1, g->T_table[i], i, g->T_table[i - 1]);
                WG_CHECK(g->eta_WG_table[i] > 0.0 && g->eta_WG_table[i] <= 1.0,
                         "Parameter eta_WG_table[%d] = %g is out of range: it must be in (0, 1].",
                         i + 1, g->eta_WG_table[i]);
                WG_CHECK(g->eta_GW_table[i] > 0.0 && g->eta_GW_table[i] <= 1.0,
                         "Parameter eta_GW_table[%d] = %g is out of range: it must be in (0, 1].",
                         i + 1, g->eta_GW_table[i]);
            }
        }
        WG_CHECK(g->C_th > 0.0 && isfinite(g->C_th),
                 "Parameter C_th = %g is out of range: the thermal mass must be > 0.", g->C_th);
        WG_CHECK(g->T_start > 0.0 && isfinite(g->T_start),
                 "Parameter T_start = %g is out of range: the temperature must be > 0 K.", g->T_start);
    }
    return bad;
}

/* ------------------------------------------------------------------ solver */

int wg_solve(WgResidual g, void *context, double x0, double scale, double *x)
{
    /* Converge to round-off, not just 1e-12: the result then hardly depends on the start
     * value. Newton steps from x0; once the residual has changed sign the root is
     * bracketed and a step that leaves the bracket, or does not shrink the residual,
     * bisects it. Without a bracket the step is doubled until the sign changes. */
    const double tol = 1e-15;
    double xn = x0, gx, dg, lo = 0.0, hi = 0.0, g_lo = 0.0, g_prev = HUGE_VAL;
    int i, bracketed = 0;

    if (!(scale > 0.0) || !isfinite(scale)) scale = 1.0;
    for (i = 0; i < 400; i++) {
        double xnew, step;
        gx = g(context, xn, &dg);
        if (!isfinite(gx)) return 1;
        if (gx == 0.0) break;
        if (!bracketed && i > 0 && (gx > 0.0) != (g_lo > 0.0)) {
            bracketed = 1;
            hi = xn;
        } else if (bracketed) {
            if ((gx > 0.0) == (g_lo > 0.0)) lo = xn, g_lo = gx; else hi = xn;
        }
        if (!bracketed) lo = xn, g_lo = gx;
        step = (dg != 0.0 && isfinite(dg)) ? -gx / dg : 0.0;
        if (!bracketed) {
            /* no sign change yet: Newton, or a widening probe where it stalls */
            if (!(fabs(step) > 0.0) || fabs(gx) >= fabs(g_prev)) {
                const double probe = (i > 0 ? 2.0 * fabs(xn - x0) : 1e-3 * scale) + 1e-12 * scale;
                step = (step != 0.0 ? (step > 0.0 ? probe : -probe) : probe);
            }
            xnew = xn + step;
        } else {
            xnew = xn + step;
            if (!(xnew > fmin(lo, hi) && xnew < fmax(lo, hi)) || fabs(gx) > 0.5 * fabs(g_prev)) {
                xnew = 0.5 * (lo + hi);
            }
            if (fabs(hi - lo) <= tol * fmax(fabs(xnew), scale)) {
                xn = xnew;
                break;
            }
        }
        g_prev = gx;
        if (fabs(xnew - xn) <= tol * fmax(fabs(xnew), scale)) {
            xn = xnew;
            break;
        }
        xn = xnew;
        if (!isfinite(xn)) return 1;
    }
    if (i == 400) return 1;
    *x = xn;
    return 0;
}
