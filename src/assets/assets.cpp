#include "assets/assets.hpp"

namespace splatsim {

std::size_t Assets::static_count() const {
  std::size_t n = 0;
  for (std::uint8_t m : moving) n += m ? 0 : 1;
  return n;
}

Assets load_assets(const Scene& scene) {
  Assets a;
  a.object_gaussians.resize(scene.objects.size());
  return a;
}

}  // namespace splatsim
