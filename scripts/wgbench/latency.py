"""Step-time distribution (fmu/bench/bench_latency.c): every regime of issue 20 timed step
by step at h = 1 ms, pinned to one core, in the default (adaptive) configuration and, where
the FMU has the parameter, with fixedSteps = 1 (the real-time configuration)."""
from __future__ import annotations

import dataclasses

from .common import Sizes, log, run_lines

LATENCY_H = 1e-3
HALF_PERIOD = 250   # steps: the inputs reverse every 0.25 s
TARGET_TAIL_RATIO = 5.0      # p99.9 <= 5x the median
TARGET_P9999_US = 20.0
QUANTILES = ("median", "p99", "p99.9", "p99.99", "max")


@dataclasses.dataclass(frozen=True)
class Regime:
    """Inputs alternate between off + amp and off - amp: name: (off, amp)."""
    key: str
    fmu: str
    title: str
    params: dict
    inputs: dict
    output: str


_SPLIT = {"tau_case": (0.0, 200.0), "tau_left": (0.0, -20.0), "tau_right": (0.0, -150.0)}
_DRIVE = {"eta_WG": 0.8, "eta_GW": 0.6, "p_th": 20.0, "mu_WC": 1e-4, "mu_SC": 0.02}
_GEOMETRY = {"frictionParameterization": 1, "alpha": 0.3490658503988659, "J_P": 0.001}
_HOIST = _GEOMETRY | {"ratio": 30.0, "lambda": 0.08726646259971647, "k": 0.08}
_LOCKING = _GEOMETRY | {"ratio": 25.0, "lambda": 0.05235987755982988, "k": 0.06}
REGIMES = (
    Regime("gear", "SunPlanetWormGear", "SunPlanetWormGear, worm speed reversing against "
           "a sun torque", {}, {"w_P": (0.0, 100.0), "w_C": (0.0, 0.0), "tau_S": (50.0, 0.0)},
           "tau_P"),
    Regime("torsen_smooth", "TorsenT1", "TorsenT1 default set (smooth law), drive and coast, "
           "split loads", {}, _SPLIT, "w_L"),
    Regime("torsen_stick_slip", "TorsenT1", "TorsenT1 stick/slip (eta_GW 0.15), drive and "
           "coast, loads split beyond its bias", {"eta_GW": 0.15},
           {"tau_case": (0.0, 200.0), "tau_left": (0.0, 0.0), "tau_right": (0.0, -190.0)}, "w_L"),
    Regime("torsen_self_locking", "TorsenT1", "TorsenT1 self-locking (eta_GW -0.1), drive and "
           "coast", {"eta_GW": -0.1}, _SPLIT, "w_L"),
    Regime("torsen_stiff", "TorsenT1", "TorsenT1 p_th 1e-3 W (stiff smooth law), drive and "
           "coast", {"p_th": 1e-3}, _SPLIT, "w_L"),
    Regime("worm_drive", "WormDrive", "WormDrive drive and back-drive (worm torque +-0.2 N.m "
           "against a load of -+1 N.m on the sun)", _DRIVE,
           {"tau_worm": (0.0, 0.2), "tau_sun": (0.0, -1.0)}, "w_S"),
    Regime("worm_creep", "WormDrive", "WormDrive self-locking creep (lambda 3 deg, k 0.06, "
           "p_th 1e-3 W), worm torque 1 / 0 N.m against 50 N.m",
           {"frictionParameterization": 1, "alpha": 0.3490658503988659,
            "lambda": 0.05235987755982988, "k": 0.06, "p_th": 1e-3, "J_P": 0.001, "J_S": 0.5},
           {"tau_worm": (0.5, 0.5), "tau_sun": (-50.0, 0.0)}, "w_S"),
    Regime("worm_heavy_hoist", "WormDrive", "WormDrive limit law: 600 kg hoist (ratio 30, "
           "lambda 5 deg, k 0.08: eta_GW 0.027, J_S 6), worm torque 20 / 0 N.m against 196.2 N.m",
           _HOIST | {"J_S": 6.0}, {"tau_worm": (10.0, 10.0), "tau_sun": (-196.2, 0.0)}, "w_S"),
    Regime("worm_heavy_self_locking", "WormDrive", "WormDrive limit law: 100 kg.m2 drum on a "
           "self-locking worm (lambda 3 deg, k 0.06), worm torque 60 / 0 N.m (lift, stop, hold) "
           "against 500 N.m", _LOCKING | {"J_S": 100.0},
           {"tau_worm": (30.0, 30.0), "tau_sun": (-500.0, 0.0)}, "w_S"),
)


def configurations(model) -> list:
    """(label, extra parameters): adaptive always, fixedSteps = 1 where the FMU has it."""
    out = [("adaptive (default)", {})]
    if "fixedSteps" in model.vars:
        out.append(("fixedSteps = 1", {"fixedSteps": 1}))
    return out


def latency(exe: dict, models: dict, sizes: Sizes) -> dict:
    rows = []
    for regime in REGIMES:
        m = models[regime.fmu]
        for config, extra in configurations(m):
            log(f"latency {regime.key}, {config}")
            values = run_lines([exe["latency"], m.dir, regime.fmu, HALF_PERIOD,
                                *m.value_args({**regime.params, **extra}),
                                *sum((["-u", f"{k}={o!r},{a!r}"]
                                      for k, (o, a) in regime.inputs.items()), []),
                                "-o", regime.output, "-h", repr(LATENCY_H),
                                "-n", str(sizes.latency_steps)])
            us = {q: values[q] * 1e-3 for q in QUANTILES}
            noise = {q: values[f"noise_{q}"] * 1e-3 for q in QUANTILES}
            rows.append(dict(key=regime.key, fmu=regime.fmu, title=regime.title, config=config,
                             **us, noise=noise, clock_us=values["clock"] * 1e-3,
                             allocations=int(values["allocations"]),
                             evaluations=(int(values["evaluations"])
                                          if values["evaluations"] >= 0 else None),
                             steps=int(values["steps"]), cpu=int(values.get("cpu", -1))))
    return dict(h=LATENCY_H, half_period=HALF_PERIOD, steps=sizes.latency_steps, rows=rows)


def latency_targets(res: dict) -> list:
    """One row per regime and configuration: both tail targets and no allocation."""
    out = []
    for r in res["rows"]:
        tail = r["p99.9"] / r["median"]
        met = tail <= TARGET_TAIL_RATIO and r["p99.99"] <= TARGET_P9999_US and r["allocations"] == 0
        why = []
        if tail > TARGET_TAIL_RATIO:
            why.append(f"p99.9 is {tail:.0f}x the median")
        if r["p99.99"] > TARGET_P9999_US:
            why.append(f"p99.99 {r['p99.99']:.0f} us")
        if r["allocations"]:
            why.append(f"{r['allocations']} allocations")
        if why and r["noise"]["p99.99"] > TARGET_P9999_US / 2:
            why.append(f"the machine's own p99.99 {r['noise']['p99.99']:.0f} us")
        out.append(dict(
            target=f"{r['title']}, {r['config']}: p99.9 <= {TARGET_TAIL_RATIO:g}x median, "
                   f"p99.99 <= {TARGET_P9999_US:g} us, 0 allocations per step",
            value=(f"median {r['median']:.1f} us, p99.9 {r['p99.9']:.1f} us ({tail:.1f}x), "
                   f"p99.99 {r['p99.99']:.1f} us, {r['allocations']} allocations"
                   + ("" if met else "; missed: " + ", ".join(why))),
            met=met))
    return out
