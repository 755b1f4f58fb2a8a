"""The examples of WormGear.mo against physics.md: the numpy oracle (pointwise, at the
states the compiler computed), the closed forms (constant acceleration, creep speed, bias
ratio, thermal rise) and the invariants (kinematics, power balance, energy, symmetry).

Scenario parameters are read back from the compiled models, so changing an example
changes the expectation with it; every expected value comes from wormgear.oracle.
"""

from __future__ import annotations

import numpy as np
import pytest

from wormgear import modelica as wm
from wormgear import oracle
import torsen_from_start

EX = "WormGear.Examples."


def param(model, name):
    value = model.parameters[name].value
    assert value is not None, name
    return float(value)


def rel_dev(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.maximum(np.abs(b), 1e-300)))


def assert_gear_invariants(r, prefix="gear", rtol=1e-9):
    """Kinematics exact, power balance and P_loss >= 0 along a trajectory."""
    g = lambda n: r[f"{prefix}.{n}"]  # noqa: E731
    R = g("w_P")[0] * 0 + (g("w_P") / np.where(g("w_S") - g("w_C") == 0, np.nan, g("w_S") - g("w_C")))
    w_scale = max(1.0, float(np.max(np.abs(g("w_P")))))
    P_ports = g("tau_S") * g("w_S") + g("tau_P") * g("w_P") + g("tau_C") * g("w_C")
    p_scale = max(1.0, float(np.max(np.abs(g("tau_S") * g("w_S")))), float(np.max(np.abs(g("tau_P") * g("w_P")))))
    assert float(np.max(np.abs(P_ports - g("P_loss")))) <= rtol * p_scale
    assert float(np.min(g("P_loss"))) >= -rtol * p_scale
    np.testing.assert_allclose(g("tau_C"), -g("tau_S"), rtol=0, atol=1e-12 * max(1.0, float(np.max(np.abs(g("tau_S"))))))
    finite = np.isfinite(R)
    if finite.any():
        assert np.nanmax(np.abs(R[finite] - np.median(R[finite]))) <= 1e-9 * np.abs(np.median(R[finite])) * w_scale


def assert_kinematics(r, R_WG, prefix="gear"):
    res = r[f"{prefix}.w_S"] - r[f"{prefix}.w_C"] - r[f"{prefix}.w_P"] / R_WG
    scale = max(1.0, float(np.max(np.abs(r[f"{prefix}.w_S"]))))
    assert float(np.max(np.abs(res))) <= 1e-12 * scale


def worm_drive_pointwise(p, J_P, J_S, tau_worm, tau_sun, r, every=5):
    """Largest deviation of the model's torques and acceleration from the oracle at the
    model's own sun speeds (scaled by the largest magnitude of each quantity)."""
    idx = np.arange(0, len(r["time"]), every)
    want = {k: [] for k in ("tau_S", "tau_P", "a_S", "P_loss")}
    for i in idx:
        fo = oracle.worm_drive_forces(p, J_P, J_S, tau_worm, tau_sun, r["gear.w_S"][i])
        for k in want:
            want[k].append(fo[k])
    have = {"tau_S": r["gear.tau_S"][idx], "tau_P": r["gear.tau_P"][idx],
            "a_S": r["sunInertia.a"][idx], "P_loss": r["gear.P_loss"][idx]}
    return {k: float(np.max(np.abs(have[k] - np.array(want[k])))) / max(1e-12, float(np.max(np.abs(want[k]))))
            for k in want}


# ------------------------------------------------------------------ worm drive and back-drive

def test_worm_drives_sun_at_the_constant_acceleration():
    model, r = wm.example_run("WormDrivesSun")
    p = wm.gear_parameters(EX + "WormDrivesSun")
    J_P, J_S, tau_0 = (param(model, n) for n in ("J_P", "J_S", "tau_0"))
    a = oracle.worm_drive_acceleration(p, J_P, J_S, tau_0)
    far = r["gear.p_mesh"] > 5 * p.p_th
    assert far.mean() > 0.9
    assert rel_dev(r["a_S"][far], a) < 1e-6
    # early, below the threshold, the mesh is closer to ideal: faster than the closed form
    assert r["a_S"][0] > a * (1 + 1e-3)
    dev = worm_drive_pointwise(p, J_P, J_S, tau_0, 0.0, r)
    assert max(dev.values()) < 1e-8, dev


def test_sun_back_drives_worm_at_the_constant_acceleration():
    model, r = wm.example_run("SunBackDrivesWorm")
    p = wm.gear_parameters(EX + "SunBackDrivesWorm")
    J_P, J_S, tau_0 = (param(model, n) for n in ("J_P", "J_S", "tau_0"))
    assert p.eta_GW > 0
    a = oracle.back_drive_acceleration(p, J_P, J_S, tau_0)
    far = r["gear.p_mesh"] < -5 * p.p_th
    assert far.mean() > 0.9
    assert rel_dev(r["a_S"][far], a) < 1e-6
    dev = worm_drive_pointwise(p, J_P, J_S, 0.0, tau_0, r)
    assert max(dev.values()) < 1e-8, dev


@pytest.mark.parametrize("name", ["WormDrivesSun", "SunBackDrivesWorm", "ViscousLossesOnly", "TorsenBiasRatio"])
def test_energy_balance_of_the_mechanical_examples(name):
    _, r = wm.example_run(name)
    scale = max(float(np.max(np.abs(r["E_kin"]))), float(np.max(np.abs(r["E_loss"]))))
    assert scale > 1.0
    if "energyError" in r:
        assert float(np.max(np.abs(r["energyError"]))) < 1e-7 * scale
    else:  # spin-down: kinetic energy lost = energy dissipated
        assert float(np.max(np.abs(r["E_kin"][0] - r["E_kin"] - r["E_loss"]))) < 1e-7 * scale
    assert np.all(np.diff(r["E_loss"]) >= -1e-12 * scale)


@pytest.mark.parametrize("name", ["WormDrivesSun", "SunBackDrivesWorm", "SelfLockingCreep", "LeftHandThread",
                                  "ViscousLossesOnly", "ThermalWarmUp", "PowerFlowRegimes"])
def test_kinematics_and_power_balance_along_the_examples(name):
    _, r = wm.example_run(name)
    p = wm.gear_parameters(EX + name)
    assert_kinematics(r, oracle.r_wg(p))
    assert_gear_invariants(r)


# ------------------------------------------------------------------ self-locking

def test_self_locking_gear_creeps_at_the_predicted_speed():
    model, r = wm.example_run("SelfLockingCreep")
    p = wm.gear_parameters(EX + "SelfLockingCreep")
    tau_0, J_P, J_S = (param(model, n) for n in ("tau_0", "J_P", "J_S"))
    assert p.eta_GW < 0
    w_creep = oracle.creep_speed(p, tau_0)
    assert abs(r["w_S"][-1]) == pytest.approx(w_creep, rel=1e-6)
    assert float(np.max(np.abs(r["w_S"]))) <= w_creep * (1 + 1e-6)   # never beyond the bound
    assert abs(r["f_mesh"][-1]) < 1e-6
    dev = worm_drive_pointwise(p, J_P, J_S, 0.0, tau_0, r)
    assert max(dev["tau_S"], dev["tau_P"]) < 1e-8, dev


@pytest.mark.parametrize("scale", [0.1, 10.0])
def test_creep_speed_scales_with_the_power_threshold(scale):
    base = EX + "SelfLockingCreep"
    _, r0 = wm.example_run("SelfLockingCreep")
    p = wm.gear_parameters(base)
    model, r = wm.run_variant(base, f"gear(p_th={p.p_th * scale!r})")
    tau_0 = param(model, "tau_0")
    p.p_th *= scale
    assert abs(r["w_S"][-1]) == pytest.approx(oracle.creep_speed(p, tau_0), rel=1e-5)
    assert abs(r["w_S"][-1]) == pytest.approx(scale * abs(r0["w_S"][-1]), rel=1e-5)


def test_without_self_locking_the_same_set_up_accelerates():
    base = EX + "SelfLockingCreep"
    model, r = wm.run_variant(base, "gear(eta_GW=0.2)")
    p = wm.gear_parameters(base, modifiers="gear(eta_GW=0.2)")
    tau_0, J_P, J_S = (param(model, n) for n in ("tau_0", "J_P", "J_S"))
    a = oracle.back_drive_acceleration(p, J_P, J_S, tau_0)
    assert r["w_S"][-1] > 100 * oracle.creep_speed(wm.gear_parameters(base), tau_0)
    far = r["gear.p_mesh"] < -5 * p.p_th
    assert far.mean() > 0.8 and rel_dev(r["sunInertia.a"][far], a) < 1e-6


# ------------------------------------------------------------------ thread symmetry, ideal gear

def test_left_hand_thread_mirrors_the_right_hand_worm_drive():
    _, right = wm.example_run("WormDrivesSun")
    _, left = wm.example_run("LeftHandThread")
    assert wm.gear_parameters(EX + "LeftHandThread").threadType == oracle.LEFT_HAND
    scale = float(np.max(np.abs(right["gear.w_P"])))
    assert scale > 100
    for name, sign in (("w_S", 1), ("tau_S", 1), ("P_loss", 1), ("p_mesh", 1), ("w_P", -1), ("tau_P", -1)):
        a, b = left[f"gear.{name}"], sign * right[f"gear.{name}"]
        assert float(np.max(np.abs(a - b))) <= 1e-9 * max(1.0, float(np.max(np.abs(b)))), name
    assert np.all(left["w_P"][1:] < 0) and np.all(left["gear.w_S"][1:] > 0)


def test_viscous_spin_down_follows_the_exponential():
    model, r = wm.example_run("ViscousLossesOnly")
    p = wm.gear_parameters(EX + "ViscousLossesOnly")
    assert p.frictionModel == oracle.NO_MESHING_LOSSES and p.mu_WC > 0 and p.mu_SC > 0
    J_P, J_S, w0 = (param(model, n) for n in ("J_P", "J_S", "w_S0"))
    R2 = p.ratio ** 2
    rate = (p.mu_SC + R2 * p.mu_WC) / (J_S + R2 * J_P)
    expected = w0 * np.exp(-rate * r["time"])
    assert float(np.max(np.abs(r["w_S"] - expected))) < 1e-7 * w0
    assert np.all(r["gear.f_mesh"] == 1.0)
    np.testing.assert_allclose(r["P_loss"], p.mu_SC * r["gear.w_S"] ** 2 + p.mu_WC * r["gear.w_P"] ** 2, rtol=1e-12)


@pytest.mark.parametrize("modifiers", [
    "gear(frictionModel=WormGear.Types.FrictionModel.NoMeshingLosses, mu_WC=0, mu_SC=0)",
    "gear(eta_WG=1, eta_GW=1, mu_WC=0, mu_SC=0)",
], ids=["no-meshing-losses", "unit-efficiencies"])
def test_ideal_gear_is_reproduced_exactly(modifiers):
    _, r = wm.run_variant(EX + "PowerFlowRegimes", modifiers)
    R = oracle.r_wg(wm.gear_parameters(EX + "PowerFlowRegimes", modifiers=modifiers))
    assert np.all(r["gear.f_mesh"] == 1.0)
    assert np.all(r["gear.P_loss"] == 0.0)
    np.testing.assert_allclose(r["gear.tau_S"] + R * r["gear.tau_P"], 0.0, rtol=0,
                               atol=1e-13 * float(np.max(np.abs(r["gear.tau_S"]))))
    P = r["gear.tau_S"] * r["gear.w_S"] + r["gear.tau_P"] * r["gear.w_P"] + r["gear.tau_C"] * r["gear.w_C"]
    assert float(np.max(np.abs(P))) < 1e-12 * float(np.max(np.abs(r["gear.tau_S"] * r["gear.w_S"])))


# ------------------------------------------------------------------ prescribed motion: every regime

def power_flow_deviation(base, modifiers=""):
    _, r = wm.run_variant(base, modifiers) if modifiers else wm.example_run(base.rsplit(".", 1)[-1])
    p = wm.gear_parameters(base, modifiers=modifiers)
    want = oracle.gear_state(p, r["gear.w_P"], r["gear.w_C"], r["gear.tau_S"], r["gear.T"])
    dev = {}
    for k in ("w_S", "tau_P", "tau_C", "P_loss", "p_mesh", "f_mesh"):
        dev[k] = float(np.max(np.abs(r[f"gear.{k}"] - want[k]))) / max(1.0, float(np.max(np.abs(want[k]))))
    return r, p, want, dev


def test_power_flow_regimes_match_the_oracle_pointwise():
    r, p, want, dev = power_flow_deviation(EX + "PowerFlowRegimes")
    assert max(dev.values()) < 1e-12, dev
    pm = r["gear.p_mesh"]
    assert (pm > 5 * p.p_th).any() and (pm < -5 * p.p_th).any()   # worm drives, and sun or carrier drive
    rel = r["gear.w_S"] - r["gear.w_C"]
    # carrier drives with the worm nearly still: sun and carrier turn together, no mesh loss
    assert (np.abs(r["gear.w_P"]) < 1).any() and (np.abs(r["gear.w_C"]) > 1).all()
    assert np.all(np.abs(r["powerError"]) < 1e-10 * float(np.max(np.abs(r["P_ports"]))) + 1e-12)
    assert np.all(np.abs(r["kinematicError"]) < 1e-12 * max(1.0, float(np.max(np.abs(r["gear.w_P"])))))


@pytest.mark.parametrize("modifiers", [
    "gear(frictionParameterization=WormGear.Types.FrictionParameterization.FrictionCoefficientAndGeometry, "
    "alpha=0.35, lambda=0.12, k=0.06)",
    "gear(frictionParameterization=WormGear.Types.FrictionParameterization.FrictionCoefficientAndGeometry, "
    "alpha=0.35, lambda=0.05, k=0.08)",
    "gear(threadType=WormGear.Types.ThreadType.LeftHand)",
    "gear(eta_WG=0.5, eta_GW=-0.4, p_th=5)",
], ids=["geometry", "geometry-self-locking", "left-hand", "self-locking"])
def test_power_flow_variants_match_the_oracle_pointwise(modifiers):
    r, p, want, dev = power_flow_deviation(EX + "PowerFlowRegimes", modifiers)
    assert max(dev.values()) < 1e-12, dev
    eta_WG, eta_GW = oracle.efficiencies(p)
    assert np.all(r["gear.eta_WG_eff"] == pytest.approx(eta_WG, rel=1e-14))
    assert np.all(r["gear.eta_GW_eff"] == pytest.approx(eta_GW, rel=1e-14))
    assert_gear_invariants(r)


# ------------------------------------------------------------------ thermal

# the examples' experiments are set for users (tolerance 1e-8); these comparisons with the
# oracle at 1e-6 K over a 70 K rise integrate tighter
TIGHT_THERMAL = {**wm.example_class("ThermalWarmUp").experiment, "Tolerance": 1e-10}


def test_thermal_warm_up_matches_the_oracle():
    base = EX + "ThermalWarmUp"
    model, r = wm.run_variant(base, "", TIGHT_THERMAL)
    p = wm.gear_parameters(base)
    assert p.thermal
    w_worm, tau_load, G, T_amb = (param(model, n) for n in ("w_worm", "tau_load", "G", "T_ambient"))
    # pointwise: losses and efficiencies at the model's temperatures
    want = oracle.gear_state(p, w_worm, 0.0, tau_load, r["T"])
    assert rel_dev(r["P_loss"], want["P_loss"]) < 1e-12
    assert rel_dev(r["gear.eta_WG_eff"], want["eta_WG"]) < 1e-14
    # the temperature trajectory: C_th*dT/dt = P_loss(T) + G*(T_amb - T), integrated here
    def rhs(T):
        return (float(oracle.gear_state(p, w_worm, 0.0, tau_load, T)["P_loss"]) + G * (T_amb - T)) / p.C_th
    T, t, dt, out = p.T_start, 0.0, 1.0, [p.T_start]
    steps_per_sample = int(round((r["time"][1] - r["time"][0]) / dt))
    for _ in range(len(r["time"]) - 1):
        for _ in range(steps_per_sample):
            k1 = rhs(T); k2 = rhs(T + dt / 2 * k1); k3 = rhs(T + dt / 2 * k2); k4 = rhs(T + dt * k3)
            T += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(T)
    assert float(np.max(np.abs(r["T"] - np.array(out)))) < 1e-6
    assert r["T"][-1] - r["T"][0] > 30                        # it really warms up
    # energy: C_th*(T - T_start) = E_loss + E_heat
    assert float(np.max(np.abs(r["energyError"]))) < 1e-8 * p.C_th * (r["T"][-1] - r["T"][0])
    np.testing.assert_allclose(r["Q_flow"], G * (T_amb - r["T"]), rtol=1e-12, atol=1e-12)
    # at the start, before any heat exchange, T rises at P_loss/C_th
    slope0 = (-3 * r["T"][0] + 4 * r["T"][1] - r["T"][2]) / (r["time"][2] - r["time"][0])
    assert slope0 == pytest.approx(want["P_loss"][0] / p.C_th, rel=1e-4)


def test_without_heat_exchange_the_temperature_rises_linearly_beyond_the_table():
    base = EX + "ThermalWarmUp"
    p = wm.gear_parameters(base)
    T_start = p.T_table[-1] + 5.0            # tables held: P_loss constant
    mods = f"G=0, gear(T_start={T_start!r})"
    model, r = wm.run_variant(base, mods)
    p.T_start = T_start
    w_worm, tau_load = param(model, "w_worm"), param(model, "tau_load")
    P_loss = float(oracle.gear_state(p, w_worm, 0.0, tau_load, T_start)["P_loss"])
    expected = T_start + P_loss / p.C_th * r["time"]
    assert float(np.max(np.abs(r["T"] - expected))) < 1e-7 * (expected[-1] - T_start)
    assert np.all(r["Q_flow"] == 0.0)


def test_without_heat_exchange_inside_the_table_the_rise_follows_the_efficiency():
    base = EX + "ThermalWarmUp"
    model, r = wm.run_variant(base, "G=0", TIGHT_THERMAL)
    p = wm.gear_parameters(base)
    w_worm, tau_load = param(model, "w_worm"), param(model, "tau_load")
    P = oracle.gear_state(p, w_worm, 0.0, tau_load, r["T"])["P_loss"]
    # better efficiency when warm: P_loss falls, the rise slows down, energy still balances
    assert P[-1] < P[0] * 0.95
    assert np.all(np.diff(r["T"], 2) <= 1e-9)
    E = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * np.diff(r["time"]))])
    assert float(np.max(np.abs(p.C_th * (r["T"] - p.T_start) - E))) < 1e-4 * E[-1]


# ------------------------------------------------------------------ Torsen T-1

def torsen_pointwise(p, r, inputs, J_C, J_L, J_R, every=5):
    idx = np.arange(0, len(r["time"]), every)
    dev = {"tau_axle_L": 0.0, "tau_axle_R": 0.0, "a_d": 0.0}
    scale = {k: 1e-12 for k in dev}
    for i in idx:
        fo = oracle.torsen_forces(p, (r["caseInertia.w"][i], r["w_d"][i]), inputs, J_C, J_L, J_R)
        have = {"tau_axle_L": r["differential.tau_axle_L"][i], "tau_axle_R": r["differential.tau_axle_R"][i],
                "a_d": 0.5 * (r["leftAxle.a"][i] - r["rightAxle.a"][i])}
        for k in dev:
            dev[k] = max(dev[k], abs(have[k] - fo[k]))
            scale[k] = max(scale[k], abs(fo[k]))
    return {k: dev[k] / max(1.0, scale[k]) for k in dev}


def torsen_inputs(model):
    return dict(tau_case=param(model, "tau_case"), tau_left=param(model, "tau_left"),
                tau_right=param(model, "tau_right"))


def test_torsen_bias_ratio_while_slipping():
    model, r = wm.example_run("TorsenBiasRatio")
    p = wm.gear_parameters(EX + "TorsenBiasRatio", "differential")
    expected = oracle.torsen_bias_ratio(p)
    slipping = (np.abs(r["differential.p_mesh_L"]) > 20 * p.p_th) & \
               (np.abs(r["differential.p_mesh_R"]) > 20 * p.p_th)
    assert slipping.mean() > 0.8
    assert rel_dev(r["bias_ratio"][slipping], expected) < 1e-3
    assert r["bias_ratio"][0] == 1.0                   # at rest the lossless split: equal torques
    assert not np.any(r["differential.locked"])        # the smooth formulation never locks
    # the left axle (low grip) runs faster; the slower right one gets the larger torque
    assert np.all(r["w_d"][slipping] > 0)
    assert np.all(r["differential.tau_axle_R"][slipping] > r["differential.tau_axle_L"][slipping])
    J = [float(model.parameters[f"{n}.J"].value) for n in ("caseInertia", "leftAxle", "rightAxle")]
    dev = torsen_pointwise(p, r, torsen_inputs(model), *J)
    assert max(dev.values()) < 1e-8, dev


def test_torsen_kinematics_and_power_balance():
    model, r = wm.example_run("TorsenBiasRatio")
    p = wm.gear_parameters(EX + "TorsenBiasRatio", "differential")
    w_L, w_R, w_C = r["leftAxle.w"], r["rightAxle.w"], r["caseInertia.w"]
    assert float(np.max(np.abs(w_L + w_R - 2 * w_C))) < 1e-12 * float(np.max(np.abs(w_C)))
    np.testing.assert_allclose(r["w_d"], 0.5 * (w_L - w_R), rtol=0, atol=1e-12)
    # the worm coupling: equal worm torques of both gears (massless worms)
    R = p.ratio
    f_L = oracle.mesh_factor(r["differential.p_mesh_L"], p.eta_WG, p.eta_GW, p.p_th)
    f_R = oracle.mesh_factor(r["differential.p_mesh_R"], p.eta_WG, p.eta_GW, p.p_th)
    worm_L = -r["differential.tau_SLm"] * f_L / R
    worm_R = -r["differential.tau_SRm"] * f_R / R
    np.testing.assert_allclose(worm_L, worm_R, rtol=0, atol=1e-10 * float(np.max(np.abs(worm_L))))
    # port powers of the massless differential: all of it is dissipated, never negative
    ports = (r["differential.carrier.tau"] * w_C + r["differential.left.tau"] * w_L
             + r["differential.right.tau"] * w_R)
    np.testing.assert_allclose(ports, r["differential.P_loss"], rtol=0,
                               atol=1e-9 * float(np.max(np.abs(r["differential.P_loss"]))))
    assert float(np.min(r["differential.P_loss"])) >= -1e-9


@pytest.mark.parametrize("p_th", [1.0, 1e-3])
def test_self_locking_torsen_locks(p_th):
    """A self-locking differential (stick/slip formulation): case and axles accelerate as
    one rigid body at any p_th (rumoca could not converge on the smooth law below 10 W)."""
    base = EX + "TorsenBiasRatio"
    mods = f"differential(eta_WG=0.45, eta_GW=-0.2, p_th={p_th!r})"
    model, r = wm.run_variant(base, mods)
    p = wm.gear_parameters(base, "differential", modifiers=mods)
    assert p.eta_GW < 0 and oracle.torsen_stick_slip(p)
    inputs = torsen_inputs(model)
    J = [float(model.parameters[f"{n}.J"].value) for n in ("caseInertia", "leftAxle", "rightAxle")]
    a_rigid = sum(inputs.values()) / sum(J)
    for name in ("caseInertia.a", "leftAxle.a", "rightAxle.a"):
        assert rel_dev(r[name], a_rigid) < 1e-9, name
    assert np.all(r["differential.locked"])
    assert float(np.max(np.abs(r["w_d"]))) < 1e-12 * r["caseInertia.w"][-1]
    assert float(np.max(np.abs(r["energyError"]))) < 1e-9 * float(np.max(np.abs(r["W_in"])))
    # with the same loads and eta_GW > 0 the axles slip
    _, free = wm.example_run("TorsenBiasRatio")
    assert free["w_d"][-1] > 1.0


def test_locked_torsen_example_stays_locked_through_its_steps():
    model, r = wm.example_run("LockedTorsen")
    assert np.all(r["locked"])
    assert float(np.max(np.abs(r["w_d"]))) < 1e-12
    assert np.any(r["bias_ratio"] < 0)                  # carries torques of opposite signs
    assert float(np.max(np.abs(r["energyError"]))) < 1e-8 * float(np.max(r["E_kin"]))
    # the same as the FMU's stick/slip oracle: one rigid body under the summed torques
    t = r["time"]
    tau = (np.where(t < 1, 400.0, 0.0) + np.where(t < 1.4, -60.0, 20.0) + np.where(t < 0.6, -50.0, -300.0))
    w = np.concatenate([[0.0], np.cumsum(0.5 * (tau[1:] + tau[:-1]) * np.diff(t))]) / (0.05 + 1.2 + 60.0)
    assert rel_dev(r["caseInertia.w"], w) < 2e-3          # trapezoid of a stepped torque


def test_near_locking_torsen_locks_then_slips_at_its_bias():
    base = EX + "LockedTorsen"
    mods = "differential(eta_GW=0.05)"
    model, r = wm.run_variant(base, mods)
    slipping = ~r["differential.locked"].astype(bool)
    assert r["differential.locked"][0] and slipping.any()
    # locked while driven (traction ratio about 5.6); in coast, with the case free, the
    # axles need torques of opposite signs: it slips, at the bias ratio
    assert np.all(r["differential.locked"][r["time"] < 1.0])
    late = slipping & (r["time"] > 1.05) & (r["time"] < 1.4)
    assert late.any()
    assert rel_dev(r["bias_ratio"][late], 1 / (0.75 * 0.05)) < 1e-9
    assert float(np.max(np.abs(r["energyError"]))) < 1e-8 * float(np.max(r["E_kin"]))


def test_torsen_slips_on_ice_and_relocks_as_the_stick_slip_oracle():
    """TorsenSlipAndRelock: locked, slipping from 0.5 s (the lock breaks at once), locked
    again after 1.2 s; the speeds follow the oracle run phase by phase."""
    model, r = wm.example_run("TorsenSlipAndRelock")
    p = wm.gear_parameters(EX + "TorsenSlipAndRelock", "differential")
    assert oracle.torsen_stick_slip(p) and p.eta_GW > 0
    t, locked = r["time"], r["locked"].astype(bool)
    assert np.all(locked[t < 0.5]) and np.all(locked[t > 1.4])
    slipping = ~locked
    assert slipping[(t > 0.5) & (t < 1.2)].all()
    # while slipping the axle torques are at the bias ratio
    assert rel_dev(r["bias_ratio"][slipping], 1 / (p.eta_WG * p.eta_GW)) < 1e-9
    J = dict(J_C=0.05, J_L=1.2, J_R=60.0)
    phases = [(0.0, 0.5, -180.0), (0.5, 1.2, -10.0), (1.2, 2.0, -250.0)]
    w_C, w_d = 0.0, 0.0
    for start, stop, tau_left in phases:
        inputs = dict(tau_case=400.0, tau_left=tau_left, tau_right=-180.0)
        o = oracle.simulate_torsen(p, inputs, stop - start, 1e-3, w_C_start=w_C, w_d_start=w_d, **J)
        w_C, w_d = float(o["w_C"][-1]), float(o["w_d"][-1])
        i = int(np.argmin(np.abs(t - stop)))
        assert abs(r["caseInertia.w"][i] - w_C) < 1e-6 * (1 + abs(w_C)), (stop, r["caseInertia.w"][i], w_C)
        assert abs(r["w_d"][i] - w_d) < 1e-6 * (1 + abs(w_C)), (stop, r["w_d"][i], w_d)
        # the mode of the phase's last output row before its end (at 0.5 s the load steps)
        assert o["locked"][-1] == locked[np.searchsorted(t, stop - 1e-9) - 1], stop
    assert float(np.max(np.abs(r["energyError"]))) < 1e-8 * float(np.max(r["E_kin"]))


def test_torsen_thermal_mass_is_that_of_the_whole_differential():
    base = EX + "TorsenBiasRatio"
    mods = "differential(frictionModel=WormGear.Types.FrictionModel.TemperatureDependentEfficiency, useThermalMass=true, C_th=200)"
    _, r = wm.run_variant(base, mods)
    p = wm.gear_parameters(base, "differential", modifiers=mods)
    rise = r["differential.T"] - p.T_start
    assert rise[-1] > 1.0
    # adiabatic (heat port unconnected): C_th*(T - T_start) = E_loss, C_th that of the differential
    assert float(np.max(np.abs(p.C_th * rise - r["E_loss"]))) < 1e-6 * r["E_loss"][-1]
    eta_WG, _ = oracle.efficiencies(p, r["differential.T"])
    np.testing.assert_allclose(r["differential.eta_WG_eff"], eta_WG, rtol=1e-13)


FIXED_TEMPERATURE_GEAR = """
model {name} "The gear's heat port held at 80 degC, default thermal settings: T is the port's"
  WormGear.Components.SunPlanetWormGear gear(
    frictionModel=WormGear.Types.FrictionModel.TemperatureDependentEfficiency);
  WormGear.Components.Fixed carrier;
  WormGear.Sources.Speed worm(w_ref=100);
  WormGear.Sources.ConstantTorque load(tau_constant=-5);
  WormGear.Thermal.FixedTemperature ambient(T=353.15);
equation
  connect(carrier.flange, gear.carrier);
  connect(worm.flange, gear.worm);
  connect(load.flange, gear.sun);
  connect(gear.heatPort, ambient.port);
end {name};
"""


def test_a_heat_port_at_a_fixed_temperature_initialises():
    """The temperature is not fixed twice: with the default settings (no thermal mass of the
    gear's own, as the MSL's heat ports) the port's fixed temperature sets T, and all the loss
    leaves through the port."""
    _, r = wm.run_source(FIXED_TEMPERATURE_GEAR, dict(StopTime=1.0, Interval=0.01, Tolerance=1e-8))
    np.testing.assert_allclose(r["gear.T"], 353.15, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r["gear.Q_flow"], -r["gear.P_loss"], rtol=1e-9, atol=1e-9)
    assert np.max(r["gear.P_loss"]) > 1.0


HEAT_PORT_CHOICE = """
model {name} "A worm at 100 rad/s against a sun load: useHeatPort = USE"
  WormGear.Components.SunPlanetWormGear gear(
    frictionModel=WormGear.Types.FrictionModel.FRICTION, useHeatPort=USE, useThermalMass=true,
    T_table={{253.15, 293.15, 373.15}}, eta_WG_table={{0.6, 0.8, 0.9}}, eta_GW_table={{0.5, 0.6, 0.7}},
    T_start=300, C_th=2);
  WormGear.Components.Fixed carrier;
  WormGear.Sources.Speed worm(w_ref=100);
  WormGear.Sources.ConstantTorque load(tau_constant=-5);
equation
  connect(carrier.flange, gear.carrier);
  connect(worm.flange, gear.worm);
  connect(load.flange, gear.sun);
end {name};
"""


def test_the_heat_port_is_a_choice_for_every_friction_model():
    """MSL style: useHeatPort = true (with useThermalMass) gives a constant-efficiency gear its thermal mass (an
    unconnected port: adiabatic, C_th*der(T) = P_loss); useHeatPort = false keeps a
    temperature-dependent gear at T_start with the table values there."""
    src = HEAT_PORT_CHOICE.replace("USE", "true").replace("FRICTION", "ConstantEfficiency")
    _, r = wm.run_source(src, dict(StopTime=2.0, Interval=0.01, Tolerance=1e-10))
    rise = r["gear.T"][-1] - 300.0
    heat = np.trapezoid(r["gear.P_loss"], r["time"]) / 2.0
    assert rise > 1.0 and rise == pytest.approx(heat, rel=1e-6)
    assert np.ptp(r["gear.eta_WG_eff"]) == 0.0           # constant efficiency stays constant
    src = HEAT_PORT_CHOICE.replace("USE", "false").replace("FRICTION", "TemperatureDependentEfficiency")
    _, r = wm.run_source(src, dict(StopTime=2.0, Interval=0.01, Tolerance=1e-10))
    np.testing.assert_array_equal(r["gear.T"], 300.0)
    want = np.interp(300.0, [253.15, 293.15, 373.15], [0.6, 0.8, 0.9])
    np.testing.assert_allclose(r["gear.eta_WG_eff"], want, rtol=1e-14)
    assert np.min(r["gear.P_loss"]) > 1.0


# A near-locking Torsen (bias 1/(0.5*0.15) = 13.3) from rest, all torques ramping from 0 in
# 0.5 s to a split the lock cannot hold (19.6): the lock reserve starts at exactly zero and
# falls at once. The FMU's Model Exchange must slip like this (tests/test_model_exchange.py).
RAMPED_NEAR_LOCKING_TORSEN = torsen_from_start.torsen_bench(
    "{name}", "ratio=4, eta_WG=0.5, eta_GW=0.15, mu_WC=0.002, mu_SC=0.01", 0.05, 60,
    "2000*min(time/0.5, 1)", "-60*min(time/0.5, 1)", "-50*min(time/0.5, 1)",
    "A lock that must fail from a zero reserve")


def ramped_near_locking_w_L(fmu_path: str) -> float:
    """The left axle speed at 2 s of the same set-up through the TorsenT1 FMU in
    Co-Simulation at a 1 ms step (inputs held over each step: 3e-4 from the ramps)."""
    from fmu_helpers import co_simulate

    def ramps(t):
        r = min(t / 0.5, 1.0)
        return dict(tau_case=2000.0 * r, tau_left=-60.0 * r, tau_right=-50.0 * r)
    sv = dict(ratio=4.0, eta_WG=0.5, eta_GW=0.15, J_C=0.05, J_L=1.2, J_R=60.0, mu_WC=0.002,
              mu_SC=0.01)
    return float(co_simulate(fmu_path, sv, ramps, 2.0, 1e-3, ["w_L"])["w_L"][-1])


def test_a_lock_that_must_fail_from_a_zero_reserve_slips(fmu_paths):
    _, r = wm.run_source(RAMPED_NEAR_LOCKING_TORSEN, dict(StopTime=2.0, Interval=0.01, Tolerance=1e-8))
    assert np.abs(r["differential.w_d"]).max() > 30.0
    assert r["leftAxle.w"][-1] == pytest.approx(ramped_near_locking_w_L(fmu_paths["TorsenT1"]), rel=1e-3)


# ------------------------------------------------------------------ heavy loads: the limit law

def hoist_inputs(t: float) -> tuple[float, float]:
    """The motor torque of Examples.HeavySelfLockingHoist and its load, as (tau_worm, tau_sun)."""
    tau_worm = (0.0 if t < 0.5 else 60.0 if t < 1.5 else 0.0 if t < 2.5 else -6.5 if t < 3.5 else 0.0)
    return tau_worm, -500.0


def test_heavy_self_locking_hoist_agrees_with_the_oracle():
    """The gear's limit law (meshLaw = Limit) through hold, lift, stop, hold, lower and jam
    agrees with the oracle's independent limit law (whose inputs change at the steps of the
    output grid, as the example's do), holds the drum at exactly zero speed, lifts at the
    closed form and keeps the energy balance across the stops."""
    model, r = wm.example_run("HeavySelfLockingHoist")
    p = oracle.GearParameters(ratio=25.0, frictionParameterization=oracle.GEOMETRY,
                              lambda_=param(model, "gear.lambda"), k=param(model, "gear.k"))
    J_S, J_P = param(model, "J_S"), param(model, "J_P")
    o = oracle.simulate_worm_drive_limit(p, J_P, J_S, hoist_inputs, 4.0, 0.01)
    # the model's rows at the grid points, before the events there (the oracle's inputs
    # change in the step that follows a grid point)
    rows = np.searchsorted(r["time"], o["time"] - 1e-9, side="left")
    assert np.abs(r["w_S"][rows] - o["w_S"]).max() < 1e-6 * np.abs(o["w_S"]).max()
    held = r["held"][rows].astype(bool)
    assert np.mean(held == o["held"]) > 0.98 and np.all(r["w_S"][rows][held] == 0.0)
    eta_WG = oracle.efficiencies(p)[0]
    a_lift = (-500.0 + eta_WG * 25.0 * 60.0) / (J_S + eta_WG * J_P * 25.0 ** 2)
    lifting = (r["time"] > 0.6) & (r["time"] < 1.4)
    assert np.abs(r["drum.a"][lifting] - a_lift).max() < 1e-9 * abs(a_lift)
    assert np.abs(r["energyError"]).max() < 1e-6 * r["W_in"].max()
    assert r["E_loss"][-1] == pytest.approx(o["E_loss"][-1], rel=1e-6)


def test_a_jam_the_model_does_not_handle_is_an_error_naming_it():
    """Without jamHandled the gear cannot stop inertias it does not own: the jam at 3.5 s
    stops the simulation with the assert's message instead of a wrong motion."""
    import rumoca
    model = wm.load_variant(EX + "HeavySelfLockingHoist", "gear(jamHandled=false)",
                            wm.unique_name("Jam"), wm.shared_session())
    with pytest.raises(rumoca.SimulationError) as err:
        wm.simulate(model, dict(StopTime=4.0, Interval=0.01, Tolerance=1e-8))
    assert "the limit law jams" in str(err.value) and "jamHandled" in str(err.value)


def test_limit_law_near_self_locking_hoist_back_drives_at_the_closed_form():
    """The 600 kg hoist (eta_GW = +0.027, J_S = 20 kg.m^2, where the smooth law's mesh torque is
    not unique) with the gear's limit law: the drum back-drives at
    a_S = eta_GW*T_S/(eta_GW*J_S + J_P*R^2), the value MSL 4.0.0's LossyGear gives."""
    mods = ("J_S=20, J_P=0.001, tau_0=-196.2, gear(ratio=30, meshLaw=WormGear.Types.MeshLaw.Limit, "
            "frictionParameterization=WormGear.Types.FrictionParameterization.FrictionCoefficientAndGeometry, "
            "k=0.08, lambda=0.08726646259971647)")
    model, r = wm.run_variant(EX + "SunBackDrivesWorm", mods)
    p = oracle.GearParameters(ratio=30.0, frictionParameterization=oracle.GEOMETRY,
                              lambda_=0.08726646259971647, k=0.08)
    eta_GW = oracle.efficiencies(p)[1]
    a = eta_GW * -196.2 / (eta_GW * 20.0 + 0.001 * 30.0 ** 2)
    assert a == pytest.approx(-3.65416, rel=1e-5)
    assert r["sunInertia.a"][-1] == pytest.approx(a, rel=1e-9)


# ------------------------------------------------------------------ loads from t = 0

@pytest.mark.parametrize("shape", sorted(torsen_from_start.SHAPES))
@pytest.mark.parametrize("case", sorted(torsen_from_start.CASES))
def test_torsen_loaded_from_the_start_agrees_with_the_fmu(case, shape, native_fmu_dir):
    """Loads applied from t = 0 (most vehicle models), as steps and as ramps: a lock whose
    reserve is already used up at the start slips at once, as the FMU's does; one that holds
    stays locked until its reserve is used up."""
    _, r = wm.run_source(torsen_from_start.source(case, shape, "{name}"),
                         dict(StopTime=torsen_from_start.STOP_TIME, Interval=0.01, Tolerance=1e-8))
    f = torsen_from_start.fmu_reference(str(native_fmu_dir / "TorsenT1.fmu"), case, shape)
    torsen_from_start.compare(r, f)


NO_THERMAL_MASS_GEAR = """
model {name} "The gear without a thermal mass of its own, on a fixed temperature through a conductor"
  WormGear.Components.SunPlanetWormGear gear(useHeatPort=true, useThermalMass=false, C_th=0);
  WormGear.Components.Fixed carrier;
  WormGear.Sources.Speed worm(w_ref=100);
  WormGear.Sources.ConstantTorque load(tau_constant=-5);
  WormGear.Thermal.ThermalConductor housing(G=2);
  WormGear.Thermal.FixedTemperature ambient(T=313.15);
equation
  connect(carrier.flange, gear.carrier);
  connect(worm.flange, gear.worm);
  connect(load.flange, gear.sun);
  connect(gear.heatPort, housing.port_a);
  connect(housing.port_b, ambient.port);
end {name};
"""


def test_a_gear_without_its_own_thermal_mass_is_set_by_its_port():
    """useThermalMass = false (the MSL's pattern, C_th = 0 accepted): no temperature state of
    its own, every watt of loss leaves through the port, and the gear sits where the
    conductor carries it away, T = T_ambient + P_loss/G. (Constant efficiency here: rumoca
    0.10.2 does not initialize the implicit loop through temperature-dependent tables;
    omc does, tests/test_openmodelica.py.)"""
    _, r = wm.run_source(NO_THERMAL_MASS_GEAR, dict(StopTime=1.0, Interval=0.01, Tolerance=1e-8))
    np.testing.assert_allclose(r["gear.Q_flow"], -r["gear.P_loss"], rtol=1e-12)
    np.testing.assert_allclose(r["gear.T"], 313.15 + r["gear.P_loss"] / 2.0, rtol=1e-9)
    assert r["gear.P_loss"].min() > 1.0
