#pragma once
// Reductions for the guards, the energy budget and tests (not in the hot loop).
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

// out[0] = sum m, out[1..3] = momentum, out[4] = kinetic energy, out[5..7] = sum m x.
template <class Exec, class T, class Device>
void particle_moments(const Exec& exec, const Particles<T, Device>& p, double out[8]) {
  const auto x = p.x;
  const auto v = p.v;
  const auto mass = p.mass;
  for (int c = 0; c < 8; ++c) {
    double s = 0;
    Kokkos::parallel_reduce(
        "splatsim::sph::moments", Kokkos::RangePolicy<Exec>(exec, 0, p.size()),
        KOKKOS_LAMBDA(const int i, double& sum) {
          const double m = mass(i);
          double val = 0;
          if (c == 0) val = m;
          else if (c < 4) val = m * v(i, c - 1);
          else if (c == 4) val = 0.5 * m * (v(i, 0) * v(i, 0) + v(i, 1) * v(i, 1) + v(i, 2) * v(i, 2));
          else val = m * x(i, c - 5);
          sum += val;
        },
        s);
    out[c] = s;
  }
}

}  // namespace splatsim::sph
