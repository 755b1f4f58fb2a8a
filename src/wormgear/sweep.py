"""Sweeps: one scenario run many times over a parameter grid or random samples.

Each run is a full scenario simulation with some parameters (or constant inputs)
replaced; its row in the results table holds the values it ran with and the metrics of
`scenarios.metrics` (every recorded variable at the end, bias ratio while slipping, ...).

Where the runs go:
- `jobs=1`: in this process, one after the other;
- `jobs>1`: a pool of local worker processes (default: one per core);
- `scheduler="local"`: a Dask LocalCluster with `jobs` single-threaded workers;
- `scheduler="tcp://host:8786"`: an existing Dask scheduler. Its workers need WormGear
  installed (`pip install -e .` of this repository); the FMU travels with the tasks, so
  they need no access to this machine's files.
A run the FMU refuses becomes a row with status "error: <the FMU's message>"; the sweep
goes on.
"""
from __future__ import annotations

import dataclasses
import itertools
import math
import os
import re
import sys
import time
from pathlib import Path

import numpy as np

from .errors import UserError

AXIS = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])?)\s*=\s*(.+?)(?:\s+([A-Za-z][A-Za-z./0-9]*))?\s*$")


@dataclasses.dataclass
class Axis:
    name: str                # FMU variable name
    unit: str | None         # unit the values are given in (None: the FMU's own unit)
    values: list | None = None        # grid values
    low: float | None = None          # random range
    high: float | None = None
    log: bool = False

    @property
    def column(self) -> str:
        return f"{self.name} [{self.unit}]" if self.unit else self.name

    def fmu_value(self, value):
        return f"{value} {self.unit}" if self.unit else value


@dataclasses.dataclass
class Design:
    axes: list
    cases: list              # one dict per run: axis column -> value as given
    kind: str                # "grid" or "random"

    @property
    def columns(self) -> list[str]:
        return [a.column for a in self.axes]

    def overrides(self, case: dict) -> dict:
        return {a.name: a.fmu_value(case[a.column]) for a in self.axes}


def _number_or_text(text: str):
    try:
        return float(text)
    except ValueError:
        return text.strip()


def parse_axis(text: str, random: bool = False) -> Axis:
    """NAME=START:STOP:N | NAME=A,B,C (grid) or NAME=LOW:HIGH[:log] (random);
    a trailing unit gives the values in a display unit of the FMU: "lambda=5:30:6 deg"."""
    m = AXIS.match(text)
    flag = "--random" if random else "--grid"
    example = "eta_GW=0.3:0.7" if random else "k=0.04:0.12:5 or ratio=3,4,5"
    if not m:
        raise UserError(f"{flag} {text!r}: write NAME=VALUES, e.g. {example}")
    name, spec, unit = m.group(1), m.group(2).strip(), m.group(3)
    if random:
        parts = spec.split(":")
        try:
            if len(parts) not in (2, 3) or (len(parts) == 3 and parts[2] != "log"):
                raise ValueError
            low, high = float(parts[0]), float(parts[1])
        except ValueError:
            raise UserError(f"--random {text!r}: write NAME=LOW:HIGH or NAME=LOW:HIGH:log") from None
        if not high > low or (len(parts) == 3 and low <= 0):
            raise UserError(f"--random {text!r}: need HIGH > LOW (and LOW > 0 for log)")
        return Axis(name, unit, low=low, high=high, log=len(parts) == 3)
    if ":" in spec:
        try:
            start, stop, n = spec.split(":")
            values = list(np.linspace(float(start), float(stop), int(n)))
            if int(n) < 1:
                raise ValueError
        except ValueError:
            raise UserError(f"--grid {text!r}: write NAME=START:STOP:N (N points, ends "
                            "included) or NAME=A,B,C") from None
        # 12 digits: the grid a user means (0.4), not linspace's round-off (0.39999999999999997)
        return Axis(name, unit, values=[float(f"{v:.12g}") for v in values])
    return Axis(name, unit, values=[_number_or_text(v) for v in spec.split(",") if v.strip()])


def grid_design(axes: list[Axis]) -> Design:
    if not axes:
        raise UserError("a sweep needs at least one --grid or --random axis")
    cases = [dict(zip([a.column for a in axes], combo))
             for combo in itertools.product(*[a.values for a in axes])]
    return Design(axes, cases, "grid")


def random_design(axes: list[Axis], samples: int, seed: int | None) -> Design:
    if samples < 1:
        raise UserError("--samples must be at least 1")
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(samples):
        case = {}
        for a in axes:
            if a.log:
                case[a.column] = float(math.exp(rng.uniform(math.log(a.low), math.log(a.high))))
            else:
                case[a.column] = float(rng.uniform(a.low, a.high))
        cases.append(case)
    return Design(axes, cases, "random")


def design_from_scenario(spec: dict, samples: int | None = None, seed: int | None = None) -> Design:
    """The [sweep] table of a scenario file: grid = {name = [values] or "a:b:n"},
    random = {name = [low, high]}, samples, seed."""
    unknown = set(spec) - {"grid", "random", "samples", "seed"}
    if unknown:
        raise UserError(f"[sweep]: unknown key(s) {', '.join(sorted(unknown))}; allowed: grid, "
                        "random, samples, seed")
    if "grid" in spec and "random" in spec:
        raise UserError("[sweep]: give either grid or random, not both")
    if "grid" in spec:
        axes = []
        for name, values in spec["grid"].items():
            text = values if isinstance(values, str) else ",".join(str(v) for v in values)
            axes.append(parse_axis(f"{name}={text}"))
        return grid_design(axes)
    if "random" in spec:
        axes = [parse_axis(f"{n}={lo}:{hi}" + (":log" if len(r) > 2 and r[2] == "log" else ""), random=True)
                for n, r in spec["random"].items() for lo, hi in [r[:2]]]
        return random_design(axes, samples or int(spec.get("samples", 20)),
                             seed if seed is not None else spec.get("seed"))
    raise UserError("[sweep] needs a grid or a random table")


# --------------------------------------------------------------------------- one run

def run_case(fmu_ref, scenario, overrides: dict, index: int) -> dict:
    """One sweep run, anywhere (worker process or Dask worker); never raises."""
    from .scenarios import FmuModel, metrics, simulate
    t0 = time.perf_counter()
    try:
        model = FmuModel.from_bytes(fmu_ref) if isinstance(fmu_ref, bytes) else FmuModel.open(fmu_ref)
        result = simulate(model, scenario, overrides)
        row = {"run": index, "status": "ok", **metrics(result)}
    except UserError as e:
        messages = getattr(e, "fmu_messages", None) or [str(e)]
        row = {"run": index, "status": "error: " + " | ".join(messages)}
    except Exception as e:  # a worker must always answer with a row
        row = {"run": index, "status": f"error: {type(e).__name__}: {e}"}
    row["seconds"] = time.perf_counter() - t0
    return row


# --------------------------------------------------------------------------- execution

def _progress(total: int, enabled: bool, desc: str):
    from tqdm import tqdm
    return tqdm(total=total, desc=desc, unit="run", disable=not enabled, file=sys.stderr,
                dynamic_ncols=True)


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep: `rows` holds the runs that finished (sorted by run index)."""

    def __init__(self, rows: list[dict], total: int):
        super().__init__(f"{len(rows)} of {total} runs finished")
        self.rows, self.total = rows, total


def _ignore_sigint() -> None:
    # a worker leaves Ctrl-C to the sweep, which stops the pool at once
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_task(args) -> dict:
    return run_case(*args)


def case_key(design: Design, row: dict) -> tuple:
    """What identifies a run across tables: its values on the design's axes."""
    return tuple(float(row[c]) if isinstance(row[c], (int, float)) else str(row[c])
                 for c in design.columns)


def run_sweep(scenario, fmu_path: Path, design: Design, jobs: int | None = None,
              scheduler: str | None = None, progress: bool = True,
              connect_timeout: float = 10.0, done: list[dict] | None = None) -> list[dict]:
    """Run every case of the design but those of `done` (rows of an earlier table, matched
    by their axis values, kept as they are); rows sorted by run index. Ctrl-C stops the runs
    at once and raises SweepInterrupted with the rows that finished."""
    from .scenarios import FmuModel, prepare
    model = FmuModel.open(fmu_path)
    earlier = {case_key(design, r): r for r in done or []}
    tasks, rows = [], {}
    for i, case in enumerate(design.cases):
        key = case_key(design, case)
        if key in earlier:
            rows[i] = {**earlier.pop(key), "run": i}
            continue
        overrides = design.overrides(case)
        prepare(model, scenario, overrides)  # names, units, enum items: fail before running
        tasks.append((i, case, overrides))
    jobs = jobs or os.cpu_count() or 1

    def table() -> list[dict]:
        return [{"run": i, **design.cases[i], **{k: v for k, v in rows[i].items() if k != "run"}}
                for i in sorted(rows)]

    try:
        with _progress(len(tasks), progress, f"sweep {scenario.name}") as bar:
            if not tasks:
                pass
            elif scheduler:
                _run_dask(scheduler, jobs, fmu_path, scenario, tasks, rows, bar, connect_timeout)
            elif jobs == 1 or len(tasks) == 1:
                for i, _, overrides in tasks:
                    rows[i] = run_case(str(fmu_path), scenario, overrides, i)
                    bar.update()
            else:
                import multiprocessing
                pool = multiprocessing.Pool(min(jobs, len(tasks)), initializer=_ignore_sigint)
                try:
                    work = [(str(fmu_path), scenario, ov, i) for i, _, ov in tasks]
                    for row in pool.imap_unordered(_run_task, work):
                        rows[row["run"]] = row
                        bar.update()
                    pool.close()
                except BaseException:
                    pool.terminate()   # the runs in flight are lost; the finished ones kept
                    raise
                finally:
                    pool.join()
    except KeyboardInterrupt:
        raise SweepInterrupted(table(), len(design.cases)) from None
    return table()


def _run_dask(scheduler: str, jobs: int, fmu_path: Path, scenario, tasks, rows, bar,
              connect_timeout: float) -> None:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise UserError("--scheduler needs Dask distributed: pip install -r requirements.txt") from None
    cluster = None
    try:
        if scheduler == "local":
            cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout=f"{connect_timeout}s")
            except (OSError, TimeoutError, ValueError) as e:
                raise UserError(f"cannot reach the Dask scheduler at {scheduler} ({e}). Start one "
                                "with `dask scheduler` and workers with `dask worker ADDRESS` on "
                                "machines with WormGear installed, or use --scheduler local.") from None
        with client:
            blob = client.scatter(Path(fmu_path).read_bytes(), broadcast=True)
            futures = [client.submit(run_case, blob, scenario, ov, i, pure=False)
                       for i, _, ov in tasks]
            for f in as_completed(futures):
                row = f.result()
                rows[row["run"]] = row
                bar.update()
    finally:
        if cluster is not None:
            cluster.close()


# --------------------------------------------------------------------------- tables

def columns(rows: list[dict]) -> list[str]:
    seen = {}
    for r in rows:
        for k in r:
            seen.setdefault(k, None)
    first = [c for c in ("run",) if c in seen]
    tail = [c for c in ("status", "seconds") if c in seen]
    return first + [c for c in seen if c not in first + tail] + tail


def check_parquet() -> None:
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise UserError("writing Parquet needs pyarrow (pip install pyarrow); "
                        "or write CSV with --table results.csv") from None


def write_table(rows: list[dict], path: Path, metadata: dict | None = None,
                units: dict | None = None) -> Path:
    """CSV (default) or Parquet (.parquet, needs pyarrow). CSV as simulate writes results:
    '#' lines with `metadata` (what ran), the row of names, a '# units:' row, the values.
    Parquet keeps the metadata and units in its schema's metadata."""
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = columns(rows)
    metadata, units = metadata or {}, units or {}
    if path.suffix.lower() == ".parquet":
        check_parquet()
        import json
        import pyarrow as pa
        import pyarrow.parquet as pq
        table = pa.table({c: [r.get(c) for r in rows] for c in cols})
        table = table.replace_schema_metadata({**{k: str(v) for k, v in metadata.items()},
                                               "units": json.dumps({c: units.get(c, "") for c in cols})})
        pq.write_table(table, path)
        return path
    import csv
    with open(path, "w", newline="") as f:
        for k, v in metadata.items():
            f.write(f"# {k}: {v}\n")
        w = csv.writer(f)
        w.writerow(cols)
        if units:
            f.write("# units: " + ",".join(units.get(c, "") for c in cols) + "\n")
        for r in rows:
            w.writerow([_cell(r.get(c)) for c in cols])
    return path


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return v


def read_metadata(path: Path) -> dict:
    """The '#' header of a CSV results table (what ran; 'partial' if it was interrupted)."""
    with open(path) as f:
        lines = [ln.rstrip("\n") for ln in f if ln.startswith("#")]
    return dict(ln[2:].split(": ", 1) for ln in lines
                if ln.startswith("# ") and ": " in ln and not ln.startswith("# units: "))


def read_table(path: Path) -> list[dict]:
    """A results table back as dicts of floats (status kept as text): CSV ('#' lines are
    its header) or Parquet."""
    if Path(path).suffix.lower() == ".parquet":
        check_parquet()
        import pyarrow.parquet as pq
        return pq.read_table(path).to_pylist()
    import csv
    out = []
    with open(path, newline="") as f:
        for r in csv.DictReader(ln for ln in f if not ln.startswith("#")):
            row = {}
            for k, v in r.items():
                try:
                    row[k] = float(v) if v != "" else float("nan")
                except ValueError:
                    row[k] = v
            out.append(row)
    return out
