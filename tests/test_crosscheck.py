"""Cross-check: each FMU (through fmpy, Model Exchange and Co-Simulation) and its Modelica
twin WormGear.FMU.<Name> (through rumoca) run the same scenario and agree.

A scenario gives parameter values (FMU start values and twin modifiers alike) and inputs
as pairs (numpy function of t, the same function as a Modelica expression of time). The
FMU runs in Co-Simulation with the inputs set at every communication point (held over the
step) and in Model Exchange with fmpy's CVode and the inputs sampled on the output grid;
the twin binds its inputs to the expressions. Outputs are compared on the common grid.
"""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest
from fmpy import simulate_fmu

from wormgear import modelica as wm

from fmu_helpers import Instance, is_native, output_rows, require_native

MODELS_DIR = wm.ROOT / "fmu" / "models"


def declaration(name: str) -> dict:
    path = MODELS_DIR / name / "model.toml"
    decl = tomllib.loads(path.read_text())
    variables, enums = [], []
    for inc in decl["model"].get("include", []):
        d = tomllib.loads((path.parent / inc).read_text())
        variables += d.get("variable", [])
        enums += d.get("enumeration", [])
    variables += decl.get("variable", [])
    enums += decl.get("enumeration", [])
    return dict(variables={v["name"]: v for v in variables},
                enumerations={e["name"]: [i[0] for i in e["items"]] for e in enums})


@dataclasses.dataclass
class Scenario:
    id: str
    fmu: str
    params: dict
    inputs: dict                    # name -> float, or (numpy function of t, Modelica expression)
    t_end: float
    dt: float
    constant_inputs: bool = True    # CS holds inputs over a step: exact only for constant inputs
    rtol: float = 1e-7

    def input_fn(self, name):
        v = self.inputs[name]
        return (lambda t: np.full_like(np.asarray(t, dtype=float), float(v))) if np.isscalar(v) else v[0]

    def input_expr(self, name):
        v = self.inputs[name]
        return repr(float(v)) if np.isscalar(v) else v[1]


GEO = dict(frictionParameterization=1, alpha=0.35, **{"lambda": 0.09}, k=0.07)
THERMAL = dict(frictionModel=3, nTable=4, C_th=50.0)

SCENARIOS = [
    Scenario("gear-thermal-sweep", "SunPlanetWormGear", dict(THERMAL, mu_SC=0.01, mu_WC=1e-3),
             dict(w_P=(lambda t: 50 * np.sin(t), "50*sin(time)"), w_C=(lambda t: 1 + 0.2 * t, "1 + 0.2*time"),
                  tau_S=(lambda t: -20 * np.cos(0.3 * t), "-20*cos(0.3*time)"), Q_flow=3.0),
             20.0, 0.01, constant_inputs=False, rtol=1e-9),
    Scenario("gear-geometry-left-hand", "SunPlanetWormGear", dict(GEO, threadType=2, ratio=12.0, p_th=0.5),
             dict(w_P=(lambda t: 30 * np.cos(0.7 * t), "30*cos(0.7*time)"), w_C=(lambda t: -0.5 + 0 * t, "-0.5"),
                  tau_S=(lambda t: 15 * np.sin(0.4 * t), "15*sin(0.4*time)"), Q_flow=0.0),
             10.0, 0.01, constant_inputs=False, rtol=1e-9),
    Scenario("worm-drive", "WormDrive", dict(mu_WC=1e-4, mu_SC=0.01, phi_S_start=1.0, w_S_start=0.3),
             dict(tau_worm=2.0, tau_sun=-5.0, Q_flow=0.0), 1.0, 0.01),
    Scenario("worm-drive-back-driven", "WormDrive", dict(GEO, ratio=10.0),
             dict(tau_worm=0.0, tau_sun=20.0, Q_flow=0.0), 1.0, 0.01),
    Scenario("worm-drive-self-locking-creep", "WormDrive", dict(eta_WG=0.45, eta_GW=-0.2),
             dict(tau_worm=0.0, tau_sun=10.0, Q_flow=0.0), 2.0, 0.01),
    Scenario("worm-drive-thermal", "WormDrive", dict(THERMAL, T_start=300.0),
             dict(tau_worm=5.0, tau_sun=-50.0, Q_flow=-2.0), 2.0, 0.01),
    Scenario("torsen-torque-drive", "TorsenT1", dict(),
             dict(tau_case=200.0, w_case=0.0, a_case=0.0, tau_left=-10.0, tau_right=-120.0, Q_flow=0.0),
             2.0, 0.01),
    Scenario("torsen-speed-drive", "TorsenT1", dict(caseDrive=2, w_d_start=0.5, mu_SC=0.02),
             dict(tau_case=0.0, w_case=(lambda t: 10 + 2 * t, "10 + 2*time"), a_case=2.0, tau_left=-10.0,
                  tau_right=-120.0, Q_flow=0.0), 2.0, 0.01, constant_inputs=False),
    Scenario("torsen-self-locking", "TorsenT1", dict(eta_WG=0.45, eta_GW=-0.2, p_th=10.0),
             dict(tau_case=200.0, w_case=0.0, a_case=0.0, tau_left=-10.0, tau_right=-120.0, Q_flow=0.0),
             2.0, 0.01),
    Scenario("torsen-thermal", "TorsenT1", dict(THERMAL, w_C_start=5.0),
             dict(tau_case=200.0, w_case=0.0, a_case=0.0, tau_left=-10.0, tau_right=-120.0, Q_flow=-5.0),
             2.0, 0.01),
]


def fmu_start_values(s: Scenario) -> dict:
    out = {}
    for name, value in s.params.items():
        if isinstance(value, (list, tuple)):
            out.update({f"{name}[{i}]": v for i, v in enumerate(value, start=1)})
        else:
            out[name] = value
    return out


def twin_modifiers(s: Scenario, decl: dict) -> str:
    mods = []
    for name, value in s.params.items():
        typ = decl["variables"][name]["type"]
        if typ in decl["enumerations"]:
            mods.append(f"{name}={typ}.{decl['enumerations'][typ][int(value) - 1]}")
        elif isinstance(value, (list, tuple)):
            mods.append(f"{name}={{{', '.join(repr(float(v)) for v in value)}}}")
        elif typ == "Integer":
            mods.append(f"{name}={int(value)}")
        else:
            mods.append(f"{name}={float(value)!r}")
    mods += [f"{name}={s.input_expr(name)}" for name in s.inputs]
    return ", ".join(mods)


def compared_outputs(decl: dict) -> list[str]:
    return [n for n, v in decl["variables"].items() if v.get("causality") == "output"]


def run_twin(s: Scenario, decl: dict, names: list[str]) -> dict:
    src = f"model {{name}}\n  WormGear.FMU.{s.fmu} d({twin_modifiers(s, decl)});\nend {{name}};\n"
    _, r = wm.run_source(src, dict(StopTime=s.t_end, Interval=s.dt, Tolerance=1e-10))
    grid = np.linspace(0.0, s.t_end, int(round(s.t_end / s.dt)) + 1)
    rows = output_rows(r["time"], grid)
    return {"time": grid, **{n: np.asarray(r[f"d.{n}"])[rows] for n in names}}


def run_cs(path: str, s: Scenario, names: list[str]) -> dict:
    n = int(round(s.t_end / s.dt))
    t = np.linspace(0.0, n * s.dt, n + 1)
    rows = []
    with Instance(path, "CS", fmu_start_values(s)) as inst:
        inst.set({k: float(s.input_fn(k)(0.0)) for k in s.inputs})
        inst.initialize()
        for i, ti in enumerate(t):
            inst.set({k: float(s.input_fn(k)(ti)) for k in s.inputs})
            rows.append(np.atleast_1d(inst.get(*names)))
            if i < n:
                inst.fmu.doStep(currentCommunicationPoint=ti, communicationStepSize=s.dt)
    a = np.array(rows)
    return {"time": t, **{name: a[:, j] for j, name in enumerate(names)}}


def run_me(path: str, s: Scenario, names: list[str]) -> dict:
    n = int(round(s.t_end / s.dt))
    t = np.linspace(0.0, n * s.dt, n + 1)
    signals = np.zeros(len(t), dtype=[("time", float)] + [(k, float) for k in s.inputs])
    signals["time"] = t
    for k in s.inputs:
        signals[k] = s.input_fn(k)(t)
    # fmpy's CVode right-hand side sets time and states but not the inputs: they change only
    # at communication points, so time-varying inputs jump there and CVode cannot meet
    # 1e-11 across those jumps (it stops with repeated error-test failures). 1e-9 suffices.
    rtol = 1e-11 if s.constant_inputs else 1e-9
    r = simulate_fmu(path, fmi_type="ModelExchange", start_values=fmu_start_values(s), input=signals,
                     stop_time=s.t_end, output_interval=s.dt, relative_tolerance=rtol, output=names)
    rows = output_rows(r["time"], t)
    return {"time": t, **{name: np.asarray(r[name], dtype=float)[rows] for name in names}}



def deviations(a: dict, b: dict, names: list[str]) -> dict:
    assert len(a["time"]) == len(b["time"])
    np.testing.assert_allclose(a["time"], b["time"], rtol=0, atol=1e-9)
    return {n: float(np.max(np.abs(a[n] - b[n]))) / max(1.0, float(np.max(np.abs(b[n])))) for n in names}


INTEGRATED = {"T", "E_loss", "E_heat", "W_in"}
# outputs through the efficiency, which depends on the temperature state
THROUGH_EFFICIENCY = {"tau_P", "P_loss", "f_mesh", "eta_WG_eff", "eta_GW_eff"}


def pointwise_outputs(s: Scenario, names: list[str]) -> list[str]:
    """With time-varying inputs held over each step (as an FMI master does), the integrals
    differ from the twin's by O(step); the outputs fixed by the inputs and by states that
    do not integrate the inputs still agree at every communication point."""
    if s.constant_inputs:
        return names
    drop = set(INTEGRATED)
    if s.params.get("frictionModel") == 3:
        drop |= THROUGH_EFFICIENCY
    return [n for n in names if n not in drop]


@pytest.fixture(scope="module")
def twin_results():
    cache = {}

    def get(s):
        if s.id not in cache:
            decl = declaration(s.fmu)
            cache[s.id] = run_twin(s, decl, compared_outputs(decl))
        return cache[s.id]
    return get


@pytest.mark.parametrize("scenario", SCENARIOS, ids=lambda s: s.id)
def test_model_exchange_fmu_agrees_with_the_modelica_twin(scenario, fmu_dir, twin_results):
    decl = declaration(scenario.fmu)
    names = pointwise_outputs(scenario, compared_outputs(decl))
    twin = twin_results(scenario)
    me = run_me(str(fmu_dir / f"{scenario.fmu}.fmu"), scenario, names)
    dev = deviations(me, twin, names)
    assert max(dev.values()) < scenario.rtol, {k: v for k, v in dev.items() if v >= scenario.rtol}
    moving = [n for n in names if np.ptp(twin[n]) > 1e-3]
    assert len(moving) >= 3                                # the scenario exercises the model


@pytest.mark.parametrize("scenario", SCENARIOS, ids=lambda s: s.id)
def test_co_simulation_fmu_agrees_with_the_modelica_twin(scenario, fmu_dir, twin_results):
    path = str(fmu_dir / f"{scenario.fmu}.fmu")
    if scenario.fmu != "SunPlanetWormGear":
        # OpenModelica 1.17's Co-Simulation takes one explicit Euler step per communication
        # step: up to 4e-2 off the twin at 10 ms and unstable on the self-locking creep
        require_native(path, "A Co-Simulation solver accurate on the inertia models")
    decl = declaration(scenario.fmu)
    all_names = compared_outputs(decl)
    names = pointwise_outputs(scenario, all_names)
    twin = twin_results(scenario)
    cs = run_cs(path, scenario, all_names)
    dev = deviations(cs, twin, names)
    assert max(dev.values()) < scenario.rtol, {k: v for k, v in dev.items() if v >= scenario.rtol}
    if scenario.fmu == "SunPlanetWormGear" and not scenario.constant_inputs and is_native(path):
        # held inputs: over each step the massless gear's loss is that of the step's start,
        # so the FMU's energies are left sums of the twin's powers at the same inputs (with
        # the temperature integrated exactly within the step: another tool's explicit Euler
        # moves the loss by O(step), 1e-6 relative here)
        t = twin["time"]
        left = lambda x: np.concatenate([[0.0], np.cumsum(x[:-1] * np.diff(t))])  # noqa: E731
        thermal = scenario.params.get("frictionModel") == 3
        q = scenario.input_fn("Q_flow")(t) if thermal else 0 * t
        for name, want in (("E_loss", left(twin["P_loss"])), ("E_heat", left(q))):
            assert float(np.max(np.abs(cs[name] - want))) <= 1e-6 * max(1.0, float(np.max(np.abs(want)))), name
        assert cs["E_loss"][-1] > 1.0
