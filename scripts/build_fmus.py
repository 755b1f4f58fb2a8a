#!/usr/bin/env python3
"""Build every WormGear FMU (FMI 2.0, Model Exchange + Co-Simulation in one file).

The same as `wormgear build` (see `wormgear build --help`):
  python scripts/build_fmus.py                      # native build into fmu/build/fmus
  python scripts/build_fmus.py --out /tmp/fmus --variant sanitize
  python scripts/build_fmus.py --tool openmodelica  # export WormGear.FMU.* with omc
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
from wormgear import cli  # noqa: E402

if __name__ == "__main__":
    sys.exit(cli.main(["build", *sys.argv[1:]]))
