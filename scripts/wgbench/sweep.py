"""A sweep of N scenarios on 1 and 2 threads."""
from __future__ import annotations

import math
import os

from .common import Sizes, log, median, run_driver
from .scenarios import WORM_DRIVE


# The sweep: the worm-drive scenario N times, tau_worm spread over [0.5, 1.5] N.m.
SWEEP_VALUE = ("tau_worm", 0.5, 1.5)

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
