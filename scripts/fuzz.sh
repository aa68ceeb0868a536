#!/usr/bin/env bash
# Fuzzes the 3DGS .ply reader with libFuzzer + ASan + UBSan for a bounded time.
# Usage: scripts/fuzz.sh [BUILD_DIR]          (default build/fuzz; ctest passes build/<preset>/tests/fuzz)
#   SPLATSIM_FUZZ_SECONDS  fuzzing time in seconds (default 60)
#   CXX_FUZZ               the clang++ to use (default clang++-14, else clang++)
# Builds fuzz/ (clang, only src/io/ply_gaussians.cpp and gaussian_cloud.cpp, no Kokkos), seeds a
# temporary corpus with the real splats in ../shared/data/gs, their first vertices and small
# hand-made files (ascii, big-endian, mixed types), then runs the fuzzer. Exits non-zero when
# libFuzzer reports anything (crash, sanitizer report, leak, uncaught exception, timeout, OOM);
# the input is kept under BUILD_DIR/artifacts/. Exit 77 (ctest: skipped) only outside CI when
# clang is missing.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=$(mkdir -p "${1:-$root/build/fuzz}" && cd "${1:-$root/build/fuzz}" && pwd)
secs=${SPLATSIM_FUZZ_SECONDS:-60}
shared=${SPLATSIM_SHARED_DIR:-$root/../shared}

log() { echo "[fuzz] $*" >&2; }
in_ci() { case "${CI:-}" in "" | 0 | false | False | FALSE) return 1 ;; esac; return 0; }

cxx=${CXX_FUZZ:-}
if [ -z "$cxx" ]; then
  for c in clang++-14 clang++; do
    if command -v "$c" >/dev/null; then cxx=$c; break; fi
  done
fi
if [ -z "$cxx" ]; then
  log "no clang++: scripts/setup.sh installs clang-14 and libclang-rt-14-dev"
  if in_ci; then exit 1; else exit 77; fi
fi

# Build (incremental: a CMake project of its own).
cmake -S "$root/fuzz" -B "$out/build" -DCMAKE_CXX_COMPILER="$(command -v "$cxx")" >/dev/null
cmake --build "$out/build" -j2 >/dev/null
bin="$out/build/ply_reader_fuzz"

# Corpus: a fresh temporary folder for every run.
corpus=$(mktemp -d "${TMPDIR:-/tmp}/splatsim_fuzz_corpus.XXXXXX")
trap 'rm -rf "$corpus"' EXIT
nreal=0
for f in "$shared"/data/gs/*.ply; do
  [ -f "$f" ] || continue
  name=$(basename "$f" .ply)
  cp "$f" "$corpus/real_$name.ply"
  # The same header with its first 4 vertices: small enough for libFuzzer to mutate quickly.
  perl -e '
    my ($in, $outp, $keep) = @ARGV;
    open(my $f, "<:raw", $in) or die "$in: $!";
    my $d = do { local $/; <$f> };
    my $e = index($d, "end_header\n");
    die "$in: no end_header" if $e < 0;
    my $h = substr($d, 0, $e + 11);
    my %sz = (char => 1, uchar => 1, int8 => 1, uint8 => 1, short => 2, ushort => 2, int16 => 2,
              uint16 => 2, int => 4, uint => 4, int32 => 4, uint32 => 4, float => 4, float32 => 4,
              double => 8, float64 => 8);
    my ($stride, $in_vertex) = (0, 0);
    for (split /\n/, $h) {
      if (/^element (\S+)/) { $in_vertex = $1 eq "vertex"; }
      elsif ($in_vertex && /^property (\S+) \S+$/) { $stride += $sz{$1}; }
    }
    $h =~ s/^element vertex \d+$/element vertex $keep/m;
    open(my $o, ">:raw", $outp) or die "$outp: $!";
    print $o $h, substr($d, $e + 11, $keep * $stride);
  ' "$f" "$corpus/head_$name.ply" 4
  nreal=$((nreal + 1))
done
if [ "$nreal" -eq 0 ]; then
  log "no real splats in $shared/data/gs"
  if in_ci; then exit 1; fi
fi

# Hand-made: ascii, SH degree 1, normals, mixed types, an extra, elements before/after vertex.
{
  printf 'ply\nformat ascii 1.0\ncomment hand-made seed\n'
  printf 'element camera 1\nproperty int width\nproperty double fx\n'
  printf 'element vertex 2\n'
  for p in x y z nx ny nz; do printf 'property float %s\n' "$p"; done
  printf 'property uchar f_dc_0\nproperty short f_dc_1\nproperty double f_dc_2\n'
  for k in 0 1 2 3 4 5 6 7 8; do printf 'property float f_rest_%s\n' "$k"; done
  printf 'property float opacity\n'
  for p in scale_0 scale_1 scale_2 rot_0 rot_1 rot_2 rot_3; do printf 'property float %s\n' "$p"; done
  printf 'property int label\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n'
  printf '640 525.5\n'
  printf '0.1 -2.5e-3 3 0 0 1 255 -32768 0.28209479177387814 1 2 3 4 5 6 7 8 9 -1.5 -4 -4.5 -5 1 0 0 0 7\n'
  printf '+1e38 -0 nan 0 1 0 0 32767 -1e300 0 0 0 0 0 0 0 0 0 inf -1e-45 0 0 0.5 0.5 0.5 0.5 -2147483648\n'
  printf '3 0 1 1\n'
} >"$corpus/hand_ascii_deg1.ply"
printf 'ply\r\nformat ascii 1.0\r\nelement vertex 0\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\nproperty float scale_0\r\nproperty float scale_1\r\nproperty float scale_2\r\nproperty float rot_0\r\nproperty float rot_1\r\nproperty float rot_2\r\nproperty float rot_3\r\nend_header\r\n' \
  >"$corpus/hand_ascii_empty_crlf.ply"
# Hand-made: ascii, an element without properties (and a huge count) before the vertices.
printf 'ply\nformat ascii 1.0\nelement junk 18446744073709551615\nelement vertex 1\n%s\nend_header\n1 2 3 -4 -5 -6 1 0 0 0\n' \
  "$(printf 'property float %s\n' x y z scale_0 scale_1 scale_2 rot_0 rot_1 rot_2 rot_3)" >"$corpus/hand_ascii_empty_element.ply"
# Hand-made: binary big-endian, SH degree 0, no normals, double/int/ushort/char properties.
perl -e '
  print "ply\nformat binary_big_endian 1.0\ncomment hand-made seed\nelement vertex 3\n",
    "property double x\nproperty float y\nproperty int z\n",
    (map { "property float f_dc_$_\n" } 0 .. 2), "property float opacity\n",
    "property ushort scale_0\nproperty short scale_1\nproperty float scale_2\n",
    (map { "property float rot_$_\n" } 0 .. 3), "property char flag\nend_header\n";
  for my $i (0 .. 2) {
    print pack("d> f> l> f>3 f> S> s> f> f>4 c",
               0.5 * $i, -1.25, -7 + $i, 0.1, 0.2, 0.3, 2.0 - $i, 65535, -3, -4.5, 1, 0, 0, 0, -128 + $i);
  }
' >"$corpus/hand_binary_be_deg0.ply"
# Hand-made: binary little-endian with a fixed-size element before the vertex element.
perl -e '
  print "ply\nformat binary_little_endian 1.0\nelement meta 2\nproperty uint a\nproperty uchar b\n",
    "element vertex 1\n", (map { "property float $_\n" } qw(x y z scale_0 scale_1 scale_2 rot_0 rot_1 rot_2 rot_3)),
    "end_header\n", pack("L< C L< C", 1, 2, 3, 4), pack("f<10", 1, 2, 3, -1, -2, -3, 0.5, 0.5, 0.5, 0.5);
' >"$corpus/hand_binary_le_skip.ply"
log "corpus: $(ls "$corpus" | wc -l) seeds ($nreal real files); fuzzing ${secs}s with $cxx"

rm -rf "$out/artifacts"
mkdir -p "$out/artifacts"
san=abort_on_error=1:detect_leaks=1:print_stacktrace=1:halt_on_error=1
sym=$("$cxx" -print-prog-name=llvm-symbolizer)  # llvm-14: stack traces with file:line
if [ -x "$sym" ]; then san="$san:external_symbolizer_path=$sym"; fi
export ASAN_OPTIONS=${ASAN_OPTIONS:-$san} UBSAN_OPTIONS=${UBSAN_OPTIONS:-$san}
rc=0
"$bin" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  -dict="$root/fuzz/ply.dict" -artifact_prefix="$out/artifacts/" "$corpus" >"$out/fuzz.log" 2>&1 || rc=$?
if [ "$rc" -ne 0 ]; then
  log "FAILED (libFuzzer exit $rc); the end of $out/fuzz.log:"
  tail -n 80 "$out/fuzz.log" >&2
  for a in "$out"/artifacts/*; do
    [ -f "$a" ] || continue
    log "input $a ($(stat -c %s "$a") bytes), first 2 KB:"
    head -c 2048 "$a" | cat -v >&2
    echo >&2
  done
  exit 1
fi
grep -E '^(INFO: Loaded|INFO: seed corpus|#[0-9]+[[:space:]]+(INITED|DONE)|Done |stat::)' "$out/fuzz.log" || true
log "no findings"
