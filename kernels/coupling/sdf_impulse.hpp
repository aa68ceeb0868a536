#pragma once
// Rigid <-> MPM coupling by SDF impulses at grid nodes (SPEC section 6, item 1).
//
// For a node with mass m, velocity v, at signed distance d (normal n) from a body's SDF:
//   w = min(exp(-d / eps), 1); v_b = the body's velocity at the node; v_rel = v - v_b;
//   v_n = v_rel . n, v_t = v_rel - v_n n. Approaching (v_n < 0): v^_n = -e v_n and Coulomb
//   friction v^_t = v_t / |v_t| max(0, |v_t| - mu |v_n|); sticky: v^ = 0 (every node in the band).
//   v_new = v_b + w (v^_t + v^_n n) + (1 - w) v_rel; the node's momentum change is
//   dP = m (v_new - v), and -dP goes to the body (force and torque over the substep).
// Conservation and determinism: dP is rounded to an integer multiple q of the body face's
// quantum Q; the node receives exactly q Q (v += q Q / m) and the body -q Q, accumulated as 64-bit
// integers with atomics. Integer sums do not depend on thread order, so totals are bit-identical
// for any thread count and linear momentum is exchanged exactly (to the round-off of v += q Q/m).
// Nodes are independent of each other, so the node update itself is race-free.
#include "kernels/coupling/body_state.hpp"
#include "kernels/mpm/state.hpp"

namespace splatsim::coupling {

template <class T>
struct SdfImpulseParams {
  T softness = T(0);     // eps, m (> 0)
  T band = T(0);         // nodes with d > band are untouched (w < 1e-3 there), m
  T restitution = T(0);  // e in [0, 1]
  T friction = T(0.5);   // mu
  int sticky = 0;        // 1: v^ = 0 for every node in the band
  double linear_quantum = 0, angular_quantum = 0;  // N s, N m s per fixed-point unit
};

// Node index box [lo, hi] (inclusive) to visit.
struct NodeBox {
  int lo[3], hi[3];
  KOKKOS_INLINE_FUNCTION int count() const {
    return (hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1);
  }
};

// The new node velocity for one node (SPEC section 6). Returns false if the node is left alone.
template <class T>
KOKKOS_INLINE_FUNCTION bool sdf_impulse_velocity(const T v[3], const T vb[3], T d, const T n[3],
                                                 const SdfImpulseParams<T>& p, T mu, T out[3]) {
  T vrel[3] = {v[0] - vb[0], v[1] - vb[1], v[2] - vb[2]};
  const T vn = vrel[0] * n[0] + vrel[1] * n[1] + vrel[2] * n[2];
  if (!p.sticky && !(vn < T(0))) return false;
  const T w = d <= T(0) ? T(1) : kmath::exp(-d / p.softness);
  T vhat[3] = {T(0), T(0), T(0)};
  if (!p.sticky) {
    T vt[3] = {vrel[0] - vn * n[0], vrel[1] - vn * n[1], vrel[2] - vn * n[2]};
    const T vt_len = kmath::sqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]);
    const T scale = vt_len > T(0) ? kmath::fmax(T(0), vt_len - mu * (-vn)) / vt_len : T(0);
    for (int a = 0; a < 3; ++a) vhat[a] = scale * vt[a] - p.restitution * vn * n[a];
  }
  for (int a = 0; a < 3; ++a) out[a] = vb[a] + w * vhat[a] + (T(1) - w) * vrel[a];
  return true;
}

// Applies one body shape's SDF to the grid nodes of `box`; adds the reactions to impulse(link, .)
// when the link is dynamic (link < 0: a world-fixed shape, reactions go nowhere). Returns the
// number of nodes whose velocity changed.
template <class Exec, class T, class Device, class Sampler>
long sdf_impulse_nodes(const Exec& exec, const mpm::GridNodes<T, Device>& grid, const mpm::GridGeom<T>& g,
                       const NodeBox& box, const Sampler& sdf,
                       const Kokkos::View<const BodyLinkState<T>*, Device>& links, int link, T mu,
                       const SdfImpulseParams<T>& p, const Kokkos::View<long long* [6], Device>& impulse) {
  using S = typename Sampler::value_type;
  const int nj = box.hi[1] - box.lo[1] + 1, nk = box.hi[2] - box.lo[2] + 1;
  long touched = 0;
  Kokkos::parallel_reduce(
      "splatsim::coupling::sdf_impulse_nodes", Kokkos::RangePolicy<Exec>(exec, 0, box.count()),
      KOKKOS_LAMBDA(const int flat, long& count) {
        const int i = box.lo[0] + flat / (nj * nk), j = box.lo[1] + (flat / nk) % nj, k = box.lo[2] + flat % nk;
        const int node = g.flat(i, j, k);
        const T m = grid(node, 0);
        if (!(m > T(0))) return;
        const T x[3] = {g.origin[0] + T(i) * g.dx, g.origin[1] + T(j) * g.dx, g.origin[2] + T(k) * g.dx};
        const S xs[3] = {static_cast<S>(x[0]), static_cast<S>(x[1]), static_cast<S>(x[2])};
        if (!(sdf.distance(xs) <= static_cast<S>(p.band))) return;  // cheap rejection first
        S ns[3];
        const T d = static_cast<T>(sdf.distance_normal(xs, ns));
        const T n[3] = {static_cast<T>(ns[0]), static_cast<T>(ns[1]), static_cast<T>(ns[2])};
        T vb[3] = {T(0), T(0), T(0)};
        const bool dynamic = link >= 0 && links(link).dynamic;
        if (link >= 0) links(link).point_velocity(x, vb);
        const T v[3] = {grid(node, 1), grid(node, 2), grid(node, 3)};
        T vnew[3];
        if (!sdf_impulse_velocity(v, vb, d, n, p, mu, vnew)) return;
        // Quantise the momentum change; a non-finite or absurd one (|q| >= 2^62) leaves the node alone.
        long long q[3];
        for (int a = 0; a < 3; ++a) {
          const double units = static_cast<double>(m * (vnew[a] - v[a])) / p.linear_quantum;
          if (!(kmath::fabs(units) < 4.6e18)) return;
          q[a] = static_cast<long long>(kmath::floor(units + 0.5));
        }
        for (int a = 0; a < 3; ++a)
          grid(node, a + 1) = v[a] + static_cast<T>(static_cast<double>(q[a]) * p.linear_quantum) / m;
        ++count;
        if (!dynamic) return;
        // The body gets -q Q at the node; its angular impulse about the link origin r x (-q Q).
        const BodyLinkState<T>& b = links(link);
        const double r[3] = {double(x[0] - b.p[0]), double(x[1] - b.p[1]), double(x[2] - b.p[2])};
        const double J[3] = {-double(q[0]) * p.linear_quantum, -double(q[1]) * p.linear_quantum,
                             -double(q[2]) * p.linear_quantum};
        const double L[3] = {r[1] * J[2] - r[2] * J[1], r[2] * J[0] - r[0] * J[2], r[0] * J[1] - r[1] * J[0]};
        for (int a = 0; a < 3; ++a) {
          Kokkos::atomic_add(&impulse(link, a), -q[a]);
          Kokkos::atomic_add(&impulse(link, 3 + a),
                             static_cast<long long>(kmath::floor(L[a] / p.angular_quantum + 0.5)));
        }
      },
      touched);
  return touched;
}

}  // namespace splatsim::coupling
