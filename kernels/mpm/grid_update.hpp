#pragma once
// Grid update: momentum -> velocity, gravity, then the domain walls.
#include "kernels/mpm/state.hpp"

namespace splatsim::mpm {

// Wall response for one node velocity given the inward unit normal n of a wall it touches.
// sticky: v = 0; slip: drop the component into the wall; friction: also Coulomb-limit the
// tangential part by mu |v_n|. Separating motion (v.n >= 0) is left alone except for sticky.
template <class T>
KOKKOS_INLINE_FUNCTION void apply_wall(T v[3], const T n[3], int wall, T friction) {
  if (wall == kWallSticky) {
    v[0] = v[1] = v[2] = T(0);
    return;
  }
  const T vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
  if (vn >= T(0)) return;
  for (int a = 0; a < 3; ++a) v[a] -= vn * n[a];
  if (wall == kWallFriction) {
    const T vt = kmath::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const T scale = vt > T(0) ? kmath::fmax(T(0), T(1) - friction * (-vn) / vt) : T(0);
    for (int a = 0; a < 3; ++a) v[a] *= scale;
  }
}

template <class Exec, class T, class Device>
void grid_update(const Exec& exec, const GridNodes<T, Device>& grid, const GridGeom<T>& g, T dt,
                 const Vec3<T> gravity) {
  const T tol = T(1e-3) * g.dx;
  Kokkos::parallel_for(
      "splatsim::mpm::grid_update", Kokkos::RangePolicy<Exec>(exec, 0, g.nodes()), KOKKOS_LAMBDA(const int node) {
        const T m = grid(node, 0);
        if (!(m > T(0))) {
          grid(node, 1) = grid(node, 2) = grid(node, 3) = T(0);
          return;
        }
        T v[3];
        for (int a = 0; a < 3; ++a) v[a] = grid(node, a + 1) / m + dt * gravity[a];
        const int idx[3] = {node / (g.n[1] * g.n[2]), (node / g.n[2]) % g.n[1], node % g.n[2]};
        for (int a = 0; a < 3; ++a) {
          const T xa = g.origin[a] + T(idx[a]) * g.dx;
          T n[3] = {T(0), T(0), T(0)};
          // A wall on a node plane constrains that node whatever the round-off of origin + i dx
          // (0.1 m sat at 0.09999999999999999 and was missed, so the grid let the material flow a
          // cell beyond the wall where the particle clamp held it).
          if (xa <= g.lo[a] + tol) n[a] = T(1);
          else if (xa >= g.hi[a] - tol) n[a] = T(-1);
          else continue;
          apply_wall(v, n, g.wall, g.friction);
        }
        for (int a = 0; a < 3; ++a) grid(node, a + 1) = v[a];
      });
}

}  // namespace splatsim::mpm
