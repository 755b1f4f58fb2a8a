"""WormGear: a sun-planet worm gear (Torsen T-1 type) for system simulation.

Subpackages: oracle (the physics in numpy), fmubuild (building the FMUs).
"""

__version__ = "0.1.0"
