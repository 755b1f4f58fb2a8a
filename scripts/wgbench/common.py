"""What every measurement shares: paths, sizes, the driver runner, medians, timing and
the deviation measure."""


from __future__ import annotations

import dataclasses
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
if str(REPO / "src") not in sys.path:
    sys.path.insert(0, str(REPO / "src"))

BENCH_SRC = REPO / "fmu" / "bench"
HOST_SRC = REPO / "fmu" / "host"
DEFAULT_OUT = REPO / "docs" / "benchmark.md"
QUICK_OUT = REPO / "fmu" / "build" / "bench" / "benchmark-quick.md"
CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic"]   # the FMUs' release level
STEP_H = 1e-3   # step of the per-step loops
PERIOD = 4096   # BENCH_PERIOD of bench_common.h: steps per period of the input sinusoids


@dataclasses.dataclass(frozen=True)
class Sizes:
    c_steps: int          # steps per repetition of the C per-step loops
    c_reps: int
    py_steps: int         # steps per repetition through FMU2Slave
    py_reps: int
    end_time: float       # end time of the two peer scenarios
    c_runs: int           # repetitions of a scenario from C
    fmpy_runs: int
    rumoca_runs: int
    oracle_runs: int
    builds: int
    sweep: tuple          # the N of the sweep
    sweep_reps: int
    latency_steps: int    # timed steps of the step-time distribution (h = 1 ms)
    wp_levels: tuple      # exponents k of the work-precision tolerances and steps 10^-k
    wp_omc_steps: tuple   # exponents of omc's Euler steps (and CVODE's communication steps up to 1e-3)
    wp_omc_tols: tuple    # exponents of the tolerances of omc's CVODE exports


FULL = Sizes(c_steps=10**6, c_reps=5, py_steps=20000, py_reps=5, end_time=1.0, c_runs=21,
             fmpy_runs=5, rumoca_runs=5, oracle_runs=3, builds=3, sweep=(10, 100, 1000),
             sweep_reps=9, latency_steps=200000, wp_levels=(4, 5, 6, 7, 8, 9, 10, 11, 12),
             wp_omc_steps=(1, 2, 3, 4, 5), wp_omc_tols=(4, 6, 8, 10, 12))
QUICK = Sizes(c_steps=10**4, c_reps=3, py_steps=300, py_reps=3, end_time=0.1, c_runs=3,
              fmpy_runs=2, rumoca_runs=2, oracle_runs=2, builds=2, sweep=(4, 8, 16),
              sweep_reps=3, latency_steps=2000, wp_levels=(4, 8), wp_omc_steps=(2, 3), wp_omc_tols=(8,))

def median(values):
    return float(statistics.median(values))


def log(msg: str) -> None:
    print(f"[bench] {msg}", file=sys.stderr, flush=True)


class ModelInfo:
    def __init__(self, name: str, unzipped: Path):
        from fmpy import read_model_description
        self.name = name
        self.dir = unzipped
        self.md = read_model_description(str(unzipped / "modelDescription.xml"))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.outputs = [v.name for v in self.md.modelVariables
                        if v.causality == "output" and v.type == "Real"]
        self.nx = self.md.numberOfContinuousStates

    def value_args(self, values: dict) -> list:
        args = []
        for name, value in values.items():
            v = self.vars[name]
            args += ["-p" if v.type == "Real" else "-e", f"{name}={value!r}"]
        return args


def run_driver(cmd: list) -> dict:
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"benchmark driver failed ({r.returncode}):\n{' '.join(map(str, cmd))}\n"
                           f"{r.stdout}{r.stderr}")
    reps, extra = [], {}
    for line in r.stdout.splitlines():
        parts = line.split()
        if parts and parts[0] == "rep":
            reps.append((float(parts[1]), float(parts[2])))
        elif len(parts) == 3:
            extra[f"{parts[0]} {parts[1]}"] = float(parts[2])
    if not reps:
        raise RuntimeError(f"no timings from {' '.join(map(str, cmd))}:\n{r.stdout}{r.stderr}")
    wall = [w for w, _ in reps]
    cpu = [c for _, c in reps]
    return dict(wall=median(wall), cpu=median(cpu), reps=wall, cpu_reps=cpu, extra=extra)


def deviation(values: dict, reference: dict, names: list) -> float:
    """Largest |value - reference| over the grid and the compared outputs, relative to
    the largest |reference| of that output."""
    worst = 0.0
    for n in names:
        y, ref = np.asarray(values[n], dtype=float), np.asarray(reference[n], dtype=float)
        if y.shape != ref.shape:
            raise RuntimeError(f"{n}: {y.shape[0]} points, the reference has {ref.shape[0]}")
        worst = max(worst, float(np.max(np.abs(y - ref)) / max(np.max(np.abs(ref)), 1e-300)))
    return worst


def timed(fn, runs: int):
    """Median wall and CPU seconds of `runs` calls (after none: the callers warm up where
    a first call pays one-time costs), and the last result."""
    walls, cpus, result = [], [], None
    for _ in range(runs):
        w0, c0 = time.perf_counter(), time.process_time()
        result = fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return dict(wall=median(walls), cpu=median(cpus), reps=walls), result


def run_lines(cmd: list) -> dict:
    """Run a driver that prints "key value" lines; {key: float}."""
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"benchmark driver failed ({r.returncode}):\n{' '.join(map(str, cmd))}\n"
                           f"{r.stdout}{r.stderr}")
    values = {}
    for line in r.stdout.splitlines():
        parts = line.split()
        if len(parts) == 2:
            values[parts[0]] = float(parts[1])
    return values
