#!/usr/bin/env python3
"""The "rig" data of docs/calibration.md: a worm-drive test bench (ratio 25, motor on the
worm, a weight on the sun shaft) measured at two oil temperatures, each in drive (the motor
lifts the weight) and back-drive (the weight overhauls a weak motor). The rig is not our
model: its mesh efficiencies fall at low sliding speed (a Stribeck-like term) and with
cold oil, its sun bearing has viscous friction, and its speed sensor has noise. The
constant-efficiency gear fitted to it therefore shows both a good fit and the model-form
error in its residuals.

  python scripts/make_rig_data.py [--out examples/calibration]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
RATIO, J_P, J_S = 25.0, 2e-3, 0.6          # kg.m2
MU_SC = 0.02                                # N.m.s/rad, the sun bearing
NOISE = 0.004                               # rad/s, the speed sensor's standard deviation
DT, SAMPLE, STOP = 1e-4, 1e-3, 3.0          # s
LOAD = -30.0                                # N.m on the sun: the weight

# efficiencies of the rig at full sliding speed, by oil temperature (degC)
RIG = {40: dict(eta_WG=0.80, eta_GW=0.55), 80: dict(eta_WG=0.86, eta_GW=0.64)}
# the motor torque on the worm: lift (steps to 2.0 N.m) and a weak hold (0.4 N.m)
RUNS = {"drive": [(0.0, 0.0), (0.2, 2.0)], "backdrive": [(0.0, 0.0), (0.2, 0.4)]}


def efficiency(eta_full: float, w_P: float) -> float:
    """Lower at low sliding speed: the thread's mixed friction (not in our model)."""
    return eta_full * (1.0 - 0.12 * np.exp(-abs(w_P) / 15.0))


def acceleration(w_S: float, tau_worm: float, eta: dict) -> float:
    """The sun's acceleration, with the worm rigid on the sun (carrier fixed)."""
    w_P = RATIO * w_S
    tau_sun = LOAD - MU_SC * w_S
    e_wg, e_gw = efficiency(eta["eta_WG"], w_P), efficiency(eta["eta_GW"], w_P)
    a_drive = (e_wg * RATIO * tau_worm + tau_sun) / (J_S + e_wg * RATIO**2 * J_P)
    # the worm drives while it puts power into the mesh, moving or about to move
    moving = w_P if abs(w_P) > 1e-9 else RATIO * a_drive
    if (tau_worm - J_P * RATIO * a_drive) * moving >= 0.0:
        return a_drive
    return (e_gw * tau_sun + RATIO * tau_worm) / (e_gw * J_S + RATIO**2 * J_P)


def motor_torque(t: float, steps) -> float:
    value = 0.0
    for t_on, v in steps:
        if t >= t_on:
            value = v
    return value


def run(steps, eta: dict, rng) -> np.ndarray:
    n = int(round(STOP / SAMPLE))
    per = int(round(SAMPLE / DT))
    w, rows = 0.0, []
    for k in range(n + 1):
        t = k * SAMPLE
        rows.append((t, motor_torque(t, steps), LOAD, w + rng.normal(0.0, NOISE)))
        for j in range(per):                      # RK4 within the sample, the torque held
            tau = motor_torque(t + j * DT, steps)
            k1 = acceleration(w, tau, eta)
            k2 = acceleration(w + 0.5 * DT * k1, tau, eta)
            k3 = acceleration(w + 0.5 * DT * k2, tau, eta)
            k4 = acceleration(w + DT * k3, tau, eta)
            w += DT * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0
    return np.array(rows)


def write(path: Path, rows: np.ndarray, oil: int, kind: str) -> None:
    header = ["# a worm-drive test bench (scripts/make_rig_data.py): the motor torque on the worm "
              "and the weight on the sun as applied, the sun speed as measured",
              f"# oil temperature: {oil} degC; run: {kind}",
              "time,tau_worm,tau_sun,w_S", "# units: s,N.m,N.m,rad/s"]
    body = [f"{t:.3f},{float(tw)!r},{float(ts)!r},{w:.6f}" for t, tw, ts, w in rows]
    path.write_text("\n".join(header + body) + "\n")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=REPO / "examples" / "calibration")
    a = p.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(20261222)
    for oil, eta in RIG.items():
        for kind, steps in RUNS.items():
            path = a.out / f"rig_{oil}C_{kind}.csv"
            write(path, run(steps, eta, rng), oil, kind)
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
