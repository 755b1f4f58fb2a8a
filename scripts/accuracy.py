#!/usr/bin/env python3
"""Largest deviation of the FMUs from the analytic cases of physics.md, per case.

Runs each FMU (Co-Simulation at its default step, through fmpy) on the cases the tests
check and prints the largest relative deviation from the closed form or the oracle:

  python scripts/accuracy.py [--fmu-dir DIR]
"""
import argparse
import itertools
import math
import sys
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
from wormgear import fmubuild, oracle  # noqa: E402
from wormgear.oracle import GearParameters  # noqa: E402


def rel(a, b, floor=1e-300):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), floor)))


def gear_grid(fmu: str) -> float:
    """Prescribed speeds and sun torque over friction models, threads, self-locking."""
    cases = [GearParameters(frictionModel=1, mu_SC=0.3, mu_WC=0.01),
             GearParameters(frictionParameterization=1, lambda_=math.radians(3), k=0.1),
             GearParameters(eta_WG=0.6, eta_GW=-0.4, p_th=2.0),
             GearParameters(frictionModel=3, T_start=330.0)]
    worst = 0.0
    for p, thread in itertools.product(cases, (1, 2)):
        p.threadType = thread
        for w_P, w_C, tau_S in itertools.product([-50.0, 0.7, 40.0], [-2.0, 5.0], [-30.0, 12.0]):
            r = simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=1e-3, output_interval=1e-3,
                             start_values={**p.fmu_start_values(), "w_P": w_P, "w_C": w_C, "tau_S": tau_S},
                             output=["w_S", "tau_P", "tau_C"])
            want = oracle.gear_state(p, w_P, w_C, tau_S, T=p.T_start)
            worst = max(worst, *(rel(r[n][0], want[n]) for n in ("w_S", "tau_P", "tau_C")))
    return worst


def drive(fmu: str, p: GearParameters, tau_worm: float, tau_sun: float, stop=1.0):
    return simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=stop, output_interval=1e-3,
                        start_values={**p.fmu_start_values(), "tau_worm": tau_worm, "tau_sun": tau_sun},
                        output=["w_S", "a_S", "E_loss", "W_in", "E_kin"])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--fmu-dir", type=Path, default=fmubuild.DEFAULT_OUT)
    args = parser.parse_args(argv)
    fmus = {n: str(args.fmu_dir / f"{n}.fmu") for n in fmubuild.MODEL_NAMES}
    rows = []
    rows.append(("SunPlanetWormGear: prescribed-speed grid (w_S, tau_P, tau_C)", gear_grid(fmus["SunPlanetWormGear"])))

    p = GearParameters(eta_WG=0.8, eta_GW=0.6)
    r = drive(fmus["WormDrive"], p, 2.0, 0.0)
    rows.append(("WormDrive: worm-drive acceleration (t >= 0.1 s)",
                 rel(r["a_S"][r["time"] >= 0.1], oracle.worm_drive_acceleration(p, 1e-3, 0.5, 2.0))))
    r = drive(fmus["WormDrive"], p, 0.0, 50.0)
    rows.append(("WormDrive: back-drive acceleration (t >= 0.1 s)",
                 rel(r["a_S"][r["time"] >= 0.1], oracle.back_drive_acceleration(p, 1e-3, 0.5, 50.0))))
    q = GearParameters(eta_WG=0.7, eta_GW=-0.5, p_th=1.0)
    r = drive(fmus["WormDrive"], q, 0.0, 100.0, stop=2.0)
    rows.append(("WormDrive: self-locking creep speed at 2 s", rel(r["w_S"][-1], oracle.creep_speed(q, 100.0))))
    m = GearParameters(eta_WG=0.8, eta_GW=0.5, mu_WC=1e-3, mu_SC=0.05)
    r = drive(fmus["WormDrive"], m, 1.0, -30.0, stop=0.5)
    rows.append(("WormDrive: energy balance W_in = E_kin + E_loss", rel(r["W_in"][1:], (r["E_kin"] + r["E_loss"])[1:])))

    t = GearParameters(ratio=4.0, eta_WG=0.75, eta_GW=0.5)
    r = simulate_fmu(fmus["TorsenT1"], fmi_type="CoSimulation", stop_time=1.0, output_interval=1e-3,
                     start_values={**t.fmu_start_values(), "tau_case": 200.0, "tau_left": -20.0,
                                   "tau_right": -150.0}, output=["bias_ratio", "time"])
    rows.append(("TorsenT1: bias ratio while slipping (t >= 0.5 s)",
                 rel(r["bias_ratio"][r["time"] >= 0.5], oracle.torsen_bias_ratio(t))))

    th = GearParameters(frictionModel=3, C_th=50.0, T_start=283.15)
    r = simulate_fmu(fmus["SunPlanetWormGear"], fmi_type="CoSimulation", stop_time=1e-2, output_interval=1e-2,
                     start_values={**th.fmu_start_values(), "w_P": 200.0, "tau_S": -40.0},
                     output=["der(T)", "P_loss"])
    rows.append(("SunPlanetWormGear: thermal rise rate der(T) = P_loss/C_th",
                 rel(r["der(T)"][0], float(oracle.gear_state(th, 200.0, 0.0, -40.0, T=th.T_start)["P_loss"]) / th.C_th)))

    width = max(len(n) for n, _ in rows)
    print(f"{'case':{width}s}  largest relative deviation")
    for name, value in rows:
        print(f"{name:{width}s}  {value:.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
