"""Calibration: fit chosen parameters of an FMU to measured runs (`wormgear fit`).

Each measured run is a CSV of time series (a 'time' column, the inputs the rig applied and
the outputs it measured, optionally a '# units:' row as our result files have), tied to a
scenario that supplies the FMU and the fixed parameters. The model is evaluated by
simulating the FMU over each run exactly as `wormgear simulate` does (scenarios.simulate,
the run's inputs from its CSV), and the parameters are found by bounded nonlinear least
squares (scipy.optimize.least_squares) on the residuals (simulated - measured)/sigma of the
chosen channels. The Jacobian comes from forward differences, its columns simulated in
parallel (local processes, or a Dask scheduler). The report gives estimates, standard
errors, 95 % intervals and the correlation matrix from the Jacobian at the optimum, the
residual statistics per run and channel, and warnings where a parameter is not
identifiable from the data.
"""
from __future__ import annotations

import dataclasses
import hashlib
import math
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from .errors import UserError
from . import scenarios as sc

LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")
# relative forward-difference step: the FMUs integrate to 1e-10 by default, so a step of
# 1e-6 leaves about 1e-4 of relative error in a Jacobian column
FD_STEP = 1e-6


# the parameters' valid ranges (docs/physics.md) where the FMU declares none: the default
# bounds of a fit, so that it never steps where the FMU would refuse the run
RANGES = {"eta_WG": (1e-6, 1.0), "eta_GW": (-1.0, 1.0), "k": (1e-9, math.inf),
          "mu_SC": (0.0, math.inf), "mu_WC": (0.0, math.inf), "p_th": (1e-12, math.inf),
          "C_th": (1e-9, math.inf), "ratio": (1e-9, math.inf), "J_P": (1e-12, math.inf),
          "J_S": (1e-12, math.inf), "J_C": (1e-12, math.inf), "J_L": (1e-12, math.inf),
          "J_R": (1e-12, math.inf), "alpha": (1e-9, math.pi / 2 - 1e-9),
          "lambda": (1e-9, math.pi / 2 - 1e-9), "T_start": (1e-9, math.inf)}


@dataclasses.dataclass
class FitParameter:
    name: str
    start: float
    lower: float = -math.inf
    upper: float = math.inf


@dataclasses.dataclass
class Channel:
    name: str
    sigma: float | None = None   # the channel's noise level (its unit); None: estimated


@dataclasses.dataclass
class Run:
    path: Path
    scenario: sc.Scenario        # with the run's inputs and stop time
    time: np.ndarray
    measured: dict               # channel -> values at `time`


@dataclasses.dataclass
class FitResult:
    parameters: list[FitParameter]
    estimate: np.ndarray
    standard_error: np.ndarray
    interval: np.ndarray         # (p, 2): 95 %
    correlation: np.ndarray
    residual_stats: list[dict]   # per run and channel
    warnings: list[str]
    simulations: int
    cost: float
    status: str
    sigma_estimated: bool
    runs: list[Run]
    channels: list[Channel]
    simulated: list[dict]        # per run: channel -> values at its times (at the optimum)

    def values(self) -> dict:
        return {p.name: float(v) for p, v in zip(self.parameters, self.estimate)}


# ------------------------------------------------------------------------ the command line

def parse_parameter(text: str, model: sc.FmuModel, scenario: sc.Scenario) -> FitParameter:
    """NAME, NAME=START or NAME=START:LOWER:UPPER (SI units); the start defaults to the
    scenario's value or the FMU's, the bounds to the parameter's valid range."""
    name, _, spec = text.partition("=")
    name = name.strip()
    v = model.variables.get(name)
    if v is None:
        raise model.unknown_name_error(name, "parameter")
    if v.causality != "parameter" or v.type not in ("Real", "Float64"):
        raise UserError(f"--fit {name}: not a parameter the fit can tune (it must be a Real "
                        f"parameter of {model.name}; {name} is a {v.type} {v.causality})")
    lower, upper = RANGES.get(name.split("[")[0], (-math.inf, math.inf))
    if getattr(v, "min", None) is not None:
        lower = float(v.min)
    if getattr(v, "max", None) is not None:
        upper = float(v.max)
    parts = [s.strip() for s in spec.split(":")] if spec else []
    if len(parts) not in (0, 1, 3):
        raise UserError(f"--fit {text}: expected NAME, NAME=START or NAME=START:LOWER:UPPER")
    try:
        numbers = [float(x) for x in parts]
    except ValueError:
        raise UserError(f"--fit {text}: START, LOWER and UPPER must be numbers (SI units)") from None
    if numbers:
        start = numbers[0]
    else:
        start = float(model.start_values({name: scenario.parameters[name]})[name]) \
            if name in scenario.parameters else float(model.default(name))
    if len(numbers) == 3:
        lower, upper = numbers[1], numbers[2]
    if not (lower < upper):
        raise UserError(f"--fit {name}: the lower bound {lower:g} must be below the upper {upper:g}")
    if not (lower <= start <= upper):
        raise UserError(f"--fit {name}: the start value {start:g} is outside its bounds "
                        f"[{lower:g}, {upper:g}]")
    return FitParameter(name, start, lower, upper)


def parse_channel(text: str, model: sc.FmuModel) -> Channel:
    """NAME or NAME:SIGMA (the channel's noise, standard deviation, in its unit)."""
    name, _, sigma = text.partition(":")
    name = name.strip()
    v = model.variables.get(name)
    if v is None:
        raise model.unknown_name_error(name, "output")
    if v.causality != "output":
        raise UserError(f"--channel {name}: a measured channel must be an output of {model.name} "
                        f"({name} is a {v.causality})")
    if not sigma:
        return Channel(name)
    try:
        s = float(sigma)
    except ValueError:
        raise UserError(f"--channel {text}: SIGMA must be a number > 0 (the noise level)") from None
    if not (s > 0 and math.isfinite(s)):
        raise UserError(f"--channel {text}: SIGMA must be a number > 0 (the noise level)")
    return Channel(name, s)


def load_run(path: Path, scenario: sc.Scenario, model: sc.FmuModel, channels: list[Channel]) -> Run:
    """A measured run: its inputs (the columns that are inputs of the FMU) drive the
    simulation, its channels are compared; bad files get one-line errors."""
    path = Path(path)
    inputs = sc.inputs_from_csv(model, path)        # checks names, time, its first row
    table = sc.read_csv(path)
    t = np.asarray(table["time"], float)
    if len(t) < 2 or np.any(np.diff(t) <= 0):
        raise UserError(f"measured run {path}: 'time' must increase strictly (a measured run "
                        "has one row per sample)")
    measured = {}
    for ch in channels:
        if ch.name not in table:
            raise UserError(f"measured run {path}: no column '{ch.name}' (its columns: "
                            f"{', '.join(n for n in table if n not in ('units', 'metadata'))})")
        unit = table["units"].get(ch.name, "")
        declared = model.variables[ch.name].unit or ""
        if unit and declared and unit != declared:
            raise UserError(f"measured run {path}, column '{ch.name}': unit '{unit}', but "
                            f"{model.name}.{ch.name} is in '{declared}'")
        values = np.asarray(table[ch.name], float)
        if not np.all(np.isfinite(values)):
            raise UserError(f"measured run {path}, column '{ch.name}': every value must be finite")
        measured[ch.name] = values
    if t[0] < 0:
        raise UserError(f"measured run {path}: time starts at {t[0]:g} s, before the run (t = 0)")
    inputs = {n: _without_collinear_rows(spec) for n, spec in inputs.items()}
    run_scenario = scenario.replace(inputs={**scenario.inputs, **inputs}, inputs_file=None,
                                    stop_time=float(t[-1]), outputs=[c.name for c in channels],
                                    sweep=None)
    return Run(path, run_scenario, t, measured)


def _without_collinear_rows(spec: dict) -> dict:
    """The same piecewise-linear input with the rows that lie on the line through their
    neighbours left out (a rig's held or ramped torque sampled at 1 kHz is a few rows):
    the simulation interpolates it alike and much faster."""
    t, v = np.asarray(spec["time"], float), np.asarray(spec["value"], float)
    if len(t) < 3:
        return spec
    dt0, dt1 = t[1:-1] - t[:-2], t[2:] - t[1:-1]
    # keep a row where the slope changes, and both rows of a repeated time (a step)
    cross = (v[1:-1] - v[:-2]) * dt1 - (v[2:] - v[1:-1]) * dt0
    scale = 1e-12 * (np.abs(v).max() + 1e-300) * (t[-1] - t[0])
    keep = np.r_[True, (np.abs(cross) > scale) | (dt0 == 0) | (dt1 == 0), True]
    return {"time": t[keep].tolist(), "value": v[keep].tolist()}


# ------------------------------------------------------------------------ simulation

_MODELS: dict = {}
_STEPPERS: dict = {}


class Stepper:
    """One run's Co-Simulation as `wormgear simulate` runs it through fmpy (its call
    sequence, start values, tolerance, regular steps of the scenario's step, inputs set at
    the start of each step, linear between the table's rows), with the instance kept and
    reset between simulations and the inputs interpolated once. Only for inputs without
    steps (no repeated row time), which is what a measured run gives; anything else takes
    scenarios.simulate."""

    def __init__(self, model: sc.FmuModel, scenario: sc.Scenario, channels: list[str]):
        from fmpy.fmi2 import FMU2Slave
        self.model, self.scenario, self.channels = model, scenario, channels
        self.base_start, signals, _ = sc.prepare(model, scenario)
        md = model.md
        self.steps = int(round(scenario.stop_time / scenario.step))
        self.grid = np.arange(self.steps + 1) * scenario.step
        names = [n for n in signals.dtype.names if n != "time"]
        self.input_vrs = [model.variables[n].valueReference for n in names]
        self.inputs = np.column_stack([np.interp(self.grid, signals["time"], signals[n]) for n in names]) \
            if names else np.zeros((len(self.grid), 0))
        self.output_vrs = [model.variables[c].valueReference for c in channels]
        self.tolerance = scenario.rtol if scenario.rtol is not None else (
            float(md.defaultExperiment.tolerance) if md.defaultExperiment and md.defaultExperiment.tolerance else None)
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=model.unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fit")
        self.fmu.instantiate()
        self.fresh = True
        self._input_rows = None

    @staticmethod
    def applies(scenario: sc.Scenario, model: sc.FmuModel) -> bool:
        if scenario.fmi_type != "CoSimulation" or not model.md.fmiVersion.startswith("2"):
            return False
        signals = sc.prepare(model, scenario)[1]
        return signals is None or bool(np.all(np.diff(signals["time"]) > 0))

    def run(self, values: dict) -> np.ndarray:
        from fmpy.fmi1 import FMICallException
        from fmpy.simulation import (apply_start_values, settable_in_initialization_mode,
                                     settable_in_instantiated)
        f, md = self.fmu, self.model.md
        if not self.fresh:
            f.reset()
        self.fresh = False
        start = {**self.base_start, **self.model.start_values(dict(values))}
        try:
            f.setupExperiment(tolerance=self.tolerance, startTime=0.0, stopTime=self.scenario.stop_time)
            rest = apply_start_values(f, md, start, settable=settable_in_instantiated)
            f.enterInitializationMode()
            apply_start_values(f, md, rest, settable=settable_in_initialization_mode)
            if self.input_vrs:
                f.setReal(self.input_vrs, self.inputs[0].tolist())
            f.exitInitializationMode()
            out = self._steps()
        except FMICallException as e:
            raise UserError(f"{self.model.name} refused the run: {e}") from None
        if out is None:      # a step refused: the run again through fmpy, for the FMU's words
            self.fresh = True
            self.fmu.reset()
            sc.simulate(self.model, self.scenario, dict(values))
            raise UserError(f"{self.model.name} refused a step of the run")
        return out

    def _steps(self) -> np.ndarray | None:
        """The step loop on the library's own functions, arrays made once (this loop is the
        fit's cost: fmpy's checked wrappers would double it); None where a call fails."""
        from ctypes import POINTER, c_double, c_int, c_size_t, c_uint, c_void_p
        lib, c = self.fmu.dll, self.fmu.component
        set_real, get_real, do_step = lib.fmi2SetReal, lib.fmi2GetReal, lib.fmi2DoStep
        for fn in (set_real, get_real):
            fn.argtypes, fn.restype = [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double)], c_int
        do_step.argtypes, do_step.restype = [c_void_p, c_double, c_double, c_int], c_int
        n_in, n_out = len(self.input_vrs), len(self.output_vrs)
        vr_in, vr_out = (c_uint * max(n_in, 1))(*self.input_vrs), (c_uint * n_out)(*self.output_vrs)
        if self._input_rows is None:        # pointers to every row, made once per run
            self._inputs_c = np.ascontiguousarray(self.inputs, dtype=float)
            self._input_rows = [self._inputs_c[k].ctypes.data_as(POINTER(c_double))
                                for k in range(len(self._inputs_c))]
            self._out = np.empty((self.steps + 1, n_out))
            self._out_rows = [self._out[k].ctypes.data_as(POINTER(c_double))
                              for k in range(self.steps + 1)]
        out, rows = self._out, self._out_rows
        grid = self.grid.tolist()
        if get_real(c, vr_out, n_out, rows[0]) > 1:
            return None
        for k in range(self.steps):
            if n_in and set_real(c, vr_in, n_in, self._input_rows[k]) > 1:
                return None
            if do_step(c, grid[k], grid[k + 1] - grid[k], 1) > 1:
                return None
            if get_real(c, vr_out, n_out, rows[k + 1]) > 1:
                return None
        return out.copy()


def simulate_run(fmu: str, scenario: sc.Scenario, times: np.ndarray, channels: list[str],
                 values: dict) -> dict | str:
    """The run's channels at its measured times with the parameters `values` (anywhere: a
    worker process or a Dask worker); a refused run gives its message instead."""
    try:
        model = _MODELS.get(fmu)
        if model is None:
            model = _MODELS[fmu] = (sc.FmuModel.from_bytes(fmu) if isinstance(fmu, bytes)
                                    else sc.FmuModel.open(fmu))
        key = hashlib.sha1(repr((fmu if isinstance(fmu, str) else len(fmu), scenario,
                                 channels)).encode()).hexdigest()
        stepper = _STEPPERS.get(key)
        if stepper is None and Stepper.applies(scenario, model):
            stepper = _STEPPERS[key] = Stepper(model, scenario, channels)
        if stepper is not None:
            table = stepper.run(values)
            return {c: np.interp(times, stepper.grid, table[:, i]) for i, c in enumerate(channels)}
        result = sc.simulate(model, scenario, dict(values))
    except UserError as e:
        return str(e)
    t = result.data["time"]
    keep = np.r_[np.diff(t) > 0, True]        # the row after an event where one repeats
    return {c: np.interp(times, t[keep], result.data[c][keep]) for c in channels}


def _task(args):
    return simulate_run(*args)


class Evaluator:
    """Simulates every run at many parameter vectors at once: in local processes (jobs),
    in this process (jobs = 1), or on a Dask scheduler."""

    def __init__(self, fmu_path: Path, runs: list[Run], channels: list[Channel],
                 names: list[str], jobs: int | None = None, scheduler: str | None = None):
        self.fmu = str(fmu_path)
        self.runs, self.names = runs, names
        self.channel_names = [c.name for c in channels]
        self.jobs = jobs or os.cpu_count() or 1
        self.simulations = 0
        self._pool = self._client = self._cluster = None
        if scheduler:
            try:
                from distributed import Client, LocalCluster
            except ImportError:
                raise UserError("--scheduler needs Dask distributed: pip install "
                                "'wormgear[dask]'") from None
            if scheduler == "local":
                self._cluster = LocalCluster(n_workers=self.jobs, threads_per_worker=1,
                                             processes=True, dashboard_address=None)
                self._client = Client(self._cluster)
            else:
                try:
                    self._client = Client(scheduler, timeout="10s")
                except (OSError, TimeoutError, ValueError) as e:
                    raise UserError(f"cannot reach the Dask scheduler at {scheduler} ({e}); "
                                    "or use --scheduler local") from None
            self._blob = self._client.scatter(Path(fmu_path).read_bytes(), broadcast=True)
        elif self.jobs > 1:
            self._pool = ProcessPoolExecutor(self.jobs)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()

    def simulate(self, vectors: list[np.ndarray]) -> list[list[dict]]:
        """For each parameter vector, the simulated channels of every run."""
        tasks = [(self.fmu, run.scenario, run.time, self.channel_names,
                  dict(zip(self.names, map(float, x)))) for x in vectors for run in self.runs]
        self.simulations += len(tasks)
        if self._client is not None:
            futures = [self._client.submit(simulate_run, self._blob, *t[1:], pure=False) for t in tasks]
            out = self._client.gather(futures)
        elif self._pool is not None and len(tasks) > 1:
            out = list(self._pool.map(_task, tasks))
        else:
            out = [simulate_run(*t) for t in tasks]
        for o, t in zip(out, tasks):
            if isinstance(o, str):
                values = ", ".join(f"{k} = {v:.6g}" for k, v in t[4].items())
                raise UserError(f"the FMU refused the run {t[1].name} at {values}:\n  {o}")
        n = len(self.runs)
        return [out[i * n:(i + 1) * n] for i in range(len(vectors))]


# ------------------------------------------------------------------------ the fit

def _scales(runs: list[Run], channels: list[Channel]) -> dict:
    """Each channel's sigma: given, or a first guess from the data (its spread) that the
    fit replaces by the residuals' own."""
    out = {}
    for ch in channels:
        if ch.sigma is not None:
            out[ch.name] = ch.sigma
        else:
            spread = np.concatenate([r.measured[ch.name] for r in runs])
            out[ch.name] = float(np.std(spread)) or 1.0
    return out


def _residual_vector(runs, simulated, channels, sigma) -> np.ndarray:
    return np.concatenate([(sim[c.name] - run.measured[c.name]) / sigma[c.name]
                           for run, sim in zip(runs, simulated) for c in channels])


def fit(fmu_path: Path, runs: list[Run], parameters: list[FitParameter], channels: list[Channel],
        loss: str = "linear", starts: int = 1, jobs: int | None = None,
        scheduler: str | None = None, seed: int = 0, max_evaluations: int = 100) -> FitResult:
    """Bounded least squares over the runs; the best of `starts` starts (the first is the
    given one, the others drawn in the bounds, or within a factor 2 of it where unbounded)."""
    from scipy.optimize import least_squares
    if loss not in LOSSES:
        raise UserError(f"--loss {loss}: one of {', '.join(LOSSES)}")
    if not runs or not parameters or not channels:
        raise UserError("a fit needs at least one measured run, one parameter and one channel")
    names = [p.name for p in parameters]
    lower = np.array([p.lower for p in parameters])
    upper = np.array([p.upper for p in parameters])
    sigma = _scales(runs, channels)
    evaluator = Evaluator(fmu_path, runs, channels, names, jobs, scheduler)
    cache: dict = {}      # the last point's residuals, simulated runs and Jacobian

    def residuals(x):
        key = tuple(x)
        if cache.get("x") != key:
            cache.clear()
            cache["x"] = key
            cache["simulated"] = evaluator.simulate([x])[0]
            cache["f"] = _residual_vector(runs, cache["simulated"], channels, sigma)
        return cache["f"]

    def jacobian(x):
        f0 = residuals(x)
        if "J" in cache:
            return cache["J"]
        steps = []
        for j in range(len(x)):
            span = upper[j] - lower[j]
            h = FD_STEP * max(abs(x[j]), 1e-3 * span if math.isfinite(span) else 1.0)
            if x[j] + h > upper[j]:
                h = -h                       # stay inside the bounds
            steps.append(h)
        shifted = [x + np.eye(len(x))[j] * steps[j] for j in range(len(x))]
        columns = evaluator.simulate(shifted)
        cache["J"] = np.column_stack([(_residual_vector(runs, sim, channels, sigma) - f0) / steps[j]
                                      for j, sim in enumerate(columns)])
        return cache["J"]

    rng = np.random.default_rng(seed)
    x0s = [np.array([p.start for p in parameters])]
    for _ in range(max(0, starts - 1)):
        lo = np.where(np.isfinite(lower), lower, x0s[0] / 2 - 1e-3)
        hi = np.where(np.isfinite(upper), upper, x0s[0] * 2 + 1e-3)
        x0s.append(np.minimum(np.maximum(rng.uniform(lo, hi), lower), upper))
    try:
        best = None
        for x0 in x0s:
            sol = least_squares(residuals, x0, jac=jacobian, bounds=(lower, upper), loss=loss,
                                x_scale="jac", max_nfev=max_evaluations, method="trf")
            if best is None or sol.cost < best.cost:
                best = sol
        x = best.x
        f = residuals(x)
        J = jacobian(x)                  # at the optimum, computed already where it stopped
        simulated = cache["simulated"]
    finally:
        evaluator.close()
    return _summarize(parameters, runs, channels, sigma, x, f, J, simulated, best,
                      evaluator.simulations)


def _summarize(parameters, runs, channels, sigma, x, f, J, simulated, sol, simulations) -> FitResult:
    from scipy import stats
    m, p = len(f), len(x)
    given = all(c.sigma is not None for c in channels)
    dof = max(m - p, 1)
    scale = 1.0 if given else float(f @ f) / dof     # estimated noise: the residuals' own
    warnings = []
    # the covariance from the Jacobian at the optimum, by its singular values (a parameter
    # the data cannot see has a singular value near 0)
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    cond = s[0] / s[-1] if s[-1] > 0 else math.inf
    tiny = s <= s[0] * 1e-10 if s[0] > 0 else np.ones_like(s, bool)
    inv = np.where(tiny, 0.0, 1.0 / np.where(tiny, 1.0, s) ** 2)
    cov = (Vt.T * inv) @ Vt * scale
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    if np.any(tiny):
        se = np.where(np.abs(Vt[tiny]).max(axis=0) > 1e-3, math.inf, se)
    t95 = float(stats.t.ppf(0.975, dof)) if not given else float(stats.norm.ppf(0.975))
    interval = np.column_stack([x - t95 * se, x + t95 * se])
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    corr[~np.isfinite(corr)] = np.nan
    np.fill_diagonal(corr, 1.0)
    names = [q.name for q in parameters]
    if cond > 1e8:
        warnings.append(f"the Jacobian is near singular (condition number {cond:.3g}): the data "
                        "cannot tell some combination of the parameters apart")
    for i, q in enumerate(parameters):
        on_bound = bool(np.isclose(x[i], q.lower) or np.isclose(x[i], q.upper))
        width = q.upper - q.lower
        # blind: no finite error, an interval wider than the bounds allow, or (off the
        # bounds) an error larger than the value itself
        blind = (not math.isfinite(se[i]) or (math.isfinite(width) and 2 * t95 * se[i] > width)
                 or (not on_bound and se[i] > max(abs(x[i]), abs(q.start))))
        if blind:
            hint = (" (eta_GW acts only where the sun back-drives the worm)" if q.name == "eta_GW"
                    else " (eta_WG acts only where the worm drives)" if q.name == "eta_WG" else "")
            warnings.append(f"{q.name} is not identifiable from these runs (standard error "
                            f"{se[i]:.3g} against an estimate of {x[i]:.6g}): give runs in which "
                            f"it acts{hint}")
        elif interval[i, 0] < q.lower or interval[i, 1] > q.upper:
            warnings.append(f"{q.name}: its 95 % interval [{interval[i, 0]:.6g}, {interval[i, 1]:.6g}] "
                            f"reaches beyond its bounds [{q.lower:g}, {q.upper:g}]")
        if on_bound:
            warnings.append(f"{q.name} ended on a bound ({x[i]:.6g}): the optimum may lie beyond it")
        for j in range(i + 1, p):
            if np.isfinite(corr[i, j]) and abs(corr[i, j]) > 0.98:
                warnings.append(f"{q.name} and {names[j]} are correlated {corr[i, j]:+.3f}: the "
                                "runs determine a combination of them better than each")
    stats_rows = []
    for run, sim in zip(runs, simulated):
        for c in channels:
            r = sim[c.name] - run.measured[c.name]
            stats_rows.append(dict(run=run.path.name, channel=c.name, samples=len(r),
                                   rms=float(np.sqrt(np.mean(r ** 2))), mean=float(np.mean(r)),
                                   max_abs=float(np.max(np.abs(r))),
                                   sigma=float(sigma[c.name] * (1.0 if given else math.sqrt(scale)))))
    if given:
        chi2 = float(f @ f) / dof
        if chi2 > 2.0:
            warnings.append(f"the residuals are {math.sqrt(chi2):.3g} times the given noise: the "
                            "model does not reproduce the rig within its noise (model-form error, "
                            "or the noise levels are too small); the standard errors, which "
                            "assume that noise, are too small by about that factor")
    return FitResult(list(parameters), x, se, interval, corr, stats_rows, warnings, simulations,
                     float(sol.cost), sol.message, not given, runs, list(channels), simulated)


# ------------------------------------------------------------------------ outputs

def report_text(result: FitResult, fmu_name: str) -> str:
    lines = [f"# Fit of {fmu_name}", "",
             f"{len(result.runs)} run(s), {sum(len(r.time) for r in result.runs)} samples per "
             f"channel in all; {result.simulations} simulations; optimizer: {result.status}", "",
             "| parameter | estimate | standard error | 95 % interval | bounds |",
             "|---|---|---|---|---|"]
    for q, x, se, (lo, hi) in zip(result.parameters, result.estimate, result.standard_error,
                                 result.interval):
        lines.append(f"| {q.name} | {x:.8g} | {se:.3g} | [{lo:.6g}, {hi:.6g}] | [{q.lower:g}, {q.upper:g}] |")
    names = [q.name for q in result.parameters]
    lines += ["", "Correlation:", "", "| | " + " | ".join(names) + " |",
              "|---|" + "---|" * len(names)]
    for i, n in enumerate(names):
        lines.append(f"| {n} | " + " | ".join(f"{v:+.3f}" for v in result.correlation[i]) + " |")
    lines += ["", "Residuals (simulated - measured):", "",
              "| run | channel | samples | rms | mean | max abs | noise (sigma) |",
              "|---|---|---|---|---|---|---|"]
    for r in result.residual_stats:
        lines.append(f"| {r['run']} | {r['channel']} | {r['samples']} | {r['rms']:.4g} | "
                     f"{r['mean']:+.4g} | {r['max_abs']:.4g} | {r['sigma']:.4g}"
                     f"{' (estimated)' if result.sigma_estimated else ''} |")
    lines += [""] + ([f"**Warning**: {w}" for w in result.warnings] or ["No warnings."])
    return "\n".join(lines) + "\n"


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(type(v))


def write_scenario(result: FitResult, base: sc.Scenario, path: Path) -> None:
    """The fitted parameters as a scenario file for `wormgear simulate`: the base scenario
    with them, driven by the first run's inputs (its CSV, by a path relative to the file)."""
    path = Path(path)
    run = result.runs[0]
    params = {**base.parameters, **result.values()}
    try:
        inputs_file = os.path.relpath(run.path.resolve(), path.resolve().parent)
    except ValueError:                       # another drive (Windows)
        inputs_file = str(run.path.resolve())
    lines = [f"# fitted by `wormgear fit` to {', '.join(r.path.name for r in result.runs)}",
             f"name = {_toml_value(base.name + '-fitted')}",
             f"description = {_toml_value('Parameters fitted to measured runs: ' + ', '.join(f'{k} = {v:.8g}' for k, v in result.values().items()))}",
             f"fmu = {_toml_value(base.fmu)}",
             f"stop_time = {float(run.time[-1])!r}", f"step = {base.step!r}",
             f"fmi_type = {_toml_value(base.fmi_type)}",
             f"inputs_file = {_toml_value(inputs_file)}"]
    if base.rtol is not None:
        lines.append(f"rtol = {base.rtol!r}")
    lines += ["", "[parameters]"] + [f"{k} = {_toml_value(v)}" for k, v in params.items()]
    constant = {k: v for k, v in base.inputs.items() if not isinstance(v, dict)}
    if constant:
        lines += ["", "[inputs]"] + [f"{k} = {_toml_value(v)}" for k, v in constant.items()]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")


def plot(result: FitResult, path: Path) -> None:
    """Measured against simulated, and the residuals, per run and channel."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = [(run, sim, c) for run, sim in zip(result.runs, result.simulated) for c in result.channels]
    fig, axes = plt.subplots(len(rows), 2, figsize=(11, 2.6 * len(rows)), squeeze=False)
    for (run, sim, c), (a, b) in zip(rows, axes):
        a.plot(run.time, run.measured[c.name], ".", ms=2, label="measured")
        a.plot(run.time, sim[c.name], "-", lw=1.2, label="fitted model")
        a.set_title(f"{run.path.name}: {c.name}", fontsize=9)
        a.legend(fontsize=8)
        b.plot(run.time, sim[c.name] - run.measured[c.name], ".", ms=2)
        b.axhline(0.0, color="k", lw=0.6)
        b.set_title(f"residual {c.name} (simulated - measured)", fontsize=9)
        b.set_xlabel("time [s]")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
