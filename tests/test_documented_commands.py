"""Every `wormgear` command that README.md, docs/*.md and the --help texts show is run as
written: from a folder of the reader's, in a checkout laid out as after `make run` (the
FMUs built by `wormgear build`, the first documented command, into the checkout's own
build folder), with no --fmu-dir and no WORMGEAR_FMU_DIR. Each must exit 0 and write the
files it says it wrote. Lines that name something only the reader has (a remote Dask
scheduler, a folder of other FMUs, result files of runs of their own) are placeholders:
each is listed with the reason, and the list is checked to cover exactly those.

test_package.py runs the commands that need no checkout from the installed wheel."""
from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from omc_helpers import OMC
from test_docs import COMMANDS
from wormgear import fmubuild

REPO = fmubuild.REPO
WORMGEAR = Path(sys.executable).with_name("wormgear")

# what a documented line names that only the reader has
PLACEHOLDERS = {
    "tcp://head-node:8786": "a Dask scheduler on the reader's cluster",
    "tcp://scheduler-host:8786": "a Dask scheduler on the reader's cluster",
    "path/to/": "a folder of the reader's",
    "out/run1.csv": "result files of the reader's own runs",
}
# the only setting a documented line changes: where a build may write on a shared machine
REWRITES = {"--out /tmp/fmus": "--out {tmp}/fmus"}


def placeholder(line: str) -> str | None:
    return next((why for key, why in PLACEHOLDERS.items() if key in line), None)


def distinct_lines() -> list[str]:
    """The documented lines in the order a reader meets them, each once; plots last (they
    read what the simulations before them wrote)."""
    seen, lines = set(), []
    for _, line in COMMANDS:
        if line not in seen:
            seen.add(line)
            lines.append(line)
    return sorted(lines, key=lambda ln: (ln.split()[1] == "plot", lines.index(ln)))


LINES = [ln for ln in distinct_lines() if placeholder(ln) is None]


def test_every_placeholder_line_names_something_only_the_reader_has():
    skipped = [ln for ln in distinct_lines() if placeholder(ln) is not None]
    assert skipped, "no documented line is a placeholder: drop the list"
    assert len(skipped) <= 6, skipped
    for key in PLACEHOLDERS:
        assert any(key in ln for ln in skipped), f"placeholder {key!r} no longer documented"


@pytest.fixture(scope="module")
def reader(tmp_path_factory):
    """A folder of the reader's (with the scenario file README calls my_run.toml) in a
    checkout whose FMUs `wormgear build` has built, as `make run` does."""
    if not WORMGEAR.exists():
        pytest.fail(f"{WORMGEAR} is missing: the suite runs from the project's venv (make test)")
    env = {k: v for k, v in os.environ.items() if k != "WORMGEAR_FMU_DIR"}
    p = subprocess.run([str(WORMGEAR), "build"], cwd=REPO, env=env, capture_output=True,
                       text=True, timeout=900)
    assert p.returncode == 0, p.stdout + p.stderr
    folder = tmp_path_factory.mktemp("reader")
    shutil.copy(REPO / "scenarios" / "worm-drive-startup.toml", folder / "my_run.toml")
    # the calibration example's data, where a checkout has them
    (folder / "examples").symlink_to(REPO / "examples", target_is_directory=True)
    return folder, env


def written_paths(stdout: str, cwd: Path) -> list[Path]:
    """The files a command says it wrote ('wrote A, B and C')."""
    out = []
    for m in re.finditer(r"wrote (.+)", stdout):
        for part in re.split(r",\s*| and ", m.group(1)):
            token = part.strip().split(" (")[0].strip()
            if re.search(r"\.(csv|png|mat|parquet|fmu|txt)$", token):
                out.append(Path(token) if Path(token).is_absolute() else cwd / token)
    return out


@pytest.mark.parametrize("line", LINES)
def test_documented_command_runs_as_written(line, reader, tmp_path):
    folder, env = reader
    if "--tool openmodelica" in line and OMC is None:
        pytest.skip("OpenModelica's omc is not installed: put it on PATH or set WORMGEAR_OMC")
    for old, new in REWRITES.items():
        line = line.replace(old, new.format(tmp=tmp_path))
    argv = shlex.split(line)[1:]
    p = subprocess.run([str(WORMGEAR), *argv], cwd=folder, env=env, capture_output=True,
                       text=True, timeout=900)
    assert p.returncode == 0, f"{line}\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
    for path in written_paths(p.stdout, folder):
        assert path.is_file() and path.stat().st_size > 0, f"{line}: says it wrote {path}"
