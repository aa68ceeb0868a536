#pragma once
// Which Gaussians of a captured scene make up an object: a region of space (host side).
//
//   Selection s = Selection::union_of({Selection::box({0, 0, .5}, {1, 1, 1}),
//                                      Selection::sphere({0, 0, 1.2}, 0.3)});
//   std::vector<std::uint32_t> idx = select_gaussians(cloud, s);  // centres inside s
//
// Regions (all boundaries inclusive; units m):
//   Box          center, size (full edge lengths), axis-aligned
//   OrientedBox  center, size, rotation_deg = (rx, ry, rz): Euler angles in DEGREES about the
//                world x, y, z axes applied in that order (extrinsic x-y-z), i.e. the box's
//                local frame is R = Rz(rz) * Ry(ry) * Rx(rx) and a point p is inside when
//                |(R^T (p - center))_a| <= size_a / 2 for every axis a.
//   Sphere       center, radius
//   Cylinder     center, radius, height (full length along `axis`), axis 0 = x, 1 = y, 2 = z
//   Union        parts (any of the above, nested unions allowed); an empty union selects nothing
//                and has an empty bounds() (lo = +inf, hi = -inf).
// A point with a non-finite coordinate is never inside.
#include <array>
#include <cstdint>
#include <vector>

#include "common/geometry.hpp"
#include "io/gaussian_cloud.hpp"

namespace splatsim {

struct Selection {
  enum class Kind { Box, OrientedBox, Sphere, Cylinder, Union };
  Kind kind = Kind::Box;
  Vec3d center{0, 0, 0};
  Vec3d size{0, 0, 0};          // Box, OrientedBox: full edge lengths
  Vec3d rotation_deg{0, 0, 0};  // OrientedBox: extrinsic x-y-z Euler angles, degrees
  double radius = 0;            // Sphere, Cylinder
  double height = 0;            // Cylinder: full length along `axis`
  int axis = 2;                 // Cylinder: 0 = x, 1 = y, 2 = z
  std::vector<Selection> parts; // Union

  static Selection box(const Vec3d& center, const Vec3d& size);
  static Selection oriented_box(const Vec3d& center, const Vec3d& size, const Vec3d& rotation_deg);
  static Selection sphere(const Vec3d& center, double radius);
  static Selection cylinder(const Vec3d& center, double radius, double height, int axis);
  static Selection union_of(std::vector<Selection> parts);

  bool contains(const Vec3d& p) const;
  Aabb bounds() const;  // tight for Box/Sphere/Cylinder; the box of the 8 corners for OrientedBox
};

// Rotation matrix (row-major) of the extrinsic x-y-z Euler angles in degrees: Rz * Ry * Rx.
std::array<double, 9> euler_xyz_deg_to_matrix(const Vec3d& rotation_deg);

// Indices (ascending) of the Gaussians whose centres lie inside the selection.  Gaussians with
// non-finite centres are never selected.  Serial and linear in cloud.count: ~40 ms for 1M
// Gaussians against a 3-part union (tests/host/test_fill.cpp); rotations are precomputed once.
std::vector<std::uint32_t> select_gaussians(const GaussianCloud& cloud, const Selection& selection);

}  // namespace splatsim
