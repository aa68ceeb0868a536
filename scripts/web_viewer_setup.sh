#!/usr/bin/env bash
# Installs the JavaScript that `splatsim view` copies into its offline page: three.js and the
# @mkkellogg/gaussian-splats-3d splat renderer, pinned (and ws, for the headless check), into $SPLATSIM_DEPS/npm/web-viewer
# (default ~/.cache/splatsim), outside the repository. Idempotent: does nothing when those
# versions are there. Needs node and npm (the npm registry). Prints the folder.
set -euo pipefail
GS3D_VERSION=0.4.7
THREE_VERSION=0.170.0
WS_VERSION=8.18.0  # for scripts/web_view_check.mjs on Node.js without a global WebSocket (< 22)

DEPS="${SPLATSIM_DEPS:-$HOME/.cache/splatsim}"
dir="$DEPS/npm/web-viewer"
stamp="$dir/.versions"
want="gaussian-splats-3d@$GS3D_VERSION three@$THREE_VERSION ws@$WS_VERSION"
log() { echo "[web-viewer] $*" >&2; }

if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  log "$want present in $dir"
else
  command -v npm >/dev/null || { log "npm is missing"; exit 1; }
  log "installing $want into $dir"
  mkdir -p "$DEPS/npm"
  rm -rf "$dir.tmp"
  npm install --prefix "$dir.tmp" --no-save --no-package-lock --no-audit --no-fund --ignore-scripts \
    --loglevel=error "@mkkellogg/gaussian-splats-3d@$GS3D_VERSION" "three@$THREE_VERSION" "ws@$WS_VERSION" >&2
  [ -f "$dir.tmp/node_modules/three/build/three.cjs" ] &&
    [ -f "$dir.tmp/node_modules/@mkkellogg/gaussian-splats-3d/build/gaussian-splats-3d.umd.cjs" ] &&
    [ -f "$dir.tmp/node_modules/ws/wrapper.mjs" ] ||
    { log "install failed"; exit 1; }
  echo "$want" > "$dir.tmp/.versions"
  rm -rf "$dir"
  mv "$dir.tmp" "$dir"
fi
echo "$dir"
