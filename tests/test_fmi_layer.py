"""The contract of the shared FMI 2.0 layer (fmu/src/fmi2_layer.c with cosim_solver.c).

Two kinds of subject:

* the three FMUs of the ``fmu_dir`` fixture, driven through fmpy, and through fmpy's raw
  ctypes wrappers (``fmu.fmi2Xxx(component, ...)``) where a NULL pointer, a wrong count or
  an illegal value has to reach the FMU unchanged;
* ``LayerProbe``, a small model compiled here from the layer sources, for what the real FMUs
  cannot show: Boolean, tunable, calculated and constant variables, a model whose evaluation
  fails or whose derivatives become non-finite, and the integrator on polynomial and stiff
  problems with known solutions.

Every failing call must return fmi2Error (or fmi2Discard where the standard says so) and
log a line that names the problem; nothing may crash. Checks of our own message wording and
of our serialization layout run only on natively built FMUs (generationTool "WormGear ...").
"""
from __future__ import annotations

import math
import os
import random
import re
import shutil
import struct
import subprocess
import tempfile
from ctypes import POINTER, byref, c_char, c_double, c_int, c_size_t, c_uint, c_void_p
from dataclasses import dataclass
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.logging import addLoggerProxy
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE, fmi2DoStepStatus, fmi2EventInfo, fmi2FMUstate,
                       fmi2LastSuccessfulTime, fmi2PendingStatus, fmi2Terminated)

from fmu_helpers import built_by_us, log_errors

MODELS = ("SunPlanetWormGear", "WormDrive", "TorsenT1")
# an FMU from another tool (--fmu-dir) may crash on a probe: each test then runs alone
pytestmark = pytest.mark.isolated_for_foreign_fmus
OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3
ME, CS = 0, 1

# Inputs (and a parameter or two) under which every state of the model moves.
SCENARIO = {
    "SunPlanetWormGear": {"frictionModel": 3, "w_P": 100.0, "w_C": 5.0, "tau_S": -3.0,
                          "Q_flow": 10.0},
    "WormDrive": {"frictionModel": 3, "tau_worm": 2.0, "tau_sun": -1.0, "Q_flow": 5.0},
    "TorsenT1": {"frictionModel": 3, "tau_case": 200.0, "tau_left": -20.0,
                 "tau_right": -150.0, "Q_flow": 3.0},
}
STEP = 1e-3

# Layout of a serialized state (fmi2_layer.c): a 48-byte header, the instantiation token,
# then the instance values, which begin with mode, dirty, params_valid, reserved (4 x int32)
# and time, last_successful_time, h_hint, tolerance (4 x double), followed by ModelData.
SERIAL_HEADER = 48
VALUES_TIME = 16
VALUES_TOLERANCE = 40
VALUES_DATA = 48


# ------------------------------------------------------------------------------ helpers

class Log:
    """FMI callbacks whose logger records (status, category, message).

    fmpy's logger proxy (fmpy.logging.addLoggerProxy) formats variadic messages, but it keeps
    one target per process, so with several instances alive every message would land in the
    last registered logger. The WormGear layer never passes variadic arguments: it formats
    the text itself and only doubles '%', which is undone here.
    """

    def __init__(self, with_logger: bool = True, formatted: bool = False):
        self.records: list[tuple[int, str, str]] = []
        self.strict = True
        self.formatted = formatted      # True: messages pass a formatting proxy first
        self.callbacks = fmi2CallbackFunctions()
        if with_logger:
            self._logger = fmi2CallbackLoggerTYPE(self._log)
            self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)

    def _log(self, env, instance, status, category, message):
        text = message.decode()
        self.records.append((status, category.decode(),
                             text if self.formatted else text.replace("%%", "%")))

    def since(self, n: int) -> list[tuple[int, str, str]]:
        return self.records[n:]


@dataclass
class Model:
    name: str
    unzipdir: str
    md: object
    native: bool

    @property
    def guid(self) -> str:
        return self.md.guid

    @property
    def nx(self) -> int:
        return self.md.numberOfContinuousStates

    def var(self, name):
        return next(v for v in self.md.modelVariables if v.name == name)

    def vars(self, causality=None, type_=None, variability=None):
        return [v for v in self.md.modelVariables
                if (causality is None or v.causality == causality)
                and (type_ is None or v.type == type_)
                and (variability is None or v.variability == variability)]


class Inst:
    """One instance of a model (kind CS or ME) with a log of its messages."""

    def __init__(self, model: Model, kind: int = CS, logging: bool = False,
                 name: str = "inst", with_logger: bool = True):
        self.model = model
        self.kind = kind
        cls = FMU2Slave if kind == CS else FMU2Model
        self.fmu = cls(guid=model.guid, unzipDirectory=model.unzipdir,
                       modelIdentifier=model.md.coSimulation.modelIdentifier
                       if kind == CS else model.md.modelExchange.modelIdentifier,
                       instanceName=name)
        self.log = Log(with_logger, formatted=with_logger and not model.native)
        self.log.strict = model.native
        if self.log.formatted:  # another tool's FMU may log format strings with arguments
            addLoggerProxy(byref(self.log.callbacks))
        self.fmu.instantiate(callbacks=self.log.callbacks, loggingOn=logging)
        if not model.native and with_logger and self.fmu.component:
            log_errors(self.fmu, model.md)
        self.c = self.fmu.component
        self._freed = False

    def vr(self, name: str) -> int:
        return self.model.var(name).valueReference

    def set(self, values: dict) -> None:
        for name, value in values.items():
            v = self.model.var(name)
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                self.fmu.setInteger([v.valueReference], [int(value)])

    def get(self, name: str):
        v = self.model.var(name)
        if v.type == "Real":
            return self.fmu.getReal([v.valueReference])[0]
        if v.type == "Boolean":
            return self.fmu.getBoolean([v.valueReference])[0]
        return self.fmu.getInteger([v.valueReference])[0]

    def start(self, values: dict | None = None, t0: float = 0.0) -> "Inst":
        """Set start values, initialize, and for ME enter continuous-time mode."""
        if values:
            self.set(values)
        self.fmu.setupExperiment(startTime=t0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        if self.kind == ME:
            self.fmu.newDiscreteStates()
            self.fmu.enterContinuousTimeMode()
        return self

    def real_outputs(self) -> np.ndarray:
        vrs = [v.valueReference for v in self.model.vars("output", "Real")]
        return np.array(self.fmu.getReal(vrs))

    def free(self) -> None:
        if not self._freed:
            self._freed = True
            self.fmu.freeInstance()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.free()


def expect(log: Log, call, status: int = ERROR, match: str | None = None):
    """The call must fail with `status` and log (status >= discard) a line matching `match`.

    The wording is checked for natively built FMUs only (log.strict); any FMU must fail the
    call and say something."""
    n = len(log.records)
    with pytest.raises(FMICallException) as e:
        call()
    assert e.value.status == status, f"expected status {status}, got {e.value.status}"
    new = [r for r in log.since(n) if r[0] >= DISCARD]
    assert new, "a failing call must say why in the log"
    if match and log.strict:
        assert any(re.search(match, r[2]) for r in new), \
            f"no log line matches {match!r}: {new}"
    return new


def reals(*values):
    return (c_double * len(values))(*values)


def vrs(*values):
    return (c_uint * len(values))(*values)


def cs_trajectory(inst: Inst, t0: float, n: int, h: float = STEP) -> np.ndarray:
    rows = []
    for i in range(n):
        inst.fmu.doStep(t0 + i * h, h)
        rows.append(inst.real_outputs())
    return np.array(rows)


def me_trajectory(inst: Inst, t0: float, n: int, h: float = STEP) -> np.ndarray:
    """Fixed-step classical Runge-Kutta in the host, through the ME interface."""
    nx = inst.model.nx
    x = np.zeros(nx)
    dx = np.zeros(nx)
    px = x.ctypes.data_as(POINTER(c_double))
    pdx = dx.ctypes.data_as(POINTER(c_double))

    def f(t, state):
        x[:] = state
        inst.fmu.setTime(t)
        inst.fmu.setContinuousStates(px, nx)
        inst.fmu.getDerivatives(pdx, nx)
        return dx.copy()

    inst.fmu.getContinuousStates(px, nx)
    y = x.copy()
    rows = []
    for i in range(n):
        t = t0 + i * h
        k1 = f(t, y)
        k2 = f(t + h / 2, y + h / 2 * k1)
        k3 = f(t + h / 2, y + h / 2 * k2)
        k4 = f(t + h, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[:] = y
        inst.fmu.setTime(t + h)
        inst.fmu.setContinuousStates(px, nx)
        inst.fmu.completedIntegratorStep()
        rows.append(np.concatenate([y, inst.real_outputs()]))
    return np.array(rows)


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


# ----------------------------------------------------------------------------- fixtures

@pytest.fixture(scope="session")
def models(fmu_dir) -> dict[str, Model]:
    root = Path(tempfile.mkdtemp(prefix="fmi_layer_"))
    out = {}
    for name in MODELS:
        path = Path(fmu_dir) / f"{name}.fmu"
        md = read_model_description(str(path))
        out[name] = Model(name, extract(str(path), str(root / name)), md, built_by_us(md))
    yield out
    shutil.rmtree(root, ignore_errors=True)


@pytest.fixture(params=MODELS)
def model(request, models) -> Model:
    return models[request.param]


@pytest.fixture
def with_fmu_state(model) -> Model:
    """A model whose both interfaces declare FMU state with serialization (ours do)."""
    caps = (model.md.coSimulation, model.md.modelExchange)
    if not all(c.canGetAndSetFMUstate and c.canSerializeFMUstate for c in caps):
        pytest.skip("the FMU declares no (serializable) FMU state: the standard makes those "
                    "functions optional")
    return model


@pytest.fixture
def native(model) -> Model:
    if not model.native:
        pytest.skip("checks the WormGear layer's own wording and layout")
    return model


# ------------------------------------------------------------------- instantiation, basics

def test_version_and_types_platform(model):
    with Inst(model) as i:
        assert i.fmu.getVersion() == "2.0"
        assert i.fmu.getTypesPlatform() == "default"


def test_instantiate_rejects_bad_arguments(native):
    fmu = FMU2Slave(guid=native.guid, unzipDirectory=native.unzipdir,
                    modelIdentifier=native.name, instanceName="x")
    log = Log()
    cb = byref(log.callbacks)
    guid = native.guid.encode()
    assert fmu.fmi2Instantiate(b"x", CS, b"{00000000-0000-0000-0000-000000000000}", b"", cb,
                               0, 0) is None
    assert re.search("GUID .* does not match", log.records[-1][2])
    assert log.records[-1][0] == ERROR
    # a '%' in the text must reach the logger literally (see test_percent_signs_survive)
    assert fmu.fmi2Instantiate(b"x", CS, b"{%s%n%d}", b"", cb, 0, 0) is None
    assert "{%s%n%d}" in log.records[-1][2]
    assert fmu.fmi2Instantiate(b"x", 7, guid, b"", cb, 0, 0) is None
    assert "fmuType" in log.records[-1][2]
    assert fmu.fmi2Instantiate(None, CS, guid, b"", cb, 0, 0) is None
    assert fmu.fmi2Instantiate(b"", CS, guid, b"", cb, 0, 0) is None
    assert "instanceName" in log.records[-1][2]
    assert fmu.fmi2Instantiate(b"x", CS, None, b"", cb, 0, 0) is None
    assert fmu.fmi2Instantiate(b"x", CS, guid, b"", None, 0, 0) is None
    no_memory = fmi2CallbackFunctions()
    no_memory.logger = log.callbacks.logger
    assert fmu.fmi2Instantiate(b"x", CS, guid, b"", byref(no_memory), 0, 0) is None
    assert "allocateMemory" in log.records[-1][2]
    # NULL resource location and both interfaces are fine
    for kind in (ME, CS):
        c = fmu.fmi2Instantiate(b"x", kind, guid, None, cb, 0, 0)
        assert c is not None
        fmu.fmi2FreeInstance(c)
    fmu.freeLibrary()


_PROXIED_LOGS: list = []    # fmpy's proxy keeps a raw pointer to the logger: keep it alive


def test_percent_signs_survive_a_formatting_logger(native):
    """The logger treats its message as a printf format: a literal '%' must arrive doubled."""
    from fmpy.logging import addLoggerProxy
    log = Log(formatted=True)
    _PROXIED_LOGS.append(log)
    addLoggerProxy(byref(log.callbacks))     # the host formats, as FMI 2.0 allows
    fmu = FMU2Slave(guid=native.guid, unzipDirectory=native.unzipdir,
                    modelIdentifier=native.name, instanceName="x")
    assert fmu.fmi2Instantiate(b"x", CS, b"{50%% off}", b"", byref(log.callbacks), 0, 0) is None
    assert "'{50%% off}'" in log.records[-1][2]      # sent as '%%%%', formatted to '%%'
    fmu.freeLibrary()


def test_null_logger_is_allowed_and_silent(model):
    with Inst(model, with_logger=False) as i:
        with pytest.raises(FMICallException):
            i.fmu.doStep(0.0, STEP)           # illegal, and nobody to tell: no crash
        i.start(SCENARIO[model.name])
        cs_trajectory(i, 0.0, 3)
        with pytest.raises(FMICallException):
            i.fmu.setReal([i.vr("ratio")], [2.0])


def test_calls_with_a_null_instance_fail_cleanly(model):
    with Inst(model) as i:
        f = i.fmu
        for call in (lambda: f.fmi2DoStep(None, 0.0, STEP, 1),
                     lambda: f.fmi2GetReal(None, vrs(0), 1, reals(0.0)),
                     lambda: f.fmi2EnterInitializationMode(None),
                     lambda: f.fmi2Reset(None),
                     lambda: f.fmi2SetDebugLogging(None, 1, 0, None)):
            with pytest.raises(FMICallException) as e:
                call()
            assert e.value.status == ERROR
        f.fmi2FreeInstance(None)              # a no-op


# ------------------------------------------------------------------------ call sequences

def test_call_sequence_co_simulation(model):
    with Inst(model) as i:
        f, log = i.fmu, i.log
        illegal = "illegal call sequence"
        # instantiated
        expect(log, lambda: f.doStep(0.0, STEP), match=illegal + ".*Instantiated")
        expect(log, lambda: f.exitInitializationMode(), match=illegal)
        expect(log, lambda: f.getReal([0]), match=illegal)
        expect(log, lambda: f.terminate(), match=illegal)
        expect(log, lambda: f.getRealStatus(fmi2LastSuccessfulTime), match=illegal)
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        # initialization mode
        expect(log, lambda: f.enterInitializationMode(), match=illegal)
        expect(log, lambda: f.setupExperiment(startTime=0.0), match=illegal)
        expect(log, lambda: f.doStep(0.0, STEP), match=illegal + ".*InitializationMode")
        expect(log, lambda: f.terminate(), match=illegal)
        f.exitInitializationMode()
        # step complete
        expect(log, lambda: f.exitInitializationMode(), match=illegal + ".*StepComplete")
        expect(log, lambda: f.enterInitializationMode(), match=illegal)
        f.doStep(0.0, STEP)
        f.terminate()
        # terminated
        expect(log, lambda: f.doStep(STEP, STEP), match=illegal + ".*Terminated")
        expect(log, lambda: f.terminate(), match=illegal)
        expect(log, lambda: f.setReal([i.vr(model.vars("input", "Real")[0].name)], [1.0]),
               match=illegal)
        assert np.all(np.isfinite(i.real_outputs()))   # getters stay available
        f.reset()
        i.start(SCENARIO[model.name])
        cs_trajectory(i, 0.0, 2)


def test_call_sequence_model_exchange(model):
    nx = model.nx
    x = (c_double * nx)()
    with Inst(model, ME) as i:
        f, log = i.fmu, i.log
        illegal = "illegal call sequence"
        expect(log, lambda: f.setTime(0.0), match=illegal + ".*Instantiated")
        expect(log, lambda: f.getDerivatives(x, nx), match=illegal)
        expect(log, lambda: f.enterEventMode(), match=illegal)
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        expect(log, lambda: f.enterContinuousTimeMode(), match=illegal)
        expect(log, lambda: f.setContinuousStates(x, nx), match=illegal)
        f.getContinuousStates(x, nx)                # legal: the initial states
        f.exitInitializationMode()
        # event mode
        expect(log, lambda: f.setContinuousStates(x, nx), match=illegal + ".*EventMode")
        expect(log, lambda: f.completedIntegratorStep(), match=illegal)
        f.newDiscreteStates()
        f.enterContinuousTimeMode()
        # continuous-time mode
        expect(log, lambda: f.newDiscreteStates(), match=illegal + ".*ContinuousTimeMode")
        expect(log, lambda: f.enterContinuousTimeMode(), match=illegal)
        expect(log, lambda: f.exitInitializationMode(), match=illegal)
        int_param = model.vars("parameter", "Enumeration")[0]
        expect(log, lambda: f.setInteger([int_param.valueReference], [1]), match=illegal)
        f.enterEventMode()
        f.enterContinuousTimeMode()
        f.terminate()
        expect(log, lambda: f.setTime(1.0), match=illegal + ".*Terminated")
        f.getDerivatives(x, nx)                     # still legal after terminate


def test_interface_specific_functions(model):
    nx = model.nx
    x = (c_double * nx)()
    with Inst(model, CS) as cs, Inst(model, ME) as me:
        cs.start(SCENARIO[model.name])
        me.start(SCENARIO[model.name])
        # ME functions reached through the same library, on a CS instance
        me_api = FMU2Model(guid=model.guid, unzipDirectory=model.unzipdir,
                           modelIdentifier=model.md.modelExchange.modelIdentifier)
        for call in (lambda: me_api.fmi2GetDerivatives(cs.c, x, nx),
                     lambda: me_api.fmi2GetContinuousStates(cs.c, x, nx),
                     lambda: me_api.fmi2SetTime(cs.c, 0.0),
                     lambda: me_api.fmi2EnterEventMode(cs.c),
                     lambda: me_api.fmi2GetEventIndicators(cs.c, None, 0)):
            expect(cs.log, call, match="only available for Model Exchange")
        cs_api = FMU2Slave(guid=model.guid, unzipDirectory=model.unzipdir,
                           modelIdentifier=model.md.coSimulation.modelIdentifier)
        expect(me.log, lambda: cs_api.fmi2DoStep(me.c, 0.0, STEP, 1),
               match="only available for Co-Simulation")
        value = c_double()
        expect(me.log, lambda: cs_api.fmi2GetRealStatus(me.c, fmi2LastSuccessfulTime,
                                                        byref(value)),
               match="only available for Co-Simulation")
        me_api.freeLibrary()
        cs_api.freeLibrary()
        cs_trajectory(cs, 0.0, 2)     # both instances are unharmed
        me_trajectory(me, 0.0, 2)


def test_rejected_calls_change_nothing(model):
    """A run interleaved with rejected calls is bit-identical to a clean run."""
    start = SCENARIO[model.name]
    with Inst(model) as ref:
        ref.start(start)
        want = cs_trajectory(ref, 0.0, 40)
    with Inst(model) as i:
        i.start(start)
        rows = []
        u = model.vars("input", "Real")[0].valueReference
        for k in range(40):
            t = k * STEP
            for call in (lambda: i.fmu.doStep(t, 0.0),
                         lambda: i.fmu.doStep(t + 0.5, STEP),
                         lambda: i.fmu.setReal([i.vr("ratio")], [3.0]),
                         lambda: i.fmu.setReal([u, 10 ** 6], [123.0, 1.0]),
                         lambda: i.fmu.setReal([u], [math.nan]),
                         lambda: i.fmu.enterInitializationMode()):
                with pytest.raises(FMICallException):
                    call()
            i.fmu.doStep(t, STEP)
            rows.append(i.real_outputs())
        assert same_bits(np.array(rows), want)


def test_instances_are_independent(model):
    """Freeing one instance leaves another (same FMU, same process) intact."""
    start = SCENARIO[model.name]
    with Inst(model) as ref:
        ref.start(start)
        want = cs_trajectory(ref, 0.0, 30)
    a = Inst(model, name="a").start(start)
    b = Inst(model, name="b").start(start)
    m = Inst(model, ME, name="m").start(start)
    first = cs_trajectory(b, 0.0, 10)
    cs_trajectory(a, 0.0, 5)
    a.free()
    m.free()
    rest = cs_trajectory(b, 10 * STEP, 20)
    b.free()
    assert same_bits(np.vstack([first, rest]), want)


def test_concurrent_instances_match_sequential_runs(model):
    """No shared mutable state: instances stepped in parallel threads give the same bits."""
    from concurrent.futures import ThreadPoolExecutor
    start = SCENARIO[model.name]

    def run(k: int) -> np.ndarray:
        with Inst(model, name=f"t{k}") as i:
            i.start({**start, **{model.vars("input", "Real")[0].name: 1.0 + k}})
            return cs_trajectory(i, 0.0, 150)

    sequential = [run(k) for k in range(8)]
    with ThreadPoolExecutor(max_workers=8) as pool:
        parallel = list(pool.map(run, range(8)))
    assert all(same_bits(a, b) for a, b in zip(sequential, parallel))
    assert not same_bits(sequential[0], sequential[1])    # the runs do differ


# --------------------------------------------------------------------- argument checking

def test_null_arrays(model):
    nx = model.nx
    with Inst(model) as i:
        f, log, c = i.fmu, i.log, i.c
        i.start(SCENARIO[model.name])
        for call in (lambda: f.fmi2GetReal(c, None, 1, reals(0.0)),
                     lambda: f.fmi2GetReal(c, vrs(0), 1, None),
                     lambda: f.fmi2SetReal(c, vrs(0), 2, None),
                     lambda: f.fmi2GetInteger(c, None, 1, None),
                     lambda: f.fmi2SetInteger(c, None, 3, None),
                     lambda: f.fmi2GetBoolean(c, None, 1, None),
                     lambda: f.fmi2GetString(c, None, 1, None)):
            expect(log, call, match="must not be NULL")
        # with nvr = 0 the arrays are never touched
        for call in (lambda: f.fmi2GetReal(c, None, 0, None),
                     lambda: f.fmi2SetReal(c, None, 0, None),
                     lambda: f.fmi2GetInteger(c, None, 0, None),
                     lambda: f.fmi2SetBoolean(c, None, 0, None),
                     lambda: f.fmi2GetString(c, None, 0, None),
                     lambda: f.fmi2SetString(c, None, 0, None)):
            assert call() == OK
        expect(log, lambda: f.fmi2GetRealStatus(c, fmi2LastSuccessfulTime, None),
               match="must not be NULL")
        expect(log, lambda: f.fmi2GetBooleanStatus(c, fmi2Terminated, None),
               match="must not be NULL")
        expect(log, lambda: f.fmi2GetFMUstate(c, None), match="must not be NULL")
        expect(log, lambda: f.fmi2SetFMUstate(c, None), match="must not be NULL")
        expect(log, lambda: f.fmi2SerializedFMUstateSize(c, None, byref(c_size_t())),
               match="must not be NULL")
        state = f.getFMUstate()
        expect(log, lambda: f.fmi2SerializedFMUstateSize(c, state, None),
               match="must not be NULL")
        expect(log, lambda: f.fmi2SerializeFMUstate(c, state, None, 10 ** 4),
               match="must not be NULL")
        expect(log, lambda: f.fmi2DeSerializeFMUstate(c, None, 100, byref(fmi2FMUstate())),
               match="must not be NULL")
        assert f.fmi2FreeFMUstate(c, None) == OK
        f.freeFMUstate(state)
        f.freeFMUstate(state)        # the handle was reset to NULL: a no-op
    with Inst(model, ME) as m:
        m.start(SCENARIO[model.name])
        f, log, c = m.fmu, m.log, m.c
        for call in (lambda: f.fmi2GetDerivatives(c, None, nx),
                     lambda: f.fmi2GetContinuousStates(c, None, nx),
                     lambda: f.fmi2SetContinuousStates(c, None, nx),
                     lambda: f.fmi2GetNominalsOfContinuousStates(c, None, nx),
                     lambda: f.fmi2CompletedIntegratorStep(c, 1, None, None)):
            expect(log, call, match="must not be NULL")
        f.enterEventMode()
        expect(log, lambda: f.fmi2NewDiscreteStates(c, None), match="must not be NULL")


def test_value_references_out_of_range(model):
    n = len(model.md.modelVariables)
    enum = model.vars("parameter", "Enumeration")[0].valueReference
    with Inst(model) as i:
        i.start(SCENARIO[model.name])
        for vr in (n, n + 1, 2 ** 31, 2 ** 32 - 1):
            expect(i.log, lambda: i.fmu.getReal([vr]), match=f"value reference {vr} is out of range")
            expect(i.log, lambda: i.fmu.setReal([vr], [0.0]), match="out of range")
            expect(i.log, lambda: i.fmu.getInteger([enum, vr]), match="out of range")
            expect(i.log, lambda: i.fmu.setInteger([vr], [0]), match="out of range")
            expect(i.log, lambda: i.fmu.getBoolean([vr]), match="out of range")
            expect(i.log, lambda: i.fmu.getString([vr]), match="out of range")


def test_wrong_variable_type(model):
    real = model.vars("parameter", "Real")[0]
    enum = model.vars("parameter", "Enumeration")[0]
    integer = model.vars("parameter", "Integer")[0]
    with Inst(model) as i:
        i.start(SCENARIO[model.name])
        f, log = i.fmu, i.log
        expect(log, lambda: f.getReal([enum.valueReference]),
               match=f"'{enum.name}'.*Enumeration, not Real")
        expect(log, lambda: f.getReal([integer.valueReference]), match="Integer, not Real")
        expect(log, lambda: f.getInteger([real.valueReference]),
               match=f"'{real.name}'.*Real, not Integer")
        expect(log, lambda: f.getBoolean([real.valueReference]), match="Real, not Boolean")
        expect(log, lambda: f.getBoolean([enum.valueReference]), match="not Boolean")
        expect(log, lambda: f.getString([real.valueReference]), match="not String")
        f.reset()
        expect(log, lambda: f.setReal([enum.valueReference], [1.0]), match="not Real")
        expect(log, lambda: f.setInteger([real.valueReference], [1]), match="not Integer")
        expect(log, lambda: f.setBoolean([integer.valueReference], [True]), match="not Boolean")
        expect(log, lambda: f.setString([real.valueReference], ["1"]), match="not String")
        # integers and enumerations share fmi2Get/SetInteger
        f.setInteger([enum.valueReference, integer.valueReference],
                     [int(enum.start), int(integer.start)])


def test_count_mismatches(model):
    nx = model.nx
    with Inst(model, ME) as m:
        m.start(SCENARIO[model.name])
        f, log = m.fmu, m.log
        for n in (0, nx - 1, nx + 1, 10 ** 6):
            buf = (c_double * max(n, 1))()
            expect(log, lambda: f.getDerivatives(buf, n), match=f"nx = {n}, but the model has {nx}")
            expect(log, lambda: f.getContinuousStates(buf, n), match="nx")
            expect(log, lambda: f.setContinuousStates(buf, n), match="nx")
            expect(log, lambda: f.getNominalsOfContinuousStates(buf, n), match="nx")
        nz = model.md.numberOfEventIndicators
        z = (c_double * (nz + 2))()
        expect(log, lambda: f.getEventIndicators(z, nz + 1), match=f"ni = {nz + 1}, but the model has {nz}")
        assert f.getEventIndicators(z if nz else None, nz) == OK
        buf = (c_double * nx)()
        f.getNominalsOfContinuousStates(buf, nx)
        assert all(v > 0 for v in buf)


# ---------------------------------------------------------------- steps, values, variables

def test_step_size_and_communication_point(model):
    with Inst(model) as i:
        i.start(SCENARIO[model.name])
        f, log = i.fmu, i.log
        for h in (0.0, -STEP, -1e300, math.nan, math.inf, -math.inf):
            expect(log, lambda: f.doStep(0.0, h), match="step size h = .* must be finite and > 0")
        expect(log, lambda: f.doStep(0.5, STEP), match="differs from the time of the FMU")
        expect(log, lambda: f.doStep(-STEP, STEP), match="differs")
        expect(log, lambda: f.doStep(math.nan, STEP), match="differs")
        f.doStep(0.0, STEP)
        f.doStep(STEP, 1e-300)             # below the time's resolution: still a step
        assert f.getRealStatus(fmi2LastSuccessfulTime) == STEP
        expect(log, lambda: f.doStep(0.0, STEP), match="differs")   # no repeat of a step
        f.doStep(STEP + 1e-15, STEP)        # round-off in the host's clock is tolerated
        assert f.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(2 * STEP, abs=1e-14)


def test_non_finite_values_are_rejected(model):
    real_in = model.vars("input", "Real")
    param = model.var("ratio")
    with Inst(model) as i:
        f, log = i.fmu, i.log
        for bad in (math.nan, math.inf, -math.inf):
            expect(log, lambda: f.setReal([param.valueReference], [bad]),
                   match="'ratio' .*must be finite")
            for v in real_in:
                expect(log, lambda: f.setReal([v.valueReference], [bad]),
                       match=f"'{re.escape(v.name)}' .*must be finite")
        # a rejected set is atomic: the good value before the bad one is not applied
        u = real_in[0].valueReference
        expect(log, lambda: f.setReal([u, param.valueReference], [42.0, math.nan]))
        expect(log, lambda: f.setupExperiment(startTime=math.nan), match="startTime")
        expect(log, lambda: f.setupExperiment(startTime=1.0, stopTime=0.5), match="stopTime")
        i.start()
        assert i.get(real_in[0].name) == float(real_in[0].start)
        assert i.get("ratio") == float(param.start)
    with Inst(model, ME) as m:
        m.start(SCENARIO[model.name])
        nx = model.nx
        x = (c_double * nx)()
        m.fmu.getContinuousStates(x, nx)
        good = list(x)
        x[nx - 1] = math.nan
        expect(m.log, lambda: m.fmu.setContinuousStates(x, nx), match=rf"x\[{nx - 1}\] = nan")
        expect(m.log, lambda: m.fmu.setTime(math.inf), match="time = inf must be finite")
        m.fmu.getContinuousStates(x, nx)
        assert list(x) == good


def test_causality_and_variability_rules(model):
    fixed = model.vars("parameter", "Real", "fixed")[0]
    enum = model.vars("parameter", "Enumeration", "fixed")[0]
    u = model.vars("input", "Real")[0]
    output = model.vars("output", "Real")[0]
    state = model.md.derivatives[0].variable.derivative
    der = model.md.derivatives[0].variable
    with Inst(model) as i:
        f, log = i.fmu, i.log
        # inputs and parameters before and during initialization
        f.setReal([fixed.valueReference, u.valueReference], [float(fixed.start), 1.0])
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.setReal([fixed.valueReference, u.valueReference], [float(fixed.start), 2.0])
        f.setInteger([enum.valueReference], [int(enum.start)])
        f.exitInitializationMode()
        # after initialization only inputs
        f.setReal([u.valueReference], [3.0])
        assert i.get(u.name) == 3.0
        expect(log, lambda: f.setReal([fixed.valueReference], [1.0]),
               match=f"'{fixed.name}'.*cannot be set in state StepComplete: a fixed parameter")
        expect(log, lambda: f.setInteger([enum.valueReference], [1]), match="fixed parameter")
        for v in (output, state, der):
            expect(log, lambda: f.setReal([v.valueReference], [0.0]),
                   match=f"'{re.escape(v.name)}'.*cannot be set")
        assert i.get("ratio") == float(model.var("ratio").start)
    with Inst(model, ME) as m:
        f, log = m.fmu, m.log
        for v in (output, state, der):   # never, not even before initialization
            expect(log, lambda: f.setReal([v.valueReference], [0.0]), match="cannot be set")
        m.start()
        f.setReal([u.valueReference], [5.0])            # continuous-time mode: inputs yes
        expect(log, lambda: f.setReal([fixed.valueReference], [1.0]), match="fixed parameter")
        f.enterEventMode()
        f.setReal([u.valueReference], [6.0])
        expect(log, lambda: f.setReal([fixed.valueReference], [1.0]), match="fixed parameter")


def test_get_derivatives_on_co_simulation_is_an_error(model):
    nx = model.nx
    with Inst(model) as i:
        i.start(SCENARIO[model.name])
        api = FMU2Model(guid=model.guid, unzipDirectory=model.unzipdir,
                        modelIdentifier=model.md.modelExchange.modelIdentifier)
        dx = (c_double * nx)()
        expect(i.log, lambda: api.fmi2GetDerivatives(i.c, dx, nx), match="Model Exchange")
        api.freeLibrary()


def test_lazy_evaluation_follows_inputs(model):
    """Outputs follow a change of inputs (or states) at the next get, without a step."""
    start = SCENARIO[model.name]
    changed = {k: 3.0 * v + 1.0 for k, v in start.items() if model.var(k).causality == "input"}
    with Inst(model) as i:
        i.start(start)
        i.fmu.doStep(0.0, STEP)
        before = i.real_outputs()
        i.set(changed)
        after = i.real_outputs()
        assert not np.array_equal(before, after)
        # the same as an instance that had these inputs all along, evaluated afresh
        if model.md.coSimulation.canGetAndSetFMUstate:
            state = i.fmu.getFMUstate()
            i.fmu.setFMUstate(state)
            assert same_bits(i.real_outputs(), after)
            i.fmu.freeFMUstate(state)
    with Inst(model, ME) as m:
        m.start(start)
        nx = model.nx
        x = (c_double * nx)()
        dx = (c_double * nx)()
        m.fmu.getContinuousStates(x, nx)
        m.fmu.getDerivatives(dx, nx)
        der_vrs = [d.variable.valueReference for d in model.md.derivatives]
        assert m.fmu.getReal(der_vrs) == list(dx)
        m.set(changed)
        m.fmu.getDerivatives(dx, nx)
        assert m.fmu.getReal(der_vrs) == list(dx)


def test_bad_parameter_fails_initialization_then_reset_recovers(model):
    with Inst(model) as i:
        f, log = i.fmu, i.log
        i.set({"ratio": -1.0})
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        new = expect(log, lambda: f.exitInitializationMode(), match="ratio")
        assert all(r[1] == "logStatusError" for r in new)
        # the instance is in the error state now
        expect(log, lambda: f.doStep(0.0, STEP), match="illegal call sequence.*Error")
        expect(log, lambda: f.getReal([0]), match="ratio")   # never evaluated with it
        f.reset()
        i.start(SCENARIO[model.name])
        with Inst(model) as ref:
            ref.start(SCENARIO[model.name])
            assert same_bits(cs_trajectory(i, 0.0, 5), cs_trajectory(ref, 0.0, 5))


def test_reset_restores_start_values(model):
    start = SCENARIO[model.name]
    with Inst(model) as i, Inst(model) as ref:
        i.start(start)
        cs_trajectory(i, 0.0, 10)
        i.fmu.reset()
        expect(i.log, lambda: i.fmu.doStep(0.0, STEP), match="Instantiated")
        i.start(start)
        ref.start(start)
        assert same_bits(cs_trajectory(i, 0.0, 10), cs_trajectory(ref, 0.0, 10))


# ----------------------------------------------------------------- status and unsupported

def test_status_functions(model):
    with Inst(model) as i:
        f, log = i.fmu, i.log
        i.start(SCENARIO[model.name])
        cs_trajectory(i, 0.0, 7)
        assert f.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(7 * STEP, rel=1e-12)
        assert f.getBooleanStatus(fmi2Terminated) == 0
        expect(log, lambda: f.getStatus(fmi2DoStepStatus), status=DISCARD, match="DoStepStatus")
        expect(log, lambda: f.getStringStatus(fmi2PendingStatus), status=DISCARD)
        expect(log, lambda: f.getIntegerStatus(fmi2LastSuccessfulTime), status=DISCARD)
        expect(log, lambda: f.getRealStatus(fmi2Terminated), status=DISCARD)
        expect(log, lambda: f.getRealStatus(99), match="not an fmi2StatusKind")
        expect(log, lambda: f.cancelStep(), match="illegal call sequence")
        f.terminate()
        assert f.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(7 * STEP, rel=1e-12)


def test_unsupported_functions_are_errors(model):
    u = model.vars("input", "Real")[0].valueReference
    y = model.vars("output", "Real")[0].valueReference
    with Inst(model) as i:
        i.start(SCENARIO[model.name])
        expect(i.log, lambda: i.fmu.setRealInputDerivatives([u], [1], [0.5]),
               match="canInterpolateInputs")
        expect(i.log, lambda: i.fmu.getRealOutputDerivatives([y], [1]),
               match="maxOutputDerivativeOrder")
        # directional derivatives are provided (tests/test_jacobian.py), for states and
        # inputs as knowns and outputs and derivatives as unknowns only
        p = model.vars("parameter", "Real")[0].valueReference
        expect(i.log, lambda: i.fmu.getDirectionalDerivative([y], [p], [1.0]),
               match="cannot be a known")
        expect(i.log, lambda: i.fmu.getDirectionalDerivative([u], [u], [1.0]),
               match="cannot be an unknown")


# --------------------------------------------------------------------------- FMU state

def test_fmu_state_round_trips_co_simulation(with_fmu_state):
    model = with_fmu_state
    start = SCENARIO[model.name]
    with Inst(model) as i:
        i.start(start)
        cs_trajectory(i, 0.0, 25)
        t1 = 25 * STEP
        state = i.fmu.getFMUstate()
        first = cs_trajectory(i, t1, 50)
        i.fmu.setFMUstate(state)
        again = cs_trajectory(i, t1, 50)
        assert same_bits(first, again)
        # serialized, into a fresh instance: no pointer survives, the bits do
        blob = i.fmu.serializeFMUstate(state)
        i.fmu.freeFMUstate(state)
        with Inst(model) as other:
            restored = other.fmu.deSerializeFMUstate(blob)
            other.fmu.setFMUstate(restored)
            assert other.fmu.getRealStatus(fmi2LastSuccessfulTime) == t1
            assert same_bits(cs_trajectory(other, t1, 50), first)
            other.fmu.freeFMUstate(restored)


def test_fmu_state_round_trips_model_exchange(with_fmu_state):
    model = with_fmu_state
    start = SCENARIO[model.name]
    with Inst(model, ME) as m:
        m.start(start)
        me_trajectory(m, 0.0, 10)
        t1 = 10 * STEP
        state = m.fmu.getFMUstate()
        first = me_trajectory(m, t1, 30)
        m.fmu.setFMUstate(state)
        again = me_trajectory(m, t1, 30)
        assert same_bits(first, again)
        blob = m.fmu.serializeFMUstate(state)
        m.fmu.freeFMUstate(state)
        with Inst(model, ME) as other:
            restored = other.fmu.deSerializeFMUstate(blob)
            other.fmu.setFMUstate(restored)
            assert same_bits(me_trajectory(other, t1, 30), first)
            other.fmu.freeFMUstate(restored)


def test_fmu_state_restores_the_instance_state(with_fmu_state):
    model = with_fmu_state
    start = SCENARIO[model.name]
    with Inst(model) as i, Inst(model) as ref:
        i.set(start)
        early = i.fmu.getFMUstate()          # taken while instantiated
        i.start()
        cs_trajectory(i, 0.0, 5)
        i.fmu.terminate()
        i.fmu.setFMUstate(early)             # allowed after terminate, back to instantiated
        expect(i.log, lambda: i.fmu.doStep(5 * STEP, STEP), match="Instantiated")
        i.start()
        ref.start(start)
        assert same_bits(cs_trajectory(i, 0.0, 5), cs_trajectory(ref, 0.0, 5))
        # an existing state object is reused by fmi2GetFMUstate
        handle = fmi2FMUstate(early.value)
        i.fmu.fmi2GetFMUstate(i.c, byref(handle))
        assert handle.value == early.value
        i.fmu.setFMUstate(handle)
        assert same_bits(cs_trajectory(i, 5 * STEP, 5), cs_trajectory(ref, 5 * STEP, 5))
        i.fmu.freeFMUstate(early)


def test_fmu_state_of_another_interface_or_fmu_is_rejected(models, with_fmu_state):
    model = with_fmu_state
    start = SCENARIO[model.name]
    other_name = next(n for n in MODELS if n != model.name)
    with Inst(model) as cs, Inst(model, ME) as me, Inst(models[other_name]) as foreign:
        cs.start(start)
        me.start(start)
        foreign.start(SCENARIO[other_name])
        me_state = me.fmu.getFMUstate()
        expect(cs.log, lambda: cs.fmu.setFMUstate(me_state), match="Model Exchange instance")
        me_blob = me.fmu.serializeFMUstate(me_state)
        expect(cs.log, lambda: cs.fmu.deSerializeFMUstate(me_blob), match="Model Exchange")
        foreign_state = foreign.fmu.getFMUstate()
        expect(cs.log, lambda: cs.fmu.setFMUstate(foreign_state), match="another FMU")
        expect(cs.log, lambda: cs.fmu.serializeFMUstate(foreign_state), match="another FMU")
        expect(cs.log, lambda: cs.fmu.deSerializeFMUstate(
            foreign.fmu.serializeFMUstate(foreign_state)), match="another FMU")
        # a pointer that is no state at all: an FMU instance
        expect(cs.log, lambda: cs.fmu.setFMUstate(fmi2FMUstate(me.c)), match="not an FMU state")
        me.fmu.freeFMUstate(me_state)
        foreign.fmu.freeFMUstate(foreign_state)
        cs_trajectory(cs, 0.0, 3)


def _blob(model: Model) -> tuple[bytes, Inst]:
    i = Inst(model)
    i.start(SCENARIO[model.name])
    cs_trajectory(i, 0.0, 3)
    s = i.fmu.getFMUstate()
    blob = i.fmu.serializeFMUstate(s)
    i.fmu.freeFMUstate(s)
    return blob, i


def _patched(blob: bytes, offset: int, data: bytes) -> bytes:
    return blob[:offset] + data + blob[offset + len(data):]


def test_bad_serialized_buffers_are_errors(native):
    blob, i = _blob(native)
    token = len(native.guid)
    values = SERIAL_HEADER + token
    with i:
        size = c_size_t()
        s = i.fmu.getFMUstate()
        i.fmu.fmi2SerializedFMUstateSize(i.c, s, byref(size))
        assert size.value == len(blob) > values
        small = (c_char * (size.value - 1))()
        expect(i.log, lambda: i.fmu.fmi2SerializeFMUstate(i.c, s, small, size.value - 1),
               match="needs")
        i.fmu.freeFMUstate(s)
        cases = {
            "empty": (b"", "less than a state header"),
            "header only": (blob[:SERIAL_HEADER - 1], "less than a state header"),
            "truncated": (blob[:-1], "buffer holds"),
            "half": (blob[:len(blob) // 2], "buffer holds"),
            "extended": (blob + b"\0", "buffer holds"),
            "magic": (_patched(blob, 0, b"XX"), "not a serialized FMU state"),
            "version": (_patched(blob, 8, struct.pack("<I", 99)), "version 99"),
            "token": (_patched(blob, SERIAL_HEADER + 3, b"#"), "another FMU"),
            "size field": (_patched(blob, 16, struct.pack("<Q", 2 ** 40)), "header says"),
            "mode": (_patched(blob, values, struct.pack("<I", 0x7777)), "instance state"),
            "no mode": (_patched(blob, values, struct.pack("<I", 0)), "instance state"),
            "time": (_patched(blob, values + VALUES_TIME, struct.pack("<d", math.nan)),
                     "time is not finite"),
            "tolerance": (_patched(blob, values + VALUES_TOLERANCE, struct.pack("<d", -1.0)),
                          "tolerance is out of range"),
            "variable": (_patched(blob, values + VALUES_DATA, struct.pack("<d", math.inf)),
                         "non-finite variable value"),
            "garbage": (bytes(random.Random(1).randrange(256) for _ in range(len(blob))),
                        "not a serialized"),
        }
        for name, (data, why) in cases.items():
            expect(i.log, lambda: i.fmu.deSerializeFMUstate(data), match=why)
        # still healthy
        good = i.fmu.deSerializeFMUstate(blob)
        i.fmu.setFMUstate(good)
        i.fmu.freeFMUstate(good)
        cs_trajectory(i, 3 * STEP, 3)


def test_random_corruption_of_serialized_states_never_crashes(with_fmu_state):
    model = with_fmu_state
    """Mutated buffers are rejected or accepted; either way the FMU keeps its composure."""
    blob, i = _blob(model)
    rng = random.Random(20261213)
    accepted = 0
    with i:
        for _ in range(150):
            data = bytearray(blob)
            for _ in range(rng.randrange(1, 4)):
                data[rng.randrange(len(data))] = rng.randrange(256)
            try:
                s = i.fmu.deSerializeFMUstate(bytes(data))
            except FMICallException as e:
                assert e.status == ERROR
                continue
            accepted += 1
            i.fmu.setFMUstate(s)
            i.fmu.freeFMUstate(s)
            try:
                t = i.fmu.getRealStatus(fmi2LastSuccessfulTime)
                i.fmu.doStep(t, STEP)
                i.real_outputs()
            except FMICallException as e:
                assert e.status in (DISCARD, ERROR)
        good = i.fmu.deSerializeFMUstate(blob)
        i.fmu.setFMUstate(good)
        i.fmu.freeFMUstate(good)
        cs_trajectory(i, 3 * STEP, 2)
    assert accepted > 0       # some mutations hit harmless bytes: the happy path ran too


# ----------------------------------------------------------------------------- logging

def test_logging_categories(native):
    model = native
    declared = {c.name for c in model.md.logCategories}
    assert declared == {"logEvents", "logStatusWarning", "logStatusDiscard",
                        "logStatusError", "logStatusFatal", "logFmiCalls", "logStatistics",
                        "logAll"}
    with Inst(model) as quiet:
        quiet.start(SCENARIO[model.name])
        cs_trajectory(quiet, 0.0, 3)
        assert quiet.log.records == []                 # silent unless asked
        expect(quiet.log, lambda: quiet.fmu.doStep(0.0, STEP))     # errors: always
        assert quiet.log.records[-1][:2] == (ERROR, "logStatusError")
        expect(quiet.log, lambda: quiet.fmu.setDebugLogging(True, ["logEvents", "logNoise"]),
               match="unknown log category 'logNoise'")
        quiet.fmu.setDebugLogging(True, ["logFmiCalls"])
        n = len(quiet.log.records)
        quiet.fmu.doStep(3 * STEP, STEP)
        assert any("fmi2DoStep" in r[2] and r[1] == "logFmiCalls" for r in quiet.log.since(n))
        quiet.fmu.setDebugLogging(False, [])
        n = len(quiet.log.records)
        quiet.fmu.doStep(4 * STEP, STEP)
        assert quiet.log.since(n) == []
    with Inst(model, logging=True) as loud:
        loud.start(SCENARIO[model.name])
        cs_trajectory(loud, 0.0, 2)
        loud.fmu.terminate()
        cats = {r[1] for r in loud.log.records}
        assert "logEvents" in cats and cats <= declared
        assert all(r[0] == OK for r in loud.log.records)
        # loggingOn alone: events, not a trace of every call (a host asks for logFmiCalls)
        assert "logFmiCalls" not in cats and "logStatistics" not in cats
        assert len(loud.log.records) < 20
    with Inst(model) as some:
        some.fmu.setDebugLogging(True, ["logEvents"])
        some.start(SCENARIO[model.name])
        cs_trajectory(some, 0.0, 2)
        assert some.log.records and {r[1] for r in some.log.records} == {"logEvents"}


def test_simulate_fmu_in_both_interfaces(model, fmu_dir):
    path = str(Path(fmu_dir) / f"{model.name}.fmu")
    start = SCENARIO[model.name]
    for fmi_type in ("CoSimulation", "ModelExchange"):
        r = fmpy.simulate_fmu(path, fmi_type=fmi_type, start_values=start, stop_time=0.05,
                              output_interval=0.01, debug_logging=True,
                              logger=lambda *a: None)
        assert len(r) >= 5
        assert np.all(np.isfinite(r[r.dtype.names[1]]))


# ==================================================================== the layer probe
#
# A model written for the layer only, compiled from the layer sources of this checkout.

PROBE_GUID = "{0f1e2d3c-4b5a-4968-8776-a5b4c3d2e1f0}"

PROBE_DATA_H = r"""
#ifndef PROBE_MODEL_DATA_H
#define PROBE_MODEL_DATA_H
#define MODEL_IDENTIFIER_STRING "LayerProbe"
#define INSTANTIATION_TOKEN "%GUID%"
#define NX 4
#define NZ 0
#define NZ_DECLARED 0
#define N_REAL_INPUTS 1
#define N_VARIABLES 19
typedef struct {
    double u; double k; int mode; double limit; int flag; int count; double c2;
    double x[4]; double y; double der_x[4]; double pi; int n_eval; int fixedSteps;
} ModelData;
#endif
""".replace("%GUID%", PROBE_GUID)

PROBE_DATA_C = r"""
#include <string.h>
#include "model.h"
#define AT(f) offsetof(ModelData, f)
const VariableInfo MODEL_VARIABLES[N_VARIABLES] = {
    {"u", 0, VT_REAL, CA_INPUT, VA_CONTINUOUS, AT(u), 0, 0},
    {"k", 1, VT_REAL, CA_PARAMETER, VA_FIXED, AT(k), 0, 0},
    {"mode", 2, VT_ENUMERATION, CA_PARAMETER, VA_FIXED, AT(mode), 0, 0},
    {"limit", 3, VT_REAL, CA_PARAMETER, VA_TUNABLE, AT(limit), 0, 0},
    {"flag", 4, VT_BOOLEAN, CA_PARAMETER, VA_FIXED, AT(flag), 0, 0},
    {"count", 5, VT_INTEGER, CA_PARAMETER, VA_FIXED, AT(count), 0, 0},
    {"c2", 6, VT_REAL, CA_CALCULATED_PARAMETER, VA_FIXED, AT(c2), 0, 0},
    {"x[1]", 7, VT_REAL, CA_OUTPUT, VA_CONTINUOUS, AT(x[0]), 1, 0},
    {"x[2]", 8, VT_REAL, CA_OUTPUT, VA_CONTINUOUS, AT(x[1]), 1, 0},
    {"x[3]", 9, VT_REAL, CA_OUTPUT, VA_CONTINUOUS, AT(x[2]), 1, 0},
    {"x[4]", 10, VT_REAL, CA_OUTPUT, VA_CONTINUOUS, AT(x[3]), 1, 0},
    {"y", 11, VT_REAL, CA_OUTPUT, VA_CONTINUOUS, AT(y), 0, 0},
    {"der(x[1])", 12, VT_REAL, CA_LOCAL, VA_CONTINUOUS, AT(der_x[0]), 0, 1},
    {"der(x[2])", 13, VT_REAL, CA_LOCAL, VA_CONTINUOUS, AT(der_x[1]), 0, 1},
    {"der(x[3])", 14, VT_REAL, CA_LOCAL, VA_CONTINUOUS, AT(der_x[2]), 0, 1},
    {"der(x[4])", 15, VT_REAL, CA_LOCAL, VA_CONTINUOUS, AT(der_x[3]), 0, 1},
    {"pi", 16, VT_REAL, CA_OUTPUT, VA_CONSTANT, AT(pi), 0, 0},
    {"n_eval", 17, VT_INTEGER, CA_OUTPUT, VA_DISCRETE, AT(n_eval), 0, 0},
    {"fixedSteps", 18, VT_INTEGER, CA_PARAMETER, VA_FIXED, AT(fixedSteps), 0, 0},
};
const size_t MODEL_REAL_INPUTS[N_REAL_INPUTS] = { AT(u) };
void model_set_start_values(ModelData *m)
{
    memset(m, 0, sizeof(*m));
    m->u = 1.0; m->k = 1.0; m->mode = 1; m->limit = 1.0; m->pi = 3.141592653589793;
}
void model_get_states(const ModelData *m, double x[]) { memcpy(x, m->x, sizeof(m->x)); }
void model_set_states(ModelData *m, const double x[]) { memcpy(m->x, x, sizeof(m->x)); }
void model_get_nominals(const ModelData *m, double n[]) { int i; (void)m; for (i = 0; i < 4; i++) n[i] = 1.0; }
void model_get_derivatives(const ModelData *m, double dx[]) { memcpy(dx, m->der_x, sizeof(m->der_x)); }
"""

# mode 1: a chain x1' = u, x2' = x1, x3' = x2, x4' = x3 (x4 = u t^4/24, a quartic);
# mode 2: x_i' = -k (x_i - u) (stiff for large k); mode 3: evaluation fails beyond
# x1 > limit; mode 4: the derivatives turn NaN beyond x1 > limit; mode 5: x1, x2 an
# oscillator of angular frequency k (every method needs steps of about 1/k).
PROBE_MODEL_C = r"""
#include <math.h>
int model_validate(ModelEnv *env, const ModelData *m)
{
    int bad = 0;
    if (!(m->k > 0.0)) { model_error(env, "Parameter k = %g is out of range: it must be > 0.", m->k); bad++; }
    if (m->mode < 1 || m->mode > 5) { model_error(env, "Parameter mode = %d is out of range: it must be 1..5.", m->mode); bad++; }
    if (!(m->limit > 0.0)) { model_error(env, "Parameter limit = %g is out of range: it must be > 0.", m->limit); bad++; }
    if (m->count < 0 || m->count > 10) { model_error(env, "Parameter count = %d is out of range: it must be 0..10 (100%% safe).", m->count); bad++; }
    return bad;
}
int model_initialize(ModelEnv *env, ModelData *m)
{
    int i;
    (void)env;
    for (i = 0; i < 4; i++) m->x[i] = 0.0;
    if (m->mode == 5) m->x[0] = 1.0;   /* the oscillator starts displaced */
    m->c2 = 2.0 * m->k;
    return 0;
}
int model_evaluate(ModelEnv *env, ModelData *m)
{
    int i;
    m->n_eval++;
    if (m->mode == 3 && m->x[0] > m->limit) {
        model_error(env, "x1 = %.17g exceeds the limit %g.", m->x[0], m->limit);
        return 1;
    }
    if (m->mode == 2) {
        for (i = 0; i < 4; i++) m->der_x[i] = -m->k * (m->x[i] - m->u);
    } else if (m->mode == 5) {
        m->der_x[0] = m->k * m->x[1];
        m->der_x[1] = -m->k * m->x[0];
        m->der_x[2] = 0.0;
        m->der_x[3] = 0.0;
    } else {
        m->der_x[0] = m->u;
        for (i = 1; i < 4; i++) m->der_x[i] = m->x[i - 1];
    }
    if (m->mode == 4 && m->x[0] > m->limit) m->der_x[0] = NAN;
    m->y = m->x[3] + (m->flag ? 1.0 : 0.0) + m->count;
    return 0;
}
int model_derivatives_state_free(const ModelData *m)
{
    (void)m;  /* every mode feeds the states back: the adaptive path is under test */
    return 0;
}
void model_event_indicators(const ModelData *m, double z[]) { (void)m, (void)z; }
int model_event_update(ModelEnv *env, ModelData *m) { (void)env, (void)m; return 0; }
int model_begin_step(ModelData *m) { (void)m; return 0; }
int model_evaluate_trial(ModelEnv *env, ModelData *m) { return model_evaluate(env, m); }
int model_tangent(ModelEnv *env, const ModelData *m, ModelData *dm)
{
    int i;
    (void)env;
    if (m->mode == 2) {
        for (i = 0; i < 4; i++) dm->der_x[i] = -m->k * (dm->x[i] - dm->u);
    } else if (m->mode == 5) {
        dm->der_x[0] = m->k * dm->x[1];
        dm->der_x[1] = -m->k * dm->x[0];
    } else {
        dm->der_x[0] = dm->u;
        for (i = 1; i < 4; i++) dm->der_x[i] = dm->x[i - 1];
    }
    dm->y = dm->x[3];
    return 0;
}
"""

PROBE_ALL_C = '#include "model_data.c"\n#include "model.c"\n' \
              '#include "cosim_solver.c"\n#include "fmi2_layer.c"\n'

PROBE_VR = {"u": 0, "k": 1, "mode": 2, "limit": 3, "flag": 4, "count": 5, "c2": 6,
            "x": [7, 8, 9, 10], "y": 11, "der": [12, 13, 14, 15], "pi": 16, "n_eval": 17,
            "fixedSteps": 18}


@pytest.fixture(scope="session")
def probe_dir():
    """Compile LayerProbe from the layer sources of this checkout (the FMU build's flags)."""
    repo = Path(__file__).resolve().parents[1]
    cc = os.environ.get("CC", "cc")
    if shutil.which(cc) is None:
        pytest.skip(f"no C compiler ({cc})")
    root = Path(tempfile.mkdtemp(prefix="layer_probe_"))
    src = root / "sources"
    src.mkdir()
    (src / "model_data.h").write_text(PROBE_DATA_H)
    (src / "model_data.c").write_text(PROBE_DATA_C)
    (src / "model.c").write_text(PROBE_MODEL_C)
    (src / "all.c").write_text(PROBE_ALL_C)
    binary = root / "binaries" / fmpy.platform / ("LayerProbe" + fmpy.sharedLibraryExtension)
    binary.parent.mkdir(parents=True)
    # under a sanitizer run (ASan preloaded into Python) the probe is instrumented too
    sanitize = "libasan" in os.environ.get("LD_PRELOAD", "")
    flags = ["-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all"] \
        if sanitize else ["-O2"]
    cmd = [cc, "-std=c99", "-shared", "-fPIC", "-fvisibility=hidden", *flags, "-Wall",
           "-Wextra", "-Wpedantic", "-Werror", "-I", str(src),
           "-I", str(repo / "fmu" / "src"), "-I", str(repo / "fmu" / "include"),
           "-I", str(Path(fmpy.__file__).parent / "c-code"),
           str(src / "all.c"), "-o", str(binary), "-lm"]
    result = subprocess.run(cmd, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    yield str(root)
    shutil.rmtree(root, ignore_errors=True)


class Probe(Inst):
    def __init__(self, probe_dir: str, kind: int = CS, logging: bool = False):
        self.kind = kind
        cls = FMU2Slave if kind == CS else FMU2Model
        self.fmu = cls(guid=PROBE_GUID, unzipDirectory=probe_dir, modelIdentifier="LayerProbe",
                       instanceName="probe")
        self.log = Log()
        self.fmu.instantiate(callbacks=self.log.callbacks, loggingOn=logging)
        self.c = self.fmu.component
        self._freed = False

    def x(self) -> list[float]:
        return self.fmu.getReal(PROBE_VR["x"])

    def init(self, reals_: dict | None = None, ints: dict | None = None) -> "Probe":
        for name, v in (reals_ or {}).items():
            self.fmu.setReal([PROBE_VR[name]], [v])
        for name, v in (ints or {}).items():
            self.fmu.setInteger([PROBE_VR[name]], [v])
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        if self.kind == ME:
            self.fmu.enterContinuousTimeMode()
        return self

    def steps_of_last_do_step(self) -> tuple[int, int]:
        for r in reversed(self.log.records):
            m = re.search(r"in (\d+) steps \((\d+) rejected\)", r[2])
            if m:
                return int(m.group(1)), int(m.group(2))
        raise AssertionError("no step report in the log")


def test_probe_quartic_is_exact_in_one_step(probe_dir):
    u, h = 3.0, 2.0
    want = [u * h, u * h ** 2 / 2, u * h ** 3 / 6, u * h ** 4 / 24]
    with Probe(probe_dir) as p:
        p.init({"u": u})
        p.fmu.setDebugLogging(True, ["logAll"])
        p.fmu.doStep(0.0, h)
        assert p.steps_of_last_do_step() == (1, 0)    # the whole interval, accepted
        np.testing.assert_allclose(p.x(), want, rtol=2e-15, atol=0)   # round-off only
        # and over many communication steps (each again one internal step)
        for k in range(20):
            p.fmu.doStep(h + k * 0.1, 0.1)
            assert p.steps_of_last_do_step() == (1, 0)
        t = h + 2.0
        np.testing.assert_allclose(p.x(), [u * t, u * t ** 2 / 2, u * t ** 3 / 6,
                                           u * t ** 4 / 24], rtol=1e-14)


def test_probe_stiff_decay_is_stable_and_accurate(probe_dir):
    k = 1.0e4
    with Probe(probe_dir) as p:
        p.init({"u": 1.0, "k": k}, {"mode": 2})
        p.fmu.setDebugLogging(True, ["logAll"])
        p.fmu.doStep(0.0, 2e-4)             # k t = 2: the transient, to the tolerance
        np.testing.assert_allclose(p.x(), [1 - math.exp(-2.0)] * 4, rtol=1e-9)
        p.fmu.doStep(2e-4, 1.0)             # one long step: k h = 10^4
        accepted, rejected = p.steps_of_last_do_step()
        assert accepted > 100               # the step was shrunk to stay stable...
        np.testing.assert_allclose(p.x(), [1.0] * 4, rtol=1e-9)    # ...and it stayed


def test_probe_model_failure_in_a_step_is_an_error(probe_dir):
    with Probe(probe_dir) as p:
        p.init({"u": 1.0, "limit": 1.0}, {"mode": 3})
        p.fmu.doStep(0.0, 0.5)
        new = expect(p.log, lambda: p.fmu.doStep(0.5, 1.0),
                     match="could not be evaluated in the step from t = 0.5 to 1.5")
        assert any("exceeds the limit" in r[2] for r in new)      # the model's own words
        x1 = p.x()[0]                                # the last good point, just short of 1
        assert 1.0 - 1e-9 < x1 <= 1.0
        expect(p.log, lambda: p.fmu.doStep(1.0, 0.1), match="illegal call sequence.*Error")
        p.fmu.reset()
        p.init({"u": 1.0, "limit": 5.0}, {"mode": 3})
        p.fmu.doStep(0.0, 1.5)


def test_probe_trial_stage_failures_that_a_smaller_step_cures_stay_silent(probe_dir):
    with Probe(probe_dir) as p:
        p.init({"u": 1.0, "limit": 1.0}, {"mode": 3})
        n = len(p.log.records)
        p.fmu.doStep(0.0, 0.999)       # the first trial overshoots x1 > limit
        assert p.log.since(n) == []
        assert p.x()[0] == pytest.approx(0.999, rel=1e-14)


def test_probe_non_finite_derivatives_discard_the_step(probe_dir):
    with Probe(probe_dir) as p:
        p.init({"u": 1.0, "limit": 1.0}, {"mode": 4})
        before = p.fmu.getFMUstate()
        new = expect(p.log, lambda: p.fmu.doStep(0.0, 2.0), status=DISCARD,
                     match="step size fell to")
        assert new[-1][1] == "logStatusDiscard"      # logged although logging is off
        t = p.fmu.getRealStatus(fmi2LastSuccessfulTime)
        assert 1.0 - 1e-9 < t <= 1.0 + 1e-9
        assert p.fmu.getBooleanStatus(fmi2Terminated) == 0
        assert p.x()[0] == pytest.approx(t, rel=1e-12)   # partial progress, consistent
        expect(p.log, lambda: p.fmu.doStep(t, 0.1), match="illegal call sequence.*StepFailed")
        # the host rolls back and retries with a shorter step
        p.fmu.setFMUstate(before)
        p.fmu.doStep(0.0, 0.5)
        p.fmu.freeFMUstate(before)
        p.fmu.terminate()


def test_probe_runaway_step_count_is_discarded(probe_dir):
    """A motion far too fast for the step (an oscillator of 1e11 rad/s): bounded work,
    then fmi2Discard."""
    with Probe(probe_dir) as p:
        p.init({"u": 1.0, "k": 1e11}, {"mode": 5})
        expect(p.log, lambda: p.fmu.doStep(0.0, 1.0), status=DISCARD,
               match=r"1000000 internal steps did not reach t = 1")
        t = p.fmu.getRealStatus(fmi2LastSuccessfulTime)
        assert 0.0 <= t < 1.0


def test_probe_stiff_step_is_taken_by_the_implicit_method(probe_dir):
    """x' = -k (x - u) with k = 1e11: the explicit method detects stiffness and hands over
    to SDIRK4, which reaches t = 1 in a bounded number of evaluations, on the exact
    equilibrium."""
    with Probe(probe_dir) as p:
        p.init({"u": 1.0, "k": 1e11}, {"mode": 2})
        before = p.fmu.getInteger([PROBE_VR["n_eval"]])[0]
        p.fmu.doStep(0.0, 1.0)           # fmpy raises unless fmi2OK
        assert p.x() == pytest.approx([1.0] * 4, rel=1e-12)
        assert p.fmu.getInteger([PROBE_VR["n_eval"]])[0] - before < 5000


def test_probe_booleans_integers_and_messages(probe_dir):
    with Probe(probe_dir) as p:
        p.fmu.setBoolean([PROBE_VR["flag"]], [True])
        p.fmu.fmi2SetBoolean(p.c, vrs(PROBE_VR["flag"]), 1, (c_int * 1)(7))   # any non-zero
        p.fmu.setInteger([PROBE_VR["count"]], [2])
        p.init()
        assert p.fmu.getBoolean([PROBE_VR["flag"]]) == [1]
        assert p.fmu.getReal([PROBE_VR["y"]]) == [3.0]              # x4 + 1 + 2
        expect(p.log, lambda: p.fmu.getInteger([PROBE_VR["flag"]]), match="Boolean, not Integer")
        expect(p.log, lambda: p.fmu.getBoolean([PROBE_VR["count"]]), match="Integer, not Boolean")
    with Probe(probe_dir) as p:
        p.fmu.setInteger([PROBE_VR["count"]], [11])
        p.fmu.setupExperiment(startTime=0.0)
        p.fmu.enterInitializationMode()
        new = expect(p.log, lambda: p.fmu.exitInitializationMode(),
                     match=r"count = 11 is out of range: it must be 0\.\.10 \(100% safe\)")
        assert new[0][1] == "logStatusError"


def test_probe_variability_rules(probe_dir):
    vr = PROBE_VR
    with Probe(probe_dir) as p:
        for name, why in (("c2", "calculated parameter"), ("pi", "constant"),
                          ("y", "output"), ("x", "a state"), ("der", "state derivative")):
            ref = vr[name][0] if isinstance(vr[name], list) else vr[name]
            expect(p.log, lambda: p.fmu.setReal([ref], [1.0]), match=why)
        p.init()
        assert p.fmu.getReal([vr["c2"], vr["pi"]]) == [2.0, 3.141592653589793]
        p.fmu.setReal([vr["limit"]], [2.0])         # tunable: between steps, yes
        expect(p.log, lambda: p.fmu.setReal([vr["k"]], [2.0]), match="fixed parameter")
        p.fmu.doStep(0.0, 0.1)
        # a tunable parameter is validated before the next evaluation
        p.fmu.setReal([vr["limit"]], [-1.0])
        new = expect(p.log, lambda: p.fmu.doStep(0.1, 0.1), match="limit = -1 is out of range")
        assert any("invalid parameter values" in r[2] for r in new)
    with Probe(probe_dir, ME) as m:
        m.init()
        expect(m.log, lambda: m.fmu.setReal([vr["limit"]], [2.0]), match="tunable")  # CT mode
        m.fmu.enterEventMode()
        m.fmu.setReal([vr["limit"]], [2.0])          # event mode: yes


def test_probe_lazy_evaluation_counts(probe_dir):
    vr = PROBE_VR
    with Probe(probe_dir) as p:
        p.init()
        n0 = p.fmu.getInteger([vr["n_eval"]])[0]
        p.fmu.getReal([vr["y"]] + vr["x"])
        assert p.fmu.getInteger([vr["n_eval"]])[0] == n0      # nothing changed: no evaluation
        p.fmu.setReal([vr["u"]], [2.0])
        p.fmu.setReal([vr["u"]], [4.0])
        assert p.fmu.getReal(vr["der"][:1]) == [4.0]            # follows the input...
        assert p.fmu.getInteger([vr["n_eval"]])[0] == n0 + 1   # ...with one evaluation
        p.fmu.doStep(0.0, 0.5)
        n1 = p.fmu.getInteger([vr["n_eval"]])[0]
        p.fmu.getReal(vr["x"] + [vr["y"]])
        assert p.fmu.getInteger([vr["n_eval"]])[0] == n1       # the step left it evaluated


def test_probe_deserialized_parameters_are_validated_before_use(probe_dir):
    with Probe(probe_dir) as p:
        p.init()
        p.fmu.doStep(0.0, 0.1)
        s = p.fmu.getFMUstate()
        blob = p.fmu.serializeFMUstate(s)
        p.fmu.freeFMUstate(s)
        k_at = SERIAL_HEADER + len(PROBE_GUID) + VALUES_DATA + 8     # ModelData.k
        assert struct.unpack_from("<d", blob, k_at)[0] == 1.0
        bad = p.fmu.deSerializeFMUstate(_patched(blob, k_at, struct.pack("<d", -1.0)))
        p.fmu.setFMUstate(bad)
        p.fmu.freeFMUstate(bad)
        expect(p.log, lambda: p.fmu.doStep(0.1, 0.1), match="k = -1 is out of range")
