"""`wormgear fit`: the command line of wormgear.fit (the parser's entry and its handler;
cli.py hands in the options it shares, so that this module imports nothing of it)."""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from .errors import UserError

FIT_HELP = """\
Each --data FILE.csv is one measured run: a 'time' column (s, strictly increasing), the
inputs the rig applied (columns named as the FMU's inputs, linear between rows, held as in
`wormgear simulate --inputs`) and the channels it measured (columns named as the FMU's
outputs; a '# units:' row, as in our result files, is checked against the FMU's units).
FILE.csv@SCENARIO ties a run to another scenario of the same FMU (e.g. another oil
temperature in its [parameters]); the others use SCENARIO.

--fit NAME[=START[:LOWER:UPPER]]  a Real parameter to fit, SI units (default start: the
    scenario's value or the FMU's default; default bounds: the parameter's valid range,
    e.g. eta_GW in [-1, 1], mu_SC >= 0)
--channel NAME[:SIGMA]           a measured output and its noise (standard deviation, its
    unit); without SIGMA the noise is estimated from the residuals

examples:
  wormgear fit worm-drive-startup --data rig/run1.csv --data rig/run2.csv \\
      --fit k=0.05:0.01:0.2 --fit mu_SC=0:0:0.1 --channel w_S:0.01
  wormgear fit my_bench.toml --data hot.csv@my_bench_hot.toml --data cold.csv \\
      --fit eta_WG=0.8:0.3:1 --fit eta_GW=0.5:-1:1 --channel w_S --loss soft_l1 --starts 4

It writes OUT/NAME_fit.md (estimates, standard errors, 95 % intervals, correlations, the
residuals per run and channel, and warnings where a parameter is not identifiable),
OUT/NAME_fitted.toml (a scenario with the fitted values, driven by the first run's inputs:
`wormgear simulate OUT/NAME_fitted.toml`) and OUT/NAME_fit.png (measured against simulated,
and the residuals).
"""


def add_command(sub, add_fmu_dir, fmu_dir, writable_dir) -> None:
    """The `fit` parser; cli.py hands in its shared option (--fmu-dir) and the helpers that
    resolve it and prove the output folder writable."""
    p = sub.add_parser("fit", help="fit parameters to measured runs (calibration)",
                       description="Fit chosen parameters of an FMU to measured runs by bounded "
                       "nonlinear least squares, with standard errors and identifiability "
                       "warnings.", epilog=FIT_HELP,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    g = p.add_argument_group("the fit")
    g.add_argument("scenario", metavar="SCENARIO",
                   help="named scenario or .toml/.json file: the FMU and the fixed parameters")
    g.add_argument("--data", action="append", default=[], metavar="FILE.csv[@SCENARIO]",
                   required=True, help="a measured run (repeatable)")
    g.add_argument("--fit", dest="fit_parameters", action="append", default=[], required=True,
                   metavar="NAME[=START[:LOWER:UPPER]]", help="a parameter to fit (repeatable)")
    g.add_argument("--channel", action="append", default=[], required=True,
                   metavar="NAME[:SIGMA]", help="a measured output to match (repeatable)")
    g.add_argument("--loss", default="linear", metavar="LOSS",
                   help="linear (default), or a robust loss against outliers: soft_l1, huber, "
                        "cauchy, arctan")
    g.add_argument("--starts", type=int, default=1, metavar="N",
                   help="start N times (the given start, then random ones in the bounds) and "
                        "keep the best (default 1)")
    g.add_argument("--max-evaluations", type=int, default=100, metavar="N",
                   help="the optimizer's limit on residual evaluations per start (default 100)")
    g = p.add_argument_group("execution")
    g.add_argument("--jobs", "-j", type=int, default=None, metavar="N",
                   help="parallel simulations (default: number of cores; 1: in this process)")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="simulate on Dask distributed: 'local', or a scheduler address")
    g = p.add_argument_group("output")
    g.add_argument("--out", type=Path, default=Path("out"), metavar="DIR",
                   help="output folder (default: out)")
    g.add_argument("--no-plot", action="store_true", help="write no PNG")
    add_fmu_dir(g)
    p.set_defaults(func=cmd_fit, fmu_dir_of=fmu_dir, writable_dir=writable_dir)


def _run_reference(text: str, default: str) -> tuple[Path, str]:
    path, _, scenario = text.partition("@")
    return Path(path), scenario or default


def cmd_fit(args) -> int:
    from . import fit, scenarios
    if args.starts < 1:
        raise UserError(f"--starts {args.starts}: give 1 or more")
    if args.jobs is not None and args.jobs < 1:
        raise UserError(f"--jobs {args.jobs}: give 1 or more")
    base = scenarios.load_scenario(args.scenario)
    fmu_path = scenarios.resolve_fmu(base.fmu, args.fmu_dir_of(args))
    model = scenarios.FmuModel.open(fmu_path)
    parameters = [fit.parse_parameter(t, model, base) for t in args.fit_parameters]
    names = [q.name for q in parameters]
    if len(set(names)) != len(names):
        raise UserError("--fit: each parameter once")
    channels = [fit.parse_channel(t, model) for t in args.channel]
    runs = []
    for text in args.data:
        path, ref = _run_reference(text, args.scenario)
        s = base if ref == args.scenario else scenarios.load_scenario(ref)
        if Path(s.fmu).stem != Path(base.fmu).stem:
            raise UserError(f"--data {text}: its scenario runs {s.fmu}, the fit {base.fmu}")
        runs.append(fit.load_run(path, s, model, channels))
    out = args.writable_dir(args.out)
    t0 = time.perf_counter()
    result = fit.fit(fmu_path, runs, parameters, channels, loss=args.loss, starts=args.starts,
                     jobs=args.jobs, scheduler=args.scheduler,
                     max_evaluations=args.max_evaluations)
    seconds = time.perf_counter() - t0
    stem = base.name.replace(" ", "_")
    report = out / f"{stem}_fit.md"
    report.write_text(fit.report_text(result, model.name))
    fitted = out / f"{stem}_fitted.toml"
    fit.write_scenario(result, base, fitted)
    written = [str(report), str(fitted)]
    if not args.no_plot:
        png = out / f"{stem}_fit.png"
        fit.plot(result, png)
        written.append(str(png))
    lines = [f"{model.name}: fitted {len(parameters)} parameter(s) to {len(runs)} run(s) in "
             f"{seconds:.1f} s ({result.simulations} simulations)"]
    for q, x, se, (lo, hi) in zip(result.parameters, result.estimate, result.standard_error,
                                 result.interval):
        lines.append(f"  {q.name:12s} = {x:.8g}  (standard error {se:.3g}; 95 % [{lo:.6g}, {hi:.6g}])")
    for r in result.residual_stats:
        lines.append(f"  residual {r['channel']} in {r['run']}: rms {r['rms']:.4g}, max {r['max_abs']:.4g}")
    lines += [f"  warning: {w}" for w in result.warnings]
    print("\n".join([*lines, f"  wrote {' and '.join(written)}"]), flush=True)
    return 0
