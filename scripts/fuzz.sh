#!/usr/bin/env bash
# Fuzzes the input front ends with libFuzzer + ASan + UBSan, each for a bounded time:
#   ply_reader_fuzz    the 3DGS .ply reader          (seeds: ../shared/data/gs, hand-made files)
#   scene_parser_fuzz  the scene parser and planner  (seeds: scenes/, tests' bad scenes)
#   urdf_loader_fuzz   the URDF loader + info        (seeds: ../shared/data/robots, tests)
#   mjcf_loader_fuzz   the MJCF loader + info        (seeds: ../shared/data/robots, tests)
#   mesh_loader_fuzz   assimp + the mesh front end   (seeds: small meshes, hand-made files)
# Usage: scripts/fuzz.sh [BUILD_DIR [TARGET...]]   (default build/sanitize, every target)
#   The targets are built by the sanitize preset (scripts/sanitize.sh builds them first).
#   SPLATSIM_FUZZ_SECONDS  fuzzing time per target in seconds (default 45)
# Each target gets a fresh temporary corpus of seeds and its dictionary, a fixed seed for
# libFuzzer's random generator, 10 s per input and 2 GB of memory. Exits non-zero when libFuzzer
# reports anything (crash, sanitizer report, leak, uncaught exception, timeout, OOM); the input
# is kept under BUILD_DIR/fuzz/artifacts/<target>/ and its first 2 KB are printed.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$root/build/sanitize}" && pwd)
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(ply_reader_fuzz scene_parser_fuzz urdf_loader_fuzz mjcf_loader_fuzz mesh_loader_fuzz)
secs=${SPLATSIM_FUZZ_SECONDS:-45}
shared=${SPLATSIM_SHARED_DIR:-$root/../shared}
out="$build/fuzz"
mkdir -p "$out"

log() { echo "[fuzz] $*" >&2; }
work=$(mktemp -d "${TMPDIR:-/tmp}/splatsim_fuzz.XXXXXX")
trap 'rm -rf "$work"' EXIT

# $1 = corpus folder, $2 = name, $3 = prefix byte (octal escape or ""), $4 = file
seed() {
  { [ -z "$3" ] || printf "$3"; cat "$4"; } >"$1/$2"
}

seeds_ply() {
  local c=$1 n=0 f name
  for f in "$shared"/data/gs/*.ply; do
    [ -f "$f" ] || continue
    name=$(basename "$f" .ply)
    cp "$f" "$c/real_$name.ply"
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
    ' "$f" "$c/head_$name.ply" 4
    n=$((n + 1))
  done
  [ "$n" -gt 0 ] || { log "no real splats in $shared/data/gs"; return 1; }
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
  } >"$c/hand_ascii_deg1.ply"
  printf 'ply\r\nformat ascii 1.0\r\nelement vertex 0\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\nproperty float scale_0\r\nproperty float scale_1\r\nproperty float scale_2\r\nproperty float rot_0\r\nproperty float rot_1\r\nproperty float rot_2\r\nproperty float rot_3\r\nend_header\r\n' \
    >"$c/hand_ascii_empty_crlf.ply"
  printf 'ply\nformat ascii 1.0\nelement junk 18446744073709551615\nelement vertex 1\n%s\nend_header\n1 2 3 -4 -5 -6 1 0 0 0\n' \
    "$(printf 'property float %s\n' x y z scale_0 scale_1 scale_2 rot_0 rot_1 rot_2 rot_3)" >"$c/hand_ascii_empty_element.ply"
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
  ' >"$c/hand_binary_be_deg0.ply"
  perl -e '
    print "ply\nformat binary_little_endian 1.0\nelement meta 2\nproperty uint a\nproperty uchar b\n",
      "element vertex 1\n", (map { "property float $_\n" } qw(x y z scale_0 scale_1 scale_2 rot_0 rot_1 rot_2 rot_3)),
      "end_header\n", pack("L< C L< C", 1, 2, 3, 4), pack("f<10", 1, 2, 3, -1, -2, -3, 0.5, 0.5, 0.5, 0.5);
  ' >"$c/hand_binary_le_skip.ply"
}

seeds_scene() {
  local c=$1 f n=0
  for f in "$root"/scenes/*.toml "$root"/tests/host/data/bad_scenes/*.toml; do
    [ -f "$f" ] || continue
    cp "$f" "$c/$(basename "$(dirname "$f")")_$(basename "$f")"
    n=$((n + 1))
  done
  [ "$n" -gt 0 ] || { log "no scene files"; return 1; }
  printf '[simulation]\nduration = 0.1\n[domain]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n[[object]]\nname = "a"\nshape = "box"\ncenter = [0.5, 0.5, 0.5]\nsize = [0.2, 0.2, 0.2]\n' >"$c/hand_minimal.toml"
}

seeds_robot() {  # $1 = corpus, $2 = urdf | mjcf
  local c=$1 kind=$2 f n=0 name
  while IFS= read -r f; do
    name=$(echo "${f#"$shared"/data/robots/}" | tr '/' '_')
    if [ "$kind" = urdf ]; then
      seed "$c" "$name" '\000' "$f"
      seed "$c" "floating_visual_info_$name" '\007' "$f"
    else
      grep -q '<mujoco' "$f" || continue
      seed "$c" "$name" "" "$f"
    fi
    n=$((n + 1))
  done < <(if [ "$kind" = urdf ]; then find "$shared/data/robots" "$root/tests/host/data" -name '*.urdf' -size -64k;
           else find "$shared/data/robots" "$root/tests/host/data" -name '*.xml' -size -64k; fi | sort)
  [ "$n" -gt 0 ] || { log "no $kind robots in $shared/data/robots"; return 1; }
  if [ "$kind" = mjcf ]; then
    printf '<mujoco><include file="part.xml"/><worldbody><body name="b"><freejoint/><geom type="mesh" mesh="m"/></body></worldbody><asset><mesh name="m" file="tet.obj"/></asset><keyframe><key name="home" qpos="0 0 1 1 0 0 0 0.5"/></keyframe></mujoco>\n' >"$c/hand_include_mesh.xml"
    printf '<mujoco><include file="robot.xml"/></mujoco>\n' >"$c/hand_self_include.xml"
  else
    printf '\001<robot name="r"><link name="a"><collision><geometry><mesh filename="tet.stl" scale="2 2 2"/></geometry></collision></link><link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>\n' >"$c/hand_mesh_joint.urdf"
  fi
}

seeds_mesh() {
  local c=$1 f
  for f in "$shared"/data/meshes/bullet3_cloth_z_up.obj "$shared"/data/meshes/bullet3_bunny_lowres.obj \
           "$root"/tests/host/data/bowl.obj "$root"/tests/host/data/bad_scenes/open_square.obj; do
    [ -f "$f" ] && seed "$c" "obj_$(basename "$f")" '\000' "$f"
  done
  printf '\001solid t\nfacet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\nendloop\nendfacet\nfacet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\nendloop\nendfacet\nendsolid t\n' >"$c/stl_ascii"
  perl -e 'print "\001", "\0" x 80, pack("L<", 2);
           for my $t ([0,0,0, 0,1,0, 1,0,0], [0,0,0, 1,0,0, 0,0,1]) { print pack("f<12 S<", 0,0,0, @$t, 0); }' >"$c/stl_binary"
  printf '\002ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n4 1 2 3 1\n' >"$c/ply_ascii"
  printf '\003OFF\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n' >"$c/off"
  perl -e 'print "\004", chr(3), pack("f<12", 0,0,0, 1,0,0, 0,1,0, 0,0,1), pack("S<12", 0,2,1, 0,1,3, 0,3,2, 1,2,3);' >"$c/soup"
}

# Dictionaries: the scene keys as docs/scene-format.md documents them, and the robot files' tags.
dict_scene() {
  local t
  {
    for t in simulation domain output splat '[object]' collider mpm rigid sph xpbd coupling camera material; do
      printf '"[%s]"\n' "$t"
    done
    grep -o '^| `[a-z_.]*`' "$root/docs/scene-format.md" | sed 's/^| `\(.*\)`$/"\1 = "/' | sort -u
    printf '"= true"\n"= false"\n"= 1e300"\n"= -0.0"\n"= nan"\n"= inf"\n"= [0, 0, 0]"\n"= \\"\\""\n"\\"\\"\\""\n'
  } >"$1"
}
dict_xml() {
  {
    for w in robot link joint parent child origin xyz rpy axis limit inertial mass inertia visual collision \
             geometry box sphere cylinder mesh filename scale mimic dynamics transmission \
             mujoco worldbody body geom site freejoint include file default class actuator motor position \
             velocity keyframe key qpos compiler angle degree radian option timestep asset size pos quat euler \
             fromto type hinge slide ball free fixed revolute continuous prismatic floating planar \
             contype conaffinity friction frictionloss damping armature stiffness range limited ctrlrange \
             contact exclude inertiafromgeom childclass frame; do
      printf '"%s"\n' "$w"
    done
    printf '"<"\n"</"\n"/>"\n"=\\"\\""\n"<?xml version=\\"1.0\\"?>"\n"<!--"\n"-->"\n"&amp;"\n'
  } >"$1"
}

san=abort_on_error=1:detect_leaks=1:print_stacktrace=1:halt_on_error=1
sym=$(command -v llvm-symbolizer-14 || command -v llvm-symbolizer || true)
if [ -n "$sym" ]; then san="$san:external_symbolizer_path=$sym"; fi
export ASAN_OPTIONS=${ASAN_OPTIONS:-$san} UBSAN_OPTIONS=${UBSAN_OPTIONS:-$san}
# Leaks inside the third-party libraries that no caller can free (each reason in the file).
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$root/scripts/lsan.supp:print_suppressions=0}
export OMP_NUM_THREADS=1  # the loaders are host code; no thread pool noise in the fuzzer
export SPLATSIM_FUZZ_MJCF_INCLUDES="$shared/data/robots/dm_control_acrobot/common"

failed=0
for t in "${targets[@]}"; do
  bin="$build/fuzz/$t"
  [ -x "$bin" ] || bin="$build/$t"
  if [ ! -x "$bin" ]; then log "$t is not built in $build (scripts/sanitize.sh builds it)"; exit 1; fi
  corpus="$work/$t" dict="$work/$t.dict"
  mkdir -p "$corpus"
  case $t in
    ply_reader_fuzz) seeds_ply "$corpus"; cp "$root/fuzz/ply.dict" "$dict" ;;
    scene_parser_fuzz) seeds_scene "$corpus"; dict_scene "$dict" ;;
    urdf_loader_fuzz) seeds_robot "$corpus" urdf; dict_xml "$dict" ;;
    mjcf_loader_fuzz) seeds_robot "$corpus" mjcf; dict_xml "$dict" ;;
    mesh_loader_fuzz) seeds_mesh "$corpus"; : >"$dict" ;;
    *) log "unknown target $t"; exit 1 ;;
  esac
  art="$out/artifacts/$t"
  rm -rf "$art"
  mkdir -p "$art"
  dictopt=()
  [ -s "$dict" ] && dictopt=(-dict="$dict")
  log "$t: $(ls "$corpus" | wc -l) seeds, ${secs}s"
  rc=0
  "$bin" -max_total_time="$secs" -seed=1 -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    "${dictopt[@]}" -artifact_prefix="$art/" "$corpus" >"$out/$t.log" 2>&1 || rc=$?
  if [ "$rc" -ne 0 ]; then
    failed=1
    log "$t FAILED (libFuzzer exit $rc); the end of $out/$t.log:"
    tail -n 80 "$out/$t.log" >&2
    for a in "$art"/*; do
      [ -f "$a" ] || continue
      log "input $a ($(stat -c %s "$a") bytes), first 2 KB:"
      head -c 2048 "$a" | cat -v >&2
      echo >&2
    done
    continue
  fi
  grep -E '^(#[0-9]+[[:space:]]+DONE|stat::number_of_executed_units|stat::peak_rss_mb)' "$out/$t.log" | tr '\n' ' ' >&2 || true
  echo >&2
done
[ "$failed" -eq 0 ] || exit 1
log "no findings"
