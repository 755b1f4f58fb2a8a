"""The release: one version everywhere, the license in every artefact, and what `make dist`
writes (the Modelica zip, the checksums, the FMI Cross-Check vendor tree that fmpy's
validator accepts and whose references the FMUs reproduce)."""
from __future__ import annotations

import ast
import hashlib
import html
import re
import tarfile
import tomllib
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy.cross_check import validate_result
from fmpy.cross_check.validate_vendor_repo import validate_repo
from fmpy.util import read_ref_opt_file

import wormgear
from wormgear import cli, fmubuild, modelica

REPO = Path(__file__).resolve().parents[1]
VERSION = fmubuild.VERSION
LICENSE = (REPO / "LICENSE").read_text()


def pyproject() -> dict:
    with open(REPO / "pyproject.toml", "rb") as f:
        return tomllib.load(f)


def modelica_annotation() -> dict:
    """version and versionDate of the package WormGear (its last annotation)."""
    text = (REPO / "WormGear.mo").read_text()
    tail = text[text.rindex("\n  annotation ("):]
    return dict(re.findall(r'(version|versionDate)="([^"]*)"', tail.split("Documentation")[0]))


def words(text: str) -> list[str]:
    """The words of a text or HTML page, without tags, entities or layout."""
    text = html.unescape(re.sub(r"<[^>]+>", " ", text)).replace("(c)", "©")
    return [w for w in re.findall(r"[\w©]+", text.lower()) if not w.isdigit() or len(w) > 1]


# --------------------------------------------------------------------------- version

def test_one_version_in_pyproject_the_package_modelica_changelog_and_citation():
    assert VERSION == pyproject()["project"]["version"] == wormgear.__version__
    assert re.fullmatch(r"\d+\.\d+\.\d+", VERSION)
    mo = modelica_annotation()
    assert mo["version"] == VERSION
    entry = re.search(rf"^## \[{re.escape(VERSION)}\] - (\d{{4}}-\d{{2}}-\d{{2}})$",
                      (REPO / "CHANGELOG.md").read_text(), re.M)
    assert entry, f"CHANGELOG.md has no entry for {VERSION}"
    assert mo["versionDate"] == entry.group(1)
    cff = (REPO / "CITATION.cff").read_text()
    assert f'version: "{VERSION}"' in cff and f'date-released: "{entry.group(1)}"' in cff


def test_wormgear_version(capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.split() == ["wormgear", VERSION]


@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
def test_every_fmu_reports_the_version_and_carries_the_license(native_fmu_dir, fmi):
    folder = native_fmu_dir if fmi == "2.0" else fmubuild.fmi3_dir(native_fmu_dir)
    for name in fmubuild.MODEL_NAMES:
        fmu = folder / f"{name}.fmu"
        md = fmpy.read_model_description(str(fmu))
        assert md.fmiVersion == fmi
        assert md.version == VERSION, name
        assert md.generationTool == f"WormGear fmubuild {VERSION}", name
        assert md.license == fmubuild.LICENSE_SPDX == pyproject()["project"]["license"]
        assert md.copyright == "Copyright (c) 2026, The WormGear developers"
        with zipfile.ZipFile(fmu) as z:
            assert z.read(fmubuild.LICENSE_IN_FMU).decode() == LICENSE, name
            # FMI 3.0 2.5.1.1.1: "the entry point ... license.spdx, license.txt or
            # license.html" (case-sensitive ZIP names); nothing else in that folder
            licenses = [n for n in z.namelist() if n.startswith("documentation/licenses/")]
            assert licenses == ["documentation/licenses/license.txt"], (name, licenses)


# --------------------------------------------------------------------------- license

def test_the_license_is_bsd_3_clause_and_pyproject_declares_it():
    assert LICENSE.startswith("BSD 3-Clause License\n")
    assert "Copyright (c) 2026, The WormGear developers" in LICENSE
    project = pyproject()["project"]
    assert project["license"] == "BSD-3-Clause" and project["license-files"] == ["LICENSE"]


def test_every_class_link_of_the_modelica_package_names_a_class():
    text = (REPO / "WormGear.mo").read_text()
    links = set(re.findall(r'modelica://(WormGear[\w.]*)(?=[\\"#])', text))
    assert {"WormGear.UsersGuide.License", "WormGear.UsersGuide.ReleaseNotes"} <= links
    assert links <= {c.name for c in modelica.list_classes()}


def test_the_modelica_package_names_the_license_and_carries_its_text():
    text = (REPO / "WormGear.mo").read_text()
    top = text[text.rindex("\n  annotation ("):]
    assert "Copyright and license" in top and "BSD-3-Clause" in top
    assert "modelica://WormGear.UsersGuide.License" in top
    body = re.search(r'class License "BSD 3-Clause License".*?info="(.*?)"\)\);', text, re.S)
    assert body, "WormGear.UsersGuide.License is missing"
    license_words = words(LICENSE)
    assert words(body.group(1).replace('\\"', '"')) == license_words[license_words.index("copyright"):]


# --------------------------------------------------------------------------- make dist

def test_dist_holds_every_artefact_and_their_checksums(release_dist):
    names = {p.relative_to(release_dist).as_posix() for p in release_dist.rglob("*") if p.is_file()}
    expected = {f"wormgear-{VERSION}-py3-none-any.whl", f"wormgear-{VERSION}.tar.gz",
                f"WormGear-{VERSION}.zip", "SHA256SUMS"}
    expected |= {f"{d}/{n}.fmu" for d in ("fmi2", "fmi3") for n in fmubuild.MODEL_NAMES}
    assert expected <= names, expected - names
    sums = dict(reversed(line.split("  ", 1))
                for line in (release_dist / "SHA256SUMS").read_text().splitlines())
    assert set(sums) == names - {"SHA256SUMS"}
    for name, digest in sums.items():
        assert hashlib.sha256((release_dist / name).read_bytes()).hexdigest() == digest, name
    for d, version in (("fmi2", "2.0"), ("fmi3", "3.0")):
        for n in fmubuild.MODEL_NAMES:
            md = fmpy.read_model_description(str(release_dist / d / f"{n}.fmu"))
            assert (md.fmiVersion, md.version) == (version, VERSION)


def test_the_fmus_have_every_platform_whose_compiler_is_installed(release_dist):
    expected = {fmubuild.native_platform().folder} | {p.folder for p in fmubuild.platforms()}
    for n in fmubuild.MODEL_NAMES:
        with zipfile.ZipFile(release_dist / "fmi2" / f"{n}.fmu") as z:
            have = {e.split("/")[1] for e in z.namelist() if e.startswith("binaries/")}
        assert have == expected, n


def test_the_modelica_zip_is_a_library_folder_for_the_modelicapath(release_dist):
    with zipfile.ZipFile(release_dist / f"WormGear-{VERSION}.zip") as z:
        names = set(z.namelist())
        assert z.read("WormGear/package.mo") == (REPO / "WormGear.mo").read_bytes()
        assert z.read("WormGear/LICENSE").decode() == LICENSE
        readme = z.read("WormGear/README.md").decode()
        resources = {"WormGear/" + f.relative_to(REPO).as_posix()
                     for f in (REPO / "Resources").rglob("*") if f.is_file()}
    assert resources and resources <= names
    assert {n.split("/")[0] for n in names} == {"WormGear"}
    # a tool resolves modelica://WormGear/... against the library folder
    uris = set(re.findall(r'modelica://WormGear/([^\\"]+)', (REPO / "WormGear.mo").read_text()))
    assert uris and {f"WormGear/{u}" for u in uris} <= names
    assert VERSION in readme and "MODELICAPATH" in readme and "BSD 3-Clause" in readme


def setup_data() -> tuple:
    """setup.py's DATA: what the wheel build copies into the package."""
    for node in ast.parse((REPO / "setup.py").read_text()).body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "DATA":
            return ast.literal_eval(node.value)
    raise AssertionError("setup.py has no DATA")


def test_the_sdist_carries_what_the_wheel_build_needs(release_dist):
    with tarfile.open(release_dist / f"wormgear-{VERSION}.tar.gz") as t:
        names = {n.split("/", 1)[1] for n in t.getnames() if "/" in n}
    for item in setup_data() + ("pyproject.toml", "setup.py", "CHANGELOG.md", "CITATION.cff",
                                   "src/wormgear/fmubuild.py"):
        assert item in names, item


def cross_check_folders(release_dist) -> list[Path]:
    return sorted(p.parent for p in (release_dist / "cross-check" / "fmus").rglob("*_ref.opt"))


def test_the_cross_check_tree_passes_fmpys_validator(release_dist):
    platforms = {"linux64"} | ({"win64"} if any(p.folder == "win64" for p in fmubuild.platforms())
                              else set())
    folders = cross_check_folders(release_dist)
    layout = {p.relative_to(release_dist / "cross-check").parts for p in folders}
    assert layout == {("fmus", "2.0", kind, platform, "WormGear", VERSION, name)
                      for kind in ("cs", "me") for platform in platforms
                      for name in fmubuild.MODEL_NAMES}
    fmu_count, result_count, problems = validate_repo(str(release_dist / "cross-check"))
    assert problems == []
    assert fmu_count == len(folders) == 3 * 2 * len(platforms)   # 12 with win64
    for folder in folders:
        name = folder.name
        for f in (f"{name}.fmu", f"{name}_ref.csv", f"{name}_in.csv", f"{name}_ref.opt",
                  "ReadMe.md"):
            assert (folder / f).is_file(), folder / f
        assert (folder / f"{name}.fmu").read_bytes() == \
            (release_dist / "fmi2" / f"{name}.fmu").read_bytes()


def read_csv(path: Path) -> np.ndarray:
    from fmpy.util import read_csv as read_cross_check_csv
    return read_cross_check_csv(str(path))


@pytest.mark.parametrize("name", fmubuild.MODEL_NAMES)
def test_each_fmu_run_on_its_inputs_reproduces_its_reference(release_dist, name):
    """As an importing tool runs it: the _in.csv inputs, exactly the _ref.opt settings, in
    Co-Simulation and in Model Exchange; the result is within the Cross-Check's band of
    _ref.csv (fmpy's validation). The files keep the rules: a quoted CSV header, at most 10
    reference signals. The Co-Simulation and Model Exchange references of a model agree too
    (the same physics, two solvers)."""
    refs = {}
    for kind, fmi_type in (("cs", "CoSimulation"), ("me", "ModelExchange")):
        folder = release_dist / "cross-check" / "fmus" / "2.0" / kind / "linux64" / "WormGear" \
            / VERSION / name
        opt = read_ref_opt_file(str(folder / f"{name}_ref.opt"))
        reference = read_csv(folder / f"{name}_ref.csv")
        result = fmpy.simulate_fmu(
            str(folder / f"{name}.fmu"), fmi_type=fmi_type, start_time=opt["StartTime"],
            stop_time=opt["StopTime"], output_interval=opt["StepSize"],
            relative_tolerance=opt["RelTol"], input=read_csv(folder / f"{name}_in.csv"),
            output=list(reference.dtype.names[1:]))
        assert validate_result(result, reference, opt["StartTime"], opt["StopTime"]) is None, kind
        header = (folder / f"{name}_ref.csv").read_text().splitlines()[0].split(",")
        assert all(h.startswith('"') and h.endswith('"') for h in header), header
        assert len(header) - 1 <= 10
        moving = [n for n in reference.dtype.names[1:] if np.ptp(reference[n]) > 0]
        assert len(moving) >= 3, f"{name} {kind}: the experiment hardly moves the model"
        refs[kind] = reference
    assert validate_result(refs["me"], refs["cs"], opt["StartTime"], opt["StopTime"]) is None
