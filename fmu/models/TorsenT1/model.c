/*
 * TorsenT1: two sun-planet worm gears on one case (the carrier of both). Sun L drives the
 * left axle, sun R the right; the worms are coupled 1:1 reversing, so w_P,R = -w_P,L and,
 * with massless worms and a lossless coupling, both worm torques are equal.
 * With w_d = (w_L - w_R)/2 the suns turn at +w_d and -w_d relative to the case.
 *
 * The inertias give one linear relation aL*tau_SL + aR*tau_SR = c between the sun torques;
 * the worm coupling gives the other:
 *   tau_SLm*f_L - tau_SRm*f_R - 2*mu_WC*R^2*w_d = 0.
 *
 * Two formulations, chosen once from the parameters (docs/physics.md, "Well-posedness"):
 *  - smooth: f = f(p) of the smooth law. The coupling equation rises along the inertia
 *    line with slope >= (1 + aL/aR)*g_min, g_min = min d(p*f)/dp, so its root is unique in
 *    every state when g_min > 0; it starts from the lossless solution (no warm start).
 *  - stick/slip (g_min <= 0, every self-locking and high-bias set): the law's p_th -> 0
 *    limit. Slipping, each f is 1/eta_WG or eta_GW by the direction of the mesh power,
 *    and the coupling is solved in closed form; locked (w_d = 0), the axles turn as one
 *    and each f may take any value in [eta_GW, 1/eta_WG]. Events switch the modes.
 */
#include <math.h>
#include "wormgear_physics.h"

/* aL*tau_SL + aR*tau_SR = c, the sun torques that the case and axle inertias allow */
typedef struct {
    double aL, aR, c;
} InertiaLine;

/* friction bounds of the stick/slip limit: f in [f_lo, f_hi] */
typedef struct {
    double f_lo, f_hi;
} FrictionCone;

static int speed_drive(const ModelData *m)
{
    return m->caseDrive == CaseDrive_Speed;
}

/* Speed drive: in Model Exchange the case follows the input w_case; within a
 * co-simulation step it ramps from there with a_case (the state w_C, reset each step). */
static double case_speed(const ModelData *m)
{
    return (speed_drive(m) && !m->follow_case_state) ? m->w_case : m->w_C;
}

static InertiaLine inertia_line(const ModelData *m)
{
    InertiaLine l;
    if (speed_drive(m)) {
        l.aL = 1.0 / m->J_L;
        l.aR = 1.0 / m->J_R;
        l.c = m->tau_left / m->J_L + m->tau_right / m->J_R - 2.0 * m->a_case;
    } else {
        l.aL = 1.0 + m->J_C / (2.0 * m->J_L);
        l.aR = 1.0 + m->J_C / (2.0 * m->J_R);
        l.c = 0.5 * m->J_C * (m->tau_left / m->J_L + m->tau_right / m->J_R) - m->tau_case;
    }
    return l;
}

static double slip_acceleration(const ModelData *m, double tau_SL, double tau_SR)
{
    return 0.5 * ((m->tau_left - tau_SL) / m->J_L - (m->tau_right - tau_SR) / m->J_R);
}

/* ------------------------------------------------------------------ smooth law */

typedef struct {
    const WgMesh *mesh;
    InertiaLine line;
    double w_d;
} CouplingEquation;

static double coupling_residual(void *context, double tau_SL, double *dg_dx)
{
    const CouplingEquation *e = (const CouplingEquation *)context;
    const WgMesh *mesh = e->mesh;
    const double tau_SR = (e->line.c - e->line.aL * tau_SL) / e->line.aR;
    const double tau_SLm = tau_SL - mesh->mu_SC * e->w_d, tau_SRm = tau_SR + mesh->mu_SC * e->w_d;
    const double p_L = -tau_SLm * e->w_d, p_R = tau_SRm * e->w_d;
    double dfL, dfR;
    const double f_L = wg_mesh_factor(mesh, p_L, &dfL), f_R = wg_mesh_factor(mesh, p_R, &dfR);
    if (dg_dx) *dg_dx = f_L + p_L * dfL + (e->line.aL / e->line.aR) * (f_R + p_R * dfR);
    return tau_SLm * f_L - tau_SRm * f_R - 2.0 * mesh->mu_WC * mesh->R_WG * mesh->R_WG * e->w_d;
}

/* The lossless solution (f = 1), a start that depends on the state and inputs only. */
static double lossless_tau_SL(const WgMesh *mesh, const InertiaLine *l, double w_d)
{
    const double k = 2.0 * (mesh->mu_SC + mesh->mu_WC * mesh->R_WG * mesh->R_WG) * w_d;
    return (l->c + l->aR * k) / (l->aL + l->aR);
}

/* ------------------------------------------------------------------ stick/slip limit */

static FrictionCone friction_cone(const WgMesh *mesh)
{
    FrictionCone cone;
    cone.f_lo = mesh->eta_GW;
    cone.f_hi = 1.0 / mesh->eta_WG;
    return cone;
}

/* Locked: w_d = 0 and a_d = 0 give both sun torques. */
static void locked_torques(const ModelData *m, const InertiaLine *l, double *tau_SL, double *tau_SR)
{
    const double e = m->tau_left / m->J_L - m->tau_right / m->J_R;
    *tau_SL = (l->c + l->aR * m->J_R * e) / (l->aL + l->aR * m->J_R / m->J_L);
    *tau_SR = m->J_R * (*tau_SL / m->J_L - e);
}

/* How much friction torque the lock has in reserve [N.m]: >= 0 while some f_L, f_R in the
 * cone balance the worms (tau_SL*f_L = tau_SR*f_R), the overlap of the two intervals of
 * worm-side torques. Continuous in the inputs: the event indicator of the locked mode. */
static double lock_reserve(const FrictionCone *cone, double tau_SL, double tau_SR)
{
    const double lo_L = fmin(tau_SL * cone->f_lo, tau_SL * cone->f_hi);
    const double hi_L = fmax(tau_SL * cone->f_lo, tau_SL * cone->f_hi);
    const double lo_R = fmin(tau_SR * cone->f_lo, tau_SR * cone->f_hi);
    const double hi_R = fmax(tau_SR * cone->f_lo, tau_SR * cone->f_hi);
    return fmin(hi_L, hi_R) - fmax(lo_L, lo_R);
}

/* Slipping in direction s (sign of w_d): the mesh power of the left gear is
 * p_L = -tau_SLm*w_d, of the right p_R = tau_SRm*w_d; where it is positive the worm drives
 * (f = 1/eta_WG), elsewhere the sun drives (f = eta_GW). */
static void slip_factors(const FrictionCone *cone, int s, double tau_SLm, double tau_SRm,
                         double *f_L, double *f_R)
{
    *f_L = (tau_SLm * s < 0.0) ? cone->f_hi : cone->f_lo;
    *f_R = (tau_SRm * s > 0.0) ? cone->f_hi : cone->f_lo;
}

/* The coupling with constant efficiencies is piecewise linear and rising in tau_SL (both
 * f > 0, which validation guarantees whenever the differential can slip): find the piece
 * that holds its root, between the kinks where a mesh torque changes sign, and solve it. */
static double slip_tau_SL(const WgMesh *mesh, const FrictionCone *cone, const InertiaLine *l,
                          int s, double w_d)
{
    const double mu = mesh->mu_SC * w_d;
    const double K = 2.0 * mesh->mu_WC * mesh->R_WG * mesh->R_WG * w_d;
    const double kink_L = mu;                          /* tau_SLm = 0 */
    const double kink_R = (l->c + l->aR * mu) / l->aL; /* tau_SRm = 0 */
    const double lo = fmin(kink_L, kink_R), hi = fmax(kink_L, kink_R);
    double probes[3], f_L, f_R;
    int i;
    probes[0] = lo - 1.0 - fabs(lo);
    probes[1] = 0.5 * (lo + hi);
    probes[2] = hi + 1.0 + fabs(hi);
    for (i = 0; i < 3; i++) {
        /* on one piece the signs of both mesh torques are those at its probe */
        const double x = probes[i];
        double tau, lower, upper;
        slip_factors(cone, s, x - mu, (l->c - l->aL * x) / l->aR + mu, &f_L, &f_R);
        tau = (K + f_L * mu + f_R * (l->c / l->aR + mu)) / (f_L + f_R * l->aL / l->aR);
        lower = (i == 0) ? -HUGE_VAL : (i == 1 ? lo : hi);
        upper = (i == 0) ? lo : (i == 1 ? hi : HUGE_VAL);
        if (tau >= lower && tau <= upper) return tau;
    }
    /* round-off at a kink: the kink itself is the root */
    return fabs(kink_L - probes[1]) < fabs(kink_R - probes[1]) ? kink_L : kink_R;
}

/* The direction in which a differential whose lock no longer holds starts to slip: even the
 * most resisting factors leave the worms a net torque (massless worms: the limit of
 * 2*J_W*R^2*a_d = tau_SLm*f_L - tau_SRm*f_R), and they turn with it. */
static int unlock_direction(const FrictionCone *cone, double tau_SL, double tau_SR)
{
    return fmin(tau_SL * cone->f_lo, tau_SL * cone->f_hi) >
           fmax(tau_SR * cone->f_lo, tau_SR * cone->f_hi) ? 1 : -1;
}

static int can_self_lock(const WgMesh *mesh)
{
    return mesh->eta_GW <= 0.0;
}

/* Smooth formulation: the axles count as slipping from where both meshes carry more than
 * SLIP_ON*p_th until one carries less than SLIP_OFF*p_th. Above 4*p_th, tanh(4*p/p_th) is 1
 * to 1e-13: the full efficiencies act; below it the mesh law passes from stick to slip
 * (creep). The band keeps the flag from chattering; the slack lets the update at a located
 * crossing, where the power is the threshold to the event tolerance, switch it. */
#define SLIP_ON 5.0
#define SLIP_OFF 4.0
#define SLIP_SLACK 1e-6

static double slip_threshold(const WgParameters *g, int slipping)
{
    const double p_th = (g->p_th > 0.0 && isfinite(g->p_th)) ? g->p_th : 0.0;
    return (slipping ? SLIP_OFF : SLIP_ON) * p_th;
}

static double smaller_mesh_power(const ModelData *m)
{
    return fmin(fabs(m->p_mesh_L), fabs(m->p_mesh_R));
}

static int evaluate(ModelEnv *env, ModelData *m, int warm);

/* ------------------------------------------------------------------ contract */

int model_validate(ModelEnv *env, const ModelData *m)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    int bad = wg_validate(env, &g);
    if (m->caseDrive != CaseDrive_Torque && m->caseDrive != CaseDrive_Speed) {
        model_error(env, "Parameter caseDrive = %d is out of range: it must be 1 (Torque) or "
                    "2 (Speed).", m->caseDrive);
        bad++;
    }
    if (m->caseDrive == CaseDrive_Torque && !(m->J_C > 0.0 && isfinite(m->J_C))) {
        model_error(env, "Parameter J_C = %g is out of range: the case inertia must be > 0.", m->J_C);
        bad++;
    }
    if (!(m->J_L > 0.0 && isfinite(m->J_L))) {
        model_error(env, "Parameter J_L = %g is out of range: the left axle inertia must be > 0.", m->J_L);
        bad++;
    }
    if (!(m->J_R > 0.0 && isfinite(m->J_R))) {
        model_error(env, "Parameter J_R = %g is out of range: the right axle inertia must be > 0.", m->J_R);
        bad++;
    }
    if (!isfinite(m->w_d_start) || !isfinite(m->w_C_start)) {
        model_error(env, "Parameters w_C_start = %g, w_d_start = %g must be finite.",
                    m->w_C_start, m->w_d_start);
        bad++;
    }
    if (bad == 0) {
        const WgMesh mesh = wg_mesh(&g, g.T_start);
        if (can_self_lock(&mesh) && m->w_d_start != 0.0) {
            model_error(env, "Parameter w_d_start = %g is out of range: with eta_GW = %g <= 0 "
                        "no sun can drive its worm, so the differential cannot slip; it must "
                        "start locked (w_d_start = 0).", m->w_d_start, mesh.eta_GW);
            bad++;
        }
    }
    return bad;
}

/* Zero the slip (the differential jams or the slip has just reached zero), conserving the
 * angular momentum of case and axles; the kinetic energy it takes is dissipated. */
static void stop_slip(ModelData *m)
{
    const double d = m->w_d, J_sum = m->J_L + m->J_R;
    if (d == 0.0) return;
    if (speed_drive(m)) {
        /* the drive keeps the case speed and supplies the momentum */
        const double w = case_speed(m);
        m->W_in -= (m->J_L - m->J_R) * d * w;
        m->E_loss += 0.5 * J_sum * d * d;
    } else {
        const double J_all = m->J_C + J_sum, w = m->w_C;
        const double w_new = w + (m->J_L - m->J_R) * d / J_all;
        const double before = 0.5 * (m->J_C * w * w + m->J_L * (w + d) * (w + d)
                                     + m->J_R * (w - d) * (w - d));
        m->w_C = w_new;
        m->E_loss += before - 0.5 * J_all * w_new * w_new;
    }
    m->w_d = 0.0;
}

int model_event_update(ModelEnv *env, ModelData *m)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    WgMesh mesh;
    InertiaLine line;
    FrictionCone cone;
    double tau_SL, tau_SR;
    int changed = 0, dir;
    (void)env;
    /* Model Exchange, speed drive: the case state integrates a_case between events and takes
     * the input's value at events only (the host owns the states in Continuous-Time Mode;
     * w_C is declared reinit) */
    if (speed_drive(m) && !m->follow_case_state) m->w_C = m->w_case;
    if (!m->stick_slip) {
        /* the slipping flag follows the mesh power of the evaluation at this point
         * (model.h: m is evaluated when the update is called), switched at the
         * indicator's events */
        const int before = m->slipping;
        const double power = smaller_mesh_power(m);
        m->slipping = before ? !(power < slip_threshold(&g, 1) * (1.0 + SLIP_SLACK))
                             : power > slip_threshold(&g, 0) * (1.0 - SLIP_SLACK);
        return m->slipping != before;
    }
    if (!m->locked && m->w_d * m->slip_dir > 0.0) {  /* slipping on */
        m->slipping = 1;
        return 0;
    }
    mesh = wg_mesh(&g, m->T);
    if (m->w_d != 0.0) {
        stop_slip(m);
        changed = 1;
    }
    line = inertia_line(m);
    cone = friction_cone(&mesh);
    locked_torques(m, &line, &tau_SL, &tau_SR);
    dir = lock_reserve(&cone, tau_SL, tau_SR) >= 0.0 ? 0 : unlock_direction(&cone, tau_SL, tau_SR);
    if (m->locked != (dir == 0) || (dir != 0 && m->slip_dir != dir)) changed = 1;
    m->locked = (dir == 0);
    m->slipping = !m->locked;
    if (dir != 0) m->slip_dir = dir;
    return changed;
}

int model_initialize(ModelEnv *env, ModelData *m)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    m->w_C = speed_drive(m) ? m->w_case : m->w_C_start;
    m->w_d = m->w_d_start;
    m->T = m->T_start;
    m->E_loss = 0.0;
    m->E_heat = 0.0;
    m->W_in = 0.0;
    m->follow_case_state = 0;
    m->stick_slip = wg_reachable_slope_min(&g) <= 0.0;
    m->locked = 0;
    m->slipping = m->w_d != 0.0;   /* the start motion; the update lets the power decide */
    m->slip_dir = m->w_d_start < 0.0 ? -1 : 1;
    if (!m->stick_slip && evaluate(env, m, 0) != 0) return 1;   /* the start's mesh powers */
    return model_event_update(env, m) < 0;
}

int model_begin_step(ModelData *m)
{
    if (!speed_drive(m)) return 0;
    m->w_C = m->w_case;
    m->follow_case_state = 1;
    return 1;
}

static int evaluate(ModelEnv *env, ModelData *m, int warm)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const int thermal = wg_thermal(&g);
    const WgMesh mesh = wg_mesh(&g, m->T);
    const InertiaLine line = inertia_line(m);
    const double d = m->w_d, w_C = case_speed(m);
    WgGear left, right;
    double tau_SL, tau_SR, a_C, a_d, tau_fast, tau_slow, num, den;

    if (m->stick_slip) {
        const FrictionCone cone = friction_cone(&mesh);
        double f_L = 1.0, f_R = 1.0;
        if (m->locked) {
            locked_torques(m, &line, &tau_SL, &tau_SR);
            m->lock_reserve = lock_reserve(&cone, tau_SL, tau_SR);
        } else {
            tau_SL = slip_tau_SL(&mesh, &cone, &line, m->slip_dir, d);
            tau_SR = (line.c - line.aL * tau_SL) / line.aR;
            slip_factors(&cone, m->slip_dir, tau_SL - mesh.mu_SC * d, tau_SR + mesh.mu_SC * d,
                         &f_L, &f_R);
            m->lock_reserve = 0.0;
        }
        wg_gear_with_factor(&mesh, d, tau_SL - mesh.mu_SC * d, f_L, &left);
        wg_gear_with_factor(&mesh, -d, tau_SR + mesh.mu_SC * d, f_R, &right);
    } else {
        CouplingEquation e;
        e.mesh = &mesh;
        e.line = line;
        e.w_d = d;
        if (wg_solve(coupling_residual, &e, warm ? m->last_root : lossless_tau_SL(&mesh, &line, d),
                     fabs(m->tau_case) + fabs(m->tau_left) + fabs(m->tau_right) + 1.0, &tau_SL) != 0) {
            model_error(env, "The worm coupling equation has no solution at w_d = %g rad/s, "
                        "tau_left = %g N.m, tau_right = %g N.m.", d, m->tau_left, m->tau_right);
            return 1;
        }
        m->last_root = tau_SL;
        tau_SR = (line.c - line.aL * tau_SL) / line.aR;
        wg_gear_from_mesh_torque(&mesh, d, tau_SL - mesh.mu_SC * d, &left);
        wg_gear_from_mesh_torque(&mesh, -d, tau_SR + mesh.mu_SC * d, &right);
        m->lock_reserve = 0.0;
    }

    a_d = (m->stick_slip && m->locked) ? 0.0 : slip_acceleration(m, tau_SL, tau_SR);
    if (speed_drive(m)) {
        a_C = m->a_case;
        m->tau_case_drive = m->J_C * a_C - tau_SL - tau_SR;
    } else {
        a_C = (m->tau_case + tau_SL + tau_SR) / m->J_C;
        m->tau_case_drive = m->tau_case;
    }
    m->w_L = w_C + d;
    m->w_R = w_C - d;
    m->w_P = mesh.R_WG * d;
    m->tau_axle_L = -tau_SL;
    m->tau_axle_R = -tau_SR;
    /* slipping: slower over faster axle; not slipping: larger over smaller torque */
    tau_fast = d > 0.0 ? m->tau_axle_L : m->tau_axle_R;
    tau_slow = d > 0.0 ? m->tau_axle_R : m->tau_axle_L;
    if (d != 0.0) {
        num = tau_slow, den = tau_fast;
    } else if (fabs(m->tau_axle_L) >= fabs(m->tau_axle_R)) {
        num = m->tau_axle_L, den = m->tau_axle_R;
    } else {
        num = m->tau_axle_R, den = m->tau_axle_L;
    }
    m->bias_ratio = den != 0.0 ? num / den : 0.0;
    m->P_loss = left.P_loss + right.P_loss;
    m->p_mesh_L = left.p;
    m->p_mesh_R = right.p;
    m->eta_WG_eff = mesh.eta_WG;
    m->eta_GW_eff = mesh.eta_GW;
    m->E_kin = 0.5 * (m->J_C * w_C * w_C + m->J_L * m->w_L * m->w_L + m->J_R * m->w_R * m->w_R);
    m->der_w_C = a_C;
    m->der_w_d = a_d;
    m->der_T = thermal ? (m->P_loss + m->Q_flow) / m->C_th : 0.0;
    m->der_E_loss = m->P_loss;
    m->der_E_heat = thermal ? m->Q_flow : 0.0;
    m->der_W_in = m->tau_case_drive * w_C + m->tau_left * m->w_L + m->tau_right * m->w_R;
    /* >= 0 while the mode holds (model.h). Locked: the friction reserve; slipping: the slip
     * in its direction; smooth: the distance of the smaller mesh power from the threshold
     * where the slipping flag switches, on the side where the flag holds */
    if (!m->stick_slip) {
        const double margin = smaller_mesh_power(m) - slip_threshold(&g, m->slipping);
        m->mode_indicator = m->slipping ? margin : -margin;
    } else {
        m->mode_indicator = m->locked ? m->lock_reserve : d * m->slip_dir;
    }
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

/* ------------------------------------------------------------------ tangent */

/* The tangent of inertia_line: aL, aR are parameters, c moves with the inputs. */
static double inertia_line_tangent(const ModelData *m, const ModelData *dm)
{
    if (speed_drive(m)) return dm->tau_left / m->J_L + dm->tau_right / m->J_R - 2.0 * dm->a_case;
    return 0.5 * m->J_C * (dm->tau_left / m->J_L + dm->tau_right / m->J_R) - dm->tau_case;
}

/* The tangent of a friction factor of the cone: f_hi = 1/eta_WG or f_lo = eta_GW. */
static double cone_factor_tangent(const WgMesh *mesh, const WgMesh *dmesh, int high)
{
    return high ? -dmesh->eta_WG / (mesh->eta_WG * mesh->eta_WG) : dmesh->eta_GW;
}

/* The sun torque tau_SL and its tangent in the mode evaluate is in: smooth (implicit,
 * through the coupling residual), locked (linear) or slipping (the closed form of the
 * piece the root lies on, whose factors vary only with the temperature). */
static void sun_torque_tangent(const ModelData *m, const ModelData *dm, const WgMesh *mesh,
                               const WgMesh *dmesh, const InertiaLine *l, double dc,
                               double tau_SL, double *dtau_SL, double *df_L, double *df_R)
{
    const double d = m->w_d, dd = dm->w_d;
    *df_L = 0.0, *df_R = 0.0;
    if (!m->stick_slip) {
        /* G(tau_SL) = tau_SLm*f_L - tau_SRm*f_R - 2*mu_WC*R^2*w_d = 0: dtau_SL = -dG/G' */
        const double tau_SLm = tau_SL - mesh->mu_SC * d;
        const double tau_SRm = (l->c - l->aL * tau_SL) / l->aR + mesh->mu_SC * d;
        const double dtau_SLm = -mesh->mu_SC * dd, dtau_SRm = dc / l->aR + mesh->mu_SC * dd;
        const double p_L = -tau_SLm * d, p_R = tau_SRm * d;
        const double dfL = wg_mesh_factor_tangent(mesh, dmesh, p_L, -(dtau_SLm * d + tau_SLm * dd));
        const double dfR = wg_mesh_factor_tangent(mesh, dmesh, p_R, dtau_SRm * d + tau_SRm * dd);
        const double f_L = wg_mesh_factor(mesh, p_L, NULL), f_R = wg_mesh_factor(mesh, p_R, NULL);
        CouplingEquation e;
        double slope;
        e.mesh = mesh, e.line = *l, e.w_d = d;
        coupling_residual(&e, tau_SL, &slope);
        *dtau_SL = -(dtau_SLm * f_L + tau_SLm * dfL - dtau_SRm * f_R - tau_SRm * dfR
                     - 2.0 * mesh->mu_WC * mesh->R_WG * mesh->R_WG * dd) / slope;
    } else if (m->locked) {
        const double de = dm->tau_left / m->J_L - dm->tau_right / m->J_R;
        *dtau_SL = (dc + l->aR * m->J_R * de) / (l->aL + l->aR * m->J_R / m->J_L);
    } else {
        /* on its piece: tau_SL*(f_L + f_R*aL/aR) = K + f_L*mu + f_R*(c/aR + mu) */
        const FrictionCone cone = friction_cone(mesh);
        const int s = m->slip_dir;
        const double mu = mesh->mu_SC * d, dmu = mesh->mu_SC * dd;
        const double dK = 2.0 * mesh->mu_WC * mesh->R_WG * mesh->R_WG * dd;
        const double tau_SR = (l->c - l->aL * tau_SL) / l->aR;
        double f_L, f_R;
        slip_factors(&cone, s, tau_SL - mu, tau_SR + mu, &f_L, &f_R);
        *df_L = cone_factor_tangent(mesh, dmesh, (tau_SL - mu) * s < 0.0);
        *df_R = cone_factor_tangent(mesh, dmesh, (tau_SR + mu) * s > 0.0);
        *dtau_SL = (dK + *df_L * mu + f_L * dmu + *df_R * (l->c / l->aR + mu)
                    + f_R * (dc / l->aR + dmu)
                    - tau_SL * (*df_L + *df_R * l->aL / l->aR)) / (f_L + f_R * l->aL / l->aR);
    }
}

int model_tangent(ModelEnv *env, const ModelData *m, ModelData *dm)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const int thermal = wg_thermal(&g);
    const WgMesh mesh = wg_mesh(&g, m->T), dmesh = wg_mesh_tangent(&g, m->T, dm->T);
    const InertiaLine line = inertia_line(m);
    const double dc = inertia_line_tangent(m, dm);
    const double d = m->w_d, dd = dm->w_d, w_C = case_speed(m);
    const double dw_C = (speed_drive(m) && !m->follow_case_state) ? dm->w_case : dm->w_C;
    const double tau_SL = -m->tau_axle_L, tau_SR = -m->tau_axle_R;
    const int locked = m->stick_slip && m->locked;
    double dtau_SL, dtau_SR, df_L, df_R, num, den, dnum, dden;
    WgGear left, right, dleft, dright;
    (void)env;

    sun_torque_tangent(m, dm, &mesh, &dmesh, &line, dc, tau_SL, &dtau_SL, &df_L, &df_R);
    dtau_SR = (dc - line.aL * dtau_SL) / line.aR;
    if (m->stick_slip) {
        /* the factors evaluate used: 1 when locked, else the cone's bounds */
        const FrictionCone cone = friction_cone(&mesh);
        double f_L = 1.0, f_R = 1.0;
        if (!locked) {
            slip_factors(&cone, m->slip_dir, tau_SL - mesh.mu_SC * d, tau_SR + mesh.mu_SC * d,
                         &f_L, &f_R);
        }
        wg_gear_with_factor(&mesh, d, tau_SL - mesh.mu_SC * d, f_L, &left);
        wg_gear_with_factor(&mesh, -d, tau_SR + mesh.mu_SC * d, f_R, &right);
        wg_gear_with_factor_tangent(&mesh, &left, dd, dtau_SL - mesh.mu_SC * dd, df_L, &dleft);
        wg_gear_with_factor_tangent(&mesh, &right, -dd, dtau_SR + mesh.mu_SC * dd, df_R, &dright);
    } else {
        wg_gear_from_mesh_torque(&mesh, d, tau_SL - mesh.mu_SC * d, &left);
        wg_gear_from_mesh_torque(&mesh, -d, tau_SR + mesh.mu_SC * d, &right);
        wg_gear_from_mesh_torque_tangent(&mesh, &dmesh, &left, dd, dtau_SL - mesh.mu_SC * dd, &dleft);
        wg_gear_from_mesh_torque_tangent(&mesh, &dmesh, &right, -dd, dtau_SR + mesh.mu_SC * dd,
                                         &dright);
    }

    dm->der_w_d = locked ? 0.0
        : 0.5 * ((dm->tau_left - dtau_SL) / m->J_L - (dm->tau_right - dtau_SR) / m->J_R);
    if (speed_drive(m)) {
        dm->der_w_C = dm->a_case;
        dm->tau_case_drive = m->J_C * dm->a_case - dtau_SL - dtau_SR;
    } else {
        dm->der_w_C = (dm->tau_case + dtau_SL + dtau_SR) / m->J_C;
        dm->tau_case_drive = dm->tau_case;
    }
    /* dm->w_C stays the seed: the output w_C is the state (Model Exchange, speed drive: the
     * state the host set; the case itself turns at w_case) */
    dm->w_L = dw_C + dd;
    dm->w_R = dw_C - dd;
    dm->w_P = mesh.R_WG * dd;
    dm->tau_axle_L = -dtau_SL;
    dm->tau_axle_R = -dtau_SR;
    /* bias_ratio = num/den on the branch evaluate took: slipping, the slower over the
     * faster axle; not slipping, the larger over the smaller torque */
    if (d != 0.0 ? d < 0.0 : fabs(m->tau_axle_L) >= fabs(m->tau_axle_R)) {
        num = m->tau_axle_L, den = m->tau_axle_R, dnum = dm->tau_axle_L, dden = dm->tau_axle_R;
    } else {
        num = m->tau_axle_R, den = m->tau_axle_L, dnum = dm->tau_axle_R, dden = dm->tau_axle_L;
    }
    dm->bias_ratio = den != 0.0 ? (dnum * den - num * dden) / (den * den) : 0.0;
    dm->P_loss = dleft.P_loss + dright.P_loss;
    dm->p_mesh_L = dleft.p;
    dm->p_mesh_R = dright.p;
    dm->eta_WG_eff = dmesh.eta_WG;
    dm->eta_GW_eff = dmesh.eta_GW;
    dm->E_kin = m->J_C * w_C * dw_C + m->J_L * m->w_L * dm->w_L + m->J_R * m->w_R * dm->w_R;
    dm->der_T = thermal ? (dm->P_loss + dm->Q_flow) / m->C_th : 0.0;
    dm->der_E_loss = dm->P_loss;
    dm->der_E_heat = thermal ? dm->Q_flow : 0.0;
    dm->der_W_in = dm->tau_case_drive * w_C + m->tau_case_drive * dw_C + dm->tau_left * m->w_L
                 + m->tau_left * dm->w_L + dm->tau_right * m->w_R + m->tau_right * dm->w_R;
    return 0;
}

void model_event_indicators(const ModelData *m, double z[])
{
    z[0] = m->mode_indicator;
}

int model_derivatives_state_free(const ModelData *m)
{
    (void)m;  /* the inertias' speeds are states */
    return 0;
}

int model_exact_step(ModelEnv *env, ModelData *m, double h)
{
    (void)env, (void)m, (void)h;
    return 0;  /* no closed form yet: the integrator takes every step */
}
