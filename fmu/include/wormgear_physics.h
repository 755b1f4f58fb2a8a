/*
 * The sun-planet worm gear of physics.md, once, for every FMU.
 *
 * Sign convention (as the Modelica Standard Library): every flange torque acts on the gear
 * from outside; power into the gear through a flange is tau*w.
 */
#ifndef WORMGEAR_PHYSICS_H
#define WORMGEAR_PHYSICS_H

#include "model.h"

#define WG_TABLE_CAPACITY 8
#define WG_DEG(x) ((x) * 57.29577951308232)  /* radians to degrees, for messages */

/* The gear parameters as declared in fmu/models/gear_parameters.toml. */
typedef struct {
    double ratio;
    int threadType;
    int frictionModel;
    int frictionParameterization;
    double alpha, lambda, k;
    double eta_WG, eta_GW;
    int nTable;
    const double *T_table, *eta_WG_table, *eta_GW_table;  /* WG_TABLE_CAPACITY each */
    double p_th, mu_WC, mu_SC, C_th, T_start;
} WgParameters;

/* Every model's ModelData has the gear parameter fields under the same names. */
#define WG_PARAMETERS_OF(m)                                                            \
    { (m)->ratio, (m)->threadType, (m)->frictionModel, (m)->frictionParameterization, \
      (m)->alpha, (m)->lambda, (m)->k, (m)->eta_WG, (m)->eta_GW, (m)->nTable,          \
      (m)->T_table, (m)->eta_WG_table, (m)->eta_GW_table,                              \
      (m)->p_th, (m)->mu_WC, (m)->mu_SC, (m)->C_th, (m)->T_start }

/* The outputs and derivatives a one-gear model (SunPlanetWormGear, WormDrive) names
 * alike: linear in the gear's results, the mesh's efficiencies and the input Q_flow, so the
 * same statement stores the values (out = m, gear and mesh at the point) and their
 * tangents (out = the tangent, gear and mesh the tangents). */
#define WG_STORE_GEAR(m, thermal, out, gear, mesh)                                        \
    do {                                                                                  \
        (out)->tau_P = (gear)->tau_P;                                                     \
        (out)->tau_C = (gear)->tau_C;                                                     \
        (out)->P_loss = (gear)->P_loss;                                                   \
        (out)->p_mesh = (gear)->p;                                                        \
        (out)->f_mesh = (gear)->f;                                                        \
        (out)->eta_WG_eff = (mesh)->eta_WG;                                               \
        (out)->eta_GW_eff = (mesh)->eta_GW;                                               \
        (out)->der_T = (thermal) ? ((gear)->P_loss + (out)->Q_flow) / (m)->C_th : 0.0;    \
        (out)->der_E_loss = (gear)->P_loss;                                               \
        (out)->der_E_heat = (thermal) ? (out)->Q_flow : 0.0;                              \
    } while (0)

/* What the mesh law needs at one temperature. */
typedef struct {
    double R_WG;    /* signed ratio: +R right-hand, -R left-hand */
    double eta_WG;  /* worm-to-sun efficiency in effect */
    double eta_GW;  /* sun-to-worm efficiency in effect (< 0: self-locking) */
    double p_th, mu_WC, mu_SC;
} WgMesh;

/* One gear's flange torques and losses. */
typedef struct {
    double w_rel;   /* sun speed relative to the carrier, w_S - w_C = w_P/R_WG */
    double tau_Sm, tau_Pm;  /* mesh parts of the sun and worm torques */
    double tau_S, tau_P, tau_C;
    double p, f;    /* mesh power indicator and smooth efficiency factor */
    double P_loss;  /* p*(f - 1) + viscous, >= 0 */
} WgGear;

/* 0 if the parameters in effect are valid; otherwise logs each problem, returns nonzero. */
int wg_validate(ModelEnv *env, const WgParameters *g);
int wg_thermal(const WgParameters *g);  /* 1 if the thermal model is on */
double wg_signed_ratio(const WgParameters *g);
void wg_geometry_efficiencies(double alpha, double lambda, double k,
                              double *eta_WG, double *eta_GW);
double wg_interpolate_held(const double *x, const double *y, int n, double xq);
WgMesh wg_mesh(const WgParameters *g, double T);

/* Smooth efficiency factor f(p) and its derivative df/dp. */
double wg_mesh_factor(const WgMesh *mesh, double p, double *df_dp);
/*
 * Smallest slope d(p*f)/dp of the smooth law over all p: the least rate at which the
 * torque the mesh passes on grows with the torque it carries. Where it is positive the
 * mesh torques of the benches are unique (docs/physics.md, "Well-posedness"); it does
 * not depend on p_th. wg_reachable_slope_min takes it over every efficiency pair the
 * friction model can reach (each point and segment of the temperature tables).
 */
double wg_mesh_slope_min(double eta_WG, double eta_GW);
double wg_reachable_slope_min(const WgParameters *g);

/*
 * Saturation of the smooth law, for closed-form steps: 1 if f(p) equals f(p_ref) to the
 * last bit because both lie on the same saturated branch (|4*p/p_th| >= 20, where tanh
 * rounds to +-1, with one sign), or because f = 1 for every p (no meshing losses).
 */
int wg_mesh_same_limit(const WgMesh *mesh, double p_ref, double p);

/*
 * Integrals of the linear ODE d' = a + lambda*d, d(0) = 0 over [0, h], for z = lambda*h:
 * d(h) = a*h*phi1, the integral of d is a*h^2*phi2 and that of d^2 is a^2*h^3*psi, where
 * phi1 = (e^z - 1)/z, phi2 = (e^z - 1 - z)/z^2, psi = the mean of s^2*phi1(z*s)^2 over
 * s in [0, 1] (1, 1/2, 1/3 at z = 0). Series near z = 0, so accurate to round-off for
 * every z; overflow gives inf.
 */
void wg_linear_ode_integrals(double z, double *phi1, double *phi2, double *psi);

/* The gear with worm speed, carrier speed and sun torque given (explicit). */
void wg_gear_from_sun_torque(const WgMesh *mesh, double w_P, double w_C, double tau_S,
                             WgGear *out);
/* The gear with the relative sun speed and the sun mesh torque given. */
void wg_gear_from_mesh_torque(const WgMesh *mesh, double w_rel, double tau_Sm, WgGear *out);
/* The same with the mesh factor f given (the stick/slip limit of the law). */
void wg_gear_with_factor(const WgMesh *mesh, double w_rel, double tau_Sm, double f, WgGear *out);

/*
 * Tangents (forward-mode derivatives) of the functions above, for the exact Jacobians of
 * model_tangent: each takes the point's values and a direction of its arguments and
 * returns the directional derivative of its results. A tangent WgMesh or WgGear holds in
 * every field the derivative of that field.
 */
double wg_interpolate_held_slope(const double *x, const double *y, int n, double xq);
WgMesh wg_mesh_tangent(const WgParameters *g, double T, double dT);
double wg_mesh_factor_tangent(const WgMesh *mesh, const WgMesh *dmesh, double p, double dp);
void wg_gear_with_factor_tangent(const WgMesh *mesh, const WgGear *gear, double dw_rel,
                                 double dtau_Sm, double df, WgGear *dgear);
void wg_gear_from_mesh_torque_tangent(const WgMesh *mesh, const WgMesh *dmesh, const WgGear *gear,
                                      double dw_rel, double dtau_Sm, WgGear *dgear);
void wg_gear_from_sun_torque_tangent(const WgMesh *mesh, const WgMesh *dmesh, const WgGear *gear,
                                     double dw_P, double dtau_S, WgGear *dgear);

/* 0 if every Real output is finite; otherwise logs the first that is not, returns 1.
 * The models end model_evaluate with it, so an overflow is an error, never a result. */
int wg_outputs_finite(ModelEnv *env, const ModelData *m);

/* Scalar equation g(x) = 0 with its derivative, for wg_solve. */
typedef double (*WgResidual)(void *context, double x, double *dg_dx);
/*
 * Safeguarded Newton: brackets a root starting from x0 (scale: a typical |x|), then
 * Newton steps kept inside the bracket, bisection where Newton fails. Converged when the
 * step is below 1e-15 relative (round-off). Returns 0 and sets *x on success. The result
 * depends on x0 and g only: callers pass an x0 computed from the same state and inputs
 * (never a previous solution), so derivatives are a function of state and inputs.
 */
int wg_solve(WgResidual g, void *context, double x0, double scale, double *x);

#endif
