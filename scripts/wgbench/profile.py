"""Instruction profile (callgrind) of the gear's CS step."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from .common import STEP_H, log
from .cstep import STEP_SPECS, step_inputs_args


def callgrind_calls(path: Path) -> dict:
    """Calls per function name, summed over all call sites, from a callgrind output file."""
    import re
    names, calls, callee = {}, {}, None
    pattern = re.compile(r"^c?fn=\((\d+)\)(?: (.*))?$")
    for line in path.read_text(errors="replace").splitlines():
        m = pattern.match(line)
        if m:
            if m.group(2):
                names[m.group(1)] = m.group(2)
            if line.startswith("cfn="):
                callee = names.get(m.group(1), m.group(1))
            continue
        if line.startswith("calls=") and callee:
            calls[callee] = calls.get(callee, 0) + int(line[6:].split()[0])
    return calls


def callgrind_self_costs(out: Path, looped: int) -> tuple:
    """(total instructions, rows of function, share and instructions per loop pass, largest
    first) of a callgrind output file."""
    text = subprocess.run(["callgrind_annotate", "--inclusive=no", str(out)], capture_output=True,
                          text=True).stdout
    total, rows = None, []
    for line in text.splitlines():
        parts = line.split()
        if not parts or not parts[0][0].isdigit():
            continue
        count = int(parts[0].replace(",", ""))
        if "PROGRAM TOTALS" in line:
            total = count
            continue
        where = line.split(")", 1)[-1].strip() if "(" in parts[1] else " ".join(parts[1:])
        func = where.split(" [", 1)[0].split(":", 1)[-1]
        if total:
            rows.append(dict(function=func, share=count / total, per_step=count / looped))
    return total, rows


def profile_gear_step(exe: dict, models: dict, work: Path) -> dict | None:
    """Deterministic instruction profile (callgrind) of the gear's CS step loop: only the
    loop is collected (set inputs, fmi2DoStep, get outputs), with everything it calls."""
    valgrind = shutil.which("valgrind")
    if not valgrind or not shutil.which("callgrind_annotate"):
        return None
    name = "SunPlanetWormGear"
    m, spec = models[name], STEP_SPECS[name]
    out = work / "callgrind.gear"
    steps = 20000
    looped = steps + steps // 10 + 1   # the measured loop and its warm-up
    cmd = [valgrind, "--tool=callgrind", f"--callgrind-out-file={out}",
           "--toggle-collect=bench_step_loop*", str(exe["fmu"]), "step",
           str(m.dir), name, *m.value_args(spec["params"]), *step_inputs_args(spec),
           *sum((["-o", y] for y in m.outputs), []), "-h", repr(STEP_H), "-n", str(steps),
           "-r", "1"]
    log("profile: callgrind on the gear's CS step")
    if subprocess.run(cmd, capture_output=True, text=True).returncode != 0:
        return None
    total, rows = callgrind_self_costs(out, looped)
    if not rows:
        return None
    calls = callgrind_calls(out)
    return dict(rows=rows[:12], instructions_per_step=total / looped,
                evaluations_per_step=calls.get("model_evaluate", 0) / looped,
                integrator_share=sum(r["share"] for r in rows if r["function"] == "cosim_integrate"),
                fmi_share=sum(r["share"] for r in rows if r["function"].startswith(("wgl_", "fmi2"))))
