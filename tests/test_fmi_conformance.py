"""Rules of FMI 2.0.4 and FMI 3.0 that a strict importer may rely on, each test quoting the
clause it checks, on the FMI 2.0 and the FMI 3.0 FMUs."""
from __future__ import annotations

import ctypes

import pytest
from conftest import fmi_versions_fixture
from fmu_helpers import Instance

fmu_paths = fmi_versions_fixture()

SPEED_DRIVE = dict(caseDrive=2, eta_GW=0.5)


def states(inst: Instance, n: int) -> list[float]:
    x = (ctypes.c_double * n)()
    inst.fmu.getContinuousStates(x, n)
    return list(x)


def derivatives(inst: Instance, n: int) -> list[float]:
    dx = (ctypes.c_double * n)()
    (inst.fmu.getContinuousStateDerivatives if inst.fmi3 else inst.fmu.getDerivatives)(dx, n)
    return list(dx)


def event_update(inst: Instance) -> bool:
    """One fmi2NewDiscreteStates / fmi3UpdateDiscreteStates: valuesOfContinuousStatesChanged."""
    info = inst.fmu.updateDiscreteStates() if inst.fmi3 else inst.fmu.newDiscreteStates()
    return bool(info[3])


def test_the_host_owns_the_states_in_continuous_time_mode(fmu_paths):
    """FMI 2.0.4 3.2.1 and FMI 3.0 3.2.1: in Continuous-Time Mode the importer sets the
    states (fmi2SetContinuousStates / fmi3SetContinuousStates); the FMU may change them only
    in Event Mode, where it reports valuesOfContinuousStatesChanged for reinit states. A
    speed-driven Torsen's case state is what the host set, whatever the input w_case."""
    with Instance(fmu_paths["TorsenT1"], "ME", SPEED_DRIVE) as inst:
        n = len(inst.md.derivatives)
        names = [d.variable.derivative.name for d in inst.md.derivatives]
        inst.set(dict(w_case=3.0, a_case=0.0, tau_left=-10.0, tau_right=-10.0))
        inst.initialize()                       # ends in Continuous-Time Mode
        x = states(inst, n)
        assert x[names.index("w_C")] == 3.0     # the event update at the start took w_case
        x[names.index("w_C")] = 4.0
        inst.fmu.setContinuousStates((ctypes.c_double * n)(*x), n)
        derivatives(inst, n)                    # an evaluation must not overwrite it
        inst.set(dict(w_case=3.5))              # nor a new input
        derivatives(inst, n)
        assert states(inst, n)[names.index("w_C")] == 4.0
        assert inst.get("w_C") == 4.0
        # the next event takes the input again (w_C declares reinit="true")
        inst.fmu.enterEventMode()
        changed = event_update(inst)
        assert changed
        assert states(inst, n)[names.index("w_C")] == 3.5


@pytest.mark.parametrize("name", ["SunPlanetWormGear", "WormDrive", "TorsenT1"])
def test_an_event_that_changes_no_state_says_so(fmu_paths, name):
    """FMI 2.0.4 3.2.2: "If no element of the continuous state vector has changed its value,
    valuesOfContinuousStatesChanged must return fmi2False"; FMI 3.0 3.2.3 the same of
    fmi3UpdateDiscreteStates. The first update after initialization, and one after an input
    change that moves no state, change none."""
    with Instance(fmu_paths[name], "ME") as inst:
        n = len(inst.md.derivatives)
        inst.start_initialization()
        inst.fmu.exitInitializationMode()
        before = states(inst, n)
        changed = event_update(inst)
        assert states(inst, n) == before
        assert not changed
        inst.fmu.enterContinuousTimeMode()
        inputs = [v for v in inst.md.modelVariables if v.causality == "input" and v.type in ("Real", "Float64")]
        inst.set({inputs[0].name: 1.0})
        derivatives(inst, n)
        inst.fmu.enterEventMode()
        before = states(inst, n)
        changed = event_update(inst)
        assert bool(changed) == (states(inst, n) != before)


def test_a_discarded_co_simulation_step_leaves_the_fmu_as_before(fmu3_paths):
    """FMI 3.0 2.2.3: "fmi3Discard: [...] the FMU is in the same state as before the call
    [...] the computation can continue": after a discarded fmi3DoStep the importer may set
    inputs and retry (FMI 2.0's state stepFailed has no FMI 3.0 counterpart). A heat flow
    that overflows the heat integral within the step is discarded; the same instance then
    steps on with a sound input."""
    from fmpy.fmi1 import FMICallException
    with Instance(fmu3_paths["WormDrive"], "CS", {"frictionModel": 3, "Q_flow": -1.7976931348623157e308}) as inst:
        inst.initialize()
        reals = [v.name for v in inst.md.modelVariables if v.type == "Float64" and v.causality != "parameter"]
        before = inst.get(*reals)
        with pytest.raises(FMICallException) as err:
            inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=2.0)
        assert err.value.status == 2                          # fmi3Discard
        assert inst.get(*reals) == before                     # nothing of the step is left
        inst.set({"Q_flow": 0.0, "tau_worm": 1.0})            # setters are allowed again
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.1)
        assert inst.get("w_S") > 0.0
