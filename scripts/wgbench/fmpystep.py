"""Per-step cost through fmpy's FMU2Slave."""
from __future__ import annotations

import time

import numpy as np

from .common import PERIOD, STEP_H, Sizes, log, median
from .cstep import STEP_SPECS


def fmpy_per_step(models: dict, sizes: Sizes) -> dict:
    from fmpy.fmi2 import FMU2Slave
    out = {}
    for name, m in models.items():
        log(f"fmpy per-step: {name}")
        spec = STEP_SPECS[name]
        fmu = FMU2Slave(guid=m.md.guid, unzipDirectory=str(m.dir),
                        modelIdentifier=m.md.coSimulation.modelIdentifier, instanceName="bench")
        fmu.instantiate()
        for pname, value in spec["params"].items():
            v = m.vars[pname]
            if v.type == "Real":
                fmu.setReal([v.valueReference], [float(value)])
            else:
                fmu.setInteger([v.valueReference], [int(value)])
        in_vr = [m.vars[n].valueReference for n in spec["inputs"]]
        out_vr = [m.vars[n].valueReference for n in m.outputs]
        k = np.arange(PERIOD)
        table = np.column_stack([off + amp * np.sin(2 * np.pi * k / PERIOD + 0.7 * i)
                                 for i, (off, amp) in enumerate(spec["inputs"].values())])
        rows = [list(map(float, row)) for row in table]
        fmu.setReal(in_vr, rows[0])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        t, h, n = 0.0, STEP_H, sizes.py_steps
        walls, cpus = [], []
        for rep in range(sizes.py_reps + 1):   # the first repetition warms up
            w0, c0 = time.perf_counter(), time.process_time()
            for i in range(n):
                fmu.setReal(in_vr, rows[i % PERIOD])
                fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                t += h
                fmu.getReal(out_vr)
            if rep:
                walls.append((time.perf_counter() - w0) / n * 1e9)
                cpus.append((time.process_time() - c0) / n * 1e9)
        fmu.terminate()
        fmu.freeInstance()
        out[name] = dict(wall=median(walls), cpu=median(cpus), reps=walls)
    return out
