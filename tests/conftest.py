"""Shared fixtures: where the FMUs under test come from.

By default the session builds the native FMUs from the current sources into a temporary
directory. `--fmu-dir DIR` points the same contract tests at FMUs built elsewhere, e.g.
by OpenModelica (`python scripts/build_fmus.py --tool openmodelica`).
"""
from pathlib import Path

import pytest

from wormgear import fmubuild


def pytest_addoption(parser):
    parser.addoption("--fmu-dir", action="store", default=None,
                     help="directory with SunPlanetWormGear.fmu, WormDrive.fmu, TorsenT1.fmu "
                          "to test instead of building them from the sources")


@pytest.fixture(scope="session")
def fmu_dir(request, tmp_path_factory) -> Path:
    given = request.config.getoption("--fmu-dir")
    if given:
        path = Path(given).resolve()
        missing = [n for n in fmubuild.MODEL_NAMES if not (path / f"{n}.fmu").exists()]
        if missing:
            pytest.exit(f"--fmu-dir {path} lacks {', '.join(missing)}.fmu", returncode=2)
        return path
    out = tmp_path_factory.mktemp("fmus")
    fmubuild.build_all(out)
    return out


@pytest.fixture(scope="session")
def fmu_paths(fmu_dir) -> dict:
    return {n: str(fmu_dir / f"{n}.fmu") for n in fmubuild.MODEL_NAMES}
