// Splats to particles at scale: a ~1,000,000-Gaussian object made by tiling a captured donut
// (data/gs/gshairlod_donut_fused.ply, 45,624 Gaussians) 22 times, written to a temporary .ply,
// then timed stage by stage: read, select, fill (opacity field, inside cells + cavities,
// Poisson-disk sampling), with the peak memory of that pipeline against file size + particles.
// Usage: bench_splat_fill [--copies 22] [--dx 0.007] [--ply SRC] [--tmp PATH] [--ghost SPACING]
//                         [--threshold 0.3] [--floor 0.5] [--max-radius 4]   (FillOptions)
//                         [--csv FILE]  (append one row per stage)
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bench_csv.hpp"
#include "backends/exec_space.hpp"
#include "io/ply_gaussians.hpp"
#include "splat/fill.hpp"
#include "splat/selection.hpp"

using namespace splatsim;

namespace {
double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double maxrss_mib() {  // whole process, since start
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // KiB on Linux
}

// Peak resident set since the last reset_peak() (Linux VmHWM); -1 if unavailable.
double peak_mib() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}
bool reset_peak() {
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
  return bool(f);
}
double rss_mib() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}

GaussianCloud tile(const GaussianCloud& src, int copies, double gap) {
  float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  for (std::size_t i = 0; i < src.count; ++i)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], src.xyz[3 * i + a]);
      hi[a] = std::max(hi[a], src.xyz[3 * i + a]);
    }
  // A compact nx x ny x nz block of slots (4 x 3 x 2 for 22).
  int nx = 1, ny = 1, nz = 1;
  while (nx * ny * nz < copies) {
    if (nx <= ny && nx <= 2 * nz) ++nx;
    else if (ny <= 2 * nz) ++ny;
    else ++nz;
  }
  GaussianCloud out;
  out.sh_degree = src.sh_degree;
  out.has_normals = src.has_normals;
  out.extras = src.extras;
  for (auto& e : out.extras) e.values.clear();
  out.resize(src.count * std::size_t(copies));
  const int rest = src.rest_per_gaussian();
  for (int c = 0; c < copies; ++c) {
    const int ix = c % nx, iy = (c / nx) % ny, iz = c / (nx * ny);
    const float off[3] = {float(ix * (hi[0] - lo[0] + gap)), float(iy * (hi[1] - lo[1] + gap)),
                          float(iz * (hi[2] - lo[2] + gap))};
    const std::size_t base = std::size_t(c) * src.count;
    for (std::size_t i = 0; i < src.count; ++i) {
      const std::size_t o = base + i;
      for (int a = 0; a < 3; ++a) {
        out.xyz[3 * o + a] = src.xyz[3 * i + a] + off[a];
        out.normal[3 * o + a] = src.normal[3 * i + a];
        out.f_dc[3 * o + a] = src.f_dc[3 * i + a];
        out.scale[3 * o + a] = src.scale[3 * i + a];
      }
      for (int a = 0; a < 4; ++a) out.rot[4 * o + a] = src.rot[4 * i + a];
      out.opacity[o] = src.opacity[i];
      for (int k = 0; k < rest; ++k) out.f_rest[o * rest + k] = src.f_rest[i * rest + k];
      for (std::size_t e = 0; e < out.extras.size(); ++e) out.extras[e].values[o] = src.extras[e].values[i];
    }
  }
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  int copies = 22;
  double dx = 0.007;  // ~1e6 particles for 22 donuts
  double ghost = 0;
  FillOptions defaults;
  double threshold = defaults.threshold, floor_cells = defaults.sigma_floor_cells, max_radius = defaults.max_radius_cells;
  std::string src = std::string(SPLATSIM_BENCH_SHARED_DIR) + "/data/gs/gshairlod_donut_fused.ply";
  std::string tmp = (std::filesystem::temp_directory_path() / ("splatsim_bench_fill_" + std::to_string(getpid()) + ".ply")).string();
  std::string csv_path;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv_path = argv[++i];
    else if (!std::strcmp(argv[i], "--copies") && i + 1 < argc) copies = std::stoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--dx") && i + 1 < argc) dx = std::stod(argv[++i]);
    else if (!std::strcmp(argv[i], "--ply") && i + 1 < argc) src = argv[++i];
    else if (!std::strcmp(argv[i], "--tmp") && i + 1 < argc) tmp = argv[++i];
    else if (!std::strcmp(argv[i], "--ghost") && i + 1 < argc) ghost = std::stod(argv[++i]);
    else if (!std::strcmp(argv[i], "--threshold") && i + 1 < argc) threshold = std::stod(argv[++i]);
    else if (!std::strcmp(argv[i], "--floor") && i + 1 < argc) floor_cells = std::stod(argv[++i]);
    else if (!std::strcmp(argv[i], "--max-radius") && i + 1 < argc) max_radius = std::stod(argv[++i]);
  }
  std::printf("backend %s, %s, concurrency %d\n", exec_space_name(), sizeof(Real) == 8 ? "double" : "float",
              ExecSpace().concurrency());

  // Build the tiled object and write it (not timed as part of the pipeline).
  {
    const GaussianCloud one = read_gaussian_ply(src);
    const GaussianCloud big = tile(one, copies, 0.01);
    write_gaussian_ply(tmp, big);
    std::printf("tiled %d x %zu = %zu Gaussians (SH degree %d) -> %s\n", copies, one.count, big.count, big.sh_degree,
                tmp.c_str());
  }
  const double file_mib = double(std::filesystem::file_size(tmp)) / (1024.0 * 1024.0);
  const double base_rss = rss_mib();
  const bool peak_ok = reset_peak();

  const double t0 = now_s();
  GaussianCloud cloud = read_gaussian_ply(tmp);
  const double t_read = now_s() - t0;
  const double t1 = now_s();
  Aabb all;
  all.lo = {1e30, 1e30, 1e30};
  all.hi = {-1e30, -1e30, -1e30};
  for (std::size_t i = 0; i < cloud.count; ++i)
    for (int a = 0; a < 3; ++a) {
      all.lo[a] = std::min(all.lo[a], double(cloud.xyz[3 * i + a]));
      all.hi[a] = std::max(all.hi[a], double(cloud.xyz[3 * i + a]));
    }
  const Selection sel = Selection::box({0.5 * (all.lo[0] + all.hi[0]), 0.5 * (all.lo[1] + all.hi[1]), 0.5 * (all.lo[2] + all.hi[2])},
                                       {all.hi[0] - all.lo[0] + 0.01, all.hi[1] - all.lo[1] + 0.01, all.hi[2] - all.lo[2] + 0.01});
  const std::vector<std::uint32_t> idx = select_gaussians(cloud, sel);
  const double t_select = now_s() - t1;

  FillOptions o;
  o.cell_size = dx;
  o.ghost_spacing = ghost;
  o.threshold = threshold;
  o.sigma_floor_cells = floor_cells;
  o.max_radius_cells = max_radius;
  const FillResult f = fill_gaussians(cloud, idx, o);
  const double pipeline_peak = peak_ok ? peak_mib() : -1;
  std::filesystem::remove(tmp);

  const double state_mib = double(f.positions.size()) * (sizeof(Vec3d) + 1) / (1024.0 * 1024.0);
  const double mpm_state_mib = double(f.positions.size()) * (28 * sizeof(double) + sizeof(int)) / (1024.0 * 1024.0);
  std::printf("\nobject: %zu Gaussians selected, dx = %.4g m, threshold %.3g, sigma floor %.3g dx, max radius %.3g cells, grid %d x %d x %d = %.3g cells\n", idx.size(), dx, o.threshold,
              o.sigma_floor_cells, o.max_radius_cells, f.grid_dims[0], f.grid_dims[1], f.grid_dims[2],
              double(f.grid_dims[0]) * f.grid_dims[1] * f.grid_dims[2]);
  std::printf("inside cells %zu (threshold %zu + cavity %zu, %d sweep rounds), V = %.5g m^3, V0 = %.4g m^3\n",
              f.inside_cells, f.threshold_cells, f.cavity_cells, f.cavity_rounds, f.volume, f.particle_volume);
  std::printf("sampler: %.3g background cells (edge %.3g m), %.3g culled\n", double(f.sampler_cells),
              f.spacing / std::sqrt(3.0), double(f.sampler_culled));
  std::printf("particles %zu real + %zu ghost = %.2f per inside cell; clamped %zu, non-finite %zu; field cell updates %.3g\n",
              f.real_count, f.ghost_count, double(f.real_count) / std::max<double>(1, f.inside_cells), f.clamped,
              f.non_finite, double(f.field_cell_updates));
  std::printf("\n%-28s %10s %10s\n", "stage", "seconds", "target");
  std::printf("%-28s %10.3f %10s\n", "read .ply", t_read, "< 2");
  std::printf("%-28s %10.3f %10s\n", "select (box)", t_select, "");
  std::printf("%-28s %10.3f %10s\n", "fill: bounds + upload", f.timings.bounds + f.timings.upload, "");
  std::printf("%-28s %10.3f %10s\n", "fill: opacity field", f.timings.field, "");
  std::printf("%-28s %10.3f %10s\n", "fill: inside + cavities", f.timings.inside, "");
  std::printf("%-28s %10.3f %10s\n", "fill: Poisson-disk sampling", f.timings.sampling, "");
  std::printf("%-28s %10.3f %10s\n", "  setup + culling", f.sampler_seconds[0], "");
  std::printf("%-28s %10.3f %10s\n", "  27 dart phases", f.sampler_seconds[1], "");
  std::printf("%-28s %10.3f %10s\n", "  compaction", f.sampler_seconds[2], "");
  if (ghost > 0) std::printf("%-28s %10.3f %10s\n", "fill: ghosts", f.timings.ghosts, "");
  std::printf("%-28s %10.3f %10s\n", "fill: download", f.timings.download, "");
  std::printf("%-28s %10.3f %10s\n", "fill total", f.timings.total, "< 20");
  std::printf("\n%-44s %10s\n", "memory", "MiB");
  std::printf("%-44s %10.1f\n", "file size", file_mib);
  std::printf("%-44s %10.1f\n", "particle state (positions + ghost flag)", state_mib);
  std::printf("%-44s %10.1f\n", "  (an MPM state for them would be)", mpm_state_mib);
  std::printf("%-44s %10.1f\n", "RSS before the pipeline (Kokkos, libs)", base_rss);
  std::printf("%-44s %10.1f\n", "peak RSS of read + select + fill (VmHWM)", pipeline_peak);
  std::printf("%-44s %10.1f\n", "peak RSS whole process (ru_maxrss)", maxrss_mib());
  std::printf("%-44s %10.1f\n", "target: 3 x file + particle state", 3 * file_mib + state_mib);
  const double used = pipeline_peak > 0 ? pipeline_peak : maxrss_mib();
  std::printf("peak / (file + particle state) = %.2f\n", used / (file_mib + state_mib));
  bench::CsvRows csv(csv_path, "stage,seconds,target_s,gaussians,particles,threads,peak_rss_mib");
  const std::size_t particles = f.real_count + f.ghost_count;
  const std::pair<const char*, double> stages[] = {
      {"read .ply", t_read}, {"select (box)", t_select}, {"fill: bounds + upload", f.timings.bounds + f.timings.upload},
      {"fill: opacity field", f.timings.field}, {"fill: inside + cavities", f.timings.inside},
      {"fill: Poisson-disk sampling", f.timings.sampling}, {"fill: ghosts", f.timings.ghosts},
      {"fill: download", f.timings.download}, {"fill total", f.timings.total}};
  for (const auto& [stage, sec] : stages)
    csv.row(std::string("\"") + stage + "\"", sec, !std::strcmp(stage, "read .ply") ? 2.0 : !std::strcmp(stage, "fill total") ? 20.0 : 0.0,
            idx.size(), particles, bench::threads(), used);
  return 0;
}
