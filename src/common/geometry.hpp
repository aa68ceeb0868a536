#pragma once
// Host-side geometry vocabulary shared by the scene, assets and selections.
#include <array>

namespace splatsim {

using Vec3d = std::array<double, 3>;

struct Aabb {
  Vec3d lo{0, 0, 0};
  Vec3d hi{0, 0, 0};
  bool contains(const Aabb& other) const;
};

}  // namespace splatsim
