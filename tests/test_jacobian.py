"""Exact Jacobians: every FMU's directional derivatives (FMI 2.0 and 3.0, Model Exchange
and Co-Simulation) against central differences of its own derivatives and outputs at
random operating points, against closed forms, and the declared ModelStructure against
the Jacobian's sparsity."""
from __future__ import annotations

import zlib

import numpy as np
import pytest

from conftest import fmi_versions_fixture
from fmu_helpers import Instance, require_native
from wormgear.errors import UserError
from wormgear.linearize import ModelExchangePoint

fmu_paths = fmi_versions_fixture()

POINTS = 5           # random operating points per case
REL = 1e-6           # each column against central differences, relative to its largest entry
STEP = 1e-6          # relative step of the differences

# friction models of the gear: (label, parameters)
FRICTION = {
    "none": {"frictionModel": 1},
    "efficiencies": {"frictionModel": 2, "frictionParameterization": 2},
    "geometry": {"frictionModel": 2, "frictionParameterization": 1},
    "thermal": {"frictionModel": 3},
}
THREADS = {"right": 1, "left": 2}


def sign(rng) -> float:
    return 1.0 if rng.random() < 0.5 else -1.0


def gear_parameters(rng, friction: str, thread: str) -> dict:
    p = {**FRICTION[friction], "threadType": THREADS[thread],
         "mu_WC": rng.uniform(0.0, 0.01), "mu_SC": rng.uniform(0.0, 0.05)}
    if friction == "efficiencies":
        p.update(eta_WG=rng.uniform(0.6, 0.95), eta_GW=rng.uniform(0.4, 0.8))
    if friction == "geometry":
        p.update(k=rng.uniform(0.02, 0.08), **{"lambda": rng.uniform(0.15, 0.3)})
    return p


def worm_gear_point(rng, friction, thread):
    states = {"T": rng.uniform(260.0, 380.0)} if friction == "thermal" else {}
    inputs = {"w_P": sign(rng) * rng.uniform(1.0, 50.0), "w_C": rng.uniform(-5.0, 5.0),
              "tau_S": sign(rng) * rng.uniform(1.0, 20.0), "Q_flow": rng.uniform(-10.0, 10.0)}
    return gear_parameters(rng, friction, thread), states, inputs


def worm_drive_point(rng, friction, thread):
    states = {"phi_S": rng.uniform(-3.0, 3.0), "w_S": sign(rng) * rng.uniform(0.1, 5.0)}
    if friction == "thermal":
        states["T"] = rng.uniform(260.0, 380.0)
    inputs = {"tau_worm": sign(rng) * rng.uniform(0.1, 3.0),
              "tau_sun": sign(rng) * rng.uniform(1.0, 30.0), "Q_flow": rng.uniform(-10.0, 10.0)}
    return gear_parameters(rng, friction, thread), states, inputs


# WormDrive under the limit law (J_S*g_min + J_P*R^2 < 0: a self-locking mesh, or a heavy
# sun on a low back-driving efficiency), in each mode
def worm_drive_limit_point(rng, friction, thread, mode="worm-drives"):
    p = {**gear_parameters(rng, friction, thread), "mu_WC": rng.uniform(0.0, 1e-3),
         "J_S": 2.5, "J_P": 0.001, "ratio": 25.0}
    f_least = -0.15
    if friction == "thermal":
        p.update({"eta_WG_table": [0.4, 0.45, 0.5], "eta_GW_table": [0.02, 0.03, 0.05], "J_S": 20.0})
        f_least = 0.1
    else:
        p.update(frictionModel=2, frictionParameterization=2, eta_WG=rng.uniform(0.4, 0.6),
                 eta_GW=-0.22)
    R = 25.0 if thread == "right" else -25.0
    s = sign(rng)
    states = {"phi_S": rng.uniform(-3.0, 3.0), "w_S": 0.0 if mode == "held" else s * rng.uniform(0.5, 3.0)}
    if friction == "thermal":
        states["T"] = rng.uniform(260.0, 380.0)
    if mode == "worm-drives":      # the load opposes the motion, the worm pushes with it
        tau_sun, y = -s * rng.uniform(1.0, 30.0), s * rng.uniform(12.0, 75.0)
    elif mode == "sun-drives":     # the load pushes with the motion, the worm holds back a little
        tau_sun, y = s * rng.uniform(1.0, 30.0), -s * rng.uniform(0.0, 0.1)
    else:                          # at rest, the worm torque inside the band the mesh holds
        tau_sun = sign(rng) * rng.uniform(1.0, 30.0)
        y = -tau_sun * rng.uniform(f_least, 1.5)
    inputs = {"tau_worm": y / R, "tau_sun": tau_sun, "Q_flow": rng.uniform(-10.0, 10.0)}
    return p, states, inputs


# Torsen formulations: the smooth law, the stick/slip limit slipping, and locked
def torsen_point(rng, friction, thread, formulation="smooth", case_drive=1):
    p = {**gear_parameters(rng, friction, thread), "caseDrive": case_drive,
         "J_L": rng.uniform(0.5, 2.0), "J_R": rng.uniform(0.5, 2.0)}
    slipping = formulation != "locked"
    if formulation != "smooth":   # g_min <= 0: the stick/slip limit with events
        if friction == "thermal":
            p.update({"eta_WG_table": [0.6, 0.65, 0.7], "eta_GW_table": [0.05, 0.1, 0.15]})
        else:
            p.update(frictionModel=2, frictionParameterization=2, eta_WG=0.7,
                     eta_GW=0.1 if slipping else -0.2)
    states = {"w_C": rng.uniform(-10.0, 10.0),
              "w_d": sign(rng) * rng.uniform(0.2, 3.0) if slipping else 0.0}
    if friction == "thermal":
        states["T"] = rng.uniform(260.0, 380.0)
    left = -rng.uniform(10.0, 100.0)
    inputs = {"tau_case": rng.uniform(50.0, 300.0), "tau_left": left,
              "tau_right": left * rng.uniform(0.3, 0.9) if slipping else left * 0.9,
              "w_case": rng.uniform(-10.0, 10.0), "a_case": rng.uniform(-5.0, 5.0),
              "Q_flow": rng.uniform(-10.0, 10.0)}
    return p, states, inputs


CASES = ([("SunPlanetWormGear", worm_gear_point, f, t, {}) for f in FRICTION for t in THREADS]
         + [("WormDrive", worm_drive_point, f, t, {}) for f in FRICTION for t in THREADS]
         + [("WormDrive", worm_drive_limit_point, f, t, {"mode": mode})
            for f in ("efficiencies", "thermal") for t in THREADS
            for mode in ("worm-drives", "sun-drives", "held")]
         + [("TorsenT1", torsen_point, f, t, {"formulation": form, "case_drive": drive})
            for f in FRICTION for t in THREADS for form in ("smooth", "slipping")
            for drive in (1, 2)]
         + [("TorsenT1", torsen_point, f, "right", {"formulation": "locked"})
            for f in ("efficiencies", "none")])


def case_id(case) -> str:
    name, _, friction, thread, extra = case
    return "-".join([name, friction, thread, *(str(v) for v in extra.values())])


def central_differences(p: ModelExchangePoint, unknowns, knowns) -> np.ndarray:
    """d(unknowns)/d(knowns) by central differences of the FMU's derivatives and outputs."""
    x0 = p.states()
    F = np.zeros((len(unknowns), len(knowns)))
    for j, k in enumerate(knowns):
        values = []
        for direction in (1.0, -1.0):
            if k in p.state_names:
                i = p.state_names.index(k)
                h = STEP * max(1.0, abs(x0[i]))
                x = x0.copy()
                x[i] += direction * h
                p.set_states(x)
            else:
                u0 = p.get([k])[0]
                h = STEP * max(1.0, abs(u0))
                p.set_inputs({k: u0 + direction * h})
            values.append(p.get(unknowns))
            if k in p.state_names:
                p.set_states(x0)
            else:
                p.set_inputs({k: u0})
        F[:, j] = (values[0] - values[1]) / (2.0 * h)
    return F


def discontinuous(p: ModelExchangePoint, unknown: str, known: str) -> bool:
    """A locked Torsen's bias ratio switches branch where the slip w_d leaves zero: its
    difference quotient across w_d = 0 is no derivative."""
    return (unknown == "bias_ratio" and known == "w_d" and p.get(["w_d"])[0] == 0.0)


def column_problems(p: ModelExchangePoint) -> list[str]:
    """Every column of d(derivatives, outputs)/d(states, inputs) that the exact directional
    derivatives and central differences disagree on (REL of the column's largest entry)."""
    knowns = p.state_names + p.input_names
    unknowns = p.derivative_names + p.output_names
    J = p.jacobian(unknowns, knowns)
    F = central_differences(p, unknowns, knowns)
    problems = []
    for j, k in enumerate(knowns):
        rows = [i for i, u in enumerate(unknowns) if not discontinuous(p, u, k)]
        scale = np.max(np.abs(F[rows, j]), initial=0.0)
        err = np.abs(J[rows, j] - F[rows, j])
        if np.max(err, initial=0.0) > REL * scale + 1e-9:
            worst = unknowns[rows[int(np.argmax(err))]]
            problems.append(f"d/d{k}: {worst} off by {np.max(err):.3g} (column scale {scale:.3g})")
    return problems


@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_columns_match_central_differences(fmu_paths, case):
    name, make_point, friction, thread, extra = case
    require_native(fmu_paths[name], "the exact directional derivative")
    rng = np.random.default_rng(zlib.crc32(case_id(case).encode()))
    for _ in range(POINTS):
        parameters, states, inputs = make_point(rng, friction, thread, **extra)
        with ModelExchangePoint(fmu_paths[name], parameters, states, inputs) as p:
            assert p.exact, "the FMU must declare its directional derivatives"
            if "mode" in extra:
                assert p.fmu.getBoolean([p.vr("limit_law")])[0]
                assert p.fmu.getBoolean([p.vr("held")])[0] == (extra["mode"] == "held")
            if name == "TorsenT1" and extra["formulation"] != "smooth":
                assert p.fmu.getBoolean([p.vr("locked")])[0] == (extra["formulation"] == "locked")
            assert column_problems(p) == [], (parameters, states, inputs)


def declared(md):
    """{unknown name: {known name: kind}} of the Outputs and Derivatives, or None for an
    unknown without a dependencies list (depends on all)."""
    out = {}
    for u in list(md.outputs) + list(md.derivatives):
        if u.dependencies is None:
            out[u.variable.name] = None
        else:
            out[u.variable.name] = {k.name: kind for k, kind in zip(u.dependencies,
                                                                   u.dependenciesKind)}
    return out


def sparsity_problems(p: ModelExchangePoint, values: dict) -> list[str]:
    """Nonzero Jacobian entries the ModelStructure does not declare, and unknowns without a
    dependencies list; collects into values the entries declared constant or fixed."""
    deps = declared(p.md)
    knowns = p.state_names + p.input_names
    unknowns = p.derivative_names + p.output_names
    problems = [f"{u} declares no dependencies" for u in unknowns if deps[u] is None]
    J = p.jacobian(unknowns, knowns)
    for i, u in enumerate(unknowns):
        for j, k in enumerate(knowns):
            if J[i, j] != 0.0 and k not in (deps[u] or {}):
                problems.append(f"d{u}/d{k} = {J[i, j]:g} is not declared")
            if (deps[u] or {}).get(k) in ("constant", "fixed"):
                values.setdefault((u, k), set()).add(J[i, j])
    return problems


@pytest.mark.parametrize("case", [c for c in CASES if c[3] == "right"], ids=case_id)
def test_model_structure_holds_the_sparsity(fmu_paths, case):
    """Every nonzero Jacobian entry is a declared dependency; a dependency declared
    constant or fixed has the same value at every operating point; every Real output and
    derivative has a dependencies list."""
    name, make_point, friction, thread, extra = case
    require_native(fmu_paths[name], "the declared ModelStructure")
    rng = np.random.default_rng(7)
    values = {}
    for _ in range(3):
        parameters, states, inputs = make_point(rng, friction, thread, **extra)
        with ModelExchangePoint(fmu_paths[name], parameters, states, inputs) as p:
            assert sparsity_problems(p, values) == [], name
    for (u, k), seen in values.items():
        assert len(seen) == 1, f"{name}: d{u}/d{k} declared constant/fixed takes {seen}"


# a fault planted into model_tangent: the check must catch it
TANGENT_FAULTS = {
    "column": "dm->der_w_d *= 1.0 + 1e-5;",              # one entry 1e-5 off
    "sparsity": "dm->der_E_heat += 1e-3 * dm->w_d;",      # an undeclared dependency
}


def planted_fault(unzipped, dest, fault: str):
    """A copy of the unzipped FMU whose binary has `fault` after model_tangent."""
    import shutil
    import subprocess
    from wormgear import reliability as rel
    import re
    shutil.copytree(unzipped, dest)
    src = dest / "sources"
    lines = []
    for inc in re.findall(r'^#include "([^"]+)"', (src / "all.c").read_text(), re.M):
        if inc != "model.c":
            lines.append(f'#include "{inc}"')
            continue
        lines += ["#define model_tangent wg_unmutated_model_tangent", '#include "model.c"',
                  "#undef model_tangent",
                  "int model_tangent(ModelEnv *env, const ModelData *m, ModelData *dm)", "{",
                  "    const int r = wg_unmutated_model_tangent(env, m, dm);", f"    {fault}",
                  "    return r;", "}"]
    (src / "mutant.c").write_text("\n".join(lines) + "\n")
    cmd = [rel.compiler(), "-std=c99", "-shared", "-fPIC", "-O1", "-I", str(src),
           "-I", rel.fmi_headers(), str(src / "mutant.c"), "-o", str(rel.binary_path(dest)), "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return dest


@pytest.mark.parametrize("fault", TANGENT_FAULTS)
def test_checks_fail_on_a_planted_tangent_fault(fmu2_paths, tmp_path, fault):
    from wormgear import reliability as rel
    require_native(fmu2_paths["TorsenT1"], "faults planted into our sources")
    unzipped = rel.unzip_fmu(fmu2_paths["TorsenT1"], tmp_path / "TorsenT1")
    fmu = planted_fault(unzipped, tmp_path / f"TorsenT1-{fault}", TANGENT_FAULTS[fault])
    parameters, states, inputs = torsen_point(np.random.default_rng(5), "efficiencies", "right")
    with ModelExchangePoint(fmu, parameters, states, inputs) as p:
        problems = column_problems(p) if fault == "column" else sparsity_problems(p, {})
    assert problems, f"the {fault} check passed a planted fault"
    assert ("der(w_d)" if fault == "column" else "der(E_heat)/dw_d") in " ".join(problems)


def test_adjoint_is_the_transpose(fmu3_paths):
    """fmi3GetAdjointDerivative = seed^T*J, with J from fmi3GetDirectionalDerivative."""
    rng = np.random.default_rng(3)
    for name, make_point, extra in [("WormDrive", worm_drive_point, {}),
                                    ("TorsenT1", torsen_point, {"formulation": "slipping"}),
                                    ("SunPlanetWormGear", worm_gear_point, {})]:
        require_native(fmu3_paths[name], "the adjoint derivative")
        parameters, states, inputs = make_point(rng, "thermal", "right", **extra)
        with ModelExchangePoint(fmu3_paths[name], parameters, states, inputs) as p:
            knowns = p.state_names + p.input_names
            unknowns = p.derivative_names + p.output_names
            J = p.jacobian(unknowns, knowns)
            seed = rng.normal(size=len(unknowns))
            # one sensitivity per known (fmpy's default length is the unknowns')
            adjoint = p.fmu.getAdjointDerivative([p.vr(n) for n in unknowns],
                                                 [p.vr(n) for n in knowns], list(seed),
                                                 nSensitivity=len(knowns))
            np.testing.assert_allclose(adjoint, seed @ J, rtol=1e-13, atol=1e-13 * np.abs(J).max())


@pytest.mark.parametrize("name, extra", [
    ("SunPlanetWormGear", {}), ("WormDrive", {}), ("TorsenT1", {}),
    ("TorsenT1", {"formulation": "slipping", "case_drive": 2})],
    ids=["SunPlanetWormGear", "WormDrive", "TorsenT1", "TorsenT1-stick-slip-speed-drive"])
def test_co_simulation_output_input_derivatives(fmu_paths, name, extra):
    """In Co-Simulation, between steps: d(outputs)/d(inputs) against differences of the
    outputs with the inputs moved (the states held)."""
    require_native(fmu_paths[name], "the exact directional derivative")
    make = {"SunPlanetWormGear": worm_gear_point, "WormDrive": worm_drive_point,
            "TorsenT1": torsen_point}[name]
    parameters, states, inputs = make(np.random.default_rng(11), "efficiencies", "right", **extra)
    if "w_d" in states:   # a Torsen starts slipping
        parameters["w_d_start"] = states["w_d"]
    with Instance(fmu_paths[name], "CS", parameters) as inst:
        inst.set(inputs)
        inst.initialize()
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.05)
        fmi3 = inst.fmi3
        outs = [v.name for v in inst.md.modelVariables
                if v.causality == "output" and v.type in ("Real", "Float64")]
        ins = [v.name for v in inst.md.modelVariables
               if v.causality == "input" and v.type in ("Real", "Float64")]
        for k in ins:
            exact = np.array(inst.fmu.getDirectionalDerivative(
                [inst.vr(o) for o in outs], [inst.vr(k)], [1.0]))
            u0 = inst.get(k)
            h = STEP * max(1.0, abs(u0))
            inst.set({k: u0 + h})
            up = np.array(inst.get(*outs))
            inst.set({k: u0 - h})
            down = np.array(inst.get(*outs))
            inst.set({k: u0})
            diff = (up - down) / (2.0 * h)
            assert np.max(np.abs(exact - diff)) <= REL * np.max(np.abs(diff)) + 1e-9, (
                f"{name} ({'FMI 3.0' if fmi3 else 'FMI 2.0'} CS): d/d{k}")


# --------------------------------------------------------------------------- closed forms

@pytest.mark.parametrize("thread", THREADS)
def test_worm_drive_acceleration_per_worm_torque(fmu_paths, thread):
    """While the worm drives (mesh power far above p_th):
    d der(w_S)/d tau_worm = eta_WG*R_WG/(J_S + eta_WG*R^2*J_P)."""
    require_native(fmu_paths["WormDrive"], "the exact directional derivative")
    R, eta, J_S, J_P = 25.0, 0.8, 0.5, 0.001
    R_WG = R if thread == "right" else -R
    parameters = {"ratio": R, "threadType": THREADS[thread], "eta_WG": eta, "eta_GW": 0.5,
                  "J_S": J_S, "J_P": J_P, "mu_WC": 0.001, "mu_SC": 0.02}
    # the worm turns the sun forward (R_WG*tau_worm > 0) against a load
    inputs = {"tau_worm": 2.0 * np.sign(R_WG), "tau_sun": -10.0}
    with ModelExchangePoint(fmu_paths["WormDrive"], parameters, {"w_S": 2.0}, inputs) as p:
        assert p.get(["p_mesh"])[0] > 20.0, "the worm must drive far above p_th"
        exact = p.directional(["der(w_S)"], ["tau_worm"], [1.0])[0]
    closed = eta * R_WG / (J_S + eta * R * R * J_P)
    assert exact == pytest.approx(closed, rel=1e-12)


@pytest.mark.parametrize("thread", THREADS)
def test_slipping_torsen_viscous_eigenvalue(fmu_paths, thread):
    """A slipping stick/slip Torsen with equal axles (J) decays its slip at
    lambda = -(mu_SC + 2*mu_WC*R^2/(f_L + f_R))/J, f_L + f_R = 1/eta_WG + eta_GW
    (one worm drives its sun, the other sun drives its worm): the entry
    d der(w_d)/d w_d and an eigenvalue of A."""
    require_native(fmu_paths["TorsenT1"], "the exact directional derivative")
    R, eta_WG, eta_GW, J, mu_SC, mu_WC = 4.0, 0.7, 0.1, 1.2, 0.05, 0.002
    parameters = {"ratio": R, "threadType": THREADS[thread], "eta_WG": eta_WG,
                  "eta_GW": eta_GW, "J_L": J, "J_R": J, "mu_SC": mu_SC, "mu_WC": mu_WC}
    inputs = {"tau_case": 200.0, "tau_left": -20.0, "tau_right": -80.0}
    with ModelExchangePoint(fmu_paths["TorsenT1"], parameters, {"w_d": 1.0}, inputs) as p:
        assert not p.fmu.getBoolean([p.vr("locked")])[0]
        p_L, p_R = p.get(["p_mesh_L", "p_mesh_R"])
        assert p_L * p_R < 0.0, "one gear's worm drives, the other's sun"
        entry = p.directional(["der(w_d)"], ["w_d"], [1.0])[0]
        ders = p.derivative_names
        A = p.jacobian(ders, p.state_names)
    closed = -(mu_SC + 2.0 * mu_WC * R * R / (1.0 / eta_WG + eta_GW)) / J
    assert entry == pytest.approx(closed, rel=1e-12)
    eigenvalues = np.linalg.eigvals(A)
    assert np.min(np.abs(eigenvalues - closed)) <= 1e-12 * abs(closed)


# --------------------------------------------------------------------------- misuse

def test_bad_requests_are_errors_that_change_nothing(fmu_paths):
    """A parameter as known, an input as unknown, a seed that is not finite, an unknown
    value reference: fmiError with a message naming it; the next good call still works."""
    from fmpy.fmi1 import FMICallException
    name = "WormDrive"
    require_native(fmu_paths[name], "the exact directional derivative")
    with ModelExchangePoint(fmu_paths[name], {}, {"w_S": 1.0}, {"tau_worm": 1.0}) as p:
        good = p.directional(["der(w_S)"], ["tau_worm"], [1.0])
        for unknowns, knowns, seed, message in [
                (["der(w_S)"], ["J_S"], [1.0], "'J_S' (value reference"),
                (["tau_sun"], ["tau_worm"], [1.0], "cannot be an unknown"),
                (["der(w_S)"], ["tau_worm"], [float("nan")], "must be finite")]:
            p.messages.clear()
            with pytest.raises(FMICallException):
                p.directional(unknowns, knowns, seed)
            assert any(message in m for _, m in p.messages), p.messages
        p.messages.clear()
        with pytest.raises(FMICallException):
            p.fmu.getDirectionalDerivative([p.vr("der(w_S)")], [10_000], [1.0])
        assert any("out of range" in m for _, m in p.messages), p.messages
        if p.fmi3:   # the seed must have one value per known
            p.messages.clear()
            with pytest.raises(FMICallException):
                p.fmu.getDirectionalDerivative([p.vr("der(w_S)")], [p.vr("tau_worm")], [1.0, 2.0])
            assert any("nSeed" in m for _, m in p.messages), p.messages
        assert p.directional(["der(w_S)"], ["tau_worm"], [1.0]) == pytest.approx(good, rel=0)


def initial_unknowns(md):
    """{state name: [parameter and input names]} of the InitialUnknowns that are states."""
    states = {d.variable.derivative.name for d in md.derivatives}
    return {u.variable.name: [k.name for k in u.dependencies]
            for u in md.initialUnknowns if u.variable.name in states}


@pytest.mark.parametrize("name", ["SunPlanetWormGear", "WormDrive", "TorsenT1"])
def test_initial_states_depend_on_what_the_structure_says(fmu2_paths, name):
    """The initial value of a state moves with the knowns its InitialUnknown lists, and with
    no other Real parameter or input (each moved by 10 %, where still valid)."""
    from fmpy.fmi1 import FMICallException
    path = fmu2_paths[name]
    require_native(path, "the declared ModelStructure")
    with ModelExchangePoint(path) as p:
        listed = initial_unknowns(p.md)
        base = dict(zip(p.state_names, p.states()))
        reals = [v for v in p.md.modelVariables if v.type == "Real"
                 and v.causality in ("parameter", "input") and v.variability != "constant"]
    assert set(listed) == set(base)
    for v in reals:
        start = float(v.start)
        value = start * 1.1 if start != 0.0 else 0.1
        try:
            point = ModelExchangePoint(path, {v.name: value})
        except Exception as e:  # a moved parameter may be out of range: then nothing to see
            assert isinstance(e, (FMICallException, UserError)), e
            continue
        with point:
            moved = dict(zip(point.state_names, point.states()))
        for state, knowns in listed.items():
            if v.name not in knowns:
                assert moved[state] == base[state], f"{state} moves with {v.name}, not listed"
            elif v.causality == "parameter" and v.name.endswith("_start"):
                assert moved[state] != base[state], f"{state} does not move with {v.name}"
