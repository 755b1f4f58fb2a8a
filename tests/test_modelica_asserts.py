"""Every parameter check of WormGear.mo fires: for each assert, a model with a bad value
of its parameter is simulated by rumoca and must stop with that assert's message, while
the same value of a parameter the chosen friction model does not use is accepted.

The set of checked parameters is read from the assert messages in the source, so a new
assert without a case here fails test_every_assert_has_a_failing_case.
"""

from __future__ import annotations

import re

import pytest
import rumoca

from wormgear import modelica as wm

GEAR = "WormGear.Examples.PowerFlowRegimes"       # constant efficiency, given directly
THERMAL = "WormGear.Examples.ThermalWarmUp"       # temperature-dependent efficiency
GEO = "frictionParameterization=WormGear.Types.FrictionParameterization.FrictionCoefficientAndGeometry"
SHORT = dict(StopTime=0.01, Interval=0.005, Tolerance=1e-8)

WORM_DRIVE = "model {{name}}\n  WormGear.FMU.WormDrive d({mods}tau_worm=1, tau_sun=0, Q_flow=0);\nend {{name}};\n"
TORSEN = ("model {{name}}\n  WormGear.FMU.TorsenT1 d({mods}tau_case=10, w_case=1, a_case=0, tau_left=0, "
          "tau_right=0, Q_flow=0);\nend {{name}};\n")

# (parameter named in the message, base model or source template, modifiers, message fragment)
CASES = [
    ("ratio", GEAR, "gear(ratio=0)", "parameter ratio = 0 is out of range"),
    ("ratio", GEAR, "gear(ratio=-25)", "parameter ratio = -25 is out of range"),
    ("mu_WC", GEAR, "gear(mu_WC=-0.1)", "parameter mu_WC = -0.1 is out of range"),
    ("mu_SC", GEAR, "gear(mu_SC=-0.1)", "parameter mu_SC = -0.1 is out of range"),
    ("p_th", GEAR, "gear(p_th=0)", "parameter p_th = 0 is out of range"),
    ("p_th", GEAR, "gear(p_th=-1)", "parameter p_th = -1 is out of range"),
    ("alpha", GEAR, f"gear({GEO}, alpha=0)", "parameter alpha = 0 rad is out of range"),
    ("alpha", GEAR, f"gear({GEO}, alpha=1.6)", "parameter alpha = 1.6 rad is out of range"),
    ("lambda", GEAR, f"gear({GEO}, lambda=0)", "parameter lambda = 0 rad is out of range"),
    ("lambda", GEAR, f"gear({GEO}, lambda=1.6)", "parameter lambda = 1.6 rad is out of range"),
    ("k", GEAR, f"gear({GEO}, k=0)", "parameter k = 0 is out of range"),
    ("k, lambda, alpha", GEAR, f"gear({GEO}, k=2, lambda=0.5)", "the worm cannot drive the sun"),
    ("eta_WG", GEAR, "gear(eta_WG=0)", "parameter eta_WG = 0 is out of range"),
    ("eta_WG", GEAR, "gear(eta_WG=1.01)", "parameter eta_WG = 1.01 is out of range"),
    ("eta_GW", GEAR, "gear(eta_GW=-1.01)", "parameter eta_GW = -1.01 is out of range"),
    ("eta_GW", GEAR, "gear(eta_GW=1.01)", "parameter eta_GW = 1.01 is out of range"),
    ("T_table", THERMAL, "gear(T_table={300, 290, 373.15})", "parameter T_table must be strictly increasing"),
    ("T_table", THERMAL, "gear(T_table={-10, 293.15, 373.15})", "parameter T_table is out of range"),
    ("eta_WG_table", THERMAL, "gear(eta_WG_table={0.8, 1.2, 0.92})", "parameter eta_WG_table[2] is out of range"),
    ("eta_WG_table", THERMAL, "gear(eta_WG_table={0, 0.9, 0.92})", "parameter eta_WG_table[1] is out of range"),
    ("eta_GW_table", THERMAL, "gear(eta_GW_table={0.6, 0.75, -0.1})", "parameter eta_GW_table[3] is out of range"),
    ("eta_WG_table", THERMAL, "gear(eta_WG_table={0.8, 0.9})", "parameter eta_WG_table has 2 points, T_table has 3"),
    ("eta_GW_table", THERMAL, "gear(eta_GW_table={0.6, 0.7, 0.8, 0.8})", "parameter eta_GW_table has 4 points, T_table has 3"),
    # nTable is the FMUs' (fixed-size tables); the components use every point (final)
    ("nTable", WORM_DRIVE, "frictionModel=WormGear.Types.FrictionModel.TemperatureDependentEfficiency, nTable=1, ", "parameter nTable = 1 is out of range"),
    ("nTable", WORM_DRIVE, "frictionModel=WormGear.Types.FrictionModel.TemperatureDependentEfficiency, nTable=9, ", "parameter nTable = 9 is out of range"),
    ("C_th", THERMAL, "gear(C_th=0)", "parameter C_th = 0 is out of range"),
    ("T_start", THERMAL, "gear(T_start=-1)", "parameter T_start = -1 is out of range"),
    ("J_P", WORM_DRIVE, "J_P=0, ", "parameter J_P = 0 is out of range"),
    ("J_S", WORM_DRIVE, "J_S=-1, ", "parameter J_S = -1 is out of range"),
    # a drum lowering at the start with no worm torque: the self-locking mesh jams at t = 0
    ("jamHandled", "WormGear.Examples.HeavySelfLockingHoist",
     "gear(jamHandled=false), drum(w(start=-1, fixed=true))", "the limit law jams"),
    ("eta_GW", TORSEN, "eta_GW=-0.1, w_d_start=1, ", "parameter eta_GW = -0.1 makes the differential self-locking"),
    ("J_C", TORSEN, "J_C=0, ", "parameter J_C = 0 is out of range"),
    ("J_L", TORSEN, "J_L=0, ", "parameter J_L = 0 is out of range"),
    ("J_R", TORSEN, "J_R=0, ", "parameter J_R = 0 is out of range"),
    ("C", "model {{name}}\n  WormGear.Thermal.HeatCapacitor c({mods}T(fixed=true));\nend {{name}};\n", "C=0, ",
     "parameter C = 0 is out of range"),
]

# the same kind of value where the friction model (or drive) does not use the parameter
ACCEPTED = [
    (GEAR, "gear(alpha=0, lambda=0, k=0)"),                                    # efficiencies given
    (GEAR, "gear(C_th=0, T_start=-1, T_table={3, 2, 1})"),                     # no thermal model
    (GEAR, "gear(frictionModel=WormGear.Types.FrictionModel.NoMeshingLosses, p_th=0, eta_WG=0)"),
    (THERMAL, "gear(eta_WG=0, eta_GW=5)"),                                     # tables in effect
    (WORM_DRIVE, "frictionModel=WormGear.Types.FrictionModel.TemperatureDependentEfficiency, nTable=2, T_table={{250, 300, 0, 0, 0, 0, 0, 0}}, "   # only 2 points used
     "eta_WG_table={{0.8, 0.9, 7, 7, 7, 7, 7, 7}}, "),
    (TORSEN, "caseDrive=WormGear.Types.CaseDrive.Speed, J_C=0, "),              # speed drive needs no J_C
    (GEAR, "gear(eta_WG=1, eta_GW=-1)"),                                       # range ends included
]


def build(base, modifiers):
    if base.startswith("model "):
        return wm.load_source(base.format(mods=modifiers).format(name=(n := wm.unique_name("Bad"))), n,
                              wm.shared_session())
    return wm.load_variant(base, modifiers, wm.unique_name("Bad"), wm.shared_session())


# rumoca evaluates the equations at t = 0 before it checks the asserts: with these values a
# division by zero or a singular thermal equation stops it first (a SimulationError, but not
# the assert's message). The equations stay as documented (no guarded copies); tools that
# check parameter asserts before the initial solve, OpenModelica among them, give the
# message (test_openmodelica.py runs these cases in omc).
RUMOCA_EVALUATES_FIRST = {"ratio:gear(ratio=0)", "C_th:gear(C_th=0)", "C:C=0"}


def case_id(case):
    return f"{case[0]}:{case[2].strip(', ')}"


@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_bad_parameter_stops_the_simulation_with_its_message(case):
    name, base, modifiers, fragment = case
    model = build(base, modifiers)
    with pytest.raises(rumoca.SimulationError) as err:
        wm.simulate(model, SHORT)
    message = str(err.value)
    if case_id(case) in RUMOCA_EVALUATES_FIRST:
        assert "assert failed at t=0" in message or "non-finite" in message \
            or "not computable" in message, message
        return
    assert "assert failed at t=0" in message
    assert fragment in message
    assert f"parameter{'s' if ',' in name else ''} {name}" in message


@pytest.mark.parametrize("case", ACCEPTED, ids=lambda c: c[1].strip(", "))
def test_unused_or_boundary_values_are_accepted(case):
    base, modifiers = case
    r = wm.simulate(build(base, modifiers), SHORT)
    assert r["time"][-1] == pytest.approx(SHORT["StopTime"])


def assert_messages():
    """The concatenated string literals of every assert(...) call in the package."""
    tokens = list(wm.tokenize(wm.PACKAGE_FILE.read_text()))
    out = []
    for i, (kind, text, _) in enumerate(tokens):
        if kind == "ident" and text == "assert" and tokens[i + 1][1] == "(":
            depth, j, parts = 1, i + 2, []
            while depth:
                t = tokens[j]
                depth += {"(": 1, ")": -1}.get(t[1], 0)
                if t[0] == "string":
                    parts.append(t[1][1:-1])
                j += 1
            out.append("".join(parts))
    return out


ENUMERATIONS = {"threadType", "frictionModel", "frictionParameterization", "caseDrive"}


def test_every_assert_has_a_failing_case():
    messages = assert_messages()
    assert len(messages) >= 20
    named = set()
    for m in messages:
        found = re.search(r"parameters? ([A-Za-z_]\w*(?:, [A-Za-z_]\w*)*)", m)
        assert found, f"assert message names no parameter: {m!r}"
        named.add(found.group(1))
    # An enumeration parameter is always in range in Modelica; its assert guards the Integer
    # an FMU host may set (test_fmu_parameters sets them on FMUs exported by OpenModelica).
    assert named == {c[0] for c in CASES} | ENUMERATIONS
