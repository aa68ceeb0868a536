#pragma once
// Mass-weighted sums over a particle set, for every particle solver's energy budget and
// momentum checks: out[0] = sum m, out[1..3] = momentum, out[4] = kinetic energy,
// out[5..7] = sum m x (centre of mass, gravitational potential). Any views indexable as
// x(i, a), v(i, a), mass(i) over [0, n).
#include "backends/kokkos_compat.hpp"

namespace splatsim {

template <class Exec, class X, class V, class M>
void particle_moments(const Exec& exec, int n, const X& x, const V& v, const M& mass, double out[8]) {
  for (int c = 0; c < 8; ++c) {
    double s = 0;
    Kokkos::parallel_reduce(
        "splatsim::particle_moments", Kokkos::RangePolicy<Exec>(exec, 0, n),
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

}  // namespace splatsim
