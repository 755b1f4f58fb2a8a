"""`wormgear linearize`: the command line of wormgear.linearize (kept apart so that the
parser is built without importing numpy)."""
from __future__ import annotations

import argparse
from pathlib import Path

from .errors import UserError

LINEARIZE_HELP = """\
examples:
  wormgear linearize WormDrive --state w_S=2 --set tau_worm=1 --set tau_sun=-5
  wormgear linearize TorsenT1 --set eta_GW=0.1 --state w_d=0.5 --set tau_case=200 \\
      --set tau_left=-20 --set tau_right=-80 --bode tau_left,w_d
  wormgear linearize worm-drive-startup --time 1.5 --mat       # a scenario at t = 1.5 s
  wormgear linearize path/to/WormDrive.fmu --states w_S --inputs tau_worm --outputs w_P
  wormgear linearize WormDrive --set eta_GW=-0.5 --set tau_sun=100 --state w_S=1e-3 --steady w_S

The operating point: the states (--state; a state starts there through its start
parameter, so a Torsen's lock or slip follows from it) and inputs (--set) given, the rest
at their start values; or a scenario run to --time (default its stop time), its states and
inputs there; with --steady, the states named are first moved to where their derivatives
vanish (the creep of a self-locking drive). An FMU without directional derivatives
(another tool's) is linearized by central differences, and the report says so. Writes NAME_linear_A.csv ... _D.csv (rows and columns named, units in the
second row and column), with --mat NAME_linear.mat (A, B, C, D, x0, u0, y0 and the names),
with --bode NAME_bode.png.
"""


def add_command(sub, add_fmu_dir, add_set) -> None:
    """Register `linearize` on the CLI's subparsers."""
    p = sub.add_parser("linearize", help="A, B, C, D and eigenvalues at an operating point",
                       description="Linearize an FMU (exact Jacobians from its directional "
                       "derivatives) at given states and inputs or a scenario at a time.",
                       epilog=LINEARIZE_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = p.add_argument_group("operating point")
    g.add_argument("target", metavar="FMU|SCENARIO",
                   help="SunPlanetWormGear, WormDrive, TorsenT1, an .fmu file, or a scenario")
    g.add_argument("--state", action="append", default=[], metavar="NAME=VALUE",
                   help="a state at the operating point, e.g. --state w_S=2 (repeatable)")
    add_set(g)
    g.add_argument("--time", type=float, metavar="T",
                   help="scenario: the time of the operating point [s] (default: its stop time)")
    g.add_argument("--steady", metavar="STATE,...",
                   help="first bring the derivatives of these states to zero (Newton from the "
                        "point; e.g. the creep speed of a self-locking drive), the rest held")
    g = p.add_argument_group("linear model")
    for name, what in (("states", "states"), ("inputs", "Real inputs"), ("outputs", "Real outputs")):
        g.add_argument(f"--{name}", metavar="NAME,...", help=f"only these {what} (default: all)")
    g = p.add_argument_group("output")
    g.add_argument("--out", type=Path, default=Path("out"), metavar="DIR",
                   help="folder for the CSVs, .mat and plot (default: out)")
    g.add_argument("--mat", action="store_true", help="also write NAME_linear.mat (MATLAB v4)")
    g.add_argument("--bode", metavar="INPUT,OUTPUT",
                   help="plot the frequency response from an input to an output or state")
    add_fmu_dir(g)
    p.set_defaults(func=cmd_linearize)


def _names(text: str | None):
    return None if text is None else [n.strip() for n in text.split(",") if n.strip()]


def cmd_linearize(args) -> int:
    from . import cli, fmubuild, linearize, scenarios
    overrides = cli._overrides(args.set)
    choice = {"state_names": _names(args.states), "input_names": _names(args.inputs),
              "output_names": _names(args.outputs), "steady": _names(args.steady)}
    bode = _names(args.bode)
    if bode is not None and len(bode) != 2:
        raise UserError(f"--bode {args.bode!r}: give INPUT,OUTPUT, e.g. --bode tau_worm,w_S")
    out_dir = cli._writable_dir(args.out)
    target = args.target
    if target in fmubuild.MODEL_NAMES or target.lower().endswith(".fmu"):
        if args.time is not None:
            raise UserError("--time belongs to a scenario; for an FMU give --state and --set")
        model = scenarios.FmuModel.open(scenarios.resolve_fmu(target, cli._fmu_dir(args)))
        params, raw_inputs = scenarios.split_overrides(model, overrides)
        states = {}
        for name, value in cli._overrides(args.state).items():
            if name not in model.variables or name not in _state_names(model):
                raise UserError(f"--state {name}: {model.name}'s states are "
                                f"{', '.join(_state_names(model))}")
            states[name] = float(model.convert(name, value))
        inputs = {n: float(model.convert(n, v)) for n, v in raw_inputs.items()}
        lin = linearize.linearize(model.unzipdir, model.start_values(params), states, inputs,
                                  source=f"FMU {target}", **choice)
    else:
        if args.state:
            raise UserError("--state: a scenario's states come from its run; give --time")
        scenario = cli._scenario(argparse.Namespace(scenario=target))
        model = scenarios.FmuModel.open(scenarios.resolve_fmu(scenario.fmu, cli._fmu_dir(args)))
        lin = linearize.linearize_scenario(
            model, scenario, scenario.stop_time if args.time is None else args.time,
            overrides, **choice)
    stem = (target if target in fmubuild.MODEL_NAMES or not target.lower().endswith(".fmu")
            else Path(target).stem)
    stem = Path(stem).stem
    cli._say(lin.report())
    written = lin.write_csv(out_dir / f"{stem}_linear.csv")
    if args.mat:
        written.append(lin.write_mat(out_dir / f"{stem}_linear.mat"))
    if bode is not None:
        written.append(linearize.bode_plot(lin, bode[0], bode[1], out_dir / f"{stem}_bode.png"))
    cli._say("wrote " + ", ".join(str(p) for p in written))
    return 0


def _state_names(model) -> list:
    return [d.variable.derivative.name for d in model.md.derivatives]
