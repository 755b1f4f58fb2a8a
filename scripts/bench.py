#!/usr/bin/env python3
"""Benchmark the WormGear FMUs: the entry point of the package scripts/wgbench (its
docstring lists what is measured).

Examples:
  python scripts/bench.py                       # full sizes, a few minutes
  python scripts/bench.py --quick               # tiny sizes, a smoke test
  python scripts/bench.py --out /tmp/b.md --json /tmp/b.json --keep
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from wgbench.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
