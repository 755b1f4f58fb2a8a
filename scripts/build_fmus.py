#!/usr/bin/env python3
"""Build every WormGear FMU (FMI 2.0, Model Exchange + Co-Simulation in one file).

Examples:
  python scripts/build_fmus.py                      # native build into fmu/build/fmus
  python scripts/build_fmus.py --out /tmp/fmus --variant sanitize
  python scripts/build_fmus.py --tool openmodelica  # export WormGear.FMU.* with omc
"""
import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
from wormgear import fmubuild  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tool", choices=["native", "openmodelica"], default="native",
                        help="native: compile the C sources here (default); openmodelica: "
                             "export the WormGear.FMU.* twins with omc")
    parser.add_argument("--out", type=Path, default=None,
                        help="output directory (default fmu/build/fmus, or "
                             "fmu/build/openmodelica with --tool openmodelica)")
    parser.add_argument("--variant", choices=sorted(fmubuild.VARIANT_FLAGS), default="release",
                        help="compiler flags of the native build (sanitize: ASan + UBSan)")
    parser.add_argument("--model", action="append", choices=fmubuild.MODEL_NAMES,
                        help="build only this FMU (repeatable)")
    args = parser.parse_args(argv)
    names = tuple(args.model or fmubuild.MODEL_NAMES)
    try:
        if args.tool == "openmodelica":
            out = args.out or fmubuild.FMU_ROOT / "build" / "openmodelica"
            results = fmubuild.build_with_openmodelica(out, names)
        else:
            out = args.out or fmubuild.DEFAULT_OUT
            results = fmubuild.build_all(out, args.variant, names)
    except (RuntimeError, fmubuild.DeclarationError) as e:
        print(f"build_fmus: error: {e}", file=sys.stderr)
        return 1
    total = 0.0
    for r in results:
        total += r.seconds
        print(f"{r.name:20s} {r.path}  {r.size / 1024:7.1f} kB  {r.seconds:6.2f} s")
    print(f"built {len(results)} FMUs in {total:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
