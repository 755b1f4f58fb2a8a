#!/usr/bin/env python3
"""Every scenario through the Reference-FMUs' fmusim in Model Exchange (CVODE at the FMU's
declared tolerance, the scenario's inputs from a CSV) against fmpy's Co-Simulation at the
scenario step: the largest deviation of each state and fmusim's wall time.

fmusim restarts CVODE only where an event update reports valuesOfContinuousStatesChanged,
so this shows what that flag does to a host that relies on it (docs/fmi-hosts.md).

  python scripts/fmusim_model_exchange.py --fmusim PATH [--fmu-dir DIR] [--fmu3-dir DIR]
"""
from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import fmpy
import numpy as np

from wormgear import fmubuild
from wormgear import scenarios as sc


def value_text(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    return str(int(v)) if isinstance(v, (int, np.integer)) else repr(float(v))


def read_columns(path: Path) -> dict:
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r]
    words = {"true": 1.0, "false": 0.0}
    data = np.array([[words[x] if x in words else float(x) for x in r] for r in rows[1:]])
    return {n: data[:, i] for i, n in enumerate(rows[0])}


def run_scenario(fmusim: str, scenario, fmu2: Path, fmu: Path, work: Path) -> tuple[float, float, str]:
    """(largest relative deviation of a state from fmpy's CS, fmusim's seconds, state name)."""
    model = sc.FmuModel.open(str(fmu2))
    start_values, signals, _ = sc.prepare(model, scenario)
    states = [d.variable.derivative.name for d in model.md.derivatives]
    inputs, out = work / "inputs.csv", work / "result.csv"
    with open(inputs, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(signals.dtype.names)
        w.writerows([[repr(float(x)) for x in row] for row in signals])
    cmd = [fmusim, "--interface-type", "me", "--solver", "cvode",
           "--tolerance", repr(float(model.md.defaultExperiment.tolerance)),
           "--stop-time", repr(float(scenario.stop_time)), "--output-interval", repr(float(scenario.step)),
           "--input-file", str(inputs), "--output-file", str(out)]
    for n, v in start_values.items():
        cmd += ["--start-value", n, value_text(v)]
    for n in states:
        cmd += ["--output-variable", n]
    began = time.perf_counter()
    r = subprocess.run(cmd + [str(fmu)], capture_output=True, text=True, timeout=600)
    seconds = time.perf_counter() - began
    if r.returncode != 0 or not out.exists():
        return float("inf"), seconds, "fmusim failed: " + (r.stdout + r.stderr).strip().splitlines()[-1][:80]
    me = read_columns(out)
    keep = np.r_[np.diff(me["time"]) > 0, True]
    cs = fmpy.simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=scenario.stop_time,
                           output_interval=scenario.step, start_values=start_values, input=signals,
                           output=states)
    worst, which = 0.0, ""
    for n in states:
        got = np.interp(cs["time"], me["time"][keep], me[n][keep])
        dev = float(np.abs(got - cs[n]).max() / max(1.0, np.abs(cs[n]).max()))
        if dev >= worst:
            worst, which = dev, n
    return worst, seconds, which


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--fmusim", required=True, help="the fmusim executable")
    p.add_argument("--fmu-dir", type=Path, default=fmubuild.REPO / "fmu" / "build" / "fmus")
    p.add_argument("--fmu3-dir", type=Path, default=None, help="default: the FMI 2.0 folder's name + 3")
    a = p.parse_args(argv)
    fmu3_dir = a.fmu3_dir or a.fmu_dir.with_name(a.fmu_dir.name + "3")
    print(f"{'scenario':34s} {'FMI':4s} {'deviation':>10s} {'state':>8s} {'fmusim s':>9s}")
    with tempfile.TemporaryDirectory() as tmp:
        for s in sc.list_scenarios():
            for version, folder in (("2.0", a.fmu_dir), ("3.0", fmu3_dir)):
                dev, seconds, which = run_scenario(a.fmusim, s, a.fmu_dir / f"{s.fmu}.fmu",
                                                   folder / f"{s.fmu}.fmu", Path(tmp))
                print(f"{s.name:34s} {version:4s} {dev:10.2e} {which:>8s} {seconds:9.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
