"""What the WormDrive's limit law costs per co-simulation step against the smooth law, from
C (fmu/bench/bench_latency.c: one pinned core, thread CPU time, h = 1 ms, the inputs
reversing every 0.25 s so that every mode change recurs).

Pairs of the same hoist just inside and just outside the smooth law's uniqueness
(J_S*g_min + J_P*ratio^2 > 0), so the difference is the law, not the load:

  hoist:        ratio 30, lambda 5 deg, k 0.08 (eta_GW 0.027), 196.2 N.m, J_S 5 (smooth) / 6 (limit)
  self-locking: ratio 25, lambda 3 deg, k 0.06 (eta_GW -0.22), 50 N.m per kg.m2,
                J_S 0.5 (smooth: creep) / 1.4 and 100 (limit: held exactly)

  python scripts/bench_limit_law.py [--steps N] [--fmu-dir DIR]

Prints the step-time quantiles (us), the most model evaluations any step took and whether
a step allocated.
"""
import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from wgbench import build, common, latency  # noqa: E402

GEOMETRY = {"frictionParameterization": 1, "alpha": 0.3490658503988659, "J_P": 0.001}
HOIST = GEOMETRY | {"ratio": 30.0, "lambda": 0.08726646259971647, "k": 0.08}
LOCKING = GEOMETRY | {"ratio": 25.0, "lambda": 0.05235987755982988, "k": 0.06}
CASES = [
    ("hoist, smooth law (J_S 5)", HOIST | {"J_S": 5.0},
     {"tau_worm": (10.0, 10.0), "tau_sun": (-196.2, 0.0)}),
    ("hoist, limit law (J_S 6)", HOIST | {"J_S": 6.0},
     {"tau_worm": (10.0, 10.0), "tau_sun": (-196.2, 0.0)}),
    ("self-locking, smooth law (J_S 0.5)", LOCKING | {"J_S": 0.5},
     {"tau_worm": (3.0, 3.0), "tau_sun": (-25.0, 0.0)}),
    ("self-locking, limit law (J_S 1.4)", LOCKING | {"J_S": 1.4},
     {"tau_worm": (4.2, 4.2), "tau_sun": (-70.0, 0.0)}),
    ("self-locking, limit law (J_S 100)", LOCKING | {"J_S": 100.0},
     {"tau_worm": (30.0, 30.0), "tau_sun": (-500.0, 0.0)}),
]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=100000)
    parser.add_argument("--fmu-dir", type=Path, default=common.REPO / "fmu" / "build" / "fmus")
    args = parser.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="wormgear-limit-"))
    unzipped = build.unzip_fmus(args.fmu_dir, work)
    exe = build.compile_drivers(work, unzipped)
    m = common.ModelInfo("WormDrive", unzipped["WormDrive"])
    print(f"{'case':38} {'median':>8} {'p99.9':>8} {'p99.99':>8} {'max':>8} {'evals':>6} {'alloc':>6}")
    for title, params, inputs in CASES:
        values = common.run_lines([exe["latency"], m.dir, "WormDrive", latency.HALF_PERIOD,
                                   *m.value_args(params),
                                   *sum((["-u", f"{k}={o!r},{a!r}"] for k, (o, a) in inputs.items()), []),
                                   "-o", "w_S", "-h", repr(latency.LATENCY_H), "-n", str(args.steps)])
        us = {q: values[q] * 1e-3 for q in ("median", "p99.9", "p99.99", "max")}
        print(f"{title:38} {us['median']:8.2f} {us['p99.9']:8.2f} {us['p99.99']:8.2f} "
              f"{us['max']:8.1f} {int(values['evaluations']):6d} {int(values['allocations']):6d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
