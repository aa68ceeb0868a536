#pragma once
// Static SDF collider as an MPM grid boundary condition (e.g. a bowl mesh, a floor plane).
//
// Call after grid_update (the grid holds mass and VELOCITY) and before G2P. For every node with
// mass whose position x_node = origin + (i, j, k) dx satisfies sdf.distance(x_node) <= skin, the
// node velocity gets the same response as a domain wall (apply_wall in grid_update.hpp) with the
// collider's unit outward normal n(x_node) as the wall normal:
//   sticky: v = 0;  slip: drop the component into the collider (v.n < 0);  friction: slip plus a
//   Coulomb limit of the tangential part by mu |v.n|.  Separating motion is left alone (slip,
//   friction).
// skin (m, default 0): nodes up to `skin` outside the surface are treated too. skin = 0 touches
// only nodes on or inside the surface; with a grid of cell dx, skin ~ 0.5 dx stops particles one
// step earlier and keeps them from sinking into thin colliders. Nodes without mass are untouched.
#include "kernels/mpm/grid_update.hpp"

namespace splatsim::mpm {

template <class Exec, class T, class Device, class Sampler>
void apply_sdf_collider(const Exec& exec, const GridNodes<T, Device>& grid, const GridGeom<T>& g, const Sampler& sdf,
                        int wall_type, T friction, T skin = T(0)) {
  using S = typename Sampler::value_type;
  Kokkos::parallel_for(
      "splatsim::mpm::apply_sdf_collider", Kokkos::RangePolicy<Exec>(exec, 0, g.nodes()),
      KOKKOS_LAMBDA(const int node) {
        if (!(grid(node, 0) > T(0))) return;
        const int idx[3] = {node / (g.n[1] * g.n[2]), (node / g.n[2]) % g.n[1], node % g.n[2]};
        S x[3];
        for (int a = 0; a < 3; ++a) x[a] = static_cast<S>(g.origin[a] + T(idx[a]) * g.dx);
        // Cheap rejection first: most nodes are far from the collider.
        if (!(sdf.distance(x) <= static_cast<S>(skin))) return;
        S ns[3];
        sdf.distance_normal(x, ns);
        T n[3] = {static_cast<T>(ns[0]), static_cast<T>(ns[1]), static_cast<T>(ns[2])};
        T v[3] = {grid(node, 1), grid(node, 2), grid(node, 3)};
        apply_wall(v, n, wall_type, friction);
        for (int a = 0; a < 3; ++a) grid(node, a + 1) = v[a];
      });
}

}  // namespace splatsim::mpm
