#include "assets/assets.hpp"

#include <cmath>
#include <sstream>

#include "io/ply_gaussians.hpp"
#include "splat/selection.hpp"

namespace splatsim {

std::size_t Assets::static_count() const {
  std::size_t n = 0;
  for (std::uint8_t m : moving) n += m ? 0 : 1;
  return n;
}

Assets load_assets(const Scene& scene) {
  Assets a;
  a.object_gaussians.resize(scene.objects.size());
  if (scene.splat.file.empty()) return a;
  try {
    a.splat = std::make_shared<const GaussianCloud>(read_gaussian_ply(scene.splat.file));
  } catch (const InputError& e) {
    throw SceneError(scene.splat.loc, "splat.file", e.what());
  }
  const GaussianCloud& cloud = *a.splat;
  a.moving.assign(cloud.count, 0);
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const ObjectSpec& o = scene.objects[i];
    if (!o.from_splat) continue;
    const std::string key = "object[" + std::to_string(i) + "].select";
    // A Gaussian inside several selections belongs to the first object that selects it.
    std::vector<std::uint32_t> mine;
    for (std::uint32_t g : select_gaussians(cloud, o.select))
      if (!a.moving[g]) {
        a.moving[g] = 1;
        mine.push_back(g);
      }
    if (mine.empty())
      throw SceneError(o.select_loc, key, "selects no Gaussians of " + scene.splat.file +
                                              " (that earlier objects did not take already)");
    for (std::uint32_t g : mine)
      for (int ax = 0; ax < 3; ++ax) {
        const double x = cloud.xyz[std::size_t(g) * 3 + ax];
        if (x < scene.domain.min[ax] || x > scene.domain.max[ax]) {
          std::ostringstream os;
          os << "selected Gaussian " << g << " lies outside the domain (" << "xyz"[ax] << " = " << x
             << ", domain " << scene.domain.min[ax] << " .. " << scene.domain.max[ax] << ")";
          throw SceneError(o.select_loc, key, os.str());
        }
      }
    a.object_gaussians[i] = std::move(mine);
  }
  return a;
}

}  // namespace splatsim
