"""OpenModelica checks the Modelica face: every example passes checkModel and simulates in
omc (new frontend, and checkModel with the old one), its result matches the reference
result in Resources/Reference; the parameter asserts that rumoca cannot reach stop omc with
their messages; a heat port at a fixed temperature initialises; the export path builds
FMUs that fmpy accepts. Skipped, with the reason, where omc is not installed."""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import make_reference_results  # noqa: E402
import docs_models  # noqa: E402
import omc_helpers as omc  # noqa: E402
import torsen_from_start  # noqa: E402
from test_modelica_physics import (FIXED_TEMPERATURE_GEAR, HEAT_PORT_CHOICE,  # noqa: E402
                                   RAMPED_NEAR_LOCKING_TORSEN, ramped_near_locking_w_L)

from wormgear import fmubuild, modelica  # noqa: E402

pytestmark = omc.needs_omc
EXAMPLES = modelica.examples()


def short(cls):
    return cls.name.rsplit(".", 1)[-1]


def event_times(t: np.ndarray) -> np.ndarray:
    """Times omc recorded twice (before and after an event)."""
    return t[1:][np.diff(t) == 0]


@pytest.mark.parametrize("cls", EXAMPLES, ids=short)
def test_example_checks_simulates_and_matches_its_reference_in_omc(cls, tmp_path):
    out, result = omc.simulate(cls.name, tmp_path)
    assert f"Check of {cls.name} completed successfully" in out, out
    assert result is not None, out
    # checkModel and simulate give no message from the library: no error, no warning
    assert "Error" not in out.split("r.resultFile")[0].split("completed successfully")[-1], out
    assert "warning" not in out.lower(), out
    r = omc.read_result(result)
    ref = make_reference_results.read_reference(
        make_reference_results.REFERENCE_DIR / f"{short(cls)}.csv")
    # at an event the reference holds one side of the jump: compare off the event instants
    events = event_times(r["time"])
    keep = np.array([not np.any(np.abs(events - t) < 1e-9) for t in ref["time"]])
    worst = {}
    for name, column in ref.items():
        if name == "time":
            continue
        assert name in r, f"{name} missing from the omc result of {cls.name}"
        y = np.interp(ref["time"][keep], r["time"], r[name])
        scale = max(1.0, float(np.max(np.abs(column))))
        worst[name] = float(np.max(np.abs(y - column[keep]))) / scale
    # two integrators, each at the experiment's tolerance (1e-8): agreement to 1e-5
    assert max(worst.values()) < 1e-5, {k: v for k, v in worst.items() if v >= 1e-5}


def test_every_example_passes_checkmodel_with_the_old_frontend(tmp_path):
    """Plain `omc` (the old frontend, as in older OpenModelica releases) flattens the
    package too, the examples and the FMU twins: no construct of it needs the new frontend."""
    names = [cls.name for cls in EXAMPLES] + [f"WormGear.FMU.{n}" for n in fmubuild.MODEL_NAMES]
    lines = [f'loadFile("{omc.PACKAGE}"); getErrorString();']
    for name in names:
        lines.append(f"checkModel({name}); getErrorString();")
    out = omc.run_script(lines, tmp_path, new_frontend=False)
    for name in names:
        assert f"Check of {name} completed successfully" in out, out
    assert "Error" not in out, out


@pytest.mark.parametrize("modifier,fragment", [
    ("ratio=-3", "parameter ratio = -3 is out of range"),
    # omc, like rumoca, solves the initial equations before it checks the asserts: a ratio
    # of exactly 0 stops it at the division by R_WG, which its message names
    ("ratio=0", "divisor b expression is: gear.R_WG"),
    ("p_th=0", "parameter p_th = 0 is out of range"),
    ("eta_WG=0", "parameter eta_WG = 0 is out of range"),
    ("eta_GW=1.5", "parameter eta_GW = 1.5 is out of range"),
])
def test_a_bad_parameter_stops_omc_with_its_message(modifier, fragment, tmp_path):
    source = (f"model BadGear\n  extends WormGear.Examples.PowerFlowRegimes(gear({modifier}));\n"
              "end BadGear;\n")
    out, _ = omc.simulate("BadGear", tmp_path, source=source, stopTime=0.01)
    assert fragment in out, out


def test_thermal_capacity_zero_stops_omc_with_its_message(tmp_path):
    source = ("model BadThermal\n  extends WormGear.Examples.ThermalWarmUp(gear(C_th=0));\n"
              "end BadThermal;\n")
    out, _ = omc.simulate("BadThermal", tmp_path, source=source, stopTime=0.01)
    # the same limit as ratio = 0: the division by C_th comes first, and is named
    assert "divisor b expression is: gear.C_th" in out and "terminated" in out, out


# the same model as rumoca's test of it
FIXED_TEMPERATURE = FIXED_TEMPERATURE_GEAR.format(name="FixedTemperatureGear")


def test_a_heat_port_at_a_fixed_temperature_initialises_in_omc(tmp_path):
    out, result = omc.simulate("FixedTemperatureGear", tmp_path, source=FIXED_TEMPERATURE,
                               stopTime=1.0, numberOfIntervals=100)
    assert result is not None, out
    r = omc.read_result(result)
    np.testing.assert_allclose(r["gear.T"], 353.15, rtol=0, atol=1e-9)
    # at constant temperature all the loss leaves through the port
    np.testing.assert_allclose(r["gear.Q_flow"], -r["gear.P_loss"], rtol=1e-9, atol=1e-9)
    assert np.max(r["gear.P_loss"]) > 1.0


def test_a_lock_that_must_fail_from_a_zero_reserve_slips_in_omc(tmp_path, native_fmu_dir):
    source = RAMPED_NEAR_LOCKING_TORSEN.format(name="RampedNearLocking")
    out, result = omc.simulate("RampedNearLocking", tmp_path, source=source, stopTime=2.0,
                               numberOfIntervals=200, tolerance=1e-8)
    assert result is not None, out
    r = omc.read_result(result)
    assert np.abs(r["differential.w_d"]).max() > 30.0
    reference = ramped_near_locking_w_L(str(native_fmu_dir / "TorsenT1.fmu"))
    assert r["leftAxle.w"][-1] == pytest.approx(reference, rel=1e-3)


@pytest.mark.parametrize("shape", sorted(torsen_from_start.SHAPES))
@pytest.mark.parametrize("case", sorted(torsen_from_start.CASES))
def test_a_torsen_loaded_from_the_start_agrees_with_the_fmu_in_omc(case, shape, tmp_path, native_fmu_dir):
    """Loads from t = 0, steps and ramps: a lock that cannot hold at the start slips at once
    in omc too, and one that holds stays locked, as the FMU's."""
    out, result = omc.simulate("FromStart", tmp_path, source=torsen_from_start.source(case, shape, "FromStart"),
                               stopTime=torsen_from_start.STOP_TIME, numberOfIntervals=150, tolerance=1e-8)
    assert result is not None, out
    f = torsen_from_start.fmu_reference(str(native_fmu_dir / "TorsenT1.fmu"), case, shape)
    torsen_from_start.compare(omc.read_result(result), f)


@pytest.mark.parametrize("use,friction", [("true", "ConstantEfficiency"),
                                          ("false", "TemperatureDependentEfficiency")])
def test_the_heat_port_is_a_choice_in_omc(use, friction, tmp_path):
    """useHeatPort in omc as in rumoca: a constant-efficiency gear warms at P_loss/C_th; a
    temperature-dependent one without the port stays at T_start."""
    source = (HEAT_PORT_CHOICE.replace("USE", use).replace("FRICTION", friction)
              .format(name="HeatPortChoice"))
    out, result = omc.simulate("HeatPortChoice", tmp_path, source=source, stopTime=2.0,
                               numberOfIntervals=200, tolerance=1e-10)
    assert result is not None, out
    r = omc.read_result(result)
    if use == "true":
        heat = np.trapezoid(r["gear.P_loss"], r["time"]) / 2.0
        assert r["gear.T"][-1] - 300.0 == pytest.approx(heat, rel=1e-5) and heat > 1.0
    else:
        np.testing.assert_array_equal(r["gear.T"], 300.0)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """The three FMUs omc exports from WormGear.FMU.* (`wormgear build --tool openmodelica`)."""
    out = tmp_path_factory.mktemp("openmodelica_fmus")
    return out, fmubuild.build_with_openmodelica(out, fmubuild.MODEL_NAMES)


def run_suite(args: list[str], fmu_dir: Path, timeout: float) -> subprocess.CompletedProcess:
    """Our tests in a child pytest against the FMUs in fmu_dir."""
    cmd = [sys.executable, "-m", "pytest", *args, "--fmu-dir", str(fmu_dir), "-q", "-rfs",
           "-p", "no:cacheprovider"]
    return subprocess.run(cmd, cwd=fmubuild.REPO, capture_output=True, text=True, timeout=timeout)


def counts(summary: str) -> dict:
    return {k: int(n) for n, k in re.findall(r"(\d+) (passed|failed|skipped|error)", summary)}


def test_the_export_path_builds_every_fmu_that_fmpy_runs(exported, fmu_dir):
    """`wormgear build --tool openmodelica`: three FMUs that fmpy simulates, with the native
    FMUs' results at their common defaults. omc 1.17 writes an incomplete ModelStructure
    (InitialUnknowns empty, Outputs short), the one kind of finding fmpy's validation may
    report on them."""
    import fmpy
    from fmpy.validation import validate_fmu
    _, results = exported
    signals = {"WormDrive": ("tau_worm", 2.0), "TorsenT1": ("tau_case", 100.0),
               "SunPlanetWormGear": ("w_P", 50.0)}
    for r in results:
        assert r.path.exists() and r.size > 10_000
        problems = [p for p in validate_fmu(str(r.path)) if not p.startswith("ModelStructure/")]
        assert problems == [], (r.name, problems)
        name, value = signals[r.name]
        signal = np.array([(0.0, value), (1.0, value)], dtype=[("time", float), (name, float)])
        outputs = {"WormDrive": ["w_S"], "TorsenT1": ["w_L", "w_R"],
                   "SunPlanetWormGear": ["tau_P"]}[r.name]
        theirs = fmpy.simulate_fmu(str(r.path), fmi_type="ModelExchange", stop_time=0.5,
                                   output_interval=0.01, input=signal, output=outputs,
                                   validate=False, relative_tolerance=1e-8)
        ours = fmpy.simulate_fmu(str(fmu_dir / f"{r.name}.fmu"), fmi_type="ModelExchange",
                                 stop_time=0.5, output_interval=0.01, input=signal,
                                 output=outputs, validate=False, relative_tolerance=1e-8)
        for out in outputs:
            scale = max(1.0, float(np.max(np.abs(ours[out]))))
            assert np.max(np.abs(theirs[out] - ours[out])) < 1e-5 * scale, (r.name, out)


def test_every_variable_of_the_native_fmus_is_in_the_exported_twins(exported, fmu_dir):
    """True twins: each parameter, input and output of a native FMU is one of the exported
    FMU with the same type, causality and start value; parameters stay settable (no
    structural choice was evaluated away)."""
    from fmpy import read_model_description
    out, _ = exported
    for name in fmubuild.MODEL_NAMES:
        ours = read_model_description(str(fmu_dir / f"{name}.fmu"))
        theirs = {v.name: v for v in read_model_description(str(out / f"{name}.fmu")).modelVariables}
        for v in ours.modelVariables:
            if v.causality not in ("parameter", "input", "output"):
                continue
            assert v.name in theirs, (name, v.name)
            t = theirs[v.name]
            assert t.causality == v.causality and t.type == v.type, (name, v.name, t.causality, t.type)
            if v.causality == "parameter":
                assert t.variability in ("fixed", "tunable"), (name, v.name, t.variability)
                # omc writes 16 significant digits
                assert float(t.start) == pytest.approx(float(v.start), rel=1e-15), (name, v.name)


def test_the_exported_fmus_pass_the_physics_parameter_and_crosscheck_suites(exported):
    """The contract tests that are not about our build's own features, run on omc's FMUs."""
    out, _ = exported
    r = run_suite(["tests/test_fmu_physics.py", "tests/test_fmu_parameters.py",
                   "tests/test_crosscheck.py"], out, timeout=900)
    summary = r.stdout.strip().splitlines()[-1] if r.stdout.strip() else r.stderr[-2000:]
    assert r.returncode == 0, r.stdout[-4000:]
    n = counts(summary)
    assert n.get("passed", 0) >= 200 and not n.get("failed"), summary
    # the skips are the FMI 3.0 runs (omc exports FMI 2.0) and what only our build offers
    skips = re.findall(r"SKIPPED \[\d+\] [^:]+:\d+: (.*)", r.stdout)
    assert skips and all("FMI 3.0" in m or "feature of the native build" in m for m in skips), skips


# omc 1.17's FMUs return stale values from fmi2GetReal after fmi2SetContinuousStates
# (outputs the derivatives do not need, such as E_kin): their finding (the near-locking
# run's energy check, at rtol 1e-10 now, no longer sees it)
OMC_STALE_OUTPUTS = {
    "test_outputs_follow_the_states_after_the_derivatives[fmi2-WormDrive]",
    "test_outputs_follow_the_states_after_the_derivatives[fmi2-TorsenT1]",
}


def test_the_exported_fmus_go_through_the_stick_slip_regime(exported):
    """The self-locking suite on omc's FMUs: no test hangs or crashes (the unlock of a
    near-locking Torsen once cycled lock and unlock in one event there), and the only
    failures are omc's stale outputs."""
    out, _ = exported
    r = run_suite(["tests/test_self_locking.py"], out, timeout=900)
    assert "the test process hung" not in r.stdout and "the test process crashed" not in r.stdout, \
        r.stdout[-3000:]
    failed = set(re.findall(r"^FAILED tests/test_self_locking.py::(\S+)", r.stdout, re.M))
    assert failed == OMC_STALE_OUTPUTS, r.stdout[-3000:]
    assert counts(r.stdout.strip().splitlines()[-1]).get("passed", 0) >= 15


def test_a_crashing_probe_fails_its_test_and_the_suite_goes_on(exported):
    """omc's FMUs dereference a NULL instance (a misuse probe): each probe of a foreign FMU
    runs in its own process, so the crash is that test's failure and the session reports
    every other result."""
    out, _ = exported
    r = run_suite(["tests/test_fmi_layer.py", "-k", "null_instance or version_and_types"], out,
                  timeout=300)
    n = counts(r.stdout.strip().splitlines()[-1])
    assert r.returncode == 1 and n == {"passed": 3, "failed": 3}, r.stdout[-3000:]
    # one crash report per failed probe (the short summary below may repeat it, depending
    # on the terminal's width)
    failures = r.stdout.split("short test summary info")[0]
    assert failures.count("the test process crashed") == 3, failures[-3000:]


MSL = os.environ.get("WORMGEAR_MSL")


def simulate_with_msl(source: str, model: str, cwd: Path, stop: float, intervals: int):
    """omc with the MSL (WORMGEAR_MSL), WormGear.mo and `source`: (the output, the result)."""
    (cwd / "models.mo").write_text(source)
    out = omc.run_script([f'loadFile("{Path(MSL) / "package.mo"}"); getErrorString();',
                          f'loadFile("{omc.PACKAGE}"); getErrorString();',
                          'loadFile("models.mo"); getErrorString();',
                          f'r := simulate({model}, stopTime={stop!r}, numberOfIntervals={intervals}, '
                          'tolerance=1e-8); getErrorString();', "r.messages;"], cwd)
    path = cwd / f"{model}_res.mat"
    assert path.exists(), out
    return out, omc.read_result(path)
HOIST_AGAINST_LOSSY_GEAR = """
model HoistLossy "The near-self-locking 600 kg hoist on MSL 4.0.0's LossyGear"
  parameter Real eWG = WormGear.Functions.wormToSunEfficiency(0.3490658503988659, 0.08726646259971647, 0.08);
  parameter Real eGW = WormGear.Functions.sunToWormEfficiency(0.3490658503988659, 0.08726646259971647, 0.08);
  Modelica.Mechanics.Rotational.Sources.Torque motor(tau=if time < 0.5 then 20 elseif time < 1.5 then 0 else 3);
  Modelica.Mechanics.Rotational.Components.Inertia worm(J=1e-3, phi(start=0, fixed=true), w(start=0, fixed=true));
  Modelica.Mechanics.Rotational.Components.LossyGear gear(ratio=30, lossTable=[0, eWG, eGW, 0, 0]);
  Modelica.Mechanics.Rotational.Components.Inertia drum(J=20);
  Modelica.Mechanics.Rotational.Sources.ConstantTorque load(tau_constant=-196.2);
equation
  connect(motor.flange, worm.flange_a);
  connect(worm.flange_b, gear.flange_a);
  connect(gear.flange_b, drum.flange_a);
  connect(load.flange, drum.flange_b);
end HoistLossy;
model HoistOurs "The same hoist on WormGear's gear with the limit law, between MSL parts"
  WormGear.Components.SunPlanetWormGear gear(ratio=30, meshLaw=WormGear.Types.MeshLaw.Limit,
    frictionParameterization=WormGear.Types.FrictionParameterization.FrictionCoefficientAndGeometry,
    k=0.08, lambda=0.08726646259971647);
  Modelica.Mechanics.Rotational.Components.Fixed fixed;
  Modelica.Mechanics.Rotational.Sources.Torque motor(tau=if time < 0.5 then 20 elseif time < 1.5 then 0 else 3);
  Modelica.Mechanics.Rotational.Components.Inertia worm(J=1e-3);
  Modelica.Mechanics.Rotational.Components.Inertia drum(J=20, phi(start=0, fixed=true), w(start=0, fixed=true));
  Modelica.Mechanics.Rotational.Sources.ConstantTorque load(tau_constant=-196.2);
equation
  connect(fixed.flange, gear.carrier);
  connect(motor.flange, worm.flange_a);
  connect(worm.flange_b, gear.worm);
  connect(gear.sun, drum.flange_a);
  connect(load.flange, drum.flange_b);
end HoistOurs;
"""


@pytest.mark.skipif(MSL is None, reason="the Modelica Standard Library 4.0.0 is not at hand: "
                    "set WORMGEAR_MSL to the folder holding its package.mo")
def test_near_self_locking_hoist_agrees_with_the_msl_lossy_gear(tmp_path):
    """The 600 kg hoist (eta_GW = 0.027, J_S = 20 kg.m^2) lifted, let go (it falls back) and
    held by a worm torque within the friction band: the gear's limit law between MSL
    inertias and MSL 4.0.0's LossyGear, an independent model of the same law, agree."""
    results = {}
    for model in ("HoistLossy", "HoistOurs"):
        out, r = simulate_with_msl(HOIST_AGAINST_LOSSY_GEAR, model, tmp_path, stop=3.0, intervals=300)
        results[model] = np.interp(np.linspace(0.0, 3.0, 301), r["time"], r["drum.w"])
    assert np.abs(results["HoistOurs"]).max() > 2.0
    assert np.abs(results["HoistOurs"] - results["HoistLossy"]).max() < 1e-8


GEAR_ON_MSL_CAPACITOR = """
model GearOnCapacitor "The gear without its own thermal mass on an MSL capacitor with convection"
  WormGear.Components.SunPlanetWormGear gear(
    frictionModel=WormGear.Types.FrictionModel.TemperatureDependentEfficiency,
    useThermalMass=false, C_th=0);
  WormGear.Components.Fixed carrier;
  WormGear.Sources.Speed worm(w_ref=100);
  WormGear.Sources.ConstantTorque load(tau_constant=-5);
  Modelica.Thermal.HeatTransfer.Components.HeatCapacitor oil(C=50, T(start=293.15, fixed=true));
  Modelica.Thermal.HeatTransfer.Components.ThermalConductor housing(G=2);
  Modelica.Thermal.HeatTransfer.Sources.FixedTemperature ambient(T=293.15);
equation
  connect(carrier.flange, gear.carrier);
  connect(worm.flange, gear.worm);
  connect(load.flange, gear.sun);
  connect(gear.heatPort, oil.port);
  connect(oil.port, housing.port_a);
  connect(housing.port_b, ambient.port);
end GearOnCapacitor;
"""


@pytest.mark.skipif(MSL is None, reason="the Modelica Standard Library 4.0.0 is not at hand: "
                    "set WORMGEAR_MSL to the folder holding its package.mo")
def test_a_gear_without_its_own_thermal_mass_warms_an_msl_capacitor(tmp_path):
    """useThermalMass = false with an MSL HeatCapacitor (T fixed at the start) and
    convection: it initializes without an over-specified start, T is the capacitor's, and
    the capacitor's energy is the loss minus what the conductor carried away."""
    out, r = simulate_with_msl(GEAR_ON_MSL_CAPACITOR, "GearOnCapacitor", tmp_path, stop=20.0,
                               intervals=2000)
    assert "over specified" not in out and "inconsistent" not in out, out
    np.testing.assert_allclose(r["gear.T"], r["oil.T"], rtol=0, atol=1e-9)
    t = r["time"]
    stored = 50.0 * (r["oil.T"][-1] - 293.15)
    carried = np.trapezoid(2.0 * (r["oil.T"] - 293.15), t)
    assert stored > 1.0
    assert stored == pytest.approx(np.trapezoid(r["gear.P_loss"], t) - carried, rel=1e-3)


@pytest.mark.skipif(MSL is None, reason="the Modelica Standard Library 4.0.0 is not at hand: "
                    "set WORMGEAR_MSL to the folder holding its package.mo")
@pytest.mark.parametrize("name", sorted(docs_models.models()))
def test_every_heat_port_hookup_of_the_docs_runs_with_the_msl_without_a_warning(name, tmp_path):
    """docs/modelica-tools.md's models with the real MSL 4.0.0 parts, default thermal
    settings: they initialize (nothing fixed twice, nothing inconsistent), simulate without a
    warning, and do what the page says."""
    source = docs_models.models()[name]
    exp = docs_models.experiment(source)
    out, r = simulate_with_msl(source, name, tmp_path, stop=exp["StopTime"],
                               intervals=int(round(exp["StopTime"] / exp["Interval"])))
    for word in ("Warning", "over specified", "overdetermined", "inconsistent", "Error"):
        assert word not in out, out
    docs_models.check(name, r)
