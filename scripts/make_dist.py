#!/usr/bin/env python3
"""`make dist`: the release artefacts of the version in pyproject.toml, in dist/.

    dist/wormgear-<v>-py3-none-any.whl   the Python tool with the six FMUs prebuilt
    dist/wormgear-<v>.tar.gz             the sdist
    dist/fmi2/<Model>.fmu                the FMI 2.0 FMUs (those the wheel carries)
    dist/fmi3/<Model>.fmu                the FMI 3.0 FMUs
    dist/WormGear-<v>.zip                the Modelica library: unpack into a MODELICAPATH
    dist/cross-check/                    the FMUs as an FMI Cross-Check vendor tree
    dist/SHA256SUMS                      checksums of all of it (`sha256sum -c SHA256SUMS`)

The FMUs are built once, by the wheel build, and taken out of the wheel, so the files a
user downloads are the ones the installed tool runs. Nothing here reaches the network:
the wheel is built without build isolation, from the tools of the project's venv.

    python scripts/make_dist.py [--out DIR]
"""
from __future__ import annotations

import argparse
import hashlib
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
from wormgear import fmubuild  # noqa: E402

VERSION = fmubuild.VERSION
TOOL = "WormGear"
CROSS_CHECK_PLATFORMS = ("linux64", "win64")   # the FMI 2.0 platforms the Cross-Check lists
REL_TOL = 1e-6

# The Cross-Check experiments: default parameters (an importing tool sets none). The inputs
# are piecewise constant and jump only on the output grid (a repeated row time), so that an
# importer that holds them between communication points and one that interpolates the rows
# linearly apply the same inputs, and the reference, computed at the stated step, is what
# either gets. An input not named keeps its start value. At most 10 reference signals (the
# rules' recommendation).
EXPERIMENTS = {
    "SunPlanetWormGear": dict(
        stop=1.0, step=0.01, times=[0.0, 0.2, 0.2, 0.5, 0.5, 0.7, 0.7, 1.0],
        inputs={"w_P": [0.0, 0.0, 50.0, 50.0, 100.0, 100.0, 100.0, 100.0],
                "w_C": [5.0] * 8, "tau_S": [-1.0] * 6 + [1.0, 1.0]},
        outputs=["w_S", "tau_P", "tau_C", "P_loss", "p_mesh", "f_mesh", "eta_WG_eff",
                 "eta_GW_eff", "T", "E_loss"],
        story="The worm steps from rest to 50 rad/s at 0.2 s and to 100 rad/s at 0.5 s with the "
              "carrier turning at 5 rad/s; the sun torque reverses from -1 to 1 N.m at 0.7 s, so "
              "the mesh power changes sign and the efficiency in effect switches from eta_WG to "
              "eta_GW."),
    "WormDrive": dict(
        stop=1.0, step=0.01, times=[0.0, 0.1, 0.1, 1.0],
        inputs={"tau_worm": [0.0, 0.0, 2.0, 2.0], "tau_sun": [-20.0] * 4},
        outputs=["phi_S", "w_S", "w_P", "a_S", "tau_P", "P_loss", "p_mesh", "f_mesh", "E_kin",
                 "E_loss"],
        story="A 20 N.m load on the sun first back-drives the worm; at 0.1 s a worm torque of "
              "2 N.m stops the gear and drives the load up (worm drives: eta_WG)."),
    "TorsenT1": dict(
        stop=1.0, step=0.01, times=[0.0, 0.2, 0.2, 0.4, 0.4, 1.0],
        inputs={"tau_case": [0.0, 0.0, 250.0, 250.0, 500.0, 500.0],
                "tau_left": [0.0, 0.0, -60.0, -60.0, -60.0, -60.0],
                "tau_right": [0.0, 0.0, -50.0, -50.0, -50.0, -50.0]},
        outputs=["w_C", "w_d", "w_L", "w_R", "tau_axle_L", "tau_axle_R", "bias_ratio", "P_loss",
                 "E_loss", "W_in"],
        story="Split traction: the case torque steps to 250 N.m at 0.2 s and to 500 N.m at "
              "0.4 s against road torques of 60 and 50 N.m from 0.2 s; the differential biases "
              "the torque between the axles."),
}


def run(cmd: list) -> None:
    """A build step, quiet unless it fails."""
    p = subprocess.run([str(c) for c in cmd], cwd=REPO, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed:\n{p.stdout}{p.stderr}")


def build_python_packages(out: Path) -> tuple[Path, Path]:
    """The wheel (which builds the FMUs) and the sdist."""
    run([sys.executable, "-m", "pip", "wheel", REPO, "--no-deps", "--no-build-isolation",
         "--quiet", "--wheel-dir", out])
    run([sys.executable, "-c", "import sys; from setuptools import build_meta as b; "
         "b.build_sdist(sys.argv[1])", out])
    (wheel,) = out.glob(f"wormgear-{VERSION}-*.whl")
    (sdist,) = out.glob(f"wormgear-{VERSION}.tar.gz")
    return wheel, sdist


def unpack_fmus(wheel: Path, out: Path) -> dict:
    """The six FMUs of the wheel into out/fmi2 and out/fmi3: {"2.0": {name: path}, ...}."""
    found = {"2.0": {}, "3.0": {}}
    with zipfile.ZipFile(wheel) as z:
        for version, folder, dest in (("2.0", "fmus", "fmi2"), ("3.0", "fmus3", "fmi3")):
            for name in fmubuild.MODEL_NAMES:
                target = out / dest / f"{name}.fmu"
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(z.read(f"wormgear/data/{folder}/{name}.fmu"))
                found[version][name] = target
    return found


def binaries(fmu: Path) -> list[str]:
    with zipfile.ZipFile(fmu) as z:
        return sorted({n.split("/")[1] for n in z.namelist() if n.startswith("binaries/")})


MODELICA_README = """\
# WormGear {version}: the Modelica library

The folder `WormGear` is the library (`package.mo` is the single-file package WormGear.mo
of the project, `Resources/` its images and reference results). Unpack this archive into a
folder on your MODELICAPATH, or open `WormGear/package.mo` in your tool (OMEdit: File >
Open Model/Library File(s); Dymola: File > Open); in omc: `loadModel(WormGear)` with
that folder on the MODELICAPATH.

The package needs no other library; its flanges and heat ports plug into the Modelica
Standard Library's rotational and thermal components. Start with
`WormGear.UsersGuide` and `WormGear.Examples`.

License: BSD 3-Clause (LICENSE). Copyright (c) 2026, The WormGear developers.
"""


def modelica_zip(out: Path) -> Path:
    """WormGear-<v>.zip: WormGear/package.mo, Resources/, LICENSE, README.md."""
    path = out / f"WormGear-{VERSION}.zip"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(REPO / "WormGear.mo", "WormGear/package.mo")
        for f in sorted((REPO / "Resources").rglob("*")):
            if f.is_file():
                z.write(f, "WormGear/" + f.relative_to(REPO).as_posix())
        z.write(REPO / "LICENSE", "WormGear/LICENSE")
        z.writestr("WormGear/README.md", MODELICA_README.format(version=VERSION))
    return path


def input_table(name: str) -> tuple[list[str], np.ndarray]:
    """The columns and rows of <Model>_in.csv: time, then every input of the FMU."""
    exp = EXPERIMENTS[name]
    d = fmubuild.load_declaration(name)
    inputs = [s for s in d.scalars if s.causality == "input"]
    unknown = set(exp["inputs"]) - {s.name for s in inputs}
    if unknown:
        raise ValueError(f"{name}: the cross-check experiment sets unknown inputs {sorted(unknown)}")
    columns = [s.name for s in inputs]
    rows = [[t] + [exp["inputs"].get(s.name, [s.start] * len(exp["times"]))[i] for s in inputs]
            for i, t in enumerate(exp["times"])]
    return columns, np.array([tuple(map(float, r)) for r in rows],
                             dtype=[("time", float)] + [(c, float) for c in columns])


def simulate(fmu: Path, name: str, fmi_type: str) -> np.ndarray:
    """The reference: the FMU's result on its cross-check experiment (fmi_type "cs" or "me")
    through fmpy at exactly the options _ref.opt states (the step, the tolerance), the
    experiment's outputs at its output times (the last row where an event repeats one)."""
    import fmpy
    exp = EXPERIMENTS[name]
    declared = {s.name for s in fmubuild.load_declaration(name).scalars if s.causality == "output"}
    if not set(exp["outputs"]) <= declared or len(exp["outputs"]) > 10:
        raise ValueError(f"{name}: the reference signals must be at most 10 of its outputs")
    result = fmpy.simulate_fmu(
        str(fmu), fmi_type="CoSimulation" if fmi_type == "cs" else "ModelExchange",
        start_time=0.0, stop_time=exp["stop"], output_interval=exp["step"],
        relative_tolerance=REL_TOL, input=input_table(name)[1], output=exp["outputs"])
    last = np.append(np.diff(result["time"]) > 0, True)
    return result[last]


def write_csv(path: Path, data: np.ndarray) -> None:
    """A CSV as the Cross-Check rules ask: the header's names in double quotes."""
    names = data.dtype.names
    lines = [",".join(f'"{n}"' for n in names)]
    lines += [",".join(f"{float(row[n]):.17g}" for n in names) for row in data]
    path.write_text("\n".join(lines) + "\n")


CROSS_CHECK_README = """\
# {name} ({kind}, FMI 2.0, {platform})

Exported by {tool} {version} (`wormgear build`: the FMU is compiled from C sources
generated from its declaration; Model Exchange and Co-Simulation in one file, binaries for
{binaries}, sources included). License: BSD-3-Clause.

{description}.

## Experiment

From 0 to {stop:g} s, output every {step:g} s, relative tolerance {tol:g}, all parameters at
their defaults. {story}

Inputs ({name}_in.csv): {inputs}; piecewise constant, jumping only at output times (a
repeated row time), so that holding them between communication points and interpolating
the rows give the same inputs.

## Reference

{name}_ref.csv holds {count} outputs of the FMU: its own {kind} result through fmpy
{fmpy_version} ({solver}) at exactly the options of {name}_ref.opt. The project's tests
check that the FMU run on these inputs at those options reproduces it within the
Cross-Check's band, and that the Co-Simulation and Model Exchange references agree.
"""


def cross_check_tree(fmus2: dict, out: Path) -> list[Path]:
    """fmus/2.0/<cs|me>/<platform>/WormGear/<v>/<Model>/ for every platform the FMU has."""
    import fmpy
    made = []
    for name, fmu in fmus2.items():
        exp = EXPERIMENTS[name]
        columns, table = input_table(name)
        d = fmubuild.load_declaration(name)
        platforms = [p for p in CROSS_CHECK_PLATFORMS if p in binaries(fmu)]
        for kind in ("cs", "me"):
            reference = simulate(fmu, name, kind)
            for platform in platforms:
                folder = out / "fmus" / "2.0" / kind / platform / TOOL / VERSION / name
                folder.mkdir(parents=True, exist_ok=True)
                shutil.copy2(fmu, folder / f"{name}.fmu")
                write_csv(folder / f"{name}_in.csv", table)
                write_csv(folder / f"{name}_ref.csv", reference)
                (folder / f"{name}_ref.opt").write_text(
                    f"StartTime,0.0\nStopTime,{exp['stop']!r}\nStepSize,{exp['step']!r}\n"
                    f"RelTol,{REL_TOL!r}\n")
                (folder / "ReadMe.md").write_text(CROSS_CHECK_README.format(
                    name=name, platform=platform, tool=TOOL, version=VERSION,
                    kind="Co-Simulation" if kind == "cs" else "Model Exchange",
                    binaries=", ".join(binaries(fmu)), description=d.description,
                    stop=exp["stop"], step=exp["step"], tol=REL_TOL, story=exp["story"],
                    inputs=", ".join(columns), fmpy_version=fmpy.__version__, count=len(exp["outputs"]),
                    solver="the FMU's own error-controlled solver" if kind == "cs"
                    else "CVode"))
                made.append(folder)
    return made


def checksums(out: Path) -> Path:
    files = sorted(f for f in out.rglob("*") if f.is_file() and f.name != "SHA256SUMS")
    lines = [f"{hashlib.sha256(f.read_bytes()).hexdigest()}  {f.relative_to(out).as_posix()}"
             for f in files]
    path = out / "SHA256SUMS"
    path.write_text("\n".join(lines) + "\n")
    return path


def make_dist(out: Path) -> dict:
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    wheel, sdist = build_python_packages(out)
    fmus = unpack_fmus(wheel, out)
    made = dict(wheel=wheel, sdist=sdist, fmus=fmus, modelica=modelica_zip(out),
                cross_check=cross_check_tree(fmus["2.0"], out / "cross-check"))
    made["sums"] = checksums(out)
    return made


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=REPO / "dist", help="output folder (emptied)")
    args = parser.parse_args(argv)
    made = make_dist(args.out.resolve())
    for key in ("wheel", "sdist", "modelica", "sums"):
        print(made[key].relative_to(args.out.resolve().parent))
    for version, fmus in made["fmus"].items():
        for name, path in fmus.items():
            print(f"{path.relative_to(args.out.resolve().parent)}  FMI {version}, "
                  f"binaries: {', '.join(binaries(path))}")
    missing = sorted({p.folder for p in fmubuild.CROSS_PLATFORMS}
                     - set(binaries(made["fmus"]["2.0"][fmubuild.MODEL_NAMES[0]])))
    print(f"cross-check: {len(made['cross_check'])} FMU folders")
    if missing:
        print(f"warning: no {', '.join(missing)} binaries: install the cross compilers for a "
              "full release (see .ci/run)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
