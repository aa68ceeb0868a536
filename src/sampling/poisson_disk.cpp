#include "sampling/poisson_disk.hpp"

#include <cmath>
#include <random>

namespace splatsim {

namespace {
struct BackgroundGrid {
  Vec3d lo;
  double cell;
  long n[3];
  std::vector<int> slot;  // sample index per cell, -1 if empty (cell <= r/sqrt(3): one sample max)

  bool index(const Vec3d& p, long c[3]) const {
    for (int a = 0; a < 3; ++a) {
      c[a] = static_cast<long>(std::floor((p[a] - lo[a]) / cell));
      if (c[a] < 0 || c[a] >= n[a]) return false;
    }
    return true;
  }
  long flat(const long c[3]) const { return (c[0] * n[1] + c[1]) * n[2] + c[2]; }
};
}  // namespace

std::vector<Vec3d> poisson_disk_sample(const Aabb& box, double r, std::uint64_t seed,
                                       const std::function<bool(const Vec3d&)>& inside, int attempts) {
  BackgroundGrid g;
  g.lo = box.lo;
  g.cell = r / std::sqrt(3.0);
  for (int a = 0; a < 3; ++a) g.n[a] = std::max(1L, static_cast<long>(std::ceil((box.hi[a] - box.lo[a]) / g.cell)));
  g.slot.assign(static_cast<size_t>(g.n[0] * g.n[1] * g.n[2]), -1);

  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<Vec3d> samples;
  std::vector<int> active;
  const double r2 = r * r;

  auto fits = [&](const Vec3d& p) {
    long c[3];
    if (!g.index(p, c) || !inside(p)) return false;
    for (long i = std::max(0L, c[0] - 2); i <= std::min(g.n[0] - 1, c[0] + 2); ++i)
      for (long j = std::max(0L, c[1] - 2); j <= std::min(g.n[1] - 1, c[1] + 2); ++j)
        for (long k = std::max(0L, c[2] - 2); k <= std::min(g.n[2] - 1, c[2] + 2); ++k) {
          const long cc[3] = {i, j, k};
          const int s = g.slot[static_cast<size_t>(g.flat(cc))];
          if (s < 0) continue;
          const Vec3d& q = samples[static_cast<size_t>(s)];
          const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
          if (dx * dx + dy * dy + dz * dz < r2) return false;
        }
    return true;
  };
  auto add = [&](const Vec3d& p) {
    long c[3];
    g.index(p, c);
    g.slot[static_cast<size_t>(g.flat(c))] = static_cast<int>(samples.size());
    active.push_back(static_cast<int>(samples.size()));
    samples.push_back(p);
  };
  auto grow = [&]() {
    while (!active.empty()) {
      const size_t pick = static_cast<size_t>(uni(rng) * active.size()) % active.size();
      const Vec3d base = samples[static_cast<size_t>(active[pick])];
      bool placed = false;
      for (int t = 0; t < attempts; ++t) {
        // Uniform in the spherical shell [r, 2r] around the base sample.
        const double z = 2 * uni(rng) - 1, phi = 2 * M_PI * uni(rng);
        const double rho = r * std::cbrt(1 + 7 * uni(rng));
        const double s = std::sqrt(1 - z * z);
        const Vec3d p{base[0] + rho * s * std::cos(phi), base[1] + rho * s * std::sin(phi), base[2] + rho * z};
        if (fits(p)) {
          add(p);
          placed = true;
          break;
        }
      }
      if (!placed) {
        active[pick] = active.back();
        active.pop_back();
      }
    }
  };
  // Seed every empty background cell whose jittered point fits: the first seed starts the
  // front; later seeds only fire for parts of the region the front could not reach.
  for (long i = 0; i < g.n[0]; ++i)
    for (long j = 0; j < g.n[1]; ++j)
      for (long k = 0; k < g.n[2]; ++k) {
        const long c[3] = {i, j, k};
        if (g.slot[static_cast<size_t>(g.flat(c))] >= 0) continue;
        const Vec3d p{g.lo[0] + (i + uni(rng)) * g.cell, g.lo[1] + (j + uni(rng)) * g.cell,
                      g.lo[2] + (k + uni(rng)) * g.cell};
        if (fits(p)) {
          add(p);
          grow();
        }
      }
  return samples;
}

}  // namespace splatsim
