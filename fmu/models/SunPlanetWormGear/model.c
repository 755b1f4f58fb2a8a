/* SunPlanetWormGear: the massless gear with worm and carrier speeds and sun torque given. */
#include <math.h>
#include "wormgear_physics.h"

int model_validate(ModelEnv *env, const ModelData *m)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    return wg_validate(env, &g);
}

int model_initialize(ModelEnv *env, ModelData *m)
{
    (void)env;
    m->T = m->T_start;
    m->E_loss = 0.0;
    m->E_heat = 0.0;
    return 0;
}

int model_evaluate(ModelEnv *env, ModelData *m)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const int thermal = wg_thermal(&g);
    const WgMesh mesh = wg_mesh(&g, m->T);
    WgGear gear;
    wg_gear_from_sun_torque(&mesh, m->w_P, m->w_C, m->tau_S, &gear);
    m->w_S = m->w_C + gear.w_rel;
    m->tau_P = gear.tau_P;
    m->tau_C = gear.tau_C;
    m->P_loss = gear.P_loss;
    m->p_mesh = gear.p;
    m->f_mesh = gear.f;
    m->eta_WG_eff = mesh.eta_WG;
    m->eta_GW_eff = mesh.eta_GW;
    m->der_T = thermal ? (gear.P_loss + m->Q_flow) / m->C_th : 0.0;
    m->der_E_loss = gear.P_loss;
    m->der_E_heat = thermal ? m->Q_flow : 0.0;
    return wg_outputs_finite(env, m);
}

/* The tangent of model_evaluate: explicit, the chain rule through the gear. */
int model_tangent(ModelEnv *env, const ModelData *m, ModelData *dm)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const int thermal = wg_thermal(&g);
    const WgMesh mesh = wg_mesh(&g, m->T), dmesh = wg_mesh_tangent(&g, m->T, dm->T);
    WgGear gear, dgear;
    (void)env;
    wg_gear_from_sun_torque(&mesh, m->w_P, m->w_C, m->tau_S, &gear);
    wg_gear_from_sun_torque_tangent(&mesh, &dmesh, &gear, dm->w_P, dm->tau_S, &dgear);
    dm->w_S = dm->w_C + dgear.w_rel;
    dm->tau_P = dgear.tau_P;
    dm->tau_C = dgear.tau_C;
    dm->P_loss = dgear.P_loss;
    dm->p_mesh = dgear.p;
    dm->f_mesh = dgear.f;
    dm->eta_WG_eff = dmesh.eta_WG;
    dm->eta_GW_eff = dmesh.eta_GW;
    dm->der_T = thermal ? (dgear.P_loss + dm->Q_flow) / m->C_th : 0.0;
    dm->der_E_loss = dgear.P_loss;
    dm->der_E_heat = thermal ? dm->Q_flow : 0.0;
    return 0;
}

int model_evaluate_trial(ModelEnv *env, ModelData *m)
{
    return model_evaluate(env, m);   /* explicit: nothing to start from */
}

int model_derivatives_state_free(const ModelData *m)
{
    /* With speeds and torque as inputs only the temperature, through the efficiency
     * tables, feeds a state back into the derivatives. */
    return m->frictionModel != FrictionModel_TemperatureDependentEfficiency;
}

#include "smooth_model_hooks.h"   /* no events, no modes */
