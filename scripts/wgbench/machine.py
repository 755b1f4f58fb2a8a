"""The machine the benchmark ran on."""
from __future__ import annotations

import os
import platform
import subprocess
from pathlib import Path

import numpy as np


def machine_info() -> dict:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cc = os.environ.get("CC", "cc")
    try:
        compiler = subprocess.run([cc, "--version"], capture_output=True, text=True,
                                  check=True).stdout.splitlines()[0].strip()
    except (OSError, subprocess.CalledProcessError, IndexError):
        compiler = cc
    import fmpy
    try:
        import rumoca
        rumoca_version = rumoca.version()
    except Exception:  # noqa: BLE001 - reported, not fatal
        rumoca_version = "not installed"
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    return dict(cpu=cpu, cores=os.cpu_count(), usable_cores=usable, compiler=compiler,
                system=f"{platform.system()} {platform.release()} {platform.machine()}",
                python=platform.python_version(), fmpy=fmpy.__version__, rumoca=rumoca_version,
                numpy=np.__version__, load_start=os.getloadavg()[0])
