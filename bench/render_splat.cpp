// Preview rasterizer speed (src/render/splat_rasterizer.hpp) on the build's execution space:
//  1. the captured donut (data/gs/gshairlod_donut_fused.ply, 45,624 Gaussians) at 1280x720;
//  2. a ~1,000,000-Gaussian splat at 1920x1080: the donut copied 22 times on a 5x5 grid (0.25 m
//     apart), each copy turned about z by a random angle and every Gaussian jittered by up to
//     1 mm, so copies do not coincide.
// Both framed automatically (as `splatsim render` does without [camera]). Per case: the first
// render (warm-up, allocations) and then `--reps` renders; prints the min and median frame time
// and the min of each phase (projection + keys, sort, blending). Run with OMP_NUM_THREADS=2.
// Usage: bench_render_splat [--reps 5] [--ply SRC] [--csv FILE (append)]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "bench_csv.hpp"
#include "backends/exec_space.hpp"
#include "io/ply_gaussians.hpp"
#include "render/camera.hpp"
#include "render/splat_rasterizer.hpp"

using namespace splatsim;

namespace {
GaussianCloud replicate(const GaussianCloud& src, int copies) {
  GaussianCloud out;
  out.sh_degree = src.sh_degree;
  out.has_normals = src.has_normals;
  out.resize(src.count * copies);
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI), jitter(-1e-3, 1e-3);
  const int k = src.rest_per_gaussian();
  for (int c = 0; c < copies; ++c) {
    const double a = angle(rng), ca = std::cos(a), sa = std::sin(a);
    const double ox = 0.25 * (c % 5), oy = 0.25 * (c / 5);
    const float qw = static_cast<float>(std::cos(a / 2)), qz = static_cast<float>(std::sin(a / 2));
    for (std::size_t g = 0; g < src.count; ++g) {
      const std::size_t d = c * src.count + g;
      const double x = src.xyz[3 * g], y = src.xyz[3 * g + 1];
      out.xyz[3 * d] = static_cast<float>(ox + ca * x - sa * y + jitter(rng));
      out.xyz[3 * d + 1] = static_cast<float>(oy + sa * x + ca * y + jitter(rng));
      out.xyz[3 * d + 2] = static_cast<float>(src.xyz[3 * g + 2] + jitter(rng));
      for (int i = 0; i < 3; ++i) {
        out.normal[3 * d + i] = 0;
        out.f_dc[3 * d + i] = src.f_dc[3 * g + i];
        out.scale[3 * d + i] = src.scale[3 * g + i];
      }
      // Turning the body about z: q' = q_z(a) q (its SH of degree > 0 are left unrotated).
      const float w = src.rot[4 * g], qx = src.rot[4 * g + 1], qy = src.rot[4 * g + 2], z = src.rot[4 * g + 3];
      out.rot[4 * d] = qw * w - qz * z;
      out.rot[4 * d + 1] = qw * qx - qz * qy;
      out.rot[4 * d + 2] = qw * qy + qz * qx;
      out.rot[4 * d + 3] = qw * z + qz * w;
      out.opacity[d] = src.opacity[g];
      for (int i = 0; i < k; ++i) out.f_rest[d * k + i] = src.f_rest[g * k + i];
    }
  }
  return out;
}

void bench_case(bench::CsvRows& csv, const char* name, const GaussianCloud& cloud, int w, int h, int reps, double target_s) {
  CameraSpec base;
  base.width = w;
  base.height = h;
  const CameraSpec cam = frame_on_bounds(base, {&cloud});
  SplatRasterizer r;
  const auto u0 = std::chrono::steady_clock::now();
  r.upload({&cloud});
  const double upload_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - u0).count();
  const render::PinholeCamera pc = make_pinhole(cam);
  std::vector<double> total;
  double pmin = 1e30, smin = 1e30, bmin = 1e30;
  for (int i = 0; i <= reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const RenderedImage im = r.render(pc);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (i == 0) {
      std::printf("%s: %zu Gaussians, %dx%d, %zu visible, %zu tile pairs; upload %.3f s, first render %.3f s\n", name,
                  r.stats().gaussians, w, h, r.stats().visible, r.stats().pairs, upload_s, s);
      continue;
    }
    total.push_back(s);
    pmin = std::min(pmin, r.stats().project_s);
    smin = std::min(smin, r.stats().sort_s);
    bmin = std::min(bmin, r.stats().blend_s);
  }
  std::sort(total.begin(), total.end());
  std::printf("%s: frame min %.3f s, median %.3f s over %d renders (target < %.1f s: %s); phases (min): project+keys %.3f s, "
              "sort %.3f s, blend %.3f s\n",
              name, total.front(), total[total.size() / 2], reps, target_s, total[total.size() / 2] < target_s ? "met" : "NOT met",
              pmin, smin, bmin);
  csv.row(name, bench::threads(), w, h, r.stats().gaussians, r.stats().visible, r.stats().pairs, reps, total.front(),
          total[total.size() / 2], pmin, smin, bmin, target_s);
}
}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  int reps = 5;
  std::string src = std::string(SPLATSIM_BENCH_SHARED_DIR) + "/data/gs/gshairlod_donut_fused.ply", csv_path;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv_path = argv[++i];
    else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::max(1, std::stoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--ply") && i + 1 < argc) src = argv[++i];
  }
  std::printf("backend %s, %d threads\n", exec_space_name(), ExecSpace().concurrency());
  const GaussianCloud donut = read_gaussian_ply(src);
  bench::CsvRows csv(csv_path, "case,threads,width,height,gaussians,visible,tile_pairs,renders,frame_min_s,frame_median_s,"
                               "project_keys_s,sort_s,blend_s,target_s");
  bench_case(csv, "donut", donut, 1280, 720, reps, 0.5);
  const GaussianCloud big = replicate(donut, 22);
  bench_case(csv, "1M", big, 1920, 1080, reps, 5.0);
  return 0;
}
