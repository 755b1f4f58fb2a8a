#!/usr/bin/env python3
"""Run the whole FMU test suite against FMUs built with AddressSanitizer and
UndefinedBehaviorSanitizer (the build variant `sanitize`).

The sanitized FMU binaries are loaded into the Python test process, so the ASan runtime is
preloaded (LD_PRELOAD), leak detection is off for the interpreter, and any finding of
either sanitizer aborts the run: the exit code is then nonzero.

Examples:
  python scripts/sanitize_tests.py                       # build sanitized FMUs, run the suite
  python scripts/sanitize_tests.py --fmu-dir /tmp/san    # FMUs already built with --variant sanitize
  python scripts/sanitize_tests.py -- -x -k Torsen       # extra pytest arguments after --
"""
import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
from wormgear import fmubuild, reliability  # noqa: E402

# The FMU test suite: every contract test that loads the FMUs.
SUITE = ("tests/test_fmu_*.py", "tests/test_fmi_layer.py", "tests/test_fmi3_layer.py",
         "tests/test_self_locking.py", "tests/test_jacobian.py", "tests/test_tiny_steps.py")


def suite_files() -> list[str]:
    files = []
    for pattern in SUITE:
        files += sorted(str(p.relative_to(REPO)) for p in REPO.glob(pattern))
    return files


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--fmu-dir", type=Path, default=None,
                        help="FMUs built with --variant sanitize (default: build them into a "
                             "temporary directory)")
    parser.add_argument("pytest_args", nargs="*", help="passed on to pytest (after --)")
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory(prefix="wormgear-sanitize-") as tmp:
        fmu_dir = args.fmu_dir
        if fmu_dir is None:
            fmu_dir = Path(tmp) / "fmus"
            fmubuild.build_all(fmu_dir, "sanitize")
        try:
            env = reliability.sanitizer_env()
        except RuntimeError as e:
            print(f"sanitize_tests: {e}", file=sys.stderr)
            return 2
        files = suite_files()
        pytest_args = ["-q", "-p", "no:cacheprovider", "--fmu-dir", str(fmu_dir),
                       "--fmu3-dir", str(fmubuild.fmi3_dir(fmu_dir)), *files, *args.pytest_args]
        # The runtime is needed in this interpreter only: drop LD_PRELOAD once it is loaded,
        # so that the tools the tests start (compilers, make, cmake) run uninstrumented.
        bootstrap = ("import os, sys, pytest; os.environ.pop('LD_PRELOAD', None); "
                     f"sys.exit(pytest.main({pytest_args!r}))")
        cmd = [sys.executable, "-c", bootstrap]
        print(f"sanitize_tests: LD_PRELOAD={env['LD_PRELOAD']}")
        print(f"sanitize_tests: ASAN_OPTIONS={env['ASAN_OPTIONS']}")
        print(f"sanitize_tests: UBSAN_OPTIONS={env['UBSAN_OPTIONS']}")
        print(f"sanitize_tests: pytest {' '.join(pytest_args)}", flush=True)
        t0 = time.perf_counter()
        rc = subprocess.call(cmd, cwd=REPO, env=env)
        print(f"sanitize_tests: {'clean' if rc == 0 else f'FAILED (exit code {rc})'} "
              f"in {time.perf_counter() - t0:.0f} s")
        return rc


if __name__ == "__main__":
    sys.exit(main())
