"""Co-simulation for real-time use: the host's tolerance is honoured, a step allocates
nothing, and the fixed-step method (parameter fixedSteps) bounds the work of every step.

The work is read from the FMU itself (log category logStatistics), never from a clock, so
every assertion here holds on a loaded machine too (timings are the benchmark's).
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException, calloc
from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE

from fmu_helpers import Instance, LogCapture, require_native

DEG = math.pi / 180.0
STEP = 1e-3

# Every regime of the real-time benchmark: FMU, parameters, and two input sets the host
# alternates between (a step change every SWITCH steps: drive and coast, forward and back).
REGIMES = {
    "gear": ("SunPlanetWormGear", {},
             ({"w_P": 100.0, "w_C": 5.0, "tau_S": -20.0}, {"w_P": -40.0, "w_C": 0.0, "tau_S": 30.0})),
    "worm-drive-and-back-drive": ("WormDrive", {"mu_WC": 0.01, "mu_SC": 0.05},
                                  ({"tau_worm": 1.0, "tau_sun": -2.0}, {"tau_worm": -0.2, "tau_sun": 3.0})),
    "worm-self-locking-creep": ("WormDrive", {"lambda": 3 * DEG, "k": 0.06, "p_th": 1e-3},
                                ({"tau_worm": 0.0, "tau_sun": -50.0}, {"tau_worm": 0.5, "tau_sun": -50.0})),
    # a 100 kg.m^2 drum on a self-locking worm (the limit law): lift, let go (stop and hold)
    "worm-heavy-self-locking-hoist": ("WormDrive", {"lambda": 3 * DEG, "k": 0.06, "J_S": 100.0},
                                      ({"tau_worm": 60.0, "tau_sun": -500.0},
                                       {"tau_worm": 0.0, "tau_sun": -500.0})),
    "torsen-smooth": ("TorsenT1", {},
                      ({"tau_case": 200.0, "tau_left": -20.0, "tau_right": -150.0},
                       {"tau_case": -100.0, "tau_left": -60.0, "tau_right": -10.0})),
    # bias ratio 8.9: unpowered with split loads it slips, driven it locks
    "torsen-stick-slip": ("TorsenT1", {"eta_GW": 0.15},
                          ({"tau_case": 0.0, "tau_left": -5.0, "tau_right": -150.0},
                           {"tau_case": 200.0, "tau_left": -60.0, "tau_right": -10.0})),
    "torsen-self-locking": ("TorsenT1", {"eta_GW": -0.1},
                            ({"tau_case": 2000.0, "tau_left": -900.0, "tau_right": -1000.0},
                             {"tau_case": 500.0, "tau_left": -400.0, "tau_right": -90.0})),
    "torsen-stiff-p_th": ("TorsenT1", {"p_th": 1e-3},
                          ({"tau_case": 200.0, "tau_left": -20.0, "tau_right": -150.0},
                           {"tau_case": -100.0, "tau_left": -60.0, "tau_right": -10.0})),
}
SWITCH = 25
NX = {"SunPlanetWormGear": 3, "WormDrive": 6, "TorsenT1": 6}

STATS = re.compile(r"(\d+) model evaluations, (\d+) directional derivatives; (\d+) internal "
                   r"steps \((\d+) rejected\), (\d+) events")


class Counting(LogCapture):
    """The logger of LogCapture, and an allocateMemory that counts its calls."""

    def __init__(self):
        super().__init__()
        self.allocations = 0

        def allocate(n, size):
            self.allocations += 1
            return calloc(n, size)
        self._allocate = fmi2CallbackAllocateMemoryTYPE(allocate)
        self.callbacks.allocateMemory = self._allocate


class Slave(Instance):
    """One CS instance of FMI 2.0 or 3.0 with a counting log, initialized at the host's
    tolerance (None: none given), the log categories on."""

    def __init__(self, path: str, start_values: dict, tolerance: float | None = None,
                 categories: tuple = ()):
        super().__init__(path, "CS", logging_on=bool(categories), log=Counting())
        if categories:
            self.fmu.setDebugLogging(True, list(categories))
        self.set(start_values)
        self.initialize(tolerance=tolerance)

    def outputs(self, names: list) -> list:
        return list(np.atleast_1d(self.get(*names)))

    def step(self, h: float) -> None:
        self.fmu.doStep(self.time, h)
        self.time += h


def run_regime(path, params, inputs, steps, tolerance=None, categories=(), h=STEP):
    """Alternate the two input sets every SWITCH steps; the instance and the outputs."""
    s = Slave(path, {**params, **inputs[0]}, tolerance, categories)
    out = []
    for n in range(steps):
        s.set(inputs[(n // SWITCH) % 2])
        s.step(h)
        out.append(s.outputs(OUTPUT[s.md.modelName]))
    return s, np.array(out)


OUTPUT = {"SunPlanetWormGear": ["w_S", "E_loss"], "WormDrive": ["w_S", "E_loss"],
          "TorsenT1": ["w_L", "w_R", "E_loss"]}


def step_statistics(log: LogCapture) -> list[tuple[int, ...]]:
    return [tuple(int(g) for g in STATS.search(m).groups())
            for _, cat, m in log.records if cat == "logStatistics" and STATS.search(m)]


@pytest.fixture(params=["2.0", "3.0"], ids=["fmi2", "fmi3"])
def paths(request, fmu_dir):
    d = fmu_dir if request.param == "2.0" else request.getfixturevalue("fmu3_dir")
    return {name: str(d / f"{name}.fmu") for name in NX}


# ------------------------------------------------------------------ allocations


@pytest.mark.parametrize("fixed_steps", [0, 2])
@pytest.mark.parametrize("regime", REGIMES)
def test_a_step_allocates_nothing(fmu_dir, regime, fixed_steps):
    """Through the FMI 2.0 memory callbacks: the instance allocates when it is created and
    never again while it steps, in every regime, with every log category on or off."""
    name, params, inputs = REGIMES[regime]
    path = str(fmu_dir / f"{name}.fmu")
    require_native(path, "fixedSteps")
    s = Slave(path, {**params, **inputs[0], "fixedSteps": fixed_steps})
    created = s.log.allocations
    assert created > 0   # the counter sees the instance's own allocations
    for n in range(400):
        if n == 200:
            s.fmu.setDebugLogging(True, ["logAll"])
        s.set(inputs[(n // SWITCH) % 2])
        s.step(STEP)
        s.outputs(OUTPUT[name])
    assert s.log.allocations == created, f"{s.log.allocations - created} allocations in 400 steps"
    s.free()


# ------------------------------------------------------------------ the bounded step


@pytest.mark.parametrize("fixed_steps", [1, 3])
@pytest.mark.parametrize("regime", REGIMES)
def test_fixed_steps_bound_the_work_of_every_step(paths, regime, fixed_steps):
    """fixedSteps = N: every step takes exactly N internal steps (the gear, one exact one),
    none rejected, at most 10*N + 2 model evaluations (per internal step 4 for each of its two
    implicit stages, at most 3 Newton updates each, 1 at its end and 1 at a mode change; 1
    for the new inputs and 1 for an input event) and 5*N Jacobians (NX directional
    derivatives each); the largest count is the one fmi2Terminate reports."""
    name, params, inputs = REGIMES[regime]
    require_native(paths[name], "fixedSteps")
    s, _ = run_regime(paths[name], {**params, "fixedSteps": fixed_steps}, inputs, 200,
                      categories=("logStatistics",))
    s.free()
    stats = step_statistics(s.log)
    assert len(stats) == 200
    bound = 10 * fixed_steps + 2
    for evaluations, tangents, internal, rejected, events in stats:
        # the massless gear's derivatives do not depend on its states: one exact step
        assert internal == (1 if name == "SunPlanetWormGear" else fixed_steps) and rejected == 0
        assert 1 <= evaluations <= bound
        assert tangents <= NX[name] * 5 * fixed_steps
        assert events <= fixed_steps
    final = [m for _, cat, m in s.log.records if cat == "logStatistics" and "most model" in m]
    assert len(final) == 1
    assert f"the most model evaluations in one step: {max(e[0] for e in stats)} " in final[0]
    assert "fixed-step" in final[0]


def test_adaptive_steps_report_their_work(fmu_dir):
    """The default integrator reports what it did too; a stick/slip lock change is an event."""
    name, params, inputs = REGIMES["torsen-stick-slip"]
    s, _ = run_regime(str(fmu_dir / f"{name}.fmu"), params, inputs, 200,
                      categories=("logStatistics",))
    s.free()
    stats = step_statistics(s.log)
    assert len(stats) == 200 and all(e[0] >= 1 and e[2] >= 1 for e in stats)
    assert sum(e[4] for e in stats) >= 1
    final = [m for _, cat, m in s.log.records if "most model" in m]
    assert final and "adaptive" in final[0]


# ------------------------------------------------------------------ accuracy of fixedSteps


def reference_run(path, params, inputs, steps, h=STEP):
    _, ref = run_regime(path, params, inputs, steps, tolerance=1e-13, h=h)
    return ref


@pytest.mark.parametrize("regime", REGIMES)
def test_fixed_steps_stay_close_to_the_reference(fmu_dir, regime):
    """Two fixed steps per 1 ms host step, over 0.5 s of drive and coast: speeds within
    2e-3 and the dissipated energy within 3e-2 of the largest magnitude of the adaptive
    reference's (tolerance 1e-13), the figures docs/realtime.md states."""
    name, params, inputs = REGIMES[regime]
    path = str(fmu_dir / f"{name}.fmu")
    require_native(path, "fixedSteps")
    ref = reference_run(path, params, inputs, 500)
    s, got = run_regime(path, {**params, "fixedSteps": 2}, inputs, 500)
    s.free()
    scale = np.maximum(np.max(np.abs(ref), axis=0), 1e-3)
    error = np.max(np.abs(got - ref), axis=0) / scale
    assert np.all(error[:-1] <= 2e-3) and error[-1] <= 3e-2, error


def test_fixed_steps_converge_at_second_order(fmu_dir):
    """The worm drive starting from rest with viscous losses: the error falls like N^-2."""
    path = str(fmu_dir / "WormDrive.fmu")
    require_native(path, "fixedSteps")
    params = {"mu_WC": 0.01, "mu_SC": 0.05}
    inputs = ({"tau_worm": 1.0, "tau_sun": -2.0},) * 2
    ref = reference_run(path, params, inputs, 300)
    errors = {}
    for n in (2, 4, 8):
        s, got = run_regime(path, {**params, "fixedSteps": n}, inputs, 300)
        s.free()
        errors[n] = float(np.max(np.abs(got[:, 0] - ref[:, 0])))
    assert errors[2] / errors[4] > 3.0 and errors[4] / errors[8] > 3.0, errors


def test_stick_slip_mode_changes_in_fixed_steps_follow_the_lock(fmu_dir):
    """The stick/slip Torsen locks and unlocks at the step ends: the locked flag agrees with
    the reference's at all but a few steps next to the switches."""
    name, params, inputs = REGIMES["torsen-stick-slip"]
    path = str(fmu_dir / f"{name}.fmu")
    require_native(path, "fixedSteps")
    flags = {}
    for key, extra, tol in (("ref", {}, 1e-13), ("fixed", {"fixedSteps": 1}, None)):
        s = Slave(path, {**params, **extra, **inputs[0]}, tol)
        seen = []
        for n in range(400):
            s.set(inputs[(n // SWITCH) % 2])
            s.step(STEP)
            seen.append(bool(s.get("locked")))
        s.free()
        flags[key] = np.array(seen)
    assert flags["ref"].any() and not flags["ref"].all()   # the run locks and slips
    assert np.count_nonzero(flags["ref"] != flags["fixed"]) <= 16


# ------------------------------------------------------------------ the host's tolerance


WORM_START = ("WormDrive", {"mu_WC": 0.01, "mu_SC": 0.05, "tau_worm": 1.0, "tau_sun": -2.0})


def coarse_run(path, tolerance, steps=20, h=0.05):
    """The worm drive from rest over 1 s in 50 ms host steps (the tolerance decides the
    internal steps); the outputs and the model evaluations in all."""
    s = Slave(path, WORM_START[1], tolerance, categories=("logStatistics",))
    out = []
    for _ in range(steps):
        s.step(h)
        out.append(s.outputs(["w_S", "E_loss", "phi_S"]))
    s.free()
    return np.array(out), sum(e[0] for e in step_statistics(s.log))


def test_the_host_tolerance_is_honoured(paths):
    """A looser tolerance changes the answer by about that much, and costs fewer model
    evaluations (FMI 2.0: fmi2SetupExperiment; FMI 3.0: fmi3EnterInitializationMode)."""
    path = paths["WormDrive"]
    require_native(path, "the co-simulation integrator")
    ref, _ = coarse_run(path, 1e-13)
    scale = np.max(np.abs(ref), axis=0)
    errors, work = {}, {}
    for tol in (1e-4, 1e-6, 1e-8, 1e-10):
        got, work[tol] = coarse_run(path, tol)
        errors[tol] = float(np.max(np.abs(got - ref) / scale))
        assert errors[tol] <= 20 * tol, (tol, errors[tol])
    assert errors[1e-4] > 1e-7 and errors[1e-4] > 100 * errors[1e-10], errors
    assert work[1e-4] < work[1e-6] < work[1e-8] < work[1e-10], work


def test_no_tolerance_is_the_default_tolerance_and_the_declared_one(paths):
    """Without a tolerance the integrator runs at 1e-10, bit for bit; the DefaultExperiment
    declares the same, so a host that passes it (fmpy does) gets the same answer."""
    path = paths["WormDrive"]
    require_native(path, "the co-simulation integrator")
    none, _ = coarse_run(path, None)
    default, _ = coarse_run(path, 1e-10)
    assert np.array_equal(none, default)
    assert float(read_model_description(path).defaultExperiment.tolerance) == 1e-10


def test_a_tolerance_below_the_floor_is_raised_to_it(fmu_dir):
    path = str(fmu_dir / "WormDrive.fmu")
    require_native(path, "the co-simulation integrator")
    s = Slave(path, WORM_START[1], 0.0, categories=("logEvents",))
    s.step(0.01)
    s.free()
    assert any("tolerance 1e-14 (the least it can reach)" in m for _, _, m in s.log.records)


@pytest.mark.parametrize("tolerance", [-1e-6, 1.0, 5.0, math.nan, math.inf])
def test_a_bad_tolerance_is_an_error_naming_it(fmu_dir, tolerance):
    path = str(fmu_dir / "WormDrive.fmu")
    require_native(path, "the co-simulation integrator")
    with Instance(path, "CS") as inst:
        with pytest.raises(FMICallException):
            inst.fmu.setupExperiment(tolerance=tolerance, startTime=0.0)
    text = inst.log.text
    assert f"tolerance = {tolerance:g} is out of range" in text and "< 1" in text


@pytest.mark.parametrize("value", [-1, 10001])
def test_bad_fixed_steps_is_an_error_naming_the_range(fmu_dir, value):
    path = str(fmu_dir / "TorsenT1.fmu")
    require_native(path, "fixedSteps")
    with Instance(path, "CS", {"fixedSteps": value}) as inst:
        inst.start_initialization()
        with pytest.raises(FMICallException):
            inst.fmu.exitInitializationMode()
    text = inst.log.text
    assert f"fixedSteps = {value} is out of range" in text and "1 to 10000" in text


def test_the_fmu_documentation_states_the_integrator_settings(paths):
    """documentation/index.html of every FMU says how the tolerance and fixedSteps act."""
    import zipfile
    for name, path in paths.items():
        require_native(path, "the FMU's documentation")
        with zipfile.ZipFile(path) as z:
            html = z.read("documentation/index.html").decode()
        assert "fmi2SetupExperiment" in html and "fmi3EnterInitializationMode" in html, name
        assert "1e-10" in html and "fixedSteps" in html and "logStatistics" in html, name
