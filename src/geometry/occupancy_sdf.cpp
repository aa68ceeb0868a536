#include "geometry/occupancy_sdf.hpp"

#include <cmath>
#include <limits>

namespace splatsim {

namespace {

constexpr double kInf = 1e20;

// 1-D squared distance transform of f (in cell units) along a line of n samples (in place).
void edt_1d(double* f, int n, std::vector<double>& d, std::vector<int>& v, std::vector<double>& z) {
  d.resize(static_cast<std::size_t>(n));
  v.resize(static_cast<std::size_t>(n));
  z.resize(static_cast<std::size_t>(n) + 1);
  int k = 0;
  v[0] = 0;
  z[0] = -kInf;
  z[1] = kInf;
  for (int q = 1; q < n; ++q) {
    if (f[q] >= kInf) continue;
    while (true) {
      const int p = v[static_cast<std::size_t>(k)];
      if (f[p] >= kInf) {  // an infinite parabola is dominated by any finite one
        v[static_cast<std::size_t>(k)] = q;
        z[static_cast<std::size_t>(k) + 1] = kInf;
        break;
      }
      const double s = ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * (q - p));
      if (s <= z[static_cast<std::size_t>(k)] && k > 0) {
        --k;
        continue;
      }
      ++k;
      v[static_cast<std::size_t>(k)] = q;
      z[static_cast<std::size_t>(k)] = s;
      z[static_cast<std::size_t>(k) + 1] = kInf;
      break;
    }
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[static_cast<std::size_t>(k) + 1] < q) ++k;
    const int p = v[static_cast<std::size_t>(k)];
    d[static_cast<std::size_t>(q)] = f[p] >= kInf ? kInf : (q - p) * double(q - p) + f[p];
  }
  for (int q = 0; q < n; ++q) f[q] = d[static_cast<std::size_t>(q)];
}

// Squared distance (cells^2) from every cell to the nearest cell where `feature` is set.
std::vector<double> edt_3d(const std::vector<std::uint8_t>& inside, bool feature, const std::array<int, 3>& n) {
  const std::size_t total = std::size_t(n[0]) * n[1] * n[2];
  std::vector<double> g(total);
  for (std::size_t c = 0; c < total; ++c) g[c] = (inside[c] != 0) == feature ? 0.0 : kInf;
  std::vector<double> line, d, z;
  std::vector<int> v;
  const std::size_t stride[3] = {std::size_t(n[1]) * n[2], std::size_t(n[2]), 1};
  for (int axis = 0; axis < 3; ++axis) {
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    line.resize(static_cast<std::size_t>(n[axis]));
    for (int i = 0; i < n[a1]; ++i)
      for (int j = 0; j < n[a2]; ++j) {
        const std::size_t base = std::size_t(i) * stride[a1] + std::size_t(j) * stride[a2];
        for (int q = 0; q < n[axis]; ++q) line[static_cast<std::size_t>(q)] = g[base + std::size_t(q) * stride[axis]];
        edt_1d(line.data(), n[axis], d, v, z);
        for (int q = 0; q < n[axis]; ++q) g[base + std::size_t(q) * stride[axis]] = line[static_cast<std::size_t>(q)];
      }
  }
  return g;
}

}  // namespace

std::vector<float> occupancy_sdf(const std::vector<std::uint8_t>& inside, const std::array<int, 3>& n, double dx) {
  const std::vector<double> to_inside = edt_3d(inside, true, n), to_outside = edt_3d(inside, false, n);
  std::vector<float> out(inside.size());
  for (std::size_t c = 0; c < inside.size(); ++c) {
    const double d2 = inside[c] ? to_outside[c] : to_inside[c];
    const double d = d2 >= kInf ? 1e6 : (std::sqrt(d2) - 0.5) * dx;
    out[c] = static_cast<float>(inside[c] ? -d : d);
  }
  return out;
}

}  // namespace splatsim
