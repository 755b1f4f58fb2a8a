/*
 * The contract between the shared FMI 2.0 layer (fmu/src/fmi2_layer.c) and one model.
 *
 * Per FMU the build generates, from the model's declaration (fmu/models/<Name>/model.toml):
 *   model_data.h  - MODEL_IDENTIFIER, INSTANTIATION_TOKEN, NX, the ModelData struct
 *                   (one field per declared variable, plus the declared internal fields),
 *                   the contiguous value-reference enum (vr_<name>) in XML order
 *   model_data.c  - MODEL_VARIABLES[] (one row per scalar FMI variable),
 *                   model_set_start_values() and the state accessors below
 * and the hand-written fmu/models/<Name>/model.c implements validate, initialize, evaluate.
 *
 * ModelData holds values only (no pointers), so an FMU state is a plain copy of it. Besides
 * the model's own fields it has those of the FMI layer's parameters, declared once for every
 * model in fmu/models/solver_parameters.toml:
 *   int fixedSteps   0: the adaptive co-simulation integrator; N >= 1: N fixed steps
 */
#ifndef WORMGEAR_MODEL_H
#define WORMGEAR_MODEL_H

#include <stddef.h>

typedef enum { VT_REAL, VT_INTEGER, VT_BOOLEAN, VT_ENUMERATION } VariableType;
typedef enum { CA_PARAMETER, CA_CALCULATED_PARAMETER, CA_INPUT, CA_OUTPUT, CA_LOCAL } Causality;
typedef enum { VA_CONSTANT, VA_FIXED, VA_TUNABLE, VA_DISCRETE, VA_CONTINUOUS } Variability;

typedef struct {
    const char *name;       /* FMI name, e.g. "T_table[2]" */
    unsigned int vr;        /* value reference, equals the row index */
    VariableType type;      /* VT_REAL: double field; others: int field */
    Causality causality;
    Variability variability;
    size_t offset;          /* byte offset of the scalar inside ModelData */
    int is_state;           /* 1 for a continuous state, 0 otherwise */
    int is_derivative;      /* 1 for der(x) of a state */
} VariableInfo;

/* Opaque handle of the FMI layer, passed to the model for error messages. */
typedef struct ModelEnv ModelEnv;

/* Implemented by the FMI layer: logs an error under category logStatusError. */
void model_error(ModelEnv *env, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Implemented by the FMI layer: an informational message under category logEvents (which
 * law a model runs, a mode it starts in); dropped inside an integrator's trial stages. */
void model_info(ModelEnv *env, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

#include "model_data.h"

/* Generated: the variable table (N_VARIABLES rows, row i has vr == i) and start values. */
extern const VariableInfo MODEL_VARIABLES[];
void model_set_start_values(ModelData *m);

/* Generated: the byte offsets inside ModelData of the N_REAL_INPUTS Real inputs. */
extern const size_t MODEL_REAL_INPUTS[];
/* Generated: the byte offsets inside ModelData of the N_REAL_OUTPUTS Real outputs. */
extern const size_t MODEL_REAL_OUTPUTS[];

/* Generated: the NX continuous states in declaration order. */
void model_get_states(const ModelData *m, double x[]);
void model_set_states(ModelData *m, const double x[]);
void model_get_nominals(const ModelData *m, double nominal[]);
void model_get_derivatives(const ModelData *m, double dx[]);  /* valid after model_evaluate */

/*
 * Hand-written per model. Return 0 on success; on failure call model_error (naming the
 * parameter or the cause and the allowed range) and return nonzero.
 */
int model_validate(ModelEnv *env, const ModelData *m);   /* parameters, at exit init */
int model_initialize(ModelEnv *env, ModelData *m);       /* states from start parameters */
/* From parameters, inputs and states: every output, local and derivative field. The
 * result is a function of them alone (no warm start), as Model Exchange requires. */
int model_evaluate(ModelEnv *env, ModelData *m);
/* The same for an integrator's trial stage: may start an inner solve from the previous
 * evaluation's solution, so it agrees with model_evaluate to round-off, not bit for bit.
 * The co-simulation integrator uses it between its cold evaluations at accepted points. */
int model_evaluate_trial(ModelEnv *env, ModelData *m);
/* 1 if, with these parameters, no derivative depends on a state: a co-simulation step
 * with held inputs is then one exact Euler step (the co-simulation solver's fast path). */
int model_derivatives_state_free(const ModelData *m);
/* A closed-form co-simulation step of size h > 0 with the inputs held, where the model has
 * one (the co-simulation solver tries it before integrating). On entry m is evaluated at
 * its states. Returns 1 if the closed form holds over the whole step, proved for the whole
 * step (its regime's conditions at both ends and at every interior extremum), and gives the
 * exact solution to round-off: m then holds the states at the end, evaluated there (and,
 * for a hybrid model, in the same mode). Returns 0 otherwise, m as on entry. */
int model_exact_step(ModelEnv *env, ModelData *m, double h);

/*
 * Hybrid models (NZ > 0 mode indicators, declared in model.toml). Between events the
 * discrete fields of ModelData (modes) are frozen; the indicators are continuous there
 * and an event is due where one of them changes sign. Every indicator is >= 0 while the
 * current mode is valid, so z < 0 means the mode has become inconsistent with the states
 * and inputs (Model Exchange requests a step event then, whether or not the indicators are
 * declared to the host: NZ_DECLARED is NZ or 0).
 *   model_event_indicators: the NZ indicators (valid after model_evaluate);
 *   model_event_update: at an event (and after initialization) make the discrete fields
 *     consistent with the states and inputs; may reset states. Called with the fields
 *     evaluated at the current states and inputs (after model_evaluate). Returns 1 if it changed a
 *     mode or a state, 0 if nothing, -1 on failure (after model_error).
 *   model_begin_step: called at the start of every co-simulation step, after the host set
 *     the inputs (a hook for inputs that the step must follow, such as a prescribed
 *     speed). Returns 1 if it changed a field the evaluation reads, else 0.
 */
void model_event_indicators(const ModelData *m, double z[]);
int model_event_update(ModelEnv *env, ModelData *m);
int model_begin_step(ModelData *m);

/*
 * Exact directional derivative of model_evaluate at the point m (evaluated, its modes
 * frozen): on entry the state and input fields of dm hold a direction (the seed) and its
 * other fields are zero; on return every output and state-derivative field of dm holds
 * the derivative of that variable along the direction (a state output keeps its seed).
 * Analytic, forward mode: implicit solves are differentiated through their residuals.
 * Returns 0, or nonzero after model_error.
 */
int model_tangent(ModelEnv *env, const ModelData *m, ModelData *dm);

#endif
