"""Packaging hook: the wheel carries the files the tool works from as package data.

The FMU declarations and C sources, the named scenarios and the Modelica package live at
the top of the repository (one copy, where developers edit them); building the package
copies them into wormgear/data so that an installed `wormgear` lists and runs scenarios,
builds FMUs and answers `info` from any directory.
"""
import atexit
import shutil
import tempfile
from pathlib import Path

from setuptools import setup
from setuptools.command.build import build
from setuptools.command.build_py import build_py
from setuptools.command.egg_info import egg_info

HERE = Path(__file__).resolve().parent
DATA = ("fmu/models", "fmu/src", "fmu/include", "fmu/host", "scenarios", "Resources",
        "WormGear.mo")


class BuildWithData(build_py):
    def run(self):
        super().run()
        target = Path(self.build_lib) / "wormgear" / "data"
        for item in DATA:
            src, dst = HERE / item, target / item
            if not src.exists():
                raise FileNotFoundError(f"package data {item} is missing from {HERE}")
            if src.is_dir():
                shutil.copytree(src, dst, dirs_exist_ok=True,
                                ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
            else:
                dst.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, dst)


_SCRATCH = []


def scratch() -> Path:
    """One temporary folder per setup run for what setuptools writes while it builds (build/,
    wormgear.egg-info): `pip install .` leaves nothing in the checkout."""
    if not _SCRATCH:
        _SCRATCH.append(Path(tempfile.mkdtemp(prefix="wormgear-build-")))
        atexit.register(shutil.rmtree, _SCRATCH[0], True)
    return _SCRATCH[0]


class BuildOutOfTree(build):
    def initialize_options(self):
        super().initialize_options()
        self.build_base = str(scratch() / "build")


class EggInfoOutOfTree(egg_info):
    def initialize_options(self):
        super().initialize_options()
        self.egg_base = str(scratch())


setup(cmdclass={"build_py": BuildWithData, "build": BuildOutOfTree, "egg_info": EggInfoOutOfTree})
