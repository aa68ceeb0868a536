#include "splat/selection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace splatsim {

namespace {
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// A primitive with its rotation precomputed (the flattened form of a Selection).
struct Prim {
  Selection::Kind kind;
  Vec3d c;
  Vec3d half;                  // Box / OrientedBox half sizes
  std::array<double, 9> R{};   // OrientedBox, row-major
  double r2 = 0, half_h = 0;   // Sphere / Cylinder
  int axis = 2;
  Aabb box;                    // bounds, for a quick reject

  bool contains(const Vec3d& p) const {
    for (int a = 0; a < 3; ++a)
      if (!(p[a] >= box.lo[a] && p[a] <= box.hi[a])) return false;
    const double d[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
    switch (kind) {
      case Selection::Kind::Box:
        return true;  // the bounds test above is the box test
      case Selection::Kind::OrientedBox:
        for (int a = 0; a < 3; ++a) {
          const double l = R[0 + a] * d[0] + R[3 + a] * d[1] + R[6 + a] * d[2];  // (R^T d)_a
          if (!(std::fabs(l) <= half[a])) return false;
        }
        return true;
      case Selection::Kind::Sphere:
        return d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= r2;
      case Selection::Kind::Cylinder: {
        const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
        return std::fabs(d[axis]) <= half_h && d[a1] * d[a1] + d[a2] * d[a2] <= r2;
      }
      default:
        return false;
    }
  }
};

Prim make_prim(const Selection& s) {
  Prim p;
  p.kind = s.kind;
  p.c = s.center;
  p.axis = s.axis;
  if (s.kind == Selection::Kind::Cylinder && (s.axis < 0 || s.axis > 2))
    throw std::invalid_argument("Selection: cylinder axis must be 0, 1 or 2");
  for (int a = 0; a < 3; ++a) p.half[a] = 0.5 * s.size[a];
  if (s.kind == Selection::Kind::OrientedBox) p.R = euler_xyz_deg_to_matrix(s.rotation_deg);
  p.r2 = s.radius * s.radius;
  p.half_h = 0.5 * s.height;
  p.box = s.bounds();
  return p;
}

void flatten(const Selection& s, std::vector<Prim>& out) {
  if (s.kind == Selection::Kind::Union) {
    for (const Selection& p : s.parts) flatten(p, out);
    return;
  }
  out.push_back(make_prim(s));
}
}  // namespace

std::array<double, 9> euler_xyz_deg_to_matrix(const Vec3d& deg) {
  const double cx = std::cos(deg[0] * kDegToRad), sx = std::sin(deg[0] * kDegToRad);
  const double cy = std::cos(deg[1] * kDegToRad), sy = std::sin(deg[1] * kDegToRad);
  const double cz = std::cos(deg[2] * kDegToRad), sz = std::sin(deg[2] * kDegToRad);
  // Rz * Ry * Rx
  return {cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx,
          sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx,
          -sy,     cy * sx,                cy * cx};
}

Selection Selection::box(const Vec3d& center, const Vec3d& size) {
  Selection s;
  s.kind = Kind::Box;
  s.center = center;
  s.size = size;
  return s;
}
Selection Selection::oriented_box(const Vec3d& center, const Vec3d& size, const Vec3d& rotation_deg) {
  Selection s;
  s.kind = Kind::OrientedBox;
  s.center = center;
  s.size = size;
  s.rotation_deg = rotation_deg;
  return s;
}
Selection Selection::sphere(const Vec3d& center, double radius) {
  Selection s;
  s.kind = Kind::Sphere;
  s.center = center;
  s.radius = radius;
  return s;
}
Selection Selection::cylinder(const Vec3d& center, double radius, double height, int axis) {
  Selection s;
  s.kind = Kind::Cylinder;
  s.center = center;
  s.radius = radius;
  s.height = height;
  s.axis = axis;
  return s;
}
Selection Selection::union_of(std::vector<Selection> parts) {
  Selection s;
  s.kind = Kind::Union;
  s.parts = std::move(parts);
  return s;
}

bool Selection::contains(const Vec3d& p) const {
  if (kind == Kind::Union) {
    for (const Selection& s : parts)
      if (s.contains(p)) return true;
    return false;
  }
  return make_prim(*this).contains(p);
}

Aabb Selection::bounds() const {
  Aabb b;
  const double inf = std::numeric_limits<double>::infinity();
  switch (kind) {
    case Kind::Box:
      for (int a = 0; a < 3; ++a) {
        b.lo[a] = center[a] - 0.5 * size[a];
        b.hi[a] = center[a] + 0.5 * size[a];
      }
      return b;
    case Kind::OrientedBox: {
      const auto R = euler_xyz_deg_to_matrix(rotation_deg);
      for (int a = 0; a < 3; ++a) {
        const double e = 0.5 * (std::fabs(R[3 * a + 0]) * size[0] + std::fabs(R[3 * a + 1]) * size[1] +
                                std::fabs(R[3 * a + 2]) * size[2]);
        b.lo[a] = center[a] - e;
        b.hi[a] = center[a] + e;
      }
      return b;
    }
    case Kind::Sphere:
      for (int a = 0; a < 3; ++a) {
        b.lo[a] = center[a] - radius;
        b.hi[a] = center[a] + radius;
      }
      return b;
    case Kind::Cylinder:
      for (int a = 0; a < 3; ++a) {
        const double e = a == axis ? 0.5 * height : radius;
        b.lo[a] = center[a] - e;
        b.hi[a] = center[a] + e;
      }
      return b;
    case Kind::Union:
      b.lo = {inf, inf, inf};
      b.hi = {-inf, -inf, -inf};
      for (const Selection& s : parts) {
        const Aabb c = s.bounds();
        for (int a = 0; a < 3; ++a) {
          b.lo[a] = std::min(b.lo[a], c.lo[a]);
          b.hi[a] = std::max(b.hi[a], c.hi[a]);
        }
      }
      return b;
  }
  return b;
}

std::vector<std::uint32_t> select_gaussians(const GaussianCloud& cloud, const Selection& selection) {
  if (cloud.count > std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("select_gaussians: more than 2^32 Gaussians");
  if (cloud.xyz.size() < cloud.count * 3) throw std::invalid_argument("select_gaussians: xyz has fewer than 3 * count values");
  std::vector<Prim> prims;
  flatten(selection, prims);
  std::vector<std::uint32_t> out;
  if (prims.empty()) return out;
  const float* xyz = cloud.xyz.data();
  for (std::size_t i = 0; i < cloud.count; ++i) {
    const Vec3d p{xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]};
    for (const Prim& q : prims)
      if (q.contains(p)) {  // NaN fails every comparison in the bounds test
        out.push_back(static_cast<std::uint32_t>(i));
        break;
      }
  }
  return out;
}

}  // namespace splatsim
