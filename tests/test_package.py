"""`pip install` gives a working tool with no compiler: the wheel of `make dist`, installed
into a clean virtual environment with only its pinned runtime dependencies, run with PATH
holding only that environment, HOME an empty folder and no C compiler reachable, simulates
from the FMUs it carries; with a compiler, `wormgear build` still rebuilds them from the
package data."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from wormgear import fmubuild, scenarios
from wormgear.errors import UserError

REPO = Path(__file__).resolve().parents[1]
RUNTIME = ("fmpy", "numpy", "matplotlib", "tqdm")   # pyproject's dependencies
COMPILERS = ("cc", "gcc", "clang", "x86_64-w64-mingw32-gcc", "aarch64-linux-gnu-gcc")


def pinned_runtime() -> list[str]:
    """The verified pins of requirements.txt for the package's own dependencies."""
    pins = {}
    for line in (REPO / "requirements.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if "==" in line:
            pins[line.split("==")[0].lower()] = line
    return [pins[name] for name in RUNTIME]


@pytest.fixture(scope="module")
def wheel(release_dist) -> Path:
    (path,) = release_dist.glob("wormgear-*.whl")
    return path


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory):
    root = tmp_path_factory.mktemp("installed")
    venv = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    bindir = venv / ("Scripts" if os.name == "nt" else "bin")
    subprocess.run([str(bindir / "python"), "-m", "pip", "install", "-q", "--no-compile",
                    "--disable-pip-version-check", str(wheel), *pinned_runtime()], check=True)
    home = root / "home"
    home.mkdir()
    workdir = root / "elsewhere"
    workdir.mkdir()
    # nothing of this session's environment: no compiler, no cache, no checkout on a path
    clean = {"PATH": str(bindir), "HOME": str(home)}
    if os.name == "nt":
        clean["SYSTEMROOT"] = os.environ.get("SYSTEMROOT", "")
    with_compiler = {**clean, "PATH": str(bindir) + os.pathsep + os.environ.get("PATH", "")}

    def run(*argv, tool="wormgear", compiler=False):
        cmd = [str(bindir / tool), *argv] if tool == "wormgear" else [str(bindir / "python"), *argv]
        p = subprocess.run(cmd, cwd=workdir, env=with_compiler if compiler else clean,
                           capture_output=True, text=True, timeout=600)
        assert p.returncode == 0, (argv, p.stdout, p.stderr)
        return p.stdout
    run.workdir, run.home, run.path = workdir, home, clean["PATH"]
    return run


def test_the_wheel_is_pure_python_and_carries_the_license_and_six_fmus(wheel):
    assert wheel.name == f"wormgear-{fmubuild.VERSION}-py3-none-any.whl"
    license_text = (REPO / "LICENSE").read_bytes()
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        info = f"wormgear-{fmubuild.VERSION}.dist-info"
        assert z.read(f"{info}/licenses/LICENSE") == license_text
        assert "License-Expression: BSD-3-Clause" in z.read(f"{info}/METADATA").decode()
        for folder in ("fmus", "fmus3"):
            for name in fmubuild.MODEL_NAMES:
                entry = f"wormgear/data/{folder}/{name}.fmu"
                assert entry in names, entry
                with zipfile.ZipFile(z.open(entry)) as fmu:
                    assert fmu.read(fmubuild.LICENSE_IN_FMU) == license_text, entry
                    assert any(n.startswith("binaries/") for n in fmu.namelist()), entry


def test_the_installed_tool_imports_from_site_packages_not_the_checkout(installed):
    where = installed("-c", "import wormgear.fmubuild as b; print(b.INSTALLED, b.REPO)",
                      tool="python")
    flag, path = where.split()
    assert flag == "True" and "site-packages" in path and str(REPO) not in path


def test_simulates_with_no_compiler_and_an_empty_cache(installed):
    """The new user's first command, exactly: nothing to build, nothing cached."""
    assert not [c for c in COMPILERS if shutil.which(c, path=installed.path)]
    assert not any(installed.home.iterdir())
    installed("simulate", "worm-drive-startup")
    out = installed.workdir / "out"
    csv = out / "worm-drive-startup.csv"
    rows = [ln for ln in csv.read_text().splitlines() if not ln.startswith("#")]
    assert rows[0].startswith("time,") and len(rows) == 1 + 401   # names, 2 s / 5 ms + 1
    png = out / "worm-drive-startup.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(installed.home.rglob("*.fmu")), "an FMU was built or cached"


def test_lists_scenarios_and_answers_info_and_version(installed):
    out = installed("simulate", "--list")
    for name in ("torsen-split-traction", "worm-drive-startup", "gear-thermal-warmup"):
        assert name in out
    info = installed("info", "TorsenT1")
    assert "caseDrive" in info and "bias_ratio" in info
    assert installed("--version").split() == ["wormgear", fmubuild.VERSION]
    assert fmubuild.VERSION in installed("-m", "wormgear", "--version", tool="python")


def test_build_still_rebuilds_from_the_package_sources(installed):
    out = installed("build", "--model", "TorsenT1", "--platform", fmubuild.platform_dir(),
                    compiler=True)
    fmu = installed.home / ".cache" / "wormgear" / fmubuild.VERSION / "fmus" / "TorsenT1.fmu"
    assert fmu.is_file() and str(fmu) in out
    out = installed("simulate", "torsen-split-traction", "--no-plot")
    assert "bias ratio while slipping" in out


def test_fmus_are_found_in_the_asked_folder_else_the_build_else_the_package(tmp_path, monkeypatch):
    built, packaged, asked = (tmp_path / d for d in ("built", "packaged", "asked"))
    for folder in (built, packaged, asked):
        folder.mkdir()
    monkeypatch.setattr(fmubuild, "DEFAULT_OUT", built)
    monkeypatch.setattr(fmubuild, "PACKAGED_FMUS", packaged)
    (packaged / "WormDrive.fmu").write_bytes(b"")
    assert scenarios.resolve_fmu("WormDrive") == packaged / "WormDrive.fmu"
    (built / "WormDrive.fmu").write_bytes(b"")
    assert scenarios.resolve_fmu("WormDrive") == built / "WormDrive.fmu"
    with pytest.raises(UserError, match="asked.*WormDrive.fmu is missing"):
        scenarios.resolve_fmu("WormDrive", asked)
    with pytest.raises(UserError, match="built.*TorsenT1.fmu is missing"):
        scenarios.resolve_fmu("TorsenT1")


# The documented commands that need no checkout (tests/test_documented_commands.py runs
# them all in one), as a pip user types them: no compiler on PATH, an empty HOME.
WHEEL_COMMANDS = [
    "simulate --list",
    "simulate torsen-split-traction",
    "simulate worm-drive-startup --set k=0.1 --set 'lambda=6 deg' --stop-time 1",
    "simulate torsen-bias-study --set eta_GW=0.3 --mat --plot w_L+w_R,bias_ratio",
    "operating-point worm-drive --load -50",
    "operating-point torsen --scenario torsen-split-traction",
    "map all --alpha 20",
    "info TorsenT1",
    "linearize WormDrive --state w_S=2 --set tau_worm=2 --mat",
    "sweep torsen-bias-study --grid eta_GW=0.3:0.7:5 --jobs 2",
]


@pytest.mark.parametrize("command", WHEEL_COMMANDS)
def test_documented_command_runs_from_the_wheel_without_a_compiler(installed, command):
    import shlex
    assert not [c for c in COMPILERS if shutil.which(c, path=installed.path)]
    out = installed(*shlex.split(command))
    for token in re.findall(r"wrote (.+)", out):
        for part in re.split(r",\s*| and ", token):
            name = part.strip().split(" (")[0]
            if re.search(r"\.(csv|png|mat)$", name):
                path = Path(name) if Path(name).is_absolute() else installed.workdir / name
                assert path.is_file(), (command, path)


def test_build_without_a_compiler_says_the_prebuilt_fmus_already_work(installed):
    """`wormgear build` with no compiler on PATH: how to get one, and that no build is
    needed to simulate with the package's own FMUs."""
    bindir = Path(installed.path)
    p = subprocess.run([str(bindir / "wormgear"), "build"], cwd=installed.workdir,
                       env={"PATH": installed.path, "HOME": str(installed.home)},
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 2, p.stdout + p.stderr
    assert "is not installed" in p.stderr and "You need no build to simulate" in p.stderr
