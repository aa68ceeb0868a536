#!/usr/bin/env bash
# Installs the independent 3DGS reader used by tests/host/test_splat_transform_interop.cpp:
# the npm package @playcanvas/splat-transform, pinned, into $SPLATSIM_DEPS/npm/splat-transform
# (default ~/.cache/splatsim), outside the repository. Idempotent: does nothing when that
# version is already there. Needs Node >= 18 and npm (the npm registry). Prints the CLI's path.
# 2.7.1 is the newest release that supports Node 20 (engines: node >= 18); 3.x needs Node 22.
set -euo pipefail
SPLAT_TRANSFORM_VERSION=2.7.1

DEPS="${SPLATSIM_DEPS:-$HOME/.cache/splatsim}"
dir="$DEPS/npm/splat-transform"
cli="$dir/node_modules/.bin/splat-transform"
pkg="$dir/node_modules/@playcanvas/splat-transform/package.json"
log() { echo "[splat-transform] $*" >&2; }

installed_version() {
  [ -x "$cli" ] && [ -f "$pkg" ] || return 0
  node -e 'process.stdout.write(require(process.argv[1]).version)' "$pkg" 2>/dev/null || true
}

command -v node >/dev/null || { log "node is missing (Node >= 18 is needed)"; exit 1; }
command -v npm >/dev/null || { log "npm is missing"; exit 1; }
node_major=$(node -p 'process.versions.node.split(".")[0]')
if [ "$node_major" -lt 18 ]; then
  log "Node $(node --version) is too old: @playcanvas/splat-transform@$SPLAT_TRANSFORM_VERSION needs Node >= 18"
  exit 1
fi

if [ "$(installed_version)" = "$SPLAT_TRANSFORM_VERSION" ]; then
  log "@playcanvas/splat-transform@$SPLAT_TRANSFORM_VERSION present in $dir"
else
  log "installing @playcanvas/splat-transform@$SPLAT_TRANSFORM_VERSION into $dir"
  mkdir -p "$DEPS/npm"
  rm -rf "$dir.tmp"
  # --ignore-scripts: the only install script (webgpu's postinstall) is for macOS.
  npm install --prefix "$dir.tmp" --no-save --no-package-lock --no-audit --no-fund --ignore-scripts \
    --loglevel=error "@playcanvas/splat-transform@$SPLAT_TRANSFORM_VERSION" >&2
  rm -rf "$dir"
  mv "$dir.tmp" "$dir"
  [ "$(installed_version)" = "$SPLAT_TRANSFORM_VERSION" ] || { log "install failed"; exit 1; }
fi
echo "$cli"
