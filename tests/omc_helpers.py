"""OpenModelica from the tests: find omc, run a script, simulate a model, read its result.

omc is not installable from this project's package sources; the tests use it where it is
installed (on PATH, or the executable $WORMGEAR_OMC names) and skip with that reason
elsewhere. Always with the new frontend (-d=newInst) unless a test asks for the old one.
"""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from wormgear import fmubuild

OMC = os.environ.get("WORMGEAR_OMC") or shutil.which("omc")
needs_omc = pytest.mark.skipif(
    OMC is None, reason="OpenModelica's omc is not installed: put it on PATH or set WORMGEAR_OMC")
PACKAGE = (fmubuild.REPO / "WormGear.mo").as_posix()


def run_script(lines: list[str], cwd: Path, new_frontend: bool = True, timeout: float = 900) -> str:
    """Run an omc script (lines of Modelica scripting) in cwd; its output."""
    script = Path(cwd) / "script.mos"
    script.write_text("\n".join(lines) + "\n")
    flags = ["-d=newInst"] if new_frontend else []
    p = subprocess.run([OMC, *flags, script.name], cwd=cwd, capture_output=True, text=True,
                       timeout=timeout)
    return p.stdout + p.stderr


def simulate(model: str, cwd: Path, new_frontend: bool = True, source: str | None = None,
             **experiment) -> tuple[str, Path | None]:
    """checkModel and simulate a class of WormGear.mo (or of an extra source text loaded
    after it); (the omc output, the result file or None)."""
    lines = [f'loadFile("{PACKAGE}"); getErrorString();']
    if source is not None:
        (Path(cwd) / "extra.mo").write_text(source)
        lines.append('loadFile("extra.mo"); getErrorString();')
    options = "".join(f", {k}={v}" for k, v in experiment.items())
    lines += [f"checkModel({model}); getErrorString();",
              f'r := simulate({model}{options}); getErrorString();',
              "r.resultFile;", "r.messages;"]
    out = run_script(lines, cwd, new_frontend)
    result = Path(cwd) / f"{model}_res.mat"
    return out, (result if result.exists() and result.stat().st_size > 0 else None)


def read_result(path: Path) -> dict:
    """An OpenModelica (Dymola-layout) MAT v4 result as {variable name: array over time}."""
    from scipy.io import loadmat
    mat = loadmat(str(path), chars_as_strings=False)
    names = ["".join(col).rstrip("\0 ") for col in mat["name"].T]
    info = mat["dataInfo"]
    if info.shape[0] != 4:
        info = info.T
    data_1, data_2 = mat["data_1"], mat["data_2"]
    if data_2.shape[0] > data_2.shape[1] and data_2.shape[1] == len(
            [i for i in range(info.shape[1]) if info[0, i] in (0, 2)]):
        data_2 = data_2.T
    time = data_2[0]
    out = {}
    for i, name in enumerate(names):
        which, column = int(info[0, i]), int(info[1, i])
        sign, row = (1.0 if column >= 0 else -1.0), abs(column) - 1
        if which == 1:
            source = data_1 if data_1.shape[1] == 2 else data_1.T
            out[name] = np.full(time.shape, sign * source[row][0])
        else:
            out[name] = sign * data_2[row]
    out["time"] = time
    return out
