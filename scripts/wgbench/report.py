"""The one report writer: docs/benchmark.md (Markdown) from the figures."""
from __future__ import annotations

from .common import STEP_H, median as median_of
from .workprecision import cvode_to_euler
from .scenarios import RUMOCA_CONFIGS, WORM_DRIVE


def fmt_ns(x):
    return "n/a" if x is None else (f"{x:.0f} ns" if x >= 100 else f"{x:.1f} ns")


def fmt_s(x):
    if x is None:
        return "n/a"
    if x >= 1.0:
        return f"{x:.2f} s"
    if x >= 1e-3:
        return f"{x * 1e3:.2f} ms"
    return f"{x * 1e6:.0f} µs"


def fmt_ratio(x):
    if x is None:
        return ""
    return f"{x:.0f}x" if x >= 100 else (f"{x:.1f}x" if x >= 10 else f"{x:.2f}x")


def fmt_dev(x):
    return "" if x is None else f"{x:.1e}"


def latency_summary(lat: dict) -> list:
    """Per configuration: how many regimes meet the step-time targets, and how far the
    tail is above the machine's own (the noise floor measured with it)."""
    from .latency import TARGET_P9999_US, TARGET_TAIL_RATIO
    out = []
    for config in dict.fromkeys(r["config"] for r in lat["rows"]):
        rows = [r for r in lat["rows"] if r["config"] == config]
        met = [r for r in rows if r["p99.9"] <= TARGET_TAIL_RATIO * r["median"]
               and r["p99.99"] <= TARGET_P9999_US and r["allocations"] == 0]
        excess = max(r["p99.99"] / r["noise"]["p99.99"] for r in rows)
        evals = [r["evaluations"] for r in rows if r["evaluations"] is not None]
        out.append(f"- {config}: {len(met)} of {len(rows)} regimes meet the targets; the "
                   f"worst p99.99 is {excess:.1f}x the machine's noise floor of the same row"
                   + (f"; at most {max(evals)} model evaluations in one step" if evals else "")
                   + ".")
    return out


def render(res: dict) -> str:
    mi, sizes = res["machine"], res["sizes"]
    busy = res["wall_cpu"] > 1.15
    L = ["# WormGear benchmark", "",
         f"Machine: {mi['cpu']}, {mi['cores']} cores ({mi['usable_cores']} usable); "
         f"{mi['compiler']}; {mi['system']}.",
         f"Software: Python {mi['python']}, fmpy {mi['fmpy']}, rumoca {mi['rumoca']}, "
         f"numpy {mi['numpy']}. FMUs and C drivers compiled with -O2.",
         f"Run: {res['date']}, {res['mode']} sizes, {res['elapsed_s']:.0f} s in all; load average "
         f"{mi['load_start']:.2f} at the start, {res['load_end']:.2f} at the end; median wall/CPU "
         f"time of the C loops {res['wall_cpu']:.2f} (1.00: the benchmark had its cores to itself).",
         f"Command: `{res['command']}`", ""]
    if busy:
        L += ["**The machine was busy during this run: wall times are inflated and ratios between "
              "short and long runs are biased; the CPU column is the steadier figure. Rerun on "
              "a quiet machine.**", ""]
    L += ["Every figure is the median of repeated runs; every ratio is taken within this run, "
          "from wall times. "
          f"Per-step loops run {sizes['c_steps']:,} steps (C) or {sizes['py_steps']:,} steps "
          f"(fmpy) of h = {STEP_H:g} s with sinusoidal inputs, reading all outputs after each "
          "step. Max deviation: the largest difference from the oracle reference over the "
          "output grid, relative to the largest magnitude of the compared output.", "",
          "| Item | Wall (median) | CPU (median) | Ratio | Max deviation | Notes |",
          "|---|---|---|---|---|---|"]

    def row(item, wall, cpu="", ratio="", dev="", note=""):
        L.append(f"| {item} | {wall} | {cpu} | {ratio} | {dev} | {note} |")

    def section(title):
        L.append(f"| **{title}** | | | | | |")

    section("Per step from C (ratio: to the physics floor of the same FMU)")
    for name, r in res["c_step"].items():
        fl = r["floor"]["wall"]
        row(f"{name}: CS step (set inputs, fmi2DoStep, get outputs)", fmt_ns(r["cs"]["wall"]),
            fmt_ns(r["cs"]["cpu"]), fmt_ratio(r["cs"]["wall"] / fl), "",
            f"{len(res['outputs'][name])} outputs read")
        row(f"{name}: ME evaluation (fmi2GetDerivatives after new time, inputs, states)",
            fmt_ns(r["me"]["wall"]), fmt_ns(r["me"]["cpu"]), fmt_ratio(r["me"]["wall"] / fl), "",
            "includes fmi2SetTime, fmi2SetReal, fmi2SetContinuousStates")
        row(f"{name}: physics floor (model and physics only)", fmt_ns(fl),
            fmt_ns(r["floor"]["cpu"]), "1.00x", "",
            "one model evaluation + Euler update, no FMI layer")
    section("Per step through fmpy FMU2Slave (ratio: to the CS step from C)")
    for name, r in res["fmpy_step"].items():
        row(f"{name}: CS step via FMU2Slave", fmt_ns(r["wall"]), fmt_ns(r["cpu"]),
            fmt_ratio(r["wall"] / res["c_step"][name]["cs"]["wall"]), "",
            "setReal, doStep, getReal through ctypes")
    for key, sc in res["scenarios"].items():
        section(f"Scenario {sc['fmu']}, {sc['end']:g} s, {sc['points']} points "
                f"(ratio: wall time to the FMU from C)")
        for r in sc["rows"]:
            row(r["peer"], fmt_s(r["wall_s"]), fmt_s(r["cpu_s"]), fmt_ratio(r["ratio"]),
                fmt_dev(r["deviation"]), r["note"])
    for key, case in res.get("stiff", {}).items():
        section(f"Stiff regime: {case['title']} (1 s simulated; deviation: to the FMU's CS "
                "at a 1 ms step)")
        for r in case["rows"]:
            row(r["peer"], fmt_s(r["wall_s"]), fmt_s(r["cpu_s"]), "", fmt_dev(r["deviation"]),
                r["note"])
    section("Build and size")
    b = res["build"]
    row("all FMUs, from scratch (generate, compile, zip)", fmt_s(b["total_s"]), "", "", "",
        f"median of {len(b['totals'])} builds")
    for name, kb in b["size_kb"].items():
        row(f"{name}.fmu", f"{kb:.1f} kB", "", "", "",
            f"binary {b['binary_kb'][name]:.1f} kB; build {b['per_fmu_s'][name]:.2f} s")
    sw = res["sweep"]
    section(f"Sweep: the {WORM_DRIVE.fmu} scenario N times, {sw['swept']} "
            "(ratio: wall time per scenario to that of the largest N)")
    for r in sw["rows"]:
        row(f"N = {r['n']}, {r['threads']} thread{'s' if r['threads'] > 1 else ''}",
            fmt_s(r["wall_s"]), fmt_s(r["cpu_s"]), fmt_ratio(r["linearity"]), "",
            f"{r['per_scenario_us']:.0f} µs per scenario"
            + (f"; speedup to 1 thread {r['speedup']:.2f}x; busy cores (CPU/wall) "
               f"{r['cpu_s'] / r['wall_s']:.2f}" if r["threads"] > 1 else ""))
    lat = res.get("latency")
    if lat:
        section(f"Step-time distribution, h = {lat['h'] * 1e3:g} ms, {lat['steps']:,} steps, one "
                "core, thread CPU time (wall column: median / p99 / p99.9 / p99.99 / max)")
        for r in lat["rows"]:
            row(f"{r['title']}, {r['config']}",
                " / ".join(f"{r[q]:.1f}" for q in ("median", "p99", "p99.9", "p99.99", "max"))
                + " µs", "", fmt_ratio(r["p99.9"] / r["median"]), "",
                f"{r['allocations']} allocations in the loop; most model evaluations in a step: "
                + ("not reported" if r["evaluations"] is None else str(r["evaluations"]))
                + "; machine noise floor " + " / ".join(f"{r['noise'][q]:.1f}" for q in
                                                         ("median", "p99.9", "p99.99"))
                + " µs")
    section("Targets")
    for t in res["targets"]:
        row(t["target"], t["value"], "", "", "", "met" if t["met"] else "**missed**")
    L.append("")
    for key, sc in res["scenarios"].items():
        L.append(f"Scenario {sc['fmu']}: {sc['title']}; compared: {', '.join(sc['compare'])}; "
                 f"output grid {sc['grid']:g} s.")
    L.append("fmpy runs use the unzipped FMU (no unzip per run) and simulate_fmu's defaults "
             "otherwise (it validates the model description each run). rumoca simulates a "
             "wrapper that instantiates the twin WormGear.FMU.<Name> with the same parameters "
             "and binds its inputs to the same constants. A sweep starts its threads anew, each "
             "scenario is one instantiate-run-free in its thread, all on one loaded library; "
             "the two-thread speedup needs the second core idle, which a shared machine does "
             "not always grant.")
    if lat:
        L += ["", f"Step-time distribution (fmu/bench/bench_latency.c): a C host pinned to one "
              f"core runs each regime for {lat['steps']:,} steps of {lat['h'] * 1e3:g} ms (set "
              "inputs, fmi2DoStep, get one output), timing every step in thread CPU time; the "
              f"inputs reverse every {lat['half_period']} steps (drive and coast, or drive and "
              "back-drive), which is where the costly steps are. Ratio: p99.9 to the median. "
              "Reading the clock costs about "
              f"{median_of([r['clock_us'] for r in lat['rows']]) * 1e3:.0f} ns per step, included. "
              "The machine noise floor (median / p99.9 / p99.99) times a fixed arithmetic "
              "loop of about a microsecond the same way, once after every step of the row: "
              "a tail the loop has too is the machine's (other work on the shared cores, "
              "interrupts), not the FMU's. "
              "Allocations are counted through the callback functions during the timed loop; "
              "the most model evaluations in one step come from a second, untimed run with the "
              "FMU's logStatistics category on (where it has one)."]
        L += [""] + latency_summary(lat)
    wp = res.get("work_precision")
    if wp:
        L += ["", "## Work-precision", "",
              f"Error against the reference ({wp['reference']}), the largest over the outputs "
              f"and the points of a {wp['grid']:g} s grid, relative to the largest magnitude of "
              f"the output, versus wall time per simulated second ({wp['end']:g} s simulated). "
              "Host C: fmu/bench/bench_precision.c, instantiation to free, the tolerance passed "
              "through fmi2SetupExperiment; host fmpy: simulate_fmu (its overhead included). "
              "omc's Euler FMU takes one step per communication step; its CVODE FMU integrates "
              "at the model's experiment tolerance (it ignores the one of fmi2SetupExperiment), "
              "so each CVODE tolerance is an export of a wrapper model with that tolerance, "
              "run at several communication steps. `our CS, fixedSteps = 1` is the real-time "
              "configuration (one fixed implicit step per communication step, no error "
              "control; [realtime.md](realtime.md)): its error follows the communication step."]
        spans = [s for s in (cvode_to_euler(sc["rows"]) for sc in wp["scenarios"].values()) if s]
        if spans:
            lo, hi = min(s[0] for s in spans), max(s[1] for s in spans)
            L += ["", f"omc's CVODE FMU errs {lo:.2g} to {hi:.2g} times as much as its Euler "
                  "FMU at the same communication step, over all its tolerances"
                  + (": it is never more accurate, so in this export a tighter tolerance buys "
                     "nothing beyond what the communication step allows (a looser one costs "
                     "accuracy)." if lo > 0.99 else ".")]
        if wp["omc"]:
            L += ["", f"**No OpenModelica rows: {wp['omc']}.**"]
        L += ["", f"![work-precision]({res.get('plot', 'work-precision.png')})", ""]
        for key, sc in wp["scenarios"].items():
            check = ("" if not sc["oracle"] else
                     f"; the numpy oracle (RK4, dt {sc['oracle']['dt']:g}) is "
                     f"{sc['oracle']['deviation']:.1e} from the reference")
            L += [f"**{sc['title']}** ({sc['fmu']}; compared: {', '.join(sc['compare'])}{check})",
                  "",
                  "| Method | Host | Setting | Wall per simulated second | Error |",
                  "|---|---|---|---|---|"]
            for r in sc["rows"]:
                L.append(f"| {r['method']} | {r['host']} | {r['setting']} | "
                         f"{fmt_s(r['per_sim_s'])} | {r['error']:.1e} |")
            L.append("")
    prof = res.get("profile")
    if prof:
        L += ["", "Where the gear's CS step spends its instructions (callgrind, the step loop only, "
              f"self cost, largest first; {prof['instructions_per_step']:.0f} instructions and "
              f"{prof['evaluations_per_step']:.2f} model evaluations per step):", "",
              "| Function | Share | Instructions per step |", "|---|---|---|"]
        for p in prof["rows"]:
            L.append(f"| {p['function']} | {p['share'] * 100:.1f} % | {p['per_step']:.0f} |")
        L += ["", f"The gear's CS step costs {prof['evaluations_per_step']:.2f} model evaluations: "
              "with the thermal model off its derivatives (E_loss, E_heat, T) do not depend on "
              "its states, so over a step with the inputs held one evaluation and an Euler update "
              "are the exact answer, which the co-simulation solver takes. Of the rest, the "
              f"integrator's own arithmetic takes {prof['integrator_share'] * 100:.0f} % and the "
              f"FMI layer's argument checks in get/set/doStep {prof['fmi_share'] * 100:.0f} % "
              "(reading 11 outputs after every step is most of it)."]
    return "\n".join(L) + "\n"
