"""FMI importers nobody here wrote: fmu-manipulation-toolbox (from PyPI) and, where it is
installed, the Reference-FMUs' fmusim (Model Exchange against Co-Simulation, below).

`fmutool -check` validates every FMU, FMI 2.0 and FMI 3.0, against the standard (XSD and
semantic checks); `fmucontainer` builds an FMU of WormDrive feeding SunPlanetWormGear (the
drive's worm speed and sun torque into the massless gear), whose embedded drive reproduces
the direct WormDrive run and whose gear reproduces the drive's worm torque and sun speed.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import fmpy
import numpy as np
import pytest

from wormgear import scenarios as sc

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import fmusim_model_exchange  # noqa: E402

BIN = Path(sys.executable).parent


def tool(name):
    path = shutil.which(name, path=str(BIN)) or shutil.which(name)
    if path is None:
        pytest.fail(f"{name} is missing: pip install -r requirements.txt (fmu-manipulation-toolbox)")
    return path


@pytest.mark.parametrize("version", ["2.0", "3.0"])
@pytest.mark.parametrize("name", ["SunPlanetWormGear", "WormDrive", "TorsenT1"])
def test_fmutool_check_finds_the_fmu_compliant(fmu_paths, fmu3_paths, name, version):
    path = (fmu_paths if version == "2.0" else fmu3_paths)[name]
    r = subprocess.run([tool("fmutool"), "-input", path, "-check"], capture_output=True,
                       text=True, timeout=300)
    text = r.stdout + r.stderr
    assert r.returncode == 0, text
    major = version.split(".")[0]
    assert f"This FMU seems to be compliant with FMI-{version}" in text, text
    assert f"No semantic error against the FMI-{major} standard" in text, text
    assert "ERROR" not in text and "WARNING" not in text, text


CONTAINER = """rule;from_fmu;from_port;to_fmu;to_port
FMU;WormDrive.fmu;;;
FMU;SunPlanetWormGear.fmu;;;
INPUT;;tau_worm;WormDrive.fmu;tau_worm
INPUT;;tau_sun;WormDrive.fmu;tau_sun
LINK;WormDrive.fmu;w_P;SunPlanetWormGear.fmu;w_P
LINK;WormDrive.fmu;tau_S;SunPlanetWormGear.fmu;tau_S
OUTPUT;WormDrive.fmu;w_S;;drive_w_S
OUTPUT;WormDrive.fmu;tau_P;;drive_tau_P
OUTPUT;SunPlanetWormGear.fmu;w_S;;gear_w_S
OUTPUT;SunPlanetWormGear.fmu;tau_P;;gear_tau_P
"""


CONTAINER_RUN = """
import sys
from pathlib import Path
import fmpy
import numpy as np
where = Path(sys.argv[1])
signal = np.load(where / "signal.npy")
box = fmpy.simulate_fmu(str(where / "drive_gear.fmu"), stop_time=1.0, output_interval=0.01,
                        input=signal)
np.save(where / "box.npy", box)
"""


def test_container_of_drive_and_gear_reproduces_the_direct_result(fmu_paths, tmp_path):
    for name in ("WormDrive", "SunPlanetWormGear"):
        shutil.copy(fmu_paths[name], tmp_path / f"{name}.fmu")
    (tmp_path / "drive_gear.csv").write_text(CONTAINER)
    r = subprocess.run([tool("fmucontainer"), "-container", "drive_gear.csv:0.01", "-no-auto-input",
                        "-no-auto-output", "-no-auto-link"], cwd=tmp_path, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0 and (tmp_path / "drive_gear.fmu").exists(), r.stdout + r.stderr
    signal = np.array([(0.0, 2.0, -5.0), (1.0, 2.0, -5.0)],
                      dtype=[("time", float), ("tau_worm", float), ("tau_sun", float)])
    # the container's own binary runs in a process of its own: a crash in a foreign FMU
    # fails this test, not the suite
    np.save(tmp_path / "signal.npy", signal)
    run = subprocess.run([sys.executable, "-c", CONTAINER_RUN, str(tmp_path)], capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, f"the container run failed ({run.returncode}):\n{run.stderr[-3000:]}"
    box = np.load(tmp_path / "box.npy")
    direct = fmpy.simulate_fmu(fmu_paths["WormDrive"], stop_time=1.0, output_interval=0.01,
                               input=signal, output=["w_S", "tau_P"])
    scale = np.abs(direct["w_S"]).max()
    assert scale > 10.0                                          # the drive spins up
    assert np.abs(box["drive_w_S"] - direct["w_S"]).max() < 1e-12 * scale
    assert np.abs(box["drive_tau_P"] - direct["tau_P"]).max() < 1e-12
    # the container passes values between steps: the gear sees the drive one step late
    assert np.abs(box["gear_tau_P"][1:] - box["drive_tau_P"][:-1]).max() < 1e-12
    assert np.abs(box["gear_w_S"][1:] - box["drive_w_S"][:-1]).max() < 1e-12 * scale


# ---------------------------------------------------------------- fmusim (Reference-FMUs)

FMUSIM = os.environ.get("WORMGEAR_FMUSIM") or shutil.which("fmusim")
needs_fmusim = pytest.mark.skipif(
    FMUSIM is None, reason="the Reference-FMUs' fmusim is not installed (not in the package "
    "registries): build it from its sources and put it on PATH or set WORMGEAR_FMUSIM")


# fmusim 0.0.39 restarts CVODE after an event only where the FMU reports changed state
# values. FMI 2.0.4 3.2.2 forbids reporting them where no state changed, so where an input
# jump or a mode change makes the right-hand side jump without a state change, fmusim
# carries CVODE's history across it: it fails or drifts there (docs/fmi-hosts.md has the
# measured figures, scripts/fmusim_model_exchange.py measures them).
FMUSIM_SMOOTH_SCENARIOS = {"gear-thermal-warmup"}   # no jump of the right-hand side


def fmusim_scenarios():
    for s in sc.list_scenarios():
        if s.name in FMUSIM_SMOOTH_SCENARIOS:
            yield s.name
        else:
            yield pytest.param(s.name, marks=pytest.mark.xfail(strict=True, reason=(
                "fmusim does not restart CVODE where the right-hand side jumps without a state "
                "change (a host weakness, docs/fmi-hosts.md)")))


@needs_fmusim
@pytest.mark.parametrize("version", ["2.0", "3.0"])
@pytest.mark.parametrize("name", list(fmusim_scenarios()))
def test_fmusim_model_exchange_gives_the_co_simulation_answer(fmu_paths, fmu3_paths, name,
                                                              version, tmp_path):
    """fmusim's ME (CVODE at the declared tolerance, inputs from the scenario's table) holds
    the inputs over each output interval and restarts CVODE only where the FMU reports
    changed states: a scenario without jumps agrees with fmpy's CS at the scenario step."""
    s = sc.load_scenario(name)
    path = (fmu_paths if version == "2.0" else fmu3_paths)[s.fmu]
    dev, _, which = fmusim_model_exchange.run_scenario(FMUSIM, s, Path(fmu_paths[s.fmu]), Path(path),
                                                       tmp_path)
    assert dev < 1e-4, (which, dev)