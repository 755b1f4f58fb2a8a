"""The Modelica twins WormGear.FMU.<Name> have exactly the interfaces the FMUs declare in
fmu/models (names, causality, units, parameter defaults, enumeration literals), and
behave as their declarations say (energy bookkeeping, speed drive of the Torsen case).
"""

from __future__ import annotations

import pathlib
import tomllib

import numpy as np
import pytest

from wormgear import fmubuild
from wormgear import modelica as wm
from wormgear import oracle

MODELS_DIR = wm.ROOT / "fmu" / "models"
FMU_NAMES = sorted(p.parent.name for p in MODELS_DIR.glob("*/model.toml"))


def declaration(name: str) -> dict:
    """The variables and enumerations of one FMU, includes resolved, start overrides applied."""
    path = MODELS_DIR / name / "model.toml"
    decl = tomllib.loads(path.read_text())
    variables, enums = [], []
    for inc in decl["model"].get("include", []):
        inc_decl = tomllib.loads((path.parent / inc).read_text())
        variables += inc_decl.get("variable", [])
        enums += inc_decl.get("enumeration", [])
    variables += decl.get("variable", [])
    enums += decl.get("enumeration", [])
    # the FMI layer's parameters, which every FMU has after the model's own
    variables += tomllib.loads((MODELS_DIR / fmubuild.LAYER_PARAMETERS).read_text())["variable"]
    overrides = decl.get("start_overrides", {})
    for v in variables:
        if v["name"] in overrides:
            v["start"] = overrides[v["name"]]
    return dict(variables=variables, enumerations=enums)


def modelica_enumerations() -> dict:
    """Literal names, in order, of every enumeration type of the package."""
    tokens = list(wm.tokenize(wm.PACKAGE_FILE.read_text()))
    out = {}
    for i, (kind, text, _) in enumerate(tokens):
        if text == "enumeration" and tokens[i - 1][1] == "=" and tokens[i - 3][1] == "type":
            name = tokens[i - 2][1]
            literals, j, depth = [], i + 2, 1
            expect_literal = True
            while depth:
                t = tokens[j]
                if t[1] == "(":
                    depth += 1
                elif t[1] == ")":
                    depth -= 1
                elif depth == 1 and t[1] == ",":
                    expect_literal = True
                elif depth == 1 and t[0] == "ident" and expect_literal:
                    literals.append(t[1])
                    expect_literal = False
                j += 1
            out[f"WormGear.Types.{name}"] = literals
    return out


@pytest.mark.parametrize("name", FMU_NAMES)
def test_twin_exists_for_every_fmu(name):
    assert f"WormGear.FMU.{name}" in {c.name for c in wm.simulable_models()}


def test_enumerations_have_the_declared_literals_in_order():
    mo = modelica_enumerations()
    declared = {}
    for name in FMU_NAMES:
        for e in declaration(name)["enumerations"]:
            declared[e["name"]] = [item[0] for item in e["items"]]
    assert declared, "no enumerations declared"
    for type_name, literals in declared.items():
        assert mo.get(type_name) == literals, type_name


@pytest.mark.parametrize("name", FMU_NAMES)
def test_inputs_and_outputs_match_the_declaration(name):
    model = wm.load(f"WormGear.FMU.{name}")
    decl = [v for v in declaration(name)["variables"] if v.get("causality") in ("input", "output")]
    inputs = {v["name"]: v for v in decl if v["causality"] == "input"}
    outputs = {v["name"]: v for v in decl if v["causality"] == "output"}
    assert set(model.inputs.names) == set(inputs)
    twin_outputs = set(model.outputs.names) | (set(model.states.names) & set(outputs))
    # rumoca lists continuous outputs; discrete ones (TorsenT1's locked) appear in results
    discrete = {n for n, v in outputs.items() if v["type"] in ("Boolean", "Integer")}
    assert twin_outputs == set(outputs) - discrete
    flat = {v["name"]: v for v in model.to_dict()["storage"]["variables"]}
    for n in discrete:
        assert flat[n]["attributes"]["causality"] == "output" and flat[n]["variability"] == "discrete", n
        assert flat[n]["attributes"]["description"] == outputs[n]["description"], n
    for n, v in inputs.items():
        assert model.inputs[n].unit == v["unit"], n
        assert model.inputs[n].description == v["description"], n
    for n in model.outputs.names:
        assert model.outputs[n].unit == outputs[n]["unit"], n
        assert model.outputs[n].description == outputs[n]["description"], n


def twin_probe_source(name: str, decl: dict) -> str:
    bindings = ", ".join(f"{v['name']}=0" for v in decl["variables"] if v.get("causality") == "input")
    lines = []
    for v in decl["variables"]:
        if v.get("causality"):
            continue
        n = v["name"]
        if v.get("size"):
            lines.append(f"  Real q_{n}[size(d.{n}, 1)] = d.{n};\n")
        elif v["type"].startswith("WormGear.Types."):
            lines.append(f"  Real q_{n} = Integer(d.{n});\n")
        else:
            lines.append(f"  Real q_{n} = d.{n};\n")
    return "model {name}\n  WormGear.FMU.%s d(%s);\n%send {name};\n" % (name, bindings, "".join(lines))


@pytest.mark.parametrize("name", FMU_NAMES)
def test_parameters_have_the_declared_defaults_and_units(name):
    decl = declaration(name)
    params = [v for v in decl["variables"] if not v.get("causality")]
    assert len(params) >= 17
    model, r = wm.run_source(twin_probe_source(name, decl), dict(StopTime=1e-6, Interval=1e-6))
    for v in params:
        n = v["name"]
        if v.get("size"):
            got = [r[f"q_{n}[{i}]"][0] for i in range(1, v["size"] + 1)]
            assert f"q_{n}[{v['size'] + 1}]" not in r, n
            assert got == pytest.approx(v["start"], rel=1e-15), n
        else:
            assert r[f"q_{n}"][0] == pytest.approx(v["start"], rel=1e-15), n
        info = model.parameters[f"d.{n}"]
        if v.get("unit") and v["type"] == "Real":
            assert info.unit == v["unit"], n


def test_twin_parameter_defaults_equal_the_oracle_defaults():
    # the gear component and the oracle agree on the defaults of physics.md's parameters
    p = wm.gear_parameters("WormGear.Examples.PowerFlowRegimes", modifiers=(
        "gear(ratio=25, eta_WG=0.9, eta_GW=0.7, p_th=1, mu_WC=0, mu_SC=0)"))
    assert p == oracle.GearParameters()


# ------------------------------------------------------------------ behaviour of the twins

def test_worm_drive_twin_energy_and_angles():
    src = ("model {name}\n  WormGear.FMU.WormDrive d(tau_worm=2, tau_sun=-5, Q_flow=0, phi_S_start=1, "
           "w_S_start=0.3, mu_WC=1e-4, mu_SC=0.01);\nend {name};\n")
    _, r = wm.run_source(src, dict(StopTime=1.0, Interval=0.01, Tolerance=1e-10))
    p = oracle.GearParameters(mu_WC=1e-4, mu_SC=0.01)
    assert r["d.phi_S"][0] == 1.0 and r["d.w_S"][0] == 0.3 and r["d.phi_P"][0] == 0.0
    np.testing.assert_allclose(r["d.phi_P"], oracle.r_wg(p) * (r["d.phi_S"] - 1.0), rtol=1e-10, atol=1e-10)
    dE = r["d.E_kin"] - r["d.E_kin"][0]
    assert float(np.max(np.abs(r["d.W_in"] - dE - r["d.E_loss"]))) < 1e-8 * float(np.max(np.abs(r["d.W_in"])))
    assert np.all(r["d.E_heat"] == 0) and np.all(r["d.T"] == p.T_start)
    for i in range(0, len(r["time"]), 10):
        fo = oracle.worm_drive_forces(p, 0.001, 0.5, 2.0, -5.0, r["d.w_S"][i])
        assert r["d.a_S"][i] == pytest.approx(fo["a_S"], rel=1e-8, abs=1e-10)
        assert r["d.tau_P"][i] == pytest.approx(fo["tau_P"], rel=1e-8, abs=1e-10)


def test_torsen_twin_speed_drive():
    src = ("model {name}\n  WormGear.FMU.TorsenT1 d(caseDrive=WormGear.Types.CaseDrive.Speed, w_case=10 + 2*time, "
           "a_case=2, tau_case=0, tau_left=-10, tau_right=-120, Q_flow=0, w_d_start=0.5);\nend {name};\n")
    _, r = wm.run_source(src, dict(StopTime=2.0, Interval=0.01, Tolerance=1e-10))
    p = oracle.GearParameters(ratio=4, eta_WG=0.75, eta_GW=0.5)
    np.testing.assert_allclose(r["d.w_C"], 10 + 2 * r["time"], rtol=1e-12)
    assert r["d.w_d"][0] == 0.5
    # the torque the prescribed motion needs: case inertia plus the reaction of both gears
    np.testing.assert_allclose(r["d.tau_case_drive"], 0.05 * 2 + r["d.tau_axle_L"] + r["d.tau_axle_R"], rtol=1e-10)
    dE = r["d.E_kin"] - r["d.E_kin"][0]
    assert float(np.max(np.abs(r["d.W_in"] - dE - r["d.E_loss"]))) < 1e-8 * float(np.max(np.abs(r["d.W_in"])))
    assert r["d.bias_ratio"][-1] == pytest.approx(oracle.torsen_bias_ratio(p), rel=1e-6)
    for i in range(0, len(r["time"]), 20):
        fo = oracle.torsen_forces(p, (r["d.w_C"][i], r["d.w_d"][i]), dict(w_case=r["d.w_C"][i], a_case=2.0,
                                  tau_left=-10.0, tau_right=-120.0), 0.05, 1.0, 1.0, oracle.CASE_SPEED)
        assert r["d.tau_axle_L"][i] == pytest.approx(fo["tau_axle_L"], rel=1e-8)
        assert r["d.tau_axle_R"][i] == pytest.approx(fo["tau_axle_R"], rel=1e-8)


def test_torsen_twin_thermal_bookkeeping():
    src = ("model {name}\n  WormGear.FMU.TorsenT1 d(frictionModel=WormGear.Types.FrictionModel."
           "TemperatureDependentEfficiency, tau_case=200, w_case=0, a_case=0, tau_left=-10, tau_right=-120, "
           "Q_flow=-5);\nend {name};\n")
    _, r = wm.run_source(src, dict(StopTime=2.0, Interval=0.01, Tolerance=1e-10))
    np.testing.assert_allclose(r["d.E_heat"], -5 * r["time"], rtol=1e-10, atol=1e-10)
    err = 500 * (r["d.T"] - 293.15) - r["d.E_loss"] - r["d.E_heat"]
    assert float(np.max(np.abs(err))) < 1e-7 * r["d.E_loss"][-1]
    assert r["d.T"][-1] > 294


def test_gear_twin_follows_the_oracle():
    src = ("model {name}\n  WormGear.FMU.SunPlanetWormGear d(w_P=50*sin(time), w_C=1 + 0.2*time, "
           "tau_S=-20*cos(0.3*time), Q_flow=3, frictionModel=WormGear.Types.FrictionModel."
           "TemperatureDependentEfficiency, nTable=4, mu_SC=0.01);\nend {name};\n")
    _, r = wm.run_source(src, dict(StopTime=20.0, Interval=0.05, Tolerance=1e-10))
    p = oracle.GearParameters(frictionModel=oracle.TEMPERATURE_DEPENDENT, mu_SC=0.01,
                              T_table=(253.15, 293.15, 373.15, 393.15), eta_WG_table=(0.8, 0.9, 0.92, 0.92),
                              eta_GW_table=(0.6, 0.75, 0.8, 0.8))
    t = r["time"]
    want = oracle.gear_state(p, 50 * np.sin(t), 1 + 0.2 * t, -20 * np.cos(0.3 * t), r["d.T"])
    for k in ("w_S", "tau_P", "tau_C", "P_loss", "p_mesh", "f_mesh"):
        np.testing.assert_allclose(r[f"d.{k}"], want[k], rtol=1e-11, atol=1e-11, err_msg=k)
    np.testing.assert_allclose(r["d.eta_WG_eff"], want["eta_WG"], rtol=1e-13)
    err = p.C_th * (r["d.T"] - p.T_start) - r["d.E_loss"] - r["d.E_heat"]
    assert float(np.max(np.abs(err))) < 1e-7 * r["d.E_loss"][-1]
    np.testing.assert_allclose(r["d.E_heat"], 3 * t, rtol=1e-10, atol=1e-10)
