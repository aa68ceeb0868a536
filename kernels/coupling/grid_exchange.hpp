#pragma once
// MPM <-> particle solver (SPH, XPBD) coupling by grid-mediated momentum exchange (SPEC section 6,
// item 3).
//
// Every external particle p is spread over the MPM nodes of its quadratic B-spline stencil as a
// P2G would (weights w_gp, sum 1). At a node g with MPM mass m_g > 0 and velocity v_g:
//   M_g = sum_p w_gp m_p, P_g = sum_p w_gp m_p v_p (free particles), W_g = sum_q w_gq (pinned ones);
//   common velocity v_c = V_g / W_g with V_g = sum_q w_gq v_q when pinned particles touch the node
//   (they are infinitely heavy), else (m_g v_g + P_g) / (m_g + M_g) (perfectly inelastic);
//   the node takes v_g + s (v_c - v_g), s the strength in [0, 1];
//   the node's momentum change dP_g = m_g s (v_c - v_g) goes back to the free particles: "flip"
//   splits it by m_p w_gp, dv_p = sum_g w_gp s (v_c - P_g / M_g); "pic" moves each particle
//   towards the common velocity, dv_p = sum_g w_gp s (v_c - v_p).
// Either way sum_p m_p dv_p = -sum_g dP_g without pinned particles: linear momentum is exchanged
// exactly (to round-off). Pinned particles never move.
//
// Determinism without atomics: both sides are gathers. The particles are binned by their stencil
// base (the cell list over cell-centre key positions, so binning and weights cannot disagree by
// round-off); a node sums the particles of the 27 bases that reach it, cell by cell in index
// order, and a particle sums its 27 nodes in a fixed order. Results are the same bits for any
// thread count.
#include "kernels/mpm/bspline.hpp"
#include "kernels/mpm/state.hpp"
#include "kernels/spatial/cell_list.hpp"

namespace splatsim::coupling {

// The node index box [lo, hi] (inclusive) the exchange visits; the cell grid bins stencil bases
// over [lo - 3, hi + 1] per axis (one spare layer each side).
struct ExchangeBox {
  int lo[3], hi[3];
  KOKKOS_INLINE_FUNCTION int n(int a) const { return hi[a] - lo[a] + 1; }
  KOKKOS_INLINE_FUNCTION int count() const { return n(0) * n(1) * n(2); }
  KOKKOS_INLINE_FUNCTION int flat(int i, int j, int k) const { return ((i - lo[0]) * n(1) + (j - lo[1])) * n(2) + (k - lo[2]); }
  KOKKOS_INLINE_FUNCTION bool inside(int i, int j, int k) const {
    return i >= lo[0] && i <= hi[0] && j >= lo[1] && j <= hi[1] && k >= lo[2] && k <= hi[2];
  }
};

template <class T>
spatial::CellGrid<T> exchange_cell_grid(const mpm::GridGeom<T>& g, const ExchangeBox& box) {
  T origin[3];
  int n[3];
  for (int a = 0; a < 3; ++a) {
    origin[a] = g.origin[a] + (T(box.lo[a] - 3) + T(0.5)) * g.dx;  // cell c holds base lo - 3 + c
    n[a] = box.n(a) + 4;
  }
  return spatial::make_cell_grid(origin, g.dx, n);
}

// Per particle: its stencil base and weights on the MPM grid. The particles whose stencil
// reaches the box are listed in sel[0, count) (in index order, by a scan), with the key position
// the cell list bins (the centre of the cell of the base, so binning and weights cannot disagree
// by round-off). A non-finite or far-off particle gets a base no node of the box reaches.
template <class Exec, class T, class XView, class Device>
int exchange_stencils(const Exec& exec, int n, const XView& x, const mpm::GridGeom<T>& g, const ExchangeBox& box,
                      const spatial::CellGrid<T>& cg, const Kokkos::View<int* [3], Device>& base,
                      const Kokkos::View<T* [3][3], Device>& w, const Kokkos::View<T* [3][3], Device>& dw,
                      const Kokkos::View<int*, Device>& sel, const Kokkos::View<T* [3], Device>& key) {
  int selected = 0;
  Kokkos::parallel_scan(
      "splatsim::coupling::exchange_stencils", Kokkos::RangePolicy<Exec>(exec, 0, n),
      KOKKOS_LAMBDA(const int p, int& k, const bool final) {
        int b[3];
        bool reaches = true;
        for (int a = 0; a < 3; ++a) {
          const T gx = (x(p, a) - g.origin[a]) * g.inv_dx;
          if (!(gx > T(box.lo[a] - 4) && gx < T(box.hi[a] + 4))) {
            b[a] = box.lo[a] - 8;  // outside every stencil of the box
            reaches = false;
            if (final)
              for (int o = 0; o < 3; ++o) w(p, a, o) = dw(p, a, o) = T(0);
          } else {
            const mpm::Bspline1d<T> s = mpm::quadratic_bspline(gx);
            b[a] = s.base;
            reaches = reaches && s.base + 2 >= box.lo[a] && s.base <= box.hi[a];
            if (final)
              for (int o = 0; o < 3; ++o) {
                w(p, a, o) = s.w[o];
                dw(p, a, o) = s.dw[o] * g.inv_dx;
              }
          }
          if (final) base(p, a) = b[a];
        }
        if (!reaches) return;
        if (final) {
          sel(k) = p;
          for (int a = 0; a < 3; ++a) key(k, a) = cg.origin[a] + (T(b[a] - (box.lo[a] - 3)) + T(0.5)) * cg.h;
        }
        ++k;
      },
      selected);
  return selected;
}

// The node side: every node of the box with MPM mass takes its common velocity with the
// particles that reach it. With slip, only the component along the node's normal n (minus the
// gradient of the MPM node mass, central differences) is exchanged; the tangential parts are
// left alone (a node with no gradient exchanges all three). Per node of the box, u = (v_c, vbar,
// 1) where free particles reached it (vbar = P/M; with slip v_c and vbar hold n (v_c . n) and
// n (vbar . n), and n is stored in nrm), else zeros; dp = the node's momentum change (for the
// counters). Returns the number of nodes that exchanged.
template <class Exec, class T, class Device, class VView, class MView>
long exchange_nodes(const Exec& exec, const mpm::GridNodes<T, Device>& grid, const mpm::GridGeom<T>& g,
                    const ExchangeBox& box, const spatial::CellGrid<T>& cg, const spatial::CellList<Device>& list,
                    const Kokkos::View<int*, Device>& sel, const Kokkos::View<int* [3], Device>& base,
                    const Kokkos::View<T* [3][3], Device>& w, const VView& v, const MView& mass,
                    const MView& inv_mass, T strength, int slip, const Kokkos::View<T* [7], Device>& u,
                    const Kokkos::View<T* [3], Device>& nrm, const Kokkos::View<T* [3], Device>& dp) {
  const int nj = box.n(1), nk = box.n(2);
  const auto start = list.start;
  const auto order = list.order;
  long active = 0;
  Kokkos::parallel_reduce(
      "splatsim::coupling::exchange_nodes", Kokkos::RangePolicy<Exec>(exec, 0, box.count()),
      KOKKOS_LAMBDA(const int flat, long& count) {
        const int i = box.lo[0] + flat / (nj * nk), j = box.lo[1] + (flat / nk) % nj, k = box.lo[2] + flat % nk;
        for (int a = 0; a < 7; ++a) u(flat, a) = T(0);
        for (int a = 0; a < 3; ++a) dp(flat, a) = nrm(flat, a) = T(0);
        const int node = g.flat(i, j, k);
        const T mg = grid(node, 0);
        if (!(mg > T(0))) return;
        T M = T(0), P[3] = {T(0), T(0), T(0)}, W = T(0), V[3] = {T(0), T(0), T(0)};
        const int at[3] = {i, j, k};
        // Bases b = node - 2 .. node reach the node; base b sits in cell b - (lo - 3).
        for (int di = 0; di < 3; ++di)
          for (int dj = 0; dj < 3; ++dj)
            for (int dk = 0; dk < 3; ++dk) {
              const int c = cg.flat(i - 2 + di - (box.lo[0] - 3), j - 2 + dj - (box.lo[1] - 3),
                                    k - 2 + dk - (box.lo[2] - 3));
              for (int s = start(c); s < start(c + 1); ++s) {
                const int p = sel(order(s));
                T wp = T(1);
                for (int a = 0; a < 3; ++a) wp *= w(p, a, at[a] - base(p, a));
                if (!(wp > T(0))) continue;
                if (inv_mass(p) > T(0)) {
                  const T mw = wp * mass(p);
                  M += mw;
                  for (int a = 0; a < 3; ++a) P[a] += mw * v(p, a);
                } else {
                  W += wp;
                  for (int a = 0; a < 3; ++a) V[a] += wp * v(p, a);
                }
              }
            }
        if (!(M > T(0)) && !(W > T(0))) return;
        T vg[3] = {grid(node, 1), grid(node, 2), grid(node, 3)}, vc[3], vbar[3] = {T(0), T(0), T(0)};
        for (int a = 0; a < 3; ++a) {
          vc[a] = W > T(0) ? V[a] / W : (mg * vg[a] + P[a]) / (mg + M);
          if (M > T(0)) vbar[a] = P[a] / M;
        }
        T n[3] = {T(0), T(0), T(0)};
        bool normal = false;
        if (slip) {
          T grad[3];
          for (int a = 0; a < 3; ++a) {
            int lo[3] = {i, j, k}, hi[3] = {i, j, k};
            lo[a] = at[a] > 0 ? at[a] - 1 : at[a];
            hi[a] = at[a] < g.n[a] - 1 ? at[a] + 1 : at[a];
            grad[a] = hi[a] > lo[a] ? (grid(g.flat(hi[0], hi[1], hi[2]), 0) - grid(g.flat(lo[0], lo[1], lo[2]), 0)) /
                                          T(hi[a] - lo[a])
                                    : T(0);
          }
          const T gl = kmath::sqrt(grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2]);
          if (gl > T(1e-3) * mg) {
            normal = true;
            for (int a = 0; a < 3; ++a) n[a] = -grad[a] / gl;
          }
        }
        if (normal) {  // keep only the normal components of the change
          T cn = T(0), gn = T(0), bn = T(0);
          for (int a = 0; a < 3; ++a) {
            cn += vc[a] * n[a];
            gn += vg[a] * n[a];
            bn += vbar[a] * n[a];
          }
          for (int a = 0; a < 3; ++a) {
            vc[a] = vg[a] + (cn - gn) * n[a];  // the node's new velocity (before strength)
            nrm(flat, a) = n[a];
            if (M > T(0)) {
              u(flat, a) = cn * n[a];
              u(flat, 3 + a) = bn * n[a];
            }
          }
        } else if (M > T(0)) {
          for (int a = 0; a < 3; ++a) {
            u(flat, a) = vc[a];
            u(flat, 3 + a) = vbar[a];
          }
        }
        for (int a = 0; a < 3; ++a) {
          const T dv = strength * (vc[a] - vg[a]);
          dp(flat, a) = mg * dv;
          grid(node, a + 1) = vg[a] + dv;
        }
        if (M > T(0)) u(flat, 6) = T(1);
        ++count;
      },
      active);
  return active;
}

// The particle side: every free particle whose stencil reaches the box takes its share of the
// nodes' momentum changes, sum_g w_gp s (v_c - vbar_g) ("flip": the node's change split by
// m_p w_gp) or sum_g w_gp s (v_c - v_p) ("pic": each particle moves towards the common
// velocity, so where the nodes cover it it moves with the grid); with slip, v_p stands for its
// normal part n (v_p . n) at a node with a normal. Both give the free particles exactly
// -sum_g dP_g: sum_p m_p w_gp (v_c - v_p) = M_g (v_c - vbar_g).
template <class Exec, class T, class Device, class VView, class MView>
void exchange_particles(const Exec& exec, int n, const ExchangeBox& box, const Kokkos::View<int* [3], Device>& base,
                        const Kokkos::View<T* [3][3], Device>& w, const MView& inv_mass,
                        const Kokkos::View<T* [7], Device>& u, const Kokkos::View<T* [3], Device>& nrm, T strength,
                        int pic, const VView& v) {
  Kokkos::parallel_for(
      "splatsim::coupling::exchange_particles", Kokkos::RangePolicy<Exec>(exec, 0, n), KOKKOS_LAMBDA(const int p) {
        if (!(inv_mass(p) > T(0))) return;
        const int b[3] = {base(p, 0), base(p, 1), base(p, 2)};
        if (b[0] + 2 < box.lo[0] || b[0] > box.hi[0] || b[1] + 2 < box.lo[1] || b[1] > box.hi[1] ||
            b[2] + 2 < box.lo[2] || b[2] > box.hi[2])
          return;
        const T vp[3] = {v(p, 0), v(p, 1), v(p, 2)};
        T dv[3] = {T(0), T(0), T(0)};
        for (int oi = 0; oi < 3; ++oi)
          for (int oj = 0; oj < 3; ++oj)
            for (int ok = 0; ok < 3; ++ok) {
              if (!box.inside(b[0] + oi, b[1] + oj, b[2] + ok)) continue;
              const int f = box.flat(b[0] + oi, b[1] + oj, b[2] + ok);
              if (!(u(f, 6) > T(0))) continue;
              const T wp = w(p, 0, oi) * w(p, 1, oj) * w(p, 2, ok);
              T ref[3] = {u(f, 3), u(f, 4), u(f, 5)};
              if (pic) {
                const T n[3] = {nrm(f, 0), nrm(f, 1), nrm(f, 2)};
                const T vn = vp[0] * n[0] + vp[1] * n[1] + vp[2] * n[2];
                const bool normal = n[0] != T(0) || n[1] != T(0) || n[2] != T(0);
                for (int a = 0; a < 3; ++a) ref[a] = normal ? vn * n[a] : vp[a];
              }
              for (int a = 0; a < 3; ++a) dv[a] += wp * (u(f, a) - ref[a]);
            }
        for (int a = 0; a < 3; ++a) v(p, a) = vp[a] + strength * dv[a];
      });
}

// Separation (no interpenetration; the velocity exchange alone lets a particle solver's particles
// drift into MPM material, since neither solver sees the other's volume). The MPM occupancy at a
// particle, phi = sum_g w_gp m_g / m_ref (m_ref: a full node's mass, the heaviest node of the
// grid), is about 1/2 at the material's surface and 0.2 half a cell outside it. A free particle
// with phi > phi0 gets the velocity along n = -grad phi / |grad phi| that takes it out to phi0
// at the rate beta per substep, less what it already has relative to the grid there:
// dv = max(0, beta delta / dt - (v_p - v_grid) . n) n, delta = (phi - phi0) / |grad phi|. Its
// impulse J_p = m_p dv is taken back from the nodes of its stencil by w_gp m_g / S_p
// (S_p = sum_g w_gp m_g), so momentum is kept. J(p) = (J_p, S_p), zero where nothing is pushed.
template <class Exec, class T, class Device, class VView, class MView>
long separation_particles(const Exec& exec, int n, const mpm::GridNodes<T, Device>& grid, const mpm::GridGeom<T>& g,
                          const ExchangeBox& box, const Kokkos::View<int* [3], Device>& base,
                          const Kokkos::View<T* [3][3], Device>& w, const Kokkos::View<T* [3][3], Device>& dw,
                          const MView& mass, const MView& inv_mass, T m_ref, T phi0, T beta, T inv_dt,
                          const VView& v, const Kokkos::View<T* [4], Device>& J) {
  long pushed = 0;
  Kokkos::parallel_reduce(
      "splatsim::coupling::separation_particles", Kokkos::RangePolicy<Exec>(exec, 0, n),
      KOKKOS_LAMBDA(const int p, long& count) {
        for (int a = 0; a < 4; ++a) J(p, a) = T(0);
        if (!(inv_mass(p) > T(0))) return;
        const int b[3] = {base(p, 0), base(p, 1), base(p, 2)};
        if (b[0] + 2 < box.lo[0] || b[0] > box.hi[0] || b[1] + 2 < box.lo[1] || b[1] > box.hi[1] ||
            b[2] + 2 < box.lo[2] || b[2] > box.hi[2])
          return;
        T S = T(0), grad[3] = {T(0), T(0), T(0)}, mv[3] = {T(0), T(0), T(0)};
        for (int oi = 0; oi < 3; ++oi)
          for (int oj = 0; oj < 3; ++oj)
            for (int ok = 0; ok < 3; ++ok) {
              if (!box.inside(b[0] + oi, b[1] + oj, b[2] + ok)) continue;
              const int node = g.flat(b[0] + oi, b[1] + oj, b[2] + ok);
              const T mg = grid(node, 0);
              if (!(mg > T(0))) continue;
              const T wx = w(p, 0, oi), wy = w(p, 1, oj), wz = w(p, 2, ok);
              const T wm = wx * wy * wz * mg;
              S += wm;
              for (int a = 0; a < 3; ++a) mv[a] += wm * grid(node, a + 1);
              grad[0] += dw(p, 0, oi) * wy * wz * mg;
              grad[1] += wx * dw(p, 1, oj) * wz * mg;
              grad[2] += wx * wy * dw(p, 2, ok) * mg;
            }
        const T phi = S / m_ref;
        if (!(phi > phi0)) return;
        const T gn = kmath::sqrt(grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2]) / m_ref;
        if (!(gn > T(1e-6) * g.inv_dx)) return;  // deep inside, no direction out
        const T nrm[3] = {-grad[0] / (gn * m_ref), -grad[1] / (gn * m_ref), -grad[2] / (gn * m_ref)};
        T vrel = T(0);
        for (int a = 0; a < 3; ++a) vrel += (v(p, a) - mv[a] / S) * nrm[a];
        const T dvn = beta * (phi - phi0) / gn * inv_dt - vrel;
        if (!(dvn > T(0))) return;
        for (int a = 0; a < 3; ++a) {
          v(p, a) += dvn * nrm[a];
          J(p, a) = mass(p) * dvn * nrm[a];
        }
        J(p, 3) = S;
        ++count;
      },
      pushed);
  return pushed;
}

// The nodes' side of the separation: node g loses sum_p J_p w_gp m_g / S_p (gathered over the
// cell list, like exchange_nodes); dp accumulates the node's momentum change.
template <class Exec, class T, class Device>
void separation_nodes(const Exec& exec, const mpm::GridNodes<T, Device>& grid, const mpm::GridGeom<T>& g,
                      const ExchangeBox& box, const spatial::CellGrid<T>& cg, const spatial::CellList<Device>& list,
                      const Kokkos::View<int*, Device>& sel, const Kokkos::View<int* [3], Device>& base,
                      const Kokkos::View<T* [3][3], Device>& w, const Kokkos::View<T* [4], Device>& J,
                      const Kokkos::View<T* [3], Device>& dp) {
  const int nj = box.n(1), nk = box.n(2);
  const auto start = list.start;
  const auto order = list.order;
  Kokkos::parallel_for(
      "splatsim::coupling::separation_nodes", Kokkos::RangePolicy<Exec>(exec, 0, box.count()),
      KOKKOS_LAMBDA(const int flat) {
        const int i = box.lo[0] + flat / (nj * nk), j = box.lo[1] + (flat / nk) % nj, k = box.lo[2] + flat % nk;
        const int node = g.flat(i, j, k);
        const T mg = grid(node, 0);
        if (!(mg > T(0))) return;
        const int at[3] = {i, j, k};
        T dv[3] = {T(0), T(0), T(0)};
        for (int di = 0; di < 3; ++di)
          for (int dj = 0; dj < 3; ++dj)
            for (int dk = 0; dk < 3; ++dk) {
              const int c = cg.flat(i - 2 + di - (box.lo[0] - 3), j - 2 + dj - (box.lo[1] - 3),
                                    k - 2 + dk - (box.lo[2] - 3));
              for (int s = start(c); s < start(c + 1); ++s) {
                const int p = sel(order(s));
                if (!(J(p, 3) > T(0))) continue;
                T wp = T(1);
                for (int a = 0; a < 3; ++a) wp *= w(p, a, at[a] - base(p, a));
                const T f = wp / J(p, 3);
                for (int a = 0; a < 3; ++a) dv[a] += J(p, a) * f;
              }
            }
        for (int a = 0; a < 3; ++a) {
          grid(node, a + 1) -= dv[a];
          dp(flat, a) -= mg * dv[a];
        }
      });
}

// The heaviest node of the grid (a full node's mass, the separation's reference), kg.
template <class Exec, class T, class Device>
T heaviest_node(const Exec& exec, const mpm::GridNodes<T, Device>& grid) {
  T m = T(0);
  Kokkos::parallel_reduce(
      "splatsim::coupling::heaviest_node", Kokkos::RangePolicy<Exec>(exec, 0, static_cast<int>(grid.extent(0))),
      KOKKOS_LAMBDA(const int node, T& r) {
        if (grid(node, 0) > r) r = grid(node, 0);
      },
      Kokkos::Max<T>(m));
  return m;
}

// Sum of the nodes' momentum changes in 64-bit fixed point (quantum q, N s): the same bits for
// any thread count.
template <class Exec, class T, class Device>
void exchange_momentum(const Exec& exec, int count, const Kokkos::View<T* [3], Device>& dp, double q, double out[3]) {
  for (int a = 0; a < 3; ++a) {
    long long units = 0;
    Kokkos::parallel_reduce(
        "splatsim::coupling::exchange_momentum", Kokkos::RangePolicy<Exec>(exec, 0, count),
        KOKKOS_LAMBDA(const int f, long long& s) {
          const double d = static_cast<double>(dp(f, a)) / q;
          if (kmath::fabs(d) < 4.6e18) s += static_cast<long long>(kmath::floor(d + 0.5));
        },
        units);
    out[a] = double(units) * q;
  }
}

}  // namespace splatsim::coupling
