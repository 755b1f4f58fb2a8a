"""Parameter validation is the same in the FMUs and in their Modelica twins.

Every bad-parameter case of the FMU contract (tests/test_fmu_parameters.py), plus a few
more, is given to the FMU (fmi2ExitInitializationMode must fail) and, through rumoca, to
its twin WormGear.FMU.<Name> in WormGear.mo (an assert must stop the simulation at t = 0).
Both must reject it, both messages must name the parameter, and both must state the same
rule (the text after "is out of range:", or the stated condition). Values of parameters
the chosen friction model or drive does not use must be accepted by both.

Enumeration values outside their literals cannot be written in Modelica at all: for those
the twin must fail to compile, while the same parameter set to a valid literal compiles.
"""
from __future__ import annotations

import re

import pytest
import rumoca
from fmpy import read_model_description

from fmu_helpers import Instance, initialization_errors
from test_fmu_parameters import EFFICIENCIES, GEAR_BAD, GEOMETRY, MODEL_BAD, THERMAL
from wormgear import modelica as wm

NAMES = ("SunPlanetWormGear", "WormDrive", "TorsenT1")
SHORT = dict(StopTime=0.01, Interval=0.005, Tolerance=1e-8)

EXTRA_BAD = [
    ("T_start_negative", {**THERMAL, "T_start": -1.0}, "T_start"),
    ("p_th_negative", {**EFFICIENCIES, "p_th": -1.0}, "p_th"),
    ("T_table_zero", {**THERMAL, "T_table[1]": 0.0}, "T_table"),
]
CASES = [(fmu, *case) for fmu in NAMES for case in GEAR_BAD + EXTRA_BAD]
CASES += [(fmu, *case) for fmu, cases in MODEL_BAD.items() for case in cases]

# Values the chosen friction model or drive does not use, and the ends of the ranges.
ACCEPTED = [
    (fmu, values) for fmu in NAMES for values in (
        {**EFFICIENCIES, "alpha": 0.0, "lambda": 0.0, "k": 0.0},
        {"frictionModel": 2, "C_th": 0.0, "T_start": -1.0, "nTable": 1, "T_table[2]": 1.0},
        {"frictionModel": 1, "p_th": 0.0, "eta_WG": 0.0},
        {**THERMAL, "eta_WG": 0.0, "eta_GW": 5.0, "alpha": 0.0},
        {**THERMAL, "nTable": 2, "T_table[3]": 1.0, "eta_WG_table[3]": 7.0},
        {**EFFICIENCIES, "eta_WG": 1.0, "eta_GW": -1.0 if fmu != "WormDrive" else -0.5},
        {**GEOMETRY, "threadType": 2},
        {"mu_WC": 0.0, "mu_SC": 0.0},
    )
] + [("TorsenT1", {"caseDrive": 2, "J_C": 0.0})]

# Known disagreements (strict: the test starts failing once they are fixed, so the mark
# goes). The WormDrive twin evaluates f_min, the worst mesh factor used by its reduced-
# inertia assert, from invalid efficiencies before the asserts run: rumoca stops with
# "d.f_min cannot be evaluated: division by zero" instead of the assert's message.


@pytest.fixture(scope="module")
def descriptions(fmu_paths):
    return {n: read_model_description(fmu_paths[n]) for n in NAMES}


def modelica_modifiers(md, values: dict) -> str:
    """The modifiers of the twin for FMU start values (enumerations as literals where the
    value has one, array elements merged into whole arrays, every input bound to 0)."""
    variables = {v.name: v for v in md.modelVariables}
    enums = {t.name: t for t in md.typeDefinitions}
    mods, arrays = [], {}
    for name, value in values.items():
        if "[" in name:
            base, index = name[:-1].split("[")
            arrays.setdefault(base, {})[int(index)] = value
            continue
        v = variables[name]
        if v.type == "Enumeration":
            literal = next((i.name for i in enums[v.declaredType.name].items
                            if int(i.value) == int(value)), None)
            mods.append(f"{name}={v.declaredType.name}.{literal}" if literal
                        else f"{name}={int(value)}")
        elif v.type == "Integer":
            mods.append(f"{name}={int(value)}")
        else:
            mods.append(f"{name}={float(value)!r}")
    for base, elements in arrays.items():
        size = sum(1 for v in md.modelVariables if v.name.startswith(base + "["))
        row = [elements.get(i, float(variables[f"{base}[{i}]"].start)) for i in range(1, size + 1)]
        mods.append(f"{base}={{{', '.join(repr(float(x)) for x in row)}}}")
    mods += [f"{v.name}=0" for v in md.modelVariables if v.causality == "input"]
    return ", ".join(mods)


def fmu_verdict(path: str, values: dict, capfd=None) -> list[str] | None:
    """None if the FMU accepts the values, else its error messages."""
    with Instance(path, "CS", values) as inst:
        failed = initialization_errors(inst, capfd)
        return None if failed is None else failed[1]


def modelica_verdict(fmu: str, md, values: dict):
    """('accepted', ''), ('assert', message) or ('compile', message) of the twin."""
    name = wm.unique_name("Twin")
    src = f"model {name}\n  WormGear.FMU.{fmu} d({modelica_modifiers(md, values)});\nend {name};\n"
    try:
        model = wm.load_source(src, name, wm.shared_session())
    except rumoca.CompileError as e:
        return "compile", str(e)
    try:
        wm.simulate(model, SHORT)
    except rumoca.SimulationError as e:
        return "assert", str(e)
    return "accepted", ""


def rule(message: str) -> str:
    """The rule a message states, in a form both sides share."""
    m = message.strip()
    if "out of range:" in m:
        r = m.split("out of range:", 1)[1]
    elif " give " in m:
        r = m.split(" give ", 1)[1]
    else:
        r = re.split(r"[:.](\s|$)", re.split(r"parameters? ", m, flags=re.I)[-1], maxsplit=1)[0]
        r = re.sub(r"^\w+(\[\d+\])?\s*", "", r)
    r = r.replace("every value must", "it must")
    return re.sub(r"\s+", " ", r).strip().rstrip(".")


def is_enumeration_out_of_range(md, values: dict) -> bool:
    variables = {v.name: v for v in md.modelVariables}
    enums = {t.name: t for t in md.typeDefinitions}
    for name, value in values.items():
        v = variables.get(name)
        if v is not None and v.type == "Enumeration":
            if int(value) not in {int(i.value) for i in enums[v.declaredType.name].items}:
                return True
    return False


# A divisor of exactly zero: rumoca solves the equations at t = 0 before it checks the
# asserts (so does omc 1.17), and stops at the division instead (docs/modelica-tools.md);
# the WormGear.mo equations stay as documented rather than dividing by guarded copies.
RUMOCA_EVALUATES_FIRST = {"ratio_zero", "C_th_zero", "eta_WG_table_zero"}


@pytest.mark.parametrize("fmu,case,values,name", CASES, ids=[f"{c[0]}-{c[1]}" for c in CASES])
def test_rejected_by_fmu_and_modelica_twin_alike(fmu_paths, descriptions, fmu, case,
                                                 values, name, capfd):
    md = descriptions[fmu]
    fmu_errors = fmu_verdict(fmu_paths[fmu], values, capfd)
    assert fmu_errors is not None, f"{fmu} accepts {values}"
    kind, message = modelica_verdict(fmu, md, values)
    assert kind != "accepted", f"WormGear.FMU.{fmu} accepts {values}"

    if is_enumeration_out_of_range(md, values):
        # not expressible in Modelica: the compiler refuses it; a valid literal compiles
        assert kind == "compile", message
        valid = {k: (v if not is_enumeration_out_of_range(md, {k: v}) else 1)
                 for k, v in values.items()}
        assert modelica_verdict(fmu, md, valid)[0] == "accepted"
        return

    if case in RUMOCA_EVALUATES_FIRST and not "assert failed at t=0" in message:
        assert re.search(r"non-finite|NaN|singular|not computable", message), message
        assert any(name.strip(" =").split("[")[0] in m for m in fmu_errors), fmu_errors
        return
    assert kind == "assert" and "assert failed at t=0" in message, message
    mo_message = message.split(": ", 2)[-1] if "d." in message else message
    base = name.strip(" =").split("[")[0]
    fmu_message = next((m for m in fmu_errors if base in m), None)
    assert fmu_message, f"no FMU error names {base}: {fmu_errors}"
    assert base in mo_message, mo_message
    assert rule(fmu_message) == rule(mo_message), (fmu_message, mo_message)


@pytest.mark.parametrize("fmu,values", ACCEPTED, ids=[f"{f}-{i}" for i, (f, _) in enumerate(ACCEPTED)])
def test_unused_and_boundary_values_accepted_by_both(fmu_paths, descriptions, fmu, values):
    assert fmu_verdict(fmu_paths[fmu], values) is None, f"{fmu} rejects {values}"
    kind, message = modelica_verdict(fmu, descriptions[fmu], values)
    assert kind == "accepted", f"WormGear.FMU.{fmu} rejects {values}: {message[:500]}"
