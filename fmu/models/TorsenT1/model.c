/*
 * TorsenT1: two sun-planet worm gears on one case (the carrier of both). Sun L drives the
 * left axle, sun R the right; the worms are coupled 1:1 reversing, so w_P,R = -w_P,L and,
 * with massless worms and a lossless coupling, both worm torques are equal.
 * With w_d = (w_L - w_R)/2 the suns turn at +w_d and -w_d relative to the case.
 *
 * The inertias give one linear relation aL*tau_SL + aR*tau_SR = c between the sun torques;
 * the worm coupling gives the nonlinear one, solved for tau_SL:
 *   tau_SLm*f(p_L) - tau_SRm*f(p_R) - 2*mu_WC*R^2*w_d = 0.
 */
#include <math.h>
#include "wormgear_physics.h"

typedef struct {
    const WgMesh *mesh;
    double w_d, aL, aR, c;
} CouplingEquation;

static double coupling_residual(void *context, double tau_SL, double *dg_dx)
{
    const CouplingEquation *e = (const CouplingEquation *)context;
    const WgMesh *mesh = e->mesh;
    const double tau_SR = (e->c - e->aL * tau_SL) / e->aR;
    const double tau_SLm = tau_SL - mesh->mu_SC * e->w_d, tau_SRm = tau_SR + mesh->mu_SC * e->w_d;
    const double p_L = -tau_SLm * e->w_d, p_R = tau_SRm * e->w_d;
    double dfL, dfR;
    const double f_L = wg_mesh_factor(mesh, p_L, &dfL), f_R = wg_mesh_factor(mesh, p_R, &dfR);
    if (dg_dx) *dg_dx = f_L + p_L * dfL + (e->aL / e->aR) * (f_R + p_R * dfR);
    return tau_SLm * f_L - tau_SRm * f_R - 2.0 * mesh->mu_WC * mesh->R_WG * mesh->R_WG * e->w_d;
}

static int speed_drive(const ModelData *m)
{
    return m->caseDrive == CaseDrive_Speed;
}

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
    return bad;
}

int model_initialize(ModelEnv *env, ModelData *m)
{
    (void)env;
    m->w_C = speed_drive(m) ? m->w_case : m->w_C_start;
    m->w_d = m->w_d_start;
    m->T = m->T_start;
    m->E_loss = 0.0;
    m->E_heat = 0.0;
    m->W_in = 0.0;
    m->tau_SL_guess = 0.0;
    return 0;
}

int model_evaluate(ModelEnv *env, ModelData *m)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const int thermal = wg_thermal(&g);
    const WgMesh mesh = wg_mesh(&g, m->T);
    const double d = m->w_d;
    CouplingEquation e;
    WgGear left, right;
    double tau_SL, tau_SR, a_C, a_d, tau_fast, tau_slow;

    if (speed_drive(m)) {
        /* The case follows the input; its state only mirrors it. */
        m->w_C = m->w_case;
        e.aL = 1.0 / m->J_L;
        e.aR = 1.0 / m->J_R;
        e.c = m->tau_left / m->J_L + m->tau_right / m->J_R - 2.0 * m->a_case;
    } else {
        e.aL = 1.0 + m->J_C / (2.0 * m->J_L);
        e.aR = 1.0 + m->J_C / (2.0 * m->J_R);
        e.c = 0.5 * m->J_C * (m->tau_left / m->J_L + m->tau_right / m->J_R) - m->tau_case;
    }
    e.mesh = &mesh;
    e.w_d = d;
    if (wg_solve(coupling_residual, &e, m->tau_SL_guess,
                 fabs(m->tau_case) + fabs(m->tau_left) + fabs(m->tau_right) + 1.0, &tau_SL) != 0) {
        model_error(env, "The worm coupling equation has no solution at w_d = %g rad/s, "
                    "tau_left = %g N.m, tau_right = %g N.m.", d, m->tau_left, m->tau_right);
        return 1;
    }
    m->tau_SL_guess = tau_SL;
    tau_SR = (e.c - e.aL * tau_SL) / e.aR;
    wg_gear_from_mesh_torque(&mesh, d, tau_SL - mesh.mu_SC * d, &left);
    wg_gear_from_mesh_torque(&mesh, -d, tau_SR + mesh.mu_SC * d, &right);

    a_d = 0.5 * ((m->tau_left - tau_SL) / m->J_L - (m->tau_right - tau_SR) / m->J_R);
    if (speed_drive(m)) {
        a_C = m->a_case;
        m->tau_case_drive = m->J_C * a_C - tau_SL - tau_SR;
    } else {
        a_C = (m->tau_case + tau_SL + tau_SR) / m->J_C;
        m->tau_case_drive = m->tau_case;
    }
    m->w_L = m->w_C + d;
    m->w_R = m->w_C - d;
    m->w_P = mesh.R_WG * d;
    m->tau_axle_L = -tau_SL;
    m->tau_axle_R = -tau_SR;
    tau_fast = d > 0.0 ? m->tau_axle_L : m->tau_axle_R;
    tau_slow = d > 0.0 ? m->tau_axle_R : m->tau_axle_L;
    m->bias_ratio = (d == 0.0 || tau_fast == 0.0) ? 1.0 : tau_slow / tau_fast;
    m->P_loss = left.P_loss + right.P_loss;
    m->p_mesh_L = left.p;
    m->p_mesh_R = right.p;
    m->eta_WG_eff = mesh.eta_WG;
    m->eta_GW_eff = mesh.eta_GW;
    m->E_kin = 0.5 * (m->J_C * m->w_C * m->w_C + m->J_L * m->w_L * m->w_L + m->J_R * m->w_R * m->w_R);
    m->der_w_C = a_C;
    m->der_w_d = a_d;
    m->der_T = thermal ? (m->P_loss + m->Q_flow) / m->C_th : 0.0;
    m->der_E_loss = m->P_loss;
    m->der_E_heat = thermal ? m->Q_flow : 0.0;
    m->der_W_in = m->tau_case_drive * m->w_C + m->tau_left * m->w_L + m->tau_right * m->w_R;
    return wg_outputs_finite(env, m);
}

int model_derivatives_state_free(const ModelData *m)
{
    (void)m;  /* the inertias' speeds are states */
    return 0;
}
