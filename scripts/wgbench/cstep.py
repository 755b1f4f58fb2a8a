"""Per-step cost from C: the CS step, one ME evaluation and the physics floor."""
from __future__ import annotations

import math

from .common import STEP_H, Sizes, log, run_driver


# Per-step loops: step STEP_H and sinusoidal inputs "name": (offset, amplitude), period
# PERIOD steps; parameters as FMU start values. The outputs read are all Real outputs.
STEP_SPECS = {
    "SunPlanetWormGear": dict(
        params={},
        inputs={"w_P": (0.0, 100.0), "w_C": (0.0, 10.0), "tau_S": (0.0, 50.0), "Q_flow": (0.0, 0.0)}),
    "WormDrive": dict(
        params={"eta_WG": 0.8, "eta_GW": 0.6, "p_th": 20.0, "mu_WC": 1e-4, "mu_SC": 0.02},
        inputs={"tau_worm": (0.0, 1.0), "tau_sun": (0.0, 2.0), "Q_flow": (0.0, 0.0)}),
    "TorsenT1": dict(
        params={"ratio": 4.0, "eta_WG": 0.75, "eta_GW": 0.5, "mu_WC": 0.01, "mu_SC": 0.05,
                "p_th": 10.0},
        inputs={"tau_case": (0.0, 200.0), "tau_left": (0.0, 20.0), "tau_right": (0.0, 150.0),
                "w_case": (0.0, 0.0), "a_case": (0.0, 0.0), "Q_flow": (0.0, 0.0)}),
}


def step_inputs_args(spec: dict) -> list:
    args = []
    for name, (off, amp) in spec["inputs"].items():
        args += ["-u", f"{name}={off!r},{amp!r}"]
    return args


def c_per_step(exe: dict, models: dict, sizes: Sizes) -> dict:
    out = {}
    for name, m in models.items():
        spec = STEP_SPECS[name]
        common = [*m.value_args(spec["params"]), *step_inputs_args(spec),
                  *sum((["-o", y] for y in m.outputs), []), "-h", repr(STEP_H),
                  "-n", str(sizes.c_steps), "-r", str(sizes.c_reps)]
        log(f"C per-step: {name}")
        cs = run_driver([exe["fmu"], "step", m.dir, name, *common])
        floor = run_driver([exe[name], *common])
        me = run_driver([exe["fmu"], "derivs", m.dir, name, *common, "-x", str(m.nx)])
        for what, r in (("cs", cs), ("floor", floor), ("me", me)):
            finals = [v for k, v in r["extra"].items() if k.startswith("final ")]
            if not finals or not all(math.isfinite(v) for v in finals):
                raise RuntimeError(f"{name} {what}: outputs not finite after the loop")
        out[name] = dict(cs=cs, floor=floor, me=me)
    return out
