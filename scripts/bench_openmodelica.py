#!/usr/bin/env python3
"""The native FMUs against the ones OpenModelica exports from WormGear.FMU.* (needs omc).

Size and build time of each FMU (one platform's binary, as omc builds); then the scenarios of scripts/bench.py, the two peer
scenarios (worm drive, slipping Torsen; reference: the oracle) and the four stiff ones
(self-locking creep, locked, self-locking and creeping Torsen; reference: the native FMU in
Model Exchange at rtol 1e-12), each through fmpy on both sets: Co-Simulation (each FMU's
own solver, communication step 10 ms) and Model Exchange (CVode, rtol 1e-8). Wall time is
the best of three runs of 1 simulated second; the deviation is the largest over the
compared outputs, relative to max(1, |reference|).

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
sys.path.insert(0, str(ROOT / "scripts"))
from wgbench import scenarios as bench_scenarios, stiff as bench_stiff  # noqa: E402
from wormgear import fmubuild  # noqa: E402

STEP = 0.01
ME_RTOL = 1e-8


def run(path: Path, params: dict, inputs: dict, outputs: list, fmi_type: str, rtol=ME_RTOL):
    """(best wall time of 3, result) or (None, the error message)."""
    kwargs = dict(fmi_type=fmi_type, start_values={**params, **inputs}, stop_time=1.0,
                  output_interval=STEP, output=outputs, validate=False)
    if fmi_type == "ModelExchange":
        kwargs["relative_tolerance"] = rtol
    else:
        kwargs["step_size"] = STEP
    best, result = None, None
    for _ in range(3):
        t0 = time.perf_counter()
        try:
            result = fmpy.simulate_fmu(str(path), **kwargs)
        except Exception as e:  # a failing FMU is a finding of the benchmark, not its end
            return None, str(e).splitlines()[0][:80]
        wall = time.perf_counter() - t0
        best = wall if best is None else min(best, wall)
    return best, result


def on_grid(result, name: str) -> np.ndarray:
    t = np.asarray(result["time"])
    rows = [int(np.flatnonzero(np.isclose(t, ti, atol=1e-9))[-1]) for ti in np.arange(101) * STEP]
    return np.asarray(result[name])[rows]


def deviation(result, reference: dict, outputs: list) -> float:
    return max(float(np.max(np.abs(on_grid(result, o) - reference[o])))
               / max(1.0, float(np.max(np.abs(reference[o])))) for o in outputs)


def cases():
    """(title, FMU, parameters, inputs, compared outputs, reference or None for native ME)."""
    for sc in bench_scenarios.SCENARIOS:
        ref = bench_scenarios.oracle_run(sc, 1.0, sc.oracle_dt / 2)
        yield sc.title, sc.fmu, sc.params, sc.inputs, sc.compare, \
            {k: v[:101] for k, v in ref.items()}
    for case in bench_stiff.STIFF_CASES:
        yield case.title, case.fmu, case.params, case.inputs, case.compare, None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=None, help="folder for the OpenModelica FMUs")
    args = parser.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="wormgear-om-"))
    native_dir = Path(tempfile.mkdtemp(prefix="wormgear-native-"))
    native = {}
    for name in fmubuild.MODEL_NAMES:
        t0 = time.perf_counter()
        # this machine's binary only, as omc builds
        fmubuild.build_fmu(name, native_dir, targets=[fmubuild.native_platform()])
        native[name] = time.perf_counter() - t0
    om = {r.name: r for r in fmubuild.build_with_openmodelica(out)}

    print("| FMU | size native / OpenModelica | build native / OpenModelica |")
    print("|---|---|---|")
    for name in fmubuild.MODEL_NAMES:
        size = (native_dir / f"{name}.fmu").stat().st_size / 1024
        print(f"| {name} | {size:.0f} kB / {om[name].size / 1024:.0f} kB "
              f"| {native[name]:.1f} s / {om[name].seconds:.1f} s |")
    print()
    print(f"| scenario (1 s) | fmpy CS, step {STEP:g} s: wall, deviation (native / OM) "
          f"| fmpy ME, rtol {ME_RTOL:g}: wall, deviation (native / OM) |")
    print("|---|---|---|")
    for title, fmu, params, inputs, outputs, reference in cases():
        paths = (native_dir / f"{fmu}.fmu", om[fmu].path)
        if reference is None:
            _, r = run(paths[0], params, inputs, outputs, "ModelExchange", rtol=1e-12)
            reference = {o: on_grid(r, o) for o in outputs}
        cells = [title]
        for kind in ("CoSimulation", "ModelExchange"):
            parts = []
            for path in paths:
                wall, r = run(path, params, inputs, outputs, kind)
                parts.append(f"failed ({r})" if wall is None else
                             f"{wall * 1e3:.1f} ms, {deviation(r, reference, outputs):.1e}")
            cells.append(" / ".join(parts))
        print("| " + " | ".join(cells) + " |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
