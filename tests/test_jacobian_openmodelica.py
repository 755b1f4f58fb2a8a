"""The FMUs' exact Jacobians against OpenModelica's own linearization (omc `linearize()`)
of the twins in WormGear.FMU: A of the worm drive and of a slipping Torsen at the same
operating point, entry by entry over the states both name alike. Skipped, with the
reason, where omc is not installed."""
from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import omc_helpers as omc  # noqa: E402
from fmu_helpers import require_native  # noqa: E402

from wormgear.linearize import linearize  # noqa: E402

pytestmark = omc.needs_omc

# omc names its states after the components; the FMUs after the twin's outputs
OMC_STATE_NAMES = {"sunInertia.w": "w_S", "sunInertia.phi": "phi_S", "caseInertia.w": "w_C",
                   "w_Ct": "w_C"}

CASES = {
    # the worm drives a load, with viscous bearings (the speed state's eigenvalue)
    "WormDrive": ({"eta_WG": 0.8, "eta_GW": 0.5, "mu_SC": 0.05, "mu_WC": 0.001, "w_S_start": 2.0},
                  {"tau_worm": 2.0, "tau_sun": -10.0, "Q_flow": 0.0}, "w_S"),
    # a high-bias Torsen (stick/slip) slipping under split traction
    "TorsenT1": ({"eta_WG": 0.7, "eta_GW": 0.1, "mu_SC": 0.05, "mu_WC": 0.002, "w_d_start": 1.0},
                 {"tau_case": 200.0, "w_case": 0.0, "a_case": 0.0, "tau_left": -20.0,
                  "tau_right": -80.0, "Q_flow": 0.0}, "w_d"),
}


def omc_state_name(name: str) -> str:
    short = name.strip("'").removeprefix("_D_outputAlias_")
    if short in OMC_STATE_NAMES:
        return OMC_STATE_NAMES[short]
    short = short.rsplit(".", 1)[-1]
    return OMC_STATE_NAMES.get(short, short)


def read_linear_model(path: Path) -> tuple[list, np.ndarray, np.ndarray]:
    """(state names, x0, A) of the linear model omc writes (linear_<Model>.mo)."""
    text = path.read_text()
    n = int(re.search(r"parameter Integer n\s*=\s*(\d+)", text).group(1))
    names = [""] * n
    for name, i in re.findall(r"Real\s+('?x_[^'=\s]+'?)\s*=\s*x\[(\d+)\]", text):
        names[int(i) - 1] = omc_state_name(name.strip("'")[2:])
    x0 = re.search(r"parameter Real x0\[n\]\s*=\s*\{([^}]*)\}", text).group(1)
    x0 = np.array([float(v) for v in x0.split(",")]) if x0.strip() else np.zeros(0)
    body = re.search(r"parameter Real A\[n,\s*n\]\s*=\s*(.*?);\s*\n\s*parameter", text, re.S).group(1)
    if "zeros" in body:
        return names, x0, np.zeros((n, n))
    rows = body.strip().lstrip("[").rstrip("]").split(";")
    A = np.array([[float(v) for v in row.split(",")] for row in rows]).reshape(n, n)
    return names, x0, A


def omc_linearize(name: str, parameters: dict, inputs: dict, cwd: Path):
    """omc's linearization of the twin at its start, inputs bound to the values given."""
    modifiers = ", ".join(f"{k}={v!r}" for k, v in {**parameters, **inputs}.items())
    (cwd / "point.mo").write_text(
        f"model LinearizationPoint\n  extends WormGear.FMU.{name}({modifiers});\n"
        "end LinearizationPoint;\n")
    out = omc.run_script([f'loadFile("{omc.PACKAGE}"); getErrorString();',
                          'loadFile("point.mo"); getErrorString();',
                          "setCommandLineOptions(\"--generateSymbolicLinearization\");",
                          "linearize(LinearizationPoint, stopTime=1e-9); getErrorString();"], cwd)
    path = cwd / "linear_LinearizationPoint.mo"
    assert path.exists(), out
    return read_linear_model(path)


@pytest.mark.parametrize("name", list(CASES))
def test_state_matrix_matches_omc_linearize(name, fmu_paths, tmp_path):
    require_native(fmu_paths[name], "the exact directional derivative")
    parameters, inputs, key_state = CASES[name]
    omc_names, x0, A_omc = omc_linearize(name, parameters, inputs, tmp_path)
    lin = linearize(fmu_paths[name], {k: v for k, v in parameters.items()
                                      if not k.endswith("_start")},
                    {n: v for n, v in zip(omc_names, x0) if n in ("phi_S", "w_S", "w_C", "w_d", "T")},
                    inputs)
    shared = [s for s in omc_names if s in lin.states]
    assert key_state in shared, (omc_names, lin.states)
    i_omc = [omc_names.index(s) for s in shared]
    i_fmu = [lin.states.index(s) for s in shared]
    ours = lin.A[np.ix_(i_fmu, i_fmu)]
    theirs = A_omc[np.ix_(i_omc, i_omc)]
    scale = max(np.max(np.abs(ours)), 1e-300)
    assert np.max(np.abs(ours - theirs)) <= 1e-6 * scale, (shared, ours, theirs)
    # the slip or speed mode's eigenvalue, which no choice of states changes
    k = lin.states.index(key_state)
    assert np.min(np.abs(np.linalg.eigvals(A_omc) - lin.A[k, k])) <= 1e-6 * scale
