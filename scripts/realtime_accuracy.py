#!/usr/bin/env python3
"""The accuracy tables of docs/realtime.md: the fixed-step real-time method (fixedSteps =
1, 2, 4) against the adaptive integrator at tolerance 1e-13, in the regimes of
tests/test_realtime.py, and the error and work of the adaptive integrator at the host's
tolerances. The regimes and runs are the tests' own (one definition), so the tables and
the assertions measure the same thing.

Usage: python scripts/realtime_accuracy.py [--fmu-dir fmu/build/fmus]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from test_realtime import REGIMES, OUTPUT, coarse_run, reference_run, run_regime  # noqa: E402


def fixed_step_errors(fmu_dir: Path, steps: int = 500) -> list[str]:
    lines = ["| regime | " + " | ".join(f"N = {n}: speeds / energy" for n in (1, 2, 4)) + " |",
             "|---|---|---|---|"]
    for key, (name, params, inputs) in REGIMES.items():
        if name == "SunPlanetWormGear":
            continue   # one exact step whatever N says
        path = str(fmu_dir / f"{name}.fmu")
        ref = reference_run(path, params, inputs, steps)
        scale = np.maximum(np.max(np.abs(ref), axis=0), 1e-3)
        cells = []
        for n in (1, 2, 4):
            s, got = run_regime(path, {**params, "fixedSteps": n}, inputs, steps)
            s.free()
            err = np.max(np.abs(got - ref), axis=0) / scale
            cells.append(f"{err[:-1].max():.1e} / {err[-1]:.1e}")
        lines.append(f"| {key} ({', '.join(OUTPUT[name])}) | " + " | ".join(cells) + " |")
    return lines


def tolerance_errors(fmu_dir: Path) -> list[str]:
    path = str(fmu_dir / "WormDrive.fmu")
    ref, _ = coarse_run(path, 1e-13)
    scale = np.max(np.abs(ref), axis=0)
    lines = ["| tolerance | error | model evaluations (1 s) |", "|---|---|---|"]
    for tol in (1e-4, 1e-6, 1e-8, 1e-10):
        got, work = coarse_run(path, tol)
        lines.append(f"| {tol:g} | {np.max(np.abs(got - ref) / scale):.1e} | {work} |")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu-dir", type=Path, default=ROOT / "fmu" / "build" / "fmus")
    args = parser.parse_args(argv)
    print("Adaptive integrator at the host's tolerance (worm drive from rest, 50 ms steps):")
    print("\n".join(tolerance_errors(args.fmu_dir)))
    print("\nfixedSteps = N against the adaptive integrator at 1e-13 (1 ms steps, 0.5 s):")
    print("\n".join(fixed_step_errors(args.fmu_dir)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
