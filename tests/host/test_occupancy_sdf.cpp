// The distance transform of a voxel occupancy: exact for a half-space (|d| to round-off), within
// a cell of the true distance for a voxelised sphere, and the brute-force distance between cell
// centres on a random occupancy.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "geometry/occupancy_sdf.hpp"

using namespace splatsim;

namespace {
std::size_t idx(const std::array<int, 3>& n, int i, int j, int k) { return (std::size_t(i) * n[1] + j) * n[2] + k; }
}  // namespace

TEST(OccupancySdf, HalfSpaceIsExact) {
  const std::array<int, 3> n{7, 5, 12};
  std::vector<std::uint8_t> inside(std::size_t(n[0]) * n[1] * n[2], 0);
  for (int i = 0; i < n[0]; ++i)
    for (int j = 0; j < n[1]; ++j)
      for (int k = 0; k < 5; ++k) inside[idx(n, i, j, k)] = 1;  // cells k < 5: surface at k = 5 (cell units)
  const double dx = 0.01;
  const std::vector<float> d = occupancy_sdf(inside, n, dx);
  for (int k = 0; k < n[2]; ++k) EXPECT_NEAR(d[idx(n, 3, 2, k)], (k + 0.5 - 5) * dx, 1e-7) << k;
}

TEST(OccupancySdf, VoxelSphereWithinACell) {
  const std::array<int, 3> n{30, 30, 30};
  const double dx = 0.1, r = 1.0, c = 1.5;
  std::vector<std::uint8_t> inside(std::size_t(n[0]) * n[1] * n[2], 0);
  auto x = [&](int i) { return (i + 0.5) * dx - c; };
  for (int i = 0; i < n[0]; ++i)
    for (int j = 0; j < n[1]; ++j)
      for (int k = 0; k < n[2]; ++k) inside[idx(n, i, j, k)] = std::hypot(x(i), x(j), x(k)) < r;
  const std::vector<float> d = occupancy_sdf(inside, n, dx);
  double worst = 0;
  for (int i = 0; i < n[0]; ++i)
    for (int j = 0; j < n[1]; ++j)
      for (int k = 0; k < n[2]; ++k)
        worst = std::max(worst, std::abs(d[idx(n, i, j, k)] - (std::hypot(x(i), x(j), x(k)) - r)));
  EXPECT_LT(worst, 0.9 * dx);
  EXPECT_LT(d[idx(n, 15, 15, 15)], -0.85);  // next to the centre, about r - 0.09 deep
}

TEST(OccupancySdf, MatchesBruteForceOnRandomOccupancy) {
  const std::array<int, 3> n{9, 11, 8};
  std::mt19937 rng(5);
  std::vector<std::uint8_t> inside(std::size_t(n[0]) * n[1] * n[2]);
  for (auto& v : inside) v = (rng() % 3) == 0;
  const std::vector<float> d = occupancy_sdf(inside, n, 1.0);
  double worst = 0;
  for (int i = 0; i < n[0]; ++i)
    for (int j = 0; j < n[1]; ++j)
      for (int k = 0; k < n[2]; ++k) {
        const bool in = inside[idx(n, i, j, k)];
        double best = 1e9;
        for (int a = 0; a < n[0]; ++a)
          for (int b = 0; b < n[1]; ++b)
            for (int c = 0; c < n[2]; ++c)
              if (bool(inside[idx(n, a, b, c)]) != in) best = std::min(best, std::hypot(a - i, b - j, c - k));
        const double want = in ? -(best - 0.5) : best - 0.5;
        worst = std::max(worst, std::abs(d[idx(n, i, j, k)] - want));
      }
  EXPECT_LT(worst, 1e-6);
}
