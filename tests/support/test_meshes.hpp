#pragma once
// Test meshes made in code: an icosphere (subdivided icosahedron, vertices on the sphere,
// outward winding) and a 12-triangle box.
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "assets/mesh.hpp"

namespace splatsim::test {

inline TriMesh icosphere(int subdiv, double r, const Vec3d& c = {0, 0, 0}) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<std::array<double, 3>> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                          {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<std::uint32_t, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  auto norm = [](std::array<double, 3> p) {
    const double l = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    return std::array<double, 3>{p[0] / l, p[1] / l, p[2] / l};
  };
  for (auto& p : v) p = norm(p);
  for (int s = 0; s < subdiv; ++s) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(norm({0.5 * (v[a][0] + v[b][0]), 0.5 * (v[a][1] + v[b][1]), 0.5 * (v[a][2] + v[b][2])}));
      const auto id = std::uint32_t(v.size() - 1);
      mid[key] = id;
      return id;
    };
    std::vector<std::array<std::uint32_t, 3>> nf;
    for (const auto& tr : f) {
      const auto a = midpoint(tr[0], tr[1]), b = midpoint(tr[1], tr[2]), cc = midpoint(tr[2], tr[0]);
      nf.push_back({tr[0], a, cc});
      nf.push_back({tr[1], b, a});
      nf.push_back({tr[2], cc, b});
      nf.push_back({a, b, cc});
    }
    f.swap(nf);
  }
  TriMesh m;
  for (auto& p : v) m.vertices.push_back({c[0] + r * p[0], c[1] + r * p[1], c[2] + r * p[2]});
  m.faces = f;
  return m;
}

inline TriMesh box_mesh(const Vec3d& h, const Vec3d& c = {0, 0, 0}) {
  TriMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back({c[0] + ((i & 1) ? h[0] : -h[0]), c[1] + ((i & 2) ? h[1] : -h[1]), c[2] + ((i & 4) ? h[2] : -h[2])});
  // quads (outward, counter-clockwise seen from outside), split in two
  const std::uint32_t q[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (auto& s : q) {
    m.faces.push_back({s[0], s[1], s[2]});
    m.faces.push_back({s[0], s[2], s[3]});
  }
  return m;
}

}  // namespace splatsim::test
