#!/usr/bin/env bash
# The sanitizer job (scripts/test.sh runs it after the main suite): builds the sanitize preset
# (clang-14, -O1 -g, AddressSanitizer + UndefinedBehaviorSanitizer on the engine, its host tests
# and the libFuzzer targets; the same Kokkos install), runs the host tests (tests/host, label
# "host") under both sanitizers with 2 OpenMP threads, then fuzzes every input front end for
# SPLATSIM_FUZZ_SECONDS each (scripts/fuzz.sh). A sanitizer report, a leak or a failing test
# fails the job.
# The long physics validations (label "long", tests/CMakeLists.txt) run only with --all: under
# the sanitizers they would take most of an hour on 2 cores.
# Usage: scripts/sanitize.sh [--all | REGEX]   (a regex runs only those host tests, no fuzzing)
#   SPLATSIM_SANITIZE_FUZZ=0   skip the fuzzing
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
bash scripts/setup.sh
extra=()
if [ -z "${Kokkos_ROOT:-}" ] && [ -z "${CMAKE_PREFIX_PATH:-}" ]; then
  extra+=("-DCMAKE_PREFIX_PATH=${SPLATSIM_DEPS:-$HOME/.cache/splatsim}/kokkos-3.4.1-openmp")
fi
start=$(date +%s)
cmake --preset sanitize "${extra[@]}" >/dev/null
cmake --build --preset sanitize -j"$(nproc)" --target splatsim host_tests fuzz_targets
built=$(date +%s)
echo "[sanitize] build: $((built - start)) s" >&2

san=abort_on_error=1:print_stacktrace=1:halt_on_error=1
sym=$(command -v llvm-symbolizer-14 || command -v llvm-symbolizer || true)
if [ -n "$sym" ]; then san="$san:external_symbolizer_path=$sym"; fi
# Leak suppressions: leaks inside third-party libraries that no caller can free (scripts/lsan.supp
# gives each one's reason).
export ASAN_OPTIONS="${ASAN_OPTIONS:-$san:detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-$san}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$here/scripts/lsan.supp:print_suppressions=0}"
export OMP_NUM_THREADS=2 OMP_PROC_BIND=false OMP_WAIT_POLICY=passive
arg=${1:-}
if [ -n "$arg" ] && [ "$arg" != --all ]; then
  ctest --test-dir build/sanitize -L host -R "$arg" -j1 --timeout 1800 --output-on-failure
  exit 0
fi
skip=(-LE long)
[ "$arg" = --all ] && skip=()
ctest --test-dir build/sanitize -L host "${skip[@]}" -j1 --timeout 1800 --output-on-failure
tested=$(date +%s)
echo "[sanitize] host tests under ASan + UBSan: $((tested - built)) s" >&2
if [ "${SPLATSIM_SANITIZE_FUZZ:-1}" != 0 ]; then
  bash scripts/fuzz.sh build/sanitize
  echo "[sanitize] fuzzing: $(($(date +%s) - tested)) s" >&2
fi
