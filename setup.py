"""Packaging hook: the wheel carries the files the tool works from as package data, and
the FMUs prebuilt.

The FMU declarations and C sources, the named scenarios and the Modelica package live at
the top of the repository (one copy, where developers edit them); building the package
copies them into wormgear/data so that an installed `wormgear` lists and runs scenarios,
builds FMUs and answers `info` from any directory. A wheel build also compiles the six
FMUs (FMI 2.0 and 3.0; this machine's binaries and those of every cross compiler
installed) into wormgear/data/fmus and fmus3, so that the installed tool simulates with no
C compiler. The FMUs are data: the wheel stays pure Python in its tag.
"""
import atexit
import shutil
import sys
import tempfile
from pathlib import Path

from setuptools import setup
from setuptools.command.build import build
from setuptools.command.build_py import build_py
from setuptools.command.egg_info import egg_info

HERE = Path(__file__).resolve().parent
DATA = ("fmu/models", "fmu/src", "fmu/include", "fmu/host", "scenarios", "Resources",
        "WormGear.mo", "LICENSE")


def build_fmus(target: Path) -> None:
    """The FMUs from the sources beside this file, as `wormgear build` makes them."""
    sys.path.insert(0, str(HERE / "src"))
    try:
        from wormgear import fmubuild
    finally:
        sys.path.pop(0)
    targets = fmubuild.platforms()
    skipped = [p.folder for p in fmubuild.CROSS_PLATFORMS if p not in targets
               and p.folder != fmubuild.platform_dir()]
    if skipped:
        print(f"warning: the packaged FMUs have no {', '.join(skipped)} binaries "
              "(their cross compilers are not installed)", file=sys.stderr)
    with tempfile.TemporaryDirectory(prefix="wormgear-wheel-") as work:
        for name in fmubuild.MODEL_NAMES:
            fmubuild.build_fmu(name, target / "fmus", work_root=Path(work), targets=targets,
                               out_dir3=target / "fmus3")


class BuildWithData(build_py):
    def run(self):
        super().run()
        target = Path(self.build_lib) / "wormgear" / "data"
        shutil.rmtree(target, ignore_errors=True)   # nothing left over from an earlier build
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
        if not self.editable_mode:   # an editable install runs from the checkout's own build
            build_fmus(target)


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
