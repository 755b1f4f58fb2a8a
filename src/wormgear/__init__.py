"""WormGear: a sun-planet worm gear (Torsen T-1 type) for system simulation.

Modules: cli (the `wormgear` command), scenarios (scenario files, simulation, results),
oracle (the physics in numpy), operating_point, linearize, maps, sweep, plotting,
fmubuild (building the FMUs), modelica (WormGear.mo from Python).
"""
from pathlib import Path as _Path


def _version() -> str:
    """The one version of the release, pyproject.toml's: read from it in a checkout or an
    unpacked sdist (where the FMUs and the wheel are built), else from the installed
    package's metadata, which the build wrote from it."""
    pyproject = _Path(__file__).resolve().parents[2] / "pyproject.toml"
    if pyproject.is_file():
        import tomllib
        with open(pyproject, "rb") as f:
            project = tomllib.load(f).get("project", {})
        if project.get("name") == "wormgear":
            return project["version"]
    from importlib.metadata import version
    return version("wormgear")


__version__ = _version()
