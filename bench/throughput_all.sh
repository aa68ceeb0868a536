#!/usr/bin/env bash
# Reruns every throughput bench of docs/performance.md and writes their CSVs (bench_*.csv) into
# OUT_DIR, one bench after the other (run it on an otherwise idle machine); then
#   cp OUT_DIR/*.csv docs/ && /usr/bin/python3 scripts/plot_docs.py
# redraws the figures. Not included: bench_xpbd_bodies (its own rows, docs/bench_xpbd_bodies.csv),
# the PositionBasedDynamics comparison (built outside the project) and the scene runs
# (scripts/scene_timings.py over their output folders).
# Usage: bench/throughput_all.sh [BUILD_DIR=build/openmp] [OUT_DIR=bench-results]
set -u
B=${1:-build/openmp}/bench
O=${2:-bench-results}
mkdir -p "$O"
export OMP_PROC_BIND=false  # OpenMP's default wait policy: passive threads add wake-up latency to every kernel
t2() { OMP_NUM_THREADS=2 "$@"; }
t1() { OMP_NUM_THREADS=1 "$@"; }
log() { echo "== $(date +%T) load $(cut -d' ' -f1 /proc/loadavg): $*" >&2; }
log mpm; t2 "$B/bench_mpm_throughput" --csv "$O/bench_mpm_throughput.csv"
for m in fluid sand von_mises snow; do
  log "mpm $m"; t2 "$B/bench_mpm_throughput" --sizes 100000,1000000 --material $m --csv "$O/bench_mpm_throughput.csv"
done
for s in 0 50; do for sh in "" --shuffle; do
  log "mpm sort_every $s $sh"
  t2 "$B/bench_mpm_throughput" --sizes 100000,1000000 --sort-every $s $sh --csv "$O/bench_mpm_throughput.csv"
done; done
log cell list; t1 "$B/bench_cell_list_sort" --csv "$O/bench_cell_list_sort.csv"; t2 "$B/bench_cell_list_sort" --csv "$O/bench_cell_list_sort.csv"
log fill; t2 "$B/bench_splat_fill" --csv "$O/bench_splat_fill.csv"
log sdf bake; t2 "$B/bench_sdf_bake" --csv "$O/bench_sdf_bake.csv"
log sdf sampling; t2 "$B/bench_sdf_sampling" --csv "$O/bench_sdf_sampling.csv"
log humanoid; t2 "$B/bench_rigid_humanoid" --csv "$O/bench_rigid_humanoid.csv"
log rigid batch
t1 "$B/bench_rigid_batch" --header > "$O/bench_rigid_batch.csv"
t2 "$B/bench_rigid_batch" >> "$O/bench_rigid_batch.csv"
for m in humanoid box; do
  t1 "$B/bench_rigid_batch" --model $m >> "$O/bench_rigid_batch.csv"
  t2 "$B/bench_rigid_batch" --model $m >> "$O/bench_rigid_batch.csv"
done
log sph; t2 "$B/bench_sph_dambreak" 0.0064 50 10 "$O/bench_sph_dambreak.csv"; t1 "$B/bench_sph_dambreak" 0.0064 50 10 "$O/bench_sph_dambreak.csv"
log render; t2 "$B/bench_render_splat" --csv "$O/bench_render_splat.csv"; t1 "$B/bench_render_splat" --csv "$O/bench_render_splat.csv"
log cloth
for k in 1 2 3; do t2 "$B/bench_xpbd_cloth" --csv "$O/bench_xpbd_cloth.csv"; done
t1 "$B/bench_xpbd_cloth" --csv "$O/bench_xpbd_cloth.csv"
log done
