"""Instruction profile (callgrind) of one FMU's co-simulation step loop from C, as
scripts/bench.py (scripts/wgbench) takes it for the gear: set inputs, fmi2DoStep, get all outputs, with the
inputs and parameters of cstep.STEP_SPECS (optionally overridden). With --floor, the loop
of its physics floor (fmu/bench/bench_floor.c) instead. Instruction counts do not depend on
the load of the machine, so they compare builds where timings are noisy.

  python scripts/profile_step.py NAME [--floor] [--fmu-dir DIR] [--param name=value ...]
"""
import argparse
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from wgbench import build, common, cstep, profile  # noqa: E402
from wormgear import fmubuild  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("name", choices=fmubuild.MODEL_NAMES)
    parser.add_argument("--fmu-dir", type=Path, default=common.REPO / "fmu" / "build" / "fmus")
    parser.add_argument("--param", action="append", default=[], help="name=value")
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--top", type=int, default=15)
    parser.add_argument("--floor", action="store_true", help="profile the physics floor")
    args = parser.parse_args(argv)
    if not shutil.which("valgrind") or not shutil.which("callgrind_annotate"):
        print("valgrind (callgrind) is not installed", file=sys.stderr)
        return 1
    work = Path(tempfile.mkdtemp(prefix="wormgear-profile-"))
    unzipped = {}
    for name in fmubuild.MODEL_NAMES:
        with zipfile.ZipFile(args.fmu_dir / f"{name}.fmu") as z:
            z.extractall(work / name)
        unzipped[name] = work / name
    exe = build.compile_drivers(work, unzipped)
    m = common.ModelInfo(args.name, unzipped[args.name])
    spec = cstep.STEP_SPECS[args.name]
    params = dict(spec["params"])
    for item in args.param:
        key, value = item.split("=", 1)
        params[key] = float(value)
    out = work / "callgrind.out"
    looped = args.steps + args.steps // 10 + 1   # the measured loop and its warm-up
    driver = ([str(exe[args.name])] if args.floor
              else [str(exe["fmu"]), "step", str(m.dir), args.name])
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                    "--toggle-collect=" + ("floor_loop*" if args.floor else "bench_step_loop*"),
                    *driver, *m.value_args(params), *cstep.step_inputs_args(spec),
                    *sum((["-o", y] for y in m.outputs), []), "-h", repr(common.STEP_H),
                    "-n", str(args.steps), "-r", "1"], check=True, capture_output=True)
    total, rows = profile.callgrind_self_costs(out, looped)
    print(f"{total / looped:.0f} instructions per step")
    for row in rows[:args.top]:
        print(f"{row['share'] * 100:5.1f} % {row['per_step']:7.0f}  {row['function']}")
    calls = profile.callgrind_calls(out)
    print(f"model_evaluate calls per step: {calls.get('model_evaluate', 0) / looped:.2f}")
    shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
