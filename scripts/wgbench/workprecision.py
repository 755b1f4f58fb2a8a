"""Work-precision: error against an accurate reference versus wall time per simulated
second, one scenario per FMU with dynamics (and one with changing inputs), for our CS at
its tolerances, our ME under fmpy's CVode, and the FMUs omc exports from WormGear.FMU.*
(explicit Euler at fixed steps, and CVODE) where omc is installed.

Every Co-Simulation run is timed from C (fmu/bench/bench_precision.c: instantiation to
fmi2FreeInstance); the ME rows go through fmpy, whose overhead they include."""
from __future__ import annotations

import dataclasses
import hashlib
import os
import shutil
import subprocess
import textwrap
import zipfile
from pathlib import Path

import numpy as np

from wormgear import fmubuild

from .common import REPO, ModelInfo, Sizes, deviation, log, run_driver
from .scenarios import TORSEN, WORM_DRIVE, oracle_run

END = 5.0          # simulated seconds
GRID = 0.5         # the error is taken at these points
REFERENCE_TOL = 1e-13
REFERENCE_STEP = 1e-3
LEVELS = tuple(10.0 ** -k for k in range(2, 10))   # accuracy levels of the target
TARGET_CHEAPER = 10.0
CACHE = REPO / "fmu" / "build" / "bench" / "omc"
FIXED = "our CS, fixedSteps = 1"


@dataclasses.dataclass(frozen=True)
class WpScenario:
    key: str
    fmu: str
    title: str
    params: dict
    inputs: dict        # name: (offset, amplitude of the sine of period 1 s)
    hold: float         # inputs held constant over this interval
    compare: list
    peer: object = None   # the peer scenario of the same constant inputs: the oracle checks the reference


WP_SCENARIOS = (
    WpScenario("worm_startup", WORM_DRIVE.fmu, "WormDrive startup with viscous losses, "
               "constant torques", WORM_DRIVE.params,
               {k: (v, 0.0) for k, v in WORM_DRIVE.inputs.items()}, GRID, WORM_DRIVE.compare,
               WORM_DRIVE),
    WpScenario("torsen_slip", TORSEN.fmu, "TorsenT1 slipping under constant torques",
               TORSEN.params, {k: (v, 0.0) for k, v in TORSEN.inputs.items()}, GRID,
               TORSEN.compare, TORSEN),
    WpScenario("torsen_changing", TORSEN.fmu, "TorsenT1 slipping, case torque 200 + 100 "
               "sin(2 pi t) N.m held over 0.1 s", TORSEN.params,
               {**{k: (v, 0.0) for k, v in TORSEN.inputs.items()}, "tau_case": (200.0, 100.0)},
               0.1, TORSEN.compare),
)


def omc_executable():
    return os.environ.get("WORMGEAR_OMC") or shutil.which("omc")


def omc_fmus(omc: str, work: Path, cvode_tolerances) -> dict:
    """{variant: {name: unzipped dir}}: "euler" (omc's default CS solver) and one CVODE
    export per tolerance ("cvode 1e-08"...). Its CVODE FMU integrates at the model's
    experiment tolerance (fmi2SetupExperiment's is ignored), so each tolerance is a wrapper
    model with that annotation, exported once per WormGear.mo and omc version (cached
    under fmu/build/bench/omc)."""
    version = subprocess.run([omc, "--version"], capture_output=True, text=True).stdout.strip()
    digest = hashlib.sha256((REPO / "WormGear.mo").read_bytes() + version.encode()).hexdigest()[:16]
    names = sorted({s.fmu for s in WP_SCENARIOS})
    variants = [("euler", None)] + [(f"cvode {tol:g}", tol) for tol in cvode_tolerances]
    out = {}
    for variant, tol in variants:
        d = CACHE / digest / variant.replace(" ", "_")
        if not all((d / f"{n}.fmu").exists() for n in names):
            log(f"work-precision: exporting {', '.join(names)} with omc ({variant})")
            d.mkdir(parents=True, exist_ok=True)
            lines = [f'cd("{d.as_posix()}");',
                     f'if not loadFile("{(REPO / "WormGear.mo").as_posix()}") then '
                     'print(getErrorString()); exit(1); end if;']
            package = "WormGear.FMU"
            if tol is not None:
                package = "WgBenchTolerance"
                models = "".join(f"  model {n}\n    extends WormGear.FMU.{n};\n    annotation("
                                 f"experiment(StopTime={END:g}, Tolerance={tol:g}));\n  end {n};\n"
                                 for n in names)
                (d / "wrapper.mo").write_text(f"package {package}\n{models}end {package};\n")
                lines += ['if not loadFile("wrapper.mo") then print(getErrorString()); exit(1); '
                          'end if;', 'setCommandLineOptions("--fmiFlags=s:cvode");']
            for n in names:
                lines.append(f'r := buildModelFMU({package}.{n}, version="2.0", fmuType="cs",'
                             f' fileNamePrefix="{n}"); if r == "" then print(getErrorString());'
                             ' exit(1); end if;')
            (d / "export.mos").write_text("\n".join(lines) + "\n")
            r = subprocess.run([omc, "-d=newInst", "export.mos"], cwd=d, capture_output=True,
                               text=True)
            if r.returncode != 0 or not all((d / f"{n}.fmu").exists() for n in names):
                raise RuntimeError(f"omc export failed:\n{r.stdout}{r.stderr}")
        out[variant] = {}
        for n in names:
            u = work / "omc" / variant.replace(" ", "_") / n
            with zipfile.ZipFile(d / f"{n}.fmu") as z:
                z.extractall(u)
            out[variant][n] = u.resolve()
    return out


def input_args(sc: WpScenario) -> list:
    return sum((["-u", f"{k}={o!r},{a!r}"] for k, (o, a) in sc.inputs.items()), [])


def c_run(exe, model: ModelInfo, sc: WpScenario, tol: float, h: float, path: Path,
          budget_s: float) -> tuple[float, dict]:
    """(median wall seconds of a run, outputs on the grid): one run to learn the cost, then
    as many as fit the budget (at most 9)."""
    base = [exe["precision"], model.dir.resolve(), model.md.coSimulation.modelIdentifier,
            repr(tol), repr(sc.hold), repr(GRID), *model.value_args(sc.params),
            *input_args(sc), *sum((["-o", y] for y in sc.compare), []), "-h", repr(h),
            "-T", repr(END), "-w", path]
    first = run_driver([*base, "-r", "1"])["wall"] * 1e-9
    reps = int(min(9, max(1, budget_s / max(first, 1e-9))))
    wall = run_driver([*base, "-r", str(reps)])["wall"] * 1e-9 if reps > 1 else first
    data = np.genfromtxt(path, delimiter=",", names=True)
    return wall, {k: data[k] for k in sc.compare}


def fmpy_me_run(model: ModelInfo, sc: WpScenario, rtol: float, runs: int) -> tuple[float, dict]:
    """Our ME under fmpy's CVode; changing inputs as a staircase table (repeated times:
    fmpy stops the solver at each step of the input)."""
    import time

    from fmpy import simulate_fmu
    names = list(sc.inputs)
    constant = all(a == 0.0 for _, a in sc.inputs.values())
    table = None
    if not constant:   # every input in the table (fmpy warns about a missing one)
        n = int(round(END / sc.hold))
        rows = []
        for j in range(n):
            v = [sc.inputs[k][0] + sc.inputs[k][1] * np.sin(2 * np.pi * j * sc.hold)
                 for k in names]
            rows += [(j * sc.hold, *v), ((j + 1) * sc.hold, *v)]
        table = np.array(rows, dtype=[("time", float)] + [(k, float) for k in names])
    start = {**sc.params, **({k: o for k, (o, _) in sc.inputs.items()} if constant else {})}

    def run():
        return simulate_fmu(str(model.dir), fmi_type="ModelExchange", solver="CVode",
                            relative_tolerance=rtol, start_values=start,
                            input=table, stop_time=END, output_interval=GRID,
                            output=sc.compare, validate=False)
    res = run()
    walls = []
    for _ in range(runs):
        t0 = time.perf_counter()
        res = run()
        walls.append(time.perf_counter() - t0)
    t = np.asarray(res["time"])
    grid = np.arange(int(round(END / GRID)) + 1) * GRID
    idx = [int(np.flatnonzero(np.isclose(t, g, atol=1e-9))[-1]) for g in grid]
    return float(np.median(walls)), {k: np.asarray(res[k])[idx] for k in sc.compare}


def work_precision(exe: dict, models: dict, sizes: Sizes, work: Path) -> dict:
    omc = omc_executable()
    omc_dirs, omc_note = None, None
    if omc is None:
        omc_note = "omc is not installed (not on PATH, WORMGEAR_OMC unset): no OpenModelica rows"
    else:
        try:
            omc_dirs = omc_fmus(omc, work, [10.0 ** -k for k in sizes.wp_omc_tols])
        except RuntimeError as e:
            omc_note = f"the omc export failed: {str(e).splitlines()[0][:160]}"
    budget = 0.3 if sizes.c_runs > 3 else 0.02
    me_runs = 3 if sizes.c_runs > 3 else 1
    out = {}
    for sc in WP_SCENARIOS:
        m = models[sc.fmu]
        csv = work / f"wp_{sc.key}.csv"
        log(f"work-precision {sc.key}: reference (CS at {REFERENCE_TOL:g}, h {REFERENCE_STEP:g})")
        _, ref = c_run(exe, m, sc, REFERENCE_TOL, REFERENCE_STEP, csv, 0.0)
        oracle_check = None
        if sc.peer is not None:   # the numpy oracle (RK4) on the same grid
            log(f"work-precision {sc.key}: the oracle against the reference")
            dt = sc.peer.oracle_dt / 4
            stride = int(round(GRID / sc.peer.grid))
            values = {k: v[::stride] for k, v in oracle_run(sc.peer, END, dt).items()}
            oracle_check = dict(dt=dt, deviation=deviation(values, ref, sc.compare))
        rows = []

        def add(method, host, setting, wall, values, step):
            rows.append(dict(method=method, host=host, setting=setting, step=step, wall_s=wall,
                             per_sim_s=wall / END, error=deviation(values, ref, sc.compare)))
        for k in sizes.wp_levels:
            tol = 10.0 ** -k
            log(f"work-precision {sc.key}: our CS, tolerance {tol:g}")
            wall, values = c_run(exe, m, sc, tol, sc.hold, csv, budget)
            add("our CS", "C", f"tolerance {tol:g}, step {sc.hold:g} s", wall, values, sc.hold)
        if "fixedSteps" in m.vars:   # the real-time configuration, at host-like steps
            fixed = dataclasses.replace(sc, params={**sc.params, "fixedSteps": 1})
            for h in sorted({sc.hold, 1e-2, 1e-3}, reverse=True):
                log(f"work-precision {sc.key}: our CS, fixedSteps = 1, step {h:g}")
                wall, values = c_run(exe, m, fixed, 0.0, h, csv, budget)
                add(FIXED, "C", f"communication step {h:g} s", wall, values, h)
        for k in sizes.wp_levels:
            rtol = 10.0 ** -k
            log(f"work-precision {sc.key}: our ME, fmpy CVode rtol {rtol:g}")
            wall, values = fmpy_me_run(m, sc, rtol, me_runs)
            add("our ME + fmpy CVode", "fmpy", f"rtol {rtol:g}", wall, values, None)
        if omc_dirs:
            euler = ModelInfo(sc.fmu, omc_dirs["euler"][sc.fmu])
            for k in sizes.wp_omc_steps:
                h = 10.0 ** -k
                log(f"work-precision {sc.key}: omc Euler, step {h:g}")
                wall, values = c_run(exe, euler, sc, 0.0, h, csv, budget)
                add("omc Euler", "C", f"step {h:g} s", wall, values, h)
            for variant, dirs in omc_dirs.items():
                if variant == "euler":
                    continue
                cvode = ModelInfo(sc.fmu, dirs[sc.fmu])
                for h in sorted({sc.hold, *(10.0 ** -k for k in sizes.wp_omc_steps if k <= 3)},
                                reverse=True):
                    log(f"work-precision {sc.key}: omc CVODE rtol {variant[6:]}, step {h:g}")
                    wall, values = c_run(exe, cvode, sc, 0.0, h, csv, budget)
                    add("omc CVODE", "C", f"rtol {variant[6:]}, communication step {h:g} s",
                        wall, values, h)
        out[sc.key] = dict(title=sc.title, fmu=sc.fmu, compare=sc.compare, hold=sc.hold,
                           oracle=oracle_check, rows=rows)
    return dict(end=END, grid=GRID, reference=f"our CS at tolerance {REFERENCE_TOL:g}, "
                f"communication step {REFERENCE_STEP:g} s", omc=omc_note, scenarios=out)


def cvode_to_euler(rows) -> tuple | None:
    """The least and largest ratio of omc CVODE's error to omc Euler's at the same step,
    over all CVODE tolerances: near 1 when the tolerance does not matter."""
    euler = {r["step"]: r["error"] for r in rows if r["method"] == "omc Euler"}
    ratios = [r["error"] / euler[r["step"]] for r in rows
              if r["method"] == "omc CVODE" and euler.get(r["step"], 0) > 0]
    return (min(ratios), max(ratios)) if ratios else None


def cheapest(rows, methods, level):
    hits = [r for r in rows if r["method"] in methods and r["error"] <= level]
    return min(hits, key=lambda r: r["per_sim_s"]) if hits else None


def wp_targets(res: dict) -> list:
    """Per scenario and accuracy level: the cheapest CS run of ours reaching it against the
    cheapest omc run (Euler or CVODE) reaching it."""
    out = []
    for key, sc in res["scenarios"].items():
        for level in LEVELS:
            ours = cheapest(sc["rows"], ("our CS",), level)
            theirs = cheapest(sc["rows"], ("omc Euler", "omc CVODE"), level)
            target = (f"work-precision, {sc['title']}: error {level:.0e}, our CS >= "
                      f"{TARGET_CHEAPER:g}x cheaper than the cheapest omc FMU run")
            if res["omc"]:
                out.append(dict(target=target, value=f"not measured: {res['omc']}", met=False))
            elif ours is None:
                out.append(dict(target=target, value="our CS does not reach it", met=False))
            elif theirs is None:
                out.append(dict(target=target, value=f"ours {ours['per_sim_s'] * 1e3:.3g} ms/s "
                                f"({ours['setting']}); no omc run reaches it", met=True))
            else:
                ratio = theirs["per_sim_s"] / ours["per_sim_s"]
                out.append(dict(target=target, value=(
                    f"{ratio:.1f}x: ours {ours['per_sim_s'] * 1e3:.3g} ms/s ({ours['setting']}), "
                    f"{theirs['method']} {theirs['per_sim_s'] * 1e3:.3g} ms/s "
                    f"({theirs['setting']})"), met=ratio >= TARGET_CHEAPER))
    return out


def plot(res: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    scs = list(res["scenarios"].values())
    fig, axes = plt.subplots(1, len(scs), figsize=(5 * len(scs), 4.2), squeeze=False)
    # omc's CVODE runs vary tolerance and step at once: points, not a line
    styles = {"our CS": "o-", FIXED: "D-", "our ME + fmpy CVode": "s--", "omc Euler": "^-",
              "omc CVODE": "v"}
    for ax, sc in zip(axes[0], scs):
        for method, style in styles.items():
            rows = [r for r in sc["rows"] if r["method"] == method]
            if rows:
                ax.loglog([r["per_sim_s"] for r in rows], [max(r["error"], 1e-16) for r in rows],
                          style, label=method)
        ax.set_title(textwrap.fill(sc["title"], 48), fontsize=9)
        ax.set_xlabel("wall time per simulated second [s]")
        ax.set_ylabel("max error (relative)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
