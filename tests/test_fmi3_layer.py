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
        assert "is of type" in torsen.log.text[sum(len(r[2]) + 1 for r in torsen.log.records[:n]):]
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
        assert status == ERROR and "fmi3DoStep" in inst.log.text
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


# ------------------------------------------------------------------ the call table
#
# The FMI 3.0 state machines (Model Exchange and Co-Simulation without event mode, the
# only interfaces these FMUs declare), written down from the standard's call-sequence
# rules: in which states each function may be called. A call outside its states answers
# fmi3Error and logs a message naming the function; a call inside answers fmi3OK. Cells
# the standard leaves to the FMU (or that the other layer decides) are not listed.

from ctypes import POINTER, c_double, c_void_p  # noqa: E402

from fmpy.fmi3 import fmi3FMUState  # noqa: E402

from wormgear import fmubuild  # noqa: E402

INST, INIT, EVENT, CONT, STEP, TERM, ERR = ("Instantiated", "InitializationMode", "EventMode",
                                           "ContinuousTimeMode", "StepMode", "Terminated",
                                           "Error")
ME_STATES = (INST, INIT, EVENT, CONT, TERM, ERR)
CS_STATES = (INST, INIT, STEP, TERM, ERR)
READ = {INIT, EVENT, CONT, STEP, TERM, ERR}        # getters, also after an error
ANY = {INST, INIT, EVENT, CONT, STEP, TERM, ERR}


def f64(*v):
    return (fmi3Float64 * max(1, len(v)))(*v)


def out_bool():
    return byref(fmi3Boolean())


class Probe:
    """One instance brought into a named state; raw calls return their status."""

    def __init__(self, path, kind, state):
        self.inst = Instance(path, kind)
        self.kind, self.state = kind, state
        self.nx = self.inst.md.numberOfContinuousStates
        self.nz = self.inst.md.numberOfEventIndicators
        self.real = self.inst.vr("ratio")
        self.input = next(v.valueReference for v in self.inst.md.modelVariables
                          if v.causality == "input" and v.type == "Float64")
        f = self.inst.fmu
        if state == ERR:            # a parameter set the FMU refuses at initialization
            self.inst.set({"ratio": -1.0})
        if state != INST:
            assert f.dll.fmi3EnterInitializationMode(f.component, fmi3Boolean(False), c_double(0),
                                                     c_double(0), fmi3Boolean(False), c_double(0)) == OK
        if state in (EVENT, CONT, STEP, TERM, ERR):
            status = f.dll.fmi3ExitInitializationMode(f.component)
            assert status == (ERROR if state == ERR else OK), self.inst.log.text
        if state in (CONT, TERM) and kind == "ME":
            f.updateDiscreteStates()
            f.enterContinuousTimeMode()
        if state == TERM:
            f.terminate()
        self.mark = len(self.inst.log.records)

    def call(self, fn, *args):
        return getattr(self.inst.fmu.dll, fn)(self.inst.fmu.component, *args)

    def new_messages(self):
        return self.inst.log.records[self.mark:]

    def close(self):
        self.inst.fmu.freeInstance()


def _state(p):
    s = fmi3FMUState()
    return s


# fn, the call, the states where it is legal (ME, CS)
def calls():
    z = (c_double * 8)()
    return [
        ("fmi3EnterInitializationMode",
         lambda p: p.call("fmi3EnterInitializationMode", fmi3Boolean(False), c_double(0), c_double(0),
                          fmi3Boolean(False), c_double(0)), {INST}, {INST}),
        ("fmi3ExitInitializationMode", lambda p: p.call("fmi3ExitInitializationMode"), {INIT}, {INIT}),
        ("fmi3EnterEventMode", lambda p: p.call("fmi3EnterEventMode"), {CONT}, set()),
        ("fmi3UpdateDiscreteStates",
         lambda p: p.call("fmi3UpdateDiscreteStates", out_bool(), out_bool(), out_bool(), out_bool(),
                          out_bool(), byref(c_double())), {EVENT}, set()),
        ("fmi3EnterContinuousTimeMode", lambda p: p.call("fmi3EnterContinuousTimeMode"), {EVENT}, set()),
        ("fmi3CompletedIntegratorStep",
         lambda p: p.call("fmi3CompletedIntegratorStep", fmi3Boolean(True), out_bool(), out_bool()),
         {CONT}, set()),
        ("fmi3SetTime", lambda p: p.call("fmi3SetTime", c_double(0.0)), {EVENT, CONT}, set()),
        ("fmi3SetContinuousStates",
         lambda p: p.call("fmi3SetContinuousStates", p.states(), c_size_t(p.nx)), {CONT}, set()),
        ("fmi3GetContinuousStateDerivatives",
         lambda p: p.call("fmi3GetContinuousStateDerivatives", (c_double * 8)(), c_size_t(p.nx)),
         {INIT, EVENT, CONT, TERM, ERR}, set()),
        ("fmi3GetEventIndicators",
         lambda p: p.call("fmi3GetEventIndicators", z, c_size_t(p.nz)), {INIT, EVENT, CONT, TERM, ERR},
         set()),
        ("fmi3GetContinuousStates",
         lambda p: p.call("fmi3GetContinuousStates", (c_double * 8)(), c_size_t(p.nx)),
         {INIT, EVENT, CONT, TERM, ERR}, set()),
        ("fmi3DoStep",
         lambda p: p.call("fmi3DoStep", c_double(0.0), c_double(1e-3), fmi3Boolean(True), out_bool(),
                          out_bool(), out_bool(), byref(c_double())), set(), {STEP}),
        ("fmi3EnterStepMode", lambda p: p.call("fmi3EnterStepMode"), set(), set()),
        ("fmi3Terminate", lambda p: p.call("fmi3Terminate"), {EVENT, CONT}, {STEP}),
        ("fmi3GetFloat64",
         lambda p: p.call("fmi3GetFloat64", vrs(p.real), c_size_t(1), f64(0), c_size_t(1)),
         READ, READ),
        ("fmi3SetFloat64 (parameter)",
         lambda p: p.call("fmi3SetFloat64", vrs(p.real), c_size_t(1), f64(4.0), c_size_t(1)),
         {INST, INIT}, {INST, INIT}),
        ("fmi3SetFloat64 (input)",
         lambda p: p.call("fmi3SetFloat64", vrs(p.input), c_size_t(1), f64(1.0), c_size_t(1)),
         {INST, INIT, EVENT, CONT}, {INST, INIT, STEP}),
        ("fmi3Reset", lambda p: p.call("fmi3Reset"), ANY, ANY),
        ("fmi3SetDebugLogging",
         lambda p: p.call("fmi3SetDebugLogging", fmi3Boolean(True), c_size_t(0), None), ANY, ANY),
        ("fmi3GetFMUState", lambda p: p.call("fmi3GetFMUState", byref(p.keep_state())), ANY, ANY),
        ("fmi3EnterConfigurationMode", lambda p: p.call("fmi3EnterConfigurationMode"), set(), set()),
        ("fmi3ExitConfigurationMode", lambda p: p.call("fmi3ExitConfigurationMode"), set(), set()),
        ("fmi3EvaluateDiscreteStates", lambda p: p.call("fmi3EvaluateDiscreteStates"), set(), set()),
    ]


def _states(self):
    return (c_double * max(1, self.nx))(*([0.0] * self.nx))


def _keep_state(self):
    self.fmu_state = fmi3FMUState()
    return self.fmu_state


Probe.states = _states
Probe.keep_state = _keep_state

CALLS = calls()
# cells the standard leaves open or another change decides: not checked
UNDECIDED = {("ME", EVENT, "fmi3EnterEventMode")}
# legal, but what needs the model evaluated cannot answer after invalid parameters: fmi3OK,
# or fmi3Error with a message
EVALUATING = {"fmi3GetContinuousStateDerivatives", "fmi3GetEventIndicators", "fmi3GetFloat64"}
TABLE = [(kind, state, i) for kind, states in (("ME", ME_STATES), ("CS", CS_STATES))
         for state in states for i in range(len(CALLS))]


@pytest.mark.parametrize("name", fmubuild.MODEL_NAMES)
def test_every_call_in_every_state_answers_as_the_standard_says(fmu3_paths, name):
    """The whole table for one FMU: ME and CS, every state, every call of the table."""
    seen_refusals = 0
    for kind, state, i in TABLE:
        fn, call, legal_me, legal_cs = CALLS[i]
        legal = (legal_me if kind == "ME" else legal_cs)
        if (kind, state, fn) in UNDECIDED:
            continue
        p = Probe(fmu3_paths[name], kind, state)
        try:
            if "(parameter)" in fn and state == ERR:
                continue          # the refused parameter is what put it there
            status = call(p)
            messages = p.new_messages()
            where = f"{name} {kind} in {state}: {fn} -> {status}; log: {messages}"
            if state == ERR and fn in EVALUATING and status == ERROR:
                assert any(s == ERROR and fn in m for s, _, m in messages), where
            elif state in legal:
                assert status == OK, where
            else:
                assert status == ERROR, where
                assert any(s == ERROR and fn.split()[0] in m for s, _, m in messages), where
                seen_refusals += 1
            if getattr(p, "fmu_state", None) is not None and p.fmu_state:
                p.inst.fmu.freeFMUState(p.fmu_state)
        finally:
            p.close()
    assert seen_refusals > 100


# ------------------------------------------------------------------ arguments

@pytest.fixture
def me(fmu3_paths):
    p = Probe(fmu3_paths["TorsenT1"], "ME", CONT)
    yield p
    p.close()


@pytest.fixture
def cs(fmu3_paths):
    p = Probe(fmu3_paths["TorsenT1"], "CS", STEP)
    yield p
    p.close()


def refused(p, fn, *args, match=None):
    n = len(p.inst.log.records)
    status = p.call(fn, *args)
    messages = [m for s, _, m in p.inst.log.records[n:] if s == ERROR]
    assert status == ERROR, (fn, status, messages)
    assert messages and fn in messages[-1], (fn, messages)
    if match:
        assert any(match in m for m in messages), (fn, match, messages)
    return messages[-1]


def test_value_reference_and_array_misuse_is_refused(cs):
    n_table, drive, locked = cs.inst.vr("nTable"), cs.inst.vr("caseDrive"), cs.inst.vr("locked")
    for fn, ctype in (("fmi3GetFloat64", fmi3Float64), ("fmi3GetInt32", fmi3Int32),
                      ("fmi3GetInt64", fmi3Int64), ("fmi3GetBoolean", fmi3Boolean),
                      ("fmi3SetFloat64", fmi3Float64), ("fmi3SetInt32", fmi3Int32),
                      ("fmi3SetInt64", fmi3Int64), ("fmi3SetBoolean", fmi3Boolean)):
        buf = (ctype * 4)()
        refused(cs, fn, None, c_size_t(1), buf, c_size_t(1), match="valueReferences must not be NULL")
        refused(cs, fn, vrs(cs.real), c_size_t(1), None, c_size_t(1), match="values must not be NULL")
        refused(cs, fn, vrs(10**6), c_size_t(1), buf, c_size_t(1), match="out of range")
        refused(cs, fn, vrs(0xFFFFFFFF), c_size_t(1), buf, c_size_t(1), match="out of range")
        refused(cs, fn, vrs(cs.real, cs.real), c_size_t(2), buf, c_size_t(3), match="nValues = 3")
        assert cs.call(fn, None, c_size_t(0), None, c_size_t(0)) == OK     # nothing asked
    # each type by the others' value references
    for fn, ctype, wrong in (("fmi3GetFloat64", fmi3Float64, n_table), ("fmi3GetInt32", fmi3Int32, drive),
                             ("fmi3GetInt64", fmi3Int64, locked), ("fmi3GetBoolean", fmi3Boolean, cs.real),
                             ("fmi3SetInt32", fmi3Int32, cs.real), ("fmi3SetBoolean", fmi3Boolean, drive)):
        message = refused(cs, fn, vrs(wrong), c_size_t(1), (ctype * 1)(), c_size_t(1), match="is of type")
        assert "Real" not in message and "Integer" not in message
    # values the variables cannot take
    for bad in (float("nan"), float("inf"), -float("inf")):
        refused(cs, "fmi3SetFloat64", vrs(cs.input), c_size_t(1), f64(bad), c_size_t(1), match="finite")
    refused(cs, "fmi3SetInt64", vrs(drive), c_size_t(1), (fmi3Int64 * 1)(2**40), c_size_t(1))
    refused(cs, "fmi3SetInt64", vrs(drive), c_size_t(1), (fmi3Int64 * 1)(99), c_size_t(1))
    # after all that, the instance steps on
    assert cs.call("fmi3DoStep", c_double(0.0), c_double(1e-3), fmi3Boolean(True), out_bool(),
                   out_bool(), out_bool(), byref(c_double())) == OK


def test_types_clocks_and_features_the_fmu_does_not_have(cs):
    small = [("fmi3GetFloat32", ctypes.c_float), ("fmi3GetInt8", ctypes.c_int8),
             ("fmi3GetUInt8", ctypes.c_uint8), ("fmi3GetInt16", ctypes.c_int16),
             ("fmi3GetUInt16", ctypes.c_uint16), ("fmi3GetUInt32", ctypes.c_uint32),
             ("fmi3GetUInt64", ctypes.c_uint64), ("fmi3GetString", ctypes.c_char_p)]
    for fn, ctype in small + [(f.replace("Get", "Set"), c) for f, c in small]:
        refused(cs, fn, vrs(cs.real), c_size_t(1), (ctype * 1)(), c_size_t(1),
                match="no variables of this type")
    sizes = (c_size_t * 1)(4)
    binaries = (POINTER(ctypes.c_ubyte) * 1)()
    refused(cs, "fmi3GetBinary", vrs(cs.real), c_size_t(1), sizes, binaries, c_size_t(1))
    refused(cs, "fmi3SetBinary", vrs(cs.real), c_size_t(1), sizes, binaries, c_size_t(1))
    refused(cs, "fmi3GetClock", vrs(cs.real), c_size_t(1), (fmi3Boolean * 1)())
    refused(cs, "fmi3SetClock", vrs(cs.real), c_size_t(1), (fmi3Boolean * 1)())
    u64 = (ctypes.c_uint64 * 1)()
    refused(cs, "fmi3GetIntervalDecimal", vrs(cs.real), c_size_t(1), f64(0), (ctypes.c_int * 1)())
    refused(cs, "fmi3GetIntervalFraction", vrs(cs.real), c_size_t(1), u64, u64, (ctypes.c_int * 1)())
    refused(cs, "fmi3GetShiftDecimal", vrs(cs.real), c_size_t(1), f64(0))
    refused(cs, "fmi3GetShiftFraction", vrs(cs.real), c_size_t(1), u64, u64)
    refused(cs, "fmi3SetIntervalDecimal", vrs(cs.real), c_size_t(1), f64(0))
    refused(cs, "fmi3SetIntervalFraction", vrs(cs.real), c_size_t(1), u64, u64)
    refused(cs, "fmi3SetShiftDecimal", vrs(cs.real), c_size_t(1), f64(0))
    refused(cs, "fmi3SetShiftFraction", vrs(cs.real), c_size_t(1), u64, u64)
    refused(cs, "fmi3ActivateModelPartition", fmi3ValueReference(0), c_double(0.0))
    refused(cs, "fmi3GetOutputDerivatives", vrs(cs.real), c_size_t(1), (fmi3Int32 * 1)(1), f64(0),
            c_size_t(1))
    refused(cs, "fmi3GetAdjointDerivative", vrs(cs.real), c_size_t(1), vrs(cs.input), c_size_t(1),
            f64(1), c_size_t(1), f64(0), c_size_t(1))
    n = c_size_t()
    refused(cs, "fmi3GetNumberOfVariableDependencies", fmi3ValueReference(cs.real), byref(n))
    # configuration mode, event mode and step mode: none in these FMUs
    for fn in ("fmi3EnterConfigurationMode", "fmi3ExitConfigurationMode", "fmi3EnterStepMode",
               "fmi3EvaluateDiscreteStates", "fmi3EnterEventMode"):
        refused(cs, fn)
    refused(cs, "fmi3UpdateDiscreteStates", out_bool(), out_bool(), out_bool(), out_bool(), out_bool(),
            byref(c_double()))


def test_co_simulation_step_arguments(cs):
    def step(t, h):
        return ("fmi3DoStep", c_double(t), c_double(h), fmi3Boolean(True), out_bool(), out_bool(),
                out_bool(), byref(c_double()))
    for h in (0.0, -1e-3, float("nan"), float("inf")):
        refused(cs, *step(0.0, h), match="step size")
    for t in (0.5, -1e-3, float("nan")):
        refused(cs, *step(t, 1e-3), match="differs from the time")
    assert cs.call(*step(0.0, 1e-3)) == OK
    refused(cs, *step(0.0, 1e-3), match="differs")            # no step twice
    # the output flags are optional; lastSuccessfulTime follows the step
    last = c_double()
    assert cs.call("fmi3DoStep", c_double(1e-3), c_double(1e-3), fmi3Boolean(False), None, None,
                   None, byref(last)) == OK
    assert last.value == pytest.approx(2e-3, abs=1e-15)
    for fn in ("fmi3SetTime", "fmi3EnterContinuousTimeMode"):
        refused(cs, fn, *([c_double(1.0)] if fn == "fmi3SetTime" else []), match="Model Exchange")
    refused(cs, "fmi3GetContinuousStateDerivatives", (c_double * 8)(), c_size_t(6))


def test_model_exchange_arguments(me):
    x = (c_double * 8)()
    refused(me, "fmi3SetContinuousStates", x, c_size_t(me.nx + 1))
    refused(me, "fmi3GetContinuousStates", None, c_size_t(me.nx))
    refused(me, "fmi3GetContinuousStateDerivatives", x, c_size_t(me.nx - 1))
    refused(me, "fmi3GetNominalsOfContinuousStates", x, c_size_t(me.nx + 2))
    refused(me, "fmi3GetEventIndicators", x, c_size_t(me.nz + 1))
    refused(me, "fmi3SetTime", c_double(float("nan")))
    refused(me, "fmi3CompletedIntegratorStep", fmi3Boolean(True), None, out_bool())
    refused(me, "fmi3GetNumberOfContinuousStates", None)
    refused(me, "fmi3GetNumberOfEventIndicators", None)
    nan = (c_double * 8)(*[float("nan")] * 8)
    refused(me, "fmi3SetContinuousStates", nan, c_size_t(me.nx))
    refused(me, "fmi3DoStep", c_double(0.0), c_double(1e-3), fmi3Boolean(True), out_bool(),
            out_bool(), out_bool(), byref(c_double()), match="Co-Simulation")
    # it still integrates
    assert me.call("fmi3GetContinuousStates", x, c_size_t(me.nx)) == OK
    assert me.call("fmi3SetContinuousStates", x, c_size_t(me.nx)) == OK


def test_debug_logging_arguments(cs):
    refused(cs, "fmi3SetDebugLogging", fmi3Boolean(True), c_size_t(1),
            (ctypes.c_char_p * 1)(b"noSuchCategory"), match="noSuchCategory")
    refused(cs, "fmi3SetDebugLogging", fmi3Boolean(True), c_size_t(1), (ctypes.c_char_p * 1)(None))
    refused(cs, "fmi3SetDebugLogging", fmi3Boolean(True), c_size_t(2), None)
    names = [c.name for c in cs.inst.md.logCategories]
    assert cs.call("fmi3SetDebugLogging", fmi3Boolean(True), c_size_t(len(names)),
                   (ctypes.c_char_p * len(names))(*[n.encode() for n in names])) == OK


def test_fmu_states_that_are_not_this_instances_are_refused(fmu3_paths):
    cs = Probe(fmu3_paths["TorsenT1"], "CS", STEP)
    me = Probe(fmu3_paths["TorsenT1"], "ME", CONT)
    other = Probe(fmu3_paths["WormDrive"], "CS", STEP)
    try:
        refused(cs, "fmi3GetFMUState", None)
        refused(cs, "fmi3SetFMUState", c_void_p(None))
        s_cs, s_me, s_other = cs.inst.fmu.getFMUState(), me.inst.fmu.getFMUState(), other.inst.fmu.getFMUState()
        refused(cs, "fmi3SetFMUState", s_me)                      # ME state into CS
        refused(me, "fmi3SetFMUState", s_cs)
        blob = cs.inst.fmu.serializeFMUState(s_cs)
        blob_other = other.inst.fmu.serializeFMUState(s_other)
        size = c_size_t()
        refused(cs, "fmi3SerializedFMUStateSize", s_cs, None)
        assert cs.call("fmi3SerializedFMUStateSize", s_cs, byref(size)) == OK and size.value == len(blob)
        refused(cs, "fmi3SerializeFMUState", s_cs, (ctypes.c_ubyte * len(blob))(), c_size_t(len(blob) - 1))
        refused(cs, "fmi3SerializeFMUState", s_cs, None, c_size_t(len(blob)))

        def deserialize(p, data, n=None):
            out = fmi3FMUState()
            buf = (ctypes.c_ubyte * max(1, len(data))).from_buffer_copy(data or b"\0")
            return p.call("fmi3DeserializeFMUState", buf, c_size_t(len(data) if n is None else n),
                          byref(out)), out
        for data, n in ((blob, len(blob) - 1), (blob[:40], None), (blob[:3], None),
                        (blob + b"\0" * 16, None), (blob_other, None), (b"\x5a" * 64, None)):
            n0 = len(cs.inst.log.records)
            status, out = deserialize(cs, data, n)
            assert status == ERROR and not out, (len(data), n)
            assert any("fmi3DeserializeFMUState" in m for _, _, m in cs.inst.log.records[n0:])
        status, out = deserialize(me, blob)                        # a CS state into ME
        assert status == ERROR and not out
        corrupt = bytearray(blob)
        corrupt[-64:] = b"\xff" * 64                               # NaNs where values were
        assert deserialize(cs, bytes(corrupt))[0] == ERROR
        restored = cs.inst.fmu.deserializeFMUState(blob)           # the real one comes back
        cs.inst.fmu.setFMUState(restored)
        for s, p in ((s_cs, cs), (s_me, me), (s_other, other), (restored, cs)):
            p.inst.fmu.freeFMUState(s)
        null = fmi3FMUState()
        assert cs.call("fmi3FreeFMUState", byref(null)) == OK     # nothing to free
    finally:
        for p in (cs, me, other):
            p.close()


def test_reset_from_every_state_then_a_whole_run(fmu3_paths):
    for kind, states in (("ME", ME_STATES), ("CS", CS_STATES)):
        for state in states:
            p = Probe(fmu3_paths["WormDrive"], kind, state)
            try:
                assert p.call("fmi3Reset") == OK, (kind, state, p.inst.log.text)
                p.inst.set({"tau_worm": 1.0})
                p.inst.initialize()
                if kind == "CS":
                    p.inst.fmu.doStep(0.0, 0.01)
                assert p.inst.get("w_S") != 0.0 or kind == "ME"
            finally:
                p.close()


def test_null_and_foreign_instances_are_refused_without_a_crash(fmu3_paths):
    with Instance(fmu3_paths["WormDrive"], "CS") as inst:
        dll = inst.fmu.dll
        junk = ctypes.create_string_buffer(b"\x5a" * 256)
        for handle in (None, ctypes.cast(junk, c_void_p)):
            assert dll.fmi3EnterInitializationMode(handle, fmi3Boolean(False), c_double(0),
                                                   c_double(0), fmi3Boolean(False), c_double(0)) == ERROR
            assert dll.fmi3Terminate(handle) == ERROR
            assert dll.fmi3Reset(handle) == ERROR
            assert dll.fmi3GetFloat64(handle, vrs(0), c_size_t(1), f64(0), c_size_t(1)) == ERROR
            assert dll.fmi3DoStep(handle, c_double(0), c_double(1e-3), fmi3Boolean(True), None, None,
                                  None, None) == ERROR
            assert dll.fmi3GetClock(handle, vrs(0), c_size_t(1), (fmi3Boolean * 1)()) == ERROR
            dll.fmi3FreeInstance(handle)


def test_an_instance_without_a_logger_refuses_silently_but_safely(fmu3_paths):
    from fmpy.fmi3 import FMU3Slave
    with Instance(fmu3_paths["TorsenT1"], "CS") as ok:
        md, unzipdir = ok.md, ok.fmu.unzipDirectory
    slave = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier)
    slave.instantiate(logMessage=None)
    dll, c = slave.dll, slave.component
    assert dll.fmi3DoStep(c, c_double(0), c_double(1e-3), fmi3Boolean(True), None, None, None, None) == ERROR
    assert dll.fmi3GetFloat64(c, None, c_size_t(1), f64(0), c_size_t(1)) == ERROR
    assert dll.fmi3GetClock(c, vrs(0), c_size_t(1), (fmi3Boolean * 1)()) == ERROR
    slave.freeInstance()


# ------------------------------------------------------------------ the log in FMI 3.0 terms

def _fmi3_function_names():
    import re
    text = (fmubuild.fmi_headers_dir() / "fmi3Functions.h").read_text()
    return set(re.findall(r"^#define (fmi3\w+)\s+fmi3FullName", text, re.M))


@pytest.mark.parametrize("name", fmubuild.MODEL_NAMES)
def test_the_log_speaks_fmi3_only(fmu3_paths, name):
    """A whole ME and CS run with every category on, states, reset, and misuse of every
    kind: no FMI 2.0 name anywhere; every function a message names exists in FMI 3.0; every
    category is one the model description declares."""
    import re
    functions = _fmi3_function_names()
    records = []
    categories = [c.name for c in Instance(fmu3_paths[name], "CS").md.logCategories]
    for kind in ("ME", "CS"):
        with Instance(fmu3_paths[name], kind, logging_on=True) as inst:
            f = inst.fmu
            f.setDebugLogging(True, categories)
            p = Probe.__new__(Probe)
            p.inst, p.kind, p.nx, p.nz = inst, kind, inst.md.numberOfContinuousStates, inst.md.numberOfEventIndicators
            p.real = inst.vr("ratio")
            p.call("fmi3DoStep", c_double(0), c_double(1e-3), fmi3Boolean(True), None, None, None, None)
            p.call("fmi3GetFloat64", vrs(p.real), c_size_t(1), f64(0), c_size_t(1))  # before init
            p.call("fmi3SetInt32", vrs(p.real), c_size_t(1), (fmi3Int32 * 1)(), c_size_t(1))
            p.call("fmi3ExitInitializationMode")
            inst.initialize()
            p.call("fmi3SetFloat64", vrs(p.real), c_size_t(1), f64(3.0), c_size_t(1))
            p.call("fmi3GetInt64", vrs(p.real), c_size_t(1), (fmi3Int64 * 1)(), c_size_t(1))
            p.call("fmi3EnterInitializationMode", fmi3Boolean(False), c_double(0), c_double(0),
                   fmi3Boolean(False), c_double(0))
            state = f.getFMUState()
            blob = f.serializeFMUState(state)
            again = f.deserializeFMUState(blob)
            out = fmi3FMUState()
            p.call("fmi3DeserializeFMUState", (ctypes.c_ubyte * 8)(), c_size_t(8), byref(out))
            if kind == "CS":
                for k in range(20):
                    f.doStep(k * 1e-3, 1e-3)
                p.call("fmi3DoStep", c_double(5.0), c_double(1e-3), fmi3Boolean(True), None, None, None, None)
                p.call("fmi3EnterEventMode")
                p.call("fmi3SetTime", c_double(1.0))
            else:
                x = (c_double * 8)()
                f.getContinuousStates(x, p.nx)
                f.getContinuousStateDerivatives(x, p.nx)
                f.setTime(1e-3)
                f.setContinuousStates(x, p.nx)
                f.completedIntegratorStep()
                f.enterEventMode()
                f.updateDiscreteStates()
                p.call("fmi3SetContinuousStates", x, c_size_t(p.nx))      # in event mode
                f.enterContinuousTimeMode()
                p.call("fmi3GetEventIndicators", x, c_size_t(p.nz + 1))
                p.call("fmi3DoStep", c_double(0), c_double(1e-3), fmi3Boolean(True), None, None, None, None)
            f.setFMUState(state)
            f.freeFMUState(state)
            f.freeFMUState(again)
            p.call("fmi3GetClock", vrs(0), c_size_t(1), (fmi3Boolean * 1)())
            f.terminate()
            p.call("fmi3Terminate")
            f.reset()
            inst.set({"ratio": -1.0})
            inst.start_initialization()
            p.call("fmi3ExitInitializationMode")                           # bad parameter
            f.reset()
            records += inst.log.records
    text = "\n".join(m for _, _, m in records)
    assert len(records) > 50 and "fmi3InstantiateCoSimulation" in text
    assert "fmi3InstantiateModelExchange" in text and "illegal call sequence" in text
    assert "fmi2" not in text and "GUID" not in text, [m for _, _, m in records if "fmi2" in m]
    for word in ("StepComplete", "StepFailed", "StepCanceled", "StepInProgress"):
        assert word not in text, word
    named = set(re.findall(r"\bfmi3[A-Z]\w+", text)) - {"fmi3OK", "fmi3Warning", "fmi3Discard",
                                                        "fmi3Error", "fmi3Fatal"}
    assert named and named <= functions, named - functions
    assert {c for _, c, _ in records} <= set(categories)
    import zipfile
    with zipfile.ZipFile(fmu3_paths[name]) as z:
        description = z.read("modelDescription.xml").decode()
    assert "fmi2" not in description
