/*
 * WormDrive: worm inertia J_P and sun inertia J_S on the gear, carrier fixed.
 * One mechanical degree of freedom (w_P = R_WG*w_S); the sun mesh torque x solves
 *   x*(J_S*f(p(x)) + J_P*R^2) = J_P*R^2*(tau_sun - mu_SC*w_S) - J_S*R_WG*(tau_worm - mu_WC*w_P)
 * with p(x) = -x*w_S, obtained by eliminating the acceleration from both inertias.
 * Its left side rises with slope J_S*g(p) + J_P*R^2, g = d(p*f)/dp, so the root is unique
 * for every state and input exactly when J_S*g_min + J_P*R^2 > 0: model_validate demands
 * that (docs/physics.md, "Well-posedness"), and the solve starts from the lossless
 * solution, so the result is a function of the state and the inputs alone.
 */
#include <math.h>
#include "wormgear_physics.h"

typedef struct {
    const WgMesh *mesh;
    double w_S, J_S, JR2, b;
} DriveEquation;

static double drive_residual(void *context, double x, double *dg_dx)
{
    const DriveEquation *e = (const DriveEquation *)context;
    const double p = -x * e->w_S;
    double df_dp;
    const double f = wg_mesh_factor(e->mesh, p, &df_dp);
    if (dg_dx) *dg_dx = e->J_S * (f + p * df_dp) + e->JR2;
    return x * (e->J_S * f + e->JR2) - e->b;
}

int model_validate(ModelEnv *env, const ModelData *m)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    int bad = wg_validate(env, &g);
    if (!(m->J_P > 0.0 && isfinite(m->J_P))) {
        model_error(env, "Parameter J_P = %g is out of range: the worm inertia must be > 0.", m->J_P);
        bad++;
    }
    if (!(m->J_S > 0.0 && isfinite(m->J_S))) {
        model_error(env, "Parameter J_S = %g is out of range: the sun inertia must be > 0.", m->J_S);
        bad++;
    }
    if (bad == 0) {
        /* Unique motion: the mesh torque equation must rise for every mesh power. */
        const WgMesh mesh = wg_mesh(&g, g.T_start);
        const double g_min = wg_reachable_slope_min(&g);
        const double reduced = m->J_S * g_min + m->J_P * m->ratio * m->ratio;
        if (!(reduced > 0.0) && g.frictionModel == FrictionModel_ConstantEfficiency &&
            g.frictionParameterization == FrictionParameterization_FrictionCoefficientAndGeometry) {
            /* the geometry sets the efficiencies: name it first, it is what the user chose */
            model_error(env, "Parameters lambda = %g deg, k = %g, alpha = %g deg give eta_WG = %g, "
                        "eta_GW = %g (%s): with J_S = %g, J_P = %g, ratio = %g "
                        "(least mesh-law slope g_min = %g) J_S*g_min + J_P*ratio^2 = %g <= 0, so "
                        "the mesh torque has several or no solutions; raise lambda or lower k "
                        "(eta_GW closer to 0), or raise J_P or lower J_S.",
                        WG_DEG(g.lambda), g.k, WG_DEG(g.alpha), mesh.eta_WG, mesh.eta_GW,
                        mesh.eta_GW < -1.0  ? "self-locking beyond eta_GW = -1, the least a given eta_GW may be"
                        : mesh.eta_GW <= 0.0 ? "self-locking" : "near self-locking",
                        m->J_S, m->J_P, m->ratio, g_min, reduced);
            bad++;
        } else if (!(reduced > 0.0)) {
            model_error(env, "Parameters J_S, J_P, ratio (J_S = %g, J_P = %g, ratio = %g with "
                        "eta_WG = %g, eta_GW = %g; least mesh-law slope g_min = %g, J_S*g_min + "
                        "J_P*ratio^2 = %g) give J_S*g_min + J_P*ratio^2 <= 0: it must be > 0, or "
                        "the mesh torque has several or no solutions (raise J_P or lower J_S).",
                        m->J_S, m->J_P, m->ratio, mesh.eta_WG, mesh.eta_GW, g_min, reduced);
            bad++;
        }
    }
    return bad;
}

int model_initialize(ModelEnv *env, ModelData *m)
{
    (void)env;
    m->phi_S = m->phi_S_start;
    m->w_S = m->w_S_start;
    m->T = m->T_start;
    m->E_loss = 0.0;
    m->E_heat = 0.0;
    m->W_in = 0.0;
    return 0;
}

/* The outputs and derivatives linear in the gear's results (gear, and of mesh the
 * efficiencies), the speed w_S and the inputs: one assignment serves the values
 * (out = m) and their tangents (out = the tangent). */
static void store_linear(const ModelData *m, int thermal, ModelData *out, const WgGear *gear,
                         const WgMesh *mesh)
{
    WG_STORE_GEAR(m, thermal, out, gear, mesh);
    out->tau_S = gear->tau_S;
    out->a_S = (out->tau_sun - gear->tau_S) / m->J_S;
    out->der_phi_S = out->w_S;
    out->der_w_S = out->a_S;
}

static int evaluate(ModelEnv *env, ModelData *m, int warm)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const int thermal = wg_thermal(&g);
    const WgMesh mesh = wg_mesh(&g, m->T);
    const double R = mesh.R_WG, w_P = R * m->w_S;
    DriveEquation e;
    WgGear gear;
    double x;

    e.mesh = &mesh;
    e.w_S = m->w_S;
    e.J_S = m->J_S;
    e.JR2 = m->J_P * R * R;
    e.b = e.JR2 * (m->tau_sun - mesh.mu_SC * m->w_S) - m->J_S * R * (m->tau_worm - mesh.mu_WC * w_P);
    /* start: the lossless solution (f = 1) of the same state and inputs, or in a trial
     * stage the previous solution */
    if (wg_solve(drive_residual, &e, warm ? m->last_root : e.b / (e.J_S + e.JR2),
                 fabs(m->tau_sun) + fabs(R * m->tau_worm) + 1.0, &x) != 0) {
        model_error(env, "The mesh torque equation has no solution at w_S = %g rad/s, "
                    "tau_worm = %g N.m, tau_sun = %g N.m.", m->w_S, m->tau_worm, m->tau_sun);
        return 1;
    }
    m->last_root = x;
    wg_gear_from_mesh_torque(&mesh, m->w_S, x, &gear);
    store_linear(m, thermal, m, &gear, &mesh);
    m->w_P = w_P;
    m->phi_P = R * (m->phi_S - m->phi_S_start);
    m->E_kin = 0.5 * (m->J_S * m->w_S * m->w_S + m->J_P * w_P * w_P);
    m->der_W_in = m->tau_worm * w_P + m->tau_sun * m->w_S;
    return wg_outputs_finite(env, m);
}

int model_evaluate(ModelEnv *env, ModelData *m)
{
    return evaluate(env, m, 0);
}

int model_evaluate_trial(ModelEnv *env, ModelData *m)
{
    return evaluate(env, m, 1);
}

/* The tangent of evaluate. The mesh torque x is implicit, r(x, w_S, T, inputs) = 0 with
 * r = x*(J_S*f + J_P*R^2) - b: by the implicit function theorem dx = -(dr at fixed x)/r_x,
 * where r_x = J_S*g(p) + J_P*R^2 > 0 is the slope the validation guarantees. */
int model_tangent(ModelEnv *env, const ModelData *m, ModelData *dm)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const int thermal = wg_thermal(&g);
    const WgMesh mesh = wg_mesh(&g, m->T), dmesh = wg_mesh_tangent(&g, m->T, dm->T);
    const double R = mesh.R_WG, w_P = R * m->w_S, dw_S = dm->w_S, dw_P = R * dw_S;
    const double JR2 = m->J_P * R * R;
    const double x = m->tau_S - mesh.mu_SC * m->w_S;  /* the sun mesh torque evaluate solved */
    const double db = JR2 * (dm->tau_sun - mesh.mu_SC * dw_S)
                    - m->J_S * R * (dm->tau_worm - mesh.mu_WC * dw_P);
    double df_fixed_x, r_x, dx;
    WgGear gear, dgear;
    (void)env;
    wg_gear_from_mesh_torque(&mesh, m->w_S, x, &gear);
    df_fixed_x = wg_mesh_factor_tangent(&mesh, &dmesh, gear.p, -x * dw_S);
    wg_mesh_factor(&mesh, gear.p, &r_x);
    r_x = m->J_S * (gear.f + gear.p * r_x) + JR2;
    dx = (db - x * m->J_S * df_fixed_x) / r_x;
    wg_gear_from_mesh_torque_tangent(&mesh, &dmesh, &gear, dw_S, dx, &dgear);
    store_linear(m, thermal, dm, &dgear, &dmesh);
    dm->w_P = dw_P;
    dm->phi_P = R * dm->phi_S;
    dm->E_kin = m->J_S * m->w_S * dw_S + m->J_P * w_P * dw_P;
    dm->der_W_in = dm->tau_worm * w_P + m->tau_worm * dw_P + dm->tau_sun * m->w_S + m->tau_sun * dw_S;
    return 0;
}

int model_derivatives_state_free(const ModelData *m)
{
    (void)m;  /* the inertias' speeds are states */
    return 0;
}

#include "smooth_model_hooks.h"   /* no events, no modes */
