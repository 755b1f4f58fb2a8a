"""The Targets table: every target with its figure, met or missed."""
from __future__ import annotations

from .report import fmt_dev, fmt_ns, fmt_ratio, fmt_s
from .scenarios import RUMOCA_CONFIGS
from .latency import latency_targets
from .stiff import TARGET_STIFF_S
from .workprecision import wp_targets


TARGET_STEP_NS = 100.0
TARGET_FLOOR_RATIO = 5.0
TARGET_RUMOCA_RATIO = 100.0
TARGET_BUILD_S = 10.0
TARGET_SIZE_KB = 200.0
# Deviations below this are at the resolution of the reference itself (RK4 at half step
# against the FMU's integrator at rtol 1e-10): "equal accuracy" for the rumoca target.
ACCURACY_FLOOR = 1e-9

def targets(res: dict) -> list:
    gear = res["c_step"]["SunPlanetWormGear"]
    step_ns = gear["cs"]["wall"]
    floor_ratio = step_ns / gear["floor"]["wall"]
    out = [dict(target=f"gear FMU CS step from C <= {TARGET_STEP_NS:.0f} ns",
                value=fmt_ns(step_ns), met=step_ns <= TARGET_STEP_NS),
           dict(target=f"gear FMU CS step within {TARGET_FLOOR_RATIO:.0f}x of the physics floor",
                value=fmt_ratio(floor_ratio), met=floor_ratio <= TARGET_FLOOR_RATIO)]
    for key, sc in res["scenarios"].items():
        rows = {r["peer"]: r for r in sc["rows"]}
        c = rows["FMU CS from C"]
        for label, _ in RUMOCA_CONFIGS:
            rm = rows[label]
            if rm["wall_s"] is None:
                out.append(dict(target=f"{sc['fmu']} scenario >= {TARGET_RUMOCA_RATIO:.0f}x "
                                f"faster than {label}", value="rumoca unavailable", met=False))
                continue
            accurate = c["deviation"] <= max(rm["deviation"], ACCURACY_FLOOR)
            out.append(dict(
                target=f"{sc['fmu']} scenario >= {TARGET_RUMOCA_RATIO:.0f}x faster than {label}, "
                       "equal or better accuracy",
                value=f"{fmt_ratio(rm['ratio'])}; deviation {fmt_dev(c['deviation'])} vs "
                      f"{fmt_dev(rm['deviation'])}",
                met=rm["ratio"] >= TARGET_RUMOCA_RATIO and accurate))
    for key, case in res.get("stiff", {}).items():
        for r in case["rows"]:
            if "0.5 s" in r["peer"]:
                continue
            out.append(dict(target=f"{case['title']}: {r['peer']} <= {TARGET_STIFF_S:g} s wall "
                                   "per simulated second",
                            value=f"{fmt_s(r['wall_s'])}; deviation {fmt_dev(r['deviation'])}",
                            met=r["wall_s"] <= TARGET_STIFF_S))
    for name, r in res["c_step"].items():
        ratio = r["cs"]["wall"] / r["floor"]["wall"]
        out.append(dict(target=f"{name}: non-stiff CS step within 2x of the physics floor",
                        value=fmt_ratio(ratio), met=ratio <= 2.0))
    b = res["build"]
    out.append(dict(target=f"all FMUs built from scratch in <= {TARGET_BUILD_S:.0f} s",
                    value=fmt_s(b["total_s"]), met=b["total_s"] <= TARGET_BUILD_S))
    worst = max(b["size_kb"].values())
    out.append(dict(target=f"each FMU <= {TARGET_SIZE_KB:.0f} kB", value=f"largest {worst:.1f} kB",
                    met=worst <= TARGET_SIZE_KB))
    if "latency" in res:
        out += latency_targets(res["latency"])
    if "work_precision" in res:
        out += wp_targets(res["work_precision"])
    return out
