"""A second newcomer hour (issue 21): each finding of that trial as a test. Silent wrong
inputs (CSV columns, units), commands that need no FMU, a calculator that agrees with the
main job, the answer a locked Torsen gives, the blame for a bad geometry, sweeps that keep
their work, plots and summaries, the build and the package."""
from __future__ import annotations

import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from wormgear import cli, fmubuild, plotting, scenarios, staged_build
from wormgear.sweep import read_metadata, read_table

REPO = fmubuild.REPO


def run(capsys, *argv) -> tuple[int, str, str]:
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


NO_INPUTS = """\
name = "noin"
fmu = "TorsenT1"
stop_time = 1.0
step = 0.01
[parameters]
frictionModel = "ConstantEfficiency"
frictionParameterization = "Efficiencies"
J_L = 1.2
J_R = 60.0
"""


def _result(fmu_dir, name, **changes):
    model = scenarios.FmuModel.open(Path(fmu_dir) / f"{scenarios.load_scenario(name).fmu}.fmu")
    s = scenarios.load_scenario(name)
    overrides = changes.pop("overrides", None)
    return scenarios.simulate(model, s.replace(**changes), overrides)


# --------------------------------------------------------------- 1. CSV input columns

def test_a_misspelled_input_column_is_an_error_with_a_hint(capsys, native_fmu_dir, tmp_path):
    scenario = write(tmp_path / "noin.toml", NO_INPUTS)
    csv = write(tmp_path / "typo.csv", "time,tau_case,tau_left,tau_rigth\n0,500,-60,-50\n1,500,-60,-50\n")
    code, out, err = run(capsys, "simulate", scenario, "--inputs", csv, "--fmu-dir", native_fmu_dir,
                         "--out", tmp_path / "out", "--no-plot")
    assert code == 2, out
    assert "tau_rigth" in err and "did you mean 'tau_right'" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_an_input_the_file_leaves_out_is_named(capsys, native_fmu_dir, tmp_path):
    csv = write(tmp_path / "two.csv", "time,tau_case,tau_left\n0,500,-60\n1,500,-60\n")
    common = ["--inputs", csv, "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot"]
    # nothing gives tau_right a value: an error that says how to give one
    code, _, err = run(capsys, "simulate", write(tmp_path / "noin.toml", NO_INPUTS), *common)
    assert code == 2 and "no column for tau_right" in err and "--set tau_right=VALUE" in err
    # the scenario gives it: a warning, and the run uses the scenario's table
    code, _, err = run(capsys, "simulate", "torsen-bias-study", *common)
    assert code == 0 and "has no column tau_right: it follows the scenario's [inputs]" in err
    data = scenarios.read_csv(tmp_path / "torsen-bias-study.csv")
    assert data["tau_right"][-1] == -50.0 and data["tau_left"][0] == -60.0
    assert data["metadata"]["inputs"] == str(csv)
    # set with --set: no warning; unused inputs (w_case, a_case, Q_flow here) are never asked for
    code, _, err = run(capsys, "simulate", "torsen-bias-study", *common, "--set", "tau_right=-40")
    assert code == 0 and "warning" not in err


def test_a_result_csv_still_drives_another_run(capsys, native_fmu_dir, tmp_path):
    run(capsys, "simulate", "torsen-bias-study", "--fmu-dir", native_fmu_dir, "--out", tmp_path / "a",
        "--no-plot")
    code, _, err = run(capsys, "simulate", write(tmp_path / "noin.toml", NO_INPUTS), "--inputs",
                       tmp_path / "a" / "torsen-bias-study.csv", "--fmu-dir", native_fmu_dir,
                       "--out", tmp_path / "b", "--no-plot")
    assert code == 0 and "warning" not in err, err     # output columns are left out quietly


# --------------------------------------------------------------- 2. without FMUs or a compiler

def test_operating_point_and_map_need_no_fmu(capsys, native_fmu_dir, tmp_path, monkeypatch):
    argv = ["operating-point", "torsen", "--scenario", "torsen-split-traction"]
    code, with_fmu, _ = run(capsys, *argv, "--fmu-dir", native_fmu_dir)
    assert code == 0
    monkeypatch.setenv("WORMGEAR_FMU_DIR", str(tmp_path / "none-built"))
    code, without, err = run(capsys, *argv)
    assert code == 0 and without == with_fmu, err
    code, out, err = run(capsys, "operating-point", "worm-drive", "--load", "-50")
    assert code == 0 and "tau_worm = 2.22222 N.m" in out   # -load/(eta_WG*R) = 50/(0.9*25)
    code, out, err = run(capsys, "map", "all", "--out", tmp_path / "maps")
    assert code == 0, err
    assert "closed form" in out and "wormgear build" in out
    assert (tmp_path / "maps" / "bias_map_alpha20.png").exists()


def test_a_missing_compiler_is_named_with_how_to_get_it(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-cc")
    out = tmp_path / "cache" / "fmus"
    for platform in ([], ["--platform", fmubuild.platform_dir()]):
        code, _, err = run(capsys, "build", "--out", out, "--model", "WormDrive", *platform)
        assert code == 2 and "the C compiler 'no-such-compiler-cc' is not installed" in err
        assert staged_build.compiler_help("no-such-compiler-cc") in err and "Traceback" not in err
    assert not list((tmp_path / "cache").glob("*/*.fmu")) and not list((tmp_path / "cache").glob(".wormgear-build-*"))


@pytest.mark.parametrize("platform,needle", [("linux", "apt-get install gcc"),
                                             ("darwin", "xcode-select --install"),
                                             ("win32", "prebuilt with the wheel")])
def test_compiler_help_per_operating_system(platform, needle):
    text = staged_build.compiler_help("cc", platform)
    assert needle in text and "'cc'" in text
    if platform == "win32":
        assert "MSYS2" in text and "mingw-w64" in text


def test_a_failed_build_leaves_nothing_half_made(capsys, tmp_path, monkeypatch):
    if shutil.which("false") is None:
        pytest.skip("no 'false' command to stand in for a failing compiler")
    monkeypatch.setenv("CC", "false")      # a compiler that fails every file
    out = tmp_path / "fmus"
    code, _, err = run(capsys, "build", "--out", out, "--model", "SunPlanetWormGear")
    assert code == 2 and "the build failed" in err and "compiling SunPlanetWormGear failed" in err
    assert sorted(p.name for p in tmp_path.iterdir()) in ([], ["fmus"], ["fmus", "fmus3"])
    assert not list(tmp_path.rglob("*.fmu")) and not list(tmp_path.rglob("*.c"))


def test_a_failed_run_leaves_no_empty_output_folder(capsys, native_fmu_dir, tmp_path):
    out = tmp_path / "new" / "run"
    code, _, err = run(capsys, "simulate", "torsen-bias-study", "--set", "eta_WG=1.5",
                       "--fmu-dir", native_fmu_dir, "--out", out)
    assert code == 2 and "eta_WG" in err
    assert not (tmp_path / "new").exists()
    (tmp_path / "kept").mkdir()                           # a folder that was there stays
    code, _, _ = run(capsys, "simulate", "torsen-bias-study", "--set", "eta_WG=1.5",
                     "--fmu-dir", native_fmu_dir, "--out", tmp_path / "kept")
    assert code == 2 and (tmp_path / "kept").is_dir()


# --------------------------------------------------------------- 3. the calculator and the main job

def test_operating_point_prints_its_inertias_and_takes_a_scenario(capsys, native_fmu_dir):
    code, out, _ = run(capsys, "operating-point", "torsen", "--case-torque", "500", "--left", "-60",
                       "--right", "-50", "--fmu-dir", native_fmu_dir)
    assert code == 0 and "inertias J_C 0.05, J_L 1, J_R 1 kg.m2 (the FMU's defaults" in out
    code, out, _ = run(capsys, "operating-point", "torsen", "--scenario", "torsen-split-traction",
                       "--time", "0.25", "--fmu-dir", native_fmu_dir)
    assert code == 0 and "J_L 1.2, J_R 60 kg.m2 (of the scenario torsen-split-traction)" in out
    # the inputs ramp to 500/-60/-50 N.m over 0.5 s: half of it at 0.25 s
    assert "case torque 250 N.m, road loads left -30, right -25 N.m" in out
    code, out, _ = run(capsys, "operating-point", "torsen", "--scenario", "torsen-split-traction",
                       "--right", "-400", "--fmu-dir", native_fmu_dir)
    assert code == 0 and "right -400 N.m" in out          # an option overrides the scenario
    code, _, err = run(capsys, "operating-point", "torsen", "--scenario", "worm-drive-startup",
                       "--fmu-dir", native_fmu_dir)
    assert code == 2 and "takes a TorsenT1 scenario" in err


def test_the_readme_calculator_agrees_with_the_main_job(capsys, native_fmu_dir):
    readme = (REPO / "README.md").read_text()
    line = next(ln for ln in readme.splitlines() if ln.startswith("wormgear operating-point torsen"))
    argv = shlex.split(line.split("  #")[0])[1:]
    code, out, _ = run(capsys, *argv, "--fmu-dir", native_fmu_dir)
    assert code == 0
    makefile = (REPO / "Makefile").read_text()
    main_job = re.search(r"wormgear simulate (\S+)", makefile).group(1)
    assert f"of the scenario {main_job}" in out
    r = _result(native_fmu_dir, main_job)
    slips = bool(r.data["slipping"][-1])
    assert ("does not stay locked" in out) == slips and slips
    faster = "left" if r.data["w_L"][-1] > r.data["w_R"][-1] else "right"
    assert f"the {faster} axle spins up" in out


# --------------------------------------------------------------- 4. not slipping, in both formulations

def test_the_slipping_output_in_both_formulations(native_fmu_dir):
    smooth = _result(native_fmu_dir, "torsen-bias-study")
    d = smooth.data
    assert not d["slipping"][0] and d["slipping"][-1] and not d["locked"].any()
    # slipping from where both meshes carry more than 5*p_th (p_th = 1 W here; the power
    # rises throughout, so the flag never meets its 4*p_th end)
    both = np.minimum(np.abs(d["p_mesh_L"]), np.abs(d["p_mesh_R"]))
    assert np.array_equal(d["slipping"].astype(bool)[1:], both[1:] > 5.0)
    held = _result(native_fmu_dir, "torsen-bias-study", overrides={"J_R": 1.0})
    assert not held.data["slipping"].any() and np.all(held.data["w_d"] < 1e-2)
    stick_slip = _result(native_fmu_dir, "torsen-near-locking")
    e = stick_slip.data
    assert e["slipping"].any() and e["locked"].any()
    assert np.array_equal(e["slipping"].astype(bool), ~e["locked"].astype(bool))


def test_a_locked_run_states_its_split_and_capacity(capsys, native_fmu_dir, tmp_path):
    code, out, _ = run(capsys, "simulate", "torsen-bias-study", "--set", "J_R=1", "--fmu-dir",
                       native_fmu_dir, "--out", tmp_path, "--no-plot")
    assert code == 0
    d = scenarios.read_csv(tmp_path / "torsen-bias-study.csv")
    left, right = d["tau_axle_L"][-1], d["tau_axle_R"][-1]
    capacity = 1 / (d["eta_WG_eff"][-1] * d["eta_GW_eff"][-1])
    assert "the axles never slipped" in out
    assert (f"torque split left {left:.1f} N.m / right {right:.1f} N.m, ratio "
            f"{max(left, right) / min(left, right):.3g} against a capacity (bias ratio "
            f"1/(eta_WG*eta_GW)) of {capacity:.3g}") in out
    code, out, _ = run(capsys, "simulate", "torsen-self-locking", "--fmu-dir", native_fmu_dir,
                       "--out", tmp_path, "--no-plot")
    assert code == 0 and "self-locking differential, which carries any split" in out


def test_the_slipping_output_is_documented():
    page = (REPO / "docs" / "fmu-variables.md").read_text()
    assert "| `slipping` | output | Boolean |" in page
    assert "slipping" in (REPO / "docs" / "cli.md").read_text()


# --------------------------------------------------------------- 5. units

@pytest.mark.parametrize("scenario,setting,needle", [
    ("torsen-split-traction", "T_start=60", '"T_start=60 degC"'),
    ("worm-drive-startup", "lambda=10", '"lambda=10 deg"'),
    ("torsen-bias-study", "eta_GW=50", "did you mean 0.5"),
])
def test_a_value_far_outside_its_units_range_gets_a_unit_hint(capsys, native_fmu_dir, tmp_path,
                                                             scenario, setting, needle):
    code, _, err = run(capsys, "simulate", scenario, "--set", setting, "--fmu-dir", native_fmu_dir,
                       "--out", tmp_path, "--no-plot", "--stop-time", "0.05")
    assert f"warning: {setting.split('=')[0]} = " in err and needle in err, err


def test_ordinary_values_get_no_unit_hint_and_percent_is_a_unit(capsys, native_fmu_dir, tmp_path):
    code, _, err = run(capsys, "simulate", "torsen-bias-study", "--set", "eta_GW=50 %",
                       "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot")
    assert code == 0 and "warning" not in err
    meta = scenarios.read_csv(tmp_path / "torsen-bias-study.csv")["metadata"]
    assert '"eta_GW": 0.5' in meta["start_values"]


# --------------------------------------------------------------- 6. the geometry is blamed first

def test_a_bad_geometry_is_named_before_the_inertias(capsys, native_fmu_dir, tmp_path):
    code, _, err = run(capsys, "simulate", "worm-drive-startup", "--set", "lambda=30 deg",
                       "--set", "k=2", "--fmu-dir", native_fmu_dir, "--out", tmp_path)
    assert code == 2
    assert "k = 2, lambda = 30 deg, alpha = 20 deg give eta_WG = -0.0488" in err
    assert "the worm cannot drive the sun" in err and "J_S" not in err


def test_an_extreme_self_locking_geometry_runs_the_limit_law(capsys, native_fmu_dir, tmp_path):
    """lambda 0.5 deg, k 0.5: eta_WG 0.016, eta_GW -59.7, a valid (if extreme) self-locking
    thread that the WormDrive refused before; it now runs and holds its load."""
    code, _, err = run(capsys, "simulate", "worm-drive-startup", "--set", "lambda=0.5 deg",
                       "--set", "k=0.5", "--fmu-dir", native_fmu_dir, "--out", tmp_path)
    assert code == 0, err


# --------------------------------------------------------------- 7. Ctrl-C and --resume

def _interrupt_sweep(argv, after_runs: int):
    """Start `wormgear sweep`, send SIGINT once the progress bar shows after_runs runs; the
    exit code, the seconds from the signal to the exit, stdout and stderr."""
    exe = Path(sys.executable).with_name("wormgear")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "wormgear.cli"]
    p = subprocess.Popen(cmd + argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    err = bytearray()

    def pump():
        while chunk := p.stderr.read1(4096):
            err.extend(chunk)

    reader = threading.Thread(target=pump)
    reader.start()
    deadline = time.time() + 120
    while p.poll() is None and time.time() < deadline:
        done = re.findall(rb"\| *(\d+)/\d+ \[", bytes(err))
        if done and int(done[-1]) >= after_runs:
            break
        time.sleep(0.01)
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out = p.stdout.read()
    p.wait(timeout=30)
    seconds = time.perf_counter() - t0
    reader.join()
    return p.returncode, seconds, out.decode(), err.decode()


@pytest.mark.parametrize("jobs", ["2", "1"])
def test_ctrl_c_in_a_sweep_keeps_the_finished_rows_and_resume_runs_the_rest(native_fmu_dir,
                                                                           tmp_path, jobs, capsys):
    argv = ["sweep", "torsen-bias-study", "--grid", "eta_GW=0.3:0.7:20", "--grid",
            "eta_WG=0.7:0.9:20", "--jobs", jobs, "--no-plot", "--out", str(tmp_path),
            "--fmu-dir", str(native_fmu_dir)]
    code, seconds, _, err = _interrupt_sweep(argv, 20)
    assert code == 130 and seconds < 1.0, (code, seconds, err[-500:])
    table = tmp_path / "torsen-bias-study_sweep.csv"
    partial = read_table(table)
    finished = int(re.search(r"wrote the (\d+) finished of 400 runs", err).group(1))
    assert 20 <= len(partial) == finished < 400
    assert "--resume" in err and "interrupted" in read_metadata(table)["partial"]
    code, out, _ = run(capsys, *argv, "--resume", "--no-progress")
    assert code == 0 and f"({finished} of them already in the table, kept)" in out
    rows = read_table(table)
    assert len(rows) == 400 and "partial" not in read_metadata(table)
    assert [r["run"] for r in rows] == list(range(400))
    kept = {(r["eta_GW"], r["eta_WG"]): r["seconds"] for r in partial}
    for r in rows:                     # the finished runs were kept, not run again
        if (r["eta_GW"], r["eta_WG"]) in kept:
            assert r["seconds"] == kept[(r["eta_GW"], r["eta_WG"])]


def test_resume_needs_the_table_of_the_same_sweep(capsys, native_fmu_dir, tmp_path):
    common = ["--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot", "--no-progress", "--jobs", "1"]
    code, _, err = run(capsys, "sweep", "torsen-bias-study", "--grid", "eta_GW=0.3,0.5", "--resume", *common)
    assert code == 2 and "no results table" in err
    run(capsys, "sweep", "torsen-bias-study", "--grid", "eta_GW=0.3,0.5", *common)
    code, _, err = run(capsys, "sweep", "torsen-bias-study", "--grid", "J_R=30,60", "--resume", *common)
    assert code == 2 and "no column J_R" in err


# --------------------------------------------------------------- 8. sweep tables

def test_sweep_tables_have_simulates_header_and_clean_values(capsys, native_fmu_dir, tmp_path):
    csv = write(tmp_path / "road.csv", "time,tau_case,tau_left,tau_right\n0,0,0,0\n0.2,500,-60,-50\n1,500,-60,-50\n")
    argv = ["sweep", "torsen-bias-study", "--grid", "eta_GW=0.3:0.5:6", "--inputs", csv, "--set",
            "J_L=1.5", "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot", "--no-progress",
            "--jobs", "1"]
    code, out, err = run(capsys, *argv)
    assert code == 0, err
    table = tmp_path / "torsen-bias-study_sweep.csv"
    lines = table.read_text().splitlines()
    meta = read_metadata(table)
    assert meta["scenario"] == "torsen-bias-study" and meta["fmu"] == "TorsenT1.fmu (CoSimulation)"
    assert meta["inputs"] == str(csv) and meta["overrides"] == "J_L=1.5"
    assert meta["design"] == "grid: eta_GW=0.3:0.5:6"
    names = next(ln for ln in lines if not ln.startswith("#")).split(",")
    units = dict(zip(names, next(ln for ln in lines if ln.startswith("# units: "))[9:].split(",")))
    assert units["w_L_end"] == "rad/s" and units["tau_axle_L_end"] == "N.m" and units["seconds"] == "s"
    grid = [r["eta_GW"] for r in read_table(table)]
    assert grid == [0.3, 0.34, 0.38, 0.42, 0.46, 0.5]
    assert "0.39999999999999997" not in table.read_text() and "\n2,0.38," in table.read_text()
    assert "replaced" not in out
    code, out, _ = run(capsys, *argv)
    assert code == 0 and f"{table} (replaced the previous one)" in out
    # a CSV reader that skips '#' lines (pandas: comment="#") sees the plain table
    import csv as csv_module
    body = [ln for ln in table.read_text().splitlines() if not ln.startswith("#")]
    assert [float(r["eta_GW"]) for r in csv_module.DictReader(body)] == grid


# --------------------------------------------------------------- 9. plots and summary

def test_the_torsen_plot_draws_road_loads_and_the_slip(native_fmu_dir):
    r = _result(native_fmu_dir, "torsen-split-traction")
    fig = plotting.result_figure(r)
    panels = {ax.get_title(loc="left"): ax for ax in fig.get_axes()}
    torques = {ln.get_label(): ln for ln in panels["Torques"].get_lines()}
    np.testing.assert_array_equal(torques["road load left"].get_ydata(), r.data["tau_left"])
    np.testing.assert_array_equal(torques["road load right"].get_ydata(), r.data["tau_right"])
    speeds = {ln.get_label(): ln for ln in panels["Axle and case speeds"].get_lines()}
    np.testing.assert_array_equal(speeds["slip w_L - w_R"].get_ydata(), r.data["w_L"] - r.data["w_R"])


def test_plot_a_plus_b_shares_a_panel(native_fmu_dir):
    r = _result(native_fmu_dir, "torsen-bias-study")
    fig = plotting.result_figure(r, variables=["w_L+w_R", "bias_ratio"])
    visible = [ax for ax in fig.get_axes() if ax.get_visible()]
    assert len(visible) == 2 and [ln.get_label() for ln in visible[0].get_lines()] == ["w_L", "w_R"]
    assert visible[0].get_ylabel() == "w_L, w_R [rad/s]"
    with pytest.raises(Exception, match="w_X not recorded"):
        plotting.result_figure(r, variables=["w_L+w_X"])


def test_the_summary_leaves_out_lines_that_do_not_apply(capsys, native_fmu_dir, tmp_path):
    common = ["--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot"]
    code, out, _ = run(capsys, "simulate", "torsen-bias-study", *common)   # no bearing losses
    assert code == 0 and "bias ratio while slipping" in out
    assert "bearing losses" not in out and "temperature" not in out
    code, out, _ = run(capsys, "simulate", "torsen-split-traction", *common)
    assert code == 0 and "with the bearing losses" in out and re.search(r"temperature +20\.00 -> ", out)


# --------------------------------------------------------------- 10. make and pip

def test_make_rebuilds_the_fmus_only_when_a_source_changed(tmp_path):
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    venv_stamp, fmu_stamp = tmp_path / "venv-installed", tmp_path / "fmus-built"
    venv_stamp.touch()
    fmu_stamp.touch()
    now = time.time()
    os.utime(venv_stamp, (now - 5, now - 5))

    def dry_run() -> str:
        return subprocess.run(["make", "-n", "fmus", f"STAMP={venv_stamp}", f"FMU_STAMP={fmu_stamp}"],
                              cwd=REPO, capture_output=True, text=True, check=True).stdout
    os.utime(fmu_stamp, (now + 60, now + 60))       # built after every source: nothing to do
    assert "build_fmus.py" not in dry_run()
    os.utime(fmu_stamp, (now - 2, now - 2))          # a source newer than the build
    newest = max((REPO / "fmu" / "models").rglob("*.c"), key=lambda p: p.stat().st_mtime)
    if newest.stat().st_mtime < now - 2:
        os.utime(fmu_stamp, (newest.stat().st_mtime - 1,) * 2)
        os.utime(venv_stamp, (newest.stat().st_mtime - 2,) * 2)
    assert "build_fmus.py" in dry_run()


def test_pip_builds_out_of_the_checkout(tmp_path):
    files = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True)
    if files.returncode != 0:
        pytest.skip("not a git checkout")
    copy = tmp_path / "checkout"
    for name in files.stdout.splitlines():
        if (REPO / name).is_file():
            (copy / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, copy / name)
    before = {p.relative_to(copy) for p in copy.rglob("*")}
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(copy), "--no-deps", "-q", "-w",
                    str(tmp_path / "dist")], check=True, cwd=tmp_path)
    assert list((tmp_path / "dist").glob("wormgear-*.whl"))
    left = sorted(str(p.relative_to(copy)) for p in copy.rglob("*")
                  if p.relative_to(copy) not in before)
    assert left == [], left
