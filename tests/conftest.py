"""Shared fixtures: where the FMUs under test come from.

By default the session builds the native FMUs from the current sources into a temporary
directory. `--fmu-dir DIR` points the same contract tests at FMUs built elsewhere, e.g.
by OpenModelica (`python scripts/build_fmus.py --tool openmodelica`).
"""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from wormgear import fmubuild


ISOLATED_CHILD = "WORMGEAR_ISOLATED_CHILD"
ISOLATED_TIMEOUT = 60  # s: a probe that takes longer counts as hung


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "isolated_for_foreign_fmus: with --fmu-dir holding another tool's FMUs, run "
        "the test in its own pytest process, so that an FMU crashing on a misuse probe fails "
        "that test, not the session")


def foreign_fmus(config) -> bool:
    """True if --fmu-dir holds FMUs that another tool built."""
    given = config.getoption("--fmu-dir")
    if not given:
        return False
    from fmu_helpers import is_native
    return not all(is_native(str(Path(given) / f"{n}.fmu")) for n in fmubuild.MODEL_NAMES)


def pytest_pyfunc_call(pyfuncitem):
    """With FMUs of another tool, a marked test runs in a child pytest (one per test)."""
    config = pyfuncitem.config
    if (pyfuncitem.get_closest_marker("isolated_for_foreign_fmus") is None
            or os.environ.get(ISOLATED_CHILD) or not foreign_fmus(config)):
        return None
    root = Path(__file__).resolve().parent.parent
    cmd = [sys.executable, "-m", "pytest", pyfuncitem.nodeid, "-q", "-rs", "-p", "no:cacheprovider",
           "--fmu-dir", config.getoption("--fmu-dir")]
    try:
        child = subprocess.run(cmd, cwd=root, capture_output=True, text=True,
                               timeout=ISOLATED_TIMEOUT, env={**os.environ, ISOLATED_CHILD: "1"})
    except subprocess.TimeoutExpired:
        pytest.fail(f"the test process hung: no result in {ISOLATED_TIMEOUT} s", pytrace=False)
    tail = (child.stdout + child.stderr)[-3000:]
    if child.returncode < 0 or child.returncode > 5:
        fatal = re.findall(r"Fatal Python error: .*", child.stderr)
        pytest.fail(f"the test process crashed (exit status {child.returncode}"
                    f"{': ' + fatal[0] if fatal else ''}): the FMU did not survive the probe",
                    pytrace=False)
    if child.returncode != 0:
        pytest.fail(f"failed in its own process:\n{tail}", pytrace=False)
    skipped = re.search(r"SKIPPED \[\d+\] [^:]+:\d+: (.*)", child.stdout)
    if skipped:
        pytest.skip(skipped.group(1))
    return True


def pytest_addoption(parser):
    parser.addoption("--fmu-dir", action="store", default=None,
                     help="directory with SunPlanetWormGear.fmu, WormDrive.fmu, TorsenT1.fmu "
                          "to test instead of building them from the sources")
    parser.addoption("--fmu3-dir", action="store", default=None,
                     help="directory with the FMI 3.0 FMUs to test (default: the FMI 3.0 set "
                          "built with the FMI 2.0 one; none with --fmu-dir)")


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
def native_fmu_dir(fmu_dir, tmp_path_factory) -> Path:
    """Our own FMUs, for the tests of our tools (CLI, docs, reliability drivers): fmu_dir
    itself, or a native build when --fmu-dir points at FMUs of another tool."""
    from fmu_helpers import is_native
    if all(is_native(str(fmu_dir / f"{n}.fmu")) for n in fmubuild.MODEL_NAMES):
        return fmu_dir
    out = tmp_path_factory.mktemp("native_fmus")
    fmubuild.build_all(out)
    return out


@pytest.fixture(scope="session")
def fmu3_dir(request, fmu_dir):
    """The FMI 3.0 FMUs, or None (FMUs from elsewhere given without an FMI 3.0 set)."""
    given = request.config.getoption("--fmu3-dir")
    if given:
        return Path(given).resolve()
    if request.config.getoption("--fmu-dir"):
        return None
    return fmubuild.fmi3_dir(fmu_dir)


@pytest.fixture(scope="session")
def fmu2_paths(fmu_dir) -> dict:
    return {n: str(fmu_dir / f"{n}.fmu") for n in fmubuild.MODEL_NAMES}


@pytest.fixture(scope="session")
def fmu_paths(fmu2_paths) -> dict:
    """The FMI 2.0 FMUs (modules that run on both versions override this)."""
    return fmu2_paths


@pytest.fixture(scope="session")
def fmu3_paths(fmu3_dir) -> dict:
    if fmu3_dir is None:
        pytest.skip("no FMI 3.0 FMUs: --fmu-dir was given without --fmu3-dir")
    return {n: str(fmu3_dir / f"{n}.fmu") for n in fmubuild.MODEL_NAMES}


def fmi_versions_fixture():
    """A module-level `fmu_paths` that runs the module's tests on the FMI 2.0 and the
    FMI 3.0 FMUs (`fmu_paths = fmi_versions_fixture()` in a test module)."""
    @pytest.fixture(params=["2.0", "3.0"], ids=["fmi2", "fmi3"])
    def fmu_paths(request):
        name = "fmu2_paths" if request.param == "2.0" else "fmu3_paths"
        return request.getfixturevalue(name)
    return fmu_paths


@pytest.fixture(scope="session")
def release_dist(tmp_path_factory) -> Path:
    """What `make dist` writes (scripts/make_dist.py), built once per session."""
    out = tmp_path_factory.mktemp("release") / "dist"
    root = Path(__file__).resolve().parent.parent
    p = subprocess.run([sys.executable, str(root / "scripts" / "make_dist.py"), "--out", str(out)],
                       cwd=root, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stdout + p.stderr
    return out
