#!/usr/bin/env bash
# ArticulationBatch throughput at 1 and 2 OpenMP threads (separate processes), one CSV line
# each, then the 2-thread / 1-thread ratio. Usage: bench/rigid_batch.sh [BUILD_DIR] [bench args]
set -euo pipefail
build=${1:-build/openmp}
shift || true
exe="$build/bench/bench_rigid_batch"
l1=$(OMP_NUM_THREADS=1 OMP_PROC_BIND=false "$exe" --header "$@")
l2=$(OMP_NUM_THREADS=2 OMP_PROC_BIND=false "$exe" "$@")
echo "$l1"
echo "$l2"
r1=$(echo "$l1" | tail -1 | cut -d, -f9)
r2=$(echo "$l2" | cut -d, -f9)
awk -v a="$r1" -v b="$r2" 'BEGIN { printf "ratio_2_over_1_threads,%.3f\n", b / a }'
