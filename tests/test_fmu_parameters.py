"""Every bad parameter makes every FMU that has it answer fmi2Error, with a log line that
names the parameter; nothing crashes."""
import math

import pytest

from fmu_helpers import Instance, initialization_errors

GEOMETRY = {"frictionModel": 2, "frictionParameterization": 1}
EFFICIENCIES = {"frictionModel": 2, "frictionParameterization": 2}
THERMAL = {"frictionModel": 3}

# (id, start values, the name the message must contain)
GEAR_BAD = [
    ("ratio_zero", {"ratio": 0.0}, "ratio"),
    ("ratio_negative", {"ratio": -3.0}, "ratio"),
    ("thread_type", {"threadType": 3}, "threadType"),
    ("friction_model_low", {"frictionModel": 0}, "frictionModel"),
    ("friction_model_high", {"frictionModel": 4}, "frictionModel"),
    ("parameterization", {**EFFICIENCIES, "frictionParameterization": 3}, "frictionParameterization"),
    ("alpha_zero", {**GEOMETRY, "alpha": 0.0}, "alpha"),
    ("alpha_right_angle", {**GEOMETRY, "alpha": math.pi / 2}, "alpha"),
    ("lambda_zero", {**GEOMETRY, "lambda": 0.0}, "lambda"),
    ("lambda_right_angle", {**GEOMETRY, "lambda": math.pi / 2}, "lambda"),
    ("k_zero", {**GEOMETRY, "k": 0.0}, "k ="),
    ("worm_cannot_drive", {**GEOMETRY, "k": 1.0, "lambda": math.radians(60)}, "eta_WG"),
    ("eta_WG_zero", {**EFFICIENCIES, "eta_WG": 0.0}, "eta_WG"),
    ("eta_WG_above_one", {**EFFICIENCIES, "eta_WG": 1.01}, "eta_WG"),
    ("eta_GW_below_minus_one", {**EFFICIENCIES, "eta_GW": -1.01}, "eta_GW"),
    ("eta_GW_above_one", {**EFFICIENCIES, "eta_GW": 1.01}, "eta_GW"),
    ("p_th_zero", {**EFFICIENCIES, "p_th": 0.0}, "p_th"),
    ("mu_WC_negative", {"mu_WC": -0.1}, "mu_WC"),
    ("mu_SC_negative", {"mu_SC": -0.1}, "mu_SC"),
    ("nTable_one", {**THERMAL, "nTable": 1}, "nTable"),
    ("nTable_too_many", {**THERMAL, "nTable": 9}, "nTable"),
    ("T_table_not_increasing", {**THERMAL, "T_table[2]": 253.15}, "T_table"),
    ("eta_WG_table_zero", {**THERMAL, "eta_WG_table[2]": 0.0}, "eta_WG_table[2]"),
    ("eta_GW_table_above_one", {**THERMAL, "eta_GW_table[3]": 1.2}, "eta_GW_table[3]"),
    ("eta_GW_table_negative", {**THERMAL, "eta_GW_table[1]": -0.3}, "eta_GW_table[1]"),
    ("C_th_zero", {**THERMAL, "C_th": 0.0}, "C_th"),
]
MODEL_BAD = {
    "WormDrive": [
        ("J_P_zero", {"J_P": 0.0}, "J_P"),
        ("J_S_negative", {"J_S": -1.0}, "J_S"),
    ],
    "TorsenT1": [
        ("caseDrive", {"caseDrive": 3}, "caseDrive"),
        ("J_C_zero", {"J_C": 0.0}, "J_C"),
        ("J_L_zero", {"J_L": 0.0}, "J_L"),
        ("J_R_negative", {"J_R": -2.0}, "J_R"),
    ],
}
CASES = [(fmu, *case) for fmu in ("SunPlanetWormGear", "WormDrive", "TorsenT1") for case in GEAR_BAD]
CASES += [(fmu, *case) for fmu, cases in MODEL_BAD.items() for case in cases]


@pytest.mark.parametrize("kind", ["CS", "ME"])
@pytest.mark.parametrize("fmu,case,values,name", CASES, ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_bad_parameter_is_an_error_naming_it(fmu_paths, kind, fmu, case, values, name, capfd):
    with Instance(fmu_paths[fmu], kind, values) as inst:
        failed = initialization_errors(inst, capfd)
        assert failed is not None, f"{fmu} accepts {values}"
        status, errors = failed
        assert status == 3  # fmi2Error
        assert any(name in m for m in errors), inst.log.text
        assert any("range" in m or "must" in m for m in errors), inst.log.text


@pytest.mark.parametrize("fmu", ["SunPlanetWormGear", "WormDrive", "TorsenT1"])
def test_defaults_and_edges_of_the_ranges_are_accepted(fmu_paths, fmu):
    for values in ({}, {**EFFICIENCIES, "eta_WG": 1.0, "eta_GW": -1.0 if fmu != "WormDrive" else -0.5},
                   {**THERMAL, "nTable": 8, "T_table[8]": 500.0}, {"mu_WC": 0.0, "mu_SC": 0.0}):
        with Instance(fmu_paths[fmu], "CS", values) as inst:
            inst.initialize()
            assert not [m for s, _, m in inst.log.records if s >= 3]


def test_parameters_not_in_effect_are_not_checked(fmu_paths):
    """A geometry left invalid is ignored while efficiencies are given directly."""
    with Instance(fmu_paths["SunPlanetWormGear"], "CS", {**EFFICIENCIES, "k": -1.0, "alpha": 0.0}) as inst:
        inst.initialize()
        assert inst.get("eta_WG_eff") == 0.9
