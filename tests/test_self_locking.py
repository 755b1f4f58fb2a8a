"""Self-locking everywhere: every accepted parameter set has one motion (docs/physics.md,
"Well-posedness").

A self-locking Torsen is a solid axle in drive and coast; a near-locking one locks below
its bias ratio and slips at it above; the WormDrive runs the limit law with modes where
the smooth law's mesh torque would not be unique; derivatives are a function of (t, x, u); stiff creep is
integrated by the implicit method; Model Exchange at the declared default tolerance agrees
with Co-Simulation; a trial point without a solution is discarded, not an error.
"""
from __future__ import annotations

import ctypes
import functools
import math

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from fmu_helpers import Instance, co_simulate, initialization_errors, is_native, require_native
from conftest import fmi_versions_fixture
from wormgear import oracle

TORSEN_OUT = ["w_C", "w_d", "w_L", "w_R", "tau_axle_L", "tau_axle_R", "bias_ratio", "locked",
              "E_kin", "W_in", "E_loss", "P_loss", "tau_case_drive"]
SPLIT = dict(J_C=0.05, J_L=1.2, J_R=60.0, eta_WG=0.75)

# every test of this module runs on the FMI 2.0 and on the FMI 3.0 FMUs
fmu_paths = fmi_versions_fixture()
# an FMU of another tool may hang or crash on the stick/slip regime: each test runs alone
pytestmark = pytest.mark.isolated_for_foreign_fmus


def stepped_inputs(ramp=0.2):
    """Drive, then a torque step on the road side, then coast (no case torque) with a brake
    step on one wheel: input steps as a table with repeated times (fmpy input events)."""
    rows = [(0.0, 0.0, 0.0, 0.0), (ramp, 400.0, -60.0, -50.0), (0.6, 400.0, -60.0, -50.0),
            (0.6, 400.0, -60.0, -300.0), (1.0, 400.0, -60.0, -300.0), (1.0, 0.0, -60.0, -300.0),
            (1.4, 0.0, -60.0, -300.0), (1.4, 0.0, 20.0, -300.0), (2.0, 0.0, 20.0, -300.0)]
    return np.array(rows, dtype=[("time", float), ("tau_case", float), ("tau_left", float),
                                 ("tau_right", float)])


def run(path, kind, start_values, signal, stop=2.0, **kw):
    if kind == "CoSimulation":
        require_native(path, "Co-Simulation of the stick/slip Torsen with events (our solver)")
    return fmpy.simulate_fmu(path, fmi_type=kind, stop_time=stop, input=signal,
                             start_values=start_values, output=TORSEN_OUT, **kw)


def energy_residual(r):
    return np.abs(r["W_in"] - r["E_loss"] - (r["E_kin"] - r["E_kin"][0])).max()


# The energy bookkeeping states (W_in, E_loss: nominal 1000 J) get CVode's absolute
# tolerance rtol*1000 J per step; fmpy's ME restarts CVode at every output point of a ramp
# (a step event for the changed inputs), so closing the balance to 1e-6 takes rtol 1e-10.
ENERGY_RTOL = dict(relative_tolerance=1e-10)


# --------------------------------------------------------------------------- locked Torsen

@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("efficiency", [
    dict(eta_GW=-0.1),
    dict(eta_GW=-1.0),
    dict(frictionParameterization=1, alpha=math.radians(20), k=0.06, **{"lambda": math.radians(3)}),
], ids=["eta_GW=-0.1", "eta_GW=-1", "geometry-3deg"])
def test_self_locking_torsen_is_a_solid_axle_in_drive_and_coast(fmu_paths, kind, efficiency):
    sv = dict(SPLIT, p_th=1.0, **efficiency)
    r = run(fmu_paths["TorsenT1"], kind, sv, stepped_inputs(), **ENERGY_RTOL)
    assert np.all(r["locked"])
    assert np.abs(r["w_L"] - r["w_R"]).max() == 0.0
    # the axles move: drive accelerates them, the brake in coast slows them
    assert r["w_C"][np.searchsorted(r["time"], 1.0)] > 2.0
    assert r["w_C"][-1] < r["w_C"][np.searchsorted(r["time"], 1.0)]
    # the torque split is whatever the inertias need, even of opposite signs
    assert np.any(r["tau_axle_L"] * r["tau_axle_R"] < 0)
    assert energy_residual(r) < 1e-6 * np.abs(r["W_in"]).max()


def test_self_locking_torsen_in_speed_drive_follows_the_case(fmu_paths):
    sv = dict(SPLIT, eta_GW=-0.2, caseDrive=2)
    sig = np.array([(0.0, 0.0, 10.0, -60.0, -50.0), (1.0, 10.0, 10.0, -60.0, -900.0)],
                   dtype=[("time", float), ("w_case", float), ("a_case", float),
                          ("tau_left", float), ("tau_right", float)])
    r = run(fmu_paths["TorsenT1"], "CoSimulation", sv, sig, stop=1.0)
    assert np.all(r["locked"])
    np.testing.assert_allclose(r["w_L"], r["w_C"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(r["w_C"], 10.0 * r["time"], rtol=1e-12, atol=1e-12)


def test_self_locking_torsen_cannot_start_slipping(fmu_paths, capfd):
    with Instance(fmu_paths["TorsenT1"], "CS", dict(eta_GW=-0.1, w_d_start=2.0)) as inst:
        failed = initialization_errors(inst, capfd)
        assert failed is not None
        text = "\n".join(failed[1])
        assert "eta_GW = -0.1" in text and "cannot slip" in text, text
        if is_native(fmu_paths["TorsenT1"]):  # ours also names the start value
            assert "w_d_start = 2" in text and "eta_GW = -0.1 <= 0" in text


# --------------------------------------------------------------------------- near-locking

@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
def test_near_locking_torsen_locks_below_and_slips_at_its_bias(fmu_paths, kind):
    eta_GW = 0.05
    bias = 1.0 / (SPLIT["eta_WG"] * eta_GW)            # 26.7
    sv = dict(SPLIT, eta_GW=eta_GW)
    # the locked split the inertias need: about 19 (locks), then about 45 (slips: the left
    # wheel on ice)
    sig = np.array([(0.0, 0.0, 0.0, 0.0), (0.1, 500.0, -20.0, -200.0), (0.5, 500.0, -20.0, -200.0),
                    (0.5, 500.0, -5.0, -200.0), (1.0, 500.0, -5.0, -200.0)],
                   dtype=[("time", float), ("tau_case", float), ("tau_left", float),
                          ("tau_right", float)])
    r = run(fmu_paths["TorsenT1"], kind, sv, sig, stop=1.0, **ENERGY_RTOL)
    t = r["time"]
    locked_phase = (t > 0.02) & (t < 0.5)
    assert np.all(r["locked"][locked_phase]) and np.all(r["w_d"][locked_phase] == 0.0)
    slipping = t > 0.6
    assert not np.any(r["locked"][slipping])
    assert np.all(r["w_d"][slipping] > 0.0)            # the left wheel spins up
    np.testing.assert_allclose(r["bias_ratio"][slipping], bias, rtol=1e-9)
    assert energy_residual(r) < 1e-6 * np.abs(r["W_in"]).max()


def test_slip_returns_to_lock_when_traction_recovers(fmu_paths):
    """Slipping (left wheel faster), then both wheels grip alike under drive: the slip decays
    to zero and locks. (Without drive torque the axles would need torques of opposite signs,
    which only a self-locking differential can give: it would slip on, the other way.)"""
    sv = dict(SPLIT, J_R=2.0, eta_GW=0.05, w_d_start=5.0)
    r = co_simulate(fmu_paths["TorsenT1"], sv, dict(tau_case=250.0, tau_left=-100.0, tau_right=-100.0),
                    1.0, 0.01, ["w_d", "locked"])
    assert r["w_d"][0] == 5.0 and r["locked"][0] == 0
    # ours sets the slip to 0 at the lock; another tool keeps the event's residue
    residue = 0.0 if is_native(fmu_paths["TorsenT1"]) else 1e-12
    assert r["locked"][-1] == 1 and abs(r["w_d"][-1]) <= residue


def test_stick_slip_torsen_matches_the_oracle(fmu_paths):
    p = oracle.GearParameters(ratio=4.0, eta_WG=0.75, eta_GW=0.08, mu_WC=0.002, mu_SC=0.01)
    assert oracle.torsen_stick_slip(p)
    inputs = dict(tau_case=300.0, tau_left=-5.0, tau_right=-250.0)
    o = oracle.simulate_torsen(p, inputs, 0.5, 1e-3, J_C=0.05, J_L=1.2, J_R=3.0, w_d_start=-1.0)
    assert not o["locked"][0] and o["locked"][-1]      # slips, then locks
    sv = {**p.fmu_start_values(), "J_C": 0.05, "J_L": 1.2, "J_R": 3.0, "w_d_start": -1.0}
    r = co_simulate(fmu_paths["TorsenT1"], sv, inputs, 0.5, 1e-3, ["w_L", "w_R", "locked"])
    assert np.array_equal(r["locked"].astype(bool), o["locked"])
    scale = np.abs(o["w_L"]).max()
    assert np.abs(r["w_L"] - o["w_L"]).max() < 1e-9 * scale
    assert np.abs(r["w_R"] - o["w_R"]).max() < 1e-9 * scale


@pytest.mark.parametrize("seed", range(4))
def test_unlock_direction_agrees_with_the_slip_acceleration(fmu_paths, seed):
    """Random torque splits beyond the bias: the differential starts slipping the way its
    slip accelerates (checked one step after the unlock)."""
    rng = np.random.default_rng(seed)
    for _ in range(10):
        tl, tr = rng.uniform(-300, 300, 2)
        sv = dict(SPLIT, J_R=rng.uniform(0.5, 5), eta_GW=0.1)
        r = co_simulate(fmu_paths["TorsenT1"], sv, dict(tau_case=rng.uniform(-500, 500),
                        tau_left=tl, tau_right=tr), 0.002, 1e-3, ["w_d", "locked"])
        if r["locked"][0]:
            assert np.all(r["w_d"] == 0)
        else:
            assert abs(r["w_d"][-1]) > 0 and r["w_d"][-1] * r["w_d"][1] > 0


# --------------------------------------------------------------------------- WormDrive

def test_three_root_worm_drive_runs_the_limit_law_and_holds(fmu_paths):
    """eta_WG 0.45, eta_GW -0.22, J_S 2.5, J_P 0.001, ratio 25: J_S*f_min + J_P*R^2 > 0 but
    the smooth law's mesh torque has three roots at some states (J_S*g_min + J_P*R^2 < 0).
    The set is accepted and runs the limit law: the self-locking mesh holds a sun torque at
    rest exactly, and a worm torque beyond the band lifts it."""
    p = oracle.GearParameters(eta_WG=0.45, eta_GW=-0.22)
    assert not oracle.worm_drive_well_posed(p, 0.001, 2.5)
    sv = dict(eta_WG=0.45, eta_GW=-0.22, J_S=2.5, J_P=0.001)
    r = co_simulate(fmu_paths["WormDrive"], sv, dict(tau_sun=-20.0, tau_worm=0.0), 0.5, 0.01,
                    ["w_S", "held", "limit_law"])
    assert np.all(r["limit_law"]) and np.all(r["held"]) and np.all(r["w_S"] == 0.0)
    lift = 1.2 * 20.0 / (0.45 * 25.0)   # 20% above the worm torque that lifts the load
    r = co_simulate(fmu_paths["WormDrive"], sv, dict(tau_sun=-20.0, tau_worm=lift), 0.5, 0.01,
                    ["w_S", "held", "a_S"])
    a = (-20.0 + 0.45 * 25.0 * lift) / (2.5 + 0.45 * 0.001 * 25.0 ** 2)
    assert not r["held"][-1] and r["a_S"][-1] == pytest.approx(a, rel=1e-12)


@pytest.mark.parametrize("eta_WG,eta_GW", [(0.45, -0.22), (0.9, -1.0), (0.5, 0.05), (0.3, 0.9)])
def test_worm_drive_switches_law_where_the_smooth_one_stops_being_unique(fmu_paths, eta_WG, eta_GW):
    """The limit law takes over exactly where the oracle's g_min puts the end of the smooth
    law's uniqueness (to 1e-6): no set is refused on either side."""
    g_min = oracle.mesh_slope_min(eta_WG, eta_GW)
    J_S, ratio = 2.0, 25.0
    for margin, smooth in ((1e-6, True), (-1e-6, False)):
        # J_P*R^2 = -J_S*g_min*(1 + margin) for g_min < 0; a tiny J_P otherwise
        J_P = max(-J_S * g_min * (1 + margin), 0.0) / ratio ** 2 if g_min < 0 else 1e-9
        if g_min >= 0 and not smooth:
            continue
        with Instance(fmu_paths["WormDrive"], "CS", dict(eta_WG=eta_WG, eta_GW=eta_GW, J_S=J_S,
                                                         J_P=J_P, ratio=ratio)) as inst:
            inst.initialize()
            assert inst.get("limit_law") == (not smooth), (eta_WG, eta_GW, margin)


def test_stiff_creep_is_exact_and_cheap(fmu_paths):
    """Self-locking creep at p_th = 1e-3 W under 50 N.m: creep speed |p*|/tau_0 = 6e-6 rad/s,
    a relaxation time of about 1e-10 s. The implicit method takes it in a few steps."""
    require_native(fmu_paths["WormDrive"], "The implicit co-simulation method on the stiff creep")
    sv = dict(frictionParameterization=1, alpha=math.radians(20), k=0.06, p_th=1e-3, J_P=0.001,
              J_S=0.5, **{"lambda": math.radians(3)})
    p = oracle.GearParameters(frictionParameterization=1, alpha=math.radians(20),
                              lambda_=math.radians(3), k=0.06, p_th=1e-3)
    with Instance(fmu_paths["WormDrive"], "CS", sv) as inst:
        inst.set(dict(tau_sun=-50.0, tau_worm=0.0))
        inst.initialize()
        for i in range(100):
            inst.fmu.doStep(i * 0.01, 0.01)   # fmpy raises unless fmi2OK
        w_S = inst.get("w_S")
    assert w_S == pytest.approx(-oracle.creep_speed(p, -50.0), rel=1e-9)


# --------------------------------------------------------------------------- ME contract

def me_instance(path, start_values, inputs):
    inst = Instance(path, "ME", start_values)
    inst.set(inputs)
    inst.initialize()
    return inst


def get_derivatives(inst, dx, nx):
    if inst.fmi3:
        inst.fmu.getContinuousStateDerivatives(dx, nx)
    else:
        inst.fmu.getDerivatives(dx, nx)


def derivatives(inst, t, x, u):
    nx = len(x)
    inst.fmu.setTime(t)
    inst.set(u)
    xs = (ctypes.c_double * nx)(*x)
    inst.fmu.setContinuousStates(xs, nx)
    dx = (ctypes.c_double * nx)()
    get_derivatives(inst, dx, nx)
    return bytes(dx)


# a state point and two input sets per FMU; the states by the native FMU's names
CASES = {
    "SunPlanetWormGear": (dict(frictionModel=3), dict(T=300.0, E_loss=1.0, E_heat=2.0),
                          [dict(w_P=50.0, w_C=1.0, tau_S=-20.0, Q_flow=1.0),
                           dict(w_P=-3.0, w_C=0.0, tau_S=5.0, Q_flow=0.0)]),
    "WormDrive": (dict(eta_WG=0.45, eta_GW=-0.22, J_S=0.5),
                  dict(phi_S=0.1, w_S=1.0, T=293.15, E_loss=0.0, E_heat=0.0, W_in=0.0),
                  [dict(tau_worm=0.0, tau_sun=0.23362), dict(tau_worm=5.0, tau_sun=-40.0)]),
    "TorsenT1": (dict(eta_GW=0.3, p_th=0.01),
                 dict(w_C=5.0, w_d=1e-4, T=293.15, E_loss=0.0, E_heat=0.0, W_in=0.0),
                 [dict(tau_case=2000.0, tau_left=-900.0, tau_right=-1000.0),
                  dict(tau_case=-50.0, tau_left=300.0, tau_right=-250.0)]),
}
# another tool names its states after its own components (OpenModelica: gear.T,
# differential.w_d, _D_outputAlias_E_loss; the Torsen twin's torque-drive case speed w_Ct)
FOREIGN_STATE_NAMES = {"w_Ct": "w_C"}


@functools.lru_cache(maxsize=None)
def state_names(path) -> tuple:
    return tuple(d.variable.derivative.name for d in read_model_description(path).derivatives)


def state_vector(inst, path, named: dict) -> list[float]:
    """The FMU's continuous states at the point `named` gives by the native names; states
    of another tool that have no native counterpart keep their values after initialization."""
    names = list(state_names(path))
    if is_native(path):
        assert names == list(named), names
        return list(named.values())
    nx = len(names)
    x = (ctypes.c_double * nx)()
    inst.fmu.getContinuousStates(x, nx)
    out = list(x)
    for i, name in enumerate(names):
        short = name.removeprefix("_D_outputAlias_").rsplit(".", 1)[-1]
        short = FOREIGN_STATE_NAMES.get(short, short)
        if short in named:
            out[i] = named[short]
    return out


@pytest.mark.parametrize("name", list(CASES))
def test_derivatives_do_not_depend_on_the_history(fmu_paths, name):
    start, point, (u, other) = CASES[name]
    with me_instance(fmu_paths[name], start, u) as inst:
        x = state_vector(inst, fmu_paths[name], point)
        first = derivatives(inst, 0.0, x, u)
        for k in range(20):   # wander elsewhere: other states and inputs
            derivatives(inst, 0.1 * k, [v * (1 + 0.3 * k) + k for v in x], other)
        again = derivatives(inst, 0.0, x, u)
    with me_instance(fmu_paths[name], start, other) as fresh:
        elsewhere = derivatives(fresh, 0.0, x, u)
    if is_native(fmu_paths[name]):   # ours solves the mesh in closed form: bit for bit
        assert again == first and elsewhere == first
    else:                            # another tool may iterate from its last solution
        for d in (again, elsewhere):
            np.testing.assert_allclose(np.frombuffer(d), np.frombuffer(first), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("name", ["WormDrive", "TorsenT1"])
def test_outputs_follow_the_states_after_the_derivatives(fmu_paths, name):
    """FMI 2.0/3.0: after fmi2SetContinuousStates, fmi2GetReal returns the values of the new
    state, whether or not the host asked for the derivatives first (an integrator always
    does). E_kin is a function of the speed states only."""
    start, point, (u, _) = CASES[name]
    moved = {k: (2.0 * v + 3.0 if k.startswith("w") else v) for k, v in point.items()}

    def at_new_instance(named):   # E_kin of a state, read before any derivatives
        with me_instance(fmu_paths[name], start, u) as fresh:
            x = state_vector(fresh, fmu_paths[name], named)
            fresh.fmu.setTime(0.0)
            fresh.fmu.setContinuousStates((ctypes.c_double * len(x))(*x), len(x))
            return fresh.get("E_kin")

    expected = [at_new_instance(point), at_new_instance(moved)]
    assert expected[0] != expected[1], f"E_kin {expected} does not follow the speed states"
    with me_instance(fmu_paths[name], start, u) as inst:
        after = []
        for named in (point, moved):
            derivatives(inst, 0.0, state_vector(inst, fmu_paths[name], named), u)
            after.append(inst.get("E_kin"))
    assert after == expected, f"E_kin after the derivatives {after}, of the states {expected}"


def test_model_exchange_discards_a_point_without_solution(fmu_paths):
    """An integrator's trial point whose motion overflows: fmi2Discard, the instance stays
    usable at the next sensible point."""
    require_native(fmu_paths["TorsenT1"], "fmi2Discard for a trial point without solution")
    with me_instance(fmu_paths["TorsenT1"], {}, dict(tau_case=10.0)) as inst:
        nx = 6
        bad = (ctypes.c_double * nx)(1e300, 1e300, 293.15, 0.0, 0.0, 0.0)
        inst.fmu.setContinuousStates(bad, nx)
        dx = (ctypes.c_double * nx)()
        with pytest.raises(FMICallException) as failure:
            get_derivatives(inst, dx, nx)
        assert failure.value.status == 2   # fmi2Discard / fmi3Discard, not an error
        assert "no solution at t" in inst.log.text
        good = (ctypes.c_double * nx)(1.0, 0.0, 293.15, 0.0, 0.0, 0.0)
        inst.fmu.setContinuousStates(good, nx)
        get_derivatives(inst, dx, nx)
        assert all(math.isfinite(v) for v in dx)


def test_default_experiment_and_nominals(fmu_paths):
    require_native(fmu_paths["TorsenT1"], "The declared step size and state nominals")
    for name, path in fmu_paths.items():
        md = read_model_description(path)
        ex = md.defaultExperiment
        assert ex is not None and ex.tolerance is not None and ex.stepSize is not None
        assert 0 < float(ex.tolerance) <= 1e-6
        states = [d.variable.derivative for d in md.derivatives]
        assert states and all(s.nominal is not None for s in states), name
    md = read_model_description(fmu_paths["TorsenT1"])
    # the stick/slip modes switch by step events, not by declared indicators
    assert md.numberOfEventIndicators == 0 and md.modelExchange.needsCompletedIntegratorStep


def right_limits(signal):
    """The input table as a function of t that takes the value after a step at the step."""
    names = [n for n in signal.dtype.names if n != "time"]

    def at(t):
        i = np.searchsorted(signal["time"], t + 1e-12, side="right") - 1
        return {n: float(signal[n][max(i, 0)]) for n in names}
    return at


@pytest.mark.parametrize("efficiency", [dict(eta_GW=-0.1), dict(eta_GW=0.05)])
def test_model_exchange_at_default_tolerance_matches_co_simulation(fmu_paths, efficiency):
    """Locked cases with input steps: ME (fmpy's CVode at the declared tolerance, input
    events in event mode) against CS (inputs set at each communication point, where the
    steps fall)."""
    require_native(fmu_paths["TorsenT1"], "Co-Simulation with events as accurate as Model Exchange (our solver)")
    sv = dict(SPLIT, p_th=1e-3, **efficiency)
    sig = stepped_inputs(ramp=0.0)[1:]
    me = run(fmu_paths["TorsenT1"], "ModelExchange", sv, sig, output_interval=0.01)
    cs = co_simulate(fmu_paths["TorsenT1"], sv, right_limits(sig), 2.0, 0.01, ["w_L", "w_R"])
    for name in ("w_L", "w_R"):
        scale = max(np.abs(cs[name]).max(), 1.0)
        me_at_cs = np.interp(cs["time"], me["time"], me[name])   # ME adds rows at events
        dev = np.abs(me_at_cs - cs[name]).max() / scale
        assert dev < 1e-6, (name, dev)


def test_speed_drive_energy_balance_closes_within_each_step(fmu_paths):
    """The case speed ramps with a_case inside every co-simulation step, so the work of the
    drive and the kinetic energy agree (before: held speed, 3.3e-3 off at h = 0.01)."""
    require_native(fmu_paths["TorsenT1"], "The case speed ramped within each co-simulation step")
    sv = dict(caseDrive=2, eta_GW=0.5, J_L=1.2, J_R=2.0)

    def inputs(t):
        return dict(w_case=20.0 * t, a_case=20.0, tau_left=-30.0, tau_right=-60.0)

    r = co_simulate(fmu_paths["TorsenT1"], sv, inputs, 1.0, 0.01, ["w_C", "E_kin", "W_in", "E_loss"])
    np.testing.assert_allclose(r["w_C"], 20.0 * r["time"], rtol=1e-12, atol=1e-12)
    residual = np.abs(r["W_in"] - r["E_loss"] - (r["E_kin"] - r["E_kin"][0])).max()
    assert residual < 1e-9 * np.abs(r["W_in"]).max()
