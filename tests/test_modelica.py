"""WormGear.mo through a real Modelica compiler (rumoca): the package is valid, every
non-partial model compiles, every example simulates over its experiment and reproduces its
reference result, and the package functions agree with the numpy oracle.

The classes are enumerated from the source (wormgear.modelica.list_classes), never listed
by hand; rumoca confirms which of them are partial.
"""

from __future__ import annotations

import math
import pathlib
import re
import sys

import numpy as np
import pytest
import rumoca

from wormgear import modelica as wm
from wormgear import oracle

sys.path.insert(0, str(wm.ROOT / "scripts"))
import make_reference_results  # noqa: E402

CLASSES = wm.list_classes()
MODELS = wm.simulable_models()
PARTIALS = [c for c in CLASSES if c.partial and c.restriction in ("model", "block")]
EXAMPLES = wm.examples()


def short(c):
    return c.name.rsplit(".", 1)[-1]


def test_package_validates_without_diagnostics():
    diagnostics = rumoca.validate(str(wm.PACKAGE_FILE))
    assert [f"{d.level} line {d.line}: {d.message}" for d in diagnostics] == []


def test_enumeration_found_the_package_structure():
    names = {c.name for c in CLASSES}
    # the top-level sub-packages the architecture asks for
    for pkg in ("Interfaces", "Types", "Functions", "Components", "Examples", "FMU"):
        assert f"WormGear.{pkg}" in names
    assert len(EXAMPLES) >= 7
    assert len(MODELS) > len(EXAMPLES)


@pytest.mark.parametrize("cls", MODELS, ids=lambda c: c.name.removeprefix("WormGear."))
def test_every_non_partial_model_compiles(cls):
    model = wm.load(cls.name)
    flat = model.to_dict("flat")
    assert flat["is_partial"] is False
    structure = model.structure()
    assert structure.is_balanced, f"{cls.name}: {structure.n_equations} equations, {structure.n_unknowns} unknowns"


@pytest.mark.parametrize("cls", PARTIALS, ids=lambda c: c.name.removeprefix("WormGear."))
def test_partial_models_are_partial_for_the_compiler(cls):
    # confirms the source enumeration: what it calls partial, rumoca calls partial
    assert wm.load(cls.name).to_dict("flat")["is_partial"] is True


@pytest.mark.parametrize("cls", EXAMPLES, ids=short)
def test_example_simulates_over_its_experiment(cls):
    exp = cls.experiment
    assert exp.get("StopTime", 0) > 0 and exp.get("Interval", 0) > 0, f"{cls.name}: experiment annotation"
    _, r = wm.example_run(short(cls))
    t = r["time"]
    assert t[0] == pytest.approx(exp.get("StartTime", 0.0))
    assert t[-1] == pytest.approx(exp["StopTime"], rel=1e-12)
    # every point of the output grid; events add rows at their instants (LockedTorsen's torque
    # steps on the grid, TorsenSlipAndRelock's relock between two points)
    k = (t - exp.get("StartTime", 0.0)) / exp["Interval"]
    on_grid = np.abs(k - np.round(k)) < 1e-6
    n = round((exp["StopTime"] - exp.get("StartTime", 0.0)) / exp["Interval"])
    assert set(np.round(k[on_grid]).astype(int)) == set(range(n + 1))
    assert np.count_nonzero(~on_grid) <= 4
    bad = [n for n, v in r.items() if not np.all(np.isfinite(v))]
    assert bad == []


def test_every_example_has_exactly_one_reference_result():
    files = {p.stem for p in make_reference_results.REFERENCE_DIR.glob("*.csv")}
    assert files == {short(c) for c in EXAMPLES}


@pytest.mark.parametrize("cls", EXAMPLES, ids=short)
def test_example_reproduces_its_reference_result(cls):
    ref = make_reference_results.read_reference(make_reference_results.REFERENCE_DIR / f"{short(cls)}.csv")
    _, r = wm.example_run(short(cls))
    np.testing.assert_allclose(r["time"], ref["time"], rtol=0, atol=1e-12)
    assert len(ref) > 3
    worst = {}
    for name, column in ref.items():
        assert name in r, f"{name} no longer in the result of {cls.name}"
        scale = max(1.0, float(np.max(np.abs(column))))
        dev = float(np.max(np.abs(r[name] - column))) / scale
        worst[name] = dev
    assert max(worst.values()) < 1e-6, {k: v for k, v in worst.items() if v >= 1e-6}


# ------------------------------------------------------------------ functions vs oracle

FUNCTIONS_MODEL = """
model {name}
  import WormGear.Functions;
  parameter Real T_table[5] = {{250, 290, 330, 360, 9999}};
  parameter Real y_table[5] = {{0.7, 0.9, 0.95, 0.8, -5}};
  Real x = 200 + 20*time "sweeps 200..400";
  Real y_interp = Functions.interpolateHeld(x, T_table, y_table, 4);
  Real p = 8*(time - 5) "sweeps -40..40 W";
  Real f_a = Functions.meshFactor(p, 0.9, 0.7, 3);
  Real f_b = Functions.meshFactor(p, 0.45, -0.2, 3);
  Real f_c = Functions.meshFactor(p, 1, 1, 3);
  Real lam = 0.02 + 0.07*time "lead angle";
  Real eta_WG = Functions.wormToSunEfficiency(0.35, lam, 0.08);
  Real eta_GW = Functions.sunToWormEfficiency(0.35, lam, 0.08);
  Real eta_WG2;
  Real eta_GW2;
  Real bias_slip_left = Functions.biasRatio(0.5, 10, 30);
  Real bias_slip_right = Functions.biasRatio(-0.5, 10, 30);
  Real bias_no_slip = Functions.biasRatio(0, 10, 30);
  Real bias_no_torque = Functions.biasRatio(0.5, 0, 30);
  parameter Real p_star = Functions.lockingPower(0.45, -0.2, 3);
  Real p_star_v = p_star;
  Real p_star_none = Functions.lockingPower(0.9, 0.7, 3);
  Real g_min_lock = Functions.meshSlopeMin(0.45, -0.22);
  Real g_min_torsen = Functions.meshSlopeMin(0.75, 0.5);
  Real g_min_near = Functions.meshSlopeMin(0.75, 0.05);
  Real g_min_ideal = Functions.meshSlopeMin(1, 1);
  Real reserve_in = Functions.lockReserve(100, 250, 0.5, 1.25);
  Real reserve_out = Functions.lockReserve(100, 700, 0.5, 1.25);
  Real reserve_opposite = Functions.lockReserve(100, -50, -0.1, 1.25);
  Real unlock_left = Functions.unlockDirection(700, 100, 0.5, 1.25);
  Real unlock_right = Functions.unlockDirection(100, 700, 0.5, 1.25);
  Real increasing_ok = if Functions.strictlyIncreasing(T_table, 4) then 1 else 0;
  Real increasing_bad = if Functions.strictlyIncreasing({{1, 2, 2}}) then 1 else 0;
  Real increasing_short = if Functions.strictlyIncreasing(T_table, 1) then 1 else 0;
  Real within_ok = Functions.firstOutside(y_table, 4, 0, 1);
  Real within_bad = Functions.firstOutside(y_table, 5, 0, 1);
  Real within_first = Functions.firstOutside({{2, 0.5, 0}}, 3, 0, 1);
equation
  (eta_WG2, eta_GW2) = Functions.geometryEfficiencies(0.35, lam, 0.08);
end {name};
"""


@pytest.fixture(scope="module")
def functions_result():
    _, r = wm.run_source(FUNCTIONS_MODEL, dict(StopTime=10.0, Interval=0.01, Tolerance=1e-8))
    return r


def test_table_interpolation_holds_the_end_values(functions_result):
    r = functions_result
    expected = np.interp(r["x"], [250, 290, 330, 360], [0.7, 0.9, 0.95, 0.8])  # first 4 points
    np.testing.assert_allclose(r["y_interp"], expected, rtol=0, atol=1e-14)
    assert r["y_interp"][0] == 0.7 and r["y_interp"][-1] == 0.8   # held below and above


def test_mesh_factor_matches_the_oracle(functions_result):
    r = functions_result
    for col, (eta_WG, eta_GW) in (("f_a", (0.9, 0.7)), ("f_b", (0.45, -0.2)), ("f_c", (1.0, 1.0))):
        np.testing.assert_allclose(r[col], oracle.mesh_factor(r["p"], eta_WG, eta_GW, 3.0), rtol=1e-14, atol=1e-14)
    assert np.all(r["f_c"] == 1.0)                       # eta = 1: exactly ideal
    # asymptotes and the ideal point of physics.md
    assert r["f_a"][-1] == pytest.approx(1 / 0.9, rel=1e-12)
    assert r["f_a"][0] == pytest.approx(0.7, rel=1e-12)
    i0 = np.argmin(np.abs(r["p"]))
    assert r["p"][i0] == pytest.approx(0, abs=1e-12) and r["f_b"][i0] == pytest.approx(1.0, abs=1e-12)
    # dissipation p*(f - 1) is never negative
    assert np.all(r["p"] * (r["f_b"] - 1) >= -1e-12)


def test_geometry_efficiencies_match_the_oracle(functions_result):
    r = functions_result
    eta_WG, eta_GW = oracle.geometry_efficiencies(0.35, r["lam"], 0.08)
    for a, b in ((r["eta_WG"], eta_WG), (r["eta_GW"], eta_GW), (r["eta_WG2"], eta_WG), (r["eta_GW2"], eta_GW)):
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-14)
    assert np.any(r["eta_GW"] < 0) and np.any(r["eta_GW"] > 0)   # the sweep crosses self-locking


def test_locking_power_is_the_root_of_the_mesh_factor(functions_result):
    r = functions_result
    p_star = r["p_star_v"][0]
    assert p_star == pytest.approx(oracle.creep_power(0.45, -0.2, 3.0), rel=1e-12)
    assert float(oracle.mesh_factor(p_star, 0.45, -0.2, 3.0)) == pytest.approx(0.0, abs=1e-12)
    assert r["p_star_none"][0] == 0.0


def test_mesh_slope_minimum_matches_the_oracle(functions_result):
    r = functions_result
    for col, effs in (("g_min_lock", (0.45, -0.22)), ("g_min_torsen", (0.75, 0.5)),
                      ("g_min_near", (0.75, 0.05))):
        assert r[col][0] == pytest.approx(oracle.mesh_slope_min(*effs), rel=1e-9), col
    assert r["g_min_lock"][0] < -0.22 < 0 < r["g_min_torsen"][0]   # dips below f's minimum
    assert r["g_min_ideal"][0] == 1.0


def test_lock_reserve_and_unlock_direction(functions_result):
    r = functions_result
    # worm-side intervals 100*[0.5, 1.25] = [50, 125] and 250*[...] = [125, 312.5]: touch
    assert r["reserve_in"][0] == pytest.approx(0.0, abs=1e-12)
    assert r["reserve_out"][0] == pytest.approx(125 - 350)
    assert r["reserve_opposite"][0] > 0                    # self-locking: holds opposite signs
    assert r["unlock_left"][0] == 1 and r["unlock_right"][0] == -1


def test_bias_ratio_function(functions_result):
    r = functions_result
    assert r["bias_slip_left"][0] == 3.0        # left faster: slow (right) over fast (left)
    assert r["bias_slip_right"][0] == pytest.approx(1 / 3)
    assert r["bias_no_slip"][0] == 3.0          # not slipping: larger over smaller torque
    assert r["bias_no_torque"][0] == 0.0        # the divisor is 0: reported as 0


def test_check_functions(functions_result):
    r = functions_result
    assert r["increasing_ok"][0] == 1 and r["increasing_bad"][0] == 0 and r["increasing_short"][0] == 0
    assert r["within_ok"][0] == 0 and r["within_bad"][0] == 5 and r["within_first"][0] == 1


def test_every_class_has_a_documentation_annotation():
    """A user browsing the package in OMEdit or Dymola finds a page on every class."""
    undocumented = [c.name for c in wm.list_classes() if not c.documented]
    assert not undocumented, undocumented


def test_the_conversion_script_covers_what_changed_since_1_0_0():
    """Models built with 1.0.0 keep working: the package names its conversion script, and
    the script renames the Torsen's flange, keeps the gears' own thermal mass and maps the
    removed parts to the MSL's."""
    text = wm.PACKAGE_FILE.read_text()
    script = re.search(r'conversion\(from\(version="1.0.0", script="modelica://WormGear/([^"]+)"', text)
    assert script, "no conversion annotation from 1.0.0"
    body = (wm.PACKAGE_FILE.parent / script.group(1)).read_text()
    assert 'convertElement("WormGear.Components.TorsenT1", "housing", "carrier")' in body
    for cls in ("SunPlanetWormGear", "TorsenT1"):
        assert f'convertModifiers("WormGear.Components.{cls}", fill("", 0), {{"useThermalMass=true"}})' in body
    known = {c.name for c in wm.list_classes()}
    for old, new in re.findall(r'convertClass\("([^"]+)", "([^"]+)"\)', body):
        assert old not in known and new.startswith("Modelica."), (old, new)
