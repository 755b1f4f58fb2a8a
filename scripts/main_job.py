#!/usr/bin/env python3
"""The main job: co-simulate a Torsen T-1 under split traction through fmpy.

The left wheel stands on ice (it can take only a small road torque), the right one on
asphalt carrying half the vehicle. An open differential would give the right wheel no more
torque than the ice allows; the Torsen's worm friction biases torque to the slow side up to
1/(eta_WG*eta_GW). Friction is temperature dependent, so the slip losses heat the
differential and shift the bias. Prints a summary, writes a CSV and a PNG plot.
"""
import argparse
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from wormgear import fmubuild  # noqa: E402

SCENARIO = dict(
    start_values={
        "frictionModel": 3,  # temperature-dependent efficiency, thermal model on
        "nTable": 3,
        "T_table[1]": 273.15, "T_table[2]": 323.15, "T_table[3]": 373.15,
        "eta_WG_table[1]": 0.70, "eta_WG_table[2]": 0.75, "eta_WG_table[3]": 0.80,
        "eta_GW_table[1]": 0.45, "eta_GW_table[2]": 0.50, "eta_GW_table[3]": 0.55,
        "C_th": 2000.0, "T_start": 293.15,
        "J_C": 0.05, "J_L": 1.2, "J_R": 60.0,
        "mu_WC": 0.002, "mu_SC": 0.01,
    },
    # time, case torque, left road torque (ice), right road torque (asphalt, rolling)
    inputs=[(0.0, 0.0, -60.0, -50.0), (0.5, 500.0, -60.0, -50.0), (5.0, 500.0, -60.0, -50.0)],
    stop_time=5.0,
    step=1e-3,
    output_interval=0.01,
)


def run(fmu: Path, out_dir: Path) -> dict:
    import fmpy
    dtype = [("time", np.float64), ("tau_case", np.float64), ("tau_left", np.float64),
             ("tau_right", np.float64)]
    signals = np.array(SCENARIO["inputs"], dtype=dtype)
    outputs = ["w_C", "w_L", "w_R", "tau_axle_L", "tau_axle_R", "bias_ratio", "P_loss", "T",
               "E_loss", "eta_WG_eff", "eta_GW_eff", "tau_case_drive"]
    result = fmpy.simulate_fmu(str(fmu), fmi_type="CoSimulation", start_values=SCENARIO["start_values"],
                               input=signals, output=outputs, stop_time=SCENARIO["stop_time"],
                               step_size=SCENARIO["step"], output_interval=SCENARIO["output_interval"])
    out_dir.mkdir(parents=True, exist_ok=True)
    csv = out_dir / "torsen_split_traction.csv"
    fmpy.util.write_csv(str(csv), result)
    png = out_dir / "torsen_split_traction.png"
    plot(result, png)
    end = result[-1]
    slipping = result[(result["time"] > 1.0)]
    return dict(result=result, csv=csv, png=png, end=end, slipping=slipping)


def plot(r, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = r["time"]
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    ax[0, 0].plot(t, r["w_L"], label="left axle (ice)")
    ax[0, 0].plot(t, r["w_R"], label="right axle (asphalt)")
    ax[0, 0].plot(t, r["w_C"], "k--", lw=1, label="case")
    ax[0, 0].set_ylabel("speed [rad/s]")
    ax[0, 1].plot(t, r["tau_axle_L"], label="to left axle")
    ax[0, 1].plot(t, r["tau_axle_R"], label="to right axle")
    ax[0, 1].plot(t, r["tau_case_drive"], "k--", lw=1, label="case drive")
    ax[0, 1].set_ylabel("torque [N.m]")
    ax[1, 0].plot(t, r["bias_ratio"], label="bias ratio T_slow/T_fast")
    ax[1, 0].plot(t, 1.0 / (r["eta_WG_eff"] * r["eta_GW_eff"]), "k:", label="1/(eta_WG*eta_GW)")
    ax[1, 0].set_ylabel("bias ratio [-]")
    ax[1, 0].set_ylim(0, None)
    ax[1, 1].plot(t, r["P_loss"] / 1e3, label="loss power [kW]")
    ax2 = ax[1, 1].twinx()
    ax2.plot(t, r["T"] - 273.15, "r", label="temperature [degC]")
    ax2.set_ylabel("temperature [degC]", color="r")
    ax[1, 1].set_ylabel("loss power [kW]")
    for a in ax.flat:
        a.grid(True, alpha=0.3)
        a.legend(loc="best", fontsize=8)
    for a in ax[1]:
        a.set_xlabel("time [s]")
    fig.suptitle("Torsen T-1 under split traction (left wheel on ice), FMU co-simulation")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--fmu-dir", type=Path, default=fmubuild.DEFAULT_OUT)
    parser.add_argument("--out", type=Path, default=REPO / "out")
    args = parser.parse_args(argv)
    fmu = args.fmu_dir / "TorsenT1.fmu"
    if not fmu.exists():
        print(f"main_job: {fmu} is missing: build the FMUs first (make fmus)", file=sys.stderr)
        return 1
    r = run(fmu, args.out)
    end, slip = r["end"], r["slipping"]
    print("Torsen T-1, split traction, 5 s co-simulation (TorsenT1.fmu through fmpy)")
    print(f"  axle speeds at 5 s     left {end['w_L']:8.2f} rad/s   right {end['w_R']:8.2f} rad/s")
    print(f"  axle torques at 5 s    left {end['tau_axle_L']:8.1f} N.m     right {end['tau_axle_R']:8.1f} N.m")
    print(f"  bias ratio while slipping  {slip['bias_ratio'].min():.3f} .. {slip['bias_ratio'].max():.3f}"
          f"   (1/(eta_WG*eta_GW) at 5 s: {1 / (end['eta_WG_eff'] * end['eta_GW_eff']):.3f})")
    print(f"  efficiencies at 5 s    eta_WG {end['eta_WG_eff']:.4f}  eta_GW {end['eta_GW_eff']:.4f}")
    print(f"  loss power at 5 s      {end['P_loss'] / 1e3:.2f} kW, dissipated {end['E_loss'] / 1e3:.1f} kJ")
    print(f"  temperature rise       {end['T'] - SCENARIO['start_values']['T_start']:.2f} K")
    print(f"  wrote {r['csv']} and {r['png']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
