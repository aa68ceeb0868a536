#pragma once
// Rigid <-> SPH coupling by SDF impulses at the particles (SPEC section 6, item 1): the law of
// sdf_impulse.hpp (sdf_impulse_velocity) applied to each particle of a particle face within a
// body shape's band instead of to grid nodes. The particle's momentum change m (v_new - v) is
// rounded to q units Q of the body face's accumulator; the particle receives exactly q Q, the
// link -q Q at the particle (angular part about the link origin), summed as 64-bit integers:
// linear momentum is exchanged to round-off and totals do not depend on the thread count.
// Particles are independent of each other, so the update itself is race-free.
#include "kernels/coupling/sdf_impulse.hpp"

namespace splatsim::coupling {

// One body shape against the particles in [lo, hi] (its world box grown by the band). Particles
// with inv_mass 0 (pinned) are left alone. Returns the number of particles whose velocity changed.
template <class Exec, class T, class Device, class Sampler>
long sdf_impulse_particles(const Exec& exec, const Kokkos::View<T* [3], Device>& x, const Kokkos::View<T* [3], Device>& v,
                           const Kokkos::View<T*, Device>& mass, const Kokkos::View<T*, Device>& inv_mass,
                           const T box_lo[3], const T box_hi[3], const Sampler& sdf,
                           const Kokkos::View<const BodyLinkState<T>*, Device>& links, int link, T mu,
                           const SdfImpulseParams<T>& p, const Kokkos::View<long long* [6], Device>& impulse) {
  using S = typename Sampler::value_type;
  const T lo0 = box_lo[0], lo1 = box_lo[1], lo2 = box_lo[2], hi0 = box_hi[0], hi1 = box_hi[1], hi2 = box_hi[2];
  const int n = static_cast<int>(x.extent(0));
  long touched = 0;
  Kokkos::parallel_reduce(
      "splatsim::coupling::sdf_impulse_particles", Kokkos::RangePolicy<Exec>(exec, 0, n),
      KOKKOS_LAMBDA(const int i, long& count) {
        const T xi[3] = {x(i, 0), x(i, 1), x(i, 2)};
        if (xi[0] < lo0 || xi[0] > hi0 || xi[1] < lo1 || xi[1] > hi1 || xi[2] < lo2 || xi[2] > hi2) return;
        if (!(inv_mass(i) > T(0))) return;  // pinned: a coupler must not move it
        const S xs[3] = {static_cast<S>(xi[0]), static_cast<S>(xi[1]), static_cast<S>(xi[2])};
        if (!(sdf.distance(xs) <= static_cast<S>(p.band))) return;  // cheap rejection first
        S ns[3];
        const T d = static_cast<T>(sdf.distance_normal(xs, ns));
        const T nrm[3] = {static_cast<T>(ns[0]), static_cast<T>(ns[1]), static_cast<T>(ns[2])};
        T vb[3] = {T(0), T(0), T(0)};
        const bool dynamic = link >= 0 && links(link).dynamic;
        if (link >= 0) links(link).point_velocity(xi, vb);
        const T vi[3] = {v(i, 0), v(i, 1), v(i, 2)};
        T vnew[3];
        if (!sdf_impulse_velocity(vi, vb, d, nrm, p, mu, vnew)) return;
        const T m = mass(i);
        long long q[3];
        for (int a = 0; a < 3; ++a) {
          const double units = static_cast<double>(m * (vnew[a] - vi[a])) / p.linear_quantum;
          if (!(kmath::fabs(units) < 4.6e18)) return;  // non-finite or absurd: the solver's guard reports it
          q[a] = static_cast<long long>(kmath::floor(units + 0.5));
        }
        for (int a = 0; a < 3; ++a) v(i, a) = vi[a] + static_cast<T>(static_cast<double>(q[a]) * p.linear_quantum) / m;
        ++count;
        if (!dynamic) return;
        const BodyLinkState<T>& b = links(link);
        const double r[3] = {double(xi[0] - b.p[0]), double(xi[1] - b.p[1]), double(xi[2] - b.p[2])};
        const double J[3] = {-double(q[0]) * p.linear_quantum, -double(q[1]) * p.linear_quantum,
                             -double(q[2]) * p.linear_quantum};
        const double L[3] = {r[1] * J[2] - r[2] * J[1], r[2] * J[0] - r[0] * J[2], r[0] * J[1] - r[1] * J[0]};
        for (int a = 0; a < 3; ++a) {
          Kokkos::atomic_add(&impulse(link, a), -q[a]);
          Kokkos::atomic_add(&impulse(link, 3 + a), static_cast<long long>(kmath::floor(L[a] / p.angular_quantum + 0.5)));
        }
      },
      touched);
  return touched;
}

}  // namespace splatsim::coupling
