"""Build the FMUs from scratch (time, size), unzip them, compile the C drivers."""
from __future__ import annotations

import os
import subprocess
import time
import zipfile
from pathlib import Path

from wormgear import fmubuild

from .common import BENCH_SRC, CFLAGS, HOST_SRC, Sizes, median


def build_fmus(work: Path, sizes: Sizes) -> tuple[dict, Path]:
    """Builds every FMU from scratch `sizes.builds` times; returns the figures and the
    directory of the last build."""
    totals, per_fmu = [], {}
    for i in range(sizes.builds):
        out = work / f"build{i}" / "fmus"
        t0 = time.perf_counter()
        results = fmubuild.build_all(out)
        totals.append(time.perf_counter() - t0)
        for r in results:
            per_fmu.setdefault(r.name, []).append(r.seconds)
    sizes_kb, binaries_kb = {}, {}
    for r in results:
        sizes_kb[r.name] = r.path.stat().st_size / 1024.0
        with zipfile.ZipFile(r.path) as z:
            binaries_kb[r.name] = sum(i.file_size for i in z.infolist()
                                      if i.filename.startswith("binaries/")) / 1024.0
    return dict(total_s=median(totals), totals=totals,
                per_fmu_s={k: median(v) for k, v in per_fmu.items()},
                size_kb=sizes_kb, binary_kb=binaries_kb), out


def unzip_fmus(fmu_dir: Path, work: Path) -> dict:
    dirs = {}
    for name in fmubuild.MODEL_NAMES:
        d = work / "unzipped" / name
        with zipfile.ZipFile(fmu_dir / f"{name}.fmu") as z:
            z.extractall(d)
        dirs[name] = d
    return dirs


def compile_drivers(work: Path, unzipped: dict) -> dict:
    cc = os.environ.get("CC", "cc")
    out = work / "drivers"
    out.mkdir(parents=True, exist_ok=True)
    exe, cmds = {}, []
    # the FMI hosts: per-step loops and scenarios, the step-time distribution, work-precision
    for key, source in (("fmu", "bench_fmu"), ("latency", "bench_latency"),
                        ("precision", "bench_precision")):
        exe[key] = out / source
        cmds.append([cc, *CFLAGS, "-I", str(BENCH_SRC), "-I", str(HOST_SRC), "-I",
                     str(fmubuild.fmi_headers_dir()), str(BENCH_SRC / f"{source}.c"), "-o",
                     str(exe[key]), "-ldl", "-lpthread", "-lm"])
    for name, d in unzipped.items():
        exe[name] = out / f"bench_floor_{name}"
        cmds.append([cc, *CFLAGS, "-I", str(BENCH_SRC), "-I", str(d / "sources"),
                     "-I", str(fmubuild.fmi_headers_dir()), str(BENCH_SRC / "bench_floor.c"), "-o", str(exe[name]), "-lm"])
    for cmd in cmds:
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"compiling a benchmark driver failed:\n{' '.join(cmd)}\n"
                               f"{r.stdout}{r.stderr}")
    return exe
