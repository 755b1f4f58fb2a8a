#!/usr/bin/env python3
"""The main job: co-simulate a Torsen T-1 under split traction through fmpy.

The scenario lives in scenarios/torsen-split-traction.toml; this script is the same as
`wormgear simulate torsen-split-traction` (summary printed, CSV and PNG into out/).
Extra arguments go to `wormgear simulate`, e.g. --fmu-dir DIR, --out DIR, --set J_R=30.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
from wormgear.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(["simulate", "torsen-split-traction", "--out",
                   str(Path(__file__).resolve().parents[1] / "out"), *sys.argv[1:]]))
