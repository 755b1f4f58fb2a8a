#!/usr/bin/env bash
# Reliability checks of the FMUs, for CI (.ci/run) and by hand:
#   1. the whole FMU test suite against ASan+UBSan builds of the FMUs
#      (scripts/sanitize_tests.py);
#   2. tests/test_reliability*.py with CI budgets, on the FMI 2.0 and the FMI 3.0 FMUs:
#      valgrind memcheck through the C driver, the driver under ASan/UBSan with leak
#      detection, 64 instances on 8 threads (bit-identical to sequential, and under
#      ThreadSanitizer), the 10^7-step TorsenT1 run with its energy balances, libFuzzer
#      (20 s per FMI 2.0 FMU, 10 s per FMI 3.0 FMU), and the planted-fault tests that prove
#      each check fails when its property breaks.
# Installs what it needs (clang with libFuzzer, valgrind) with apt-get when run as root.
#
# Usage: bash scripts/reliability.sh
# Budgets (environment): RELIABILITY_FUZZ_SECONDS (per FMI 2.0 FMU, default 20),
#                        RELIABILITY_FUZZ3_SECONDS (per FMI 3.0 FMU, default 10),
#                        RELIABILITY_LONGRUN_STEPS (default 10000000, each version)
set -euo pipefail
cd "$(dirname "$0")/.."

PY=${PY:-.venv/bin/python}
FUZZ_SECONDS=${RELIABILITY_FUZZ_SECONDS:-20}
FUZZ3_SECONDS=${RELIABILITY_FUZZ3_SECONDS:-10}
LONGRUN_STEPS=${RELIABILITY_LONGRUN_STEPS:-10000000}
start=$(date +%s)
say() { echo "reliability: $* ($(( $(date +%s) - start )) s)"; }

# --- tools -----------------------------------------------------------------------------
have_libfuzzer() {
    local cc dir
    cc=$(command -v clang || true)
    [ -n "$cc" ] || return 1
    dir=$(mktemp -d)
    printf '#include <stdint.h>\n#include <stddef.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n){(void)d;(void)n;return 0;}\n' > "$dir/p.c"
    "$cc" -fsanitize=fuzzer "$dir/p.c" -o "$dir/p" 2>/dev/null
    local rc=$?
    rm -rf "$dir"
    return $rc
}
missing=()
command -v valgrind >/dev/null || missing+=(valgrind)
command -v cc >/dev/null || missing+=(gcc)
have_libfuzzer || missing+=(clang)
if [ ${#missing[@]} -gt 0 ]; then
    if [ "$(id -u)" -ne 0 ]; then
        echo "reliability: missing ${missing[*]} and not root: install them first" >&2
        exit 1
    fi
    say "installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get -o DPkg::Lock::Timeout=600 update -qq
    pkgs=()
    for m in "${missing[@]}"; do
        case $m in
            clang) pkgs+=(clang libclang-rt-dev) ;;   # libFuzzer's runtime is only recommended
            *) pkgs+=("$m") ;;
        esac
    done
    if ! apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${pkgs[@]}" >/dev/null; then
        # no unversioned libclang-rt-dev here: the versioned one is tried below
        base=()
        for p in "${pkgs[@]}"; do [ "$p" = libclang-rt-dev ] || base+=("$p"); done
        apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${base[@]}" >/dev/null
    fi
    if ! have_libfuzzer; then
        # Debian/Ubuntu ship libFuzzer's runtime in libclang-rt-<major>-dev
        major=$(clang --version | sed -n 's/.*clang version \([0-9]*\).*/\1/p' | head -n1)
        apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "libclang-rt-${major}-dev" >/dev/null
    fi
    have_libfuzzer || { echo "reliability: clang cannot build a libFuzzer target" >&2; exit 1; }
fi

# --- Python environment (the Makefile's) -----------------------------------------------
if [ ! -x "$PY" ]; then
    make -s .venv/.installed
fi

# Sanitizer runtimes of this generation (gcc 12, clang 14) cannot map their shadow memory
# when the kernel randomizes mmap with more than 28 bits (vm.mmap_rnd_bits, raised by
# newer kernels): then the sanitized runs go without address randomization (setarch -R).
RUN=()
if [ "$(cat /proc/sys/vm/mmap_rnd_bits 2>/dev/null || echo 0)" -gt 28 ] \
        && setarch "$(uname -m)" -R true 2>/dev/null; then
    RUN=(setarch "$(uname -m)" -R)
    say "vm.mmap_rnd_bits > 28: sanitized runs without ASLR"
fi

work=$(mktemp -d -t wormgear-reliability-XXXXXX)
trap 'rm -rf "$work"' EXIT

# --- 1. the FMU test suite on sanitized FMUs -------------------------------------------
say "building the FMUs (release and sanitize)"
"$PY" scripts/build_fmus.py --out "$work/release" >/dev/null
"$PY" scripts/build_fmus.py --variant sanitize --out "$work/sanitize" >/dev/null
say "FMU test suite under AddressSanitizer + UndefinedBehaviorSanitizer"
"${RUN[@]}" "$PY" scripts/sanitize_tests.py --fmu-dir "$work/sanitize"

# --- 2. drivers, long run, fuzzing, planted faults -------------------------------------
say "FMI 2.0 and 3.0: valgrind, threads, long run ($LONGRUN_STEPS steps), fuzzing (${FUZZ_SECONDS} s / ${FUZZ3_SECONDS} s per FMU)"
WORMGEAR_RELIABILITY_STRICT=1 \
WORMGEAR_LONGRUN_STEPS="$LONGRUN_STEPS" \
WORMGEAR_FUZZ_SECONDS="$FUZZ_SECONDS" \
WORMGEAR_FUZZ3_SECONDS="$FUZZ3_SECONDS" \
    "${RUN[@]}" "$PY" -m pytest -q -s -p no:cacheprovider --durations=0 --fmu-dir "$work/release" \
        --fmu3-dir "$work/release3" \
        tests/test_reliability.py tests/test_reliability_mutants.py \
    || { say "FAILED"; exit 1; }
say "all reliability checks passed"
