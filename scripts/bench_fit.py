#!/usr/bin/env python3
"""`wormgear fit` against what a user writes by hand: scipy.optimize.least_squares around
fmpy.simulate_fmu (its default 2-point Jacobian), fitting k and mu_SC of WormDrive to two
synthetic runs of 6 s of 1 kHz w_S data (known truth, sensor noise 0.01 rad/s). Prints the
wall time, the simulations and the estimates of both.

  python scripts/bench_fit.py [--fmu-dir DIR] [--jobs N]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import fmpy
import numpy as np
from scipy.optimize import least_squares

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
from wormgear import fit, scenarios as sc  # noqa: E402

TRUTH = dict(k=0.06, mu_SC=0.03)
START = dict(k=0.04, mu_SC=0.01)
BENCH = dict(name="fit-bench", fmu="WormDrive", stop_time=6.0, step=0.001,
             parameters=dict(ratio=25.0, frictionModel="ConstantEfficiency",
                             frictionParameterization="FrictionCoefficientAndGeometry",
                             alpha=0.3490658503988659, **{"lambda": 0.17453292519943295},
                             J_P=0.002, J_S=0.6, **TRUTH))
RUNS = [  # (worm torque steps, sun load): a lift and a lowering held back by the motor
    ({"time": [0.0, 0.5, 0.5, 6.0], "value": [0.0, 0.0, 2.0, 2.0]}, -20.0),
    ({"time": [0.0, 0.5, 0.5, 6.0], "value": [0.0, 0.0, 0.4, 0.4]}, -20.0),
]


def make_runs(model, folder: Path, rng) -> list[tuple[Path, dict, np.ndarray, np.ndarray]]:
    base = sc.Scenario.from_dict(BENCH)
    out = []
    for i, (tau_worm, tau_sun) in enumerate(RUNS):
        inputs = {"tau_worm": tau_worm, "tau_sun": tau_sun}
        r = sc.simulate(model, base.replace(inputs=inputs, outputs=["w_S"]))
        t = r.data["time"]
        keep = np.r_[np.diff(t) > 0, True]
        t, w = t[keep], r.data["w_S"][keep] + rng.normal(0.0, 0.01, keep.sum())
        path = folder / f"run{i}.csv"
        tw = np.interp(t, tau_worm["time"], tau_worm["value"])
        rows = ["time,tau_worm,tau_sun,w_S", "# units: s,N.m,N.m,rad/s"]
        rows += [f"{a!r},{b!r},{tau_sun!r},{c!r}" for a, b, c in zip(t.tolist(), tw.tolist(), w.tolist())]
        path.write_text("\n".join(rows) + "\n")
        out.append((path, inputs, t, w))
    return out


def by_hand(fmu: Path, runs) -> tuple[float, int, np.ndarray]:
    """What a user writes today: one fmpy.simulate_fmu per run and residual evaluation."""
    count = [0]
    params = dict(BENCH["parameters"])
    inputs_tables = []
    for _, inputs, t, _ in runs:
        tw = inputs["tau_worm"]
        table = np.array([(tt, v, inputs["tau_sun"]) for tt, v in zip(tw["time"], tw["value"])],
                         dtype=[("time", float), ("tau_worm", float), ("tau_sun", float)])
        inputs_tables.append(table)
    md = fmpy.read_model_description(str(fmu))
    enums = {"frictionModel": 2, "frictionParameterization": 1}

    def residuals(x):
        out = []
        for (_, _, t, w), table in zip(runs, inputs_tables):
            start = {**params, **enums, "k": x[0], "mu_SC": x[1]}
            r = fmpy.simulate_fmu(str(fmu), model_description=md, stop_time=6.0, step_size=0.001,
                                  output_interval=0.001, start_values=start, input=table,
                                  output=["w_S"])
            count[0] += 1
            keep = np.r_[np.diff(r["time"]) > 0, True]
            out.append((np.interp(t, r["time"][keep], r["w_S"][keep]) - w) / 0.01)
        return np.concatenate(out)

    t0 = time.perf_counter()
    sol = least_squares(residuals, [START["k"], START["mu_SC"]], bounds=([0.001, 0.0], [0.3, 1.0]))
    return time.perf_counter() - t0, count[0], sol.x


def with_wormgear(fmu: Path, runs, model, jobs) -> tuple[float, int, np.ndarray]:
    base = sc.Scenario.from_dict(BENCH)
    channels = [fit.Channel("w_S", 0.01)]
    loaded = [fit.load_run(p, base, model, channels) for p, *_ in runs]
    params = [fit.FitParameter("k", START["k"], 0.001, 0.3),
              fit.FitParameter("mu_SC", START["mu_SC"], 0.0, 1.0)]
    t0 = time.perf_counter()
    r = fit.fit(fmu, loaded, params, channels, jobs=jobs)
    return time.perf_counter() - t0, r.simulations, r.estimate


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--fmu-dir", type=Path, default=REPO / "fmu" / "build" / "fmus")
    p.add_argument("--jobs", type=int, default=None)
    a = p.parse_args(argv)
    fmu = a.fmu_dir / "WormDrive.fmu"
    model = sc.FmuModel.open(fmu)
    with tempfile.TemporaryDirectory() as tmp:
        runs = make_runs(model, Path(tmp), np.random.default_rng(1))
        rows = [("by hand: least_squares + fmpy.simulate_fmu", *by_hand(fmu, runs)),
                ("wormgear fit", *with_wormgear(fmu, runs, model, a.jobs))]
    print(f"truth: k = {TRUTH['k']}, mu_SC = {TRUTH['mu_SC']}")
    for name, seconds, n, x in rows:
        print(f"{name:44s} {seconds:6.2f} s  {n:3d} simulations  k = {x[0]:.6f}  mu_SC = {x[1]:.6f}")
    print(f"speed-up: {rows[0][1] / rows[1][1]:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
