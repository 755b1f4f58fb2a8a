"""A newcomer's first hour: each finding of that trial, as a test, and the features users
of fmpy, OMEdit and Dymola expect (plot selection and overlays, CSV inputs, MAT results,
a tolerance option, an operating-point calculator, an executed notebook)."""
from __future__ import annotations

import json
import math
import re
import tomllib

import numpy as np
import pytest

from wormgear import cli, fmubuild, operating_point, oracle, plotting, scenarios

REPO = fmubuild.REPO


def run(capsys, *argv) -> tuple[int, str, str]:
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(code, err, *needles):
    assert code == 2, err
    assert "Traceback" not in err and "internal error" not in err, err
    assert len(err.strip().splitlines()) == 1, err
    for n in needles:
        assert n in err, err


# --------------------------------------------------------------- 1. parameters not in effect

def test_a_parameter_the_friction_model_ignores_is_named_with_the_setting_that_uses_it(
        capsys, native_fmu_dir, tmp_path):
    code, out, err = run(capsys, "simulate", "worm-drive-startup", "--set", "eta_WG=0.6",
                         "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot", "--stop-time", "0.1")
    assert code == 0
    assert "warning: eta_WG is not in effect" in err
    assert "frictionParameterization = Efficiencies" in err


def test_a_sweep_over_an_ignored_parameter_warns_before_it_runs(capsys, native_fmu_dir, tmp_path):
    code, out, err = run(capsys, "sweep", "torsen-bias-study", "--grid", "k=0.04:0.12:2",
                         "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot", "--no-progress",
                         "--jobs", "1")
    assert code == 0 and "warning: k is not in effect" in err
    assert "FrictionCoefficientAndGeometry" in err


def test_no_warning_when_every_given_parameter_acts(capsys, native_fmu_dir, tmp_path):
    code, _, err = run(capsys, "simulate", "torsen-bias-study", "--set", "eta_GW=0.4",
                       "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot")
    assert code == 0 and "warning" not in err


def test_p_th_of_a_stick_slip_torsen_is_reported_idle(native_fmu_dir):
    model = scenarios.FmuModel.open(native_fmu_dir / "TorsenT1.fmu")
    s = scenarios.load_scenario("torsen-bias-study")
    idle = scenarios.parameters_not_in_effect(
        model, model.start_values({**s.parameters, "eta_GW": -0.1}))
    assert "p_th" in idle and "stick/slip" in idle["p_th"]
    assert "p_th" not in scenarios.parameters_not_in_effect(model, model.start_values(s.parameters))
    assert "w_case" in idle       # torque-driven case
    idle = scenarios.parameters_not_in_effect(model, model.start_values({"caseDrive": "Speed"}))
    assert "tau_case" in idle and "w_case" not in idle


# --------------------------------------------------------------- 2. output folders

@pytest.mark.parametrize("command", [
    ["simulate", "torsen-bias-study"],
    ["sweep", "torsen-bias-study", "--no-progress", "--jobs", "1"],
    ["map", "efficiency", "--lambda", "5:10:3", "--k", "0.05:0.1:3"],
    ["build", "--model", "WormDrive"],
])
def test_an_output_folder_that_is_a_file_is_refused_before_any_work(capsys, native_fmu_dir, tmp_path,
                                                                    command):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("x")
    extra = [] if command[0] in ("map", "build") else ["--fmu-dir", native_fmu_dir]
    code, out, err = run(capsys, *command, *extra, "--out", blocker)
    one_line_error(code, err, "--out", "not a folder")
    assert out == ""                                   # nothing ran
    code, out, err = run(capsys, *command, *extra, "--out", blocker / "sub")
    one_line_error(code, err, "--out", "cannot write there")


def test_missing_parent_folders_are_created(capsys, native_fmu_dir, tmp_path):
    out_dir = tmp_path / "a" / "b" / "c"
    code, _, err = run(capsys, "simulate", "torsen-bias-study", "--fmu-dir", native_fmu_dir,
                       "--out", out_dir, "--no-plot")
    assert code == 0, err
    assert (out_dir / "torsen-bias-study.csv").is_file()


# --------------------------------------------------------------- 4. CI and the dpkg lock

def test_ci_waits_for_the_dpkg_lock():
    ci = (REPO / ".ci" / "run").read_text()
    calls = [ln for ln in ci.splitlines() if re.search(r"\bapt-get\b", ln)
             and not ln.strip().startswith("#")]
    assert calls, "no apt-get in .ci/run"
    for line in calls:
        assert "Lock::Timeout" in line or re.search(r"\bapt_get\b", line), line
    assert re.search(r"apt_get\(\)\s*\{\s*apt-get -o DPkg::Lock::Timeout=\d+", ci)


# --------------------------------------------------------------- 5. scenarios start at rest

@pytest.mark.parametrize("name", ["torsen-bias-study", "torsen-split-traction"])
def test_a_standing_car_does_not_roll_backwards(native_fmu_dir, name):
    s = scenarios.load_scenario(name)
    model = scenarios.FmuModel.open(native_fmu_dir / "TorsenT1.fmu")
    d = scenarios.simulate(model, s).data
    assert np.min(d["w_L"]) >= -1e-9 and np.min(d["w_R"]) >= -1e-9


# --------------------------------------------------------------- 6. the summary

def test_the_summary_compares_the_bias_like_with_like(capsys, native_fmu_dir, tmp_path):
    code, out, _ = run(capsys, "simulate", "torsen-split-traction", "--fmu-dir", native_fmu_dir,
                       "--out", tmp_path, "--no-plot")
    assert code == 0
    assert "up to 1/(eta_WG*eta_GW)" not in out
    m = re.search(r"bias ratio while slipping ([\d.]+) \.\. ([\d.]+)", out)
    p = re.search(r"the same instants give ([\d.]+) \.\. ([\d.]+) \(largest difference to the "
                  r"FMU ([\d.e+-]+)\)", out)
    assert m and p, out
    assert m.groups() == p.groups()[:2]
    assert float(p.group(3)) < 1e-9
    alone = re.search(r"1/\(eta_WG\*eta_GW\) at the same instants: ([\d.]+) \.\. ([\d.]+)", out)
    assert alone and float(alone.group(2)) < float(m.group(2))   # the viscous share is > 0


def test_bias_prediction_reproduces_the_fmu_instant_by_instant(native_fmu_dir):
    model = scenarios.FmuModel.open(native_fmu_dir / "TorsenT1.fmu")
    for overrides in ({}, {"mu_SC": 0.05, "mu_WC": 0.01, "ratio": 3.0}):
        r = scenarios.simulate(model, scenarios.load_scenario("torsen-split-traction"), overrides)
        b = scenarios.bias_prediction(r)
        assert b["predicted"].size > 100 and b["deviation"] < 1e-9 * np.max(b["bias"])


def test_overrides_are_stated_after_the_description(capsys, native_fmu_dir, tmp_path):
    code, out, _ = run(capsys, "simulate", "torsen-bias-study", "--set", "eta_GW=0.3",
                       "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot")
    assert code == 0 and "changed from the scenario as described: eta_GW=0.3" in out


# --------------------------------------------------------------- 7. docs

def test_docs_stand_alone():
    for page in [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]:
        text = page.read_text()
        assert "../shared" not in text and "seed text" not in text, page.name


def test_every_docs_page_the_help_names_exists():
    helps = " ".join([cli.MAIN_HELP, cli.BUILD_HELP, cli.SIMULATE_HELP, cli.MAP_HELP,
                      cli.SWEEP_HELP, cli.INFO_HELP, cli.OPERATING_POINT_HELP, cli.PLOT_HELP])
    named = set(re.findall(r"docs/[\w.-]+\.md", helps))
    assert named, "the help names no docs page"
    for page in named:
        assert (REPO / page).is_file(), page


def test_every_enumeration_value_is_documented():
    page = (REPO / "docs" / "fmu-variables.md").read_text()
    assert "## Enumerations" in page
    for row in ("| `caseDrive` | TorsenT1 | 1 | Torque |", "| `caseDrive` | TorsenT1 | 2 | Speed |",
                "| 2 | LeftHand |", "| 3 | TemperatureDependentEfficiency |"):
        assert row in page, row


def test_every_toml_block_of_the_cli_page_parses_and_its_sweeps_are_valid():
    from wormgear import sweep
    text = (REPO / "docs" / "cli.md").read_text()
    blocks = re.findall(r"^```toml\n(.*?)^```", text, re.S | re.M)
    assert len(blocks) >= 3
    for body in blocks:
        data = tomllib.loads(body)
        if "sweep" in data:
            assert sweep.design_from_scenario(data["sweep"]).cases


def test_the_bias_ratio_description_covers_locked_and_opposite_signs():
    decl = fmubuild.load_declaration("TorsenT1")
    (bias,) = [s for s in decl.scalars if s.name == "bias_ratio"]
    assert "without slip" in bias.description and "negative" in bias.description


# --------------------------------------------------------------- 8. plots

def _result(native_fmu_dir, name, overrides=None, **changes):
    s = scenarios.load_scenario(name).replace(**changes)
    model = scenarios.FmuModel.open(native_fmu_dir / f"{s.fmu}.fmu")
    return scenarios.simulate(model, s, overrides)


def _line_labels(ax):
    return [ln.get_label() for ln in ax.get_lines()]


def test_legends_sit_on_the_upper_axes_of_a_twin_panel(native_fmu_dir):
    fig = plotting.result_figure(_result(native_fmu_dir, "gear-thermal-warmup"))
    axes = fig.get_axes()
    twins = [ax for ax in axes if ax.get_shared_x_axes().joined(ax, axes[0])
             and ax.get_label() == "" and ax.yaxis.get_label_position() == "right"]
    assert twins, "the thermal run has a temperature axis"
    for twin in twins:
        base = next(a for a in axes if a is not twin and a.bbox.bounds == twin.bbox.bounds)
        assert twin.get_legend() is not None and base.get_legend() is None
        assert twin.zorder >= base.zorder


def test_torques_of_different_size_are_not_drawn_on_twin_axes(native_fmu_dir):
    fig = plotting.result_figure(_result(native_fmu_dir, "worm-drive-startup"))
    for ax in fig.get_axes():
        labels = " ".join(_line_labels(ax))
        assert not ("tau_P" in labels and "tau_S" in labels), labels
        if "tau_P" in labels or "tau_S" in labels:
            assert ax.yaxis.get_label_position() == "left"


def test_a_constant_temperature_run_does_not_promise_a_temperature(native_fmu_dir):
    fig = plotting.result_figure(_result(native_fmu_dir, "worm-drive-startup"))
    titles = [ax.get_title(loc="left") for ax in fig.get_axes()]
    assert "Efficiency (constant temperature)" in titles
    assert not any(t.endswith("and temperature") for t in titles)
    fig = plotting.result_figure(_result(native_fmu_dir, "gear-thermal-warmup"))
    assert "Efficiency and temperature" in [ax.get_title(loc="left") for ax in fig.get_axes()]


def test_sweep_plots_label_units_and_draw_the_theory(capsys, native_fmu_dir, tmp_path, monkeypatch):
    captured = {}
    original = plotting.plot_sweep

    def spy(rows, parameters, metric, path, title, kind="random", units=None, theory=None):
        captured.update(units=units, theory=theory)
        return original(rows, parameters, metric, path, title, kind, units, theory)
    monkeypatch.setattr(plotting, "plot_sweep", spy)
    code, _, err = run(capsys, "sweep", "torsen-bias-study", "--grid", "eta_GW=0.4,0.6",
                       "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-progress", "--jobs", "1")
    assert code == 0, err
    assert captured["units"]["bias_ratio_mean"] == "-" and captured["theory"][0] == "bias_ratio_theory_end"
    model = scenarios.FmuModel.open(native_fmu_dir / "WormDrive.fmu")
    assert scenarios.column_unit(model, "w_S_end") == "rad/s"
    assert scenarios.column_unit(model, "P_loss_mean") == "W"


def test_the_sign_convention_drawing_shows_crossed_axes():
    """The worm is drawn end-on (a circle: its axis normal to the page) and the sun wheel
    edge-on, so that the two axes read as crossed."""
    src = (REPO / "scripts" / "make_doc_images.py").read_text()
    body = src[src.index("def sign_convention"):src.index("def efficiency")]
    assert "normal to the page" in body
    assert re.search(r"Circle\(\(5\.4, 4\.6\)", body)          # the worm, end-on
    assert not re.search(r"Circle\(\(5\.4, 2\.5\)", body)      # no face-on sun wheel


# --------------------------------------------------------------- 9. small CLI issues

@pytest.mark.parametrize("argv,needles", [
    (["sweep", "torsen-bias-study", "--random", "eta_GW=0.3:0.6", "--samples", "0"],
     ["--samples 0", "at least 1"]),
    (["sweep", "torsen-bias-study", "--table", "{tmp}/x.xlsx"], ["--table", ".csv or .parquet"]),
    (["map", "bias", "--bias-max", "0.5"], ["--bias-max 0.5", "above 1"]),
    (["info", "{tmp}/none.fmu"], ["no such file", "TorsenT1"]),
    (["simulate", "torsen-bias-study", "--rtol", "2"], ["--rtol 2", "(0, 1)"]),
    (["plot", "{tmp}/none.csv", "--var", "w_L"], ["no such file"]),
])
def test_small_cli_issues_answer_in_one_line(capsys, native_fmu_dir, tmp_path, argv, needles):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    extra = ["--fmu-dir", native_fmu_dir, "--out", tmp_path] if argv[0] in ("sweep", "simulate") else []
    code, out, err = run(capsys, *argv, *extra)
    one_line_error(code, err, *needles)
    if argv[0] == "info":
        assert "wormgear build" not in err


def test_fmu_errors_leave_out_the_fmi_bookkeeping():
    log = ["The worm coupling equation has no solution at w_d = 0.00638743 rad/s, "
           "t = 0.029999999999999999",
           "the instance is now in the error state (fmi2Reset, fmi2SetFMUstate or fmi2FreeInstance)",
           "fmi2DoStep: the instance is now in the error state"]
    assert scenarios.concise_errors(log) == [
        "The worm coupling equation has no solution at w_d = 0.00638743 rad/s, t = 0.03"]


def test_a_refused_run_says_what_and_where_in_few_lines(capsys, native_fmu_dir, tmp_path):
    code, _, err = run(capsys, "simulate", "torsen-bias-study", "--set", "eta_GW=-1.5",
                       "--fmu-dir", native_fmu_dir, "--out", tmp_path)
    assert code == 2 and "eta_GW = -1.5" in err and "[-1, 1]" in err
    assert len(err.strip().splitlines()) <= 3 and "error state" not in err


@pytest.mark.parametrize("text,name,si", [
    ("12 Nm", "tau_worm", 12.0), ("3 N*m", "tau_worm", 3.0), ("0.02 kg*m^2", "J_S", 0.02),
    ("0.02 kg.m^2", "J_S", 0.02), ("10 °", "lambda", math.radians(10)),
    ("20 C", "T_start", 293.15), ("20 °C", "T_start", 293.15), ("0.01 Nms/rad", "mu_WC", 0.01),
])
def test_units_as_engineers_write_them(native_fmu_dir, text, name, si):
    model = scenarios.FmuModel.open(native_fmu_dir / "WormDrive.fmu")
    assert model.convert(name, text) == pytest.approx(si, rel=1e-12)


def test_units_inside_set_arrays(capsys, native_fmu_dir, tmp_path):
    code, _, err = run(capsys, "simulate", "gear-thermal-warmup", "--set",
                       "T_table=[0 degC, 50 degC, 100 degC]", "--set", "nTable=3",
                       "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot")
    assert code == 0, err
    meta = scenarios.read_csv(tmp_path / "gear-thermal-warmup.csv")["metadata"]
    start = json.loads(meta["start_values"])
    assert start["T_table[1]"] == pytest.approx(273.15) and start["T_table[3]"] == pytest.approx(373.15)


# --------------------------------------------------------------- 10. what a run records

def test_the_csv_records_what_ran_with_units_and_a_rerun_says_it_replaced(capsys, native_fmu_dir, tmp_path):
    argv = ["simulate", "torsen-bias-study", "--set", "eta_GW=0.4", "--fmu-dir", native_fmu_dir,
            "--out", tmp_path, "--no-plot"]
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "replaced" not in out
    table = scenarios.read_csv(tmp_path / "torsen-bias-study.csv")
    meta = table["metadata"]
    assert meta["scenario"] == "torsen-bias-study" and meta["overrides"] == "eta_GW=0.4"
    assert json.loads(meta["start_values"])["eta_GW"] == 0.4
    assert table["units"]["time"] == "s" and table["units"]["w_L"] == "rad/s"
    assert table["units"]["tau_axle_L"] == "N.m"
    code, out, _ = run(capsys, *argv)
    assert "(replaced the previous one)" in out


# --------------------------------------------------------------- features

def test_plot_selects_variables_one_panel_each(native_fmu_dir):
    r = _result(native_fmu_dir, "torsen-bias-study")
    fig = plotting.result_figure(r, variables=["w_L", "bias_ratio"])
    visible = [ax for ax in fig.get_axes() if ax.get_visible()]
    assert [ax.get_title(loc="left") for ax in visible] == ["w_L", "bias_ratio"]
    assert visible[0].get_ylabel() == "w_L [rad/s]"
    np.testing.assert_array_equal(visible[0].get_lines()[0].get_ydata(), r.data["w_L"])
    with pytest.raises(Exception, match="w_X not recorded"):
        plotting.result_figure(r, variables=["w_X"])


def test_overlay_of_two_runs(capsys, native_fmu_dir, tmp_path):
    for sub, sets in (("a", []), ("b", ["--set", "eta_GW=0.3"])):
        code, _, err = run(capsys, "simulate", "torsen-bias-study", *sets, "--fmu-dir", native_fmu_dir,
                           "--out", tmp_path / sub, "--no-plot")
        assert code == 0, err
    png = tmp_path / "overlay.png"
    code, out, err = run(capsys, "plot", tmp_path / "a" / "torsen-bias-study.csv",
                         tmp_path / "b" / "torsen-bias-study.csv", "--var", "w_L,bias_ratio",
                         "--out", png)
    assert code == 0, err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and "overlaid 2 run(s)" in out
    code, _, err = run(capsys, "plot", tmp_path / "a" / "torsen-bias-study.csv", "--var", "w_Q",
                       "--out", png)
    one_line_error(code, err, "no column w_Q")


def test_inputs_from_a_csv_file_equal_the_same_table_in_the_scenario(capsys, native_fmu_dir, tmp_path):
    csv = tmp_path / "road.csv"
    csv.write_text("time,tau_case,tau_left,tau_right,w_L\n"     # an output column is left out
                   "0,0,0,0,7\n0.2,500,-60,-50,7\n1,500,-60,-50,7\n")
    code, _, err = run(capsys, "simulate", "torsen-bias-study", "--inputs", csv, "--fmu-dir",
                       native_fmu_dir, "--out", tmp_path / "csv", "--no-plot")
    assert code == 0, err
    from_csv = scenarios.read_csv(tmp_path / "csv" / "torsen-bias-study.csv")
    direct = _result(native_fmu_dir, "torsen-bias-study").data          # the same ramps, in TOML
    for name in ("w_L", "w_R", "bias_ratio"):
        np.testing.assert_allclose(from_csv[name], direct[name], rtol=0, atol=1e-12)
    scenario = tmp_path / "from-file.toml"
    scenario.write_text('fmu = "TorsenT1"\nstop_time = 1.0\nstep = 0.01\ninputs_file = "road.csv"\n'
                        '[parameters]\nJ_L = 1.2\nJ_R = 60.0\n')
    code, _, err = run(capsys, "simulate", scenario, "--fmu-dir", native_fmu_dir, "--out", tmp_path,
                       "--no-plot")
    assert code == 0, err
    bad = tmp_path / "bad.csv"
    bad.write_text("time,w_L\n0,1\n")      # outputs only (an unknown column: test_newcomer2)
    code, _, err = run(capsys, "simulate", "torsen-bias-study", "--inputs", bad,
                       "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot")
    one_line_error(code, err, "no column names an input", "tau_case")


def test_mat_result_reads_back_in_scipy_as_the_dymola_trajectory_layout(capsys, native_fmu_dir, tmp_path):
    from scipy.io import loadmat
    code, _, err = run(capsys, "simulate", "torsen-bias-study", "--mat", "--fmu-dir", native_fmu_dir,
                       "--out", tmp_path, "--no-plot")
    assert code == 0, err
    mat = loadmat(tmp_path / "torsen-bias-study.mat", chars_as_strings=False)
    aclass = ["".join(row).rstrip() for row in mat["Aclass"]]
    assert aclass == ["Atrajectory", "1.1", "", "binTrans"]
    names = ["".join(col).rstrip("\0 ") for col in mat["name"].T]
    info = mat["dataInfo"].T          # one row per variable: (matrix, column, ...)
    csv = scenarios.read_csv(tmp_path / "torsen-bias-study.csv")
    assert names[0] == "time" and info[0][0] == 0
    for name in ("w_L", "bias_ratio", "tau_axle_R"):
        i = names.index(name)
        assert info[i][0] == 2
        series = mat["data_2"][info[i][1] - 1]
        np.testing.assert_array_equal(series, csv[name])
    i = names.index("eta_GW")                          # a start value, in data_1
    assert info[i][0] == 1 and mat["data_1"][info[i][1] - 1].tolist() == [0.5, 0.5]
    descriptions = ["".join(col).rstrip("\0 ") for col in mat["description"].T]
    assert descriptions[names.index("w_L")] == "w_L [rad/s]"


def test_rtol_reaches_model_exchange(capsys, native_fmu_dir, tmp_path):
    """Tighter tolerances converge; a loose one is visibly off (CVode interpolates the input
    ramp, so the reference is ME itself: CoSimulation holds inputs over each step)."""
    ends = {}
    for rtol in ("1e-3", "1e-6", "1e-8"):
        code, _, err = run(capsys, "simulate", "worm-drive-startup", "--fmi-type", "ModelExchange",
                           "--rtol", rtol, "--fmu-dir", native_fmu_dir, "--out", tmp_path / rtol,
                           "--no-plot")
        assert code == 0, err
        ends[rtol] = scenarios.read_csv(tmp_path / rtol / "worm-drive-startup.csv")["w_S"][-1]
    assert abs(ends["1e-6"] - ends["1e-8"]) < 1e-5 * abs(ends["1e-8"])
    assert abs(ends["1e-3"] - ends["1e-8"]) > 10 * abs(ends["1e-6"] - ends["1e-8"])


def test_an_integrator_failure_is_a_clear_error_not_an_internal_one(capsys, native_fmu_dir, tmp_path):
    """fmpy's CVode gives up on this creep at rtol 1e-14 (a solver limit, not the FMU's:
    CoSimulation runs it): the user learns what to change."""
    code, _, err = run(capsys, "simulate", "worm-drive-self-locking", "--fmi-type", "ModelExchange",
                       "--rtol", "1e-14", "--fmu-dir", native_fmu_dir, "--out", tmp_path, "--no-plot")
    assert code == 2 and "internal error" not in err and "Traceback" not in err
    assert "gave up at t = " in err and "--rtol" in err and "CoSimulation" in err


def test_operating_point_of_a_worm_drive_matches_the_gear_state():
    """Lift and back-drive torques against the oracle's massless gear in steady motion
    (|p| >> p_th), with the bearing losses, for both thread hands."""
    for hand in (oracle.RIGHT_HAND, oracle.LEFT_HAND):
        p = oracle.GearParameters(ratio=20.0, threadType=hand, eta_WG=0.7, eta_GW=0.4,
                                  mu_SC=0.05, mu_WC=0.002, p_th=1e-9)
        R = oracle.r_wg(p)
        r = operating_point.worm_drive(p, load=-40.0, speed=3.0)
        up = oracle.gear_state(p, w_P=R * 3.0, w_C=0.0, tau_S=-40.0)      # sun turns +
        down = oracle.gear_state(p, w_P=-R * 3.0, w_C=0.0, tau_S=-40.0)   # load drives
        assert r["lift"] == pytest.approx(float(up["tau_P"]), rel=1e-12)
        assert r["lower"] == pytest.approx(float(down["tau_P"]), rel=1e-12)
        assert float(up["p_mesh"]) > 0 > float(down["p_mesh"])


def test_operating_point_worm_drive_cli_on_a_self_locking_gear(capsys, native_fmu_dir):
    code, out, err = run(capsys, "operating-point", "worm-drive", "--load", "-50", "--set",
                         "frictionParameterization=Efficiencies", "--set", "eta_WG=0.45",
                         "--set", "eta_GW=-0.2", "--fmu-dir", native_fmu_dir)
    assert code == 0, err
    R = 25.0   # the WormDrive's default ratio
    lift = float(re.search(r"tau_worm = ([-\d.e]+) N.m", out).group(1))
    assert lift == pytest.approx(50.0 / (0.45 * R), rel=1e-5)
    assert "self-locks" in out and f"{-0.2 * 50 / R:.6g}" in out


def test_operating_point_lift_threshold_is_where_the_fmu_starts_to_move(native_fmu_dir):
    """worm-drive-self-locking ramps the worm torque: the sun leaves rest when the torque
    passes the calculator's lift value."""
    r = _result(native_fmu_dir, "worm-drive-self-locking")
    model = scenarios.FmuModel.open(native_fmu_dir / "WormDrive.fmu")
    p = scenarios.gear_parameters(model, r.start_values)
    d = r.data
    load = float(d["tau_sun"][-1])
    lift = operating_point.worm_drive(p, load)["lift"]
    moving = np.flatnonzero(d["w_S"] * -np.sign(load) > 1e-2)    # lifting, past the creep
    assert moving.size
    assert d["tau_worm"][moving[0]] == pytest.approx(lift, rel=0.03)


def test_operating_point_torsen_agrees_with_the_fmu(capsys, native_fmu_dir):
    model = scenarios.FmuModel.open(native_fmu_dir / "TorsenT1.fmu")
    base = scenarios.load_scenario("torsen-bias-study")
    for left, right in ((-5.0, -400.0), (-400.0, -5.0), (-60.0, -50.0)):
        code, out, err = run(capsys, "operating-point", "torsen", "--case-torque", "500",
                             "--left", left, "--right", right, "--set", "eta_GW=0.1",
                             "--set", "J_L=1.2", "--set", "J_R=60", "--set",
                             "frictionParameterization=Efficiencies", "--set", "eta_WG=0.75",
                             "--fmu-dir", native_fmu_dir)
        assert code == 0, err
        s = base.replace(inputs={"tau_case": 500.0, "tau_left": left, "tau_right": right},
                         parameters={**base.parameters, "eta_GW": 0.1}, stop_time=0.1)
        d = scenarios.simulate(model, s).data
        stays = bool(np.all(d["locked"][1:]))
        assert ("stays locked" in out) == stays, (left, right, out)
        if not stays:
            faster = "left" if d["w_L"][-1] > d["w_R"][-1] else "right"
            assert f"the {faster} axle spins up" in out


def test_notebook_example_executes(native_fmu_dir, tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat", reason="pip install -r requirements.txt")
    nbclient = pytest.importorskip("nbclient", reason="pip install -r requirements.txt")
    notebook = REPO / "examples" / "torsen-study.ipynb"
    nb = nbformat.read(notebook, as_version=4)
    monkeypatch.setenv("WORMGEAR_FMU_DIR", str(native_fmu_dir))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert "largest difference FMU - closed form while slipping" in text
    assert "self-locking: True" in text
    assert not any(o.output_type == "error" for c in nb.cells if c.cell_type == "code"
                   for o in c.outputs)
