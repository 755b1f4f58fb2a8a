"""`wormgear fit`: it recovers known parameters from noisy synthetic runs, its 95 % intervals
cover the truth at about their nominal rate, it says when a parameter cannot be told from
the data, its bad inputs get one-line errors, and the documented command runs as typed."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wormgear import fit, scenarios as sc
from wormgear.errors import UserError

REPO = Path(__file__).resolve().parents[1]

BENCH = sc.Scenario.from_dict(dict(
    name="synthetic-bench", fmu="WormDrive", stop_time=1.0, step=0.01,
    parameters=dict(ratio=25.0, frictionModel="ConstantEfficiency",
                    frictionParameterization="Efficiencies", eta_WG=0.8, eta_GW=0.5,
                    mu_SC=0.05, J_P=0.002, J_S=0.6)))
TRUTH = dict(eta_WG=0.8, mu_SC=0.05)
NOISE = 0.01   # rad/s
DRIVE = {"tau_worm": {"time": [0.0, 0.2, 0.2, 1.0], "value": [0.0, 0.0, 2.0, 2.0]}, "tau_sun": -10.0}


def write_run(path: Path, model, scenario, inputs: dict, noise: float, rng) -> Path:
    """A 'measured' run of our own FMU with the scenario's values, plus sensor noise."""
    r = sc.simulate(model, scenario.replace(inputs=inputs))
    t = r.data["time"]
    keep = np.r_[np.diff(t) > 0, True]
    t = t[keep]
    columns = {"tau_worm": np.interp(t, inputs["tau_worm"]["time"], inputs["tau_worm"]["value"]),
               "tau_sun": np.full_like(t, inputs["tau_sun"]),
               "w_S": r.data["w_S"][keep] + rng.normal(0.0, noise, len(t))}
    # the step of tau_worm at 0.2 s: the sample there holds the value after it
    lines = ["time,tau_worm,tau_sun,w_S", "# units: s,N.m,N.m,rad/s"]
    lines += [",".join(repr(float(v)) for v in row) for row in zip(t, *columns.values())]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def model(fmu_paths):
    return sc.FmuModel.open(fmu_paths["WormDrive"])


def setup_fit(model, tmp_path, seed: int, names=("eta_WG", "mu_SC"), inputs=DRIVE):
    rng = np.random.default_rng(seed)
    path = write_run(tmp_path / f"run{seed}.csv", model, BENCH, inputs, NOISE, rng)
    channels = [fit.parse_channel(f"w_S:{NOISE}", model)]
    starts = {"eta_WG": "eta_WG=0.7:0.3:1", "mu_SC": "mu_SC=0.02:0:1", "eta_GW": "eta_GW=0.6:0.05:1"}
    params = [fit.parse_parameter(starts[n], model, BENCH) for n in names]
    return [fit.load_run(path, BENCH, model, channels)], params, channels


def test_fit_recovers_known_parameters_from_noisy_data(model, fmu_paths, tmp_path):
    runs, params, channels = setup_fit(model, tmp_path, seed=1)
    r = fit.fit(fmu_paths["WormDrive"], runs, params, channels, jobs=1)
    for p, x, (lo, hi) in zip(r.parameters, r.estimate, r.interval):
        assert lo <= TRUTH[p.name] <= hi, (p.name, x, lo, hi)
        assert x == pytest.approx(TRUTH[p.name], rel=2e-2)
    assert not r.warnings, r.warnings
    # the residuals are the noise: rms close to the sigma given
    assert r.residual_stats[0]["rms"] == pytest.approx(NOISE, rel=0.25)


def test_the_fit_simulates_a_run_as_wormgear_simulate_does(model, fmu_paths, tmp_path):
    """Its kept-instance stepper gives the answer of scenarios.simulate (fmpy's loop)."""
    runs, _, _ = setup_fit(model, tmp_path, seed=2)
    run = runs[0]
    values = dict(eta_WG=0.77, mu_SC=0.04)
    fast = fit.simulate_run(fmu_paths["WormDrive"], run.scenario, run.time, ["w_S"], values)
    again = fit.simulate_run(fmu_paths["WormDrive"], run.scenario, run.time, ["w_S"], values)
    r = sc.simulate(model, run.scenario, values)
    keep = np.r_[np.diff(r.data["time"]) > 0, True]
    slow = np.interp(run.time, r.data["time"][keep], r.data["w_S"][keep])
    assert fit.Stepper.applies(run.scenario, model)
    np.testing.assert_allclose(fast["w_S"], slow, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(fast["w_S"], again["w_S"])     # the reset leaves nothing behind


def test_intervals_cover_the_truth_at_their_nominal_rate(model, fmu_paths, tmp_path):
    """50 seeded noise draws: each 95 % interval holds the truth in about 95 % of them (a
    binomial count of 50 at p = 0.95 is below 43 with probability 0.4 %)."""
    covered = {n: 0 for n in TRUTH}
    for seed in range(50):
        runs, params, channels = setup_fit(model, tmp_path, seed=100 + seed)
        params = [fit.FitParameter(p.name, TRUTH[p.name], p.lower, p.upper) for p in params]
        r = fit.fit(fmu_paths["WormDrive"], runs, params, channels, jobs=1)
        for p, (lo, hi) in zip(r.parameters, r.interval):
            covered[p.name] += lo <= TRUTH[p.name] <= hi
    assert all(43 <= c <= 50 for c in covered.values()), covered


def test_a_parameter_the_data_cannot_see_is_reported(model, fmu_paths, tmp_path):
    """eta_GW from a run in which the sun never back-drives the worm (the worm drives from
    the first sample): not identifiable, and said so."""
    lifting = {"tau_worm": {"time": [0.0, 1.0], "value": [2.0, 2.0]}, "tau_sun": -10.0}
    runs, params, channels = setup_fit(model, tmp_path, seed=7, names=("eta_WG", "eta_GW"),
                                       inputs=lifting)
    r = fit.fit(fmu_paths["WormDrive"], runs, params, channels, jobs=1)
    assert any("eta_GW is not identifiable" in w for w in r.warnings), r.warnings
    assert not any(w.startswith("eta_WG is not identifiable") for w in r.warnings), r.warnings


@pytest.mark.parametrize("edit, message", [
    (lambda s: s.replace("w_S", "w_Sun", 1), "column 'w_Sun'"),
    (lambda s: s.replace("\n0.01,", "\n0.0,", 1), "'time' must increase strictly"),
    (lambda s: s.replace("\n0.01,", "\n-0.5,", 1), "'time' must be finite and must not decrease"),
    (lambda s: s.replace("rad/s", "rpm", 1), "unit 'rpm'"),
])
def test_a_bad_measured_run_gets_a_one_line_error(model, tmp_path, edit, message):
    rng = np.random.default_rng(3)
    path = write_run(tmp_path / "run.csv", model, BENCH, DRIVE, NOISE, rng)
    path.write_text(edit(path.read_text()))
    channels = [fit.parse_channel("w_S", model)]
    with pytest.raises(UserError, match=message):
        fit.load_run(path, BENCH, model, channels)


def test_default_start_and_bounds_are_the_scenarios_value_and_the_valid_range(model):
    q = fit.parse_parameter("eta_GW", model, BENCH)
    assert (q.start, q.lower, q.upper) == (0.5, -1.0, 1.0)
    q = fit.parse_parameter("mu_SC=0.1", model, BENCH)
    assert (q.start, q.lower) == (0.1, 0.0) and q.upper == float("inf")


@pytest.mark.parametrize("text, message", [
    ("fixedSteps=1", "not a parameter the fit can tune"),
    ("tau_worm=1", "not a parameter the fit can tune"),
    ("eta_WX=0.5", "eta_WX"),
    ("eta_WG=1.5:0.3:1", "outside its bounds"),
    ("eta_WG=0.5:1:0.3", "lower bound"),
])
def test_a_parameter_the_fit_cannot_take_is_refused(model, text, message):
    with pytest.raises(UserError, match=message):
        fit.parse_parameter(text, model, BENCH)


def test_the_documented_calibration_runs_as_typed(tmp_path, native_fmu_dir):
    """docs/calibration.md's command on the rig data in examples/calibration, and the fitted
    scenario it writes simulates with `wormgear simulate`."""
    env = {"WORMGEAR_FMU_DIR": str(native_fmu_dir), "PATH": "/usr/bin:/bin", "MPLBACKEND": "Agg"}
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "wormgear", "fit", str(REPO / "examples/calibration/rig-bench.toml"),
           "--data", str(REPO / "examples/calibration/rig_40C_drive.csv"),
           "--data", str(REPO / "examples/calibration/rig_40C_backdrive.csv"),
           "--fit", "eta_WG=0.7:0.3:1", "--fit", "eta_GW=0.5:0.05:1", "--fit", "mu_SC=0:0:1",
           "--channel", "w_S:0.004", "--out", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "eta_WG" in r.stdout and "model-form error" in r.stdout
    report = (out / "rig-bench_fit.md").read_text()
    assert "| eta_GW |" in report and "Correlation" in report
    assert (out / "rig-bench_fit.png").stat().st_size > 10_000
    s = subprocess.run([sys.executable, "-m", "wormgear", "simulate", str(out / "rig-bench_fitted.toml"),
                        "--out", str(out), "--no-plot"], capture_output=True, text=True, env=env,
                       timeout=300)
    assert s.returncode == 0, s.stdout + s.stderr
    result = sc.read_csv(out / "rig-bench-fitted.csv")
    measured = sc.read_csv(REPO / "examples/calibration/rig_40C_drive.csv")
    assert np.abs(result["w_S"][-1] - measured["w_S"][-1]) < 0.3


def test_the_fit_runs_on_a_dask_scheduler_too(model, fmu_paths, tmp_path):
    """--scheduler local: the simulations go to a Dask LocalCluster (the FMU is sent to the
    workers as bytes) and the fit gives the estimates of the local processes."""
    pytest.importorskip("distributed", reason="Dask distributed is not installed (wormgear[dask])")
    runs, params, channels = setup_fit(model, tmp_path, seed=4)
    local = fit.fit(fmu_paths["WormDrive"], runs, params, channels, jobs=1)
    dask = fit.fit(fmu_paths["WormDrive"], runs, params, channels, jobs=2, scheduler="local")
    np.testing.assert_allclose(dask.estimate, local.estimate, rtol=1e-9)
