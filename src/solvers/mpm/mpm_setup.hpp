#pragma once
// Host preprocessing of MPM objects: sample primitive shapes, fill splat objects, and hand the
// solver plain per-object particle lists (SPEC 2.2 property allocation happens in the solver).
#include <cstdint>
#include <string>
#include <vector>

#include "assets/assets.hpp"
#include "scene/scene.hpp"

namespace splatsim {

struct MpmObjectInit {
  int scene_index = 0;                // index into Scene::objects
  std::vector<Vec3d> particles;       // positions, m
  std::vector<std::uint8_t> ghost;    // per particle: simulated, never exported (empty: none)
  double particle_volume = 0;         // V0 = V_total / N_total, m^3
  bool export_particles = true;       // particles appear as Gaussians in the output
  std::vector<std::uint32_t> gaussians;  // splat Gaussians this object drives (tracers)
  std::vector<std::uint32_t> colour_source;  // exported particles: the nearest splat Gaussian (empty: object colour)
};

// Particles for each object in `ids`, sorted into grid-cell order for locality.
std::vector<MpmObjectInit> prepare_mpm_objects(const Scene& scene, const Assets& assets, const std::vector<int>& ids);

}  // namespace splatsim
