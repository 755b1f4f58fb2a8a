"""The reliability checks bite: each one is run against an FMU with a fault planted in its
model_evaluate (wormgear.reliability.MUTATIONS) and must fail on it. Without these, a
check that silently stopped checking (a lost valgrind flag, a sanitizer runtime not loaded,
a hash over nothing) would still pass."""
import json
import os
import shutil
import sys

import pytest

from wormgear import reliability as rel

from fmu_helpers import require_native

STRICT = os.environ.get("WORMGEAR_RELIABILITY_STRICT") == "1"
FMU = "TorsenT1"

@pytest.fixture(scope="module", autouse=True)
def our_build_only(fmu_dir):
    require_native(str(fmu_dir / "TorsenT1.fmu"), "Faults planted into our sources")



def need(tool: str) -> str:
    path = shutil.which(tool)
    if path is None:
        (pytest.fail if STRICT else pytest.skip)(f"{tool} is not installed")
    return path


@pytest.fixture(scope="module")
def torsen_fmi2(fmu_paths, tmp_path_factory):
    return rel.unzip_fmu(fmu_paths[FMU], tmp_path_factory.mktemp("unzipped") / FMU)


@pytest.fixture(scope="module")
def torsen_fmi3(fmu3_paths, tmp_path_factory):
    return rel.unzip_fmu(fmu3_paths[FMU], tmp_path_factory.mktemp("unzipped3") / FMU)


@pytest.fixture(params=["2", "3"], ids=["fmi2", "fmi3"])
def fmi(request):
    """The FMI version a check runs on (each check must bite on both)."""
    return request.param


@pytest.fixture
def torsen(request, fmi):
    return request.getfixturevalue(f"torsen_fmi{fmi}")


def mutant(torsen, tmp_path, mutation, flags=()):
    return rel.rebuild_fmu_binary(torsen, tmp_path / f"{FMU}-{mutation}", flags, mutation)


def test_valgrind_check_fails_on_a_leak(torsen, tmp_path, fmi):
    valgrind = need("valgrind")
    fmu = mutant(torsen, tmp_path, "leak")
    driver = rel.compile_driver("memcheck_driver", tmp_path / "memcheck", ["-O0"])
    r = rel.run([valgrind, "--error-exitcode=1", "--leak-check=full", "--errors-for-leak-kinds=all",
                 driver, "--quick", "--fmi", fmi, fmu], timeout=600)
    assert r.returncode != 0
    assert "definitely lost" in r.stderr


def test_valgrind_check_fails_on_a_heap_overflow(torsen, tmp_path, fmi):
    valgrind = need("valgrind")
    fmu = mutant(torsen, tmp_path, "overflow")
    driver = rel.compile_driver("memcheck_driver", tmp_path / "memcheck", ["-O0"])
    r = rel.run([valgrind, "--error-exitcode=1", driver, "--quick", "--fmi", fmi, fmu], timeout=600)
    assert r.returncode != 0
    assert "Invalid write" in r.stderr


def test_misuse_check_fails_on_a_silent_ok(torsen_fmi3, tmp_path):
    """The FMI 3.0 misuse of the memcheck driver fails when a refusal turns into fmi3OK."""
    fmu = mutant(torsen_fmi3, tmp_path, "fmi3_silent_ok")
    driver = rel.compile_driver("memcheck_driver", tmp_path / "memcheck", ["-O1"])
    r = rel.run([driver, "--quick", "--fmi", "3", fmu], timeout=600)
    assert r.returncode != 0 and "memcheck: FAILED (FMI 3)" in r.stdout
    assert "EnterConfigurationMode" in r.stderr and "expected fmi3Error" in r.stderr


def test_sanitized_python_process_aborts_on_a_heap_overflow(torsen_fmi2, tmp_path):
    """The environment scripts/sanitize_tests.py runs pytest in really loads the ASan
    runtime and stops at the first finding inside an FMU loaded through fmpy."""
    fmu = mutant(torsen_fmi2, tmp_path, "overflow", rel.SANITIZE_FLAGS)
    code = ("import sys; from fmpy import simulate_fmu\n"
            f"simulate_fmu({str(fmu)!r}, fmi_type='CoSimulation', stop_time=0.01, "
            "output_interval=0.001)\nprint('survived')\n")
    r = rel.run([sys.executable, "-c", code], timeout=300, env=rel.sanitizer_env())
    assert r.returncode != 0 and "survived" not in r.stdout
    # UBSan's object-size check or ASan, whichever sees it first
    assert ("AddressSanitizer: heap-buffer-overflow" in r.stderr
            or "runtime error: store to address" in r.stderr), r.stderr[-3000:]


def test_thread_check_fails_on_state_shared_between_instances(torsen, tmp_path, fmi):
    fmu = mutant(torsen, tmp_path, "shared_state")
    driver = rel.compile_driver("threads_driver", tmp_path / "threads", ["-O2"])
    r = rel.run([driver, "--fmi", fmi, "--instances", 64, "--threads", 8, "--steps", 400, fmu], timeout=600)
    assert r.returncode != 0
    assert "threads: FAILED" in r.stdout and " 0 mismatches" not in r.stdout


def test_long_run_check_fails_on_an_energy_leak(torsen, tmp_path, fmi):
    fmu = mutant(torsen, tmp_path, "energy")
    driver = rel.compile_driver("longrun_driver", tmp_path / "longrun", ["-O2"])
    r = rel.run([driver, "--fmi", fmi, fmu, "--steps", 20000], timeout=600)
    res = json.loads(r.stdout)
    assert r.returncode != 0 and res["ok"] is False
    assert res["drift_mechanical_final"] > 1e-9


def test_fuzzer_finds_a_planted_crash(torsen, tmp_path, fmi):
    cc = rel.clang()
    if cc is None:
        need("clang")
    src = mutant(torsen, tmp_path, "crash") / "sources"
    try:
        fuzzer = rel.compile_fuzzer(src, tmp_path / "fuzz_mutant", mutant=True, cc=cc)
    except RuntimeError as e:
        # the first line of the compiler's complaint: pytest's summary keeps one line a skip
        (pytest.fail if STRICT else pytest.skip)(str(e).strip().splitlines()[0][:200])
    corpus = tmp_path / "corpus"
    corpus.mkdir()
    # it stops at the crash: after about 5e4 inputs for FMI 2.0, 1e5 for FMI 3.0 (more kinds
    # of call, one more layer); the budget leaves room for a loaded machine
    budget = 240
    r = rel.run([fuzzer, f"-max_total_time={budget}", "-seed=1", f"-artifact_prefix={tmp_path}/",
                 corpus], timeout=budget + 340)
    assert r.returncode != 0, r.stderr[-3000:]
    assert "ERROR: libFuzzer: deadly signal" in r.stderr, r.stderr[-3000:]
    assert list(tmp_path.glob("crash-*")), "no crash input written"
