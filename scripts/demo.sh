#!/usr/bin/env bash
# One command from a fresh Debian 12 machine: set up, build, run the default scene.
# Usage: scripts/demo.sh [scene.toml] [splatsim run options...]
# A rerun replaces the scene's previous output (--overwrite) unless --resume is given.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/build.sh" openmp
cd "$here"
export OMP_PROC_BIND=${OMP_PROC_BIND:-false}
scene=${1:-scenes/jelly_drop.toml}
shift || true
mode=--overwrite
for a in "$@"; do case $a in --resume|--resume-anyway|--overwrite) mode= ;; esac; done
exec ./build/openmp/src/splatsim run "$scene" $mode "$@"
