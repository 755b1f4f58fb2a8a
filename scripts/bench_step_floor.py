"""The co-simulation step from C against its physics floor, for one or more builds of the
FMUs side by side (issue 20: the non-stiff step within 2x of the floor).

Uses the per-step loops of scripts/bench.py (scripts/wgbench) (fmu/bench/bench_fmu.c, bench_floor.c) on the
scenarios of its STEP_SPECS, plus a WormDrive case whose mesh is saturated most of the
time (the sinusoidal inputs of the bench with p_th = 1 W, the default), where the exact
step of a constant-efficiency gear applies. Builds are run in turn, round after round, so
that a noisy machine affects them alike; each figure is the median over the rounds.

  python scripts/bench_step_floor.py [--rounds N] [--steps N] [DIR ...]

DIR: directories of FMI 2.0 FMUs (default: fmu/build/fmus).
"""
import argparse
import statistics
import sys
import tempfile
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from wgbench import build, common, cstep, profile  # noqa: E402
from wormgear import fmubuild  # noqa: E402

CASES = {name: (name, spec) for name, spec in cstep.STEP_SPECS.items()}
CASES["WormDrive, p_th 1 W"] = ("WormDrive", dict(cstep.STEP_SPECS["WormDrive"],
                                                  params=dict(cstep.STEP_SPECS["WormDrive"]["params"],
                                                              p_th=1.0)))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dirs", nargs="*", type=Path, default=[common.REPO / "fmu" / "build" / "fmus"])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=200000)
    args = parser.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="wormgear-floor-"))
    builds = []
    for k, d in enumerate(args.dirs):
        unzipped = {}
        for name in fmubuild.MODEL_NAMES:
            target = work / f"build{k}" / name
            with zipfile.ZipFile(d / f"{name}.fmu") as z:
                z.extractall(target)
            unzipped[name] = target
        exe = build.compile_drivers(work / f"build{k}", unzipped)
        models = {n: common.ModelInfo(n, u) for n, u in unzipped.items()}
        builds.append((d, exe, models))
    times = {}
    for _ in range(args.rounds):
        for k, (d, exe, models) in enumerate(builds):
            for case, (name, spec) in CASES.items():
                m = models[name]
                loop_args = [*m.value_args(spec["params"]), *cstep.step_inputs_args(spec),
                             *sum((["-o", y] for y in m.outputs), []), "-h", repr(common.STEP_H),
                             "-n", str(args.steps), "-r", "3"]
                cs = common.run_driver([exe["fmu"], "step", m.dir, name, *loop_args])["wall"]
                floor = common.run_driver([exe[name], *loop_args])["wall"]
                times.setdefault((k, case), []).append((cs, floor))
    print(f"{'case':24} {'build':40} {'CS step':>10} {'floor':>10} {'ratio':>7}")
    for (k, case), runs in sorted(times.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        cs = statistics.median(r[0] for r in runs)
        floor = statistics.median(r[1] for r in runs)
        ratio = statistics.median(r[0] / r[1] for r in runs)
        print(f"{case:24} {str(builds[k][0]):40} {cs:8.0f}ns {floor:8.0f}ns {ratio:6.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
