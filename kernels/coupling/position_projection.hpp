#pragma once
// Rigid <-> PBD coupling by position projection (SPEC section 6, item 2), and attachments of
// PBD particles to rigid links.
//
// Both act inside every XPBD substep of length h (ParticleFace::inner: after the constraint
// sweeps, before the velocity update v = (x - x_prev) / h), so the velocity follows from the
// position change as SPEC 6.2 says, and a cloth meets a body as it meets a static collider.
//
// Contact: a free particle (inv_mass > 0) of radius r at signed distance d < r (normal n) from a
// body shape is moved x += k (r - d) n (stiffness k in [0, 1]). Optional Coulomb friction
// (mu > 0): its tangential motion over the substep relative to the body loses at most
// mu k (r - d) (PBD friction, Macklin et al. 2014). The body is where it is at the substep's end:
// the SDF, placed at the World substep's start, is read at x - u_b t (u_b: the body's point
// velocity at x, the face's twist; t: the time since the World substep's start).
//
// Attachment: a particle bound to a link at a point fixed in the link frame is set onto that
// point in every XPBD substep (the coupler's hook in ParticleFace::inner), so it follows the link
// as a pin would, and the move's momentum goes to the link.
//
// Conservation and determinism, as kernels/coupling/sdf_impulse.hpp: each particle's momentum
// change m dv is rounded to q units of the body face's quantum Q; the particle receives exactly
// q Q (v += q Q / m) and its link -q Q, accumulated as 64-bit integers with atomics (angular part
// about the link origin at the substep's start). Particles are independent of each other (one
// shape per launch), so the particle update is race-free and bit-identical for any thread count.
#include "kernels/coupling/body_state.hpp"

namespace splatsim::coupling {

template <class T>
struct ProjectionParams {
  T stiffness = T(1);  // k in [0, 1]
  T h = T(0);          // the XPBD substep, s
  T elapsed = T(0);    // time from the World substep's start to this XPBD substep's end, s
  double linear_quantum = 0, angular_quantum = 0;  // N s, N m s per fixed-point unit
};

// Rounds m dv to fixed-point units; false for a non-finite or absurd change (|q| >= 2^62).
template <class T>
KOKKOS_INLINE_FUNCTION bool quantise(T m, const T dv[3], double quantum, long long q[3]) {
  for (int a = 0; a < 3; ++a) {
    const double units = static_cast<double>(m * dv[a]) / quantum;
    if (!(kmath::fabs(units) < 4.6e18)) return false;
    q[a] = static_cast<long long>(kmath::floor(units + 0.5));
  }
  return true;
}

// Adds -q Q at world point x (linear, and angular about the link origin) to impulse(link, .).
template <class T, class Impulse>
KOKKOS_INLINE_FUNCTION void react(const BodyLinkState<T>& b, int link, const T x[3], const long long q[3],
                                  double lq, double aq, const Impulse& impulse) {
  const double r[3] = {double(x[0] - b.p[0]), double(x[1] - b.p[1]), double(x[2] - b.p[2])};
  const double J[3] = {-double(q[0]) * lq, -double(q[1]) * lq, -double(q[2]) * lq};
  const double L[3] = {r[1] * J[2] - r[2] * J[1], r[2] * J[0] - r[0] * J[2], r[0] * J[1] - r[1] * J[0]};
  for (int a = 0; a < 3; ++a) {
    Kokkos::atomic_add(&impulse(link, a), -q[a]);
    Kokkos::atomic_add(&impulse(link, 3 + a), static_cast<long long>(kmath::floor(L[a] / aq + 0.5)));
  }
}

// One body shape against the particles [0, n), inside an XPBD substep of length h (after its
// constraint sweeps, before its velocity update v = dx / h): `lo`/`hi` is the shape's world box
// grown by the reach (particles outside it are rejected before the SDF is read); `skip(i)` != 0
// marks particles the coupler handles otherwise (attached ones); x_prev the positions at the
// substep's start (the friction reads the motion x - x_prev). Returns the particles moved.
template <class Exec, class T, class Device, class Sampler>
long project_particles(const Exec& exec, int n, const Kokkos::View<T* [3], Device>& x,
                       const Kokkos::View<T* [3], Device>& x_prev, const Kokkos::View<T*, Device>& mass,
                       const Kokkos::View<T*, Device>& inv_mass, const Kokkos::View<T*, Device>& radius,
                       const Kokkos::View<int*, Device>& skip, const Sampler& sdf, const T lo[3], const T hi[3],
                       const Kokkos::View<const BodyLinkState<T>*, Device>& links, int link, T mu,
                       const ProjectionParams<T>& p, const Kokkos::View<long long* [6], Device>& impulse) {
  using S = typename Sampler::value_type;
  const T blo[3] = {lo[0], lo[1], lo[2]}, bhi[3] = {hi[0], hi[1], hi[2]};
  const bool has_skip = skip.extent(0) > 0;
  long moved = 0;
  Kokkos::parallel_reduce(
      "splatsim::coupling::project_particles", Kokkos::RangePolicy<Exec>(exec, 0, n),
      KOKKOS_LAMBDA(const int i, long& count) {
        if (!(inv_mass(i) > T(0))) return;  // pinned / kinematic: never moved
        if (has_skip && skip(i)) return;
        const T xi[3] = {x(i, 0), x(i, 1), x(i, 2)};
        for (int a = 0; a < 3; ++a)
          if (!(xi[a] >= blo[a] && xi[a] <= bhi[a])) return;
        T ub[3] = {T(0), T(0), T(0)};
        const bool dynamic = link >= 0 && links(link).dynamic;
        if (link >= 0) links(link).point_velocity(xi, ub);
        // The particle in the body's start frame, i.e. relative to where the body is at this substep's end.
        const T xq[3] = {xi[0] - ub[0] * p.elapsed, xi[1] - ub[1] * p.elapsed, xi[2] - ub[2] * p.elapsed};
        const S xs[3] = {static_cast<S>(xq[0]), static_cast<S>(xq[1]), static_cast<S>(xq[2])};
        const T r = radius(i);
        if (!(sdf.distance(xs) < static_cast<S>(r))) return;  // cheap rejection first
        S ns[3];
        const T d = static_cast<T>(sdf.distance_normal(xs, ns));
        if (!(d < r)) return;
        const T nrm[3] = {static_cast<T>(ns[0]), static_cast<T>(ns[1]), static_cast<T>(ns[2])};
        const T push = p.stiffness * (r - d);  // m along n
        T dx[3];
        for (int a = 0; a < 3; ++a) dx[a] = push * nrm[a];
        if (mu > T(0)) {
          // Tangential motion over the substep relative to the body, (x - x_prev) - u_b h, loses at most mu x push.
          T st[3];
          for (int a = 0; a < 3; ++a) st[a] = xi[a] - x_prev(i, a) - ub[a] * p.h;
          const T sn = st[0] * nrm[0] + st[1] * nrm[1] + st[2] * nrm[2];
          for (int a = 0; a < 3; ++a) st[a] -= sn * nrm[a];
          const T len = kmath::sqrt(st[0] * st[0] + st[1] * st[1] + st[2] * st[2]);
          if (len > T(0)) {
            const T cut = kmath::fmin(T(1), mu * push / len);
            for (int a = 0; a < 3; ++a) dx[a] -= cut * st[a];
          }
        }
        // The move's momentum m dx / h (the velocity update turns dx into dx / h), in whole quanta.
        const T m = mass(i);
        T dv[3];
        for (int a = 0; a < 3; ++a) dv[a] = dx[a] / p.h;
        long long q[3];
        if (!quantise(m, dv, p.linear_quantum, q)) return;
        for (int a = 0; a < 3; ++a) x(i, a) = xi[a] + static_cast<T>(static_cast<double>(q[a]) * p.linear_quantum) / m * p.h;
        ++count;
        if (dynamic) react(links(link), link, xq, q, p.linear_quantum, p.angular_quantum, impulse);
      },
      moved);
  return moved;
}

// Attached particles, inside XPBD substep `s` of length h (its velocity update v = dx / h
// follows): particle(j) bound to link(j) at local(j) (link frame, m) is set onto that point
// where the link is at the substep's end, x_s + u_b (s + 1) h (x_s: the point at the World
// substep's start, u_b: the link's point velocity there). The move dx is rounded so that
// m dx / h is q whole quanta; the link gets -q Q. Free particles only (the coupler drops pinned
// ones at setup); a particle is in the list once, so the update is race-free.
template <class Exec, class T, class Device>
void attach_particles(const Exec& exec, const Kokkos::View<int*, Device>& particle,
                      const Kokkos::View<int*, Device>& link_of, const Kokkos::View<T* [3], Device>& local,
                      const Kokkos::View<T* [3], Device>& x, const Kokkos::View<T*, Device>& mass,
                      const Kokkos::View<const BodyLinkState<T>*, Device>& links, T h, int s,
                      double linear_quantum, double angular_quantum,
                      const Kokkos::View<long long* [6], Device>& impulse) {
  const T elapsed = T(s + 1) * h;
  Kokkos::parallel_for(
      "splatsim::coupling::attach_particles", Kokkos::RangePolicy<Exec>(exec, 0, particle.extent(0)),
      KOKKOS_LAMBDA(const int j) {
        const int i = particle(j), l = link_of(j);
        const BodyLinkState<T>& b = links(l);
        T xs[3];  // the point at the World substep's start
        for (int a = 0; a < 3; ++a)
          xs[a] = b.p[a] + b.R[a][0] * local(j, 0) + b.R[a][1] * local(j, 1) + b.R[a][2] * local(j, 2);
        T ub[3];
        b.point_velocity(xs, ub);
        const T m = mass(i);
        T dv[3];  // the velocity change the move implies
        for (int a = 0; a < 3; ++a) dv[a] = (xs[a] + ub[a] * elapsed - x(i, a)) / h;
        long long q[3];
        if (!quantise(m, dv, linear_quantum, q)) return;
        for (int a = 0; a < 3; ++a) x(i, a) += static_cast<T>(static_cast<double>(q[a]) * linear_quantum) / m * h;
        if (b.dynamic) react(b, l, xs, q, linear_quantum, angular_quantum, impulse);
      });
}

}  // namespace splatsim::coupling
