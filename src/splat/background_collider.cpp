#include "splat/background_collider.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"
#include "geometry/occupancy_sdf.hpp"
#include "splat/fill.hpp"
#include "splat/selection.hpp"

namespace splatsim {

BackgroundSdf background_sdf(const Scene& scene, const GaussianCloud& cloud, const std::vector<std::uint8_t>& taken,
                             const std::vector<std::uint8_t>& skipped) {
  const BackgroundColliderSpec& c = scene.splat.collider;
  const std::string key = "splat.collider";
  Vec3d centre, size;
  double longest = 0;
  for (int a = 0; a < 3; ++a) {
    centre[a] = 0.5 * (c.min[a] + c.max[a]);
    size[a] = c.max[a] - c.min[a];
    longest = std::max(longest, size[a]);
  }
  std::vector<std::uint32_t> mine;
  for (std::uint32_t g : select_gaussians(cloud, Selection::box(centre, size)))
    if (!taken[g] && !skipped[g]) mine.push_back(g);
  if (mine.empty())
    throw SceneError(c.loc, key, "the region holds no Gaussian of the static background (min/max, m, simulation frame)");
  FillOptions o;
  o.cell_size = c.cell_size > 0 ? c.cell_size : longest / 128;
  o.threshold = c.threshold;
  o.fill_cavities = false;  // a captured background is open: a room's inside is not solid
  o.sample = false;
  o.keep_inside = true;
  FillResult f;
  try {
    f = fill_gaussians(cloud, mine, o);
  } catch (const InputError& e) {
    throw SceneError(c.loc, key, e.what());
  }
  if (f.inside_cells == 0)
    throw SceneError(c.loc, key, "no cell of the background's opacity field exceeds threshold " +
                                     std::to_string(c.threshold) + ": nothing to collide with");
  BackgroundSdf b;
  b.gaussians = mine.size();
  b.solid_cells = f.inside_cells;
  b.dx = f.cell_size;
  for (int a = 0; a < 3; ++a) {
    b.n[a] = f.grid_dims[a];
    b.origin[a] = f.grid_origin[a] + 0.5 * f.cell_size;  // nodes at the cell centres
    b.solid_lo[a] = 1e300;
    b.solid_hi[a] = -1e300;
  }
  const auto& n = b.n;
  for (int i = 0; i < n[0]; ++i)
    for (int j = 0; j < n[1]; ++j)
      for (int k = 0; k < n[2]; ++k)
        if (f.inside[(std::size_t(i) * n[1] + j) * n[2] + k]) {
          const int ijk[3] = {i, j, k};
          for (int a = 0; a < 3; ++a) {
            b.solid_lo[a] = std::min(b.solid_lo[a], f.grid_origin[a] + ijk[a] * b.dx);
            b.solid_hi[a] = std::max(b.solid_hi[a], f.grid_origin[a] + (ijk[a] + 1) * b.dx);
          }
        }
  b.dist = occupancy_sdf(f.inside, n, b.dx);
  if (c.thickness > 0)
    for (float& d : b.dist) d = float(d - c.thickness);
  return b;
}

}  // namespace splatsim
