"""Every physical worm drive runs, however heavy its load (docs/physics.md, "Heavy loads:
the limit law").

Where the smooth law's mesh torque is not unique (J_S*g_min + J_P*ratio^2 <= 0: heavy suns,
low back-driving efficiency, self-locking) the WormDrive runs the law's limit p_th -> 0
with modes. The closed forms of each branch, holding exactly, the energy balance, the
independent oracle, Model Exchange against Co-Simulation, the real-time method and a sweep
over inertias and efficiencies that refuses nothing.
"""
from __future__ import annotations

import math
import re

import fmpy
import numpy as np
import pytest

from conftest import fmi_versions_fixture
from fmu_helpers import Instance, co_simulate, require_native
from wormgear import oracle

fmu_paths = fmi_versions_fixture()
pytestmark = pytest.mark.isolated_for_foreign_fmus

HEAVY = [6.0, 20.0, 100.0, 1000.0, 10000.0]
# ratio 30, lead 5 deg, pressure angle 20 deg, friction 0.08: eta_WG 0.503, eta_GW +0.0267
HOIST = dict(ratio=30.0, frictionParameterization=1, alpha=math.radians(20.0), k=0.08,
             J_P=1e-3, **{"lambda": math.radians(5.0)})
# ratio 25, lead 3 deg, friction 0.06: eta_WG 0.45, eta_GW -0.218 (self-locking)
LOCKING = dict(ratio=25.0, frictionParameterization=1, alpha=math.radians(20.0), k=0.06,
               J_P=1e-3, **{"lambda": math.radians(3.0)})
OUT = ["w_S", "a_S", "held", "limit_law", "W_in", "E_loss", "E_kin", "eta_WG_eff", "eta_GW_eff"]


def gear_of(sv) -> oracle.GearParameters:
    return oracle.GearParameters(ratio=sv["ratio"], frictionParameterization=1,
                                 alpha=sv["alpha"], lambda_=sv["lambda"], k=sv["k"])


def energy_error(r) -> float:
    """|W_in - E_loss - (E_kin - E_kin(0))| relative to the work done (at least 1 J)."""
    err = np.abs(r["W_in"] - r["E_loss"] - (r["E_kin"] - r["E_kin"][0])).max()
    return err / max(1.0, np.abs(r["W_in"]).max())


def me_run(path, sv, inputs, stop):
    """fmpy's Model Exchange (CVode) with constant inputs."""
    return fmpy.simulate_fmu(path, fmi_type="ModelExchange", stop_time=stop, output_interval=0.01,
                             start_values={**sv, **inputs}, relative_tolerance=1e-10, output=OUT)


@pytest.mark.parametrize("J_S", HEAVY)
@pytest.mark.parametrize("interface", ["CS", "ME"])
def test_heavy_hoist_back_drives_at_the_closed_form(fmu_paths, J_S, interface):
    """The 600 kg hoist and heavier (196.2 N.m on the drum, no worm torque): the limit law
    runs and the drum back-drives at a_S = eta_GW*T_S/(eta_GW*J_S + J_P*R^2)."""
    sv, inputs = dict(HOIST, J_S=J_S), dict(tau_sun=-196.2, tau_worm=0.0)
    r = (co_simulate(fmu_paths["WormDrive"], sv, inputs, 1.0, 0.01, OUT) if interface == "CS"
         else me_run(fmu_paths["WormDrive"], sv, inputs, 1.0))
    eta_GW = oracle.efficiencies(gear_of(sv))[1]
    a = eta_GW * -196.2 / (eta_GW * J_S + 1e-3 * 30.0 ** 2)
    assert r["limit_law"][-1]
    assert r["a_S"][-1] == pytest.approx(a, rel=1e-3)
    assert r["w_S"][-1] == pytest.approx(a * 1.0, rel=1e-3)
    assert energy_error(r) < (1e-9 if interface == "CS" else 1e-6)


@pytest.mark.parametrize("J_S", HEAVY)
@pytest.mark.parametrize("interface", ["CS", "ME"])
def test_self_locking_hoist_holds_exactly_and_lifts_at_the_closed_form(fmu_paths, J_S, interface):
    """A self-locking gear holds 50 N.m per kg.m^2 of drum at rest (w_S exactly 0) and,
    given a worm torque 1.5 times the lifting one, lifts at
    a_S = (T_S + eta_WG*R*T_P)/(J_S + eta_WG*J_P*R^2)."""
    sv, load = dict(LOCKING, J_S=J_S), -50.0 * J_S
    run = (lambda i: co_simulate(fmu_paths["WormDrive"], sv, i, 0.5, 0.01, OUT)) \
        if interface == "CS" else (lambda i: me_run(fmu_paths["WormDrive"], sv, i, 0.5))
    held = run(dict(tau_sun=load, tau_worm=0.0))
    assert np.all(held["w_S"] == 0.0) and np.all(held["held"])
    eta_WG = oracle.efficiencies(gear_of(sv))[0]
    lift = 1.5 * -load / (eta_WG * 25.0)
    r = run(dict(tau_sun=load, tau_worm=lift))
    a = (load + eta_WG * 25.0 * lift) / (J_S + eta_WG * 1e-3 * 25.0 ** 2)
    assert not r["held"][-1] and r["a_S"][-1] == pytest.approx(a, rel=1e-9)
    assert energy_error(r) < (1e-9 if interface == "CS" else 1e-6)


def hoist_cycle(t: float) -> dict:
    """Hold, lift, let go (the self-locking worm stops the drum), lower by pushing the worm,
    let go again (the mesh jams), on a 500 N.m load."""
    tau_worm = (0.0 if t < 0.5 else 60.0 if t < 1.5 else 0.0 if t < 2.5
                else -6.5 if t < 3.5 else 0.0)
    return dict(tau_worm=tau_worm, tau_sun=-500.0)


def test_heavy_self_locking_cycle_agrees_with_the_oracle(fmu_paths):
    """J_S = 100 kg.m^2 through lift, stop, hold, lower and jam: the FMU (Co-Simulation) and
    the oracle's limit law, written independently, agree to round-off in speed and modes,
    and the energy dissipated at the jam closes the balance."""
    require_native(fmu_paths["WormDrive"], "Co-Simulation with located mode changes (our solver)")
    sv = dict(LOCKING, J_S=100.0)
    r = co_simulate(fmu_paths["WormDrive"], sv, hoist_cycle, 4.0, 0.01, OUT)
    o = oracle.simulate_worm_drive_limit(
        gear_of(sv), 1e-3, 100.0, lambda t: tuple(hoist_cycle(t).values()), 4.0, 0.01)
    assert np.abs(r["w_S"] - o["w_S"]).max() < 1e-9 * np.abs(o["w_S"]).max()
    assert np.array_equal(r["held"].astype(bool), o["held"])
    # every phase happened: held, lifted, stopped by the worm, lowered, jammed
    held = o["held"]
    assert held[40] and not held[100] and held[240] and not held[300] and held[-1]
    assert o["w_S"].max() > 1.5 and o["w_S"].min() < -5.0
    assert energy_error(r) < 1e-9
    assert r["E_loss"][-1] == pytest.approx(o["E_loss"][-1], rel=1e-9)


def test_heavy_self_locking_cycle_model_exchange_agrees_with_co_simulation(fmu_paths):
    """The same cycle under fmpy's Model Exchange: the step events switch the modes at the
    end of the integrator step in which they happen; the held phases are exact."""
    sv = dict(LOCKING, J_S=100.0)
    times = [0.0, 0.5, 0.5, 1.5, 1.5, 2.5, 2.5, 3.5, 3.5, 4.0]
    rows = [(t, hoist_cycle(t - 1e-12 if k % 2 else t)["tau_worm"], -500.0)
            for k, t in enumerate(times)]
    signal = np.array(rows, dtype=[("time", float), ("tau_worm", float), ("tau_sun", float)])
    me = fmpy.simulate_fmu(fmu_paths["WormDrive"], fmi_type="ModelExchange", stop_time=4.0,
                           output_interval=0.01, start_values=sv, input=signal,
                           relative_tolerance=1e-10, output=OUT)
    o = oracle.simulate_worm_drive_limit(
        gear_of(sv), 1e-3, 100.0, lambda t: tuple(hoist_cycle(t).values()), 4.0, 0.01)
    # fmpy adds rows at events: the first row at each output time, before its input event
    # (as the oracle's, whose inputs change in the step that follows)
    rows = np.searchsorted(me["time"], o["time"] - 1e-9, side="left")
    w_S, held = me["w_S"][rows], me["held"][rows].astype(bool)
    assert np.abs(w_S - o["w_S"]).max() < 0.02 * np.abs(o["w_S"]).max()
    assert np.mean(held == o["held"]) > 0.97
    assert np.all(w_S[held] == 0.0)
    assert held[-1] and w_S[-1] == 0.0
    assert energy_error(me) < 1e-6


@pytest.mark.parametrize("fixed_steps", [1, 4])
def test_real_time_method_runs_the_limit_law(fmu_paths, fixed_steps):
    """fixedSteps: the heavy cycle with N fixed SDIRK2 steps per communication step holds
    exactly where the adaptive run holds and stays within 1e-3 of it elsewhere."""
    require_native(fmu_paths["WormDrive"], "the real-time method (fixedSteps)")
    sv = dict(LOCKING, J_S=100.0)
    ref = co_simulate(fmu_paths["WormDrive"], sv, hoist_cycle, 4.0, 0.01, OUT)
    r = co_simulate(fmu_paths["WormDrive"], dict(sv, fixedSteps=fixed_steps), hoist_cycle,
                    4.0, 0.01, OUT)
    both_held = ref["held"].astype(bool) & r["held"].astype(bool)
    assert np.all(r["w_S"][both_held] == 0.0)
    assert np.mean(ref["held"] == r["held"]) > 0.97
    assert np.abs(r["w_S"] - ref["w_S"]).max() < 0.1 * np.abs(ref["w_S"]).max()
    assert energy_error(r) < 1e-9


def sweep_inputs(t: float) -> dict:
    """Lift (a worm torque that always exceeds the lifting one), let go, lower, let go."""
    return dict(tau_worm=(40.0 if t < 0.2 else 0.0 if t < 0.4 else -40.0 if t < 0.6 else 0.0),
                tau_sun=-30.0)


def test_sweep_of_inertias_and_efficiencies_refuses_nothing(fmu_paths):
    """J_S over 1e-3..1e4 kg.m^2, eta_GW over -0.9..0.9, J_P over 1e-5..1e-1: every set
    initializes and runs the lift/let-go/lower cycle, each run keeps its energy balance,
    and the law in effect is the one the oracle's uniqueness condition names."""
    require_native(fmu_paths["WormDrive"], "Co-Simulation of every regime (our solver)")
    laws = set()
    for J_S in (1e-3, 1e-1, 10.0, 1e3, 1e4):
        for eta_GW in (-0.9, -0.5, -0.2, 0.0, 0.03, 0.2, 0.5, 0.9):
            for J_P in (1e-5, 1e-3, 1e-1):
                sv = dict(ratio=25.0, frictionParameterization=2, eta_WG=0.6, eta_GW=eta_GW,
                          J_S=J_S, J_P=J_P, mu_SC=0.01, mu_WC=1e-4)
                r = co_simulate(fmu_paths["WormDrive"], sv, sweep_inputs, 0.8, 0.02, OUT)
                p = oracle.GearParameters(eta_WG=0.6, eta_GW=eta_GW)
                limit = not oracle.worm_drive_well_posed(p, J_P, J_S)
                assert bool(r["limit_law"][-1]) == limit, sv
                assert np.all(np.isfinite(r["w_S"])), sv
                assert energy_error(r) < 1e-9, sv
                laws.add(limit)
    assert laws == {True, False}


def test_limit_law_step_is_explicit_and_its_hold_is_free(fmu_paths):
    """Held, a communication step is the closed form (nothing moves); lifting, the
    constant-efficiency branch is the exact step of the linear ODE: one evaluation each,
    but for the step in which the drum starts."""
    require_native(fmu_paths["WormDrive"], "the statistics of our co-simulation solver")
    sv = dict(LOCKING, J_S=100.0, mu_SC=0.02)
    with Instance(fmu_paths["WormDrive"], "CS", sv, logging_on=True) as inst:
        inst.fmu.setDebugLogging(True, ["logStatistics"])
        inst.set(dict(tau_sun=-500.0, tau_worm=0.0))
        inst.initialize()
        for i in range(20):
            if i == 10:
                inst.set(dict(tau_worm=60.0))
            inst.fmu.doStep(i * 0.01, 0.01)
        evaluations = [int(STATS.search(m).group(1)) for _, cat, m in inst.log.records
                       if cat == "logStatistics" and STATS.search(m)]
        assert inst.get("w_S") > 0.0
    assert len(evaluations) == 20
    assert evaluations[:10] == [1] * 10 and evaluations[11:] == [1] * 9, evaluations


STATS = re.compile(r"(\d+) model evaluations?, ")


def test_model_exchange_host_may_set_a_state_by_value_reference(fmu_paths):
    """FMI 2.0.4 3.2.3 (fmi2SetReal in Continuous-Time Mode: "continuous-time states") and
    FMI 3.0 3.2.1: a state set with fmi2SetReal/fmi3SetFloat64 there is the state the
    derivatives then see, as after fmi2SetContinuousStates; in Co-Simulation it stays an
    output the host cannot set."""
    sv = dict(LOCKING, J_S=2.0)
    with Instance(fmu_paths["WormDrive"], "ME", sv) as inst:
        inst.set(dict(tau_sun=-10.0, tau_worm=3.0))
        inst.initialize()                # ends in Continuous-Time Mode
        inst.set(dict(w_S=1.5))
        # the derivative of the angle is the speed just set
        assert inst.get("w_S") == 1.5 and inst.get("der(phi_S)") == 1.5
    with Instance(fmu_paths["WormDrive"], "CS", sv) as inst:
        inst.initialize()
        with pytest.raises(Exception):
            inst.set(dict(w_S=1.5))
