/*
 * WormDrive: worm inertia J_P and sun inertia J_S on the gear, carrier fixed.
 * One mechanical degree of freedom (w_P = R_WG*w_S); the sun mesh torque x solves
 *   x*(J_S*f(p(x)) + J_P*R^2) = b = J_P*R^2*(tau_sun - mu_SC*w_S) - J_S*R_WG*(tau_worm - mu_WC*w_P)
 * with p(x) = -x*w_S, obtained by eliminating the acceleration from both inertias.
 *
 * Two laws, chosen once from the parameters (docs/physics.md, "WormDrive"):
 *  - smooth (J_S*g_min + J_P*R^2 > 0, g_min = min d(p*f)/dp): the left side rises with slope
 *    J_S*g(p) + J_P*R^2 > 0, so the root is unique for every state and input; the solve
 *    starts from the lossless solution, so the result is a function of the state and the
 *    inputs alone.
 *  - limit (every other set: heavy suns, low back-driving efficiency, self-locking): the
 *    law's p_th -> 0 limit with modes. Moving in direction s, the worm drives (f = 1/eta_WG)
 *    where b*s <= 0 and the sun drives (f = eta_GW) elsewhere, each explicit; a sun so
 *    heavy that J_S*eta_GW + J_P*R^2 <= 0 cannot back-drive the (self-locking) worm, and a
 *    state that needs it jams. At rest the gear is held while the worm torque lies in the
 *    band the mesh can hold, -x*[eta_GW, 1/eta_WG], and starts the way it is pushed
 *    otherwise. Events switch the modes; a stop dissipates the kinetic energy left.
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
    if (!isfinite(m->phi_S_start) || !isfinite(m->w_S_start)) {
        model_error(env, "Parameters phi_S_start = %g, w_S_start = %g must be finite.",
                    m->phi_S_start, m->w_S_start);
        bad++;
    }
    return bad;
}

/* J_S*g_min + J_P*R^2: > 0 where the smooth law's mesh torque is unique for every state
 * and input (its least slope over every efficiency pair the friction model reaches). */
static double smooth_margin(const ModelData *m, const WgParameters *g)
{
    return m->J_S * wg_reachable_slope_min(g) + m->J_P * m->ratio * m->ratio;
}

/* ------------------------------------------------------------------ limit law */

/* J_S*eta_GW + J_P*R^2 <= 0: the sun is too heavy to back-drive the (self-locking) worm; a
 * motion in which the sun would drive has no consistent mesh torque and jams. */
static int sun_cannot_drive(const ModelData *m, const WgMesh *mesh)
{
    return !(m->J_S * mesh->eta_GW + m->J_P * mesh->R_WG * mesh->R_WG > 0.0);
}

/* The mesh factor of a motion in direction s: the worm drives where it leads (b*s <= 0:
 * x = b/(J_S/eta_WG + J_P*R^2) opposes the motion, p > 0), the sun drives elsewhere.
 * *consistent = 0 where neither branch has a mesh torque of its own sign (a jam). */
static double moving_factor(const ModelData *m, const WgMesh *mesh, double b, int s,
                            int *consistent)
{
    *consistent = 1;
    if (b * s <= 0.0) return 1.0 / mesh->eta_WG;
    if (!sun_cannot_drive(m, mesh)) return mesh->eta_GW;
    *consistent = 0;
    return 1.0 / mesh->eta_WG;   /* evaluated only until the event stops the gear */
}

/* Held at rest: both inertias still, so the flange torques are the applied ones. */
static void held_gear(const ModelData *m, const WgMesh *mesh, WgGear *gear)
{
    const double R = mesh->R_WG, w_P = R * m->w_S;
    gear->w_rel = m->w_S;
    gear->tau_S = m->tau_sun;
    gear->tau_P = m->tau_worm;
    gear->tau_C = -gear->tau_S;
    gear->tau_Sm = gear->tau_S - mesh->mu_SC * m->w_S;
    gear->tau_Pm = gear->tau_P - mesh->mu_WC * w_P;
    gear->p = -gear->tau_Sm * m->w_S;
    gear->f = gear->tau_Sm != 0.0 ? -R * gear->tau_Pm / gear->tau_Sm : 1.0;
    gear->P_loss = gear->tau_S * m->w_S + gear->tau_P * w_P;   /* the port powers: 0 at rest */
}

/* The band of worm torques (on the sun side, R_WG*tau_Pm) that a mesh carrying the sun
 * torque x holds at rest: -x*f for f in [eta_GW, 1/eta_WG]. */
static void hold_band(const WgMesh *mesh, double x, double *lo, double *hi)
{
    const double a = -x * mesh->eta_GW, c = -x / mesh->eta_WG;
    *lo = fmin(a, c);
    *hi = fmax(a, c);
}

/* How far the worm torque y lies inside the band [N.m]: >= 0 while the hold holds. */
static double hold_reserve(const WgMesh *mesh, double x, double y)
{
    double lo, hi;
    hold_band(mesh, x, &lo, &hi);
    return fmin(y - lo, hi - y);
}

/* Where a hold that no longer holds starts to move: the way the worm torque leaves the band. */
static int release_direction(const WgMesh *mesh, double x, double y)
{
    double lo, hi;
    hold_band(mesh, x, &lo, &hi);
    return (y - lo > hi - y) ? 1 : -1;
}

/* Stop the gear (a zero crossing of the speed, or a jam): the carrier takes the momentum,
 * the kinetic energy left is dissipated. */
static void stop_gear(ModelData *m)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const double R = wg_signed_ratio(&g);
    m->E_loss += 0.5 * (m->J_S + m->J_P * R * R) * m->w_S * m->w_S;
    m->w_S = 0.0;
}

static DriveEquation drive_equation(const ModelData *m, const WgMesh *mesh);

static int limit_event_update(ModelData *m)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const WgMesh mesh = wg_mesh(&g, m->T);
    const double R = mesh.R_WG;
    int s = m->move_dir, changed = 0, next;
    if (s == 0 && m->w_S != 0.0) s = m->w_S > 0.0 ? 1 : -1;   /* a host set the speed */
    if (s != 0) {
        int consistent;
        moving_factor(m, &mesh, drive_equation(m, &mesh).b, s, &consistent);
        if (m->w_S * s > 0.0 && consistent) {
            changed = (m->move_dir != s);
            m->move_dir = s;
            return changed;
        }
        if (m->w_S != 0.0) {
            stop_gear(m);
            changed = 1;
        }
    }
    /* at rest: held while the worm torque lies in the band, else it moves the way it is pushed */
    next = hold_reserve(&mesh, m->tau_sun, R * m->tau_worm) >= 0.0 ? 0
         : release_direction(&mesh, m->tau_sun, R * m->tau_worm);
    if (next != m->move_dir) changed = 1;
    m->move_dir = next;
    return changed;
}

static int evaluate(ModelEnv *env, ModelData *m, int warm);

int model_initialize(ModelEnv *env, ModelData *m)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const double margin = smooth_margin(m, &g);
    m->phi_S = m->phi_S_start;
    m->w_S = m->w_S_start;
    m->T = m->T_start;
    m->E_loss = 0.0;
    m->E_heat = 0.0;
    m->W_in = 0.0;
    m->limit_law = !(margin > 0.0);
    m->move_dir = m->w_S > 0.0 ? 1 : (m->w_S < 0.0 ? -1 : 0);
    m->held = 0;
    if (m->limit_law) {
        model_info(env, "WormDrive runs the limit law with modes (held, worm drives, sun "
                   "drives): J_S*g_min + J_P*ratio^2 = %g <= 0 (J_S = %g, J_P = %g, ratio = %g), "
                   "so the smooth law's mesh torque would not be unique.", margin, m->J_S,
                   m->J_P, m->ratio);
        if (evaluate(env, m, 0) != 0 || model_event_update(env, m) < 0) return 1;
    } else {
        model_info(env, "WormDrive runs the smooth mesh law: J_S*g_min + J_P*ratio^2 = %g > 0.",
                   margin);
    }
    return 0;
}

int model_event_update(ModelEnv *env, ModelData *m)
{
    (void)env;
    return m->limit_law ? limit_event_update(m) : 0;
}

int model_begin_step(ModelData *m)
{
    (void)m;
    return 0;
}

void model_event_indicators(const ModelData *m, double z[])
{
    z[0] = m->mode_indicator;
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

/* The limit law in the mode move_dir; also the mode indicator (model.h: >= 0 while the
 * mode holds). */
static int limit_evaluate(ModelEnv *env, ModelData *m, const WgMesh *mesh, int thermal)
{
    const DriveEquation e = drive_equation(m, mesh);
    const int s = m->move_dir;
    WgGear gear;
    if (s == 0) {
        held_gear(m, mesh, &gear);
        m->mode_indicator = m->w_S == 0.0
            ? hold_reserve(mesh, gear.tau_Sm, mesh->R_WG * gear.tau_Pm) : -fabs(m->w_S);
    } else {
        int consistent;
        const double F = moving_factor(m, mesh, e.b, s, &consistent);
        const double x = e.b / (e.J_S * F + e.JR2);
        wg_gear_with_factor(mesh, m->w_S, x, F, &gear);
        /* the speed in the direction of motion; at the instant of a release, where it is
         * still 0, the acceleration in that direction (> 0), so that the start of a motion
         * is no sign change to locate */
        m->mode_indicator = m->w_S != 0.0 ? m->w_S * s : (m->tau_sun - gear.tau_S) / m->J_S * s;
        /* a sun that cannot drive: the mode holds while the worm leads (x opposes the motion) */
        if (sun_cannot_drive(m, mesh)) m->mode_indicator = fmin(m->mode_indicator, -x * s);
    }
    m->held = (s == 0);
    return drive_outputs(env, m, mesh, thermal, &gear);
}

static int evaluate(ModelEnv *env, ModelData *m, int warm)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const WgMesh mesh = wg_mesh(&g, m->T);
    DriveEquation e;
    WgGear gear;
    double x;

    if (m->limit_law) return limit_evaluate(env, m, &mesh, wg_thermal(&g));
    e = drive_equation(m, &mesh);
    /* start: the lossless solution (f = 1) of the same state and inputs, or in a trial
     * stage the previous solution */
    if (wg_solve(drive_residual, &e, warm ? m->last_root : e.b / (e.J_S + e.JR2),
                 fabs(m->tau_sun) + fabs(mesh.R_WG * m->tau_worm) + 1.0, &x) != 0) {
        model_error(env, "The mesh torque equation has no solution at w_S = %g rad/s, "
                    "tau_worm = %g N.m, tau_sun = %g N.m.", m->w_S, m->tau_worm, m->tau_sun);
        return 1;
    }
    wg_gear_from_mesh_torque(&mesh, m->w_S, x, &gear);
    m->held = 0;
    m->mode_indicator = 1.0;   /* one law, no modes */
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
/* The tangent of held_gear along the direction in dm. */
static void held_gear_tangent(const ModelData *m, const WgMesh *mesh, const WgGear *gear,
                              const ModelData *dm, WgGear *dgear)
{
    const double R = mesh->R_WG, w_P = R * m->w_S, dw_S = dm->w_S, dw_P = R * dw_S;
    dgear->w_rel = dw_S;
    dgear->tau_S = dm->tau_sun;
    dgear->tau_P = dm->tau_worm;
    dgear->tau_C = -dgear->tau_S;
    dgear->tau_Sm = dgear->tau_S - mesh->mu_SC * dw_S;
    dgear->tau_Pm = dgear->tau_P - mesh->mu_WC * dw_P;
    dgear->p = -(dgear->tau_Sm * m->w_S + gear->tau_Sm * dw_S);
    dgear->f = gear->tau_Sm != 0.0
        ? -R * (dgear->tau_Pm * gear->tau_Sm - gear->tau_Pm * dgear->tau_Sm) / (gear->tau_Sm * gear->tau_Sm)
        : 0.0;
    dgear->P_loss = dgear->tau_S * m->w_S + gear->tau_S * dw_S + dgear->tau_P * w_P + gear->tau_P * dw_P;
}

/* The tangent of evaluate, in the mode evaluate was in. Smooth law: the mesh torque x is
 * implicit, r(x, w_S, T, inputs) = 0 with r = x*(J_S*f + J_P*R^2) - b, so by the implicit
 * function theorem dx = -(dr at fixed x)/r_x, where r_x = J_S*g(p) + J_P*R^2 > 0 is the
 * slope the smooth law's condition guarantees. Limit law moving: x = b/(J_S*F + J_P*R^2)
 * with F = 1/eta_WG or eta_GW (moving with the temperature only); held: the applied
 * torques. */
int model_tangent(ModelEnv *env, const ModelData *m, ModelData *dm)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const int thermal = wg_thermal(&g);
    const WgMesh mesh = wg_mesh(&g, m->T), dmesh = wg_mesh_tangent(&g, m->T, dm->T);
    const double R = mesh.R_WG, w_P = R * m->w_S, dw_S = dm->w_S, dw_P = R * dw_S;
    const double JR2 = m->J_P * R * R;
    const double db = JR2 * (dm->tau_sun - mesh.mu_SC * dw_S)
                    - m->J_S * R * (dm->tau_worm - mesh.mu_WC * dw_P);
    WgGear gear, dgear;
    (void)env;
    if (m->limit_law && m->move_dir == 0) {
        held_gear(m, &mesh, &gear);
        held_gear_tangent(m, &mesh, &gear, dm, &dgear);
    } else if (m->limit_law) {
        const DriveEquation e = drive_equation(m, &mesh);
        int consistent;
        const double F = moving_factor(m, &mesh, e.b, m->move_dir, &consistent);
        const int worm_drives = !(e.b * m->move_dir > 0.0 && consistent);
        const double dF = worm_drives ? -dmesh.eta_WG / (mesh.eta_WG * mesh.eta_WG) : dmesh.eta_GW;
        const double D = m->J_S * F + JR2, x = e.b / D;
        wg_gear_with_factor(&mesh, m->w_S, x, F, &gear);
        wg_gear_with_factor_tangent(&mesh, &gear, dw_S, (db - x * m->J_S * dF) / D, dF, &dgear);
    } else {
        const double x = m->tau_S - mesh.mu_SC * m->w_S;  /* the sun mesh torque evaluate solved */
        double df_fixed_x, r_x;
        wg_gear_from_mesh_torque(&mesh, m->w_S, x, &gear);
        df_fixed_x = wg_mesh_factor_tangent(&mesh, &dmesh, gear.p, -x * dw_S);
        wg_mesh_factor(&mesh, gear.p, &r_x);
        r_x = m->J_S * (gear.f + gear.p * r_x) + JR2;
        wg_gear_from_mesh_torque_tangent(&mesh, &dmesh, &gear, dw_S,
                                         (db - x * m->J_S * df_fixed_x) / r_x, &dgear);
    }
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
 * from 0 to its end value), without the thermal model (T is then constant). The limit law
 * moving in one direction is the same linear ODE, its branch kept while p keeps its sign
 * and the speed its direction; held, nothing moves while the inputs are held.
 */
static int on_branch(const ModelData *m, const WgMesh *mesh, double p0, double p)
{
    if (!m->limit_law) return wg_mesh_same_limit(mesh, p0, p);
    return m->move_dir != 0 && (p0 > 0.0 ? p > 0.0 : (p0 < 0.0 && p < 0.0));
}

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

    if (wg_thermal(&g)) return 0;
    if (m->limit_law && m->move_dir == 0) return m->w_S == 0.0;   /* held: every derivative 0 */
    if (!on_branch(m, &mesh, p0, p0)) return 0;
    wg_linear_ode_integrals(lambda * h, &phi1, &phi2, &psi);
    d1 = a0 * h * phi1;
    int_d = a0 * h * h * phi2;
    int_d2 = a0 * a0 * h * h * h * psi;
    if (!isfinite(d1) || !isfinite(int_d) || !isfinite(int_d2)) return 0;
    if (!on_branch(m, &mesh, p0, p0 + d1 * (p1 + p2 * d1))) return 0;
    if (m->limit_law && !((w0 + d1) * m->move_dir > 0.0)) return 0;
    if (p2 != 0.0) {
        const double d_ext = -p1 / (2.0 * p2);
        if ((d_ext > 0.0 && d_ext < d1) || (d_ext < 0.0 && d_ext > d1)) {
            if (!on_branch(m, &mesh, p0, p0 + d_ext * (p1 + p2 * d_ext))) return 0;
        }
    }

    model_get_states(m, x_start);
    m->w_S = w0 + d1;
    m->phi_S += w0 * h + int_d;
    m->W_in += m->der_W_in * h + (m->tau_worm * R + m->tau_sun) * int_d;
    m->E_loss += m->P_loss * h + l1 * int_d + l2 * int_d2;
    /* T and E_heat do not move without the thermal model; on the branch the equation is
     * linear, its root b/(J_S*F + J_P*R^2) */
    if (m->limit_law) {
        if (limit_evaluate(env, m, &mesh, 0) == 0 && on_branch(m, &mesh, p0, m->p_mesh)
            && m->mode_indicator > 0.0) return 1;
    } else {
        e = drive_equation(m, &mesh);
        wg_gear_with_factor(&mesh, m->w_S, e.b / (m->J_S * F + JR2), F, &gear);
        if (wg_mesh_same_limit(&mesh, p0, gear.p) && drive_outputs(env, m, &mesh, 0, &gear) == 0) {
            return 1;
        }
    }
    /* not on the branch after all (round-off at its edge) or an overflow: m as it was */
    model_set_states(m, x_start);
    model_evaluate(env, m);
    return 0;
}

