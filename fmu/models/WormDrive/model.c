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

/* The mesh torque equation at the speed and inputs of m. */
static DriveEquation drive_equation(const ModelData *m, const WgMesh *mesh)
{
    const double R = mesh->R_WG, w_P = R * m->w_S;
    DriveEquation e;
    e.mesh = mesh;
    e.w_S = m->w_S;
    e.J_S = m->J_S;
    e.JR2 = m->J_P * R * R;
    e.b = e.JR2 * (m->tau_sun - mesh->mu_SC * m->w_S) - m->J_S * R * (m->tau_worm - mesh->mu_WC * w_P);
    return e;
}

/* Every output and derivative, from the gear at the sun mesh torque that solves the
 * equation. */
static int drive_outputs(ModelEnv *env, ModelData *m, const WgMesh *mesh, int thermal,
                         const WgGear *gear)
{
    const double R = mesh->R_WG, w_P = R * m->w_S;
    m->last_root = gear->tau_Sm;
    store_linear(m, thermal, m, gear, mesh);
    m->w_P = w_P;
    m->phi_P = R * (m->phi_S - m->phi_S_start);
    m->E_kin = 0.5 * (m->J_S * m->w_S * m->w_S + m->J_P * w_P * w_P);
    m->der_W_in = m->tau_worm * w_P + m->tau_sun * m->w_S;
    return wg_outputs_finite(env, m);
}

static int evaluate(ModelEnv *env, ModelData *m, int warm)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const WgMesh mesh = wg_mesh(&g, m->T);
    DriveEquation e = drive_equation(m, &mesh);
    WgGear gear;
    double x;

    /* start: the lossless solution (f = 1) of the same state and inputs, or in a trial
     * stage the previous solution */
    if (wg_solve(drive_residual, &e, warm ? m->last_root : e.b / (e.J_S + e.JR2),
                 fabs(m->tau_sun) + fabs(mesh.R_WG * m->tau_worm) + 1.0, &x) != 0) {
        model_error(env, "The mesh torque equation has no solution at w_S = %g rad/s, "
                    "tau_worm = %g N.m, tau_sun = %g N.m.", m->w_S, m->tau_worm, m->tau_sun);
        return 1;
    }
    wg_gear_from_mesh_torque(&mesh, m->w_S, x, &gear);
    return drive_outputs(env, m, &mesh, wg_thermal(&g), &gear);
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

/*
 * The exact step (model.h) of a saturated drive. With f held at its saturated value F the
 * drive equation is linear: the sun mesh torque is x = x0 + s*d along the speed change
 * d = w_S - w_S0, with s = (J_S*R^2*mu_WC - J_P*R^2*mu_SC)/D and D = J_S*F + J_P*R^2 > 0
 * (the validation's bound, as F >= g_min), so d' = a0 + lambda*d with the start
 * acceleration a0 and lambda = -(mu_SC*F + mu_WC*R^2)/D. Along it the mesh power
 * p = -x*w_S and the loss P_loss = p*(F - 1) + (mu_SC + mu_WC*R^2)*w_S^2 are quadratics in
 * d, and the input power is linear in it, so the angle, the work and the dissipated
 * energy are integrals of d and d^2 (wg_linear_ode_integrals). The step is taken when p
 * stays on F's branch at both ends and at its extremum in between (d runs monotonically
 * from 0 to its end value), without the thermal model (T is then constant).
 */
int model_exact_step(ModelEnv *env, ModelData *m, double h)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const WgMesh mesh = wg_mesh(&g, m->T);
    const double R = mesh.R_WG, JR2 = m->J_P * R * R, F = m->f_mesh, p0 = m->p_mesh;
    const double D = m->J_S * F + JR2, w0 = m->w_S, a0 = m->der_w_S;
    const double s = (m->J_S * R * R * mesh.mu_WC - JR2 * mesh.mu_SC) / D;
    const double mu = mesh.mu_SC + mesh.mu_WC * R * R;
    const double lambda = -(mesh.mu_SC * F + mesh.mu_WC * R * R) / D;
    const double x0 = m->tau_S - mesh.mu_SC * w0;
    /* p(d) = p0 + p1*d + p2*d^2 and P_loss(d) = P_loss0 + l1*d + l2*d^2 */
    const double p1 = -(x0 + s * w0), p2 = -s;
    const double l1 = (F - 1.0) * p1 + 2.0 * mu * w0, l2 = (F - 1.0) * p2 + mu;
    double phi1, phi2, psi, d1, int_d, int_d2, x_start[NX];
    DriveEquation e;
    WgGear gear;

    if (wg_thermal(&g) || !wg_mesh_same_limit(&mesh, p0, p0)) return 0;
    wg_linear_ode_integrals(lambda * h, &phi1, &phi2, &psi);
    d1 = a0 * h * phi1;
    int_d = a0 * h * h * phi2;
    int_d2 = a0 * a0 * h * h * h * psi;
    if (!isfinite(d1) || !isfinite(int_d) || !isfinite(int_d2)) return 0;
    if (!wg_mesh_same_limit(&mesh, p0, p0 + d1 * (p1 + p2 * d1))) return 0;
    if (p2 != 0.0) {
        const double d_ext = -p1 / (2.0 * p2);
        if ((d_ext > 0.0 && d_ext < d1) || (d_ext < 0.0 && d_ext > d1)) {
            if (!wg_mesh_same_limit(&mesh, p0, p0 + d_ext * (p1 + p2 * d_ext))) return 0;
        }
    }

    model_get_states(m, x_start);
    m->w_S = w0 + d1;
    m->phi_S += w0 * h + int_d;
    m->W_in += m->der_W_in * h + (m->tau_worm * R + m->tau_sun) * int_d;
    m->E_loss += m->P_loss * h + l1 * int_d + l2 * int_d2;
    /* T and E_heat do not move without the thermal model; on the branch the equation is
     * linear, its root b/(J_S*F + J_P*R^2) */
    e = drive_equation(m, &mesh);
    wg_gear_with_factor(&mesh, m->w_S, e.b / (m->J_S * F + JR2), F, &gear);
    if (wg_mesh_same_limit(&mesh, p0, gear.p) && drive_outputs(env, m, &mesh, 0, &gear) == 0) {
        return 1;
    }
    /* not on the branch after all (round-off at its edge) or an overflow: m as it was */
    model_set_states(m, x_start);
    model_evaluate(env, m);
    return 0;
}

#include "smooth_model_hooks.h"   /* no events, no modes */
