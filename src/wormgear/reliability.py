"""Tooling of the reliability checks: sanitizer environments, the C drivers of fmu/host,
FMUs rebuilt from their own sources with other flags (sanitizers, or a planted fault).

Used by scripts/sanitize_tests.py, scripts/reliability.sh (through the tests) and
tests/test_reliability*.py.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

from wormgear import fmubuild

REPO = fmubuild.REPO
HOST_DIR = fmubuild.FMU_ROOT / "host"
SANITIZE_FLAGS = fmubuild.VARIANT_FLAGS["sanitize"]
DRIVER_FLAGS = ["-std=c11", "-g", "-Wall", "-Wextra", "-Wpedantic", "-Werror"]


def compiler() -> str:
    """The C compiler of the FMU build (CC, else cc)."""
    return os.environ.get("CC", "cc")


def runtime_library(name: str, cc: str | None = None) -> str | None:
    """Path of a compiler runtime such as libasan.so, or None if the compiler has none."""
    try:
        out = subprocess.run([cc or compiler(), f"-print-file-name={name}"], capture_output=True,
                             text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return out if os.path.isabs(out) and os.path.exists(out) else None


def sanitizer_env(base: dict | None = None, cc: str | None = None, leaks: bool = False) -> dict:
    """Environment for a process that loads ASan+UBSan FMUs it was not built with.

    The ASan runtime must be the first library loaded, hence LD_PRELOAD. Leak detection is
    off for interpreters (CPython keeps its allocations at exit); a C driver can turn it on.
    Every UBSan finding aborts with a stack trace.
    """
    env = dict(os.environ if base is None else base)
    asan = runtime_library("libasan.so", cc)
    if asan is None:
        raise RuntimeError(f"{cc or compiler()} has no libasan.so: install the compiler's "
                           "AddressSanitizer runtime (e.g. the gcc package's libasan)")
    env["LD_PRELOAD"] = asan
    env["ASAN_OPTIONS"] = ":".join([
        f"detect_leaks={1 if leaks else 0}", "abort_on_error=1", "halt_on_error=1",
        "detect_stack_use_after_return=1", "strict_string_checks=1",
        "check_initialization_order=1", "allocator_may_return_null=1"])
    env["UBSAN_OPTIONS"] = "halt_on_error=1:print_stacktrace=1:abort_on_error=1"
    return env


def fmi_headers() -> Path:
    return fmubuild.fmi_headers_dir()


def unzip_fmu(fmu_path: str | Path, dest: Path) -> Path:
    """Extract an FMU into dest (created); returns dest."""
    dest.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu_path) as z:
        z.extractall(dest)
    return dest


def model_identifier(unzipped: Path) -> str:
    text = (unzipped / "modelDescription.xml").read_text()
    return re.search(r'modelIdentifier="([^"]+)"', text).group(1)


def is_fmi3(unzipped: Path) -> bool:
    return 'fmiVersion="3.0"' in (unzipped / "modelDescription.xml").read_text()


def binary_path(unzipped: Path) -> Path:
    ident = model_identifier(unzipped)
    folder = fmubuild.native_platform().folder3 if is_fmi3(unzipped) else fmubuild.platform_dir()
    return unzipped / "binaries" / folder / (ident + fmubuild.shared_library_suffix())


def run(cmd, timeout: float, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True,
                          timeout=timeout, **kwargs)


def compile_driver(name: str, out: Path, extra_flags=(), cc: str | None = None) -> Path:
    """Compile fmu/host/<name>.c into the executable out."""
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = [cc or compiler(), *DRIVER_FLAGS, *extra_flags, "-pthread", "-I", HOST_DIR,
           "-I", fmi_headers(), HOST_DIR / f"{name}.c", "-o", out, "-ldl", "-lm"]
    r = run(cmd, timeout=300)
    if r.returncode != 0:
        raise RuntimeError(f"compiling {name} failed:\n{' '.join(map(str, cmd))}\n{r.stderr}")
    return out


# A fault planted into model_evaluate, to prove that a check fails when its property
# breaks. The body runs after the real model_evaluate(env, m) returned r.
MUTATIONS = {
    # a heap block lost at every evaluation (valgrind: definitely lost)
    "leak": "{ static void *volatile keep; keep = malloc(24); (void)keep; }",
    # a write one past the end of a heap block (ASan: heap-buffer-overflow)
    # (a volatile access: a plain store right before free() is optimized away)
    "overflow": "{ volatile char *p = (volatile char *)malloc(8); p[8] = 1; free((void *)p); }",
    # state shared by all instances: results depend on who evaluated last
    "shared_state": "{ static double last; const double prev = last; last = m->E_loss;"
                    " m->der_E_loss += 1e-9 * prev; }",
    # dissipation integrated 1e-8 too large: the energy balance drifts
    "energy": "{ m->der_E_loss *= 1.0 + 1e-8; }",
    # a crash behind a range of one parameter the fuzzer has to find (and pass validation)
    "crash": "{ if (m->ratio > 100.0) __builtin_trap(); }",
}


# A fault planted into a layer's source instead: (file, text, replacement).
LAYER_MUTATIONS = {
    # FMI 3.0: what the FMU does not provide answers a silent fmi3OK
    "fmi3_silent_ok": ("fmi3_layer.c",
                       'return wg3_error(w, "%s: not provided by this FMU (%s).", fn, why);',
                       "(void)why; return fmi3OK;"),
}


def plant_layer_fault(src_dir: Path, mutation: str) -> None:
    """Edit the copied layer source in src_dir (an FMU's sources/) to plant the fault."""
    name, text, replacement = LAYER_MUTATIONS[mutation]
    source = (src_dir / name).read_text()
    if text not in source:
        raise RuntimeError(f"{name} no longer has the text the {mutation} fault replaces")
    (src_dir / name).write_text(source.replace(text, replacement))


def write_mutant_source(src_dir: Path, mutation: str, unit: str = "all.c") -> Path:
    """Write src_dir/mutant.c: the translation unit `unit` (all.c, or all3.c of an FMI 3.0
    FMU) with model_evaluate wrapped."""
    unit_lines = (src_dir / unit).read_text().splitlines()
    if '#include "model.c"' not in unit_lines:
        raise RuntimeError(f"{unit} does not include model.c: cannot plant a fault")
    lines = [f"/* {unit} with a planted fault in model_evaluate (reliability self-test) */",
             "#include <stdlib.h>"]
    for line in unit_lines:
        if line == '#include "model.c"':
            lines += ["#define model_evaluate wg_unmutated_model_evaluate",
                      "#define model_evaluate_trial wg_unmutated_model_evaluate_trial",
                      '#include "model.c"', "#undef model_evaluate", "#undef model_evaluate_trial"]
            # both entry points: the integrator's trial stages use the second
            for fn in ("model_evaluate", "model_evaluate_trial"):
                lines += [f"int {fn}(ModelEnv *env, ModelData *m)", "{",
                          f"    const int r = wg_unmutated_{fn}(env, m);",
                          f"    {MUTATIONS[mutation]}", "    return r;", "}"]
        else:
            lines.append(line)
    path = src_dir / "mutant.c"
    path.write_text("\n".join(lines) + "\n")
    return path


def rebuild_fmu_binary(unzipped: Path, dest: Path, flags=(), mutation: str | None = None,
                       cc: str | None = None) -> Path:
    """Copy an unzipped FMU to dest and recompile its binary from its own sources with
    flags (e.g. SANITIZE_FLAGS or -fsanitize=thread), optionally with a planted fault."""
    if dest.exists():
        shutil.rmtree(dest)
    shutil.copytree(unzipped, dest)
    src = dest / "sources"
    unit = "all3.c" if is_fmi3(dest) else "all.c"
    if mutation in LAYER_MUTATIONS:
        plant_layer_fault(src, mutation)
        entry = src / unit
    else:
        entry = write_mutant_source(src, mutation, unit) if mutation else src / unit
    out = binary_path(dest)
    cmd = [cc or compiler(), "-std=c99", "-shared", "-fPIC", "-fvisibility=hidden", "-O1", "-g",
           *flags, "-I", src, "-I", fmi_headers(), entry, "-o", out, "-lm"]
    r = run(cmd, timeout=300)
    if r.returncode != 0:
        raise RuntimeError(f"rebuilding {dest.name} failed:\n{' '.join(map(str, cmd))}\n{r.stderr}")
    return dest


def clang() -> str | None:
    for name in ("clang", "clang-19", "clang-18", "clang-17", "clang-16", "clang-15", "clang-14"):
        path = shutil.which(name)
        if path:
            return path
    return None


# Harness options that step around FMU bugs which are known and tracked by a strict-xfail
# test, so that the fuzzer looks for new problems (fmu/host/fuzz_fmu.c has, for example,
# -DFUZZ_SKIP_NONFINITE_ROUNDTRIP). Remove an option with its bug; none is open now.
FUZZ_KNOWN_BUG_OPTIONS: list = []


def compile_fuzzer(src_dir: Path, out: Path, mutant: bool = False, cc: str | None = None,
                   options=tuple(FUZZ_KNOWN_BUG_OPTIONS)) -> Path:
    """The libFuzzer harness fmu/host/fuzz_fmu.c with one FMU's sources compiled in (an
    FMI 3.0 FMU's: the harness in its FMI 3.0 build)."""
    fmi3 = is_fmi3(src_dir.parent)
    cc = cc or clang()
    if cc is None:
        raise RuntimeError("clang is not installed")
    harness = HOST_DIR / "fuzz_fmu.c"
    if mutant:
        # the harness includes "all.c": point it at the mutant translation unit instead
        shim = out.parent / f"{out.name}_shim"
        shim.mkdir(parents=True, exist_ok=True)
        (shim / ("all3.c" if fmi3 else "all.c")).write_text('#include "mutant.c"\n')
        include = ["-I", shim, "-I", src_dir]
    else:
        include = ["-I", src_dir]
    include += ["-I", fmi_headers()]
    if fmi3:
        include += ["-DFUZZ_FMI3", "-I", HOST_DIR]
    cmd = [cc, "-g", "-O1", "-fsanitize=fuzzer,address,undefined,float-cast-overflow",
           "-fno-sanitize-recover=all", "-Wall", "-Wextra", *options, *include, harness, "-o",
           out, "-lm"]
    r = run(cmd, timeout=600)
    if r.returncode != 0:
        raise RuntimeError(f"compiling the fuzzer failed:\n{' '.join(map(str, cmd))}\n{r.stderr}")
    return out


def parse_fuzz_stats(text: str) -> dict:
    """libFuzzer's -print_final_stats=1 lines (stat::name: value)."""
    stats = {k: int(v) for k, v in re.findall(r"^stat::(\w+):\s+(\d+)", text, re.M)}
    done = re.search(r"^Done (\d+) runs in (\d+) second", text, re.M)
    if done:
        stats["runs"], stats["seconds"] = int(done.group(1)), int(done.group(2))
    return stats
