"""Driving the FMUs step by step through fmpy, with the FMU's log captured."""
from __future__ import annotations

import functools
import shutil
import tempfile
from ctypes import byref, c_double

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.logging import addLoggerProxy
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.fmi3 import FMU3Model, FMU3Slave


class LogCapture:
    """FMI callbacks whose logger keeps (status, category, message) of every call.

    No printf proxy for our FMUs: our FMI layer formats its messages itself (and fmpy's
    proxy keeps one target per process, which would mix up the logs of coexisting
    instances). FMUs of other tools get the proxy (format_arguments)."""

    def __init__(self, format_arguments: bool = False):
        self.records = []
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        if format_arguments:  # another tool's FMU may log a format string with arguments
            addLoggerProxy(byref(self.callbacks))

    def _log(self, env, instance, status, category, message):
        self.records.append((status, category.decode(), message.decode()))

    def log3(self, env, status, category, message):
        """The FMI 3.0 logger: no instance name, the message already formatted."""
        self.records.append((status, category.decode(), message.decode()))

    @property
    def text(self) -> str:
        return "\n".join(r[2] for r in self.records)


def log_errors(fmu, md) -> None:
    """Another tool's FMU may pass its errors to the logger only in categories switched on
    (OpenModelica's do): switch on those named for errors."""
    errors = [c.name for c in md.logCategories
              if "error" in c.name.lower() or "fatal" in c.name.lower()]
    fmu.setDebugLogging(True, errors)


class Instance:
    """One instantiated FMU (CS or ME, FMI 2.0 or 3.0), with start values set by name. For
    FMI 3.0 the same names map Real to Float64, Integer to Int32, enumerations to Int64."""

    _unzipped: dict = {}

    def __init__(self, fmu_path: str, kind: str = "CS", start_values: dict | None = None,
                 logging_on: bool = False, instance_name: str = "instance",
                 log: LogCapture | None = None):
        if fmu_path not in Instance._unzipped:
            Instance._unzipped[fmu_path] = (extract(fmu_path, tempfile.mkdtemp()),
                                            read_model_description(fmu_path))
        unzipdir, md = Instance._unzipped[fmu_path]
        self.md = md
        self.fmi3 = md.fmiVersion.startswith("3")
        self.variables = {v.name: v for v in md.modelVariables}
        if self.fmi3:
            cls = FMU3Slave if kind == "CS" else FMU3Model
        else:
            cls = FMU2Slave if kind == "CS" else FMU2Model
        ident = (md.coSimulation if kind == "CS" else md.modelExchange).modelIdentifier
        self.fmu = cls(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=ident,
                       instanceName=instance_name)
        native = built_by_us(md)
        self.log = log or LogCapture(format_arguments=not native)
        if self.fmi3:
            self.fmu.instantiate(loggingOn=logging_on, logMessage=self.log.log3)
        else:
            self.fmu.instantiate(callbacks=self.log.callbacks, loggingOn=logging_on)
            if not native:
                log_errors(self.fmu, md)
        self.kind = kind
        if start_values:
            self.set(start_values)

    def vr(self, name: str) -> int:
        return self.variables[name].valueReference

    def set(self, values: dict) -> None:
        for name, value in values.items():
            v = self.variables[name]
            vr = [v.valueReference]
            if v.type in ("Real", "Float64"):
                (self.fmu.setFloat64 if self.fmi3 else self.fmu.setReal)(vr, [float(value)])
            elif v.type == "Enumeration" and self.fmi3:
                self.fmu.setInt64(vr, [int(value)])
            elif v.type in ("Integer", "Int32", "Enumeration"):
                (self.fmu.setInt32 if self.fmi3 else self.fmu.setInteger)(vr, [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            else:
                raise TypeError(name)

    def get(self, *names: str):
        out = []
        for name in names:
            v = self.variables[name]
            vr = [v.valueReference]
            if v.type in ("Real", "Float64"):
                out.append((self.fmu.getFloat64 if self.fmi3 else self.fmu.getReal)(vr)[0])
            elif v.type == "Boolean":
                out.append(int(self.fmu.getBoolean(vr)[0]))
            elif v.type == "Enumeration" and self.fmi3:
                out.append(self.fmu.getInt64(vr)[0])
            else:
                out.append((self.fmu.getInt32 if self.fmi3 else self.fmu.getInteger)(vr)[0])
        return out[0] if len(out) == 1 else out

    def start_initialization(self, start_time: float = 0.0, tolerance: float | None = None) -> None:
        """Up to initialization mode (FMI 2.0: setupExperiment first), with the host's
        tolerance if one is given."""
        if self.fmi3:
            self.fmu.enterInitializationMode(tolerance=tolerance, startTime=start_time)
        else:
            self.fmu.setupExperiment(tolerance=tolerance, startTime=start_time)
            self.fmu.enterInitializationMode()

    def initialize(self, start_time: float = 0.0, tolerance: float | None = None) -> None:
        self.start_initialization(start_time, tolerance)
        self.fmu.exitInitializationMode()
        if self.kind == "ME":
            if self.fmi3:
                self.fmu.updateDiscreteStates()
            else:
                self.fmu.newDiscreteStates()
            self.fmu.enterContinuousTimeMode()
        self.time = start_time

    def free(self) -> None:
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.free()


def built_by_us(md) -> bool:
    """True for the model description of our own build (fmubuild), False for another tool's."""
    return (md.generationTool or "").startswith("WormGear")


@functools.lru_cache(maxsize=None)
def generation_tool(fmu_path: str) -> str:
    return read_model_description(fmu_path).generationTool or ""


def is_native(fmu_path: str) -> bool:
    """True for an FMU of our own build (fmubuild), False for one exported by another tool."""
    return generation_tool(str(fmu_path)).startswith("WormGear")


def require_native(fmu_path: str, feature: str) -> None:
    """Skip a test of what only the native build has, for an FMU of another tool."""
    if not is_native(fmu_path):
        pytest.skip(f"{feature} is a feature of the native build; this FMU comes from "
                    f"{generation_tool(str(fmu_path))}")


def output_rows(times, grid) -> list[int]:
    """Simulators add a row at each event; one row per output point: the last one there
    (after the event)."""
    times = np.asarray(times)
    return [int(np.flatnonzero(np.isclose(times, t, rtol=0, atol=1e-9))[-1]) for t in grid]


def initialization_errors(inst: "Instance", capfd=None) -> tuple[int, list[str]] | None:
    """Set up and initialize: None if that succeeds, else (the status of the failing
    exitInitializationMode, the error messages). An FMU of another tool may print them on
    standard output instead (omc 1.17's log only "terminated by an assertion"): with
    pytest's capfd its error lines there count too."""
    inst.start_initialization()
    try:
        inst.fmu.exitInitializationMode()
    except FMICallException as err:
        errors = [m for status, _, m in inst.log.records if status == 3]
        if capfd is not None and not built_by_us(inst.md):
            errors += [ln for ln in capfd.readouterr().out.splitlines() if "| error" in ln]
        return err.status, errors
    return None


def co_simulate(fmu_path: str, start_values: dict, inputs, stop_time: float, step: float,
                outputs: list[str]) -> dict:
    """A run through communication points, inputs a dict of constants or a function t -> dict
    held over each step. Native FMUs run their Co-Simulation interface (our solver is part of
    what the physics tests check). An FMU of another tool runs its Model Exchange interface
    under fmpy's CVode at rtol 1e-10 between the same points: its own Co-Simulation solver
    is that tool's (OpenModelica 1.17 steps with a fixed-step method) and the physics tests
    check the model."""
    if not is_native(fmu_path):
        return _model_exchange_steps(fmu_path, start_values, inputs, stop_time, step, outputs)
    with Instance(fmu_path, "CS", start_values) as inst:
        get_inputs = inputs if callable(inputs) else (lambda t: inputs)
        inst.set(get_inputs(0.0))
        inst.initialize()
        n = int(round(stop_time / step))
        rows = [[0.0, *np.atleast_1d(inst.get(*outputs))]]
        for i in range(n):
            t = i * step
            inst.set(get_inputs(t))
            inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
            rows.append([(i + 1) * step, *np.atleast_1d(inst.get(*outputs))])
    a = np.array(rows)
    res = {"time": a[:, 0]}
    res.update({name: a[:, i + 1] for i, name in enumerate(outputs)})
    return res


def _model_exchange_steps(fmu_path, start_values, inputs, stop_time, step, outputs) -> dict:
    n = int(round(stop_time / step))
    grid = np.arange(n + 1) * step
    get_inputs = inputs if callable(inputs) else (lambda t: inputs)
    values = [get_inputs(t) for t in (grid if callable(inputs) else grid[:1])]
    names = sorted(values[0])
    if callable(inputs):  # held over each step: a repeated time point is a jump for fmpy
        times = np.repeat(grid, 2)[1:-1]
        held = [values[i // 2] for i in range(len(times))]
    else:
        times, held = np.array([0.0, stop_time]), values * 2
    signals = np.zeros(len(times), dtype=[("time", float)] + [(k, float) for k in names])
    signals["time"] = times
    for k in names:
        signals[k] = [float(v[k]) for v in held]
    r = simulate_fmu(fmu_path, fmi_type="ModelExchange", start_values=start_values, input=signals,
                     stop_time=stop_time, output_interval=step, relative_tolerance=1e-10,
                     output=outputs)
    rows = output_rows(r["time"], grid)
    return {"time": grid, **{name: np.asarray(r[name], dtype=float)[rows] for name in outputs}}


def cleanup() -> None:
    for unzipdir, _ in Instance._unzipped.values():
        shutil.rmtree(unzipdir, ignore_errors=True)
    Instance._unzipped.clear()


def model_exchange_continuous(fmu_path: str, start_values: dict, inputs, stop_time: float,
                              grid_step: float, outputs: list[str], rtol: float = 1e-8,
                              input_events: tuple = ()) -> dict:
    """Model Exchange as a careful host runs it, unlike fmpy: the inputs (a function
    t -> dict, right-continuous) set at every derivative evaluation, scipy's Radau between
    events, fmi2CompletedIntegratorStep after every accepted step, the event iteration and
    an integrator restart wherever the FMU asks, and at the input_events (times where the
    inputs jump: the host integrates up to them and sets the new values in event mode).
    Outputs interpolated onto the grid; "events" lists the times of the FMU's step events."""
    from scipy.integrate import Radau

    with Instance(fmu_path, "ME", start_values) as inst:
        f, nx = inst.fmu, inst.md.numberOfContinuousStates
        x_buf, dx_buf = (c_double * nx)(), (c_double * nx)()
        get_dx = f.getContinuousStateDerivatives if inst.fmi3 else f.getDerivatives
        nominal = (c_double * nx)()
        inst.set(inputs(0.0))
        inst.initialize()
        f.getNominalsOfContinuousStates(nominal, nx)

        def at(t, x):
            f.setTime(t)
            inst.set(inputs(min(t, left_of)))   # the values before a jump, up to it
            x_buf[:] = list(x)
            f.setContinuousStates(x_buf, nx)

        def rhs(t, x):
            at(t, x)
            get_dx(dx_buf, nx)
            return np.array(dx_buf[:])

        def event_iteration(new_inputs=None):
            f.enterEventMode()
            if new_inputs is not None:
                inst.set(new_inputs)
            while (f.updateDiscreteStates() if inst.fmi3 else f.newDiscreteStates())[0]:
                pass
            f.enterContinuousTimeMode()
            f.getContinuousStates(x_buf, nx)
            return np.array(x_buf[:])

        t = 0.0
        f.getContinuousStates(x_buf, nx)
        x = np.array(x_buf[:])
        rows = [(t, *np.atleast_1d(inst.get(*outputs)))]
        events = []
        jumps = sorted(te for te in input_events if 0.0 < te < stop_time)
        while t < stop_time:
            t_end = next((te for te in jumps if te > t), stop_time)
            left_of = np.nextafter(t_end, 0.0) if t_end < stop_time else stop_time
            solver = Radau(rhs, t, x, t_end, rtol=rtol, atol=rtol * np.array(nominal[:]), max_step=grid_step)
            while solver.status == "running":
                solver.step()
                t, x = solver.t, solver.y
                at(t, x)
                enter_event_mode = f.completedIntegratorStep()[0]
                if enter_event_mode:
                    x = event_iteration()
                    events.append(t)
                rows.append((t, *np.atleast_1d(inst.get(*outputs))))
                if enter_event_mode:
                    break
            if solver.status == "failed":
                raise RuntimeError(f"Radau failed at t = {t}: {solver.message}")
            if solver.status == "finished" and t_end < stop_time:
                x = event_iteration(inputs(t_end))        # an input event at t_end
                rows.append((t, *np.atleast_1d(inst.get(*outputs))))
    a = np.array(rows)
    keep = np.r_[np.diff(a[:, 0]) > 0, True]   # the last row of each time (after an event)
    a = a[keep]
    grid = np.arange(int(round(stop_time / grid_step)) + 1) * grid_step
    res = {"time": grid, "events": events}
    res.update({name: np.interp(grid, a[:, 0], a[:, i + 1]) for i, name in enumerate(outputs)})
    return res
