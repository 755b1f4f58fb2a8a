"""The stiff regimes (creeping and locked gears): wall time per simulated second."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from .common import Sizes, deviation, log, run_driver, timed


@dataclasses.dataclass
class StiffCase:
    """A regime where the gear creeps or locks (issue: self-locking everywhere): the FMU
    over 1 s at the default communication step and at 0.5 s, and through fmpy in CS and in
    ME at the declared default tolerance."""
    key: str
    fmu: str
    title: str
    params: dict
    inputs: dict
    compare: list


_LOAD = {"tau_case": 2000.0, "tau_left": -600.0, "tau_right": -1200.0, "w_case": 0.0,
         "a_case": 0.0, "Q_flow": 0.0}
STIFF_CASES = (
    StiffCase("creep", "WormDrive", "WormDrive self-locking creep (lambda 3 deg, k 0.06), "
              "p_th = 1e-3 W, 50 N.m on the sun",
              {"frictionParameterization": 1, "alpha": 0.3490658503988659,
               "lambda": 0.05235987755982988, "k": 0.06, "p_th": 1e-3, "J_P": 0.001, "J_S": 0.5},
              {"tau_worm": 0.0, "tau_sun": -50.0, "Q_flow": 0.0}, ["w_S"]),
    StiffCase("locked", "TorsenT1", "TorsenT1 locked, eta_GW = 0.05 (bias 26.7), p_th = 1e-3 W, "
              "2000 N.m", {"eta_GW": 0.05, "p_th": 1e-3, "J_L": 1.2, "J_R": 1.5}, _LOAD,
              ["w_L", "w_R"]),
    StiffCase("self_locking", "TorsenT1", "TorsenT1 self-locking, eta_GW = -0.1, 2000 N.m",
              {"eta_GW": -0.1, "p_th": 1e-3, "J_L": 1.2, "J_R": 1.5}, _LOAD, ["w_L", "w_R"]),
    StiffCase("creeping_torsen", "TorsenT1", "TorsenT1 creeping below its bias, eta_GW = 0.5 "
              "(smooth law), p_th = 1e-3 W, 2000 N.m",
              {"eta_GW": 0.5, "p_th": 1e-3, "J_L": 1.2, "J_R": 1.5}, _LOAD, ["w_L", "w_R"]),
)
TARGET_STIFF_S = 0.01    # wall seconds per simulated second

def stiff(exe: dict, models: dict, sizes: Sizes, work: Path) -> dict:
    """Wall time per simulated second of the creeping and locked regimes; answers against
    the FMU's own co-simulation at a 1 ms communication step (its integrator at 1e-10)."""
    from fmpy import read_model_description, simulate_fmu
    out = {}
    runs = max(3, sizes.fmpy_runs)
    for case in STIFF_CASES:
        m = models[case.fmu]
        ex = read_model_description(str(m.dir / "modelDescription.xml")).defaultExperiment
        h, tol = float(ex.stepSize), float(ex.tolerance)
        start = {**case.params, **case.inputs}
        rows = []

        def from_c(step, end=1.0, runs_=runs):
            csv = work / f"stiff_{case.key}_{step:g}.csv"
            r = run_driver([exe["fmu"], "scenario", m.dir, case.fmu, *m.value_args(case.params),
                            *sum((["-u", f"{k}={v!r}"] for k, v in case.inputs.items()), []),
                            *sum((["-o", y] for y in case.compare), []), "-h", repr(step),
                            "-T", repr(end), "-r", str(runs_), "-w", csv])
            return r, np.genfromtxt(csv, delimiter=",", names=True)

        log(f"stiff {case.key}: reference (CS from C, h = 1e-3)")
        _, ref = from_c(1e-3, runs_=1)
        ref = {k: ref[k][::int(round(h / 1e-3))] for k in case.compare}
        for step, label in ((h, f"FMU CS from C, communication step {h:g} s"),
                            (0.5, "FMU CS from C, communication step 0.5 s")):
            log(f"stiff {case.key}: {label}")
            r, data = from_c(step)
            dev = deviation({k: data[k] for k in case.compare},
                            {k: v[::int(round(step / h))] for k, v in ref.items()}, case.compare)
            rows.append(dict(peer=label, wall_s=r["wall"] * 1e-9, cpu_s=r["cpu"] * 1e-9,
                             deviation=dev, note="1 s simulated; finished (fmi2OK every step)"))
        for fmi_type, label, extra, note in (
                ("CoSimulation", "fmpy simulate_fmu CS", {}, f"default communication step {h:g} s"),
                ("ModelExchange", "fmpy simulate_fmu ME", {},
                 f"CVode at the declared default tolerance {tol:g}")):
            log(f"stiff {case.key}: {label}")

            def run(fmi_type=fmi_type, extra=extra):
                return simulate_fmu(str(m.dir), fmi_type=fmi_type, start_values=start,
                                    stop_time=1.0, output_interval=h, output=case.compare, **extra)
            run()
            timing, res = timed(run, runs)
            dev = deviation({k: np.interp(np.arange(len(ref[case.compare[0]])) * h, res["time"],
                                          res[k]) for k in case.compare}, ref, case.compare)
            rows.append(dict(peer=label, wall_s=timing["wall"], cpu_s=timing["cpu"],
                             deviation=dev, note=note))
        rows += ramped_model_exchange(case, m, h, tol, runs)
        out[case.key] = dict(title=case.title, fmu=case.fmu, rows=rows)
    return out


RAMP_S = 0.2    # the ramped variants: every input rises from 0 to its value in 0.2 s


def ramped_model_exchange(case, m, h: float, tol: float, runs: int) -> list:
    """The same case with its inputs ramped from 0 as a table (how scenarios give them),
    through fmpy's ME at the declared tolerance, against fmpy's CS with the same table
    (both hold the inputs over each output interval)."""
    from fmpy import simulate_fmu
    names = list(case.inputs)
    table = np.array([(0.0, *[0.0] * len(names)), (RAMP_S, *case.inputs.values()),
                      (1.0, *case.inputs.values())],
                     dtype=[("time", float)] + [(n, float) for n in names])

    def run(fmi_type):
        r = simulate_fmu(str(m.dir), fmi_type=fmi_type, start_values=case.params, input=table,
                         stop_time=1.0, output_interval=h, output=case.compare)
        return r[np.r_[np.diff(r["time"]) > 0, True]]   # the row after an event
    log(f"stiff {case.key}: fmpy ME, inputs ramped")
    reference = run("CoSimulation")
    run("ModelExchange")
    timing, res = timed(lambda: run("ModelExchange"), runs)
    dev = deviation({k: res[k] for k in case.compare}, {k: reference[k] for k in case.compare},
                    case.compare)
    return [dict(peer=f"fmpy simulate_fmu ME, inputs ramped from 0 in {RAMP_S:g} s",
                 wall_s=timing["wall"], cpu_s=timing["cpu"], deviation=dev,
                 note=f"CVode at {tol:g}; deviation to fmpy CS with the same input table")]
