"""The FMUs against physics.md: analytic cases, invariants, the oracle, ME against CS."""
import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from fmu_helpers import Instance, co_simulate, is_native, require_native
from conftest import fmi_versions_fixture
from wormgear import oracle
from wormgear.oracle import GearParameters

DEG = math.pi / 180.0

# Friction configurations covering every model and parameterization, self-locking and
# viscous losses. Each is a GearParameters with the FMU defaults elsewhere.
GEAR_CASES = {
    "ideal": GearParameters(frictionModel=oracle.NO_MESHING_LOSSES),
    "ideal_viscous": GearParameters(frictionModel=oracle.NO_MESHING_LOSSES, mu_WC=0.01, mu_SC=0.3),
    "geometry": GearParameters(frictionParameterization=oracle.GEOMETRY, alpha=20 * DEG,
                               lambda_=10 * DEG, k=0.08),
    "geometry_selflocking": GearParameters(frictionParameterization=oracle.GEOMETRY,
                                           alpha=20 * DEG, lambda_=3 * DEG, k=0.1, mu_SC=0.05),
    "efficiencies": GearParameters(eta_WG=0.85, eta_GW=0.6, p_th=0.5, mu_WC=0.002),
    "efficiencies_selflocking": GearParameters(eta_WG=0.6, eta_GW=-0.4, p_th=2.0),
    "temperature": GearParameters(frictionModel=oracle.TEMPERATURE_DEPENDENT, T_start=330.0,
                                  mu_SC=0.1),
}
W_P = [-50.0, -3.0, 0.0, 0.7, 40.0]
W_C = [-2.0, 0.0, 5.0]
TAU_S = [-30.0, -0.01, 0.0, 12.0]

# every test of this module runs on the FMI 2.0 and on the FMI 3.0 FMUs
fmu_paths = fmi_versions_fixture()


def with_thread(p: GearParameters, thread: int) -> GearParameters:
    q = GearParameters(**{**p.__dict__})
    q.threadType = thread
    return q


@pytest.mark.parametrize("thread", [oracle.RIGHT_HAND, oracle.LEFT_HAND], ids=["right", "left"])
@pytest.mark.parametrize("case", sorted(GEAR_CASES))
def test_prescribed_speed_grid_matches_oracle(fmu_paths, case, thread):
    """Sun speed, worm and carrier torques and loss power to 1e-12 relative."""
    p = with_thread(GEAR_CASES[case], thread)
    names = ["w_S", "tau_P", "tau_C", "P_loss", "p_mesh", "f_mesh"]
    with Instance(fmu_paths["SunPlanetWormGear"], "CS", p.fmu_start_values()) as inst:
        inst.initialize()
        for w_P in W_P:
            for w_C in W_C:
                for tau_S in TAU_S:
                    inst.set({"w_P": w_P, "w_C": w_C, "tau_S": tau_S})
                    got = dict(zip(names, inst.get(*names)))
                    want = oracle.gear_state(p, w_P, w_C, tau_S, T=p.T_start)
                    port_power = abs(tau_S * got["w_S"]) + abs(got["tau_P"] * w_P) + abs(got["tau_C"] * w_C)
                    for name in ("w_S", "tau_P", "tau_C", "p_mesh", "f_mesh"):
                        assert got[name] == pytest.approx(float(want[name]), rel=1e-12, abs=1e-13), \
                            (name, w_P, w_C, tau_S)
                    # The loss is a difference of port powers: round-off scales with them.
                    assert got["P_loss"] == pytest.approx(float(want["P_loss"]), rel=1e-12,
                                                          abs=1e-13 * (1 + port_power))
                    # Kinematics exact, power balance to round-off, dissipation >= 0.
                    assert got["w_S"] - w_C - w_P / oracle.r_wg(p) == pytest.approx(0.0, abs=1e-13)
                    balance = tau_S * got["w_S"] + got["tau_P"] * w_P + got["tau_C"] * w_C
                    assert balance == pytest.approx(got["P_loss"], abs=1e-13 * (1 + port_power))
                    assert got["P_loss"] >= -1e-13 * (1 + port_power)


def test_thread_symmetry(fmu_paths):
    """Left hand equals right hand with w_P and tau_P negated."""
    p = GEAR_CASES["efficiencies"]
    with Instance(fmu_paths["SunPlanetWormGear"], "CS", with_thread(p, 1).fmu_start_values()) as right, \
         Instance(fmu_paths["SunPlanetWormGear"], "CS", with_thread(p, 2).fmu_start_values()) as left:
        right.initialize()
        left.initialize()
        for w_P, tau_S in [(40.0, -30.0), (-3.0, 12.0), (0.7, -0.01)]:
            right.set({"w_P": w_P, "w_C": 1.5, "tau_S": tau_S})
            left.set({"w_P": -w_P, "w_C": 1.5, "tau_S": tau_S})
            assert left.get("w_S") == right.get("w_S")
            assert left.get("tau_P") == -right.get("tau_P")
            assert left.get("P_loss") == right.get("P_loss")


def test_unit_efficiency_is_the_ideal_gear_exactly(fmu_paths):
    """eta = 1 and mu = 0 give tau_S + R_WG*tau_P = 0 and zero loss, bit for bit."""
    p = GearParameters(eta_WG=1.0, eta_GW=1.0)
    with Instance(fmu_paths["SunPlanetWormGear"], "CS", p.fmu_start_values()) as inst:
        inst.initialize()
        for w_P, tau_S in [(40.0, -30.0), (-3.0, 12.0), (123.4, 5.5)]:
            inst.set({"w_P": w_P, "w_C": -0.3, "tau_S": tau_S})
            tau_P, tau_C, P_loss, f = inst.get("tau_P", "tau_C", "P_loss", "f_mesh")
            assert f == 1.0 and P_loss == 0.0 and tau_C == -tau_S
            assert tau_P == -tau_S / p.ratio


# ----------------------------------------------------------------- worm drive bench

J_P, J_S = 1e-3, 0.5  # the WormDrive defaults


def drive_run(fmu_paths, p: GearParameters, tau_worm, tau_sun, stop=1.0, step=1e-3, **extra):
    start = {**p.fmu_start_values(), "J_P": J_P, "J_S": J_S, **extra}
    return co_simulate(fmu_paths["WormDrive"], start, {"tau_worm": tau_worm, "tau_sun": tau_sun},
                       stop, step, ["w_S", "a_S", "p_mesh", "f_mesh", "P_loss", "E_loss", "E_kin",
                                    "W_in", "w_P", "tau_P", "tau_S"])


@pytest.mark.parametrize("thread", [1, 2], ids=["right", "left"])
def test_worm_drive_constant_acceleration(fmu_paths, thread):
    p = GearParameters(eta_WG=0.8, eta_GW=0.6, threadType=thread)
    tau_0 = 2.0 if thread == 1 else -2.0   # the worm turns the sun positive in both cases
    r = drive_run(fmu_paths, p, tau_0, 0.0)
    want = oracle.worm_drive_acceleration(p, J_P, J_S, tau_0)
    late = r["time"] >= 0.1
    assert np.all(r["p_mesh"][late] > 10 * p.p_th)
    np.testing.assert_allclose(r["a_S"][late], want, rtol=1e-6)
    slope = (r["w_S"][-1] - r["w_S"][500]) / (r["time"][-1] - r["time"][500])
    assert slope == pytest.approx(want, rel=1e-6)


def test_back_drive_constant_acceleration(fmu_paths):
    p = GearParameters(eta_WG=0.8, eta_GW=0.6)
    r = drive_run(fmu_paths, p, 0.0, 50.0)
    want = oracle.back_drive_acceleration(p, J_P, J_S, 50.0)
    late = r["time"] >= 0.1
    assert np.all(r["p_mesh"][late] < -10 * p.p_th)
    np.testing.assert_allclose(r["a_S"][late], want, rtol=1e-6)


def test_worm_drive_follows_oracle_trajectory(fmu_paths):
    """Whole trajectory, transient near p = 0 included, with viscous losses."""
    p = GearParameters(eta_WG=0.8, eta_GW=0.6, p_th=20.0, mu_WC=1e-4, mu_SC=0.02)
    r = drive_run(fmu_paths, p, 1.0, -2.0, stop=0.5)
    o = oracle.simulate_worm_drive(p, J_P, J_S, 1.0, -2.0, 0.5, 1e-4)
    np.testing.assert_allclose(r["w_S"], o["w_S"][::10], rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("p_th", [1.0, 0.1])
def test_self_locking_creeps_and_never_runs_away(fmu_paths, p_th):
    p = GearParameters(eta_WG=0.7, eta_GW=-0.5, p_th=p_th)
    tau_0 = 100.0
    r = drive_run(fmu_paths, p, 0.0, tau_0, stop=2.0)
    creep = oracle.creep_speed(p, tau_0)
    assert creep < 0.05 * p_th  # proportional to p_th
    assert np.all(np.abs(r["w_S"]) <= 1.0001 * creep)
    assert r["w_S"][-1] == pytest.approx(creep, rel=1e-3)


def test_positive_back_efficiency_accelerates_where_self_locking_creeps(fmu_paths):
    p = GearParameters(eta_WG=0.7, eta_GW=0.3)
    r = drive_run(fmu_paths, p, 0.0, 100.0, stop=0.5)
    assert r["w_S"][-1] > 100 * oracle.creep_speed(GearParameters(eta_WG=0.7, eta_GW=-0.5), 100.0)
    assert r["w_S"][-1] == pytest.approx(0.5 * oracle.back_drive_acceleration(p, J_P, J_S, 100.0), rel=1e-3)


def test_worm_drive_energy_balance(fmu_paths):
    """Work in = kinetic energy + dissipated energy, in every regime."""
    p = GearParameters(eta_WG=0.8, eta_GW=0.5, mu_WC=1e-3, mu_SC=0.05)
    for tau_worm, tau_sun in [(2.0, 0.0), (0.0, 40.0), (1.0, -30.0)]:
        r = drive_run(fmu_paths, p, tau_worm, tau_sun, stop=0.5)
        np.testing.assert_allclose(r["W_in"], r["E_kin"] + r["E_loss"], rtol=1e-8, atol=1e-10)
        assert np.all(r["P_loss"] >= 0.0)


def test_worm_drive_model_exchange_agrees_with_co_simulation(fmu_paths):
    require_native(fmu_paths["WormDrive"], "Co-Simulation as accurate as Model Exchange (our CS solver)")
    p = GearParameters(eta_WG=0.8, eta_GW=0.6, p_th=5.0, mu_SC=0.01)
    start = {**p.fmu_start_values(), "tau_worm": 1.5, "tau_sun": -3.0}
    cs = simulate_fmu(fmu_paths["WormDrive"], fmi_type="CoSimulation", start_values=start,
                      stop_time=1.0, output_interval=0.01, output=["w_S", "E_loss"])
    me = simulate_fmu(fmu_paths["WormDrive"], fmi_type="ModelExchange", start_values=start,
                      stop_time=1.0, output_interval=0.01, relative_tolerance=1e-10,
                      output=["w_S", "E_loss"])
    np.testing.assert_allclose(me["w_S"], cs["w_S"], rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(me["E_loss"], cs["E_loss"], rtol=1e-6, atol=1e-8)


# ----------------------------------------------------------------- Torsen T-1

TORSEN = GearParameters(ratio=4.0, eta_WG=0.75, eta_GW=0.5)
TORSEN_OUT = ["w_C", "w_d", "w_L", "w_R", "tau_axle_L", "tau_axle_R", "bias_ratio", "P_loss",
              "E_loss", "E_kin", "W_in", "p_mesh_L", "p_mesh_R"]


def torsen_run(fmu_paths, p, inputs, stop=1.0, step=1e-3, **extra):
    return co_simulate(fmu_paths["TorsenT1"], {**p.fmu_start_values(), **extra}, inputs, stop,
                       step, TORSEN_OUT)


def test_torsen_bias_ratio_while_slipping(fmu_paths):
    r = torsen_run(fmu_paths, TORSEN, {"tau_case": 200.0, "tau_left": -20.0, "tau_right": -150.0})
    slip_power = np.minimum(np.abs(r["p_mesh_L"]), np.abs(r["p_mesh_R"]))
    late = slip_power > 50 * TORSEN.p_th
    assert late[-200:].all()
    np.testing.assert_allclose(r["bias_ratio"][late], oracle.torsen_bias_ratio(TORSEN), rtol=1e-3)
    assert np.all(r["w_L"][1:] > r["w_R"][1:])  # the lightly loaded axle is the fast one
    np.testing.assert_allclose(r["w_L"] + r["w_R"], 2 * r["w_C"], rtol=0, atol=1e-12 * np.abs(r["w_L"]).max())


def test_torsen_follows_oracle_trajectory(fmu_paths):
    inputs = {"tau_case": 200.0, "tau_left": -20.0, "tau_right": -150.0}
    p = GearParameters(**{**TORSEN.__dict__, "mu_WC": 0.01, "mu_SC": 0.05, "p_th": 10.0})
    r = torsen_run(fmu_paths, p, inputs, stop=0.5)
    o = oracle.simulate_torsen(p, inputs, 0.5, 1e-4)
    np.testing.assert_allclose(r["w_d"], o["w_d"][::10], rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(r["tau_axle_R"], o["tau_axle_R"][::10], rtol=1e-6, atol=1e-6)


def test_torsen_speed_drive(fmu_paths):
    inputs = {"w_case": 10.0, "a_case": 0.0, "tau_left": -20.0, "tau_right": -150.0}
    r = torsen_run(fmu_paths, TORSEN, inputs, stop=0.5, caseDrive=2, w_d_start=0.5)
    o = oracle.simulate_torsen(TORSEN, inputs, 0.5, 1e-4, case_drive=oracle.CASE_SPEED, w_d_start=0.5)
    assert np.all(r["w_C"] == 10.0)
    np.testing.assert_allclose(r["w_d"], o["w_d"][::10], rtol=1e-6, atol=1e-8)


def test_torsen_self_locking_locks(fmu_paths):
    p = GearParameters(ratio=4.0, eta_WG=0.6, eta_GW=-0.2)
    r = torsen_run(fmu_paths, p, {"tau_case": 200.0, "tau_left": -20.0, "tau_right": -150.0})
    # Locked: the axles share the motion; the slip stays at creep level (~p_th/torque).
    assert np.abs(r["w_d"]).max() < 0.05
    assert r["w_C"][-1] > 1.0


def test_torsen_energy_balance(fmu_paths):
    p = GearParameters(**{**TORSEN.__dict__, "mu_WC": 0.01, "mu_SC": 0.05})
    r = torsen_run(fmu_paths, p, {"tau_case": 200.0, "tau_left": -20.0, "tau_right": -150.0},
                   w_C_start=3.0)
    np.testing.assert_allclose(r["W_in"], r["E_kin"] - r["E_kin"][0] + r["E_loss"], rtol=1e-8,
                               atol=1e-8)
    assert np.all(r["P_loss"] >= 0.0)


# ----------------------------------------------------------------- thermal model

THERMAL = GearParameters(frictionModel=oracle.TEMPERATURE_DEPENDENT, C_th=50.0, T_start=283.15,
                         T_table=(273.15, 303.15, 333.15), eta_WG_table=(0.6, 0.8, 0.9),
                         eta_GW_table=(0.5, 0.7, 0.75))


def test_thermal_rise_rate_and_table(fmu_paths):
    """T rises at P_loss/C_th; the efficiencies follow the table and hold past its end."""
    names = ["T", "P_loss", "eta_WG_eff", "eta_GW_eff", "E_loss", "E_heat"]
    inputs = {"w_P": 200.0, "w_C": 0.0, "tau_S": -40.0, "Q_flow": 0.0}
    r = co_simulate(fmu_paths["SunPlanetWormGear"], THERMAL.fmu_start_values(), inputs, 40.0, 0.05, names)
    rate = np.gradient(r["T"], r["time"])
    np.testing.assert_allclose(rate[1:-1], (r["P_loss"] / THERMAL.C_th)[1:-1], rtol=2e-3)
    initial = oracle.gear_state(THERMAL, 200.0, 0.0, -40.0, T=THERMAL.T_start)
    assert r["P_loss"][0] == pytest.approx(float(initial["P_loss"]), rel=1e-12)
    np.testing.assert_allclose(r["eta_WG_eff"], np.interp(r["T"], THERMAL.T_table, THERMAL.eta_WG_table),
                               rtol=1e-12)
    assert r["T"][-1] > THERMAL.T_table[-1]            # heated past the table's end ...
    assert r["eta_GW_eff"][-1] == THERMAL.eta_GW_table[-1]  # ... where the end value holds
    assert r["P_loss"][-1] < r["P_loss"][0]            # higher efficiency, less loss
    np.testing.assert_allclose(THERMAL.C_th * (r["T"] - THERMAL.T_start), r["E_loss"] + r["E_heat"],
                               rtol=1e-9, atol=1e-9)


def test_thermal_trajectory_matches_oracle(fmu_paths):
    inputs = {"w_P": 200.0, "w_C": 0.0, "tau_S": -40.0, "Q_flow": -30.0}
    r = co_simulate(fmu_paths["SunPlanetWormGear"], THERMAL.fmu_start_values(), inputs, 20.0, 0.1,
                    ["T", "E_heat", "E_loss"])

    def dT(T):
        return (float(oracle.gear_state(THERMAL, 200.0, 0.0, -40.0, T=T)["P_loss"]) - 30.0) / THERMAL.C_th
    T, h, ts = THERMAL.T_start, 0.001, []
    for i in range(20001):
        if i % 100 == 0:
            ts.append(T)
        k1 = dT(T); k2 = dT(T + h / 2 * k1); k3 = dT(T + h / 2 * k2); k4 = dT(T + h * k3)
        T += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(r["T"], ts[:len(r["T"])], rtol=1e-8)
    np.testing.assert_allclose(r["E_heat"], -30.0 * r["time"], rtol=1e-12, atol=1e-9)


def test_constant_efficiency_keeps_temperature(fmu_paths):
    r = co_simulate(fmu_paths["SunPlanetWormGear"], GearParameters().fmu_start_values(),
                    {"w_P": 200.0, "tau_S": -40.0, "Q_flow": 500.0}, 1.0, 0.1, ["T", "E_heat", "E_loss", "P_loss"])
    assert np.all(r["T"] == 293.15) and np.all(r["E_heat"] == 0.0) and r["E_loss"][-1] > 0
    # constant derivatives: each step is one exact Euler step (the solver's fast path)
    np.testing.assert_allclose(r["E_loss"], r["P_loss"][0] * r["time"], rtol=1e-14)


# ----------------------------------------------------------------- every FMU, both interfaces

@pytest.mark.parametrize("name", ["SunPlanetWormGear", "WormDrive", "TorsenT1"])
@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_model_description_valid_and_both_interfaces_run(fmu_paths, name, fmi_type):
    md = read_model_description(fmu_paths[name], validate=True)
    assert md.modelExchange is not None and md.coSimulation is not None
    if is_native(fmu_paths[name]):  # FMU state: what our FMI layer offers, not every tool's
        assert md.modelExchange.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    result = simulate_fmu(fmu_paths[name], fmi_type=fmi_type, stop_time=0.2, output_interval=0.01)
    assert len(result) >= 20
    assert all(np.isfinite(result[n]).all() for n in result.dtype.names)
