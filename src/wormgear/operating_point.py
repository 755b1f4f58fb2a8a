"""Operating points in closed form, for sizing a gear before simulating it.

worm_drive(): the worm torque that lifts a sun load (the worm drives, factor 1/eta_WG) and
the one at which the load starts to drive the worm back (factor eta_GW), at rest or in
steady motion with the bearing losses; a self-locking gear (eta_GW <= 0) holds the load
with no worm torque at all.

torsen_lock(): whether a Torsen T-1 stays locked (the axles turn as one) under a case
torque and two road loads: the torque split the locked differential needs, against the
split the worm friction can carry (the bias ratio 1/(eta_WG*eta_GW), or any split when
self-locking). Both use the package's oracle (the physics of docs/physics.md).
"""
from __future__ import annotations

import math

from . import oracle
from .errors import UserError


def _mesh_worm_torque(p: oracle.GearParameters, tau_sun: float, w_S: float, f: float) -> float:
    """The external worm torque in steady motion at sun speed w_S (carrier fixed): the mesh
    law R_WG*tau_Pm = -tau_Sm*f with the bearing losses of both shafts."""
    R = oracle.r_wg(p)
    tau_Sm = tau_sun - p.mu_SC * w_S
    tau_Pm = -tau_Sm * f / R
    return tau_Pm + p.mu_WC * R * w_S


def worm_drive(p: oracle.GearParameters, load: float, speed: float = 0.0, T=None) -> dict:
    """The worm torques of a WormDrive (carrier fixed) with `load` [N.m] applied to the sun
    (a braking load is negative, as on the FMU's tau_sun) and the sun moving at |speed|.

    lift:  the worm drives the sun against the load (the sun turns against the load);
    lower: the load drives the sun (it turns with the load) and the worm holds it back. At
           speed 0, lower is the hold threshold: a smaller worm torque lets the load run.
    """
    if not math.isfinite(load) or load == 0.0:
        raise UserError(f"--load {load:g}: give the torque on the sun [N.m], not 0 "
                        "(negative for a braking load)")
    if not (math.isfinite(speed) and speed >= 0.0):
        raise UserError(f"--speed {speed:g}: give the sun speed magnitude [rad/s], >= 0")
    eta_WG, eta_GW = (float(e) for e in oracle.efficiencies(p, T))
    against = -math.copysign(speed, load)     # lifting: the sun turns against the load
    lift = _mesh_worm_torque(p, load, against, 1.0 / eta_WG)
    lower = _mesh_worm_torque(p, load, -against, eta_GW)
    return {"eta_WG": eta_WG, "eta_GW": eta_GW, "R_WG": oracle.r_wg(p), "load": load,
            "speed": speed, "lift": lift, "lower": lower, "self_locking": eta_GW <= 0.0,
            # the worm stays still for worm torques between the two thresholds (at rest)
            "hold_range": tuple(sorted((lift, lower)))}


def worm_drive_law(p: oracle.GearParameters, J_P: float, J_S: float, load: float, T=None) -> dict:
    """Which mesh law the WormDrive runs with these inertias (the smooth one where its mesh
    torque is unique, J_S*g_min + J_P*ratio^2 > 0, else the limit law with modes) and, for a
    self-locking gear under the smooth law, the creep speed of a held load."""
    margin = oracle.worm_drive_margin(p, J_P, J_S)
    limit = not oracle.worm_drive_well_posed(p, J_P, J_S)
    eta_GW = float(oracle.efficiencies(p, T)[1])
    creep = None
    if not limit and eta_GW <= 0.0 and p.frictionModel != oracle.NO_MESHING_LOSSES:
        creep = abs(float(oracle.creep_speed(p, load, T)))
    return {"J_P": J_P, "J_S": J_S, "margin": margin, "limit_law": limit, "creep_speed": creep}


def torsen_lock(p: oracle.GearParameters, tau_case: float, tau_left: float, tau_right: float,
                J_C: float, J_L: float, J_R: float, T=None) -> dict:
    """The locked Torsen (a_d = 0) under a case torque and road loads: axle torques, the
    split they need, and whether the worm friction can carry it (lock reserve >= 0)."""
    for name, J in (("J_C", J_C), ("J_L", J_L), ("J_R", J_R)):
        if not (math.isfinite(J) and J > 0):
            raise UserError(f"{name} = {J:g}: an inertia must be > 0 [kg.m2]")
    eta_WG, eta_GW = (float(e) for e in oracle.efficiencies(p, T))
    inputs = {"tau_case": tau_case, "tau_left": tau_left, "tau_right": tau_right}
    s = oracle.torsen_stick_slip_forces(p, (0.0, 0.0), inputs, J_C, J_L, J_R, mode=0, T=T)
    L, R = s["tau_axle_L"], s["tau_axle_R"]
    split = max(abs(L), abs(R)) / min(abs(L), abs(R)) if min(abs(L), abs(R)) > 0 else math.inf
    bias = 1.0 / (eta_WG * eta_GW) if eta_GW > 0 else math.inf
    locked = s["reserve"] >= 0.0
    faster = None
    if not locked:
        faster = "left" if s["unlock"] > 0 else "right"
    return {"eta_WG": eta_WG, "eta_GW": eta_GW, "tau_axle_L": L, "tau_axle_R": R,
            "split": split, "bias_ratio": bias, "locked": locked, "reserve": s["reserve"],
            "a_C": s["a_C"], "faster_axle": faster, "opposite_signs": L * R < 0}
