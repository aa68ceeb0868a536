#!/usr/bin/env bash
# One command from a fresh Debian 12 machine: set up, build, run the default scene.
# Usage: scripts/demo.sh [scene.toml] [splatsim run options...]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bash "$here/scripts/build.sh" openmp
cd "$here"
export OMP_PROC_BIND=${OMP_PROC_BIND:-false}
scene=${1:-scenes/jelly_drop.toml}
shift || true
exec ./build/openmp/src/splatsim run "$scene" "$@"
