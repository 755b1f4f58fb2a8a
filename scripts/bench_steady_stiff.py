#!/usr/bin/env python3
"""Model evaluations of the co-simulation integrator in a steady stiff motion over short
communication steps: the TorsenT1 default set creeping under constant torques (400 N.m on
the case, 150 N.m on the right axle, the left wheel on ice), 5 s at h = 1 ms, 10 ms, 0.1 s
and 0.5 s, read from the FMU's logStatistics. Before the stiffness test carried its count
across communication steps, every 1 ms step restarted the explicit method (48 evaluations,
7 internal steps); now the integrator switches to its implicit method once and keeps it.

  python scripts/bench_steady_stiff.py [--fmu-dir DIR]
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))
from fmu_helpers import Instance  # noqa: E402

STATS = re.compile(r"(\d+) model evaluations, \d+ directional derivatives; (\d+) internal steps")


def run(fmu: str, h: float, stop: float = 5.0) -> tuple[int, int, int, float]:
    """(evaluations in all, the most in one step, internal steps of the last step, w_L at stop)."""
    with Instance(fmu, "CS", {}, logging_on=True) as inst:
        inst.fmu.setDebugLogging(True, ["logStatistics"])
        inst.set(dict(tau_case=400.0, tau_right=-150.0, tau_left=0.0))
        inst.initialize()
        n = int(round(stop / h))
        for i in range(n):
            inst.fmu.doStep(i * h, h)
        stats = [STATS.search(r[2]) for r in inst.log.records]
        stats = [(int(m.group(1)), int(m.group(2))) for m in stats if m]
        return sum(e for e, _ in stats), max(e for e, _ in stats[1:]), stats[-1][1], inst.get("w_L")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--fmu-dir", type=Path, default=REPO / "fmu" / "build" / "fmus")
    a = p.parse_args(argv)
    fmu = str(a.fmu_dir / "TorsenT1.fmu")
    print(f"{'h':>6s} {'evaluations':>12s} {'most in a step':>15s} {'internal steps (last)':>22s} {'w_L(5 s)':>20s}")
    for h in (1e-3, 1e-2, 0.1, 0.5):
        total, most, last, w_L = run(fmu, h)
        print(f"{h:6g} {total:12d} {most:15d} {last:22d} {w_L:20.13f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
