"""The native build as `wormgear build` runs it: the C compiler checked first (a missing one
is named with how to get it on this system), every FMU built in a staging folder beside
the output and moved into place only when all of them are done, so that a failed build
leaves neither half-made FMUs nor a work folder behind."""
from __future__ import annotations

import dataclasses
import os
import shutil
import sys
import tempfile
from pathlib import Path

from . import fmubuild
from .errors import UserError


def compiler_help(cc: str, platform: str = sys.platform) -> str:
    """How to get a C compiler on this operating system."""
    if platform.startswith("win"):
        how = ("on Windows, use the FMUs that come prebuilt with the wheel (no compiler "
               "needed), or install MSYS2 with its mingw-w64 gcc and put its bin folder on PATH")
    elif platform == "darwin":
        how = "on macOS, install Apple's command line tools: xcode-select --install"
    else:
        how = ("on Debian or Ubuntu: sudo apt-get install gcc (or build-essential); on other "
               "Linux distributions, install gcc or clang with the package manager")
    prebuilt = ""
    if fmubuild.INSTALLED and (fmubuild.PACKAGED_FMUS / "WormDrive.fmu").exists():
        prebuilt = (" You need no build to simulate: the FMUs that came with the package "
                    f"({fmubuild.PACKAGED_FMUS}) are used whenever none is built, so "
                    "`wormgear simulate`, `map`, `sweep` and `linearize` run as they are.")
    return (f"the C compiler '{cc}' is not installed (or not on PATH): {how}; "
            "or name another compiler with the CC environment variable." + prebuilt)


def check_compiler(platform: fmubuild.Platform | None = None) -> None:
    platform = platform or fmubuild.native_platform()
    if not platform.installed():
        raise UserError(compiler_help(platform.cc()))


def build(out_dir: Path, variant: str, names, targets=None) -> list:
    """Build `names` into out_dir (FMI 2.0) and fmubuild.fmi3_dir(out_dir) (FMI 3.0), all or
    nothing: the FMUs appear there only once every one of them is built."""
    check_compiler()
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".wormgear-build-", dir=out_dir.parent))
    try:
        stage_out = stage / "fmus"
        built = [fmubuild.build_fmu(n, stage_out, variant, work_root=stage / "work",
                                    targets=targets, out_dir3=fmubuild.fmi3_dir(stage_out))
                 for n in names]
        out3 = fmubuild.fmi3_dir(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        out3.mkdir(parents=True, exist_ok=True)
        results = []
        for r in built:   # same file system: each move is a rename
            os.replace(fmubuild.fmi3_dir(stage_out) / r.path.name, out3 / r.path.name)
            os.replace(r.path, out_dir / r.path.name)
            results.append(dataclasses.replace(r, path=out_dir / r.path.name))
        return results
    finally:
        shutil.rmtree(stage, ignore_errors=True)
