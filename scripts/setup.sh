#!/usr/bin/env bash
# Installs what splatsim needs and is missing; idempotent. Run as root on Debian 12.
#  - Debian packages by name (only those not yet installed)
#  - Kokkos 3.4.1 (OpenMP+Serial) built from Debian's trilinos source package into
#    $SPLATSIM_DEPS (default ~/.cache/splatsim), unless a Kokkos is already given
#    through Kokkos_ROOT or CMAKE_PREFIX_PATH.
set -euo pipefail

DEPS="${SPLATSIM_DEPS:-$HOME/.cache/splatsim}"
KOKKOS_PREFIX="$DEPS/kokkos-3.4.1-openmp"
PKGS=(cmake g++ make pkg-config libeigen3-dev libhdf5-dev libembree-dev
      libgtest-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev dpkg-dev clang-14 libclang-rt-14-dev llvm-14 libassimp-dev
      libtinyxml2-dev libmujoco-dev liburdfdom-dev libpng-dev ffmpeg chromium python3-matplotlib)
# Node.js and npm for the web viewer's libraries and its headless check: Debian's, unless a node
# is already on PATH (a newer one from elsewhere stays).
command -v node >/dev/null || PKGS+=(nodejs)
command -v npm >/dev/null || PKGS+=(npm)

log() { echo "[setup] $*" >&2; }

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  log "installing Debian packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q >/dev/null
  apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
else
  log "Debian packages present"
fi

have_kokkos() {
  [ -n "${Kokkos_ROOT:-}" ] && return 0
  local d
  local IFS=:
  for d in ${CMAKE_PREFIX_PATH:-}; do
    ls "$d"/lib*/cmake/Kokkos/KokkosConfig.cmake >/dev/null 2>&1 && return 0
  done
  return 1
}

if have_kokkos; then
  log "using the Kokkos given by Kokkos_ROOT/CMAKE_PREFIX_PATH"
elif [ -f "$KOKKOS_PREFIX/.complete" ]; then
  log "Kokkos 3.4.1 (OpenMP) cached in $KOKKOS_PREFIX"
else
  log "building Kokkos 3.4.1 (OpenMP+Serial) from Debian's trilinos source package"
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  # Private apt configuration for deb-src: reuse the machine's Debian entry, change nothing.
  src=$(grep -l "deb.debian.org/debian$\|debian.org/debian\b" /etc/apt/sources.list.d/*.sources 2>/dev/null | head -1 || true)
  mkdir -p "$work/apt/lists/partial" "$work/src"
  if [ -n "$src" ]; then
    uris=$(awk '/^URIs:/{print $2; exit}' "$src")
    signed=$(awk '/^Signed-By:/{print $2; exit}' "$src")
  else
    uris=http://deb.debian.org/debian
    signed=/usr/share/keyrings/debian-archive-keyring.gpg
  fi
  cat > "$work/apt/src.sources" <<SRC
Types: deb-src
URIs: $uris
Suites: bookworm
Components: main
Signed-By: $signed
SRC
  aptopts=(-o Dir::Etc::SourceList=/dev/null -o "Dir::Etc::SourceParts=$work/apt"
           -o "Dir::State::Lists=$work/apt/lists" -o APT::Sandbox::User=root)
  apt-get "${aptopts[@]}" update -q >/dev/null
  (cd "$work/src" && apt-get "${aptopts[@]}" source --download-only trilinos >/dev/null)
  tarball=$(ls "$work"/src/trilinos_*.orig.tar.* | head -1)
  tar xf "$tarball" -C "$work/src" --wildcards '*/packages/kokkos/*'
  kokkos_src=$(echo "$work"/src/*/packages/kokkos)
  cmake -S "$kokkos_src" -B "$work/build" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_INSTALL_PREFIX="$KOKKOS_PREFIX" -DKokkos_ENABLE_OPENMP=ON -DKokkos_ENABLE_SERIAL=ON \
    -DCMAKE_CXX_STANDARD=17 -DBUILD_SHARED_LIBS=OFF -DCMAKE_POSITION_INDEPENDENT_CODE=ON >/dev/null
  cmake --build "$work/build" -j"$(nproc)" >/dev/null
  cmake --install "$work/build" >/dev/null
  touch "$KOKKOS_PREFIX/.complete"
  log "Kokkos installed in $KOKKOS_PREFIX"
fi

# The JavaScript that `splatsim view` copies into its page (three.js, gaussian-splats-3d; pinned,
# cached in $DEPS/npm/web-viewer, about 5 s the first time).
if command -v npm >/dev/null; then
  bash "$(dirname "$0")/web_viewer_setup.sh" >/dev/null ||
    log "web viewer libraries not installed (npm failed): splatsim view and test_web_view need them"
else
  log "npm is missing: splatsim view and test_web_view need scripts/web_viewer_setup.sh"
fi
