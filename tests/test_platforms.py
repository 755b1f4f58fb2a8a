"""Each platform's binary computes what the linux64 one does.

One C driver (fmu/host/platform_driver.c) is compiled for linux64 with this machine's
compiler, for win64 with mingw-w64 and run under wine, and for aarch64-linux and run under
qemu-aarch64; each loads its platform's binary from the same FMU and runs the same
scenarios in Co-Simulation and in Model Exchange (explicit Euler). The outputs agree to
1e-12 relative (the libm of each platform may round tanh and exp differently in the last
bit; the integrator's error control does not amplify that beyond a few ulps).

The C misuse driver (fmu/host/memcheck_driver.c: every function of the standard, the bad
calls, bad parameters, FMU states, many instances) is cross-compiled the same way and run
against each platform's binaries, FMI 2.0 and FMI 3.0.

Needs gcc-mingw-w64-x86-64 + wine and gcc-aarch64-linux-gnu + qemu-user (.ci/run installs
them); a platform whose tools are missing is skipped with that reason.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest

from wormgear import fmubuild

from fmu_helpers import require_native

REPO = Path(__file__).resolve().parents[1]
HOST = REPO / "fmu" / "host"

SCENARIOS = {
    "SunPlanetWormGear": [
        dict(params={"frictionModel": 3, "threadType": 2}, inputs={"w_P": 40.0, "w_C": 2.0, "tau_S": -15.0, "Q_flow": 1.0},
             outputs=["w_S", "tau_P", "P_loss", "T", "E_loss"]),
    ],
    "WormDrive": [
        dict(params={"eta_WG": 0.8, "eta_GW": 0.6, "mu_SC": 0.02}, inputs={"tau_worm": 2.0, "tau_sun": -5.0, "Q_flow": 0.0},
             outputs=["w_S", "tau_P", "P_loss", "E_loss", "W_in"]),
        dict(params={"frictionParameterization": 1, "alpha": 0.349, "lambda": 0.0524, "k": 0.06, "p_th": 1e-3},
             inputs={"tau_worm": 0.0, "tau_sun": -50.0, "Q_flow": 0.0}, outputs=["w_S", "f_mesh"]),
    ],
    "TorsenT1": [
        dict(params={"mu_WC": 0.002, "mu_SC": 0.01, "J_R": 60.0, "J_L": 1.2},
             inputs={"tau_case": 500.0, "tau_left": -60.0, "tau_right": -50.0},
             outputs=["w_L", "w_R", "bias_ratio", "P_loss", "W_in"]),
        dict(params={"eta_GW": -0.1, "J_R": 60.0, "J_L": 1.2},
             inputs={"tau_case": 400.0, "tau_left": -60.0, "tau_right": -300.0},
             outputs=["w_L", "w_R", "locked", "tau_axle_L"]),
    ],
}
MODES = [("cs", 0.01, 100), ("me", 1e-3, 200)]

@pytest.fixture(scope="module", autouse=True)
def our_build_only(fmu_dir):
    require_native(str(fmu_dir / "TorsenT1.fmu"), "Binaries cross-built for win64 and aarch64-linux")



def _args(sc):
    out = []
    for k, v in sc["params"].items():
        out += ["-p", f"{k}={v!r}"]
    for k, v in sc["inputs"].items():
        out += ["-u", f"{k}={v!r}"]
    for k in sc["outputs"]:
        out += ["-o", k]
    return out


def _tool(name):
    return shutil.which(name)


PLATFORMS = {
    "linux64": dict(cc=os.environ.get("CC", "cc"), exe="platform_driver", runner=[], needs=[]),
    "win64": dict(cc="x86_64-w64-mingw32-gcc", exe="platform_driver.exe",
                  runner=[shutil.which("wine") or "wine64"],
                  needs=[shutil.which("wine") and "wine" or "wine64"]),
    "aarch64-linux": dict(cc="aarch64-linux-gnu-gcc", exe="platform_driver_arm",
                          runner=["qemu-aarch64", "-L", "/usr/aarch64-linux-gnu"],
                          needs=["qemu-aarch64"]),
}


@pytest.fixture(scope="module")
def unzipped(fmu_paths):
    root = Path(tempfile.mkdtemp(prefix="platforms_"))
    out = {}
    for name, path in fmu_paths.items():
        d = root / name
        with zipfile.ZipFile(path) as z:
            z.extractall(d)
        out[name] = d
    yield out
    shutil.rmtree(root, ignore_errors=True)


@pytest.fixture(scope="module")
def unzipped3(fmu3_paths):
    root = Path(tempfile.mkdtemp(prefix="platforms3_"))
    out = {}
    for name, path in fmu3_paths.items():
        with zipfile.ZipFile(path) as z:
            z.extractall(root / name)
        out[name] = root / name
    yield out
    shutil.rmtree(root, ignore_errors=True)


def build_for_platforms(work, source, exe_suffix=""):
    """fmu/host/<source>.c compiled for every platform whose tools are here (else the
    reason why not)."""
    built = {}
    for folder, p in PLATFORMS.items():
        missing = [t for t in [p["cc"], *p["needs"]] if not _tool(t)]
        if missing:
            built[folder] = f"{', '.join(missing)} not installed"
            continue
        cross = {q.folder: q for q in fmubuild.CROSS_PLATFORMS}.get(folder)
        if cross is not None and not cross.available():
            built[folder] = f"{p['cc']} cannot build with its C library headers"
            continue
        exe = work / (p["exe"].replace("platform_driver", source) + exe_suffix)
        cmd = [p["cc"], "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror",
               f'-DFMU_HOST_PLATFORM="{folder}"', "-I", str(HOST),
               "-I", str(fmubuild.fmi_headers_dir()), str(HOST / f"{source}.c"),
               "-o", str(exe), "-lm"]
        if folder != "win64":
            cmd.append("-ldl")
        else:
            cmd.append("-static")
        r = subprocess.run(cmd, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        built[folder] = exe
    return built


@pytest.fixture(scope="module")
def drivers(tmp_path_factory):
    """The driver compiled for every platform whose tools are here (else the reason)."""
    return build_for_platforms(tmp_path_factory.mktemp("drivers"), "platform_driver")


@pytest.fixture(scope="module")
def misuse_drivers(tmp_path_factory):
    return build_for_platforms(tmp_path_factory.mktemp("misuse"), "memcheck_driver")


def run(drivers, folder, unzipped_dir, name, mode, h, n, sc):
    exe = drivers[folder]
    if isinstance(exe, str):
        pytest.skip(f"{folder}: {exe}")
    env = dict(os.environ, WINEDEBUG="-all")
    cmd = [*PLATFORMS[folder]["runner"], str(exe), str(unzipped_dir), name, mode, repr(h), str(n),
           *_args(sc)]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, f"{folder}: {r.stdout[-500:]}{r.stderr[-2000:]}"
    return np.loadtxt(r.stdout.splitlines(), ndmin=2)


CASES = [(name, i, mode) for name, scs in SCENARIOS.items() for i in range(len(scs)) for mode in MODES]


@pytest.mark.parametrize("name,index,mode", CASES,
                         ids=[f"{n}-{i}-{m[0]}" for n, i, m in CASES])
@pytest.mark.parametrize("folder", ["win64", "aarch64-linux"])
def test_binary_matches_linux64(unzipped, drivers, folder, name, index, mode):
    sc = SCENARIOS[name][index]
    kind, h, n = mode
    binaries = unzipped[name] / "binaries"
    if not (binaries / folder).is_dir():
        pytest.skip(f"the FMU has no {folder} binaries (its cross compiler, or the compiler's "
                    "C library headers, were not installed when it was built)")
    ref = run(drivers, "linux64", unzipped[name], name, kind, h, n, sc)
    got = run(drivers, folder, unzipped[name], name, kind, h, n, sc)
    assert got.shape == ref.shape
    scale = np.maximum(np.abs(ref).max(axis=0), 1e-300)
    rel = np.abs(got - ref).max(axis=0) / scale
    print(f"\n{folder} {name}[{index}] {kind}: largest relative deviation {rel.max():.1e}")
    assert rel.max() <= 1e-12, dict(zip(["time", *sc["outputs"]], rel))
    assert np.ptp(ref[:, 1:], axis=0).max() > 0              # the scenario moves


def test_every_fmu_carries_the_platforms_it_was_built_for(fmu_paths):
    expected = {p.folder for p in fmubuild.platforms()}
    for name, path in fmu_paths.items():
        with zipfile.ZipFile(path) as z:
            folders = {Path(n).parts[1] for n in z.namelist()
                       if n.startswith("binaries/") and len(Path(n).parts) > 2}
        assert folders >= expected, (name, folders)
        assert Path(path).stat().st_size <= 200 * 1024, name


@pytest.mark.parametrize("fmi", ["2", "3"], ids=["fmi2", "fmi3"])
@pytest.mark.parametrize("folder", ["linux64", "win64", "aarch64-linux"])
def test_misuse_driver_passes_on_every_platform(unzipped, unzipped3, misuse_drivers, folder, fmi):
    """Every function in every state, bad arguments, bad parameters, foreign and truncated
    FMU states, reset, 96 instances: all answered as on linux64, on this platform's
    binaries (FMI 3.0: x86_64-windows, aarch64-linux), no crash, no failed check."""
    exe = misuse_drivers[folder]
    if isinstance(exe, str):
        pytest.skip(f"{folder}: {exe}")
    dirs = unzipped if fmi == "2" else unzipped3
    fmi3_folders = {"linux64": "x86_64-linux", "win64": "x86_64-windows"}
    folder_of_version = folder if fmi == "2" else fmi3_folders.get(folder, folder)
    for d in dirs.values():
        if not (d / "binaries" / folder_of_version).is_dir():
            pytest.skip(f"the FMU has no {folder_of_version} binaries (its cross compiler, or "
                        "the compiler's C library headers, were not installed when it was built)")
    env = dict(os.environ, WINEDEBUG="-all")
    r = subprocess.run([*PLATFORMS[folder]["runner"], str(exe), "--fmi", fmi,
                        *[str(d) for d in dirs.values()]], capture_output=True, text=True,
                       env=env, timeout=900)
    print(f"\n{folder} FMI {fmi}:\n" + "\n".join(r.stdout.splitlines()[-4:]))
    assert r.returncode == 0, f"{r.stdout[-3000:]}{r.stderr[-3000:]}"
    assert f"memcheck: all checks passed (FMI {fmi})" in r.stdout
    for name in dirs:
        assert re.search(rf"memcheck: {name}: \d+ instances, .*, 0 failed checks", r.stdout), name
