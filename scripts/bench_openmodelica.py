#!/usr/bin/env python3
"""The native FMUs against the ones OpenModelica exports from WormGear.FMU.* (needs omc).

For each FMU: size and build time; a 1 s scenario through fmpy, Co-Simulation (each FMU's
own solver, communication step 1 ms) and Model Exchange (CVode, rtol 1e-8): wall time and
the largest deviation from a reference, the native FMU in Model Exchange at rtol 1e-12.
The scenarios run at the parameters both FMUs have (the OpenModelica export fixes the
friction model and the case drive at their defaults).

Usage: python scripts/bench_openmodelica.py [--out DIR]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import fmpy
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
from wormgear import fmubuild  # noqa: E402

# (input, value, outputs compared)
SCENARIOS = {"WormDrive": ("tau_worm", 2.0, ["w_S"]),
             "TorsenT1": ("tau_case", 100.0, ["w_L", "w_R"]),
             "SunPlanetWormGear": ("w_P", 50.0, ["tau_P"])}


def run(path: Path, name: str, fmi_type: str, rtol: float = 1e-8, step: float = 1e-3):
    inp, value, outputs = SCENARIOS[name]
    inputs = [v.name for v in fmpy.read_model_description(str(path), validate=False).modelVariables
              if v.causality == "input"]          # every input a column: fmpy warns otherwise
    row = tuple(value if n == inp else 0.0 for n in inputs)
    signal = np.array([(0.0, *row), (1.0, *row)], dtype=[("time", float)] + [(n, float) for n in inputs])
    kwargs = dict(fmi_type=fmi_type, stop_time=1.0, output_interval=0.01, input=signal,
                  output=outputs, validate=False)
    if fmi_type == "ModelExchange":
        kwargs["relative_tolerance"] = rtol
    else:
        kwargs["step_size"] = step
    best = None
    for _ in range(3):
        t0 = time.perf_counter()
        r = fmpy.simulate_fmu(str(path), **kwargs)
        dt = time.perf_counter() - t0
        best = dt if best is None else min(best, dt)
    return best, r


def deviation(r, ref, outputs):
    return max(float(np.max(np.abs(r[o] - ref[o]))) / max(1.0, float(np.max(np.abs(ref[o]))))
               for o in outputs)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=None, help="folder for the OpenModelica FMUs")
    args = parser.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="wormgear-om-"))
    t0 = time.perf_counter()
    om = {r.name: r for r in fmubuild.build_with_openmodelica(out)}
    om_build = time.perf_counter() - t0
    native_dir = fmubuild.DEFAULT_OUT
    print(f"OpenModelica export of all three: {om_build:.1f} s; native FMUs from {native_dir}")
    print("| FMU | size native / OpenModelica | fmpy CS 1 s: wall, deviation (native / OM) "
          "| fmpy ME 1 s: wall, deviation (native / OM) |")
    print("|---|---|---|---|")
    for name, (_, _, outputs) in SCENARIOS.items():
        native = native_dir / f"{name}.fmu"
        _, ref = run(native, name, "ModelExchange", rtol=1e-12)
        cells = [name, f"{native.stat().st_size / 1024:.0f} kB / {om[name].size / 1024:.0f} kB"]
        for kind in ("CoSimulation", "ModelExchange"):
            parts = []
            for path in (native, om[name].path):
                wall, r = run(path, name, kind)
                parts.append(f"{wall * 1e3:.1f} ms, {deviation(r, ref, outputs):.1e}")
            cells.append(" / ".join(parts))
        print("| " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
