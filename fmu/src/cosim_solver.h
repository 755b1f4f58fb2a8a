/*
 * The co-simulation integrator of the FMI layer: advances the continuous states of one
 * model over one communication step, with the inputs held constant.
 *
 *  - Dormand-Prince 5(4), explicit, for non-stiff motion (exact for polynomial solutions of
 *    degree <= 4, so constant-acceleration and constant-power cases cost one step);
 *  - SDIRK4 (Hairer-Wanner, gamma = 1/4: L-stable, stiffly accurate, order 4 with an
 *    embedded order 3), with a difference Jacobian, where the motion is stiff (a creeping
 *    self-locking gear, a Torsen holding torque at a small p_th). The explicit method
 *    detects stiffness (its step is held by stability, h*|lambda| > 3.25, for 15 steps in
 *    a row) and hands over; the implicit one hands back once h*|J| < 2 for 20 steps;
 *  - state events of hybrid models (NZ > 0): located by bisection on the step size to
 *    1e-12 relative time, then model_event_update switches the modes;
 *  - for real-time use, a fixed number of steps of SDIRK2 instead (Alexander's two-stage
 *    method: order 2, L-stable), its stages solved by Newton's method with the exact
 *    Jacobian (model_tangent) and at most COSIM_FIXED_NEWTON updates: no error control, no
 *    rejected step, no event location (a mode change is taken at the end of the internal
 *    step in which it shows), so the work of a step has a bound known in advance
 *    (COSIM_FIXED_EVALUATIONS).
 *
 * Private to fmu/src: used by fmi2_layer.c only. Depends on the model contract (model.h)
 * and on nothing else, so it can be read and tested on its own.
 */
#ifndef WORMGEAR_COSIM_SOLVER_H
#define WORMGEAR_COSIM_SOLVER_H

#include "model.h"

/* Tolerance of the error control, |error_i| <= tol*(nominal_i + |x_i|): the host's
 * (fmi2SetupExperiment, fmi3EnterInitializationMode), this one when it gives none. */
#define COSIM_DEFAULT_TOLERANCE 1.0e-10
/* The range accepted from a host: tighter than the floor is not reachable in double
 * precision (it is raised to the floor), 1 and above is no tolerance. */
#define COSIM_TOLERANCE_FLOOR 1.0e-14
#define COSIM_TOLERANCE_MAX 1.0

/* Largest fixed internal step count of the real-time method (parameter fixedSteps). */
#define COSIM_FIXED_STEPS_MAX 10000

/* Newton updates per stage of the real-time method, at most. */
#define COSIM_FIXED_NEWTON 3

/* The most model evaluations (model_evaluate and its trial form) of one communication
 * step in the real-time method: per internal step COSIM_FIXED_NEWTON + 1 per stage, 1 at
 * its end and 1 at a mode change; and the most Jacobians (NX directional derivatives each):
 * per internal step one at its start and one per further Newton update of each stage. */
#define COSIM_FIXED_EVALUATIONS(steps) ((2L * (COSIM_FIXED_NEWTON + 1) + 2) * (steps))
#define COSIM_FIXED_JACOBIANS(steps) ((2L * COSIM_FIXED_NEWTON - 1) * (steps))

/* Upper bound on internal steps (accepted + rejected) within one communication step. */
#define COSIM_MAX_STEPS 1000000L

#define COSIM_NZ (NZ > 0 ? NZ : 1)

/* Outcome of cosim_integrate(). */
typedef enum {
    COSIM_OK = 0,          /* reached t_end */
    COSIM_MODEL_FAILED,    /* model_evaluate failed and a smaller step did not help */
    COSIM_STEP_UNDERFLOW,  /* the step size fell below what the time resolution allows */
    COSIM_TOO_MANY_STEPS,  /* COSIM_MAX_STEPS internal steps without reaching t_end */
    COSIM_NOT_FINITE,      /* derivatives not finite at the start point */
    COSIM_DIVERGED         /* the real-time method gave states or a Jacobian not finite */
} CosimResult;

/* How the integrator runs; set by the FMI layer from the host's settings. */
typedef struct {
    double tolerance;     /* relative and (times the nominal) absolute error tolerance */
    int fixed_steps;      /* 0: adaptive, error-controlled; N >= 1: N steps of SDIRK2 */
} CosimConfig;

/* Scratch memory of one instance (values only; not part of an FMU state). */
typedef struct {
    double rtol, atol;    /* of the current call */
    long n_evaluations;   /* counters of the current call */
    long n_tangents;
    ModelData seed;       /* direction of a model_tangent call */
    double k[7][NX];      /* explicit stages; k[0] at the step start, k[6] at its end */
    double y0[NX];        /* states at the start of the current internal step */
    double y1[NX];        /* solution of the current internal step */
    double ys[NX];        /* stage states */
    double nominal[NX];   /* nominal values, for the absolute tolerance */
    double jac[NX][NX];   /* implicit method: difference Jacobian at y0 */
    double lu[NX][NX];    /* LU factors of I - h*gamma*J */
    int piv[NX];
    double stage[5][NX];  /* implicit stage derivatives */
    double z0[COSIM_NZ];  /* event indicators at y0 */
    double z1[COSIM_NZ];  /* event indicators at y1 */
} CosimWork;

/* Diagnostics of a call, for the layer's log messages. */
typedef struct {
    double t_reached;     /* time of the last accepted internal step (t_end on success) */
    double h_last;        /* last internal step size tried */
    long n_accepted;
    long n_rejected;
    long n_events;        /* state events handled */
    long n_evaluations;   /* model evaluations (model_evaluate and the trial form) */
    long n_tangents;      /* directional derivatives (model_tangent) for Jacobians */
    int bad_state;        /* COSIM_NOT_FINITE: index of the offending derivative */
} CosimReport;

/*
 * Advance the states of m from t0 over span (> 0) to t0 + span. Any positive span is taken,
 * however small against t0 (then t0 + span may round to t0: the states still advance).
 *
 * Precondition: m has been evaluated (model_evaluate) at its current states and its
 * parameters are valid. On COSIM_OK, m holds the states at t0 + span and has been
 * evaluated there. On failure m holds the states at report->t_reached, evaluated there when possible
 * (then *consistent is set to 1, else 0).
 *
 * config: the tolerance and the method (fixed_steps > 0: the real-time method, which
 * ignores the tolerance, *h_hint and *stiff).
 * *h_hint: on entry the step size proposed by the previous call (<= 0: none, the first
 * trial is the whole interval); on return the proposal for the next call.
 * *stiff: on entry the method to start with (0 explicit, 1 implicit); on return the one
 * in use at the end. Both belong to the FMU state, so a step depends on nothing else.
 */
CosimResult cosim_integrate(ModelEnv *env, ModelData *m, double t0, double span,
                            const CosimConfig *config, double *h_hint, int *stiff, int *streak,
                            CosimWork *w, CosimReport *report, int *consistent);

#endif
