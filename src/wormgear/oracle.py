"""The Python oracle: physics.md written once more, in numpy, sharing no code with the C
physics or the Modelica package. The tests measure both against it.

Conventions of physics.md: every flange torque acts on the gear from outside, power into
the gear is tau*w, w_P is the worm speed relative to the carrier.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

RIGHT_HAND, LEFT_HAND = 1, 2
NO_MESHING_LOSSES, CONSTANT_EFFICIENCY, TEMPERATURE_DEPENDENT = 1, 2, 3
GEOMETRY, EFFICIENCIES = 1, 2
CASE_TORQUE, CASE_SPEED = 1, 2


@dataclasses.dataclass
class GearParameters:
    """The gear parameters of the FMUs and of WormGear.Components.SunPlanetWormGear."""
    ratio: float = 25.0
    threadType: int = RIGHT_HAND
    frictionModel: int = CONSTANT_EFFICIENCY
    frictionParameterization: int = EFFICIENCIES
    alpha: float = math.radians(20.0)
    lambda_: float = math.radians(10.0)   # 'lambda' in the FMUs and in Modelica
    k: float = 0.08
    eta_WG: float = 0.9
    eta_GW: float = 0.7
    T_table: tuple = (253.15, 293.15, 373.15)
    eta_WG_table: tuple = (0.8, 0.9, 0.92)
    eta_GW_table: tuple = (0.6, 0.75, 0.8)
    p_th: float = 1.0
    mu_WC: float = 0.0
    mu_SC: float = 0.0
    C_th: float = 500.0
    T_start: float = 293.15

    def fmu_start_values(self) -> dict:
        """The same parameters as FMU start values (names as in the model descriptions)."""
        values = {name: getattr(self, name) for name in (
            "ratio", "threadType", "frictionModel", "frictionParameterization", "alpha", "k",
            "eta_WG", "eta_GW", "p_th", "mu_WC", "mu_SC", "C_th", "T_start")}
        values["lambda"] = self.lambda_
        values["nTable"] = len(self.T_table)
        for name in ("T_table", "eta_WG_table", "eta_GW_table"):
            for i, v in enumerate(getattr(self, name), start=1):
                values[f"{name}[{i}]"] = v
        return values

    @property
    def thermal(self) -> bool:
        return self.frictionModel == TEMPERATURE_DEPENDENT


def r_wg(p: GearParameters) -> float:
    """Signed ratio: +R for a right-hand worm, -R for a left-hand one."""
    return p.ratio if p.threadType == RIGHT_HAND else -p.ratio


def geometry_efficiencies(alpha, lam, k):
    """Worm-to-gear and gear-to-worm efficiencies of a thread with friction k."""
    ca, tl = np.cos(alpha), np.tan(lam)
    return (ca - k * tl) / (ca + k / tl), (ca - k / tl) / (ca + k * tl)


def efficiencies(p: GearParameters, T=None):
    """(eta_WG, eta_GW) in effect at temperature T."""
    if p.frictionModel == NO_MESHING_LOSSES:
        return 1.0, 1.0
    if p.frictionModel == CONSTANT_EFFICIENCY:
        if p.frictionParameterization == GEOMETRY:
            return tuple(float(v) for v in geometry_efficiencies(p.alpha, p.lambda_, p.k))
        return p.eta_WG, p.eta_GW
    T = p.T_start if T is None else T
    # np.interp holds the end values beyond the table, as physics.md asks.
    return (np.interp(T, p.T_table, p.eta_WG_table), np.interp(T, p.T_table, p.eta_GW_table))


def mesh_factor(p_mesh, eta_WG, eta_GW, p_th):
    """f(p) of the smooth efficiency law; R_WG*tau_Pm = -tau_Sm*f."""
    A = 1.0 / eta_WG - 1.0
    B = 1.0 - eta_GW
    h = np.tanh(4.0 * np.asarray(p_mesh, dtype=float) / p_th)
    return 1.0 + 0.5 * ((A + B) * h + (A - B) * h * h)


def _mesh_factor_scalar(p_mesh: float, eta_WG: float, eta_GW: float, p_th: float) -> float:
    """mesh_factor for one float (math instead of numpy: the root searches call it often)."""
    A, B = 1.0 / eta_WG - 1.0, 1.0 - eta_GW
    h = math.tanh(4.0 * p_mesh / p_th)
    return 1.0 + 0.5 * ((A + B) * h + (A - B) * h * h)


def mesh_slope_min(eta_WG, eta_GW):
    """min over p of d(p*f)/dp, the least slope of the torque a mesh passes on; the mesh
    torques of benches with inertias are unique where it is large enough
    (docs/physics.md, "Well-posedness"). Independent of p_th: evaluated on a dense grid of
    u = 4*p/p_th, refined around its minimum, with the tails' limits eta_GW and 1/eta_WG."""
    A, B = 1.0 / eta_WG - 1.0, 1.0 - eta_GW

    def slope(u):
        h = np.tanh(u)
        return 1.0 + 0.5 * ((A + B) * h + (A - B) * h * h) + u * (0.5 * (A + B) + (A - B) * h) * (1.0 - h * h)

    u = np.linspace(-20.0, 20.0, 40001)
    g = slope(u)
    i = int(np.argmin(g))
    fine = np.linspace(u[max(i - 1, 0)], u[min(i + 1, len(u) - 1)], 20001)
    return float(min(g.min(), slope(fine).min(), eta_GW, 1.0 / eta_WG))


def reachable_slope_min(p: GearParameters) -> float:
    """mesh_slope_min over every efficiency pair the friction model can reach."""
    if p.frictionModel != TEMPERATURE_DEPENDENT:
        return mesh_slope_min(*(float(e) for e in efficiencies(p)))
    w = np.linspace(0.0, 1.0, 17)
    eWG, eGW = np.asarray(p.eta_WG_table, float), np.asarray(p.eta_GW_table, float)
    return min(mesh_slope_min((1 - x) * eWG[i] + x * eWG[i + 1], (1 - x) * eGW[i] + x * eGW[i + 1])
               for i in range(len(eWG) - 1) for x in w)


def torsen_stick_slip(p: GearParameters) -> bool:
    """True if the Torsen uses the stick/slip limit of the law (smooth mesh torques not unique)."""
    return reachable_slope_min(p) <= 0.0


def worm_drive_margin(p: GearParameters, J_P, J_S) -> float:
    """J_S*g_min + J_P*R^2 of the WormDrive: > 0 where the smooth law's mesh torque is
    unique in every state."""
    return J_S * reachable_slope_min(p) + J_P * p.ratio ** 2


def worm_drive_well_posed(p: GearParameters, J_P, J_S) -> bool:
    """The smooth law's mesh torque of the WormDrive is unique in every state. Where it is
    not, the WormDrive runs the limit law."""
    return worm_drive_margin(p, J_P, J_S) > 0.0


def creep_power(eta_WG, eta_GW, p_th):
    """p* < 0 with f(p*) = 0 for a self-locking gear (eta_GW < 0), else None."""
    if eta_GW >= 0:
        return None
    A, B = 1.0 / eta_WG - 1.0, 1.0 - eta_GW
    # (A - B) h^2 + (A + B) h + 2 = 0, root in (-1, 0)
    roots = np.roots([0.5 * (A - B), 0.5 * (A + B), 1.0])
    h = [r.real for r in roots if abs(r.imag) < 1e-12 and -1.0 < r.real < 0.0]
    return p_th / 4.0 * math.atanh(max(h))


def gear_state(p: GearParameters, w_P, w_C, tau_S, T=None) -> dict:
    """The massless gear with worm speed, carrier speed and sun torque given."""
    R = r_wg(p)
    eta_WG, eta_GW = efficiencies(p, T)
    w_P, w_C, tau_S = (np.asarray(v, dtype=float) for v in (w_P, w_C, tau_S))
    w_rel = w_P / R
    w_S = w_C + w_rel
    tau_Sm = tau_S - p.mu_SC * w_rel
    pm = -tau_Sm * w_rel
    f = mesh_factor(pm, eta_WG, eta_GW, p.p_th) if p.frictionModel != NO_MESHING_LOSSES else 1.0 + 0 * pm
    tau_Pm = -tau_Sm * f / R
    tau_P = tau_Pm + p.mu_WC * w_P
    tau_C = -tau_S
    P_loss = tau_S * w_S + tau_P * w_P + tau_C * w_C
    return dict(w_S=w_S, tau_P=tau_P, tau_C=tau_C, P_loss=P_loss, p_mesh=pm, f_mesh=f,
                tau_Sm=tau_Sm, tau_Pm=tau_Pm, eta_WG=eta_WG, eta_GW=eta_GW)


# ---------------------------------------------------------------- closed forms

def worm_drive_acceleration(p: GearParameters, J_P, J_S, tau_0, T=None):
    """Sun acceleration when tau_0 on the worm drives (|p| >> p_th, carrier fixed, mu = 0)."""
    eta_WG, _ = efficiencies(p, T)
    return eta_WG * r_wg(p) * tau_0 / (J_S + eta_WG * p.ratio ** 2 * J_P)


def back_drive_acceleration(p: GearParameters, J_P, J_S, tau_0, T=None):
    """Sun acceleration when tau_0 on the sun back-drives the worm inertia (eta_GW > 0)."""
    _, eta_GW = efficiencies(p, T)
    return tau_0 / (J_S + p.ratio ** 2 * J_P / eta_GW)


def creep_speed(p: GearParameters, tau_0, T=None):
    """|w_S| of the self-locking creep under sun torque tau_0 (mu = 0)."""
    eta_WG, eta_GW = efficiencies(p, T)
    return abs(creep_power(eta_WG, eta_GW, p.p_th)) / abs(tau_0)


def torsen_bias_ratio(p: GearParameters, T=None):
    """T_slow/T_fast of a Torsen T-1 slipping with power >> p_th."""
    eta_WG, eta_GW = efficiencies(p, T)
    return 1.0 / (eta_WG * eta_GW)


# ---------------------------------------------------------------- time simulation

def _find_root(fun, x0, scale):
    """Root of a scalar function near x0: secant steps, else bracket + Illinois regula falsi
    (the oracle's own method, independent of the C physics' Newton)."""
    x0 = float(x0)
    tol = 1e-14 * max(abs(scale), 1.0)
    a, b = x0, x0 + 1e-4 * max(abs(scale), 1.0)
    ga, gb = fun(a), fun(b)
    for _ in range(60):
        if gb == 0.0:
            return b
        if gb == ga:
            break
        c = b - gb * (b - a) / (gb - ga)
        if abs(c - b) <= tol + 1e-13 * abs(c):
            return c
        a, ga, b, gb = b, gb, c, fun(c)
    g0 = fun(x0)
    if g0 == 0.0:
        return x0
    step = max(abs(scale), 1e-12) * 1e-6
    a, ga = x0, g0
    for _ in range(400):
        for b in (x0 + step, x0 - step):
            gb = fun(b)
            if (gb > 0) != (ga > 0):
                break
        else:
            step *= 2.0
            continue
        break
    else:
        raise RuntimeError("no sign change found")
    for _ in range(300):
        c = b - gb * (b - a) / (gb - ga)
        gc = fun(c)
        if gc == 0.0 or abs(b - a) <= tol + 1e-13 * abs(c):
            return c
        if (gc > 0) == (gb > 0):
            ga *= 0.5
        else:
            a, ga = b, gb
        b, gb = c, gc
    return b


def _rk4(rhs, x0, t_end, dt):
    n = int(round(t_end / dt))
    xs = np.empty((n + 1, len(x0)))
    xs[0] = x0
    x = np.array(x0, dtype=float)
    for i in range(n):
        k1 = rhs(x)
        k2 = rhs(x + 0.5 * dt * k1)
        k3 = rhs(x + 0.5 * dt * k2)
        k4 = rhs(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        xs[i + 1] = x
    return np.linspace(0.0, n * dt, n + 1), xs


def worm_drive_forces(p: GearParameters, J_P, J_S, tau_worm, tau_sun, w_S, T=None):
    """Sun and worm flange torques and the sun acceleration of the WormDrive bench.

    Unknowns: the sun mesh torque and the acceleration; both inertia equations and the
    mesh law are solved together (by a root search on the mesh torque)."""
    R = r_wg(p)
    eta_WG, eta_GW = (float(e) for e in efficiencies(p, T))
    w_S = float(w_S)
    w_P = R * w_S

    def accel_mismatch(tau_Sm):
        f = _mesh_factor_scalar(-tau_Sm * w_S, eta_WG, eta_GW, p.p_th)
        tau_S = tau_Sm + p.mu_SC * w_S
        tau_P = -tau_Sm * f / R + p.mu_WC * w_P
        a_from_sun = (tau_sun - tau_S) / J_S
        a_from_worm = (tau_worm - tau_P) / (J_P * R)
        return (a_from_worm - a_from_sun) * J_S * J_P * R * R

    tau_Sm = _find_root(accel_mismatch, 0.0, abs(tau_sun) + abs(R * tau_worm) + 1.0)
    f = _mesh_factor_scalar(-tau_Sm * w_S, eta_WG, eta_GW, p.p_th)
    tau_S = tau_Sm + p.mu_SC * w_S
    tau_P = -tau_Sm * f / R + p.mu_WC * w_P
    return dict(tau_S=tau_S, tau_P=tau_P, a_S=(tau_sun - tau_S) / J_S, f=f, p=-tau_Sm * w_S,
                P_loss=tau_S * w_S + tau_P * w_P)


def simulate_worm_drive(p: GearParameters, J_P, J_S, tau_worm, tau_sun, t_end, dt,
                        w_S_start=0.0) -> dict:
    """WormDrive bench with constant torques, RK4 with step dt (non-thermal friction)."""
    def rhs(x):
        return np.array([worm_drive_forces(p, J_P, J_S, tau_worm, tau_sun, x[0])["a_S"]])

    t, xs = _rk4(rhs, [w_S_start], t_end, dt)
    w_S = xs[:, 0]
    forces = [worm_drive_forces(p, J_P, J_S, tau_worm, tau_sun, w) for w in w_S]
    out = {k: np.array([fo[k] for fo in forces]) for k in forces[0]}
    out.update(time=t, w_S=w_S, w_P=r_wg(p) * w_S)
    return out


def torsen_forces(p: GearParameters, x, inputs: dict, J_C, J_L, J_R, case_drive=CASE_TORQUE,
                  T=None, guess=None) -> dict:
    """Accelerations and torques of the Torsen T-1 at state x = (w_C, w_d).

    Unknowns: both sun mesh torques. Equations: the two worm torques are equal (massless
    worms, lossless 1:1 coupling), and the case moves as the mean of the axles. Solved
    together by a damped two-dimensional Newton iteration with a difference Jacobian, from
    `guess` (a 2-list, updated in place) so that the solution stays on one branch.

    A self-locking differential (eta_GW < 0) has solutions only up to a creep slip of the
    order p_th/torque; beyond it this raises, as a fixed-step RK4 stage can land there.
    Follow locked differentials with an adaptive integrator (the FMUs do)."""
    R = r_wg(p)
    eta_WG, eta_GW = (float(e) for e in efficiencies(p, T))
    w_C, d = float(x[0]), float(x[1])
    if case_drive == CASE_SPEED:
        w_C = inputs.get("w_case", 0.0)
    tau_left, tau_right = inputs.get("tau_left", 0.0), inputs.get("tau_right", 0.0)
    scale = abs(inputs.get("tau_case", 0.0)) + abs(tau_left) + abs(tau_right) + 1.0

    def unpack(z):
        tau_SLm, tau_SRm = z
        tau_SL, tau_SR = tau_SLm + p.mu_SC * d, tau_SRm - p.mu_SC * d
        # worm torques: tau_P = tau_Pm + mu_WC*w_P with R*tau_Pm = -tau_Sm*f
        worm_L = -tau_SLm * _mesh_factor_scalar(-tau_SLm * d, eta_WG, eta_GW, p.p_th) / R + p.mu_WC * R * d
        worm_R = -tau_SRm * _mesh_factor_scalar(tau_SRm * d, eta_WG, eta_GW, p.p_th) / R - p.mu_WC * R * d
        return tau_SL, tau_SR, worm_L, worm_R

    def residual(z):
        tau_SL, tau_SR, worm_L, worm_R = unpack(z)
        a_L, a_R = (tau_left - tau_SL) / J_L, (tau_right - tau_SR) / J_R
        if case_drive == CASE_SPEED:
            balance = 0.5 * (a_L + a_R) - inputs.get("a_case", 0.0)
        else:
            balance = 0.5 * (a_L + a_R) - (inputs.get("tau_case", 0.0) + tau_SL + tau_SR) / J_C
        return np.array([R * (worm_L - worm_R), balance * J_L])

    z = np.array(guess if guess is not None else [0.0, 0.0], dtype=float)
    r = residual(z)
    for _ in range(100):
        jac = np.empty((2, 2))
        for j in range(2):
            dz = np.zeros(2)
            dz[j] = 1e-7 * max(abs(z[j]), scale)
            jac[:, j] = (residual(z + dz) - residual(z - dz)) / (2 * dz[j])
        step = np.linalg.solve(jac, -r)
        lam = 1.0
        while lam > 1e-6:  # damping: accept only steps that shrink the residual
            r_new = residual(z + lam * step)
            if np.linalg.norm(r_new) < np.linalg.norm(r) or np.linalg.norm(r_new) == 0.0:
                break
            lam *= 0.5
        z, r = z + lam * step, r_new
        if np.linalg.norm(lam * step) <= 1e-14 * max(np.linalg.norm(z), scale):
            break
    else:
        raise RuntimeError("Torsen equations did not converge")
    if guess is not None:
        guess[:] = list(z)
    tau_SL, tau_SR, worm_L, _ = unpack(z)
    a_L, a_R = (tau_left - tau_SL) / J_L, (tau_right - tau_SR) / J_R
    return dict(a_C=0.5 * (a_L + a_R), a_d=0.5 * (a_L - a_R), tau_axle_L=-tau_SL,
                tau_axle_R=-tau_SR, tau_W=worm_L, w_C=w_C, w_L=w_C + d, w_R=w_C - d)


def _torsen_sun_torques_from_balance(inputs, J_C, J_L, J_R, case_drive, a_d):
    """Both sun torques from the case balance and a given slip acceleration a_d (the
    inertias alone): solves the 2x2 linear system of the case and axle equations."""
    tau_left, tau_right = inputs.get("tau_left", 0.0), inputs.get("tau_right", 0.0)
    # unknowns (tau_SL, tau_SR); a_L = (tau_left - tau_SL)/J_L, a_R = (tau_right - tau_SR)/J_R
    # (1) (a_L - a_R)/2 = a_d;  (2) (a_L + a_R)/2 = a_C, a_C = a_case or (tau_case + SL + SR)/J_C
    M = np.array([[-0.5 / J_L, 0.5 / J_R], [-0.5 / J_L, -0.5 / J_R]])
    rhs = np.array([a_d - 0.5 * (tau_left / J_L - tau_right / J_R), -0.5 * (tau_left / J_L + tau_right / J_R)])
    if case_drive == CASE_SPEED:
        rhs[1] += inputs.get("a_case", 0.0)
    else:
        M[1] -= 1.0 / J_C
        rhs[1] += inputs.get("tau_case", 0.0) / J_C
    return np.linalg.solve(M, rhs)


def worm_drive_limit_forces(p: GearParameters, J_P, J_S, tau_worm, tau_sun, w_S, mode,
                            T=None) -> dict:
    """The limit law (p_th -> 0) of the WormDrive bench in a mode: 0 held (both inertias
    still, any factor in [eta_GW, 1/eta_WG]), +1/-1 moving that way.

    Moving, both factors are tried: each gives a linear system in the acceleration and the
    sun mesh torque x; a candidate counts if its mesh power -x*mode has the sign of its
    factor (>= 0 for 1/eta_WG, <= 0 for eta_GW) and if a stiff mesh compliance would not
    diverge on it (J_S*f + J_P*R^2 > 0). No candidate: the gear jams ('consistent' False)."""
    R = r_wg(p)
    eta_WG, eta_GW = (float(e) for e in efficiencies(p, T))
    w_S = float(w_S)
    w_P = R * w_S
    JR2 = J_P * R * R
    out = dict(consistent=True, reserve=0.0, release=0)
    if mode == 0:
        tau_S, tau_P = tau_sun, tau_worm
        x, y = tau_S - p.mu_SC * w_S, R * (tau_P - p.mu_WC * w_P)
        lo, hi = sorted((-x * eta_GW, -x / eta_WG))
        out.update(reserve=min(y - lo, hi - y), release=1 if y - lo > hi - y else -1,
                   f=-y / x if x != 0 else 1.0, a_S=0.0)
    else:
        found = None
        for f, sign in ((1.0 / eta_WG, 1.0), (eta_GW, -1.0)):
            # J_S*a + x = tau_sun - mu_SC*w_S;  J_P*R^2*a - f*x = R*(tau_worm - mu_WC*w_P)
            A = np.array([[J_S, 1.0], [JR2, -f]])
            rhs = np.array([tau_sun - p.mu_SC * w_S, R * (tau_worm - p.mu_WC * w_P)])
            if abs(np.linalg.det(A)) < 1e-300:
                continue
            a, x = np.linalg.solve(A, rhs)
            if J_S * f + JR2 > 0 and sign * (-x * mode) >= 0:
                found = (f, a, x)
                break
        if found is None:
            out["consistent"] = False
            found = (1.0 / eta_WG,) + tuple(np.linalg.solve(
                np.array([[J_S, 1.0], [JR2, -1.0 / eta_WG]]),
                np.array([tau_sun - p.mu_SC * w_S, R * (tau_worm - p.mu_WC * w_P)])))
        f, a, x = found
        tau_S = x + p.mu_SC * w_S
        tau_P = -x * f / R + p.mu_WC * w_P
        out.update(f=f, a_S=a)
    out.update(tau_S=tau_S, tau_P=tau_P, P_loss=tau_S * w_S + tau_P * w_P,
               p=-(tau_S - p.mu_SC * w_S) * w_S)
    return out


def simulate_worm_drive_limit(p: GearParameters, J_P, J_S, inputs, t_end, dt,
                              w_S_start=0.0) -> dict:
    """WormDrive bench under the limit law, non-thermal friction. inputs(t) gives
    (tau_worm, tau_sun), held over each step of dt from its start (as a co-simulation host
    holds them). RK4 within a mode; a mode change located by bisection to 1e-13 s; a stop
    (the speed back at zero, or a jam) dissipates the kinetic energy left."""
    R = r_wg(p)
    J_all = J_S + J_P * R * R

    def forces(x, mode, u):
        return worm_drive_limit_forces(p, J_P, J_S, u[0], u[1], x[1], mode)

    def rhs(x, mode, u):
        fo = forces(x, mode, u)
        return np.array([x[1], fo["a_S"], fo["P_loss"], u[0] * R * x[1] + u[1] * x[1]])

    def rk4(x, mode, u, h):
        k1 = rhs(x, mode, u); k2 = rhs(x + 0.5 * h * k1, mode, u)
        k3 = rhs(x + 0.5 * h * k2, mode, u); k4 = rhs(x + h * k3, mode, u)
        return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    def changed(x, mode, u):
        if mode == 0:
            return forces(x, 0, u)["reserve"] < 0
        return x[1] * mode <= 0 or not forces(x, mode, u)["consistent"]

    def settle(x, mode, u):
        if mode != 0 and not changed(x, mode, u):
            return x, mode
        x = x.copy()
        x[2] += 0.5 * J_all * x[1] ** 2      # a stop: the kinetic energy is dissipated
        x[1] = 0.0
        held = forces(x, 0, u)
        return x, (0 if held["reserve"] >= 0 else held["release"])

    x = np.array([0.0, w_S_start, 0.0, 0.0])
    mode = 0 if w_S_start == 0 else (1 if w_S_start > 0 else -1)
    x, mode = settle(x, mode, inputs(0.0))
    n = int(round(t_end / dt))
    times, states, modes, us = [0.0], [x.copy()], [mode], [inputs(0.0)]
    for i in range(n):
        t, t_next = i * dt, (i + 1) * dt
        u = inputs(t)
        x, mode = settle(x, mode, u)        # new inputs at the step start
        h_left = dt
        while h_left > 0:
            y = rk4(x, mode, u, h_left)
            if not changed(y, mode, u):
                x = y
                break
            lo, hi = 0.0, h_left
            while hi - lo > 1e-13:
                mid = 0.5 * (lo + hi)
                (lo, hi) = (lo, mid) if changed(rk4(x, mode, u, mid), mode, u) else (mid, hi)
            x, mode = settle(rk4(x, mode, u, hi), mode, u)
            h_left -= hi
        times.append(t_next), states.append(x.copy()), modes.append(mode), us.append(u)
    xs = np.array(states)
    fo = [forces(xi, mi, ui) for xi, mi, ui in zip(states, modes, us)]
    out = {k: np.array([f[k] for f in fo]) for k in ("a_S", "tau_S", "tau_P", "P_loss", "f")}
    out.update(time=np.array(times), phi_S=xs[:, 0], w_S=xs[:, 1], E_loss=xs[:, 2], W_in=xs[:, 3],
               E_kin=0.5 * J_all * xs[:, 1] ** 2, held=np.array(modes) == 0)
    return out


def torsen_stick_slip_forces(p: GearParameters, x, inputs: dict, J_C, J_L, J_R, mode,
                             case_drive=CASE_TORQUE, T=None) -> dict:
    """The stick/slip limit of the Torsen T-1 (p_th -> 0): mode 0 locked (a_d = 0, any
    factors in [eta_GW, 1/eta_WG]), +1/-1 slipping that way (factor 1/eta_WG where the mesh
    power is positive, eta_GW where it is negative). Slipping, the worm coupling is solved
    by trying the four sign patterns of the mesh torques and keeping the consistent one."""
    R = r_wg(p)
    eta_WG, eta_GW = (float(e) for e in efficiencies(p, T))
    w_C, d = float(x[0]), float(x[1])
    if case_drive == CASE_SPEED:
        w_C = inputs.get("w_case", 0.0)
    out = dict(w_C=w_C, w_L=w_C + d, w_R=w_C - d)
    if mode == 0:
        tau_SL, tau_SR = _torsen_sun_torques_from_balance(inputs, J_C, J_L, J_R, case_drive, 0.0)
        a_d, f_L, f_R = 0.0, 1.0, 1.0
    else:
        # linear in a_d for fixed factors: tau_S(a_d) = base + slope*a_d
        base = _torsen_sun_torques_from_balance(inputs, J_C, J_L, J_R, case_drive, 0.0)
        slope = _torsen_sun_torques_from_balance(inputs, J_C, J_L, J_R, case_drive, 1.0) - base
        for sL in (1, -1):
            for sR in (1, -1):
                # sign pattern of the mesh torques -> factors by mesh power direction
                f_L = 1 / eta_WG if -sL * mode > 0 else eta_GW
                f_R = 1 / eta_WG if sR * mode > 0 else eta_GW
                # coupling: (SL - mu_SC d) f_L - (SR + mu_SC d) f_R - 2 mu_WC R^2 d = 0
                c0 = (base[0] - p.mu_SC * d) * f_L - (base[1] + p.mu_SC * d) * f_R - 2 * p.mu_WC * R * R * d
                c1 = slope[0] * f_L - slope[1] * f_R
                a_d = -c0 / c1
                tau_SL, tau_SR = base + slope * a_d
                mL, mR = tau_SL - p.mu_SC * d, tau_SR + p.mu_SC * d
                if (mL * sL >= -1e-12 * (abs(mL) + 1)) and (mR * sR >= -1e-12 * (abs(mR) + 1)):
                    break
            else:
                continue
            break
        else:
            raise RuntimeError("no consistent slip solution")
    mL, mR = tau_SL - p.mu_SC * d, tau_SR + p.mu_SC * d
    lo_L, hi_L = sorted((tau_SL * eta_GW, tau_SL / eta_WG))
    lo_R, hi_R = sorted((tau_SR * eta_GW, tau_SR / eta_WG))
    p_L, p_R = -mL * d, mR * d
    P_loss = p_L * (f_L - 1) + p_R * (f_R - 1) + 2 * (p.mu_SC + p.mu_WC * R * R) * d * d
    a_L, a_R = (inputs.get("tau_left", 0.0) - tau_SL) / J_L, (inputs.get("tau_right", 0.0) - tau_SR) / J_R
    out.update(a_C=0.5 * (a_L + a_R), a_d=a_d, tau_axle_L=-tau_SL, tau_axle_R=-tau_SR, P_loss=P_loss,
               reserve=min(hi_L, hi_R) - max(lo_L, lo_R),
               unlock=1 if lo_L > hi_R else -1)
    return out


def simulate_torsen(p: GearParameters, inputs: dict, t_end, dt, J_C=0.05, J_L=1.0, J_R=1.0,
                    w_C_start=0.0, w_d_start=0.0, case_drive=CASE_TORQUE) -> dict:
    """Torsen T-1 with constant inputs, RK4 with step dt (non-thermal friction). The stick/
    slip formulation locates its mode changes by bisection on the step."""
    w0 = inputs.get("w_case", 0.0) if case_drive == CASE_SPEED else w_C_start
    if not torsen_stick_slip(p):
        guess = [0.0, 0.0]

        def rhs(x):
            fo = torsen_forces(p, x, inputs, J_C, J_L, J_R, case_drive, guess=guess)
            return np.array([0.0 if case_drive == CASE_SPEED else fo["a_C"], fo["a_d"]])

        t, xs = _rk4(rhs, [w0, w_d_start], t_end, dt)
        guess[:] = [0.0, 0.0]
        forces = [torsen_forces(p, x, inputs, J_C, J_L, J_R, case_drive, guess=guess) for x in xs]
        out = {k: np.array([fo[k] for fo in forces]) for k in forces[0]}
        out.update(time=t, w_d=xs[:, 1])
        return out

    def forces(x, mode):
        return torsen_stick_slip_forces(p, x, inputs, J_C, J_L, J_R, mode, case_drive)

    def settle(x, mode):
        # the mode consistent with the state: locked if the slip is (back at) zero and the
        # lock holds, else slipping the way the worms turn
        if mode != 0 and x[1] * mode > 0:
            return x, mode
        x = np.array([x[0], 0.0])
        lk = forces(x, 0)
        return x, (0 if lk["reserve"] >= 0 else lk["unlock"])

    def rk4_step(x, mode, h):
        def f(y):
            fo = forces(y, mode)
            return np.array([0.0 if case_drive == CASE_SPEED else fo["a_C"], fo["a_d"]])
        k1 = f(x); k2 = f(x + 0.5 * h * k1); k3 = f(x + 0.5 * h * k2); k4 = f(x + h * k3)
        return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    def changed(x, mode):
        return (forces(x, 0)["reserve"] < 0) if mode == 0 else (x[1] * mode <= 0)

    x, mode = settle(np.array([w0, w_d_start], float), 1 if w_d_start >= 0 else -1)
    n = int(round(t_end / dt))
    times, states, modes = [0.0], [x.copy()], [mode]
    t = 0.0
    for _ in range(n):
        t_next, h_left = t + dt, dt
        while h_left > 0:
            y = rk4_step(x, mode, h_left)
            if not changed(y, mode):
                x, t = y, t + h_left
                break
            lo, hi = 0.0, h_left      # locate the mode change to 1e-13 s
            while hi - lo > 1e-13:
                mid = 0.5 * (lo + hi)
                (lo, hi) = (lo, mid) if changed(rk4_step(x, mode, mid), mode) else (mid, hi)
            x, t = rk4_step(x, mode, hi), t + hi
            x, mode = settle(x, mode)
            h_left = t_next - t
        t = t_next
        times.append(t), states.append(x.copy()), modes.append(mode)
    fo = [forces(xi, mi) for xi, mi in zip(states, modes)]
    out = {k: np.array([f[k] for f in fo]) for k in fo[0]}
    out.update(time=np.array(times), w_d=np.array([xi[1] for xi in states]), locked=np.array(modes) == 0)
    return out
