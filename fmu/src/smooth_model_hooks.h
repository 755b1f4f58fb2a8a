/* The event and step hooks of model.h for a smooth model: no event indicators, no modes,
 * nothing to follow within a step. A model without events includes this once, in its
 * model.c, instead of writing the three empty functions itself. */
#ifndef SMOOTH_MODEL_HOOKS_H
#define SMOOTH_MODEL_HOOKS_H

void model_event_indicators(const ModelData *m, double z[])
{
    (void)m, (void)z;
}

int model_event_update(ModelEnv *env, ModelData *m)
{
    (void)env, (void)m;
    return 0;
}

int model_begin_step(ModelData *m)
{
    (void)m;
    return 0;
}

#endif
