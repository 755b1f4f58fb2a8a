#!/usr/bin/env python3
"""Benchmark the WormGear FMUs against their peers and against the arithmetic floor.

Builds the FMUs from scratch, then measures, each figure a median over repeated runs and
each comparison a ratio taken in the same run:
  - per-step cost from C (fmu/bench/bench_fmu.c): set inputs, fmi2DoStep, get outputs;
    one Model Exchange evaluation (fmi2GetDerivatives); the physics floor
    (fmu/bench/bench_floor.c: the model and physics alone, no FMI layer, no integrator)
  - per-step cost through fmpy's FMU2Slave
  - a worm-drive and a Torsen scenario run by the FMU from C, by fmpy (CS and ME), by
    rumoca on the Modelica twin and by the numpy oracle: wall time, ratio, accuracy
  - build time and FMU sizes; a sweep of N scenarios on 1 and 2 threads
and writes one Markdown table (default docs/benchmark.md) with the machine it ran on.

Examples:
  python scripts/bench.py                       # full sizes, a few minutes
  python scripts/bench.py --quick               # tiny sizes, seconds (a smoke test)
  python scripts/bench.py --out /tmp/b.md --json /tmp/b.json --keep
"""
from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from wormgear import fmubuild, oracle  # noqa: E402

BENCH_SRC = REPO / "fmu" / "bench"
HOST_SRC = REPO / "fmu" / "host"
DEFAULT_OUT = REPO / "docs" / "benchmark.md"
QUICK_OUT = REPO / "fmu" / "build" / "bench" / "benchmark-quick.md"
CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic"]   # the FMUs' release level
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


FULL = Sizes(c_steps=10**6, c_reps=5, py_steps=20000, py_reps=5, end_time=1.0, c_runs=21,
             fmpy_runs=5, rumoca_runs=5, oracle_runs=3, builds=3, sweep=(10, 100, 1000),
             sweep_reps=9)
QUICK = Sizes(c_steps=10**4, c_reps=3, py_steps=300, py_reps=3, end_time=0.1, c_runs=3,
              fmpy_runs=2, rumoca_runs=2, oracle_runs=2, builds=2, sweep=(4, 8, 16),
              sweep_reps=3)

# ------------------------------------------------------------------ what is measured

# Per-step loops: step size and sinusoidal inputs "name": (offset, amplitude), period
# PERIOD steps; parameters as FMU start values. The outputs read are all Real outputs.
STEP_H = 1e-3
STEP_SPECS = {
    "SunPlanetWormGear": dict(
        params={},
        inputs={"w_P": (0.0, 100.0), "w_C": (0.0, 10.0), "tau_S": (0.0, 50.0), "Q_flow": (0.0, 0.0)}),
    "WormDrive": dict(
        params={"eta_WG": 0.8, "eta_GW": 0.6, "p_th": 20.0, "mu_WC": 1e-4, "mu_SC": 0.02},
        inputs={"tau_worm": (0.0, 1.0), "tau_sun": (0.0, 2.0), "Q_flow": (0.0, 0.0)}),
    "TorsenT1": dict(
        params={"ratio": 4.0, "eta_WG": 0.75, "eta_GW": 0.5, "mu_WC": 0.01, "mu_SC": 0.05,
                "p_th": 10.0},
        inputs={"tau_case": (0.0, 200.0), "tau_left": (0.0, 20.0), "tau_right": (0.0, 150.0),
                "w_case": (0.0, 0.0), "a_case": (0.0, 0.0), "Q_flow": (0.0, 0.0)}),
}


@dataclasses.dataclass
class Scenario:
    """A peer scenario: constant inputs from rest, outputs on a grid. `params` are the
    FMU/twin parameters that differ from the defaults; `oracle_gear` the full gear
    parameter set for the oracle (the same values)."""
    key: str
    fmu: str
    title: str
    params: dict
    inputs: dict
    compare: list          # outputs compared against the oracle reference
    grid: float
    oracle_dt: float       # RK4 step of the timed oracle run; the reference uses half


WORM_DRIVE = Scenario(
    key="worm_drive", fmu="WormDrive",
    title="worm drive: tau_worm = 1 N.m against tau_sun = -2 N.m from rest, viscous losses",
    params={"eta_WG": 0.8, "eta_GW": 0.6, "p_th": 20.0, "mu_WC": 1e-4, "mu_SC": 0.02},
    inputs={"tau_worm": 1.0, "tau_sun": -2.0, "Q_flow": 0.0},
    compare=["w_S"], grid=0.01, oracle_dt=1e-3)
TORSEN = Scenario(
    key="torsen", fmu="TorsenT1",
    title="Torsen T-1: tau_case = 200 N.m, axle loads -20 / -150 N.m, slipping from w_d = 2 rad/s",
    params={"ratio": 4.0, "eta_WG": 0.75, "eta_GW": 0.5, "mu_WC": 0.01, "mu_SC": 0.05,
            "p_th": 10.0, "w_d_start": 2.0},
    inputs={"tau_case": 200.0, "tau_left": -20.0, "tau_right": -150.0, "w_case": 0.0,
            "a_case": 0.0, "Q_flow": 0.0},
    compare=["w_L", "w_R"], grid=0.01, oracle_dt=1e-2)
SCENARIOS = (WORM_DRIVE, TORSEN)


@dataclasses.dataclass
class StiffCase:
    """A regime where the gear creeps or locks (issue: self-locking everywhere): the FMU
    over 1 s at the default communication step and at 0.5 s, and through fmpy in CS and in
    ME at the declared default tolerance."""
    key: str
    fmu: str
    title: str
    params: dict
    inputs: dict
    compare: list


_LOAD = {"tau_case": 2000.0, "tau_left": -600.0, "tau_right": -1200.0, "w_case": 0.0,
         "a_case": 0.0, "Q_flow": 0.0}
STIFF_CASES = (
    StiffCase("creep", "WormDrive", "WormDrive self-locking creep (lambda 3 deg, k 0.06), "
              "p_th = 1e-3 W, 50 N.m on the sun",
              {"frictionParameterization": 1, "alpha": 0.3490658503988659,
               "lambda": 0.05235987755982988, "k": 0.06, "p_th": 1e-3, "J_P": 0.001, "J_S": 0.5},
              {"tau_worm": 0.0, "tau_sun": -50.0, "Q_flow": 0.0}, ["w_S"]),
    StiffCase("locked", "TorsenT1", "TorsenT1 locked, eta_GW = 0.05 (bias 26.7), p_th = 1e-3 W, "
              "2000 N.m", {"eta_GW": 0.05, "p_th": 1e-3, "J_L": 1.2, "J_R": 1.5}, _LOAD,
              ["w_L", "w_R"]),
    StiffCase("self_locking", "TorsenT1", "TorsenT1 self-locking, eta_GW = -0.1, 2000 N.m",
              {"eta_GW": -0.1, "p_th": 1e-3, "J_L": 1.2, "J_R": 1.5}, _LOAD, ["w_L", "w_R"]),
    StiffCase("creeping_torsen", "TorsenT1", "TorsenT1 creeping below its bias, eta_GW = 0.5 "
              "(smooth law), p_th = 1e-3 W, 2000 N.m",
              {"eta_GW": 0.5, "p_th": 1e-3, "J_L": 1.2, "J_R": 1.5}, _LOAD, ["w_L", "w_R"]),
)
TARGET_STIFF_S = 0.01    # wall seconds per simulated second

GEAR_FIELDS = {f.name for f in dataclasses.fields(oracle.GearParameters)}
# The sweep: the worm-drive scenario N times, tau_worm spread over [0.5, 1.5] N.m.
SWEEP_VALUE = ("tau_worm", 0.5, 1.5)

FMPY_ME_RTOL = 1e-10
RUMOCA_CONFIGS = (("rumoca (auto solver, default tolerance)", {}),
                  ("rumoca (rk-like, rtol = atol = 1e-10)", {"solver": "rk-like", "rtol": 1e-10,
                                                             "atol": 1e-10}))
TARGET_STEP_NS = 100.0
TARGET_FLOOR_RATIO = 5.0
TARGET_RUMOCA_RATIO = 100.0
TARGET_BUILD_S = 10.0
TARGET_SIZE_KB = 200.0
# Deviations below this are at the resolution of the reference itself (RK4 at half step
# against the FMU's integrator at rtol 1e-10): "equal accuracy" for the rumoca target.
ACCURACY_FLOOR = 1e-9


def median(values):
    return float(statistics.median(values))


def log(msg: str) -> None:
    print(f"[bench] {msg}", file=sys.stderr, flush=True)


# ------------------------------------------------------------------ machine

def machine_info() -> dict:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cc = os.environ.get("CC", "cc")
    try:
        compiler = subprocess.run([cc, "--version"], capture_output=True, text=True,
                                  check=True).stdout.splitlines()[0].strip()
    except (OSError, subprocess.CalledProcessError, IndexError):
        compiler = cc
    import fmpy
    try:
        import rumoca
        rumoca_version = rumoca.version()
    except Exception:  # noqa: BLE001 - reported, not fatal
        rumoca_version = "not installed"
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    return dict(cpu=cpu, cores=os.cpu_count(), usable_cores=usable, compiler=compiler,
                system=f"{platform.system()} {platform.release()} {platform.machine()}",
                python=platform.python_version(), fmpy=fmpy.__version__, rumoca=rumoca_version,
                numpy=np.__version__, load_start=os.getloadavg()[0])


# ------------------------------------------------------------------ build and drivers

def build_fmus(work: Path, sizes: Sizes) -> tuple[dict, Path]:
    """Builds every FMU from scratch `sizes.builds` times; returns the figures and the
    directory of the last build."""
    totals, per_fmu = [], {}
    for i in range(sizes.builds):
        out = work / f"build{i}" / "fmus"
        t0 = time.perf_counter()
        results = fmubuild.build_all(out)
        totals.append(time.perf_counter() - t0)
        for r in results:
            per_fmu.setdefault(r.name, []).append(r.seconds)
    sizes_kb, binaries_kb = {}, {}
    for r in results:
        sizes_kb[r.name] = r.path.stat().st_size / 1024.0
        with zipfile.ZipFile(r.path) as z:
            binaries_kb[r.name] = sum(i.file_size for i in z.infolist()
                                      if i.filename.startswith("binaries/")) / 1024.0
    return dict(total_s=median(totals), totals=totals,
                per_fmu_s={k: median(v) for k, v in per_fmu.items()},
                size_kb=sizes_kb, binary_kb=binaries_kb), out


def unzip_fmus(fmu_dir: Path, work: Path) -> dict:
    dirs = {}
    for name in fmubuild.MODEL_NAMES:
        d = work / "unzipped" / name
        with zipfile.ZipFile(fmu_dir / f"{name}.fmu") as z:
            z.extractall(d)
        dirs[name] = d
    return dirs


def compile_drivers(work: Path, unzipped: dict) -> dict:
    cc = os.environ.get("CC", "cc")
    out = work / "drivers"
    out.mkdir(parents=True, exist_ok=True)
    exe = {"fmu": out / "bench_fmu"}
    cmds = [[cc, *CFLAGS, "-I", str(BENCH_SRC), "-I", str(HOST_SRC), "-I",
             str(fmubuild.fmi_headers_dir()), str(BENCH_SRC / "bench_fmu.c"), "-o",
             str(exe["fmu"]), "-ldl", "-lpthread", "-lm"]]
    for name, d in unzipped.items():
        exe[name] = out / f"bench_floor_{name}"
        cmds.append([cc, *CFLAGS, "-I", str(BENCH_SRC), "-I", str(d / "sources"),
                     str(BENCH_SRC / "bench_floor.c"), "-o", str(exe[name]), "-lm"])
    for cmd in cmds:
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"compiling a benchmark driver failed:\n{' '.join(cmd)}\n"
                               f"{r.stdout}{r.stderr}")
    return exe


# ------------------------------------------------------------------ C measurements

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


def step_inputs_args(spec: dict) -> list:
    args = []
    for name, (off, amp) in spec["inputs"].items():
        args += ["-u", f"{name}={off!r},{amp!r}"]
    return args


def c_per_step(exe: dict, models: dict, sizes: Sizes) -> dict:
    out = {}
    for name, m in models.items():
        spec = STEP_SPECS[name]
        common = [*m.value_args(spec["params"]), *step_inputs_args(spec),
                  *sum((["-o", y] for y in m.outputs), []), "-h", repr(STEP_H),
                  "-n", str(sizes.c_steps), "-r", str(sizes.c_reps)]
        log(f"C per-step: {name}")
        cs = run_driver([exe["fmu"], "step", m.dir, name, *common])
        floor = run_driver([exe[name], *common])
        me = run_driver([exe["fmu"], "derivs", m.dir, name, *common, "-x", str(m.nx)])
        for what, r in (("cs", cs), ("floor", floor), ("me", me)):
            finals = [v for k, v in r["extra"].items() if k.startswith("final ")]
            if not finals or not all(math.isfinite(v) for v in finals):
                raise RuntimeError(f"{name} {what}: outputs not finite after the loop")
        out[name] = dict(cs=cs, floor=floor, me=me)
    return out


# ------------------------------------------------------------------ fmpy per step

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


# ------------------------------------------------------------------ peer scenarios

def grid_points(sc: Scenario, end: float) -> int:
    return int(round(end / sc.grid))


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


def oracle_run(sc: Scenario, end: float, dt: float) -> dict:
    gear = oracle.GearParameters(**{("lambda_" if k == "lambda" else k): v
                                    for k, v in sc.params.items()
                                    if ("lambda_" if k == "lambda" else k) in GEAR_FIELDS})
    bench = {k: v for k, v in sc.params.items() if k not in GEAR_FIELDS and k != "lambda"}
    stride = int(round(sc.grid / dt))
    if sc.fmu == "WormDrive":
        r = oracle.simulate_worm_drive(gear, bench.get("J_P", 1e-3), bench.get("J_S", 0.5),
                                       sc.inputs["tau_worm"], sc.inputs["tau_sun"], end, dt,
                                       w_S_start=bench.get("w_S_start", 0.0))
    else:
        r = oracle.simulate_torsen(gear, sc.inputs, end, dt, J_C=bench.get("J_C", 0.05),
                                   J_L=bench.get("J_L", 1.0), J_R=bench.get("J_R", 1.0),
                                   w_C_start=bench.get("w_C_start", 0.0),
                                   w_d_start=bench.get("w_d_start", 0.0),
                                   case_drive=int(bench.get("caseDrive", oracle.CASE_TORQUE)))
    return {n: np.asarray(r[n])[::stride] for n in sc.compare}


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


def rumoca_wrapper(sc: Scenario) -> tuple[str, str]:
    mods = ", ".join(f"{k}={v!r}" for k, v in sc.params.items())
    eqs = "".join(f"  d.{k} = {v!r};\n" for k, v in sc.inputs.items())
    name = f"Bench_{sc.fmu}"
    return name, (f"model {name} \"benchmark scenario: {sc.title}\"\n"
                  f"  WormGear.FMU.{sc.fmu} d({mods});\nequation\n{eqs}end {name};\n")


def peers(sc: Scenario, exe: dict, models: dict, sizes: Sizes, work: Path) -> dict:
    from fmpy import simulate_fmu
    m = models[sc.fmu]
    end = sizes.end_time
    n = grid_points(sc, end)
    log(f"scenario {sc.key}: oracle reference (RK4, dt = {sc.oracle_dt / 2:g})")
    reference = oracle_run(sc, end, sc.oracle_dt / 2)
    rows = []

    def add(peer, timing, values, note):
        rows.append(dict(peer=peer, wall_s=timing["wall"] if timing else None,
                         cpu_s=timing["cpu"] if timing else None,
                         reps=timing["reps"] if timing else [],
                         deviation=deviation(values, reference, sc.compare) if values else None,
                         note=note))

    # (a) the FMU in Co-Simulation from C
    log(f"scenario {sc.key}: FMU from C")
    csv = work / f"{sc.key}_c.csv"
    r = run_driver([exe["fmu"], "scenario", m.dir, sc.fmu, *m.value_args(sc.params),
                    *sum((["-u", f"{k}={v!r}"] for k, v in sc.inputs.items()), []),
                    *sum((["-o", y] for y in sc.compare), []), "-h", repr(sc.grid),
                    "-T", repr(end), "-r", str(sizes.c_runs), "-w", csv])
    data = np.genfromtxt(csv, delimiter=",", names=True)
    add("FMU CS from C", dict(wall=r["wall"] * 1e-9, cpu=r["cpu"] * 1e-9,
                              reps=[x * 1e-9 for x in r["reps"]]),
        {k: data[k] for k in sc.compare},
        f"bench_fmu.c: instantiate to free, fmi2DoStep({sc.grid:g}) x {n}")

    # (b) fmpy simulate_fmu, CS and ME, on the unzipped FMU (no unzip per run)
    start = {**sc.params, **sc.inputs}
    for fmi_type, label, extra, note in (
            ("CoSimulation", "fmpy simulate_fmu CS", dict(step_size=sc.grid),
             f"communication step {sc.grid:g}"),
            ("ModelExchange", "fmpy simulate_fmu ME", dict(solver="CVode",
                                                            relative_tolerance=FMPY_ME_RTOL),
             f"CVode, rtol {FMPY_ME_RTOL:g}")):
        log(f"scenario {sc.key}: {label}")

        def run(fmi_type=fmi_type, extra=extra):
            return simulate_fmu(str(m.dir), fmi_type=fmi_type, start_values=start,
                                stop_time=end, output_interval=sc.grid, output=sc.compare,
                                **extra)
        run()   # warm-up: the first call imports and caches
        timing, res = timed(run, sizes.fmpy_runs)
        add(label, timing, {k: res[k] for k in sc.compare}, note)

    # (c) rumoca on the Modelica twin WormGear.FMU.<Name>
    rumoca_rows(sc, sizes, add)

    # (d) the numpy oracle
    log(f"scenario {sc.key}: oracle")
    timing, values = timed(lambda: oracle_run(sc, end, sc.oracle_dt), sizes.oracle_runs)
    add("numpy oracle", timing, values,
        f"RK4 dt {sc.oracle_dt:g}; reference: the same at dt {sc.oracle_dt / 2:g}")

    c_wall = rows[0]["wall_s"]
    for row in rows:
        row["ratio"] = row["wall_s"] / c_wall if row["wall_s"] else None
    return dict(title=sc.title, fmu=sc.fmu, end=end, points=n + 1, grid=sc.grid,
                compare=sc.compare, rows=rows)


def rumoca_rows(sc: Scenario, sizes: Sizes, add) -> None:
    name, source = rumoca_wrapper(sc)
    try:
        import rumoca
        t0 = time.perf_counter()
        session = rumoca.Session()
        session.load(str(REPO / "WormGear.mo"), model="WormGear.Components.Fixed")
        model = session.loads(source, model=name)
        compile_s = time.perf_counter() - t0
    except Exception as e:  # noqa: BLE001 - a missing twin is reported, not fatal
        for label, _ in RUMOCA_CONFIGS:
            add(label, None, None, f"not available: {type(e).__name__}: {str(e)[:120]}")
        return
    end = sizes.end_time
    for label, cfg in RUMOCA_CONFIGS:
        log(f"scenario {sc.key}: {label}")
        config = rumoca.SimConfig(**cfg)

        def run(config=config):
            return model.simulate(end, dt=sc.grid, config=config)
        run()
        timing, res = timed(run, sizes.rumoca_runs)
        add(label, timing, {k: np.asarray(res[f"d.{k}"]) for k in sc.compare},
            f"simulate() only; loading the package and compiling the twin took "
            f"{compile_s * 1e3:.0f} ms once")


# ------------------------------------------------------------------ sweep

def stiff(exe: dict, models: dict, sizes: Sizes, work: Path) -> dict:
    """Wall time per simulated second of the creeping and locked regimes; answers against
    the FMU's own co-simulation at a 1 ms communication step (its integrator at 1e-10)."""
    from fmpy import read_model_description, simulate_fmu
    out = {}
    runs = max(3, sizes.fmpy_runs)
    for case in STIFF_CASES:
        m = models[case.fmu]
        ex = read_model_description(str(m.dir / "modelDescription.xml")).defaultExperiment
        h, tol = float(ex.stepSize), float(ex.tolerance)
        start = {**case.params, **case.inputs}
        rows = []

        def from_c(step, end=1.0, runs_=runs):
            csv = work / f"stiff_{case.key}_{step:g}.csv"
            r = run_driver([exe["fmu"], "scenario", m.dir, case.fmu, *m.value_args(case.params),
                            *sum((["-u", f"{k}={v!r}"] for k, v in case.inputs.items()), []),
                            *sum((["-o", y] for y in case.compare), []), "-h", repr(step),
                            "-T", repr(end), "-r", str(runs_), "-w", csv])
            return r, np.genfromtxt(csv, delimiter=",", names=True)

        log(f"stiff {case.key}: reference (CS from C, h = 1e-3)")
        _, ref = from_c(1e-3, runs_=1)
        ref = {k: ref[k][::int(round(h / 1e-3))] for k in case.compare}
        for step, label in ((h, f"FMU CS from C, communication step {h:g} s"),
                            (0.5, "FMU CS from C, communication step 0.5 s")):
            log(f"stiff {case.key}: {label}")
            r, data = from_c(step)
            dev = deviation({k: data[k] for k in case.compare},
                            {k: v[::int(round(step / h))] for k, v in ref.items()}, case.compare)
            rows.append(dict(peer=label, wall_s=r["wall"] * 1e-9, cpu_s=r["cpu"] * 1e-9,
                             deviation=dev, note="1 s simulated; finished (fmi2OK every step)"))
        for fmi_type, label, extra, note in (
                ("CoSimulation", "fmpy simulate_fmu CS", {}, f"default communication step {h:g} s"),
                ("ModelExchange", "fmpy simulate_fmu ME", {},
                 f"CVode at the declared default tolerance {tol:g}")):
            log(f"stiff {case.key}: {label}")

            def run(fmi_type=fmi_type, extra=extra):
                return simulate_fmu(str(m.dir), fmi_type=fmi_type, start_values=start,
                                    stop_time=1.0, output_interval=h, output=case.compare, **extra)
            run()
            timing, res = timed(run, runs)
            dev = deviation({k: np.interp(np.arange(len(ref[case.compare[0]])) * h, res["time"],
                                          res[k]) for k in case.compare}, ref, case.compare)
            rows.append(dict(peer=label, wall_s=timing["wall"], cpu_s=timing["cpu"],
                             deviation=dev, note=note))
        rows += ramped_model_exchange(case, m, h, tol, runs)
        out[case.key] = dict(title=case.title, fmu=case.fmu, rows=rows)
    return out


RAMP_S = 0.2    # the ramped variants: every input rises from 0 to its value in 0.2 s


def ramped_model_exchange(case, m, h: float, tol: float, runs: int) -> list:
    """The same case with its inputs ramped from 0 as a table (how scenarios give them),
    through fmpy's ME at the declared tolerance, against fmpy's CS with the same table
    (both hold the inputs over each output interval)."""
    from fmpy import simulate_fmu
    names = list(case.inputs)
    table = np.array([(0.0, *[0.0] * len(names)), (RAMP_S, *case.inputs.values()),
                      (1.0, *case.inputs.values())],
                     dtype=[("time", float)] + [(n, float) for n in names])

    def run(fmi_type):
        r = simulate_fmu(str(m.dir), fmi_type=fmi_type, start_values=case.params, input=table,
                         stop_time=1.0, output_interval=h, output=case.compare)
        return r[np.r_[np.diff(r["time"]) > 0, True]]   # the row after an event
    log(f"stiff {case.key}: fmpy ME, inputs ramped")
    reference = run("CoSimulation")
    run("ModelExchange")
    timing, res = timed(lambda: run("ModelExchange"), runs)
    dev = deviation({k: res[k] for k in case.compare}, {k: reference[k] for k in case.compare},
                    case.compare)
    return [dict(peer=f"fmpy simulate_fmu ME, inputs ramped from 0 in {RAMP_S:g} s",
                 wall_s=timing["wall"], cpu_s=timing["cpu"], deviation=dev,
                 note=f"CVode at {tol:g}; deviation to fmpy CS with the same input table")]


def sweep(exe: dict, models: dict, sizes: Sizes) -> dict:
    """The sweep on 1 and 2 threads. The two thread counts alternate, one repetition each
    (every driver call warms up first), so that both see the same machine: a competitor
    that takes a core for a while slows both, not only one."""
    sc = WORM_DRIVE
    m = models[sc.fmu]
    threads = [1, 2] if (os.cpu_count() or 1) >= 2 else [1]
    name, lo, hi = SWEEP_VALUE
    rows = []
    for n in sizes.sweep:
        log(f"sweep N = {n}, threads {threads}")
        walls = {j: [] for j in threads}
        cpus = {j: [] for j in threads}
        for _ in range(sizes.sweep_reps):
            for j in threads:
                r = run_driver([exe["fmu"], "sweep", m.dir, sc.fmu, *m.value_args(sc.params),
                                *sum((["-u", f"{k}={v!r}"] for k, v in sc.inputs.items()
                                      if k != name), []),
                                "-o", "w_S", "-h", repr(sc.grid), "-T", repr(sizes.end_time),
                                "-N", str(n), "-j", str(j), "-r", "1",
                                "-s", f"{name}={lo!r},{hi!r}"])
                first, last = r["extra"]["first w_S"], r["extra"]["last w_S"]
                if not (math.isfinite(first) and math.isfinite(last)
                        and (n == 1 or first != last)):
                    raise RuntimeError("the sweep did not vary its scenarios")
                walls[j].append(r["wall"])
                cpus[j].append(r["cpu"])
        for j in threads:
            wall, cpu = median(walls[j]), median(cpus[j])
            rows.append(dict(n=n, threads=j, wall_s=wall * 1e-9, cpu_s=cpu * 1e-9,
                             per_scenario_us=wall * 1e-3 / n, reps=walls[j]))
    big = max(sizes.sweep)
    base = {row["threads"]: row["per_scenario_us"] for row in rows if row["n"] == big}
    one = {row["n"]: row["wall_s"] for row in rows if row["threads"] == 1}
    for row in rows:
        row["linearity"] = row["per_scenario_us"] / base[row["threads"]]
        row["speedup"] = one[row["n"]] / row["wall_s"]
    return dict(scenario=sc.title, swept=f"{name} in [{lo:g}, {hi:g}] N.m",
                end=sizes.end_time, rows=rows)


# ------------------------------------------------------------------ profile

def callgrind_calls(path: Path) -> dict:
    """Calls per function name, summed over all call sites, from a callgrind output file."""
    import re
    names, calls, callee = {}, {}, None
    pattern = re.compile(r"^c?fn=\((\d+)\)(?: (.*))?$")
    for line in path.read_text(errors="replace").splitlines():
        m = pattern.match(line)
        if m:
            if m.group(2):
                names[m.group(1)] = m.group(2)
            if line.startswith("cfn="):
                callee = names.get(m.group(1), m.group(1))
            continue
        if line.startswith("calls=") and callee:
            calls[callee] = calls.get(callee, 0) + int(line[6:].split()[0])
    return calls


def callgrind_self_costs(out: Path, looped: int) -> tuple:
    """(total instructions, rows of function, share and instructions per loop pass, largest
    first) of a callgrind output file."""
    text = subprocess.run(["callgrind_annotate", "--inclusive=no", str(out)], capture_output=True,
                          text=True).stdout
    total, rows = None, []
    for line in text.splitlines():
        parts = line.split()
        if not parts or not parts[0][0].isdigit():
            continue
        count = int(parts[0].replace(",", ""))
        if "PROGRAM TOTALS" in line:
            total = count
            continue
        where = line.split(")", 1)[-1].strip() if "(" in parts[1] else " ".join(parts[1:])
        func = where.split(" [", 1)[0].split(":", 1)[-1]
        if total:
            rows.append(dict(function=func, share=count / total, per_step=count / looped))
    return total, rows


def profile_gear_step(exe: dict, models: dict, work: Path) -> dict | None:
    """Deterministic instruction profile (callgrind) of the gear's CS step loop: only the
    loop is collected (set inputs, fmi2DoStep, get outputs), with everything it calls."""
    valgrind = shutil.which("valgrind")
    if not valgrind or not shutil.which("callgrind_annotate"):
        return None
    name = "SunPlanetWormGear"
    m, spec = models[name], STEP_SPECS[name]
    out = work / "callgrind.gear"
    steps = 20000
    looped = steps + steps // 10 + 1   # the measured loop and its warm-up
    cmd = [valgrind, "--tool=callgrind", f"--callgrind-out-file={out}",
           "--toggle-collect=bench_step_loop*", str(exe["fmu"]), "step",
           str(m.dir), name, *m.value_args(spec["params"]), *step_inputs_args(spec),
           *sum((["-o", y] for y in m.outputs), []), "-h", repr(STEP_H), "-n", str(steps),
           "-r", "1"]
    log("profile: callgrind on the gear's CS step")
    if subprocess.run(cmd, capture_output=True, text=True).returncode != 0:
        return None
    total, rows = callgrind_self_costs(out, looped)
    if not rows:
        return None
    calls = callgrind_calls(out)
    return dict(rows=rows[:12], instructions_per_step=total / looped,
                evaluations_per_step=calls.get("model_evaluate", 0) / looped,
                integrator_share=sum(r["share"] for r in rows if r["function"] == "cosim_integrate"),
                fmi_share=sum(r["share"] for r in rows if r["function"].startswith(("wgl_", "fmi2"))))


# ------------------------------------------------------------------ report

def fmt_ns(x):
    return "n/a" if x is None else (f"{x:.0f} ns" if x >= 100 else f"{x:.1f} ns")


def fmt_s(x):
    if x is None:
        return "n/a"
    if x >= 1.0:
        return f"{x:.2f} s"
    if x >= 1e-3:
        return f"{x * 1e3:.2f} ms"
    return f"{x * 1e6:.0f} µs"


def fmt_ratio(x):
    if x is None:
        return ""
    return f"{x:.0f}x" if x >= 100 else (f"{x:.1f}x" if x >= 10 else f"{x:.2f}x")


def fmt_dev(x):
    return "" if x is None else f"{x:.1e}"


def targets(res: dict) -> list:
    gear = res["c_step"]["SunPlanetWormGear"]
    step_ns = gear["cs"]["wall"]
    floor_ratio = step_ns / gear["floor"]["wall"]
    out = [dict(target=f"gear FMU CS step from C <= {TARGET_STEP_NS:.0f} ns",
                value=fmt_ns(step_ns), met=step_ns <= TARGET_STEP_NS),
           dict(target=f"gear FMU CS step within {TARGET_FLOOR_RATIO:.0f}x of the physics floor",
                value=fmt_ratio(floor_ratio), met=floor_ratio <= TARGET_FLOOR_RATIO)]
    for key, sc in res["scenarios"].items():
        rows = {r["peer"]: r for r in sc["rows"]}
        c = rows["FMU CS from C"]
        for label, _ in RUMOCA_CONFIGS:
            rm = rows[label]
            if rm["wall_s"] is None:
                out.append(dict(target=f"{sc['fmu']} scenario >= {TARGET_RUMOCA_RATIO:.0f}x "
                                f"faster than {label}", value="rumoca unavailable", met=False))
                continue
            accurate = c["deviation"] <= max(rm["deviation"], ACCURACY_FLOOR)
            out.append(dict(
                target=f"{sc['fmu']} scenario >= {TARGET_RUMOCA_RATIO:.0f}x faster than {label}, "
                       "equal or better accuracy",
                value=f"{fmt_ratio(rm['ratio'])}; deviation {fmt_dev(c['deviation'])} vs "
                      f"{fmt_dev(rm['deviation'])}",
                met=rm["ratio"] >= TARGET_RUMOCA_RATIO and accurate))
    for key, case in res.get("stiff", {}).items():
        for r in case["rows"]:
            if "0.5 s" in r["peer"]:
                continue
            out.append(dict(target=f"{case['title']}: {r['peer']} <= {TARGET_STIFF_S:g} s wall "
                                   "per simulated second",
                            value=f"{fmt_s(r['wall_s'])}; deviation {fmt_dev(r['deviation'])}",
                            met=r["wall_s"] <= TARGET_STIFF_S))
    for name, r in res["c_step"].items():
        ratio = r["cs"]["wall"] / r["floor"]["wall"]
        out.append(dict(target=f"{name}: non-stiff CS step within 2x of the physics floor",
                        value=fmt_ratio(ratio), met=ratio <= 2.0))
    b = res["build"]
    out.append(dict(target=f"all FMUs built from scratch in <= {TARGET_BUILD_S:.0f} s",
                    value=fmt_s(b["total_s"]), met=b["total_s"] <= TARGET_BUILD_S))
    worst = max(b["size_kb"].values())
    out.append(dict(target=f"each FMU <= {TARGET_SIZE_KB:.0f} kB", value=f"largest {worst:.1f} kB",
                    met=worst <= TARGET_SIZE_KB))
    return out


def render(res: dict) -> str:
    mi, sizes = res["machine"], res["sizes"]
    busy = res["wall_cpu"] > 1.15
    L = ["# WormGear benchmark", "",
         f"Machine: {mi['cpu']}, {mi['cores']} cores ({mi['usable_cores']} usable); "
         f"{mi['compiler']}; {mi['system']}.",
         f"Software: Python {mi['python']}, fmpy {mi['fmpy']}, rumoca {mi['rumoca']}, "
         f"numpy {mi['numpy']}. FMUs and C drivers compiled with -O2.",
         f"Run: {res['date']}, {res['mode']} sizes, {res['elapsed_s']:.0f} s in all; load average "
         f"{mi['load_start']:.2f} at the start, {res['load_end']:.2f} at the end; median wall/CPU "
         f"time of the C loops {res['wall_cpu']:.2f} (1.00: the benchmark had its cores to itself).",
         f"Command: `{res['command']}`", ""]
    if busy:
        L += ["**The machine was busy during this run: wall times are inflated and ratios between "
              "short and long runs are biased; the CPU column is the steadier figure. Rerun on "
              "a quiet machine.**", ""]
    L += ["Every figure is the median of repeated runs; every ratio is taken within this run, "
          "from wall times. "
          f"Per-step loops run {sizes['c_steps']:,} steps (C) or {sizes['py_steps']:,} steps "
          f"(fmpy) of h = {STEP_H:g} s with sinusoidal inputs, reading all outputs after each "
          "step. Max deviation: the largest difference from the oracle reference over the "
          "output grid, relative to the largest magnitude of the compared output.", "",
          "| Item | Wall (median) | CPU (median) | Ratio | Max deviation | Notes |",
          "|---|---|---|---|---|---|"]

    def row(item, wall, cpu="", ratio="", dev="", note=""):
        L.append(f"| {item} | {wall} | {cpu} | {ratio} | {dev} | {note} |")

    def section(title):
        L.append(f"| **{title}** | | | | | |")

    section("Per step from C (ratio: to the physics floor of the same FMU)")
    for name, r in res["c_step"].items():
        fl = r["floor"]["wall"]
        row(f"{name}: CS step (set inputs, fmi2DoStep, get outputs)", fmt_ns(r["cs"]["wall"]),
            fmt_ns(r["cs"]["cpu"]), fmt_ratio(r["cs"]["wall"] / fl), "",
            f"{len(res['outputs'][name])} outputs read")
        row(f"{name}: ME evaluation (fmi2GetDerivatives after new time, inputs, states)",
            fmt_ns(r["me"]["wall"]), fmt_ns(r["me"]["cpu"]), fmt_ratio(r["me"]["wall"] / fl), "",
            "includes fmi2SetTime, fmi2SetReal, fmi2SetContinuousStates")
        row(f"{name}: physics floor (model and physics only)", fmt_ns(fl),
            fmt_ns(r["floor"]["cpu"]), "1.00x", "",
            "one model evaluation + Euler update, no FMI layer")
    section("Per step through fmpy FMU2Slave (ratio: to the CS step from C)")
    for name, r in res["fmpy_step"].items():
        row(f"{name}: CS step via FMU2Slave", fmt_ns(r["wall"]), fmt_ns(r["cpu"]),
            fmt_ratio(r["wall"] / res["c_step"][name]["cs"]["wall"]), "",
            "setReal, doStep, getReal through ctypes")
    for key, sc in res["scenarios"].items():
        section(f"Scenario {sc['fmu']}, {sc['end']:g} s, {sc['points']} points "
                f"(ratio: wall time to the FMU from C)")
        for r in sc["rows"]:
            row(r["peer"], fmt_s(r["wall_s"]), fmt_s(r["cpu_s"]), fmt_ratio(r["ratio"]),
                fmt_dev(r["deviation"]), r["note"])
    for key, case in res.get("stiff", {}).items():
        section(f"Stiff regime: {case['title']} (1 s simulated; deviation: to the FMU's CS "
                "at a 1 ms step)")
        for r in case["rows"]:
            row(r["peer"], fmt_s(r["wall_s"]), fmt_s(r["cpu_s"]), "", fmt_dev(r["deviation"]),
                r["note"])
    section("Build and size")
    b = res["build"]
    row("all FMUs, from scratch (generate, compile, zip)", fmt_s(b["total_s"]), "", "", "",
        f"median of {len(b['totals'])} builds")
    for name, kb in b["size_kb"].items():
        row(f"{name}.fmu", f"{kb:.1f} kB", "", "", "",
            f"binary {b['binary_kb'][name]:.1f} kB; build {b['per_fmu_s'][name]:.2f} s")
    sw = res["sweep"]
    section(f"Sweep: the {WORM_DRIVE.fmu} scenario N times, {sw['swept']} "
            "(ratio: wall time per scenario to that of the largest N)")
    for r in sw["rows"]:
        row(f"N = {r['n']}, {r['threads']} thread{'s' if r['threads'] > 1 else ''}",
            fmt_s(r["wall_s"]), fmt_s(r["cpu_s"]), fmt_ratio(r["linearity"]), "",
            f"{r['per_scenario_us']:.0f} µs per scenario"
            + (f"; speedup to 1 thread {r['speedup']:.2f}x; busy cores (CPU/wall) "
               f"{r['cpu_s'] / r['wall_s']:.2f}" if r["threads"] > 1 else ""))
    section("Targets")
    for t in res["targets"]:
        row(t["target"], t["value"], "", "", "", "met" if t["met"] else "**missed**")
    L.append("")
    for key, sc in res["scenarios"].items():
        L.append(f"Scenario {sc['fmu']}: {sc['title']}; compared: {', '.join(sc['compare'])}; "
                 f"output grid {sc['grid']:g} s.")
    L.append("fmpy runs use the unzipped FMU (no unzip per run) and simulate_fmu's defaults "
             "otherwise (it validates the model description each run). rumoca simulates a "
             "wrapper that instantiates the twin WormGear.FMU.<Name> with the same parameters "
             "and binds its inputs to the same constants. A sweep starts its threads anew, each "
             "scenario is one instantiate-run-free in its thread, all on one loaded library; "
             "the two-thread speedup needs the second core idle, which a shared machine does "
             "not always grant.")
    prof = res.get("profile")
    if prof:
        L += ["", "Where the gear's CS step spends its instructions (callgrind, the step loop only, "
              f"self cost, largest first; {prof['instructions_per_step']:.0f} instructions and "
              f"{prof['evaluations_per_step']:.2f} model evaluations per step):", "",
              "| Function | Share | Instructions per step |", "|---|---|---|"]
        for p in prof["rows"]:
            L.append(f"| {p['function']} | {p['share'] * 100:.1f} % | {p['per_step']:.0f} |")
        L += ["", f"The gear's CS step costs {prof['evaluations_per_step']:.2f} model evaluations: "
              "with the thermal model off its derivatives (E_loss, E_heat, T) do not depend on "
              "its states, so over a step with the inputs held one evaluation and an Euler update "
              "are the exact answer, which the co-simulation solver takes. Of the rest, the "
              f"integrator's own arithmetic takes {prof['integrator_share'] * 100:.0f} % and the "
              f"FMI layer's argument checks in get/set/doStep {prof['fmi_share'] * 100:.0f} % "
              "(reading 11 outputs after every step is most of it)."]
    return "\n".join(L) + "\n"


# ------------------------------------------------------------------ main

def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true",
                        help="tiny sizes (seconds): a smoke test, not a measurement")
    parser.add_argument("--out", type=Path, default=None,
                        help=f"Markdown result file (default {DEFAULT_OUT.relative_to(REPO)}, "
                             f"with --quick {QUICK_OUT.relative_to(REPO)})")
    parser.add_argument("--json", type=Path, default=None, help="also write the raw figures")
    parser.add_argument("--no-profile", action="store_true",
                        help="skip the callgrind profile of the gear step")
    parser.add_argument("--keep", action="store_true", help="keep the work directory")
    args = parser.parse_args(argv)
    sizes = QUICK if args.quick else FULL
    out = args.out or (QUICK_OUT if args.quick else DEFAULT_OUT)
    t_start = time.perf_counter()
    work = Path(tempfile.mkdtemp(prefix="wormgear-bench-"))
    try:
        res = dict(mode="quick" if args.quick else "full", sizes=dataclasses.asdict(sizes),
                   date=datetime.datetime.now().strftime("%Y-%m-%d %H:%M"),
                   command=("python scripts/bench.py --quick" if args.quick
                            else "make bench  (= python scripts/bench.py)"))
        res["machine"] = machine_info()
        log("building the FMUs from scratch")
        res["build"], fmu_dir = build_fmus(work, sizes)
        unzipped = unzip_fmus(fmu_dir, work)
        exe = compile_drivers(work, unzipped)
        models = {n: ModelInfo(n, d) for n, d in unzipped.items()}
        res["outputs"] = {n: m.outputs for n, m in models.items()}
        res["c_step"] = c_per_step(exe, models, sizes)
        res["fmpy_step"] = fmpy_per_step(models, sizes)
        res["scenarios"] = {sc.key: peers(sc, exe, models, sizes, work) for sc in SCENARIOS}
        res["stiff"] = stiff(exe, models, sizes, work)
        res["sweep"] = sweep(exe, models, sizes)
        res["targets"] = targets(res)
        gear_missed = not all(t["met"] for t in res["targets"][:2])
        res["profile"] = None
        if not args.quick and not args.no_profile and gear_missed:
            res["profile"] = profile_gear_step(exe, models, work)
        ratios = [r[k]["wall"] / r[k]["cpu"] for r in res["c_step"].values()
                  for k in ("cs", "floor", "me") if r[k]["cpu"] > 0]
        res["wall_cpu"] = median(ratios)
        res["load_end"] = os.getloadavg()[0]
        res["elapsed_s"] = time.perf_counter() - t_start
        text = render(res)
    finally:
        if args.keep:
            log(f"work directory kept: {work}")
        else:
            shutil.rmtree(work, ignore_errors=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(res, indent=1, default=str))
    print(text)
    log(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
