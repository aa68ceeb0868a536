#pragma once
// Assets a scene refers to, loaded and checked before the Plan and the World: the splat file
// and which of its Gaussians each object takes. Bad or missing files are InputErrors (exit 2).
#include <cstdint>
#include <memory>
#include <vector>

#include "io/gaussian_cloud.hpp"
#include "scene/scene.hpp"

namespace splatsim {

struct Assets {
  std::shared_ptr<const GaussianCloud> splat;                 // null when the scene has none
  std::vector<std::vector<std::uint32_t>> object_gaussians;   // per scene object: splat indices it took
  std::vector<std::uint8_t> moving;                           // per splat Gaussian: 1 if an object took it
  std::size_t static_count() const;                           // Gaussians no object took
};

Assets load_assets(const Scene& scene);

}  // namespace splatsim
