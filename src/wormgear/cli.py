"""wormgear: build the FMUs, run scenarios, draw efficiency and bias maps, run sweeps.

One argparse parser; each command has its own argument groups, help and examples
(`wormgear COMMAND --help`). Bad input ends in one line saying what to do, never in a
traceback (`--debug` shows one for internal errors).
"""
from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import time
from pathlib import Path

from . import fmubuild
from .errors import UserError

PROG = "wormgear"

MAIN_HELP = """\
Sun-planet worm gear (Torsen T-1) FMUs from the command line.

Typical session (an installed package carries its FMUs prebuilt: `build` is for a
checkout, or to rebuild from the package's C sources):

    wormgear build                                   # compile the three FMUs
    wormgear simulate --list                         # the named scenarios
    wormgear simulate torsen-split-traction          # CSV + PNG in out/, summary printed
    wormgear simulate torsen-split-traction --set J_R=30 --set "T_start=60 degC"
    wormgear map all --alpha 20                      # efficiency + bias-ratio heat maps
    wormgear sweep torsen-bias-study                 # the scenario's own parameter grid
    wormgear sweep torsen-bias-study --grid eta_GW=0.3:0.7:5 --jobs 2
    wormgear info TorsenT1                           # variables, units, defaults
    wormgear operating-point worm-drive --load -50   # worm torque to lift / hold a load
    wormgear linearize WormDrive --state w_S=2       # A, B, C, D, eigenvalues (CSV, --mat)
    wormgear plot out/run1.csv out/run2.csv --var w_L,bias_ratio   # overlay runs

Run `wormgear COMMAND --help` for each command's options and more examples.
"""

BUILD_HELP = """\
examples:
  wormgear build                          # native C build of all FMUs into fmu/build/fmus
  wormgear build --model TorsenT1         # only one
  wormgear build --out /tmp/fmus --variant sanitize
  wormgear build --tool openmodelica      # export WormGear.FMU.* with omc (if installed)
"""

SIMULATE_HELP = """\
SCENARIO is a named scenario (see --list) or a .toml/.json file:

    name = "my-run"
    fmu = "WormDrive"                # or TorsenT1, SunPlanetWormGear, or a path to an .fmu
    stop_time = 2.0                  # [s]
    step = 0.005                     # communication step = output interval [s]
    [parameters]
    frictionModel = "ConstantEfficiency"
    eta_WG = 0.8
    lambda = "12 deg"                # values in SI units, or with a display unit
    [inputs]
    tau_worm = { time = [0, 0.1], value = [0, 2.0] }   # linear in between, then held
    tau_sun = -10.0                                    # constant

examples:
  wormgear simulate --list
  wormgear simulate torsen-split-traction
  wormgear simulate worm-drive-startup --set k=0.1 --stop-time 1 --out out/run2
  wormgear simulate my_run.toml --fmu-dir path/to/other/fmus --no-plot
"""

MAP_HELP = """\
Efficiency maps show eta_WG (worm drives the sun) and eta_GW (sun drives the worm) of the
geometric friction model, eta = (cos a -+ k tan l)/(cos a +- k/tan l), over lead angle l x
friction coefficient k at one pressure angle a. The self-locking region (eta_GW <= 0, i.e.
k >= cos(a) tan(l)) is hatched; its edge is the self-locking boundary. The bias map shows
the Torsen T-1 torque bias ratio 1/(eta_WG*eta_GW) in the same plane; it locks where the
gear self-locks.

By default the numbers come from SunPlanetWormGear.fmu (its eta_WG_eff/eta_GW_eff outputs
after initialization, one reset per grid point), so the map shows exactly what a
simulation with those parameters uses, the FMU's own rejections included. --engine oracle
uses the closed form in numpy instead (no FMU needed).

examples:
  wormgear map all                                   # both maps, alpha = 20 deg
  wormgear map efficiency --alpha 14.5 --lambda 1:30:59 --k 0.01:0.15:57
  wormgear map bias --engine oracle --out out/maps
"""

SWEEP_HELP = """\
A sweep runs one scenario many times. Axes:
  --grid NAME=START:STOP:N       N values, ends included (all --grid axes are crossed)
  --grid NAME=A,B,C              listed values (numbers or enumeration items)
  --random NAME=LOW:HIGH[:log]   uniform (or log-uniform) samples, --samples N of them
A trailing unit gives the values in a display unit: --grid "lambda=5:30:6 deg".
Without axes the scenario's own [sweep] table is used. Each run becomes one row of the
results table (parameters, status, metrics: every output at the end, bias ratio while
slipping, temperature rise, ...).

Runs go to local worker processes (--jobs, default: all cores), or to Dask distributed
with --scheduler: "local" starts a LocalCluster of --jobs workers, an address such as
tcp://10.0.0.5:8786 uses your cluster (its workers need WormGear installed).

examples:
  wormgear sweep torsen-bias-study
  wormgear sweep torsen-bias-study --grid eta_GW=0.3:0.7:5 --grid eta_WG=0.7,0.8,0.9
  wormgear sweep worm-drive-startup --random k=0.03:0.12 --samples 40 --seed 1
  wormgear sweep torsen-bias-study --scheduler local --jobs 2 --table out/bias.parquet
  wormgear sweep torsen-bias-study --scheduler tcp://scheduler-host:8786
  wormgear sweep torsen-bias-study --grid eta_GW=0.3:0.7:40 --resume   # after a Ctrl-C

Ctrl-C stops the sweep at once and writes the finished runs (the table's header says it is
partial); the same command with --resume keeps them and runs the others.
"""

OPERATING_POINT_HELP = """\
Closed-form operating points from the FMU's parameters (its defaults, changed with --set,
or a scenario's with --scenario, which also gives the inputs at --time), for sizing a gear
before simulating it. No FMU needed: without one the FMU declarations give the defaults.

worm-drive: the worm torque that lifts a sun load (the worm drives: 1/eta_WG) and the one
  at which the load starts to drive the worm back (eta_GW); between the two the gear holds
  still. A self-locking gear (eta_GW <= 0) holds the load with no worm torque at all.
  With --speed, the same in steady motion with the bearing losses mu_SC, mu_WC.
torsen: whether a Torsen T-1 stays locked (axles turning as one) under a case torque and
  two road loads: the torque split the locked differential needs against the split the
  worm friction carries (its bias ratio 1/(eta_WG*eta_GW)); if not, which axle spins up.

examples:
  wormgear operating-point worm-drive --load -50
  wormgear operating-point worm-drive --load -50 --speed 5 --set frictionParameterization=Efficiencies --set eta_GW=-0.2
  wormgear operating-point torsen --case-torque 500 --left -60 --right -50
  wormgear operating-point torsen --case-torque 800 --left -20 --right -400 --set eta_GW=0.3
  wormgear operating-point torsen --scenario torsen-split-traction --time 0.25
"""

PLOT_HELP = """\
Overlay the result CSVs of several runs (`wormgear simulate` writes them): one panel per
variable, one line per run, labelled with the file name (and the run's overrides).

examples:
  wormgear simulate torsen-bias-study --out out/a
  wormgear simulate torsen-bias-study --set eta_GW=0.3 --out out/b
  wormgear plot out/a/torsen-bias-study.csv out/b/torsen-bias-study.csv --var w_L,w_R,bias_ratio
"""

INFO_HELP = """\
examples:
  wormgear info TorsenT1                  # from the FMU declaration in fmu/models
  wormgear info path/to/TorsenT1.fmu      # from a built FMU's modelDescription.xml
  wormgear info WormDrive --markdown      # the table as in docs/fmu-variables.md
"""


def _add_fmu_dir(group) -> None:
    group.add_argument("--fmu-dir", type=Path, default=None, metavar="DIR",
                       help="folder with the built FMUs (default: $WORMGEAR_FMU_DIR, else "
                            "fmu/build/fmus or the user's cache, else those installed with "
                            "the package)")


def _add_set(group) -> None:
    group.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                       help="override a parameter or set an input constant, e.g. --set k=0.1 "
                            "--set \"lambda=12 deg\" --set frictionModel=NoMeshingLosses "
                            "--set T_table=[273.15,373.15] (repeatable)")


def build_parser() -> argparse.ArgumentParser:
    raw = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(prog=PROG, description=MAIN_HELP, formatter_class=raw)
    parser.add_argument("--version", action="version", version=f"{PROG} {fmubuild.VERSION}")
    parser.add_argument("--debug", action="store_true",
                        help="show the Python traceback of internal errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", title="commands")

    # build
    p = sub.add_parser("build", help="build the FMUs", description="Build the WormGear FMUs "
                       "(FMI 2.0, Model Exchange and Co-Simulation in one file each).",
                       epilog=BUILD_HELP, formatter_class=raw)
    g = p.add_argument_group("build")
    g.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default fmu/build/fmus; fmu/build/openmodelica with "
                        "--tool openmodelica)")
    g.add_argument("--tool", choices=["native", "openmodelica"], default="native",
                   help="native: compile the C sources (default); openmodelica: export the "
                        "Modelica twins with omc")
    g.add_argument("--variant", choices=sorted(fmubuild.VARIANT_FLAGS), default="release",
                   help="compiler flags of the native build (sanitize: ASan + UBSan)")
    g.add_argument("--model", action="append", choices=fmubuild.MODEL_NAMES,
                   help="build only this FMU (repeatable)")
    g.add_argument("--platform", action="append", metavar="NAME",
                   help="binaries for this platform (repeatable; linux64, win64, aarch64-linux; "
                        "default: this machine's and every one whose cross compiler is installed)")
    p.set_defaults(func=cmd_build)

    # simulate
    p = sub.add_parser("simulate", help="run a scenario: CSV, PNG and a summary",
                       description="Run a named scenario or a scenario file through fmpy; "
                       "write CSV and PNG, print a summary.", epilog=SIMULATE_HELP,
                       formatter_class=raw)
    g = p.add_argument_group("scenario")
    g.add_argument("scenario", nargs="?", metavar="SCENARIO",
                   help="named scenario or .toml/.json file")
    g.add_argument("--list", action="store_true", help="list the named scenarios and exit")
    _add_set(g)
    g.add_argument("--stop-time", type=float, metavar="T", help="override the stop time [s]")
    g.add_argument("--step", type=float, metavar="H",
                   help="override the communication step / output interval [s]")
    g.add_argument("--fmi-type", choices=["CoSimulation", "ModelExchange"],
                   help="interface to run (default: the scenario's, usually CoSimulation)")
    g = p.add_argument_group("output")
    g.add_argument("--out", type=Path, default=Path("out"), metavar="DIR",
                   help="output folder for NAME.csv and NAME.png (default: out)")
    g.add_argument("--no-plot", action="store_true", help="write no PNG")
    g.add_argument("--plot", metavar="VAR,...",
                   help="plot these variables (one panel each; A+B: both on one panel) instead "
                        "of the model's layout")
    g.add_argument("--mat", action="store_true",
                   help="also write NAME.mat (MATLAB v4 result file: Dymola, OMEdit, MATLAB)")
    g.add_argument("--inputs", type=Path, metavar="FILE.csv",
                   help="input signals from a CSV file (fmpy style: a 'time' column from t = 0 "
                        "and one column per input, linear between rows; columns of the FMU's "
                        "outputs are skipped, any other column is an error)")
    g.add_argument("--rtol", type=float, metavar="TOL",
                   help="relative tolerance of the integrator, Model Exchange's CVode or the "
                        "FMU's own co-simulation solver (which takes the host's tolerance); "
                        "default: the FMU's DefaultExperiment, 1e-10. The result's header "
                        "records it")
    _add_fmu_dir(g)
    p.set_defaults(func=cmd_simulate)

    # map
    p = sub.add_parser("map", help="efficiency and bias-ratio heat maps",
                       description="Heat maps over lead angle x friction coefficient.",
                       epilog=MAP_HELP, formatter_class=raw)
    g = p.add_argument_group("map")
    g.add_argument("kind", choices=["efficiency", "bias", "all"],
                   help="efficiency: eta_WG and eta_GW; bias: Torsen bias ratio; all: both")
    g.add_argument("--alpha", type=float, default=20.0, metavar="DEG",
                   help="normal pressure angle [deg] (default 20)")
    g.add_argument("--lambda", dest="lam", default="1:45:89", metavar="START:STOP:N",
                   help="lead angles [deg] (default 1:45:89)")
    g.add_argument("--k", default="0.01:0.20:77", metavar="START:STOP:N",
                   help="friction coefficients (default 0.01:0.20:77)")
    g.add_argument("--engine", choices=["fmu", "oracle"], default=None,
                   help="fmu: SunPlanetWormGear.fmu computes the efficiencies (default where "
                        "it is built); oracle: the numpy closed form (default without the FMU)")
    g.add_argument("--bias-max", type=float, default=20.0, metavar="TBR",
                   help="upper end of the bias-ratio colour scale (default 20)")
    g = p.add_argument_group("output")
    g.add_argument("--out", type=Path, default=Path("out"), metavar="DIR",
                   help="output folder (default: out)")
    _add_fmu_dir(g)
    p.set_defaults(func=cmd_map)

    # sweep
    p = sub.add_parser("sweep", help="run a scenario over a parameter grid or random samples",
                       description="Run a scenario many times, in parallel; write a results "
                       "table and a plot.", epilog=SWEEP_HELP, formatter_class=raw)
    g = p.add_argument_group("design")
    g.add_argument("scenario", metavar="SCENARIO", help="named scenario or .toml/.json file")
    g.add_argument("--grid", action="append", default=[], metavar="NAME=VALUES",
                   help="grid axis (repeatable; axes are crossed)")
    g.add_argument("--random", action="append", default=[], metavar="NAME=LOW:HIGH",
                   help="random axis (repeatable)")
    g.add_argument("--samples", type=int, default=None, metavar="N",
                   help="number of random samples (default 20, or the scenario's)")
    g.add_argument("--seed", type=int, default=None, help="random seed (reproducible samples)")
    _add_set(g)
    g.add_argument("--stop-time", type=float, metavar="T", help="override the stop time [s]")
    g.add_argument("--inputs", type=Path, metavar="FILE.csv",
                   help="input signals from a CSV file for every run (as in simulate)")
    g = p.add_argument_group("execution")
    g.add_argument("--jobs", "-j", type=int, default=None, metavar="N",
                   help="parallel runs (default: number of cores; 1: in this process)")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on Dask distributed: 'local' for a LocalCluster, or a scheduler "
                        "address such as tcp://host:8786")
    g.add_argument("--connect-timeout", type=float, default=10.0, metavar="SECONDS",
                   help="how long to try reaching a --scheduler address (default 10)")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    g.add_argument("--resume", action="store_true",
                   help="keep the runs already in the results table (e.g. of an interrupted "
                        "sweep) and run only the others")
    g = p.add_argument_group("output")
    g.add_argument("--out", type=Path, default=Path("out"), metavar="DIR",
                   help="output folder (default: out)")
    g.add_argument("--table", type=Path, default=None, metavar="FILE",
                   help="results table, .csv or .parquet (default: OUT/NAME_sweep.csv)")
    g.add_argument("--metric", default=None,
                   help="metric to plot and summarise (default: bias_ratio_mean for "
                        "TorsenT1, w_S_end for WormDrive, P_loss_end otherwise)")
    g.add_argument("--no-plot", action="store_true", help="write no PNG")
    _add_fmu_dir(g)
    p.set_defaults(func=cmd_sweep)

    # info
    p = sub.add_parser("info", help="list an FMU's variables (name, causality, unit, default)",
                       description="Variables of a WormGear FMU.", epilog=INFO_HELP,
                       formatter_class=raw)
    g = p.add_argument_group("info")
    g.add_argument("model", metavar="MODEL", help=f"{', '.join(fmubuild.MODEL_NAMES)} or an .fmu file")
    g.add_argument("--markdown", action="store_true", help="print a Markdown table")
    g.add_argument("--fmu-dir", type=Path, default=None, metavar="DIR",
                   help="read MODEL's variables from the FMU in that folder (default: the "
                        "FMU's declaration, which every build of this version shares)")
    p.set_defaults(func=cmd_info)

    # operating-point
    p = sub.add_parser("operating-point", help="worm torque to lift or hold a load; does a "
                       "Torsen lock?", description="Operating points in closed form.",
                       epilog=OPERATING_POINT_HELP, formatter_class=raw)
    p.add_argument("case", choices=("worm-drive", "torsen"), metavar="CASE",
                   help="worm-drive or torsen")
    g = p.add_argument_group("worm-drive")
    g.add_argument("--load", type=float, metavar="N.m",
                   help="torque on the sun shaft (a braking load is negative)")
    g.add_argument("--speed", type=float, default=0.0, metavar="RAD/S",
                   help="sun speed of the steady motion (default 0: at rest)")
    g = p.add_argument_group("torsen")
    g.add_argument("--case-torque", type=float, metavar="N.m", help="torque driving the case")
    g.add_argument("--left", type=float, metavar="N.m", help="road load on the left axle (< 0 brakes)")
    g.add_argument("--right", type=float, metavar="N.m", help="road load on the right axle")
    g = p.add_argument_group("parameters")
    g.add_argument("--scenario", metavar="NAME|FILE",
                   help="take the parameters of this scenario (inertias included) and its inputs "
                        "at --time; the options above override them")
    g.add_argument("--time", type=float, metavar="T",
                   help="the instant of the scenario's inputs [s] (default: its stop time)")
    g.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="change a parameter of the FMU (repeatable), e.g. --set eta_GW=0.3")
    _add_fmu_dir(g)
    p.set_defaults(func=cmd_operating_point)

    # plot
    p = sub.add_parser("plot", help="overlay the result CSVs of several runs",
                       description="Overlay runs.", epilog=PLOT_HELP, formatter_class=raw)
    p.add_argument("csv", nargs="+", type=Path, metavar="RUN.csv", help="result CSVs")
    p.add_argument("--var", required=True, metavar="VAR,...", help="variables to plot")
    p.add_argument("--out", type=Path, default=Path("out") / "overlay.png", metavar="FILE.png",
                   help="the PNG to write (default: out/overlay.png)")
    p.set_defaults(func=cmd_plot)
    from . import fit_cli, linearize_cli
    linearize_cli.add_command(sub, _add_fmu_dir, _add_set)
    fit_cli.add_command(sub, _add_fmu_dir, _fmu_dir, _writable_dir)
    return parser


# --------------------------------------------------------------------------- helpers

def _fmu_dir(args) -> Path | None:
    """The folder asked for, if any (None: scenarios.resolve_fmu searches the build folder,
    then the FMUs the wheel carries)."""
    if args.fmu_dir is not None:
        return args.fmu_dir
    env = os.environ.get("WORMGEAR_FMU_DIR")
    return Path(env) if env else None


def _writable_dir(path: Path, option: str = "--out") -> Path:
    """Create the output folder now (with its parents) and prove it takes a file, so that a
    run never ends in an unwritable folder after the work is done."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UserError(f"{option} {path}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".wormgear-write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise UserError(f"{option} {path}: cannot write there ({e.strerror or e})") from None
    return path


def _writable_file(path: Path, option: str, suffixes: tuple) -> Path:
    path = Path(path)
    if path.suffix.lower() not in suffixes:
        raise UserError(f"{option} {path}: the table is written as "
                        + " or ".join(suffixes) + "; give a file name ending in one of them")
    if path.is_dir():
        raise UserError(f"{option} {path}: is a folder; give a file name")
    _writable_dir(path.parent if str(path.parent) else Path("."), option)
    return path


def _warn(message: str) -> None:
    print(f"{PROG}: warning: {message}", file=sys.stderr)


def _warn_not_in_effect(model, start_values: dict, named) -> None:
    """Say which of the parameters the user gave have no effect in this run, and why."""
    from . import scenarios
    idle = scenarios.parameters_not_in_effect(model, start_values)
    for name in sorted({scenarios.base_name(n) for n in named}):
        if name in idle:
            _warn(f"{name} is not in effect in this run: {idle[name]}")


def _warn_units(model, values: dict) -> None:
    from . import input_checks
    for message in input_checks.unit_warnings(model, values):
        _warn(message)


def _with_inputs_file(model, s, overrides: dict, path: Path):
    """The scenario with the input tables of an --inputs file over its own; the inputs the
    file leaves out are named (an error for one nothing else gives a value)."""
    from . import input_checks, scenarios
    file_inputs = scenarios.inputs_from_csv(model, path)
    params, set_inputs = scenarios.split_overrides(model, overrides)
    start = model.start_values({**s.parameters, **params})
    for message in input_checks.inputs_left_out(model, file_inputs, s.inputs, set_inputs, start, path):
        _warn(message)
    return s.replace(inputs={**s.inputs, **file_inputs})


@contextlib.contextmanager
def _output_dir(path: Path, option: str = "--out"):
    """The output folder, made writable before the work starts (_writable_dir); if the work
    fails, the folders made for it are removed again as long as they are empty."""
    path = Path(path)
    made = [p for p in [path, *path.parents] if not p.exists()]
    out = _writable_dir(path, option)
    try:
        yield out
    except BaseException:
        for folder in made:   # deepest first
            try:
                folder.rmdir()
            except OSError:
                break
        raise


def _replaced(path: Path) -> str:
    return " (replaced the previous one)" if path.exists() else ""


def _overrides(pairs: list[str]) -> dict:
    import json
    out = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name or not value:
            raise UserError(f"--set {pair!r}: write NAME=VALUE, e.g. --set k=0.1")
        if value.startswith("["):
            try:
                out[name] = json.loads(value)
            except json.JSONDecodeError:
                # items with units, e.g. [0 degC, 50 degC, 100 degC]: checked by the FMU model
                if not value.endswith("]"):
                    raise UserError(f"--set {pair!r}: a list is written [v1,v2,...]") from None
                items = [x.strip().strip("'\"") for x in value[1:-1].split(",")]
                if not all(items):
                    raise UserError(f"--set {pair!r}: a list is written [v1,v2,...]") from None
                out[name] = [float(x) if _is_number(x) else x for x in items]
            continue
        try:
            out[name] = float(value) if any(c in value for c in ".eE") or not value.lstrip("+-").isdigit() else int(value)
        except ValueError:
            out[name] = value  # enumeration item or 'value unit', checked against the FMU
    return out


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def _scenario(args):
    from . import scenarios
    s = scenarios.load_scenario(args.scenario)
    changes = {}
    if getattr(args, "stop_time", None) is not None:
        changes["stop_time"] = args.stop_time
    if getattr(args, "step", None) is not None:
        changes["step"] = args.step
    if getattr(args, "fmi_type", None):
        changes["fmi_type"] = args.fmi_type
    if changes:
        d = {k: getattr(s, k) for k in ("name", "fmu", "stop_time", "step", "description",
                                         "parameters", "inputs", "outputs", "fmi_type", "sweep")}
        d.update(changes)
        d = {k: v for k, v in d.items() if v is not None}
        s = scenarios.Scenario.from_dict(d, source=s.source)
    return s


def _calculation_model(name: str, args):
    """The model a closed-form command reads its parameters from: the FMU where one is built
    (or --fmu-dir names one), else the FMU's declaration (nothing to build for a formula)."""
    from . import scenarios
    folder = _fmu_dir(args)
    folders = [folder] if folder is not None else [fmubuild.DEFAULT_OUT, fmubuild.PACKAGED_FMUS]
    if args.fmu_dir is not None or any((f / f"{name}.fmu").exists() for f in folders):
        return scenarios.FmuModel.open(scenarios.resolve_fmu(name, folder))
    return scenarios.FmuModel.from_declaration(name)


def _scenario_point(args, model) -> tuple[dict, str]:
    """--scenario and --time: ({name, parameters, inputs at the time}, ' at t = T s of NAME')."""
    from . import scenarios
    if args.scenario is None:
        if args.time is not None:
            raise UserError("--time picks an instant of a scenario's inputs: give --scenario NAME")
        return {"name": None, "parameters": {}, "inputs": {}}, ""
    s = scenarios.load_scenario(args.scenario)
    if Path(s.fmu).stem != model.name:
        raise UserError(f"scenario {s.name} runs {s.fmu}; operating-point {args.case} takes a "
                        f"{model.name} scenario")
    t = s.stop_time if args.time is None else args.time
    if not (0.0 <= t <= s.stop_time):
        raise UserError(f"--time {t:g}: give an instant of the scenario, 0 .. {s.stop_time:g} s")
    inputs = {n: scenarios.input_value(model, n, spec, t) for n, spec in s.inputs.items()}
    return {"name": s.name, "parameters": dict(s.parameters), "inputs": inputs}, \
        f" (the inputs of {s.name} at t = {t:g} s)"


def _say(*lines) -> None:
    print("\n".join(lines), flush=True)


# --------------------------------------------------------------------------- commands

def cmd_build(args) -> int:
    names = tuple(args.model or fmubuild.MODEL_NAMES)
    if args.out is not None:
        _writable_dir(args.out)
    try:
        if args.tool == "openmodelica":
            results = fmubuild.build_with_openmodelica(
                args.out or fmubuild.BUILD_ROOT / "openmodelica", names)
        else:
            from . import staged_build
            staged_build.check_compiler()    # this machine's own, before any cross compiler
            targets = fmubuild.platforms(args.platform) if args.platform else None
            if targets is None and args.variant == "release":
                targets = fmubuild.platforms()
                missing = [p for p in fmubuild.CROSS_PLATFORMS if p not in targets
                           and p.folder != fmubuild.platform_dir()]
                for p in missing:
                    _say(f"note: no {p.folder} binaries ({p.cc()} is not installed)")
            results = staged_build.build(args.out or fmubuild.DEFAULT_OUT, args.variant, names,
                                         targets)
    except (RuntimeError, fmubuild.DeclarationError, FileNotFoundError) as e:
        raise UserError(f"the build failed: {e}") from None
    if args.tool == "native":
        folders = ", ".join(t.folder for t in (targets or [fmubuild.native_platform()]))
        _say(f"binaries: {folders}")
    files = 0
    for r in results:
        _say(f"{r.name:20s} {r.path}  {r.size / 1024:7.1f} kB  {r.seconds:6.2f} s")
        files += 1
        fmi3 = fmubuild.fmi3_dir(r.path.parent) / r.path.name
        if args.tool == "native" and fmi3.exists():
            _say(f"{'':20s} {fmi3}  {fmi3.stat().st_size / 1024:7.1f} kB  (FMI 3.0)")
            files += 1
    versions = "FMI 2.0 and 3.0" if files > len(results) else "FMI 2.0"
    _say(f"built {len(results)} FMU(s), {files} files ({versions}), in "
         f"{sum(r.seconds for r in results):.2f} s")
    return 0


def cmd_simulate(args) -> int:
    from . import plotting, scenarios
    if args.list:
        for s in scenarios.list_scenarios():
            text = " ".join(s.description.split())
            first = text.split(". ")[0].rstrip(".")
            _say(f"{s.name:26s} {s.fmu:18s} {first[:100] + ('...' if len(first) > 100 else '')}")
        return 0
    if not args.scenario:
        raise UserError("name a scenario (see `wormgear simulate --list`) or give a .toml file")
    s = _scenario(args)
    model = scenarios.FmuModel.open(scenarios.resolve_fmu(s.fmu, _fmu_dir(args)))
    overrides = _overrides(args.set)
    changed = {"overrides": ", ".join(args.set)} if args.set else {}
    if args.inputs is not None:
        s = _with_inputs_file(model, s, overrides, args.inputs)
        changed["inputs"] = str(args.inputs)
    if args.rtol is not None:
        if not (0 < args.rtol < 1):
            raise UserError(f"--rtol {args.rtol:g}: give a relative tolerance in (0, 1), e.g. 1e-8")
        s = s.replace(rtol=args.rtol)
    start_values = scenarios.prepare(model, s, overrides)[0]
    _warn_units(model, {**s.parameters, **overrides})
    _warn_not_in_effect(model, start_values, list(s.parameters) + list(overrides))
    with _output_dir(args.out) as out:
        t0 = time.perf_counter()
        result = scenarios.simulate(model, s, overrides)
        seconds = time.perf_counter() - t0
    stem = s.name.replace(" ", "_")
    csv = out / f"{stem}.csv"
    note = _replaced(csv)
    scenarios.write_csv(result, csv, changed)
    written = [f"{csv}{note}"]
    if args.mat:
        mat = out / f"{stem}.mat"
        scenarios.write_mat(result, mat)
        written.append(str(mat))
    if not args.no_plot:
        png = out / f"{stem}.png"
        names = [n.strip() for n in args.plot.split(",") if n.strip()] if args.plot else None
        written.append(str(plotting.plot_result(result, png, variables=names)))
    lines = scenarios.summary_lines(result, overrides=args.set)
    _say(*lines, f"  ran in {seconds:.2f} s; wrote {' and '.join(written)}")
    return 0


def cmd_map(args) -> int:
    from . import maps, plotting
    lam = maps.parse_range(args.lam, "--lambda")
    k = maps.parse_range(args.k, "--k")
    maps.check_axes(args.alpha, lam, k)
    if not (args.bias_max > 1.0 and math.isfinite(args.bias_max)):
        raise UserError(f"--bias-max {args.bias_max:g}: the bias ratio is at least 1; give an "
                        "upper end of the colour scale above 1, e.g. 20")
    from . import scenarios
    engine, path = args.engine, None
    if engine != "oracle":
        try:
            path = scenarios.resolve_fmu("SunPlanetWormGear", _fmu_dir(args))
            engine = "fmu"
        except UserError:
            if engine == "fmu" or args.fmu_dir is not None:   # asked for an FMU: say so
                raise
            engine = "oracle"     # no FMU found: the oracle computes the same map
    args.out = _writable_dir(args.out)
    t0 = time.perf_counter()
    m = maps.fmu_map(path, args.alpha, lam, k) if engine == "fmu" else maps.oracle_map(args.alpha, lam, k)
    seconds = time.perf_counter() - t0
    tag = f"alpha{args.alpha:g}".replace(".", "p")
    written = [m.write_csv(args.out / f"map_{tag}.csv")]
    if args.kind in ("efficiency", "all"):
        written.append(plotting.plot_efficiency_map(m, args.out / f"efficiency_map_{tag}.png"))
    if args.kind in ("bias", "all"):
        written.append(plotting.plot_bias_map(m, args.out / f"bias_map_{tag}.png", args.bias_max))
    n = m.eta_WG.size
    lines = [f"map over lead angle {lam[0]:g}..{lam[-1]:g} deg ({lam.size}) x friction coefficient "
             f"{k[0]:g}..{k[-1]:g} ({k.size}), alpha = {args.alpha:g} deg",
             f"  {n} points computed by {m.engine_label} in {seconds:.2f} s"
             + ("" if args.engine or engine == "fmu" else
                " (SunPlanetWormGear.fmu is not built: `wormgear build` makes it; the closed "
                "form needs none)"),
             f"  self-locking (eta_GW <= 0): {int(m.self_locking.sum())} points "
             f"({100 * m.self_locking.mean():.1f}%); boundary k = cos(alpha)*tan(lambda):"]
    picks = sorted({float(x) for x in lam[[0, lam.size // 4, lam.size // 2, -1]]})
    lines.append("    " + "   ".join(f"lambda {x:g} deg: k {math.cos(math.radians(args.alpha)) * math.tan(math.radians(x)):.4f}"
                                     for x in picks))
    if (~m.worm_drives).any():
        lines.append(f"  worm cannot drive (eta_WG <= 0, the FMU refuses): {int((~m.worm_drives).sum())} points"
                     + (f"; e.g. \"{m.rejections[0]}\"" if m.rejections else ""))
    free = m.worm_drives & ~m.self_locking
    if free.any():
        br = m.bias_ratio[free]
        lines.append(f"  bias ratio where the differential works: {br.min():.3f} .. {br.max():.4g} "
                     "(it grows without bound towards the self-locking boundary)")
    lines.append("  wrote " + ", ".join(str(w) for w in written))
    _say(*lines)
    return 0


DEFAULT_METRIC = {"TorsenT1": "bias_ratio_mean", "WormDrive": "w_S_end"}


def cmd_sweep(args) -> int:
    from . import plotting, scenarios, sweep
    s = _scenario(args)
    base = _overrides(args.set)
    if args.grid and args.random:
        raise UserError("use either --grid or --random axes, not both")
    if args.grid:
        design = sweep.grid_design([sweep.parse_axis(a) for a in args.grid])
    elif args.random:
        if args.samples is not None and args.samples < 1:
            raise UserError(f"--samples {args.samples}: give at least 1 sample")
        design = sweep.random_design([sweep.parse_axis(a, random=True) for a in args.random],
                                     args.samples or 20, args.seed)
    elif s.sweep:
        design = sweep.design_from_scenario(s.sweep, args.samples, args.seed)
    else:
        raise UserError(f"scenario '{s.name}' has no [sweep] table: give axes, e.g. "
                        "--grid k=0.04:0.12:5 or --random eta_WG=0.6:0.9 --samples 20")
    if args.jobs is not None and args.jobs < 1:
        raise UserError("--jobs must be at least 1")
    out = _writable_dir(args.out)
    table_path = _writable_file(args.table or out / f"{s.name.replace(' ', '_')}_sweep.csv",
                                "--table", (".csv", ".parquet"))
    if table_path.suffix.lower() == ".parquet":
        sweep.check_parquet()  # before the runs, not after
    fmu = scenarios.resolve_fmu(s.fmu, _fmu_dir(args))
    model = scenarios.FmuModel.open(fmu)
    if args.inputs is not None:
        s = _with_inputs_file(model, s, base, args.inputs)
    if base:  # --set may also name inputs: move those to the scenario's inputs
        params, inputs = scenarios.split_overrides(model, base)
        s = s.replace(parameters={**s.parameters, **params}, inputs={**s.inputs, **inputs})
    first = {**s.parameters, **design.overrides(design.cases[0])} if design.cases else s.parameters
    first_params = scenarios.split_overrides(model, first)[0]
    _warn_units(model, {**s.parameters, **{a.name: a.values[0] if a.values else a.low
                                          for a in design.axes if a.unit is None}})
    _warn_not_in_effect(model, model.start_values(first_params),
                        list(design.columns) + list(s.parameters))
    done = _resumed_rows(table_path, design) if args.resume else []
    note = "" if args.resume else _replaced(table_path)
    metadata = {"scenario": s.name, "fmu": f"{model.name}.fmu ({s.fmi_type})",
                "stop_time": f"{s.stop_time:g} s", "step": f"{s.step:g} s",
                "design": f"{design.kind}: " + "; ".join(args.grid or args.random)
                          if args.grid or args.random else f"{design.kind}: the scenario's [sweep]",
                **({"seed": str(args.seed)} if args.seed is not None else {}),
                **({"overrides": ", ".join(args.set)} if args.set else {}),
                **({"inputs": str(args.inputs)} if args.inputs is not None else {})}
    t0 = time.perf_counter()
    try:
        rows = sweep.run_sweep(s, fmu, design, jobs=args.jobs, scheduler=args.scheduler,
                               progress=not args.no_progress, connect_timeout=args.connect_timeout,
                               done=done)
    except sweep.SweepInterrupted as stop:
        metadata["partial"] = (f"interrupted: {len(stop.rows)} of {stop.total} runs; add --resume "
                               "to the same command to run the others")
        if stop.rows:
            sweep.write_table(stop.rows, table_path, metadata, _sweep_units(model, stop.rows))
        print(f"{PROG} sweep: interrupted; " + (
              f"wrote the {len(stop.rows)} finished of {stop.total} runs to {table_path}{note}: "
              "rerun the same command with --resume to run the others" if stop.rows else
              "no run had finished"), file=sys.stderr)
        return 130
    seconds = time.perf_counter() - t0
    stem = s.name.replace(" ", "_") + "_sweep"
    args.out = out
    table = sweep.write_table(rows, table_path, metadata, _sweep_units(model, rows))
    ok = [r for r in rows if r["status"] == "ok"]
    metric = args.metric or DEFAULT_METRIC.get(model.name, "P_loss_end")
    if ok and metric not in ok[0]:
        raise UserError(f"--metric {metric}: not a column of the results; choose one of "
                        + ", ".join(k for k in ok[0] if k not in design.columns + ["run", "status", "seconds"]))
    where = (f"Dask scheduler {args.scheduler}" if args.scheduler else
             f"{args.jobs or os.cpu_count()} local process(es)")
    lines = [f"sweep of {s.name} ({model.name}.fmu): {len(rows)} runs ({design.kind}: "
             f"{', '.join(design.columns)}) on {where} in {seconds:.2f} s"
             + (f" ({len(done)} of them already in the table, kept)" if done else ""),
             f"  {len(ok)} ok, {len(rows) - len(ok)} failed"]
    for r in [r for r in rows if r["status"] != "ok"][:3]:
        lines.append(f"    run {r['run']}: {r['status'][:200]}")
    if ok:
        values = [(r[metric], r) for r in ok if isinstance(r[metric], float) and math.isfinite(r[metric])]
        if values:
            lo, hi = min(values, key=lambda v: v[0]), max(values, key=lambda v: v[0])
            fmt = lambda r: ", ".join(f"{c}={r[c]:.4g}" if isinstance(r[c], float) else f"{c}={r[c]}"
                                      for c in design.columns)
            lines.append(f"  {metric}: min {lo[0]:.5g} ({fmt(lo[1])}), max {hi[0]:.5g} ({fmt(hi[1])})")
    written = [f"{table}{note}"]
    if ok and not args.no_plot:
        numeric = [c for c in design.columns if all(isinstance(r[c], float) for r in ok)]
        if numeric:
            theory = (("bias_ratio_theory_end", "1/(eta_WG*eta_GW), mesh friction alone")
                      if metric.startswith("bias_ratio") and metric != "bias_ratio_theory_end"
                      else None)
            units = {c: scenarios.column_unit(model, c) for c in [metric, *numeric]}
            written.append(str(plotting.plot_sweep(rows, numeric, metric, args.out / f"{stem}.png",
                                                   f"{s.name}: {metric} ({len(rows)} runs)",
                                                   design.kind, units, theory)))
    lines.append("  wrote " + " and ".join(written))
    _say(*lines)
    return 0 if ok else 1


def _sweep_units(model, rows: list[dict]) -> dict:
    from . import scenarios, sweep
    units = {"run": "", "status": "", "seconds": "s"}
    for c in sweep.columns(rows):
        if c not in units:
            unit = c[c.index("[") + 1:-1] if c.endswith("]") and " [" in c else None
            units[c] = unit or scenarios.column_unit(model, c)
    return units


def _resumed_rows(path: Path, design) -> list[dict]:
    """The rows of an earlier results table that --resume keeps: those of this design."""
    from . import sweep
    if not path.is_file():
        raise UserError(f"--resume: there is no results table {path} yet; run the sweep without "
                        "--resume (or give its table with --table)")
    try:
        rows = sweep.read_table(path)
    except (OSError, ValueError) as e:
        raise UserError(f"--resume: cannot read {path} ({e})") from None
    missing = [c for c in design.columns if rows and c not in rows[0]]
    if missing:
        raise UserError(f"--resume: {path} has no column {', '.join(missing)}: it holds another "
                        "sweep; give a new --table, or leave out --resume to replace it")
    keys = {sweep.case_key(design, c) for c in design.cases}
    return [r for r in rows if sweep.case_key(design, r) in keys]


def cmd_operating_point(args) -> int:
    from . import operating_point, scenarios
    name = "WormDrive" if args.case == "worm-drive" else "TorsenT1"
    model = _calculation_model(name, args)
    params, inputs = scenarios.split_overrides(model, _overrides(args.set))
    if inputs:
        raise UserError(f"--set {', '.join(inputs)}: inputs are given by the options of "
                        f"`operating-point {args.case}`")
    given, at = _scenario_point(args, model)
    given["parameters"].update(params)
    start = model.start_values(given["parameters"])
    _warn_units(model, given["parameters"])
    _warn_not_in_effect(model, start, list(params))
    p = scenarios.gear_parameters(model, start)
    value = lambda n: start[n] if n in start else model.default(n)
    scenario_input = lambda n: given["inputs"].get(n)
    if args.case == "worm-drive":
        if args.load is None:
            args.load = scenario_input("tau_sun")
        if args.load is None:
            raise UserError("worm-drive needs --load N.m (the torque on the sun, e.g. -50)")
        r = operating_point.worm_drive(p, args.load, args.speed)
        law = operating_point.worm_drive_law(p, value("J_P"), value("J_S"), args.load)
        at = "at rest" if args.speed == 0 else f"in steady motion at |w_S| = {args.speed:g} rad/s"
        lines = [f"worm drive, sun load {args.load:g} N.m, {at}: eta_WG {r['eta_WG']:.4f}, "
                 f"eta_GW {r['eta_GW']:.4f}, R_WG {r['R_WG']:g}",
                 f"  lift (the worm drives the load):      tau_worm = {r['lift']:.6g} N.m"]
        if r["self_locking"]:
            lines += ["  the gear self-locks (eta_GW <= 0): the load cannot drive the worm; it holds "
                      "with no worm torque,",
                      f"  and lowering it takes tau_worm = {r['lower']:.6g} N.m (the worm drives it down)"]
        else:
            lines += ["  the gear does not self-lock (eta_GW > 0): without a worm torque the load "
                      "drives the worm back;",
                      f"  hold (the load starts to drive the worm back below): "
                      f"tau_worm = {r['lower']:.6g} N.m",
                      (f"  the friction band: worm torques in [{r['hold_range'][0]:.6g}, "
                       f"{r['hold_range'][1]:.6g}] N.m "
                       + ("hold the gear still" if law["limit_law"] else
                          "hold it still under the limit law; the smooth law creeps there"))
                      if args.speed == 0 else "  (lowering at that speed: the worm torque above)"]
        lines.append(f"  WormDrive with J_S = {law['J_S']:g}, J_P = {law['J_P']:g} kg.m2: "
                     f"J_S*g_min + J_P*ratio^2 = {law['margin']:.4g}")
        if law["limit_law"]:
            lines.append("  -> the limit law with modes: a held load stays at exactly zero speed")
        elif law["creep_speed"] is not None:
            lines.append(f"  -> the smooth law: a held load creeps at |w_S| = {law['creep_speed']:.4g} "
                         f"rad/s (proportional to p_th = {p.p_th:g} W)")
        else:
            lines.append("  -> the smooth law")
        _say(*lines)
        return 0
    if value("caseDrive") != 1:
        raise UserError("operating-point torsen takes a torque-driven case (caseDrive = Torque); "
                        "the scenario drives the case by speed")
    for option, n in (("case_torque", "tau_case"), ("left", "tau_left"), ("right", "tau_right")):
        if getattr(args, option) is None:
            setattr(args, option, scenario_input(n))
    missing = [o for o, v in (("--case-torque", args.case_torque), ("--left", args.left),
                              ("--right", args.right)) if v is None]
    if missing:
        raise UserError(f"torsen needs {', '.join(missing)} [N.m] (road loads < 0 brake), or "
                        "--scenario NAME to take them from a scenario")
    r = operating_point.torsen_lock(p, args.case_torque, args.left, args.right,
                                    value("J_C"), value("J_L"), value("J_R"))
    bias = "any split (self-locking)" if math.isinf(r["bias_ratio"]) else f"{r['bias_ratio']:.4g}"
    changed = [n for n in ("J_C", "J_L", "J_R") if n in params]
    source = (f"of the scenario {given['name']}" if given["name"] else
              "" if changed else "the FMU's defaults; --set J_L=... or --scenario NAME for a vehicle's")
    source += (", " if source and changed else "") + (f"{', '.join(changed)} by --set" if changed else "")
    lines = [f"Torsen T-1, case torque {args.case_torque:g} N.m, road loads left {args.left:g}, "
             f"right {args.right:g} N.m{at}: eta_WG {r['eta_WG']:.4f}, eta_GW {r['eta_GW']:.4f}"
             + (f" (at T_start = {value('T_start') - 273.15:.2f} degC)" if value("frictionModel") == 3 else ""),
             f"  inertias J_C {value('J_C'):g}, J_L {value('J_L'):g}, J_R {value('J_R'):g} kg.m2 "
             f"({source})",
             f"  locked, the axles would take left {r['tau_axle_L']:.6g} N.m, right "
             f"{r['tau_axle_R']:.6g} N.m (split {r['split']:.4g}; the worms carry {bias})"]
    if r["locked"]:
        lines.append(f"  stays locked: the axles turn as one (lock reserve {r['reserve']:.4g} N.m "
                     "on the suns)")
    else:
        lines.append(f"  does not stay locked: the {r['faster_axle']} axle spins up (short of "
                     f"{-r['reserve']:.4g} N.m on the suns)")
    _say(*lines)
    return 0


def cmd_plot(args) -> int:
    from . import plotting, scenarios
    names = [n.strip() for n in args.var.split(",") if n.strip()]
    runs = []
    for path in args.csv:
        if not path.is_file():
            raise UserError(f"{path}: no such file (give result CSVs of `wormgear simulate`)")
        try:
            runs.append((path, scenarios.read_csv(path)))
        except (ValueError, IndexError):
            raise UserError(f"{path}: not a result CSV (a header row of names, then numbers)") from None
    for path, data in runs:
        missing = [n for n in names + ["time"] if n not in data]
        if missing:
            raise UserError(f"{path}: no column {', '.join(missing)}; it has "
                            f"{', '.join(k for k in data if k not in ('units', 'metadata'))}")
    out = _writable_file(args.out, "--out", (".png",))
    plotting.plot_overlay(runs, names, out)
    _say(f"overlaid {len(runs)} run(s), {len(names)} variable(s): wrote {out}")
    return 0


def cmd_info(args) -> int:
    from . import docs_tables, scenarios
    model = args.model
    if args.fmu_dir is not None and model in fmubuild.MODEL_NAMES:
        model = str(scenarios.resolve_fmu(model, args.fmu_dir))
    rows = docs_tables.variable_rows(model)
    if args.markdown:
        _say(docs_tables.markdown_table(rows))
        return 0
    w = max(len(r["name"]) for r in rows)
    for r in rows:
        start = r["start"] if len(r["start"]) <= 22 else r["start"][:19] + "..."
        _say(f"{r['name']:{w}s}  {r['causality']:10s} {r['unit']:10s} {start:>22s}  {r['description']}")
    return 0


# --------------------------------------------------------------------------- entry

def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not args.command:
        parser.print_help()
        return 2
    try:
        return args.func(args)
    except UserError as e:
        print(f"{PROG} {args.command}: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `wormgear info TorsenT1 | head`
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print(f"{PROG} {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # an internal error: say so briefly
        if args.debug:
            raise
        print(f"{PROG} {args.command}: internal error: {type(e).__name__}: {e}\n"
              f"(run `{PROG} --debug {args.command} ...` for the traceback and report it)",
              file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
