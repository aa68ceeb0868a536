#pragma once
// Poisson-disk sampling (Bridson 2007) of a region given by an inside predicate.
// Deterministic for a given seed; every connected part of the region is reached because
// uncovered inside cells of the background grid are re-seeded after each front dies out.
#include <cstdint>
#include <functional>
#include <vector>

#include "scene/scene.hpp"

namespace splatsim {

std::vector<Vec3d> poisson_disk_sample(const Aabb& box, double min_distance, std::uint64_t seed,
                                       const std::function<bool(const Vec3d&)>& inside, int attempts = 30);

}  // namespace splatsim
