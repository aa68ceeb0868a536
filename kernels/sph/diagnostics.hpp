#pragma once
// Reductions for the guards, the energy budget and tests (not in the hot loop).
#include "kernels/diagnostics/particle_moments.hpp"
#include "kernels/sph/state.hpp"

namespace splatsim::sph {

// The first particle (lowest index) with a non-finite x, v or rho, or outside [lo, hi]
// (to within slack); -1 if none.
template <class Exec, class T, class Device>
int first_bad_particle(const Exec& exec, const Particles<T, Device>& p, const T lo[3], const T hi[3], T slack) {
  const auto x = p.x;
  const auto v = p.v;
  const auto rho = p.rho;
  const int n = p.size();
  const T l0 = lo[0] - slack, l1 = lo[1] - slack, l2 = lo[2] - slack;
  const T h0 = hi[0] + slack, h1 = hi[1] + slack, h2 = hi[2] + slack;
  int first = n;
  Kokkos::parallel_reduce(
      "splatsim::sph::first_bad", Kokkos::RangePolicy<Exec>(exec, 0, n),
      KOKKOS_LAMBDA(const int i, int& lo_i) {
        const T s = x(i, 0) + x(i, 1) + x(i, 2) + v(i, 0) + v(i, 1) + v(i, 2) + rho(i);
        const bool inside = x(i, 0) >= l0 && x(i, 0) <= h0 && x(i, 1) >= l1 && x(i, 1) <= h1 && x(i, 2) >= l2 &&
                            x(i, 2) <= h2;
        if ((!kmath::isfinite(s) || !inside) && i < lo_i) lo_i = i;
      },
      Kokkos::Min<int>(first));
  return first >= n ? -1 : first;  // the Min reducer starts from INT_MAX
}

// Mass, momentum, kinetic energy and sum m x of the particles (kernels/diagnostics).
template <class Exec, class T, class Device>
void particle_moments(const Exec& exec, const Particles<T, Device>& p, double out[8]) {
  splatsim::particle_moments(exec, p.size(), p.x, p.v, p.mass, out);
}

}  // namespace splatsim::sph
