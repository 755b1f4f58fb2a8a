"""The FMUs' exact Jacobians against OpenModelica's own linearization (omc `linearize()`)
of the twins in WormGear.FMU: A of the worm drive and of a slipping Torsen at the same
operating point, entry by entry over the states both name alike, and B of the worm drive.
Skipped, with the reason, where omc is not installed; the reader of omc's linear model is
tested anyway."""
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
    short = name.strip("'").removeprefix(f"{TWIN}.")
    short = short.removeprefix("$outputAlias_").removeprefix("_D_outputAlias_")
    if short in OMC_STATE_NAMES:
        return OMC_STATE_NAMES[short]
    short = short.rsplit(".", 1)[-1]
    return OMC_STATE_NAMES.get(short, short)


TWIN = "twin"   # the component name of the twin in the model omc linearizes
MECHANICAL = ("phi_S", "w_S", "w_C", "w_d", "T")   # the states that set the operating point


def _matrix(text: str, name: str, rows: int, cols: int) -> np.ndarray:
    body = re.search(rf"parameter Real {name}\[[^\]]*\]\s*=\s*(zeros\([^)]*\)|\[[^\]]*\])",
                     text).group(1)
    if body.startswith("zeros") or rows * cols == 0:
        return np.zeros((rows, cols))
    lines = body.strip().lstrip("[").rstrip("]").split(";")
    return np.array([[float(v) for v in line.split(",")] for line in lines]).reshape(rows, cols)


def _names(text: str, vector: str, count: int) -> list:
    names = [""] * count
    for name, i in re.findall(rf"Real\s+'?{vector}_([^'=\s]+)'?\s*=\s*{vector}\[(\d+)\]", text):
        names[int(i) - 1] = name
    return names


def read_linear_model(path: Path) -> dict:
    """The linear model omc writes (linearized_model.mo since OpenModelica 1.16,
    linear_<Model>.mo before: both layouts): states (in the FMUs' names), x0, inputs, A, B."""
    text = path.read_text()
    n = int(re.search(r"parameter Integer n\s*=\s*(\d+)", text).group(1))
    m_given = re.search(r"parameter Integer (?:m|k)\s*=\s*(\d+)", text)
    m = int(m_given.group(1)) if m_given else 0
    x0 = re.search(r"parameter Real x0\[[^\]]*\]\s*=\s*\{([^}]*)\}", text).group(1)
    x0 = np.array([float(v) for v in x0.split(",")]) if x0.strip() else np.zeros(0)
    return {"states": [omc_state_name(s) for s in _names(text, "x", n)],
            "inputs": _names(text, "u", m), "x0": x0,
            "A": _matrix(text, "A", n, n), "B": _matrix(text, "B", n, m)}


def omc_linearize(name: str, parameters: dict, inputs: dict | None, cwd: Path) -> dict:
    """omc's linearization of the twin at its start: with inputs given, the twin is a
    component with them bound (no input columns: omc keeps a top-level input an input, at
    0, even when a modifier binds it); without, its inputs stay top-level, at 0."""
    modifiers = ", ".join(f"{k}={v!r}" for k, v in {**parameters, **(inputs or {})}.items())
    body = (f"  WormGear.FMU.{name} {TWIN}({modifiers});" if inputs is not None
            else f"  extends WormGear.FMU.{name}({modifiers});")
    (cwd / "point.mo").write_text(f"model LinearizationPoint\n{body}\nend LinearizationPoint;\n")
    out = omc.run_script([f'loadFile("{omc.PACKAGE}"); getErrorString();',
                          'loadFile("point.mo"); getErrorString();',
                          "setCommandLineOptions(\"--generateSymbolicLinearization\");",
                          "linearize(LinearizationPoint, stopTime=0); getErrorString();"], cwd)
    written = [cwd / "linearized_model.mo", cwd / "linear_LinearizationPoint.mo"]
    path = next((p for p in written if p.exists()), None)
    assert path is not None, out
    return read_linear_model(path)


def compare(fmu_path, parameters, inputs, theirs, key_state, with_inputs: bool) -> None:
    """Our A (and B) at omc's x0 against omc's, over the states both name alike."""
    lin = linearize(fmu_path, {k: v for k, v in parameters.items() if not k.endswith("_start")},
                    {n: v for n, v in zip(theirs["states"], theirs["x0"]) if n in MECHANICAL},
                    inputs or {})
    shared = [s for s in theirs["states"] if s in lin.states]
    assert key_state in shared, (theirs["states"], lin.states)
    i_omc = [theirs["states"].index(s) for s in shared]
    i_fmu = [lin.states.index(s) for s in shared]
    ours, A = lin.A[np.ix_(i_fmu, i_fmu)], theirs["A"][np.ix_(i_omc, i_omc)]
    scale = max(np.max(np.abs(ours)), 1e-300)
    assert np.max(np.abs(ours - A)) <= 1e-6 * scale, (shared, ours, A)
    # the slip or speed mode's eigenvalue, which no choice of states changes
    k = lin.states.index(key_state)
    assert np.min(np.abs(np.linalg.eigvals(theirs["A"]) - lin.A[k, k])) <= 1e-6 * scale
    if with_inputs:
        assert sorted(theirs["inputs"]) == sorted(lin.inputs)
        j_fmu = [lin.inputs.index(u) for u in theirs["inputs"]]
        ours_B, B = lin.B[np.ix_(i_fmu, j_fmu)], theirs["B"][i_omc]
        scale_B = max(np.max(np.abs(ours_B)), 1e-300)
        assert np.max(np.abs(ours_B - B)) <= 1e-6 * scale_B, (shared, theirs["inputs"], ours_B, B)


@omc.needs_omc
@pytest.mark.parametrize("name", list(CASES))
def test_state_matrix_matches_omc_linearize(name, fmu_paths, tmp_path):
    """At the loaded operating point (the twin's inputs bound): A entry by entry."""
    require_native(fmu_paths[name], "the exact directional derivative")
    parameters, inputs, key_state = CASES[name]
    theirs = omc_linearize(name, parameters, inputs, tmp_path)
    compare(fmu_paths[name], parameters, inputs, theirs, key_state, with_inputs=False)


@omc.needs_omc
def test_input_matrix_matches_omc_linearize(fmu_paths, tmp_path):
    """The worm drive with its inputs top-level (omc linearizes at inputs 0): A and B."""
    require_native(fmu_paths["WormDrive"], "the exact directional derivative")
    parameters, _, key_state = CASES["WormDrive"]
    theirs = omc_linearize("WormDrive", parameters, None, tmp_path)
    compare(fmu_paths["WormDrive"], parameters, None, theirs, key_state, with_inputs=True)


NEW_LAYOUT = """model linearized_model "LinearizationPoint"
  parameter Integer n = 2 "number of states";
  parameter Integer m = 0 "number of inputs";
  parameter Integer p = 0 "number of outputs";
  parameter Real x0[n] = {0.5, 2};
  parameter Real u0[m] = {};

  parameter Real A[n, n] =
\t[0, 1;
\t0, -0.05];

  parameter Real B[n, m] = zeros(n, m);
  Real x[n](start=x0);
  Real 'x_sunInertia.phi' = x[1];
  Real 'x_$outputAlias_w_S' = x[2];
equation
  der(x) = A * x + B * u;
end linearized_model;
"""

OLD_LAYOUT = """model linear_LinearizationPoint
  parameter Integer n = 2; // states
  parameter Integer k = 0; // top-level inputs
  parameter Real x0[2] = {0, 1.5};
  parameter Real A[2,2] = [0, 2.5e-1; -1e-3, -0.25];
  parameter Real B[2,0] = zeros(2,0);
  Real x[2](start=x0);
  Real 'x_caseInertia.w' = x[1];
  Real 'x_differential.w_d' = x[2];
equation
  der(x) = A * x + B * u;
end linear_LinearizationPoint;
"""


@pytest.mark.parametrize("text, names, x0, A", [
    (NEW_LAYOUT, ["phi_S", "w_S"], [0.5, 2.0], [[0.0, 1.0], [0.0, -0.05]]),
    (OLD_LAYOUT, ["w_C", "w_d"], [0.0, 1.5], [[0.0, 0.25], [-1e-3, -0.25]]),
])
def test_reads_both_layouts_of_omcs_linear_model(tmp_path, text, names, x0, A):
    path = tmp_path / "linear.mo"
    path.write_text(text)
    got = read_linear_model(path)
    assert got["states"] == names and got["inputs"] == []
    np.testing.assert_array_equal(got["x0"], x0)
    np.testing.assert_array_equal(got["A"], A)
