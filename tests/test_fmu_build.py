"""The FMU archives: contents, the declaration-generated interface, rebuilding from sources."""
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.build import build_platform_binary

from wormgear import fmubuild

from fmu_helpers import require_native

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", fmubuild.MODEL_NAMES)
def test_archive_holds_binary_sources_and_description(fmu_paths, name):
    with zipfile.ZipFile(fmu_paths[name]) as z:
        files = set(z.namelist())
    assert "modelDescription.xml" in files
    assert f"binaries/linux64/{name}.so" in files
    require_native(fmu_paths[name], "Our source layout (sources/all.c and the physics module)")
    for src in ("all.c", "model.c", "model_data.c", "model_data.h", "model.h",
                "wormgear_physics.c", "wormgear_physics.h"):
        assert f"sources/{src}" in files
    # FMI 3.0 2.5.1.3: the standard's headers are the importer's, not the FMU's
    assert not {f for f in files if re.match(r"sources/fmi[23]\w*\.h$", f)}


@pytest.mark.parametrize("name", fmubuild.MODEL_NAMES)
def test_c_table_matches_model_description(fmu_paths, tmp_path, name):
    """The generated C enum lists every variable with the XML's value reference."""
    require_native(fmu_paths[name], "The generated C variable table")
    md = read_model_description(fmu_paths[name], validate=True)
    unzipdir = extract(fmu_paths[name], str(tmp_path))
    header = (Path(unzipdir) / "sources" / "model_data.h").read_text()
    enum = dict(re.findall(r"^\s+(vr_\w+) = (\d+),", header, re.M))
    assert len(enum) == len(md.modelVariables)
    table = (Path(unzipdir) / "sources" / "model_data.c").read_text()
    rows = re.findall(r'^\s+\{"([^"]+)", (\d+), ', table, re.M)
    assert [(v.name, v.valueReference) for v in md.modelVariables] == [(n, int(r)) for n, r in rows]
    assert f'"{md.guid}"' in header


@pytest.mark.parametrize("name", fmubuild.MODEL_NAMES)
def test_rebuilt_from_its_own_sources_gives_identical_results(fmu_paths, tmp_path, name):
    require_native(fmu_paths[name], "A rebuild from the FMU's sources with fmpy")
    unzipdir = Path(extract(fmu_paths[name], str(tmp_path / "unzipped")))
    shutil.rmtree(unzipdir / "binaries")
    (tmp_path / "cmake").mkdir()
    build_platform_binary(unzipdir, build_dir=tmp_path / "cmake")
    rebuilt = tmp_path / f"{name}.fmu"
    shutil.make_archive(str(rebuilt.with_suffix("")), "zip", unzipdir)
    shutil.move(str(rebuilt.with_suffix(".zip")), rebuilt)
    for fmi_type in ("CoSimulation", "ModelExchange"):
        a = simulate_fmu(fmu_paths[name], fmi_type=fmi_type, stop_time=0.5, output_interval=0.01,
                         start_values={"frictionModel": 3})
        b = simulate_fmu(str(rebuilt), fmi_type=fmi_type, stop_time=0.5, output_interval=0.01,
                         start_values={"frictionModel": 3})
        for col in a.dtype.names:
            np.testing.assert_array_equal(a[col], b[col], err_msg=f"{name} {fmi_type} {col}")


def test_build_script_reports_every_fmu(tmp_path):
    out = subprocess.run([sys.executable, str(REPO / "scripts" / "build_fmus.py"), "--out", str(tmp_path)],
                         capture_output=True, text=True, check=True).stdout
    for name in fmubuild.MODEL_NAMES:
        assert re.search(rf"^{name}\s+\S+{name}\.fmu\s+[\d.]+ kB\s+[\d.]+ s$", out, re.M), out
        assert (tmp_path / f"{name}.fmu").stat().st_size > 10_000


def test_openmodelica_build_fails_clearly_without_omc(tmp_path, monkeypatch):
    if shutil.which("omc"):
        pytest.skip("omc is installed here: the OpenModelica export itself is exercised instead")
    monkeypatch.setenv("PATH", "/nonexistent")
    r = subprocess.run([sys.executable, str(REPO / "scripts" / "build_fmus.py"), "--tool", "openmodelica",
                        "--out", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode != 0
    assert "omc" in r.stderr and "not on PATH" in r.stderr and "Traceback" not in r.stderr


def test_a_cross_compiler_without_its_c_library_is_left_out_or_named(tmp_path, monkeypatch):
    """gcc-aarch64-linux-gnu without libc6-dev-arm64-cross (a recommends): the default build
    leaves the platform out; asked for by name, it is an error that names the package."""
    fake = tmp_path / "aarch64-linux-gnu-gcc"
    fake.write_text("#!/bin/sh\necho 'fatal error: bits/libc-header-start.h: No such file or directory' >&2\nexit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{tmp_path}:{os.environ['PATH']}")
    fmubuild._compiler_works.cache_clear()
    try:
        assert "aarch64-linux" not in {p.folder for p in fmubuild.platforms()}
        with pytest.raises(fmubuild.DeclarationError, match="libc6-dev-arm64-cross"):
            fmubuild.platforms(["aarch64-linux"])
    finally:
        fmubuild._compiler_works.cache_clear()
