"""The wormgear command line: every command on a small case, its output files checked
against the oracle or against direct runs, and every kind of bad input answered with a
message that says what to do (exit code 2, no traceback)."""
from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wormgear import cli, fmubuild, oracle, scenarios
from wormgear.sweep import read_table

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def run(capsys, *argv) -> tuple[int, str, str]:
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def read_csv(path: Path) -> dict:
    """A result CSV by numpy alone: '#' lines (metadata, units) are comments."""
    lines = Path(path).read_text().splitlines()
    header = next(i for i, ln in enumerate(lines) if not ln.startswith("#"))
    names = lines[header].split(",")
    data = np.loadtxt(path, delimiter=",", comments="#", skiprows=header + 1, ndmin=2)
    return {n: data[:, i] for i, n in enumerate(names)}


def assert_png(path: Path, min_bytes: int = 20_000) -> None:
    assert path.exists(), path
    blob = path.read_bytes()
    assert blob[:8] == PNG_MAGIC and len(blob) > min_bytes, (path, len(blob))


def write_toml(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


# --------------------------------------------------------------------------- help

@pytest.mark.parametrize("command", [None, "build", "simulate", "map", "sweep", "info"])
def test_help_of_every_command_has_examples(capsys, command):
    argv = ["--help"] if command is None else [command, "--help"]
    with pytest.raises(SystemExit) as e:
        cli.main(argv)
    assert e.value.code == 0
    text = capsys.readouterr().out
    assert "wormgear" in text
    if command is None:
        for c in ("build", "simulate", "map", "sweep", "info"):
            assert c in text
    else:
        assert "examples:" in text and f"wormgear {command}" in text


def test_entry_point_runs_and_bad_input_has_no_traceback(tmp_path):
    exe = Path(sys.executable).with_name("wormgear")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "wormgear.cli"]
    r = subprocess.run(cmd + ["simulate", "no-such-scenario"], capture_output=True, text=True)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and "unknown scenario 'no-such-scenario'" in r.stderr
    assert "wormgear simulate --list" in r.stderr


# --------------------------------------------------------------------------- build

def test_build_writes_a_valid_fmu(capsys, tmp_path):
    from fmpy.validation import validate_fmu
    code, out, _ = run(capsys, "build", "--out", tmp_path, "--model", "SunPlanetWormGear")
    assert code == 0
    fmu = tmp_path / "SunPlanetWormGear.fmu"
    assert fmu.exists() and "built 1 FMU(s), 2 files (FMI 2.0 and 3.0)" in out and "SunPlanetWormGear" in out
    assert "(FMI 3.0)" in out
    assert validate_fmu(str(fmu)) == []


# --------------------------------------------------------------------------- simulate

def test_list_names_every_scenario_file(capsys):
    code, out, _ = run(capsys, "simulate", "--list")
    assert code == 0
    files = sorted(p.stem for p in scenarios.SCENARIO_DIR.glob("*.toml"))
    assert "torsen-split-traction" in files
    for name in files:
        assert name in out


@pytest.mark.parametrize("scenario", sorted(p.stem for p in scenarios.SCENARIO_DIR.glob("*.toml")))
def test_every_named_scenario_runs(capsys, native_fmu_dir, tmp_path, scenario):
    code, out, err = run(capsys, "simulate", scenario, "--fmu-dir", native_fmu_dir, "--out", tmp_path)
    assert code == 0, err
    data = read_csv(tmp_path / f"{scenario}.csv")
    s = scenarios.load_scenario(scenario)
    assert data["time"][0] == 0.0 and data["time"][-1] == pytest.approx(s.stop_time)
    assert np.all(np.isfinite(np.column_stack(list(data.values()))))
    assert np.all(data["P_loss"] >= -1e-9)
    assert_png(tmp_path / f"{scenario}.png")
    assert out.startswith(f"{scenario}: {s.fmu}.fmu") and "wrote" in out


def test_worm_drive_matches_the_oracle_trajectory(capsys, native_fmu_dir, tmp_path):
    """Constant torques on the WormDrive bench: the CSV follows the oracle's RK4 run."""
    f = write_toml(tmp_path / "drive.toml", """
name = "drive-check"
fmu = "WormDrive"
stop_time = 0.5
step = 0.01
[parameters]
frictionModel = "ConstantEfficiency"
frictionParameterization = "Efficiencies"
eta_WG = 0.8
eta_GW = 0.6
J_P = 0.001
J_S = 0.5
[inputs]
tau_worm = 2.0
tau_sun = -5.0
""")
    code, out, err = run(capsys, "simulate", f, "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot")
    assert code == 0, err
    d = read_csv(tmp_path / "drive-check.csv")
    p = oracle.GearParameters(frictionModel=oracle.CONSTANT_EFFICIENCY,
                              frictionParameterization=oracle.EFFICIENCIES, eta_WG=0.8, eta_GW=0.6)
    # the start-up through p ~ p_th, from the oracle's RK4 (converged at this step) ...
    ref = oracle.simulate_worm_drive(p, 0.001, 0.5, 2.0, -5.0, 0.05, 1e-4)
    i5 = int(np.argmin(np.abs(d["time"] - 0.05)))
    assert d["w_S"][i5] == pytest.approx(ref["w_S"][-1], rel=1e-8)
    # ... then, far above p_th, the closed-form acceleration (with the sun load added)
    a_closed = (0.8 * 25 * 2.0 - 5.0) / (0.5 + 0.8 * 25**2 * 0.001)
    later = d["time"] >= 0.05
    assert np.allclose(d["w_S"][later], d["w_S"][i5] + a_closed * (d["time"][later] - 0.05), rtol=1e-9)
    assert d["a_S"][-1] == pytest.approx(a_closed, rel=1e-9)
    assert f"{d['w_S'][-1]:10.4g}".strip() in out
    assert not (tmp_path / "drive-check.png").exists()


def test_time_tables_steps_and_units_reach_the_fmu(capsys, native_fmu_dir, tmp_path):
    """The massless gear: outputs are closed forms of the inputs; a step in a table, a
    ramp, a display unit and an enumeration by name all arrive as meant."""
    f = write_toml(tmp_path / "gear.toml", """
name = "gear-check"
fmu = "SunPlanetWormGear"
stop_time = 1.0
step = 0.05
[parameters]
ratio = 20.0
frictionParameterization = "FrictionCoefficientAndGeometry"
alpha = "20 deg"
lambda = "12 deg"
k = 0.06
mu_SC = 0.01
[inputs]
w_P = { time = [0.0, 1.0], value = [0.0, 400.0] }
w_C = 5.0
tau_S = { time = [0.0, 0.5, 0.5, 1.0], value = [-20.0, -20.0, 30.0, 30.0] }
""")
    code, _, err = run(capsys, "simulate", f, "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot")
    assert code == 0, err
    d = read_csv(tmp_path / "gear-check.csv")
    t = d["time"]
    # inputs are recorded as applied over each communication step (from its start)
    assert np.allclose(d["w_P"], 400.0 * np.round(t / 0.05 - 1).clip(0) * 0.05, atol=1e-9) \
        or np.allclose(d["w_P"], 400.0 * t, atol=1e-9)
    before, after = t < 0.5 - 1e-9, t > 0.55 + 1e-9
    assert np.all(d["tau_S"][before] == -20.0) and np.all(d["tau_S"][after] == 30.0)
    p = oracle.GearParameters(ratio=20.0, frictionParameterization=oracle.GEOMETRY,
                              alpha=math.radians(20), lambda_=math.radians(12), k=0.06, mu_SC=0.01)
    ref = oracle.gear_state(p, d["w_P"], d["w_C"], d["tau_S"])
    for name in ("w_S", "tau_P", "tau_C", "P_loss"):
        assert np.allclose(d[name], ref[name], rtol=1e-9, atol=1e-9), name
    eta = oracle.geometry_efficiencies(math.radians(20), math.radians(12), 0.06)
    assert np.allclose(d["eta_WG_eff"], eta[0], rtol=1e-12)
    assert np.allclose(d["eta_GW_eff"], eta[1], rtol=1e-12)


def test_set_overrides_parameters_inputs_and_times(capsys, native_fmu_dir, tmp_path):
    code, out, err = run(capsys, "simulate", "gear-thermal-warmup", "--fmu-dir", native_fmu_dir,
                         "--out", tmp_path, "--no-plot", "--stop-time", "20", "--step", "2",
                         "--set", "frictionModel=ConstantEfficiency", "--set", "eta_WG=0.5",
                         "--set", "tau_S=-50", "--set", "w_P=250")
    assert code == 0, err
    d = read_csv(tmp_path / "gear-thermal-warmup.csv")
    assert d["time"][-1] == 20.0 and len(d["time"]) == 11
    assert np.all(d["eta_WG_eff"] == 0.5) and np.all(d["tau_S"] == -50.0)
    # worm drives: mesh power 50 N.m * 250/25 rad/s, losses p*(1/eta_WG - 1) + mu_WC*w_P^2
    assert d["P_loss"][-1] == pytest.approx(500.0 * (1 / 0.5 - 1) + 0.0005 * 250**2, rel=1e-9)
    assert np.all(d["T"] == d["T"][0])  # constant efficiency: no thermal model


def test_json_scenario_and_model_exchange(capsys, native_fmu_dir, tmp_path):
    f = tmp_path / "me.json"
    f.write_text(json.dumps({"name": "me-run", "fmu": "WormDrive", "stop_time": 0.2, "step": 0.01,
                             "fmi_type": "ModelExchange", "inputs": {"tau_worm": 1.0}}))
    code, out, err = run(capsys, "simulate", f, "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot")
    assert code == 0, err
    d = read_csv(tmp_path / "me-run.csv")
    p = oracle.GearParameters()
    a = oracle.worm_drive_acceleration(p, 0.001, 0.5, 1.0)
    assert d["w_S"][-1] == pytest.approx(a * 0.2, rel=2e-3)  # p_th start-up is tiny
    assert "(ModelExchange)" in out


def test_main_job_writes_summary_csv_and_plot(native_fmu_dir, tmp_path):
    """`make run`'s scenario through scripts/main_job.py, as from a fresh clone."""
    r = subprocess.run([sys.executable, str(fmubuild.REPO / "scripts" / "main_job.py"),
                        "--fmu-dir", str(native_fmu_dir), "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "bias ratio while slipping" in r.stdout and "temperature" in r.stdout
    d = read_csv(tmp_path / "torsen-split-traction.csv")
    assert_png(tmp_path / "torsen-split-traction.png", 50_000)
    slip = np.abs(d["p_mesh_L"]) > 20.0
    assert slip.mean() > 0.8
    assert d["T"][-1] - d["T"][0] > 10.0           # the slip heats the differential
    assert np.all(np.abs(d["w_L"] + d["w_R"] - 2 * d["w_C"]) < 1e-9 * (1 + np.abs(d["w_C"])))
    # printed numbers are the CSV's
    assert f"{d['T'][-1] - d['T'][0]:.3f} K" in r.stdout
    assert f"{d['w_L'][-1]:9.2f}".strip() in r.stdout


# --------------------------------------------------------------------------- errors

ERROR_CASES = [
    (["simulate", "torsen-split-tracton"], ["unknown scenario", "did you mean 'torsen-split-traction'"]),
    (["simulate"], ["name a scenario"]),
    (["simulate", "worm-drive-startup", "--set", "ration=3"], ["no parameter or input 'ration'", "'ratio'"]),
    (["simulate", "worm-drive-startup", "--set", "ratio=-3"], ["ratio", "must be > 0", "wormgear info WormDrive"]),
    (["simulate", "worm-drive-startup", "--set", "lambda=12 furlong"], ["unit 'furlong'", "'deg'"]),
    (["simulate", "worm-drive-startup", "--set", "frictionModel=Sticky"], ["NoMeshingLosses", "ConstantEfficiency"]),
    (["simulate", "worm-drive-startup", "--set", "ratio"], ["NAME=VALUE"]),
    (["simulate", "worm-drive-startup", "--set", "w_S=3"], ["output", "only parameters and inputs"]),
    (["map", "efficiency", "--alpha", "95"], ["(0, 90)"]),
    (["map", "bias", "--k", "0.2:0.1:5"], ["START:STOP:N"]),
    (["sweep", "torsen-bias-study", "--grid", "eta_GW"], ["NAME=VALUES"]),
    (["sweep", "torsen-split-traction"], ["no [sweep] table", "--grid"]),
    (["sweep", "torsen-bias-study", "--grid", "eta_WG=0.8", "--random", "k=0.1:0.2"], ["either"]),
    (["sweep", "torsen-bias-study", "--grid", "etaGW=0.5,0.6"], ["no parameter or input 'etaGW'", "'eta_GW'"]),
    (["sweep", "torsen-bias-study", "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "1",
      "--no-progress"], ["Dask scheduler", "dask scheduler"]),
    (["info", "TorsenT2"], ["unknown model", "TorsenT1"]),
]


@pytest.mark.parametrize("argv,needles", ERROR_CASES, ids=[" ".join(c[0][:3]) for c in ERROR_CASES])
def test_bad_input_says_what_to_do(capsys, native_fmu_dir, argv, needles):
    extra = ["--fmu-dir", str(native_fmu_dir)] if argv[0] in ("simulate", "map", "sweep") and len(argv) > 1 else []
    code, out, err = run(capsys, *argv, *extra)
    assert code == 2, (out, err)
    assert err.startswith(f"wormgear {argv[0]}: error: ")
    for n in needles:
        assert n in err, err
    assert "Traceback" not in err


def test_missing_fmu_says_build_first(capsys, tmp_path):
    code, _, err = run(capsys, "simulate", "torsen-split-traction", "--fmu-dir", tmp_path)
    assert code == 2 and "TorsenT1.fmu is missing" in err and "wormgear build" in err
    code, _, err = run(capsys, "map", "all", "--fmu-dir", tmp_path)
    assert code == 2 and "SunPlanetWormGear.fmu is missing" in err


@pytest.mark.parametrize("text,needle", [
    ("fmu = 'TorsenT1'\nstop_time = [", "not valid TOML"),
    ("fmu = 'TorsenT1'\n", "'stop_time' is missing"),
    ("fmu = 'TorsenT1'\nstop_time = 1.0\nstep = 2.0\n", "0 < step <= stop_time"),
    ("fmu = 'TorsenT1'\nstop_time = 1.0\ncolour = 'red'\n", "unknown key(s) colour"),
    ("fmu = 'TorsenT1'\nstop_time = 1.0\n[inputs]\ntau_case = { time = [0, 1], value = [1] }\n", "equal length"),
    ("fmu = 'TorsenT1'\nstop_time = 1.0\n[inputs]\ntau_case = { time = [1, 0], value = [1, 2] }\n", "must not decrease"),
    ("fmu = 'TorsenT1'\nstop_time = 1.0\n[inputs]\nJ_C = 1.0\n", "is a parameter, not an input"),
    ("fmu = 'TorsenT1'\nstop_time = 1.0\n[parameters]\ntau_case = 1.0\n", "is an input, not a parameter"),
    ("fmu = 'TorsenT1'\nstop_time = 1.0\n[parameters]\nT_table = [1, 2, 3, 4, 5, 6, 7, 8, 9]\n", "at most 8"),
    ("fmu = 'TorsenT1'\nstop_time = 1.0\n[parameters]\nT_table = [280, 300]\neta_WG_table = [0.8, 0.9, 0.9]\n", "equal lengths"),
    ("fmu = 'Torsen'\nstop_time = 1.0\n", "did you mean 'TorsenT1'"),
])
def test_bad_scenario_files_say_what_is_wrong(capsys, native_fmu_dir, tmp_path, text, needle):
    f = write_toml(tmp_path / "bad.toml", text)
    code, _, err = run(capsys, "simulate", f, "--fmu-dir", native_fmu_dir, "--out", tmp_path)
    assert code == 2 and needle in err, err


def test_fmu_error_message_reaches_the_user(capsys, native_fmu_dir, tmp_path):
    """A WormDrive with an invalid sun inertia: the FMU's own fmi2Error log line, naming
    the parameter and its range, is what the user reads."""
    code, _, err = run(capsys, "simulate", "worm-drive-self-locking", "--fmu-dir", native_fmu_dir,
                       "--out", tmp_path, "--set", "J_S=-5")
    assert code == 2
    assert "WormDrive stopped the scenario 'worm-drive-self-locking'" in err
    assert "J_S = -5" in err and "must be > 0" in err


def test_heavy_self_locking_hoist_runs_the_limit_law(capsys, native_fmu_dir, tmp_path):
    """The shipped self-locking scenario with a 100 kg.m^2 drum (refused before): it runs,
    holds the load exactly for the first second, and says which law ran."""
    code, out, err = run(capsys, "simulate", "worm-drive-self-locking", "--fmu-dir", native_fmu_dir,
                         "--out", tmp_path, "--set", "J_S=100", "--set", "tau_sun=-5000")
    assert code == 0, err
    r = read_csv(next(tmp_path.glob("*.csv")))
    assert all(w == 0.0 for t, w in zip(r["time"], r["w_S"]) if t < 1.0)


# --------------------------------------------------------------------------- map

LAMBDAS = "2:80:14"   # up to 80 deg, so that some points cannot be driven by the worm
KS = "0.02:0.5:9"


def test_map_from_the_fmu_equals_the_oracle(capsys, native_fmu_dir, tmp_path):
    code, out, err = run(capsys, "map", "all", "--fmu-dir", native_fmu_dir, "--out", tmp_path,
                         "--alpha", "20", "--lambda", LAMBDAS, "--k", KS)
    assert code == 0, err
    rows = list(csv.DictReader(open(tmp_path / "map_alpha20.csv")))
    assert len(rows) == 14 * 9
    lam = np.radians([float(r["lambda_deg"]) for r in rows])
    k = np.array([float(r["k"]) for r in rows])
    eta_WG, eta_GW = oracle.geometry_efficiencies(math.radians(20), lam, k)
    drives = np.array([int(r["worm_drives"]) for r in rows], dtype=bool)
    assert np.array_equal(drives, eta_WG > 0)
    assert 0 < (~drives).sum() < drives.sum()
    got_WG = np.array([float(r["eta_WG"]) for r in rows])
    got_GW = np.array([float(r["eta_GW"]) for r in rows])
    assert np.allclose(got_WG[drives], eta_WG[drives], rtol=1e-12, atol=1e-14)
    assert np.allclose(got_GW[drives], eta_GW[drives], rtol=1e-12, atol=1e-14)
    locking = np.array([int(r["self_locking"]) for r in rows], dtype=bool)
    assert np.array_equal(locking, drives & (eta_GW <= 0)) and locking.any()
    tbr = np.array([float(r["bias_ratio"]) for r in rows])
    free = drives & ~locking
    assert np.allclose(tbr[free], 1 / (eta_WG[free] * eta_GW[free]), rtol=1e-12)
    assert np.all(np.isinf(tbr[locking]))
    assert_png(tmp_path / "efficiency_map_alpha20.png")
    assert_png(tmp_path / "bias_map_alpha20.png")
    assert "SunPlanetWormGear.fmu" in out and f"{(~drives).sum()} points" in out
    assert "the worm cannot drive the sun" in out   # the FMU's own rejection message
    # the boundary the summary prints is cos(alpha)*tan(lambda)
    assert f"k {math.cos(math.radians(20)) * math.tan(math.radians(2)):.4f}" in out


def test_map_oracle_engine_agrees_with_the_fmu(capsys, native_fmu_dir, tmp_path):
    run(capsys, "map", "efficiency", "--fmu-dir", native_fmu_dir, "--out", tmp_path / "fmu",
        "--alpha", "14.5", "--lambda", LAMBDAS, "--k", KS)
    code, out, _ = run(capsys, "map", "bias", "--engine", "oracle", "--out", tmp_path / "ora",
                       "--alpha", "14.5", "--lambda", LAMBDAS, "--k", KS)
    assert code == 0 and "numpy oracle" in out
    a = list(csv.DictReader(open(tmp_path / "fmu" / "map_alpha14p5.csv")))
    b = list(csv.DictReader(open(tmp_path / "ora" / "map_alpha14p5.csv")))
    for ra, rb in zip(a, b):
        for key in ("self_locking", "worm_drives"):
            assert ra[key] == rb[key]
        for key in ("eta_WG", "eta_GW", "bias_ratio"):
            x, y = float(ra[key]), float(rb[key])
            assert (math.isnan(x) and math.isnan(y)) or x == pytest.approx(y, rel=1e-12, abs=1e-14)
    assert (tmp_path / "ora" / "bias_map_alpha14p5.png").exists()
    assert not (tmp_path / "ora" / "efficiency_map_alpha14p5.png").exists()


# --------------------------------------------------------------------------- sweep

def test_grid_sweep_rows_equal_direct_runs(capsys, native_fmu_dir, tmp_path):
    code, out, err = run(capsys, "sweep", "torsen-bias-study", "--fmu-dir", native_fmu_dir, "--out", tmp_path,
                         "--grid", "eta_WG=0.7,0.9", "--grid", "eta_GW=0.3:0.6:2", "--jobs", "2",
                         "--no-progress")
    assert code == 0, err
    rows = read_table(tmp_path / "torsen-bias-study_sweep.csv")
    assert [(r["eta_WG"], r["eta_GW"]) for r in rows] == [(0.7, 0.3), (0.7, 0.6), (0.9, 0.3), (0.9, 0.6)]
    assert all(r["status"] == "ok" for r in rows)
    for r in rows:
        # no viscous losses: the bias while slipping is exactly 1/(eta_WG*eta_GW)
        assert r["bias_ratio_mean"] == pytest.approx(1 / (r["eta_WG"] * r["eta_GW"]), rel=1e-6)
    model = scenarios.FmuModel.open(native_fmu_dir / "TorsenT1.fmu")
    s = scenarios.load_scenario("torsen-bias-study")
    for r in rows[::3]:
        direct = scenarios.metrics(scenarios.simulate(model, s, {"eta_WG": r["eta_WG"], "eta_GW": r["eta_GW"]}))
        for key in ("w_L_end", "tau_axle_R_end", "E_loss_end", "bias_ratio_mean", "slip_fraction"):
            assert r[key] == pytest.approx(direct[key], rel=1e-9), key
    assert_png(tmp_path / "torsen-bias-study_sweep.png")
    assert "4 runs" in out and "4 ok, 0 failed" in out
    assert f"min {min(r['bias_ratio_mean'] for r in rows):.5g}" in out


def test_random_sweep_is_reproducible_and_in_range(capsys, native_fmu_dir, tmp_path):
    args = ["sweep", "worm-drive-startup", "--fmu-dir", native_fmu_dir, "--random", "k=0.02:0.1",
            "--random", "lambda=5:20 deg", "--samples", "5", "--seed", "7", "--stop-time", "0.5",
            "--jobs", "1", "--no-progress", "--no-plot"]
    run(capsys, *args, "--table", tmp_path / "a.csv")
    run(capsys, *args, "--table", tmp_path / "b.csv")
    a, b = read_table(tmp_path / "a.csv"), read_table(tmp_path / "b.csv")
    assert len(a) == 5
    for ra, rb in zip(a, b):
        assert ra["k"] == rb["k"] and ra["lambda [deg]"] == rb["lambda [deg]"]
        assert 0.02 <= ra["k"] <= 0.1 and 5 <= ra["lambda [deg]"] <= 20
        # the unit reached the FMU: its efficiency is the geometric one at that angle
        eta = oracle.geometry_efficiencies(math.radians(20), math.radians(ra["lambda [deg]"]), ra["k"])
        assert ra["eta_WG_eff_end"] == pytest.approx(eta[0], rel=1e-12)


def test_sweep_goes_on_past_runs_the_fmu_refuses(capsys, native_fmu_dir, tmp_path):
    code, out, _ = run(capsys, "sweep", "torsen-bias-study", "--fmu-dir", native_fmu_dir, "--out", tmp_path,
                       "--grid", "eta_GW=0.5,1.5", "--jobs", "1", "--no-progress")
    assert code == 0
    rows = read_table(tmp_path / "torsen-bias-study_sweep.csv")
    assert rows[0]["status"] == "ok"
    assert rows[1]["status"].startswith("error: ") and "eta_GW" in rows[1]["status"]
    assert math.isnan(rows[1]["w_L_end"])
    assert "1 ok, 1 failed" in out and "run 1: error" in out


def test_sweep_on_a_dask_local_cluster(capsys, native_fmu_dir, tmp_path):
    """--scheduler ADDRESS against a LocalCluster gives the table of the local pool."""
    from distributed import LocalCluster
    args = ["sweep", "worm-drive-startup", "--fmu-dir", native_fmu_dir, "--grid", "k=0.03:0.09:3",
            "--stop-time", "0.5", "--no-progress", "--no-plot"]
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        code, out, err = run(capsys, *args, "--scheduler", cluster.scheduler_address,
                             "--table", tmp_path / "dask.csv")
    assert code == 0, err
    assert f"Dask scheduler {cluster.scheduler_address}" in out
    code, _, _ = run(capsys, *args, "--jobs", "1", "--table", tmp_path / "local.csv")
    d, l = read_table(tmp_path / "dask.csv"), read_table(tmp_path / "local.csv")
    assert [r["k"] for r in d] == pytest.approx([0.03, 0.06, 0.09])
    for rd, rl in zip(d, l):
        assert rd["status"] == rl["status"] == "ok"
        for key in rd:
            if key not in ("status", "seconds"):
                assert rd[key] == rl[key], key


def test_sweep_scheduler_local_starts_its_own_cluster(capsys, native_fmu_dir, tmp_path):
    code, out, err = run(capsys, "sweep", "worm-drive-startup", "--fmu-dir", native_fmu_dir,
                         "--grid", "k=0.05,0.08", "--stop-time", "0.2", "--scheduler", "local",
                         "--jobs", "1", "--no-progress", "--no-plot", "--table", tmp_path / "t.csv")
    assert code == 0, err
    assert [r["status"] for r in read_table(tmp_path / "t.csv")] == ["ok", "ok"]


# --------------------------------------------------------------------------- info

@pytest.mark.parametrize("model", fmubuild.MODEL_NAMES)
def test_info_from_declaration_and_from_the_built_fmu_agree(capsys, native_fmu_dir, model):
    code, decl, _ = run(capsys, "info", model, "--markdown")
    assert code == 0
    code, built, _ = run(capsys, "info", native_fmu_dir / f"{model}.fmu", "--markdown")
    assert code == 0
    assert decl == built
    d = fmubuild.load_declaration(model)
    for s in d.scalars:
        if s.causality in ("input", "output") and "[" not in s.name:
            assert f"| `{s.name}` | {s.causality} |" in decl


def test_bias_map_is_what_the_torsen_fmu_does(capsys, native_fmu_dir, tmp_path):
    """Two points of the bias map against TorsenT1 runs with the same geometry: the map's
    1/(eta_WG*eta_GW) from the single gear is the bias the differential shows slipping."""
    run(capsys, "map", "bias", "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--alpha", "20",
        "--lambda", "8,15", "--k", "0.05,0.06")
    rows = [r for r in csv.DictReader(open(tmp_path / "map_alpha20.csv")) if r["k"] == "0.06"]
    code, _, err = run(capsys, "sweep", "torsen-bias-study", "--fmu-dir", native_fmu_dir, "--out", tmp_path,
                       "--set", "frictionParameterization=FrictionCoefficientAndGeometry",
                       "--set", "k=0.06", "--set", "alpha=20 deg", "--grid", "lambda=8,15 deg",
                       "--jobs", "1", "--no-progress", "--no-plot")
    assert code == 0, err
    swept = read_table(tmp_path / "torsen-bias-study_sweep.csv")
    assert [r["lambda [deg]"] for r in swept] == [8.0, 15.0]
    for m, s in zip(rows, swept):
        assert s["status"] == "ok" and s["slip_fraction"] > 0.5
        assert s["bias_ratio_mean"] == pytest.approx(float(m["bias_ratio"]), rel=1e-6)


def test_parquet_table_or_a_clear_message(capsys, native_fmu_dir, tmp_path):
    code, _, err = run(capsys, "sweep", "worm-drive-startup", "--fmu-dir", native_fmu_dir, "--grid", "k=0.05,0.08",
                       "--stop-time", "0.2", "--jobs", "1", "--no-progress", "--no-plot",
                       "--table", tmp_path / "t.parquet")
    try:
        import pyarrow.parquet as pq
    except ImportError:
        assert code == 2 and "pip install pyarrow" in err and "--table" in err
        return
    assert code == 0, err
    table = pq.read_table(tmp_path / "t.parquet").to_pydict()
    assert table["k"] == [0.05, 0.08] and table["status"] == ["ok", "ok"]


def test_result_header_records_how_the_run_was_integrated(capsys, native_fmu_dir, tmp_path):
    """CSV and MAT name the interface, FMI version, tolerance (given or the FMU's default),
    fixedSteps and the tool version: a loose run never passes for a default one."""
    from wormgear import __version__
    from scipy.io import loadmat
    code, _, err = run(capsys, "simulate", "worm-drive-startup", "--fmu-dir", native_fmu_dir,
                       "--out", tmp_path / "default")
    assert code == 0, err
    meta = scenarios.read_csv(tmp_path / "default" / "worm-drive-startup.csv")["metadata"]
    assert meta["interface"] == "CoSimulation" and meta["fmi_version"] == "2.0"
    assert meta["tolerance"] == "1e-10 (the FMU's DefaultExperiment)"
    assert meta["fixedSteps"].startswith("0 ") and meta["wormgear"] == __version__
    code, _, err = run(capsys, "simulate", "worm-drive-startup", "--fmu-dir", native_fmu_dir,
                       "--out", tmp_path / "loose", "--rtol", "1e-4", "--mat")
    assert code == 0, err
    assert scenarios.read_csv(tmp_path / "loose" / "worm-drive-startup.csv")["metadata"]["tolerance"] == "0.0001"
    mat = loadmat(str(tmp_path / "loose" / "worm-drive-startup.mat"), chars_as_strings=False)
    first = "".join(mat["description"][:, 0]).rstrip("\0 ")
    assert first.startswith("time [s]; interface CoSimulation") and "tolerance 0.0001" in first


def test_an_inputs_file_that_starts_late_is_an_error(capsys, native_fmu_dir, tmp_path):
    """A first row after t = 0 would be held back to the start silently: say so."""
    late = tmp_path / "late.csv"
    late.write_text("time,tau_worm,tau_sun\n0.5,13,-20\n2,13,-20\n")
    code, _, err = run(capsys, "simulate", "worm-drive-startup", "--fmu-dir", native_fmu_dir,
                       "--out", tmp_path / "out", "--inputs", late)
    assert code == 2 and "first row is at t = 0.5 s" in err and "add a row at t = 0" in err


def test_info_reads_the_fmu_of_a_folder(capsys, native_fmu_dir, tmp_path):
    """`wormgear info` takes --fmu-dir as every other command does."""
    code, out, err = run(capsys, "info", "WormDrive", "--fmu-dir", native_fmu_dir)
    assert code == 0, err
    assert "limit_law" in out and "held" in out
    code, _, err = run(capsys, "info", "WormDrive", "--fmu-dir", tmp_path)
    assert code == 2 and "WormDrive.fmu is missing" in err


def test_operating_point_of_a_borderline_gear_says_it_does_not_self_lock(capsys, native_fmu_dir):
    """eta_GW = +0.027 (ratio 30, lead 5 deg, friction 0.08): "does not self-lock" in words,
    and the friction band is where the smooth law creeps, not where the gear holds still."""
    code, out, err = run(capsys, "operating-point", "worm-drive", "--load", "-196.2", "--set",
                         "ratio=30", "--set", "frictionParameterization=FrictionCoefficientAndGeometry",
                         "--set", "lambda=5 deg", "--set", "k=0.08", "--fmu-dir", native_fmu_dir)
    assert code == 0, err
    assert "does not self-lock (eta_GW > 0)" in out
    assert "the smooth law creeps there" in out and "-> the smooth law" in out
    code, out, err = run(capsys, "operating-point", "worm-drive", "--load", "-196.2", "--set",
                         "ratio=30", "--set", "frictionParameterization=FrictionCoefficientAndGeometry",
                         "--set", "lambda=5 deg", "--set", "k=0.08", "--set", "J_S=20",
                         "--fmu-dir", native_fmu_dir)
    assert code == 0, err
    assert "hold the gear still" in out and "-> the limit law with modes" in out
