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

/* Every output and derivative is linear in the gear's results and the inputs w_C, Q_flow:
 * one assignment serves the values (out = m) and their tangents (out = the tangent). */
static void store(const ModelData *m, int thermal, ModelData *out, const WgGear *gear,
                  const WgMesh *mesh)
{
    out->w_S = out->w_C + gear->w_rel;
    WG_STORE_GEAR(m, thermal, out, gear, mesh);
}

int model_evaluate(ModelEnv *env, ModelData *m)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const WgMesh mesh = wg_mesh(&g, m->T);
    WgGear gear;
    wg_gear_from_sun_torque(&mesh, m->w_P, m->w_C, m->tau_S, &gear);
    store(m, wg_thermal(&g), m, &gear, &mesh);
    return wg_outputs_finite(env, m);
}

/* The tangent of model_evaluate: explicit, the chain rule through the gear and store. */
int model_tangent(ModelEnv *env, const ModelData *m, ModelData *dm)
{
    const WgParameters g = WG_PARAMETERS_OF(m);
    const WgMesh mesh = wg_mesh(&g, m->T), dmesh = wg_mesh_tangent(&g, m->T, dm->T);
    WgGear gear, dgear;
    (void)env;
    wg_gear_from_sun_torque(&mesh, m->w_P, m->w_C, m->tau_S, &gear);
    wg_gear_from_sun_torque_tangent(&mesh, &dmesh, &gear, dm->w_P, dm->tau_S, &dgear);
    store(m, wg_thermal(&g), dm, &dgear, &dmesh);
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

int model_exact_step(ModelEnv *env, ModelData *m, double h)
{
    (void)env, (void)m, (void)h;
    return 0;  /* the state-free path of the co-simulation solver is exact already */
}

#include "smooth_model_hooks.h"   /* no events, no modes */
