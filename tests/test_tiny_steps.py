"""Any positive communication step is taken, however small against the time (FMI 2.0 and
3.0, Co-Simulation).

A host that adds its step to the time ends a run with a last step of a few 1e-17 s
(OMSimulator, step 0.01 to 0.1: 1.39e-17 s); the standard allows every h > 0. The
integrator (fmu/src/cosim_solver.c) integrates the time elapsed within the step, so a step
far below one ulp of t is an ordinary (and exact to round-off) step: the answer is OK, the
state finite and barely moved, the time advanced as far as it can be represented.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from fmu_helpers import Instance, require_native
from conftest import fmi_versions_fixture

fmu_paths = fmi_versions_fixture()

# Inputs under which every state moves; TorsenT1 also self-locking (events, stiff) and
# near the stick/slip limit.
SCENARIOS = {
    "SunPlanetWormGear": [{"frictionModel": 3, "w_P": 100.0, "w_C": 5.0, "tau_S": -3.0,
                           "Q_flow": 10.0}],
    "WormDrive": [{"frictionModel": 3, "tau_worm": 2.0, "tau_sun": -1.0, "Q_flow": 5.0}],
    "TorsenT1": [{"frictionModel": 3, "tau_case": 200.0, "tau_left": -20.0,
                  "tau_right": -150.0, "Q_flow": 3.0},
                 {"eta_GW": -0.1, "J_R": 60.0, "J_L": 1.2, "tau_case": 400.0,
                  "tau_left": -60.0, "tau_right": -300.0},
                 {"eta_GW": 0.05, "J_R": 60.0, "J_L": 1.2, "tau_case": 500.0,
                  "tau_left": -5.0, "tau_right": -200.0}],
}
CASES = [(name, i) for name, scs in SCENARIOS.items() for i in range(len(scs))]
START_TIMES = (0.0, 0.1, 1.0, 1e3, 1e6)
TINY = 1e-12   # below this a step may move no output by more than 1e-6 relative


def steps_at(t0: float) -> list[float]:
    """Every kind of step: subnormal-adjacent, one ulp of t, below and above the old
    16-ulp floor, up to 10 s."""
    ulp = math.ulp(t0) if t0 > 0 else 5e-324
    return [1e-300, ulp, 3 * ulp, 1.39e-17, 1e-15, 20 * ulp, 1e-12, 1e-9, 1e-6, 1e-3, 0.1,
            1.0, 10.0]


def reals(inst) -> list[str]:
    return [v.name for v in inst.md.modelVariables
            if v.type in ("Real", "Float64") and v.name != "time"]


def do_step(inst, t, h):
    """(status, lastSuccessfulTime) of one step, without fmpy raising."""
    from ctypes import byref, c_double
    f = inst.fmu
    if inst.fmi3:
        from fmpy.fmi3 import fmi3Boolean
        event, stop, early = fmi3Boolean(), fmi3Boolean(), fmi3Boolean()
        last = c_double()
        status = f.dll.fmi3DoStep(f.component, c_double(t), c_double(h), fmi3Boolean(True),
                                  byref(event), byref(stop), byref(early), byref(last))
        return status, last.value
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import fmi2LastSuccessfulTime
    try:
        status = f.fmi2DoStep(f.component, c_double(t), c_double(h), 1)
    except FMICallException as e:
        return e.status, None
    return status, f.getRealStatus(fmi2LastSuccessfulTime)


@pytest.fixture(scope="module", autouse=True)
def our_build_only(fmu_dir):
    require_native(str(fmu_dir / "TorsenT1.fmu"), "The tiny-step sweep of our integrator")


@pytest.mark.parametrize("t0", START_TIMES, ids=[f"t{t:g}" for t in START_TIMES])
@pytest.mark.parametrize("name,index", CASES, ids=[f"{n}-{i}" for n, i in CASES])
def test_every_positive_step_is_taken(fmu_paths, name, index, t0):
    with Instance(fmu_paths[name], "CS", None) as inst:
        inst.set(SCENARIOS[name][index])
        inst.initialize(start_time=t0)
        names = reals(inst)
        t = t0
        before = np.array(inst.get(*names), dtype=float)
        for h in steps_at(t0):
            status, last = do_step(inst, t, h)
            assert status == 0, (name, t, h, inst.log.text[-600:])
            t = t + h
            assert last == t, (name, h, last, t)
            after = np.array(inst.get(*names), dtype=float)
            assert np.all(np.isfinite(after)), (name, t, h, dict(zip(names, after)))
            if h <= TINY:
                moved = np.abs(after - before) / (np.abs(before) + 1.0)
                assert moved.max() <= 1e-6, (name, h, names[int(moved.argmax())])
            before = after


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_a_host_that_adds_its_step_reaches_its_stop_time(fmu_paths, name):
    """OMSimulator's way: t += 0.01 ten times, then the remainder to 0.1 (1.39e-17 s)."""
    with Instance(fmu_paths[name], "CS", SCENARIOS[name][0]) as inst:
        inst.initialize()
        t = 0.0
        while t + 0.01 <= 0.1:
            assert do_step(inst, t, 0.01)[0] == 0
            t += 0.01
        rest = 0.1 - t
        assert 0 < rest < 1e-16
        status, last = do_step(inst, t, rest)
        assert status == 0, inst.log.text[-600:]
        assert last == 0.1
        assert np.all(np.isfinite(inst.get(*reals(inst))))
