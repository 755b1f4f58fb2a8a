"""`wormgear linearize` and wormgear.linearize: A, B, C, D with names and units, against
closed forms and the FMU's own derivatives; eigenvalues, frequency response, the files it
writes, and bad input answered with what to do."""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from wormgear import cli, oracle
from wormgear.linearize import ModelExchangePoint, linearize

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def run(capsys, *argv) -> tuple[int, str, str]:
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def read_matrix(path: Path):
    """(row names, column names, column units, values) of a written matrix CSV."""
    rows = list(csv.reader(path.open()))
    assert rows[0][:2] == ["row", "unit"] and rows[1][0] == "unit"
    return ([r[0] for r in rows[2:]], rows[0][2:], rows[1][2:],
            np.array([[float(v) for v in r[2:]] for r in rows[2:]]).reshape(len(rows) - 2, -1))


def worm_drive(native_fmu_dir) -> str:
    return str(native_fmu_dir / "WormDrive.fmu")


def test_worm_drive_matrices_match_closed_form_and_derivatives(native_fmu_dir):
    """With the worm driving far above p_th: B[w_S, tau_worm] = eta*R/(J_S + eta*R^2*J_P);
    A*dx + B*du predicts the change of the FMU's derivatives to first order."""
    eta, R, J_S, J_P, mu = 0.8, 25.0, 0.5, 0.001, 0.05
    params = {"eta_WG": eta, "J_S": J_S, "J_P": J_P, "mu_SC": mu}
    states, inputs = {"w_S": 2.0}, {"tau_worm": 2.0, "tau_sun": -10.0}
    lin = linearize(worm_drive(native_fmu_dir), params, states, inputs)
    s, u = lin.states.index("w_S"), lin.inputs.index("tau_worm")
    assert lin.B[s, u] == pytest.approx(eta * R / (J_S + eta * R * R * J_P), rel=1e-12)
    # the sun-carrier viscous term alone decays the speed: the eigenvalue -mu/(J_S + eta*R^2*J_P)
    assert lin.A[s, s] == pytest.approx(-mu / (J_S + eta * R * R * J_P), rel=1e-12)
    assert lin.time_constant(lin.A[s, s]) == pytest.approx((J_S + eta * R * R * J_P) / mu)
    dx = np.zeros(len(lin.states))
    dx[s] = 1e-4
    du = np.zeros(len(lin.inputs))
    du[u] = 1e-4
    with ModelExchangePoint(worm_drive(native_fmu_dir), params,
                            {"w_S": 2.0 + 1e-4}, {"tau_worm": 2.0 + 1e-4, "tau_sun": -10.0}) as p:
        moved = p.derivatives()
    # to first order: the rest is of the order of the step squared
    np.testing.assert_allclose(moved - lin.dx0, lin.A @ dx + lin.B @ du, rtol=1e-3, atol=1e-7)
    assert lin.unit_of("tau_worm") == "N.m" and lin._row_unit("der(w_S)") == "rad/s2"


def test_frequency_response_of_one_speed_state(native_fmu_dir):
    """tau_worm -> w_S of the worm drive (w_S alone): b/(j*omega - a)."""
    params = {"mu_SC": 0.05}
    lin = linearize(worm_drive(native_fmu_dir), params, {"w_S": 2.0},
                    {"tau_worm": 2.0, "tau_sun": -10.0}, state_names=["w_S"])
    a, b = lin.A[0, 0], lin.B[0, lin.inputs.index("tau_worm")]
    omega = np.array([0.01, 0.1, 1.0, 10.0])
    np.testing.assert_allclose(lin.frequency_response("tau_worm", "w_S", omega),
                               b / (1j * omega - a), rtol=1e-12)
    # an output: w_P = R*w_S
    np.testing.assert_allclose(lin.frequency_response("tau_worm", "w_P", omega),
                               25.0 * b / (1j * omega - a), rtol=1e-12)


def test_cli_writes_named_matrices_mat_and_bode(capsys, tmp_path, native_fmu_dir):
    code, out, err = run(capsys, "linearize", "WormDrive", "--fmu-dir", native_fmu_dir,
                         "--state", "w_S=2", "--set", "tau_worm=2", "--set", "tau_sun=-10",
                         "--set", "mu_SC=0.05", "--states", "phi_S,w_S", "--outputs", "w_P,a_S",
                         "--out", tmp_path, "--mat", "--bode", "tau_worm,w_S")
    assert code == 0, err
    assert "eigenvalues of A" in out and "integrator" in out and " s" in out
    rows, cols, units, A = read_matrix(tmp_path / "WormDrive_linear_A.csv")
    assert rows == ["der(phi_S)", "der(w_S)"] and cols == ["phi_S", "w_S"]
    assert units == ["rad", "rad/s"]
    assert A[0].tolist() == [0.0, 1.0] and A[1, 1] < 0.0
    rows, cols, units, D = read_matrix(tmp_path / "WormDrive_linear_D.csv")
    assert rows == ["w_P", "a_S"] and cols == ["tau_worm", "tau_sun", "Q_flow"]
    assert D[0].tolist() == [0.0, 0.0, 0.0] and D[1, 0] > 0.0
    scipy_io = pytest.importorskip("scipy.io")
    mat = scipy_io.loadmat(str(tmp_path / "WormDrive_linear.mat"))
    np.testing.assert_array_equal(mat["A"], A)
    assert [n.strip() for n in mat["stateName"]] == ["phi_S", "w_S"]
    assert mat["x0"][1, 0] == 2.0 and mat["u0"][0, 0] == 2.0
    png = (tmp_path / "WormDrive_bode.png").read_bytes()
    assert png[:8] == PNG_MAGIC and len(png) > 20_000


def test_cli_scenario_at_a_time(capsys, tmp_path, native_fmu_dir):
    """The split-traction Torsen slipping at t = 1 s: the slip mode's eigenvalue is
    negative (viscous-free, but its torques fall as the slip grows through the smooth law),
    and the operating point is the scenario's state there."""
    code, out, err = run(capsys, "linearize", "torsen-split-traction", "--time", "1",
                         "--fmu-dir", native_fmu_dir, "--states", "w_C,w_d", "--out", tmp_path)
    assert code == 0, err
    assert "at t = 1 s (scenario torsen-split-traction)" in out
    rows, cols, _, A = read_matrix(tmp_path / "torsen-split-traction_linear_A.csv")
    assert cols == ["w_C", "w_d"] and rows == ["der(w_C)", "der(w_d)"]
    assert A[0, 0] == 0.0 and A[1, 0] == 0.0     # the case speed feeds no torque back
    w_d = float(next(ln for ln in out.splitlines() if ln.strip().startswith("w_d =")).split()[2])
    assert w_d > 0.0


@pytest.mark.parametrize("argv, message", [
    (["WormDrive", "--state", "omega=1"], "states are phi_S, w_S"),
    (["WormDrive", "--set", "tau_wrm=1"], "did you mean 'tau_worm'"),
    (["WormDrive", "--bode", "tau_worm"], "give INPUT,OUTPUT"),
    (["WormDrive", "--time", "1"], "--time belongs to a scenario"),
    (["WormDrive", "--states", "w_X"], "no state 'w_X'"),
    (["worm-drive-startup", "--state", "w_S=1"], "come from its run"),
    (["worm-drive-startup", "--time", "5"], "outside the scenario"),
    (["WormDrive", "--set", "J_S=-1"], "J_S = -1 is out of range"),
    (["WormDrive", "--steady", "w_X"], "no state 'w_X'"),
    (["WormDrive", "--set", "tau_worm=1", "--steady", "w_S"], "no steady state of w_S"),
])
def test_cli_bad_input_says_what_to_do(capsys, tmp_path, native_fmu_dir, argv, message):
    code, out, err = run(capsys, "linearize", *argv, "--fmu-dir", native_fmu_dir, "--out", tmp_path)
    assert code == 2 and message in err and "Traceback" not in err, err


def test_steady_state_is_the_self_locking_creep(native_fmu_dir):
    """--steady w_S finds the creep of a self-locking drive under a sun torque,
    |w_S| = |p*|/|tau_0| with f(p*) = 0, and linearizes there: the creep is stable."""
    params = {"eta_WG": 0.7, "eta_GW": -0.5, "p_th": 1.0}
    lin = linearize(worm_drive(native_fmu_dir), params, {"w_S": 1e-3}, {"tau_sun": 100.0},
                    steady=["w_S"])
    s = lin.states.index("w_S")
    q = oracle.GearParameters(eta_WG=0.7, eta_GW=-0.5, p_th=1.0)
    assert abs(lin.x0[s]) == pytest.approx(oracle.creep_speed(q, 100.0), rel=1e-10)
    assert abs(lin.dx0[s]) < 1e-9
    assert lin.A[s, s] < 0.0 and "steady w_S" in lin.report()


def test_fmu_without_directional_derivatives_is_differenced(native_fmu_dir, tmp_path):
    """Another tool's FMU may provide no directional derivatives: central differences,
    said in the report, agree with the exact matrices to 1e-6."""
    import zipfile
    unzipped = tmp_path / "plain"
    with zipfile.ZipFile(worm_drive(native_fmu_dir)) as z:
        z.extractall(unzipped)
    xml = unzipped / "modelDescription.xml"
    xml.write_text(xml.read_text().replace('providesDirectionalDerivative="true"',
                                           'providesDirectionalDerivative="false"'))
    point = ({"mu_SC": 0.05}, {"w_S": 2.0}, {"tau_worm": 2.0, "tau_sun": -10.0})
    exact = linearize(worm_drive(native_fmu_dir), *point)
    differenced = linearize(unzipped, *point)
    assert exact.method == "exact" and differenced.method == "central differences"
    assert "central differences" in differenced.report()
    for a, b in [(exact.A, differenced.A), (exact.B, differenced.B), (exact.C, differenced.C),
                 (exact.D, differenced.D)]:
        assert np.max(np.abs(a - b)) <= 1e-6 * max(np.max(np.abs(a)), 1.0)


def test_steady_slip_of_a_scenario(native_fmu_dir):
    """The split-traction Torsen with sun-carrier damping: from its state at 1 s, the slip
    that the damping holds steady (der(w_d) = 0), a decaying mode around it."""
    from wormgear import scenarios
    from wormgear.linearize import linearize_scenario
    scenario = scenarios.load_scenario("torsen-split-traction")
    model = scenarios.FmuModel.open(native_fmu_dir / "TorsenT1.fmu")
    lin = linearize_scenario(model, scenario, 1.0, {"mu_SC": 0.5}, steady=["w_d"])
    d = lin.states.index("w_d")
    assert lin.x0[d] > 0.0 and abs(lin.dx0[d]) < 1e-8 * abs(lin.A[d, d] * lin.x0[d])
    assert lin.A[d, d] < 0.0


def test_report_of_an_oscillating_mode():
    """A complex pair is reported with its time constant, natural frequency and damping."""
    from wormgear.linearize import Linearization
    w, zeta = 3.0, 0.2
    A = np.array([[0.0, 1.0], [-w * w, -2.0 * zeta * w]])
    lin = Linearization("Oscillator", ["x", "v"], ["u"], ["x_out"], {"x": "rad", "v": "rad/s"},
                        np.zeros(2), np.zeros(1), np.zeros(1), np.zeros(2), A,
                        np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1)))
    text = lin.report()
    assert "3 rad/s, damping 0.2" in text
    assert f"{1.0 / (zeta * w):.6g} s" in text
    # the static gain of x over u: 1/w^2
    assert lin.frequency_response("u", "x_out", [0.0])[0] == pytest.approx(1.0 / (w * w))


def test_help_has_examples_that_parse(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["linearize", "--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    examples = [ln.split("  #")[0].strip() for ln in text.splitlines()
                if ln.strip().startswith("wormgear linearize") and not ln.rstrip().endswith("\\")]
    assert len(examples) >= 4
    import shlex
    for line in examples:
        args = cli.build_parser().parse_args(shlex.split(line)[1:])
        assert args.command == "linearize", line
    assert "linearize" in cli.MAIN_HELP
