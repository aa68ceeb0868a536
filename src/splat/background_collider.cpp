#include "splat/background_collider.hpp"

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"
#include "geometry/occupancy_sdf.hpp"
#include "splat/fill.hpp"
#include "splat/selection.hpp"

namespace splatsim {

BackgroundSdf background_sdf(const Scene& scene, const GaussianCloud& cloud, const std::vector<std::uint8_t>& taken,
                             const std::vector<std::uint8_t>& skipped,
                             const std::vector<std::vector<std::uint32_t>>& object_gaussians) {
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
  // The objects cut out of the capture are not part of it: their own occupancy (as their fill
  // sees it, cavities included) is removed, so a piece cut from a table does not start inside it.
  std::size_t carved = 0;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    if (!scene.objects[i].from_splat || object_gaussians[i].empty()) continue;
    FillOptions oo;
    oo.cell_size = b.dx;
    oo.threshold = scene.objects[i].fill.threshold;
    oo.sample = false;
    oo.keep_inside = true;
    FillResult of;
    try {
      of = fill_gaussians(cloud, object_gaussians[i], oo);
    } catch (const InputError&) {
      continue;  // an object too large for the grid limit carves nothing (its own fill reports it)
    }
    for (int oi = 0; oi < of.grid_dims[0]; ++oi)
      for (int oj = 0; oj < of.grid_dims[1]; ++oj)
        for (int ok = 0; ok < of.grid_dims[2]; ++ok) {
          if (!of.inside[(std::size_t(oi) * of.grid_dims[1] + oj) * of.grid_dims[2] + ok]) continue;
          const int o3[3] = {oi, oj, ok};
          int c3[3];
          bool in = true;
          for (int a = 0; a < 3 && in; ++a) {
            c3[a] = int(std::floor((of.grid_origin[a] + (o3[a] + 0.5) * b.dx - f.grid_origin[a]) / b.dx));
            in = c3[a] >= 0 && c3[a] < n[a];
          }
          if (!in) continue;
          std::uint8_t& cell = f.inside[(std::size_t(c3[0]) * n[1] + c3[1]) * n[2] + c3[2]];
          carved += cell;
          cell = 0;
        }
  }
  b.solid_cells -= carved;
  if (b.solid_cells == 0)
    throw SceneError(c.loc, key, "every solid cell of the background in the region belongs to an object: nothing to collide with");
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
