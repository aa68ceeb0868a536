#!/usr/bin/env bash
# One command from a fresh Debian 12 machine: set up, build, run the whole test suite
# (every kernel test once per enabled Kokkos backend; OpenMP with 2 threads so races show), then
# the sanitizer job: the host tests under ASan + UBSan and the fuzzers (scripts/sanitize.sh;
# SPLATSIM_TEST_SANITIZE=0 leaves it out).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/build.sh" openmp
bash "$here/scripts/splat_transform_check.sh" >/dev/null || echo "[test] no splat-transform: the interop test will fail" >&2
cd "$here"
OMP_NUM_THREADS=2 OMP_PROC_BIND=false ctest --preset openmp -j1 --timeout 900
if [ "${SPLATSIM_TEST_SANITIZE:-1}" != 0 ]; then
  bash "$here/scripts/sanitize.sh"
fi
