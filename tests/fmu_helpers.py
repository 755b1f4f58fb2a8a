"""Driving the FMUs step by step through fmpy, with the FMU's log captured."""
from __future__ import annotations

import shutil
import tempfile
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.fmi1 import calloc, free
from fmpy.fmi3 import FMU3Model, FMU3Slave


class LogCapture:
    """FMI callbacks whose logger keeps (status, category, message) of every call.

    No printf proxy: our FMI layer formats its messages itself (and fmpy's proxy keeps
    one target per process, which would mix up the logs of coexisting instances)."""

    def __init__(self):
        self.records = []
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)

    def _log(self, env, instance, status, category, message):
        self.records.append((status, category.decode(), message.decode()))

    def log3(self, env, status, category, message):
        """The FMI 3.0 logger: no instance name, the message already formatted."""
        self.records.append((status, category.decode(), message.decode()))

    @property
    def text(self) -> str:
        return "\n".join(r[2] for r in self.records)


class Instance:
    """One instantiated FMU (CS or ME, FMI 2.0 or 3.0), with start values set by name. For
    FMI 3.0 the same names map Real to Float64, Integer to Int32, enumerations to Int64."""

    _unzipped: dict = {}

    def __init__(self, fmu_path: str, kind: str = "CS", start_values: dict | None = None,
                 logging_on: bool = False, instance_name: str = "instance"):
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
        self.log = LogCapture()
        if self.fmi3:
            self.fmu.instantiate(loggingOn=logging_on, logMessage=self.log.log3)
        else:
            self.fmu.instantiate(callbacks=self.log.callbacks, loggingOn=logging_on)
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

    def start_initialization(self, start_time: float = 0.0) -> None:
        """Up to initialization mode (FMI 2.0: setupExperiment first)."""
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=start_time)
        else:
            self.fmu.setupExperiment(startTime=start_time)
            self.fmu.enterInitializationMode()

    def initialize(self, start_time: float = 0.0) -> None:
        self.start_initialization(start_time)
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


def co_simulate(fmu_path: str, start_values: dict, inputs, stop_time: float, step: float,
                outputs: list[str]) -> dict:
    """CS run with inputs given as a dict of constants or a function t -> dict."""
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


def cleanup() -> None:
    for unzipdir, _ in Instance._unzipped.values():
        shutil.rmtree(unzipdir, ignore_errors=True)
    Instance._unzipped.clear()
