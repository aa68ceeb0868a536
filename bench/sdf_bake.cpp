// SDF bake at scale (issue 4): a 128^3 signed distance field of the full-resolution Stanford
// bunny (data/meshes/ajcommon_stanford-bunny.obj, 69,451 triangles), timed stage by stage:
// load (assimp + validation), BVH build (Embree + winding-number tree), distances (Embree
// closest point at every node), signs (fast generalized winding number), copy to the device.
// Target: under 5 s on 2 threads (OMP_NUM_THREADS=2).
// Usage: bench_sdf_bake [--mesh PATH] [--resolution 128] [--beta 2] [--rays] [--repeat 1] [--csv FILE (append)]
#include <chrono>
#include <filesystem>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <Kokkos_Core.hpp>

#include "bench_csv.hpp"
#include "assets/mesh.hpp"
#include "assets/sdf_bake.hpp"
#include "backends/embree/embree_scene.hpp"

using namespace splatsim;

namespace {
double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  std::string mesh = std::string(SPLATSIM_BENCH_SHARED_DIR) + "/data/meshes/ajcommon_stanford-bunny.obj";
  SdfBakeOptions o;
  o.resolution = 128;
  int repeat = 1;
  std::string csv_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--mesh" && i + 1 < argc) mesh = argv[++i];
    else if (a == "--resolution" && i + 1 < argc) o.resolution = std::atoi(argv[++i]);
    else if (a == "--beta" && i + 1 < argc) o.winding_beta = std::atof(argv[++i]);
    else if (a == "--rays") o.sign = SdfSignMethod::RayVote;
    else if (a == "--repeat" && i + 1 < argc) repeat = std::atoi(argv[++i]);
    else if (a == "--csv" && i + 1 < argc) csv_path = argv[++i];
  }
  std::printf("bench_sdf_bake: %s, resolution %d, %d host threads (%s), sign %s\n", mesh.c_str(), o.resolution,
              Kokkos::DefaultHostExecutionSpace().concurrency(), Kokkos::DefaultHostExecutionSpace::name(),
              o.sign == SdfSignMethod::WindingNumber ? "winding number" : "7-ray vote");
  bench::CsvRows csv(csv_path, "mesh,sign,resolution,threads,nodes,faces,load_s,bvh_s,distance_s,sign_s,copy_s,total_s");
  for (int r = 0; r < repeat; ++r) {
    const double t0 = now_s();
    const LoadedMesh lm = load_mesh(mesh);
    const double t_load = now_s() - t0;
    const double t1 = now_s();
    embree::EmbreeScene scene(lm.mesh);
    const double t_embree = now_s() - t1;
    const SdfBake b = bake_sdf(scene, o);
    const double total = now_s() - t0;
    std::printf("mesh: %zu vertices, %zu faces, watertight %s (boundary edges %zu)\n", lm.mesh.vertices.size(),
                lm.mesh.faces.size(), lm.report.watertight ? "yes" : "no", lm.report.boundary_edges);
    std::printf("grid: %d x %d x %d = %zu nodes, dx %.4g m, band %.4g m; inside nodes %zu\n", b.grid.n[0], b.grid.n[1],
                b.grid.n[2], b.stats.nodes, b.grid.dx, b.grid.band, b.stats.inside_nodes);
    std::printf("load        %8.3f s\n", t_load);
    std::printf("bvh build   %8.3f s  (Embree %.3f s, winding-number tree %.3f s)\n", t_embree + b.stats.seconds_bvh,
                t_embree, b.stats.seconds_bvh);
    std::printf("distances   %8.3f s  (%.2f M nodes/s)\n", b.stats.seconds_distance,
                1e-6 * b.stats.nodes / b.stats.seconds_distance);
    std::printf("signs       %8.3f s  (%.2f M nodes/s)\n", b.stats.seconds_sign, 1e-6 * b.stats.nodes / b.stats.seconds_sign);
    std::printf("copy        %8.3f s\n", b.stats.seconds_copy);
    std::printf("total       %8.3f s  (bake without load %.3f s; target < 5 s)\n", total, total - t_load);
    csv.row(std::filesystem::path(mesh).filename().string(), o.sign == SdfSignMethod::WindingNumber ? "winding" : "rays",
            o.resolution, Kokkos::DefaultHostExecutionSpace().concurrency(), b.stats.nodes, lm.mesh.faces.size(), t_load,
            t_embree + b.stats.seconds_bvh, b.stats.seconds_distance, b.stats.seconds_sign, b.stats.seconds_copy, total);
  }
  return 0;
}
