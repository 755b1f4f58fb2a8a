"""python -m wormgear: the same command line as `wormgear`."""
import sys

from .cli import main

sys.exit(main())
