#pragma once
// Moving boundaries: rigid bodies' shapes (a coupler hands them over, ParticleFace::
// moving_boundaries) enter the density and the pressure solves as static colliders do
// (boundary.hpp: Psi(d), grad Psi = -A(d) grad d), with d the shape's equivalent-plane distance
// map (volume_map.hpp, placed with the shape) instead of its SDF, and move: the density rate sees the velocity
// relative to the body, e_i += -rho0_i v_b(x_i) . grad Psi_i (p.vpsi holds sum_k v_b,k . grad Psi_k).
// The pressure the boundary puts on the fluid, dv_i = -dt 2 rho0_i pi_i grad Psi_k (pressure
// mirrored, pi_i summed over both DFSPH solves, or WCSPH's Tait value), has its reaction on the
// body: buoyancy and the push of the fluid come from here. The reaction is rounded to whole units
// Q of the body face's fixed-point accumulator; the particle's velocity takes the rounding
// residual, so fluid and body exchange exactly q Q (linear momentum to round-off).
#include "kernels/coupling/body_state.hpp"
#include "kernels/sph/boundary.hpp"

namespace splatsim::sph {

// Whether x lies in the box [lo - g, hi + g].
template <class T>
KOKKOS_INLINE_FUNCTION bool in_grown_box(const T x[3], const T lo[3], const T hi[3], T g) {
  for (int a = 0; a < 3; ++a)
    if (x[a] < lo[a] - g || x[a] > hi[a] + g) return false;
  return true;
}

// `sdf`: the shape's distance map (volume_map.hpp). Adds one moving shape's Psi, grad Psi and v_b . grad Psi to every particle within h of it.
// box_lo/hi: the shape's world box. link < 0: fixed in the world (v_b = 0).
template <class Exec, class T, class Device, class Sdf>
void moving_boundary(const Exec& exec, const Particles<T, Device>& p, const Kokkos::View<T*, Device>& vpsi,
                     const BoundaryTable<T, Device>& table, const Sdf& sdf, const T box_lo[3], const T box_hi[3],
                     const Kokkos::View<const coupling::BodyLinkState<T>*, Device>& links, int link) {
  const auto x = p.x;
  const auto psi = p.psi;
  const auto gpsi = p.gpsi;
  const T h = table.h;
  const T lo[3] = {box_lo[0], box_lo[1], box_lo[2]}, hi[3] = {box_hi[0], box_hi[1], box_hi[2]};
  Kokkos::parallel_for(
      "splatsim::sph::moving_boundary", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        const T xi[3] = {x(i, 0), x(i, 1), x(i, 2)};
        const T blo[3] = {lo[0], lo[1], lo[2]}, bhi[3] = {hi[0], hi[1], hi[2]};
        if (!in_grown_box(xi, blo, bhi, h)) return;  // cheap rejection before the SDF
        if (!(sdf.distance(xi) < h)) return;
        T n[3];  // grad d_eq: a unit normal on flat faces
        const T d = sdf.distance_gradient(xi, n);
        T ps, a;
        table.eval(d, ps, a);
        T vb[3] = {T(0), T(0), T(0)};
        if (link >= 0) links(link).point_velocity(xi, vb);
        psi(i) += ps;
        for (int c = 0; c < 3; ++c) gpsi(i, c) -= a * n[c];
        vpsi(i) -= a * (vb[0] * n[0] + vb[1] * n[1] + vb[2] * n[2]);
      });
}

// The reaction of the boundary pressure of one shape this substep, for a dynamic link: the
// particle's momentum change dP = m_i dt 2 rho0_i (pi_i + pi_v_i) A(d) n, rounded to q units of
// `quantum`; the particle keeps exactly q quantum (v_i += (q quantum - dP) / m_i), the link gets
// -q quantum at x_i (angular part about the link origin). pi_v is read only when with_divergence.
// Returns the number of particles that exchanged momentum.
template <class Exec, class T, class Device, class Sdf>
long moving_boundary_reaction(const Exec& exec, const Particles<T, Device>& p, const BoundaryTable<T, Device>& table,
                              const Sdf& sdf, const T box_lo[3], const T box_hi[3], T dt, bool with_divergence,
                              const Kokkos::View<const coupling::BodyLinkState<T>*, Device>& links, int link,
                              double linear_quantum, double angular_quantum,
                              const Kokkos::View<long long* [6], Device>& impulse) {
  const auto x = p.x;
  const auto v = p.v;
  const auto mass = p.mass;
  const auto rho0 = p.rho0;
  const auto pi = p.pi;
  const auto pi_v = p.pi_v;
  const T h = table.h;
  const T lo[3] = {box_lo[0], box_lo[1], box_lo[2]}, hi[3] = {box_hi[0], box_hi[1], box_hi[2]};
  const int div = with_divergence ? 1 : 0;
  const double lq = linear_quantum, aq = angular_quantum;
  long touched = 0;
  Kokkos::parallel_reduce(
      "splatsim::sph::moving_boundary_reaction", Kokkos::RangePolicy<Exec>(exec, 0, p.size()),
      KOKKOS_LAMBDA(const int i, long& count) {
        const T xi[3] = {x(i, 0), x(i, 1), x(i, 2)};
        const T blo[3] = {lo[0], lo[1], lo[2]}, bhi[3] = {hi[0], hi[1], hi[2]};
        if (!in_grown_box(xi, blo, bhi, h)) return;
        if (!(sdf.distance(xi) < h)) return;
        T n[3];
        const T d = sdf.distance_gradient(xi, n);
        T ps, a;
        table.eval(d, ps, a);
        const T push = dt * T(kMirror) * rho0(i) * (pi(i) + (div ? pi_v(i) : T(0)));
        const T m = mass(i);
        const T s = m * push * a;  // |dP| along n
        if (!(s != T(0))) return;
        long long q[3];
        for (int c = 0; c < 3; ++c) {
          const double units = static_cast<double>(s * n[c]) / lq;
          if (!(kmath::fabs(units) < 4.6e18)) return;  // non-finite or absurd: the guard reports it
          q[c] = static_cast<long long>(kmath::floor(units + 0.5));
        }
        for (int c = 0; c < 3; ++c) v(i, c) += (static_cast<T>(static_cast<double>(q[c]) * lq) - s * n[c]) / m;
        ++count;
        const coupling::BodyLinkState<T>& b = links(link);
        const double r[3] = {double(xi[0] - b.p[0]), double(xi[1] - b.p[1]), double(xi[2] - b.p[2])};
        const double J[3] = {-double(q[0]) * lq, -double(q[1]) * lq, -double(q[2]) * lq};
        const double L[3] = {r[1] * J[2] - r[2] * J[1], r[2] * J[0] - r[0] * J[2], r[0] * J[1] - r[1] * J[0]};
        for (int c = 0; c < 3; ++c) {
          Kokkos::atomic_add(&impulse(link, c), -q[c]);
          Kokkos::atomic_add(&impulse(link, 3 + c), static_cast<long long>(kmath::floor(L[c] / aq + 0.5)));
        }
      },
      touched);
  return touched;
}

// The hard boundary of a moving shape (positions only, so no momentum changes): the end of
// each particle's path, p.a, is pushed out to `margin` from the shape where it will be at the
// substep's end, taken to first order as the start pose moved by the link's velocity at the
// point (y is compared with the start-pose SDF at y - dt v_b(y)). Velocities are the SDF
// impulses' business (the coupler, before this); without this stop a particle that ends inside
// a body would be thrown out by the density solve at (depth / dt).
template <class Exec, class T, class Device, class Sdf>
void push_out_of_moving(const Exec& exec, const Particles<T, Device>& p, const Sdf& sdf, const T box_lo[3],
                        const T box_hi[3], T grow, T dt, T margin,
                        const Kokkos::View<const coupling::BodyLinkState<T>*, Device>& links, int link) {
  const auto y = p.a;
  const T lo[3] = {box_lo[0], box_lo[1], box_lo[2]}, hi[3] = {box_hi[0], box_hi[1], box_hi[2]};
  Kokkos::parallel_for(
      "splatsim::sph::push_out_of_moving", Kokkos::RangePolicy<Exec>(exec, 0, p.size()), KOKKOS_LAMBDA(const int i) {
        T q[3] = {y(i, 0), y(i, 1), y(i, 2)};
        const T blo[3] = {lo[0], lo[1], lo[2]}, bhi[3] = {hi[0], hi[1], hi[2]};
        if (!in_grown_box(q, blo, bhi, grow)) return;
        T vb[3] = {T(0), T(0), T(0)};
        if (link >= 0) links(link).point_velocity(q, vb);
        const T q0[3] = {q[0] - dt * vb[0], q[1] - dt * vb[1], q[2] - dt * vb[2]};
        if (!(sdf.distance(q0) < margin)) return;
        T n[3];
        const T d = sdf.distance_normal(q0, n);
        for (int a = 0; a < 3; ++a) y(i, a) = q[a] + (margin - d) * n[a];
      });
}

}  // namespace splatsim::sph
