"""Reliability of the FMUs under hostile hosts, through the C drivers of fmu/host:
valgrind memcheck, the sanitizers, 64 instances on 8 threads, a long co-simulation with
its energy balances, and bounded fuzzing. The drivers run on the FMI 2.0 and the FMI 3.0
FMUs (--fmi 3: the same scenarios through fmu/host/fmu3_host.h, plus FMI 3.0 misuse).

Budgets come from the environment (scripts/reliability.sh sets the CI values):
  WORMGEAR_RELIABILITY_STRICT=1   a missing tool (valgrind, clang/libFuzzer) fails instead
                                  of skipping
  WORMGEAR_LONGRUN_STEPS          co-simulation steps of the long run (default 10^6)
  WORMGEAR_FUZZ_SECONDS           fuzzing time per FMU (default 5)
  WORMGEAR_FUZZ3_SECONDS          the same for the FMI 3.0 FMUs (default: half of it)
"""
import json
import os
import re
import shutil

import pytest

from wormgear import fmubuild, reliability as rel

from fmu_helpers import require_native

STRICT = os.environ.get("WORMGEAR_RELIABILITY_STRICT") == "1"
LONGRUN_STEPS = int(float(os.environ.get("WORMGEAR_LONGRUN_STEPS", "1e6")))
FUZZ_SECONDS = int(os.environ.get("WORMGEAR_FUZZ_SECONDS", "5"))
FUZZ3_SECONDS = int(os.environ.get("WORMGEAR_FUZZ3_SECONDS", str(max(1, FUZZ_SECONDS // 2))))
NAMES = fmubuild.MODEL_NAMES

@pytest.fixture(scope="module", autouse=True)
def our_build_only(fmu_dir):
    require_native(str(fmu_dir / "TorsenT1.fmu"), "The reliability drivers (compiled with the FMU's own sources)")



def need(tool: str) -> str:
    path = shutil.which(tool)
    if path is None:
        message = f"{tool} is not installed (scripts/reliability.sh installs it)"
        if STRICT:
            pytest.fail(message)
        pytest.skip(message)
    return path


def need_clang() -> str:
    cc = rel.clang()
    if cc is None:
        need("clang")
    return cc


def show(result) -> str:
    return f"exit code {result.returncode}\n--- stdout\n{result.stdout[-4000:]}\n" \
           f"--- stderr\n{result.stderr[-6000:]}"


@pytest.fixture(scope="module")
def unzipped(fmu_paths, tmp_path_factory) -> dict:
    root = tmp_path_factory.mktemp("unzipped")
    return {n: rel.unzip_fmu(fmu_paths[n], root / n) for n in NAMES}


FMI_VERSIONS = ["2", "3"]
versions = pytest.mark.parametrize("fmi", FMI_VERSIONS, ids=["fmi2", "fmi3"])


@pytest.fixture(scope="module")
def unzipped3(fmu3_paths, tmp_path_factory) -> dict:
    root = tmp_path_factory.mktemp("unzipped3")
    return {n: rel.unzip_fmu(fmu3_paths[n], root / n) for n in NAMES}


@pytest.fixture
def of_version(request):
    """The unzipped FMUs of one FMI version: of_version("2") or of_version("3")."""
    return lambda fmi: request.getfixturevalue("unzipped" if fmi == "2" else "unzipped3")


@pytest.fixture(scope="module")
def drivers(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("drivers")
    return {name: rel.compile_driver(name, out / name, ["-O2"])
            for name in ("memcheck_driver", "threads_driver", "longrun_driver")}


@pytest.fixture
def sanitized(of_version, tmp_path):
    """The FMUs of one FMI version rebuilt from their own sources with the sanitize
    variant's flags."""
    return lambda fmi: {n: rel.rebuild_fmu_binary(of_version(fmi)[n], tmp_path / fmi / n,
                                                  rel.SANITIZE_FLAGS) for n in NAMES}


# ------------------------------------------------------------------------ memcheck

@versions
def test_memcheck_driver_passes(of_version, drivers, fmi):
    r = rel.run([drivers["memcheck_driver"], "--fmi", fmi, *of_version(fmi).values()], timeout=300)
    assert r.returncode == 0, show(r)
    assert f"memcheck: all checks passed (FMI {fmi})" in r.stdout
    for n in NAMES:
        assert re.search(rf"memcheck: {n}: \d+ instances, .* 0 failed checks", r.stdout), r.stdout
    print(r.stdout.strip())


@versions
def test_valgrind_memcheck_zero_errors_zero_leaks(of_version, tmp_path, fmi):
    """Every FMU in ME and CS, states, serialization, bad parameters, bad calls, reset and
    many instances under valgrind: no error of any kind, no byte leaked or left reachable."""
    valgrind = need("valgrind")
    driver = rel.compile_driver("memcheck_driver", tmp_path / "memcheck", ["-O0"])
    r = rel.run([valgrind, "--error-exitcode=1", "--leak-check=full", "--show-leak-kinds=all",
                 "--errors-for-leak-kinds=all", "--track-origins=yes", driver, "--fmi", fmi,
                 *of_version(fmi).values()], timeout=1200)
    assert r.returncode == 0, show(r)
    assert f"memcheck: all checks passed (FMI {fmi})" in r.stdout
    assert "ERROR SUMMARY: 0 errors from 0 contexts" in r.stderr, show(r)
    assert "All heap blocks were freed -- no leaks are possible" in r.stderr, show(r)


@versions
def test_memcheck_driver_under_asan_ubsan_with_leak_detection(sanitized, tmp_path, fmi):
    """The same driver, compiled with ASan+UBSan, on the sanitized FMUs, LeakSanitizer on."""
    driver = rel.compile_driver("memcheck_driver", tmp_path / "memcheck_asan",
                                ["-O1", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
                                 "-fno-sanitize-recover=all"])
    env = rel.sanitizer_env(leaks=True)
    env.pop("LD_PRELOAD")  # the driver links the runtime itself
    r = rel.run([driver, "--fmi", fmi, *sanitized(fmi).values()], timeout=600, env=env)
    assert r.returncode == 0, show(r)
    assert f"memcheck: all checks passed (FMI {fmi})" in r.stdout
    assert "Sanitizer" not in r.stderr, show(r)


# ------------------------------------------------------------------------ threads

@versions
def test_64_instances_on_8_threads_bit_identical_to_sequential(of_version, drivers, fmi):
    r = rel.run([drivers["threads_driver"], "--fmi", fmi, "--instances", 64, "--threads", 8,
                 "--steps", 2000, *of_version(fmi).values()], timeout=600)
    assert r.returncode == 0, show(r)
    assert "64 instances of 3 FMU(s), 2000 steps each, 8 threads: 0 mismatches" in r.stdout
    print(r.stdout.strip())


@versions
def test_threads_clean_under_thread_sanitizer(of_version, tmp_path, fmi):
    """The threaded run again with ThreadSanitizer on FMU and driver: no data race."""
    tsan = ["-fsanitize=thread"]
    fmus = [rel.rebuild_fmu_binary(of_version(fmi)[n], tmp_path / n, tsan) for n in NAMES]
    driver = rel.compile_driver("threads_driver", tmp_path / "threads_tsan", ["-O1", *tsan])
    env = dict(os.environ, TSAN_OPTIONS="halt_on_error=1:exitcode=66")
    r = rel.run([driver, "--fmi", fmi, "--instances", 64, "--threads", 8, "--steps", 200, *fmus], timeout=600,
                env=env)
    assert r.returncode == 0, show(r)
    assert "ThreadSanitizer" not in r.stderr, show(r)
    assert "0 mismatches" in r.stdout


# ------------------------------------------------------------------------ long run

def run_long(driver, unzipped_torsen, steps: int, extra=(), fmi="2"):
    r = rel.run([driver, "--fmi", fmi, unzipped_torsen, "--steps", steps, *extra], timeout=3600)
    try:
        result = json.loads(r.stdout)
    except json.JSONDecodeError:
        pytest.fail(f"no JSON from the long-run driver\n{show(r)}")
    return r, result


@versions
def test_long_run_energy_balances_do_not_drift(of_version, drivers, fmi):
    """TorsenT1, temperature-dependent friction, drive and overrun, slipping axles, cooled
    heat port: C_th*(T - T_start) = E_loss + E_heat and W_in = dE_kin + E_loss within 1e-9
    relative after WORMGEAR_LONGRUN_STEPS co-simulation steps of 1 ms."""
    r, res = run_long(drivers["longrun_driver"], of_version(fmi)["TorsenT1"], LONGRUN_STEPS, fmi=fmi)
    print(json.dumps(res))
    assert r.returncode == 0, show(r)
    assert res["steps"] == LONGRUN_STEPS and res["failed_steps"] == 0
    assert res["drift_thermal_max"] < 1e-9 and res["drift_mechanical_max"] < 1e-9
    assert res["drift_thermal_final"] < 1e-9 and res["drift_mechanical_final"] < 1e-9
    # the scenario really exercises what the balances are about
    assert res["E_loss"] > 1e3                       # dissipation
    assert res["E_heat"] < -1e3                      # cooling through the heat port
    assert res["T_max"] - res["T_min"] > 10.0        # temperature-dependent friction in play
    assert res["max_abs_w_L_minus_w_R"] > 1.0        # the differential slips


# ------------------------------------------------------------------------ fuzzing

@pytest.fixture(scope="module")
def clang_fuzzer_ok(tmp_path_factory):
    cc = need_clang()
    probe = tmp_path_factory.mktemp("probe")
    (probe / "p.c").write_text("#include <stdint.h>\n#include <stddef.h>\n"
                               "int LLVMFuzzerTestOneInput(const uint8_t *d, size_t n)"
                               "{(void)d;(void)n;return 0;}\n")
    r = rel.run([cc, "-fsanitize=fuzzer", probe / "p.c", "-o", probe / "p"], timeout=120)
    if r.returncode != 0:
        # one line for pytest's summary: the linker's first complaint, not its whole output
        first = next((ln.strip() for ln in r.stderr.splitlines() if ln.strip()), "no message")
        message = f"clang has no libFuzzer runtime (install libclang-rt-dev): {first[:160]}"
        if STRICT:
            pytest.fail(message)
        pytest.skip(message)
    return cc


@versions
@pytest.mark.parametrize("name", NAMES)
def test_bounded_fuzzing_finds_nothing(of_version, clang_fuzzer_ok, tmp_path, name, fmi):
    """Random FMI call sequences and values (fmu/host/fuzz_fmu.c) for WORMGEAR_FUZZ_SECONDS
    (FMI 3.0: WORMGEAR_FUZZ3_SECONDS): no crash, leak, undefined behaviour, silent failure,
    broken state round trip, or (FMI 3.0) FMI 2.0 name in a message."""
    seconds = FUZZ_SECONDS if fmi == "2" else FUZZ3_SECONDS
    fuzzer = rel.compile_fuzzer(of_version(fmi)[name] / "sources", tmp_path / f"fuzz_{name}",
                                cc=clang_fuzzer_ok)
    corpus = tmp_path / "corpus"
    corpus.mkdir()
    r = rel.run([fuzzer, f"-max_total_time={seconds}", "-timeout=60", "-print_final_stats=1",
                 "-seed=1", f"-artifact_prefix={tmp_path}/", corpus],
                timeout=seconds + 300)
    stats = rel.parse_fuzz_stats(r.stderr)
    print(f"fuzz FMI {fmi} {name}: {stats}")
    assert r.returncode == 0, show(r)
    assert stats.get("runs", 0) > 100 * seconds, stats   # it really ran


# ------------------------------------------------------------------------ overflow

# Found by fuzzing with -DFUZZ_FINITE_OUTPUTS: finite derivatives carried a state past
# DBL_MAX and the step was accepted.
@pytest.mark.parametrize("name", NAMES)
def test_a_step_that_overflows_is_not_reported_ok(fmu_paths, name):
    """A finite but huge heat flow makes E_heat overflow within one step: the step must be
    discarded (or refused), never reported fmi2OK with infinite outputs."""
    import math

    from fmpy.fmi1 import FMICallException

    from fmu_helpers import Instance
    with Instance(fmu_paths[name], "CS", {"frictionModel": 3, "Q_flow": -1.7976931348623157e308}) as inst:
        inst.initialize()
        try:
            inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=2.0)
        except FMICallException as e:
            assert e.status in (2, 3)   # fmi2Discard or fmi2Error: fine
            return
        values = inst.get(*[v.name for v in inst.md.modelVariables if v.type == "Real"])
        assert all(math.isfinite(x) for x in values)


# Found by the fuzzer's serialize round-trip property: an output that overflowed (E_kin =
# inf from w_d_start = 1e160) was reported with fmi2OK, and its state could not be restored.
@pytest.mark.parametrize("kind", ["CS", "ME"])
def test_every_state_the_fmu_reports_deserializes(fmu_paths, kind):
    """Either the FMU refuses values whose outputs overflow, or a state it handed out (with
    whatever values) serializes and deserializes."""
    import math

    from fmpy.fmi1 import FMICallException

    from fmu_helpers import Instance
    with Instance(fmu_paths["TorsenT1"], kind, {"w_d_start": 1e160}) as inst:
        try:
            inst.initialize()
        except FMICallException:
            return                              # refused: fine
        if math.isfinite(inst.get("E_kin")):
            return                              # no overflow: fine
        state = inst.fmu.getFMUstate()
        blob = inst.fmu.serializeFMUstate(state)
        inst.fmu.freeFMUstate(state)
        again = inst.fmu.deSerializeFMUstate(blob)   # raises while the bug is there
        inst.fmu.freeFMUstate(again)


# Found by fuzzing: such a state (E_kin = inf refused at fmi2ExitInitializationMode) did
# not deserialize; the layer now checks only what the model reads in a state saved dirty.
@pytest.mark.parametrize("kind", ["CS", "ME"])
def test_a_state_taken_in_the_error_state_deserializes(fmu_paths, kind):
    """fmi2GetFMUstate is legal in the error state; what it hands out must come back."""
    from fmpy.fmi1 import FMICallException

    from fmu_helpers import Instance
    with Instance(fmu_paths["TorsenT1"], kind, {"w_d_start": 1e160}) as inst:
        inst.fmu.setupExperiment()
        inst.fmu.enterInitializationMode()
        with pytest.raises(FMICallException):
            inst.fmu.exitInitializationMode()   # the overflow is refused: error state
        state = inst.fmu.getFMUstate()
        blob = inst.fmu.serializeFMUstate(state)
        inst.fmu.freeFMUstate(state)
        again = inst.fmu.deSerializeFMUstate(blob)   # raises while the bug is there
        inst.fmu.freeFMUstate(again)


def test_the_fuzz_harness_knows_every_log_category_the_fmus_declare():
    """The harness traps on a category it does not know: its list must follow the FMUs'."""
    import re
    from wormgear import fmubuild
    source = (fmubuild.FMU_ROOT / "host" / "fuzz_fmu.c").read_text()
    known = re.search(r"known\[\] = \{(.*?)\};", source, re.S).group(1)
    assert set(re.findall(r'"(\w+)"', known)) == {name for name, _ in fmubuild.LOG_CATEGORIES}
