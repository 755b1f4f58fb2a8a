"""`pip install` gives a working tool: the wheel, installed into a clean virtual environment
and run from a directory outside the checkout, lists and simulates scenarios, builds the
FMUs and answers `info`, from the package data alone."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
RUNTIME = ("fmpy", "numpy", "matplotlib", "tqdm")   # pyproject's dependencies


def pinned_runtime() -> list[str]:
    """The verified pins of requirements.txt for the package's own dependencies."""
    pins = {}
    for line in (REPO / "requirements.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if "==" in line:
            pins[line.split("==")[0].lower()] = line
    return [pins[name] for name in RUNTIME]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    root = tmp_path_factory.mktemp("wheel")
    wheels = root / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(REPO), "--no-deps", "-q",
                    "-w", str(wheels)], check=True, cwd=root)
    (wheel,) = wheels.glob("wormgear-*.whl")
    venv = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    bindir = venv / ("Scripts" if os.name == "nt" else "bin")
    subprocess.run([str(bindir / "python"), "-m", "pip", "install", "-q", str(wheel),
                    *pinned_runtime()], check=True)
    workdir = root / "elsewhere"
    workdir.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "WORMGEAR_FMU_DIR",
                                                          "VIRTUAL_ENV")}
    env["XDG_CACHE_HOME"] = str(root / "cache")       # the FMUs go to the user's cache
    env["PATH"] = str(bindir) + os.pathsep + env.get("PATH", "")

    def run(*argv, tool="wormgear"):
        cmd = [str(bindir / tool), *argv] if tool == "wormgear" else [str(bindir / "python"), *argv]
        p = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True, timeout=600)
        assert p.returncode == 0, (argv, p.stdout, p.stderr)
        return p.stdout
    run.workdir, run.cache = workdir, root / "cache"
    return run


def test_the_installed_tool_imports_from_site_packages_not_the_checkout(installed):
    where = installed("-c", "import wormgear.fmubuild as b; print(b.INSTALLED, b.REPO)",
                      tool="python")
    flag, path = where.split()
    assert flag == "True" and "site-packages" in path and str(REPO) not in path


def test_lists_scenarios(installed):
    out = installed("simulate", "--list")
    for name in ("torsen-split-traction", "worm-drive-startup", "gear-thermal-warmup"):
        assert name in out


def test_builds_simulates_and_answers_info(installed):
    out = installed("build", "--model", "TorsenT1")
    fmu = installed.cache / "wormgear" / "0.1.0" / "fmus" / "TorsenT1.fmu"
    assert fmu.is_file() and str(fmu) in out
    out = installed("simulate", "torsen-split-traction", "--no-plot")
    assert "bias ratio while slipping" in out
    csv = installed.workdir / "out" / "torsen-split-traction.csv"
    rows = [ln for ln in csv.read_text().splitlines() if not ln.startswith("#")]
    assert rows[0].startswith("time,") and len(rows) == 502     # names + 501 samples
    info = installed("info", "TorsenT1")
    assert "caseDrive" in info and "bias_ratio" in info
    assert "0.1.0" in installed("-m", "wormgear", "--version", tool="python")
