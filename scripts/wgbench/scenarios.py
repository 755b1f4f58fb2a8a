"""The peer scenarios: the FMU from C, fmpy CS and ME, rumoca on the Modelica twin and
the numpy oracle, each against the oracle reference."""
from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from wormgear import oracle

from .common import REPO, Sizes, deviation, log, run_driver, timed


@dataclasses.dataclass
class Scenario:
    """A peer scenario: constant inputs from rest, outputs on a grid. `params` are the
    FMU/twin parameters that differ from the defaults; `oracle_gear` the full gear
    parameter set for the oracle (the same values)."""
    key: str
    fmu: str
    title: str
    params: dict
    inputs: dict
    compare: list          # outputs compared against the oracle reference
    grid: float
    oracle_dt: float       # RK4 step of the timed oracle run; the reference uses half


WORM_DRIVE = Scenario(
    key="worm_drive", fmu="WormDrive",
    title="worm drive: tau_worm = 1 N.m against tau_sun = -2 N.m from rest, viscous losses",
    params={"eta_WG": 0.8, "eta_GW": 0.6, "p_th": 20.0, "mu_WC": 1e-4, "mu_SC": 0.02},
    inputs={"tau_worm": 1.0, "tau_sun": -2.0, "Q_flow": 0.0},
    compare=["w_S"], grid=0.01, oracle_dt=1e-3)
TORSEN = Scenario(
    key="torsen", fmu="TorsenT1",
    title="Torsen T-1: tau_case = 200 N.m, axle loads -20 / -150 N.m, slipping from w_d = 2 rad/s",
    params={"ratio": 4.0, "eta_WG": 0.75, "eta_GW": 0.5, "mu_WC": 0.01, "mu_SC": 0.05,
            "p_th": 10.0, "w_d_start": 2.0},
    inputs={"tau_case": 200.0, "tau_left": -20.0, "tau_right": -150.0, "w_case": 0.0,
            "a_case": 0.0, "Q_flow": 0.0},
    compare=["w_L", "w_R"], grid=0.01, oracle_dt=1e-2)
SCENARIOS = (WORM_DRIVE, TORSEN)

GEAR_FIELDS = {f.name for f in dataclasses.fields(oracle.GearParameters)}

FMPY_ME_RTOL = 1e-10
RUMOCA_CONFIGS = (("rumoca (auto solver, default tolerance)", {}),
                  ("rumoca (rk-like, rtol = atol = 1e-10)", {"solver": "rk-like", "rtol": 1e-10,
                                                             "atol": 1e-10}))

def grid_points(sc: Scenario, end: float) -> int:
    return int(round(end / sc.grid))


def oracle_run(sc: Scenario, end: float, dt: float) -> dict:
    gear = oracle.GearParameters(**{("lambda_" if k == "lambda" else k): v
                                    for k, v in sc.params.items()
                                    if ("lambda_" if k == "lambda" else k) in GEAR_FIELDS})
    bench = {k: v for k, v in sc.params.items() if k not in GEAR_FIELDS and k != "lambda"}
    stride = int(round(sc.grid / dt))
    if sc.fmu == "WormDrive":
        r = oracle.simulate_worm_drive(gear, bench.get("J_P", 1e-3), bench.get("J_S", 0.5),
                                       sc.inputs["tau_worm"], sc.inputs["tau_sun"], end, dt,
                                       w_S_start=bench.get("w_S_start", 0.0))
    else:
        r = oracle.simulate_torsen(gear, sc.inputs, end, dt, J_C=bench.get("J_C", 0.05),
                                   J_L=bench.get("J_L", 1.0), J_R=bench.get("J_R", 1.0),
                                   w_C_start=bench.get("w_C_start", 0.0),
                                   w_d_start=bench.get("w_d_start", 0.0),
                                   case_drive=int(bench.get("caseDrive", oracle.CASE_TORQUE)))
    return {n: np.asarray(r[n])[::stride] for n in sc.compare}


def rumoca_wrapper(sc: Scenario) -> tuple[str, str]:
    mods = ", ".join(f"{k}={v!r}" for k, v in sc.params.items())
    eqs = "".join(f"  d.{k} = {v!r};\n" for k, v in sc.inputs.items())
    name = f"Bench_{sc.fmu}"
    return name, (f"model {name} \"benchmark scenario: {sc.title}\"\n"
                  f"  WormGear.FMU.{sc.fmu} d({mods});\nequation\n{eqs}end {name};\n")


def peers(sc: Scenario, exe: dict, models: dict, sizes: Sizes, work: Path) -> dict:
    from fmpy import simulate_fmu
    m = models[sc.fmu]
    end = sizes.end_time
    n = grid_points(sc, end)
    log(f"scenario {sc.key}: oracle reference (RK4, dt = {sc.oracle_dt / 2:g})")
    reference = oracle_run(sc, end, sc.oracle_dt / 2)
    rows = []

    def add(peer, timing, values, note):
        rows.append(dict(peer=peer, wall_s=timing["wall"] if timing else None,
                         cpu_s=timing["cpu"] if timing else None,
                         reps=timing["reps"] if timing else [],
                         deviation=deviation(values, reference, sc.compare) if values else None,
                         note=note))

    # (a) the FMU in Co-Simulation from C
    log(f"scenario {sc.key}: FMU from C")
    csv = work / f"{sc.key}_c.csv"
    r = run_driver([exe["fmu"], "scenario", m.dir, sc.fmu, *m.value_args(sc.params),
                    *sum((["-u", f"{k}={v!r}"] for k, v in sc.inputs.items()), []),
                    *sum((["-o", y] for y in sc.compare), []), "-h", repr(sc.grid),
                    "-T", repr(end), "-r", str(sizes.c_runs), "-w", csv])
    data = np.genfromtxt(csv, delimiter=",", names=True)
    add("FMU CS from C", dict(wall=r["wall"] * 1e-9, cpu=r["cpu"] * 1e-9,
                              reps=[x * 1e-9 for x in r["reps"]]),
        {k: data[k] for k in sc.compare},
        f"bench_fmu.c: instantiate to free, fmi2DoStep({sc.grid:g}) x {n}")

    # (b) fmpy simulate_fmu, CS and ME, on the unzipped FMU (no unzip per run)
    start = {**sc.params, **sc.inputs}
    for fmi_type, label, extra, note in (
            ("CoSimulation", "fmpy simulate_fmu CS", dict(step_size=sc.grid),
             f"communication step {sc.grid:g}"),
            ("ModelExchange", "fmpy simulate_fmu ME", dict(solver="CVode",
                                                            relative_tolerance=FMPY_ME_RTOL),
             f"CVode, rtol {FMPY_ME_RTOL:g}")):
        log(f"scenario {sc.key}: {label}")

        def run(fmi_type=fmi_type, extra=extra):
            return simulate_fmu(str(m.dir), fmi_type=fmi_type, start_values=start,
                                stop_time=end, output_interval=sc.grid, output=sc.compare,
                                **extra)
        run()   # warm-up: the first call imports and caches
        timing, res = timed(run, sizes.fmpy_runs)
        add(label, timing, {k: res[k] for k in sc.compare}, note)

    # (c) rumoca on the Modelica twin WormGear.FMU.<Name>
    rumoca_rows(sc, sizes, add)

    # (d) the numpy oracle
    log(f"scenario {sc.key}: oracle")
    timing, values = timed(lambda: oracle_run(sc, end, sc.oracle_dt), sizes.oracle_runs)
    add("numpy oracle", timing, values,
        f"RK4 dt {sc.oracle_dt:g}; reference: the same at dt {sc.oracle_dt / 2:g}")

    c_wall = rows[0]["wall_s"]
    for row in rows:
        row["ratio"] = row["wall_s"] / c_wall if row["wall_s"] else None
    return dict(title=sc.title, fmu=sc.fmu, end=end, points=n + 1, grid=sc.grid,
                compare=sc.compare, rows=rows)


def rumoca_rows(sc: Scenario, sizes: Sizes, add) -> None:
    name, source = rumoca_wrapper(sc)
    try:
        import rumoca
        t0 = time.perf_counter()
        session = rumoca.Session()
        session.load(str(REPO / "WormGear.mo"), model="WormGear.Components.Fixed")
        model = session.loads(source, model=name)
        compile_s = time.perf_counter() - t0
    except Exception as e:  # noqa: BLE001 - a missing twin is reported, not fatal
        for label, _ in RUMOCA_CONFIGS:
            add(label, None, None, f"not available: {type(e).__name__}: {str(e)[:120]}")
        return
    end = sizes.end_time
    for label, cfg in RUMOCA_CONFIGS:
        log(f"scenario {sc.key}: {label}")
        config = rumoca.SimConfig(**cfg)

        def run(config=config):
            return model.simulate(end, dt=sc.grid, config=config)
        run()
        timing, res = timed(run, sizes.rumoca_runs)
        add(label, timing, {k: np.asarray(res[f"d.{k}"]) for k in sc.compare},
            f"simulate() only; loading the package and compiling the twin took "
            f"{compile_s * 1e3:.0f} ms once")
