"""The FMI 3.0 layer (fmu/src/fmi3_layer.c): the calls FMI 3.0 adds or changes, misuse,
and FMU states, on the FMI 3.0 FMUs. What it shares with FMI 2.0 (the state machine, the
model, the integrator) is tested through the FMI 2.0 layer in test_fmi_layer.py; the physics
suites run on both versions."""
from __future__ import annotations

import ctypes
from ctypes import byref, c_size_t

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import fmi3Boolean, fmi3Float64, fmi3Int32, fmi3Int64, fmi3ValueReference

from fmu_helpers import Instance

OK, ERROR = 0, 3


def vrs(*values):
    return (fmi3ValueReference * len(values))(*values)


def raw(inst, fn, *args):
    """A call through the FMU's own function, returning its status (no exception)."""
    return getattr(inst.fmu.dll, fn)(inst.fmu.component, *args)


@pytest.fixture
def torsen(fmu3_paths):
    with Instance(fmu3_paths["TorsenT1"], "CS", dict(eta_GW=-0.1)) as inst:
        inst.set(dict(tau_case=300.0, tau_left=-50.0, tau_right=-80.0))
        inst.initialize()
        yield inst


def test_version_and_time_variable(torsen):
    assert torsen.fmu.getVersion() == "3.0"
    time_vr = next(v.valueReference for v in torsen.md.modelVariables if v.name == "time")
    for k in range(3):
        torsen.fmu.doStep(k * 0.01, 0.01)
    assert torsen.fmu.getFloat64([time_vr]) == [pytest.approx(0.03, abs=1e-15)]
    status = raw(torsen, "fmi3SetFloat64", vrs(time_vr), c_size_t(1), (fmi3Float64 * 1)(1.0), c_size_t(1))
    assert status == ERROR and "independent variable time cannot be set" in torsen.log.text


def test_types_are_checked(torsen):
    ratio = torsen.vr("ratio")        # Float64
    n_table = torsen.vr("nTable")     # Int32
    drive = torsen.vr("caseDrive")    # Enumeration (Int64)
    locked = torsen.vr("locked")      # Boolean
    assert torsen.fmu.getInt32([n_table]) == [3]
    assert torsen.fmu.getInt64([drive]) == [1]
    assert torsen.fmu.getBoolean([locked]) == [True]
    for fn, vr, ctype in (("fmi3GetInt32", ratio, fmi3Int32), ("fmi3GetInt64", n_table, fmi3Int64),
                          ("fmi3GetBoolean", drive, fmi3Boolean), ("fmi3GetInt32", drive, fmi3Int32)):
        n = len(torsen.log.records)
        assert raw(torsen, fn, vrs(vr), c_size_t(1), (ctype * 1)(), c_size_t(1)) == ERROR
        assert "is not a variable of this type" in torsen.log.text[sum(len(r[2]) + 1 for r in torsen.log.records[:n]):]
    # nValues must match for scalar variables
    assert raw(torsen, "fmi3GetFloat64", vrs(ratio), c_size_t(1), (fmi3Float64 * 2)(), c_size_t(2)) == ERROR
    assert "nValues = 2 differs" in torsen.log.text


def test_types_the_fmu_does_not_have_and_features_it_does_not_provide(torsen):
    for fn, ctype in (("fmi3GetFloat32", ctypes.c_float), ("fmi3GetUInt8", ctypes.c_uint8),
                      ("fmi3GetString", ctypes.c_char_p)):
        assert raw(torsen, fn, vrs(0), c_size_t(1), (ctype * 1)(), c_size_t(1)) == ERROR
    assert "has no variables of this type" in torsen.log.text
    assert raw(torsen, "fmi3GetFloat32", vrs(), c_size_t(0), (ctypes.c_float * 1)(), c_size_t(0)) == OK
    for fn in ("fmi3EnterConfigurationMode", "fmi3EvaluateDiscreteStates", "fmi3EnterStepMode"):
        assert raw(torsen, fn) == ERROR
    assert "not provided by this FMU" in torsen.log.text


def test_misuse_is_refused_and_the_instance_stays_usable(fmu3_paths):
    with Instance(fmu3_paths["WormDrive"], "CS") as inst:
        # before initialization: no step
        status = raw(inst, "fmi3DoStep", fmi3Float64(0.0), fmi3Float64(0.01), fmi3Boolean(True),
                     None, None, None, None)
        assert status == ERROR and "fmi2DoStep" in inst.log.text
        inst.set(dict(tau_worm=1.0))
        inst.initialize()
        inst.fmu.doStep(0.0, 0.01)
        assert inst.get("w_S") > 0
    # a NULL instance is refused without a crash
    with Instance(fmu3_paths["WormDrive"], "CS") as inst:
        assert inst.fmu.dll.fmi3ExitInitializationMode(None) == ERROR


def test_instantiation_refusals(fmu3_paths):
    from fmpy.fmi3 import FMU3Slave
    with Instance(fmu3_paths["TorsenT1"], "CS") as ok:
        md, unzipdir = ok.md, ok.fmu.unzipDirectory
    slave = FMU3Slave(guid="{not-the-token}", unzipDirectory=unzipdir,
                      modelIdentifier=md.coSimulation.modelIdentifier)
    messages = []
    with pytest.raises(Exception):
        slave.instantiate(logMessage=lambda env, status, cat, msg: messages.append(msg.decode()))
    assert any("instantiation token" in m.lower() or "guid" in m.lower() for m in messages), messages
    slave = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir,
                      modelIdentifier=md.coSimulation.modelIdentifier)
    with pytest.raises(Exception):
        slave.instantiate(eventModeUsed=True,
                          logMessage=lambda env, status, cat, msg: messages.append(msg.decode()))
    assert any("no event mode in Co-Simulation" in m for m in messages)


@pytest.mark.parametrize("kind", ["CS", "ME"])
def test_fmu_state_round_trip_is_bit_exact(fmu3_paths, kind):
    with Instance(fmu3_paths["TorsenT1"], kind, dict(eta_GW=0.05, J_R=60.0, J_L=1.2)) as inst:
        inst.set(dict(tau_case=500.0, tau_left=-5.0, tau_right=-200.0))
        inst.initialize()
        names = ["w_L", "w_R", "w_d", "tau_axle_R"]

        def advance(t0, n):
            for k in range(n):
                if kind == "CS":
                    inst.fmu.doStep(t0 + k * 0.01, 0.01)
                else:   # explicit Euler through the ME calls
                    nx = 6
                    x, dx = (ctypes.c_double * nx)(), (ctypes.c_double * nx)()
                    inst.fmu.getContinuousStates(x, nx)
                    inst.fmu.getContinuousStateDerivatives(dx, nx)
                    inst.fmu.setTime(t0 + (k + 1) * 1e-3)
                    inst.fmu.setContinuousStates((ctypes.c_double * nx)(*[a + 1e-3 * b for a, b in zip(x, dx)]), nx)
            return [inst.get(n) for n in names]

        advance(0.0, 5)
        state = inst.fmu.getFMUState()
        serialized = inst.fmu.serializeFMUState(state)
        first = advance(0.05, 10)
        inst.fmu.setFMUState(state)
        assert advance(0.05, 10) == first
        restored = inst.fmu.deserializeFMUState(serialized)
        inst.fmu.setFMUState(restored)
        assert advance(0.05, 10) == first
        inst.fmu.freeFMUState(state)
        inst.fmu.freeFMUState(restored)


def test_model_exchange_events_and_counts(fmu3_paths):
    with Instance(fmu3_paths["TorsenT1"], "ME", dict(eta_GW=0.05, J_R=60.0, J_L=1.2)) as inst:
        inst.set(dict(tau_case=500.0, tau_left=-40.0, tau_right=-200.0))
        inst.initialize()
        n = c_size_t()
        assert inst.fmu.dll.fmi3GetNumberOfEventIndicators(inst.fmu.component, byref(n)) == OK
        assert n.value == 0       # the modes switch by step events (test_model_exchange.py)
        assert inst.fmu.dll.fmi3GetNumberOfContinuousStates(inst.fmu.component, byref(n)) == OK
        assert n.value == 6
        assert inst.get("mode_indicator") > 0 and inst.get("locked") == 1   # friction in reserve
        # the grip fades: the reserve goes negative, a step event switches to slipping
        inst.set(dict(tau_left=-2.0))
        assert inst.get("mode_indicator") < 0
        assert inst.fmu.completedIntegratorStep()[0]
        inst.fmu.enterEventMode()
        inst.fmu.updateDiscreteStates()
        inst.fmu.enterContinuousTimeMode()
        assert inst.get("locked") == 0
        dx = (ctypes.c_double * 6)()
        inst.fmu.getContinuousStateDerivatives(dx, 6)
        assert dx[1] > 0                                       # the left wheel spins up
