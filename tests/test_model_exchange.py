"""Model Exchange gives the Co-Simulation answer, in fmpy and in a careful host.

fmpy 0.3.32 applies the inputs of an FMU without event indicators only at its output
points and does not restart CVode there; our FMUs declare no event indicators and ask for
event mode (a step event, through fmi2CompletedIntegratorStep) when the inputs changed
since the integrator step began, so fmpy restarts CVode at each jump. The stick/slip modes
of the Torsen switch by step events too: a mode whose indicator has gone negative asks for
an event, which also fails a lock whose reserve starts at exactly zero.
"""
from __future__ import annotations

import functools

import fmpy
import numpy as np
import pytest

from fmu_helpers import Instance, co_simulate, model_exchange_continuous, require_native
from wormgear import scenarios as sc

SCENARIOS = [s.name for s in sc.list_scenarios()]
VERSIONS = ["2.0", "3.0"]


def paths_of(version, fmu2_paths, request):
    return fmu2_paths if version == "2.0" else request.getfixturevalue("fmu3_paths")


@functools.lru_cache(maxsize=None)
def prepared(fmu2_path: str, name: str):
    """(scenario, start values, input signals, state names) from the FMI 2.0 FMU: the FMI
    3.0 one has the same names."""
    s = sc.load_scenario(name)
    model = sc.FmuModel.open(fmu2_path)
    start_values, signals, _ = sc.prepare(model, s)
    states = [d.variable.derivative.name for d in model.md.derivatives]
    return s, start_values, signals, states


def plain_fmpy(path, fmi_type, scenario, start_values, signals, states, interval, **kw):
    return fmpy.simulate_fmu(path, fmi_type=fmi_type, stop_time=scenario.stop_time,
                             output_interval=interval, start_values=start_values,
                             input=signals, output=states, **kw)


@functools.lru_cache(maxsize=None)
def co_simulation(path: str, fmu2_path: str, name: str, refinement: int):
    s, sv, sig, states = prepared(fmu2_path, name)
    r = plain_fmpy(path, "CoSimulation", s, sv, sig, states, s.step / refinement)
    return r[::refinement]


def deviation(me, cs, states) -> float:
    """Largest deviation of any state over the run, relative to its largest magnitude (at
    least 1); ME's rows at events (two at one time) count with the value after the event."""
    keep = np.r_[np.diff(me["time"]) > 0, True]
    me = me[keep]
    return max(np.abs(np.interp(cs["time"], me["time"], me[n]) - cs[n]).max()
               / max(1.0, np.abs(cs[n]).max()) for n in states)


@pytest.mark.parametrize("tolerance", ["declared", 1e-8])
@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name", SCENARIOS)
def test_plain_fmpy_model_exchange_runs_every_scenario_as_co_simulation(
        fmu2_paths, request, name, version, tolerance):
    """Plain fmpy.simulate_fmu in ME, the inputs as the scenario gives them (ramps
    included), at the declared tolerance (1e-10) and at 1e-8: it finishes, and its states agree
    with CS at the scenario step or at a 100x finer one within 1e-4."""
    s, sv, sig, states = prepared(fmu2_paths[sc.load_scenario(name).fmu], name)
    path = paths_of(version, fmu2_paths, request)[s.fmu]
    require_native(path, "Co-Simulation as the reference of Model Exchange (our solver)")
    rtol = s.rtol or float(fmpy.read_model_description(path).defaultExperiment.tolerance)
    rtol = rtol if tolerance == "declared" else tolerance
    me = plain_fmpy(path, "ModelExchange", s, sv, sig, states, s.step, relative_tolerance=rtol)
    assert me["time"][-1] == pytest.approx(s.stop_time)
    fmu2 = fmu2_paths[s.fmu]
    dev_step = deviation(me, co_simulation(path, fmu2, name, 1), states)
    dev_fine = deviation(me, co_simulation(path, fmu2, name, 100), states)
    assert min(dev_step, dev_fine) < 1e-4, (dev_step, dev_fine)


# A near-locking Torsen (bias 13.3) whose ramped torques ask for a split of 19.6: the lock
# must fail at once, though its reserve starts at exactly 0 (all torques 0 at t = 0).
NEAR_LOCKING = dict(eta_WG=0.5, eta_GW=0.15, J_C=0.05, J_L=1.2, J_R=60.0, mu_WC=0.002,
                    mu_SC=0.01)
RAMPED = np.array([(0.0, 0.0, 0.0, 0.0), (0.5, 2000.0, -60.0, -50.0), (2.0, 2000.0, -60.0, -50.0)],
                  dtype=[("time", float), ("tau_case", float), ("tau_left", float),
                         ("tau_right", float)])
AXLES = ["w_L", "w_R", "w_d"]


def ramped(t: float) -> dict:
    r = min(t / 0.5, 1.0)
    return dict(tau_case=2000.0 * r, tau_left=-60.0 * r, tau_right=-50.0 * r)


def axle_deviation(a, b) -> float:
    return max(np.abs(a[n] - b[n]).max() / np.abs(b[n]).max() for n in ("w_L", "w_R"))


@pytest.mark.parametrize("rtol", [1e-8, 1e-10])
@pytest.mark.parametrize("version", VERSIONS)
def test_a_lock_that_must_fail_from_zero_reserve_fails_in_fmpy_model_exchange(
        fmu2_paths, request, version, rtol):
    path = paths_of(version, fmu2_paths, request)["TorsenT1"]
    require_native(path, "Co-Simulation as the reference of Model Exchange (our solver)")
    common = dict(stop_time=2.0, output_interval=0.01, start_values=NEAR_LOCKING,
                  input=RAMPED, output=AXLES)
    cs = fmpy.simulate_fmu(path, fmi_type="CoSimulation", **common)
    me = fmpy.simulate_fmu(path, fmi_type="ModelExchange", relative_tolerance=rtol, **common)
    me = me[np.r_[np.diff(me["time"]) > 0, True]]
    assert np.abs(cs["w_d"]).max() > 30.0            # CS slips (31 rad/s)
    assert np.abs(me["w_d"]).max() > 30.0            # and so does ME: before, w_d = 0
    assert axle_deviation(me, cs) < 1e-3


@pytest.mark.parametrize("version", VERSIONS)
def test_a_careful_host_with_continuous_inputs_gets_the_lock_failure_as_a_step_event(
        fmu2_paths, request, version):
    """Inputs set at every evaluation, Radau, fmi2CompletedIntegratorStep after every step:
    no input ever jumps, so the one step event is the lock's, right after the start."""
    path = paths_of(version, fmu2_paths, request)["TorsenT1"]
    require_native(path, "Co-Simulation as the reference of Model Exchange (our solver)")
    me = model_exchange_continuous(path, NEAR_LOCKING, ramped, 2.0, 0.01, AXLES)
    cs = co_simulate(path, NEAR_LOCKING, ramped, 2.0, 1e-4, AXLES)
    cs = {n: v[::100] for n, v in cs.items()}
    assert len(me["events"]) == 1 and me["events"][0] < 0.01
    assert np.abs(me["w_d"]).max() > 30.0
    assert axle_deviation(me, cs) < 1e-3


def test_a_careful_host_relocks_a_slipping_torsen(fmu2_paths):
    """Locked, slipping on ice from 0.5 s, locked again when the wheel grips at 1.2 s. The
    slip reaches zero within an integrator step; the step event at its end stops the slip
    there, conserving the angular momentum, so the motion after it is the exact one and
    only the output points inside that one step see the slip overshoot."""
    path = fmu2_paths["TorsenT1"]
    require_native(path, "Co-Simulation as the reference of Model Exchange (our solver)")
    sv = dict(ratio=4.0, eta_WG=0.75, eta_GW=0.15, J_C=0.05, J_L=1.2, J_R=60.0)

    def loads(t):
        left = -180.0 if t < 0.5 else (-10.0 if t < 1.2 else -250.0)
        return dict(tau_case=400.0, tau_left=left, tau_right=-180.0)

    step = 0.01
    me = model_exchange_continuous(path, sv, loads, 2.0, step, AXLES + ["locked"],
                                   input_events=(0.5, 1.2))
    cs = co_simulate(path, sv, loads, 2.0, step, AXLES + ["locked"])
    # the lock fails in the input event at 0.5 s; the relock is the one step event
    assert len(me["events"]) == 1, me["events"]
    relock = me["events"][0]
    # the slip reaches zero within one output step after CS's last slipping row; ME finds
    # it at most one integrator step (max_step = the output step) later
    slipping = np.flatnonzero(cs["locked"] < 0.5)
    assert cs["time"][slipping[-1]] < relock < cs["time"][slipping[-1]] + 2 * step
    assert (me["locked"][-60:] == 1).all()
    away = np.abs(me["time"] - relock) > step
    for name in ("w_L", "w_R"):
        scale = np.abs(cs[name]).max()
        assert np.abs(me[name] - cs[name])[away].max() < 1e-6 * scale, name


# ---------------------------------------------------------------- the step-event contract

def held_host_step(inst, t: float, inputs: dict | None = None) -> bool:
    """One step of a host that holds its inputs: evaluate at t, change inputs (or not),
    then report the completed step; whether the FMU asks for event mode."""
    f = inst.fmu
    f.setTime(t)
    n = inst.md.numberOfContinuousStates
    import ctypes
    dx = (ctypes.c_double * n)()
    (f.getContinuousStateDerivatives if inst.fmi3 else f.getDerivatives)(dx, n)
    if inputs:
        inst.set(inputs)
    return bool(f.completedIntegratorStep()[0])


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name", ["SunPlanetWormGear", "WormDrive", "TorsenT1"])
def test_step_event_exactly_when_the_inputs_jumped_since_the_step_began(
        fmu2_paths, request, name, version):
    path = paths_of(version, fmu2_paths, request)[name]
    require_native(path, "Step events on input jumps")
    md = fmpy.read_model_description(path)
    assert md.numberOfEventIndicators == 0
    assert md.modelExchange.needsCompletedIntegratorStep
    inputs = [v.name for v in md.modelVariables
              if v.causality == "input" and v.type in ("Real", "Float64")]
    with Instance(path, "ME") as inst:
        inst.initialize()
        assert not held_host_step(inst, 0.01)                 # inputs held: no event
        assert held_host_step(inst, 0.02, {inputs[0]: 1.0})   # held, then changed: event
        assert not held_host_step(inst, 0.03)                 # the new value held
        # a host that sets the inputs at every evaluation: they vary within the step
        for k in range(1, 4):
            inst.set({inputs[0]: 1.0 + 0.1 * k})
            assert not held_host_step(inst, 0.03 + 0.001 * k)
        inst.fmu.enterEventMode()
        inst.set({inputs[0]: 5.0})                            # an input event: no step event after it
        while (inst.fmu.updateDiscreteStates() if inst.fmi3 else inst.fmu.newDiscreteStates())[0]:
            pass
        inst.fmu.enterContinuousTimeMode()
        assert not held_host_step(inst, 0.04)


@pytest.mark.parametrize("name", SCENARIOS)
def test_the_scenario_api_prepares_an_fmi3_fmu_as_its_fmi2_twin(fmu2_paths, fmu3_paths, name):
    """FMI 3.0 types (Float64, Int32) read like FMI 2.0's Real and Integer."""
    s = sc.load_scenario(name)
    sv2, sig2, out2 = sc.prepare(sc.FmuModel.open(fmu2_paths[s.fmu]), s)
    sv3, sig3, out3 = sc.prepare(sc.FmuModel.open(fmu3_paths[s.fmu]), s)
    assert sv3 == sv2 and out3 == out2
    assert all(type(sv3[k]) is type(sv2[k]) for k in sv2)
    np.testing.assert_array_equal(sig3, sig2)
