"""The command line: run every measurement, write the report, the plot and the JSON."""
from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

import sys

from . import (__doc__ as PACKAGE_DOC, build, cstep, fmpystep, latency, machine, profile,
               scenarios, stiff, sweep, targets, workprecision)
from .common import DEFAULT_OUT, FULL, QUICK, QUICK_OUT, REPO, ModelInfo, median, log
from .report import render


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=PACKAGE_DOC,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true",
                        help="tiny sizes (seconds): a smoke test, not a measurement")
    parser.add_argument("--out", type=Path, default=None,
                        help=f"Markdown result file (default {DEFAULT_OUT.relative_to(REPO)}, "
                             f"with --quick {QUICK_OUT.relative_to(REPO)})")
    parser.add_argument("--json", type=Path, default=None, help="also write the raw figures")
    parser.add_argument("--no-profile", action="store_true",
                        help="skip the callgrind profile of the gear step")
    parser.add_argument("--plot", type=Path, default=None,
                        help="work-precision plot (default docs/work-precision.png next to "
                             "--out's default; with --quick or --out: next to the result file)")
    parser.add_argument("--keep", action="store_true", help="keep the work directory")
    args = parser.parse_args(argv)
    sizes = QUICK if args.quick else FULL
    out = args.out or (QUICK_OUT if args.quick else DEFAULT_OUT)
    plot = args.plot or out.parent / "work-precision.png"
    t_start = time.perf_counter()
    work = Path(tempfile.mkdtemp(prefix="wormgear-bench-"))
    try:
        res = dict(mode="quick" if args.quick else "full", sizes=dataclasses.asdict(sizes),
                   date=datetime.datetime.now().strftime("%Y-%m-%d %H:%M"),
                   command=("python scripts/bench.py --quick" if args.quick
                            else "make bench  (= python scripts/bench.py)"))
        res["machine"] = machine.machine_info()
        log("building the FMUs from scratch")
        res["build"], fmu_dir = build.build_fmus(work, sizes)
        unzipped = build.unzip_fmus(fmu_dir, work)
        exe = build.compile_drivers(work, unzipped)
        models = {n: ModelInfo(n, d) for n, d in unzipped.items()}
        res["outputs"] = {n: m.outputs for n, m in models.items()}
        res["c_step"] = cstep.c_per_step(exe, models, sizes)
        res["fmpy_step"] = fmpystep.fmpy_per_step(models, sizes)
        res["scenarios"] = {sc.key: scenarios.peers(sc, exe, models, sizes, work)
                            for sc in scenarios.SCENARIOS}
        res["stiff"] = stiff.stiff(exe, models, sizes, work)
        res["sweep"] = sweep.sweep(exe, models, sizes)
        res["latency"] = latency.latency(exe, models, sizes)
        res["work_precision"] = workprecision.work_precision(exe, models, sizes, work)
        res["plot"] = plot.name
        workprecision.plot(res["work_precision"], plot)
        res["targets"] = targets.targets(res)
        gear_missed = not all(t["met"] for t in res["targets"][:2])
        res["profile"] = None
        if not args.quick and not args.no_profile and gear_missed:
            res["profile"] = profile.profile_gear_step(exe, models, work)
        ratios = [r[k]["wall"] / r[k]["cpu"] for r in res["c_step"].values()
                  for k in ("cs", "floor", "me") if r[k]["cpu"] > 0]
        res["wall_cpu"] = median(ratios)
        res["load_end"] = os.getloadavg()[0]
        res["elapsed_s"] = time.perf_counter() - t_start
        text = render(res)
    finally:
        if args.keep:
            log(f"work directory kept: {work}")
        else:
            shutil.rmtree(work, ignore_errors=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(res, indent=1, default=str))
    print(text)
    log(f"wrote {out}")
    return 0

