#pragma once
// Ground-plane contacts (plane z = 0) inside the ArticulationBatch kernel (src/rigid/batch.hpp):
// one thread per articulation, raw per-instance buffers, no allocation, KOKKOS_INLINE_FUNCTION
// only (kmath, raw arrays, plain structs), so it runs on the
// host backends and on GPUs.
//
// Formulation: ContactStepper's (rigid/contacts.hpp/.cpp), restricted to shapes against the
// ground and without joint-limit rows or restitution:
//  1. v* from the integrator's free-velocity update, with integrator.hpp's arithmetic (so an
//     instance that finds no contact in a step gets exactly rigid::step's result):
//       SemiImplicitEuler: v* = v + dt M^-1 f          (euler_implicit_damping: M + dt D)
//       ImplicitFast:      v* = v + M~^-1 (dt f'),  M~ = M + dt (D + kd) + dt^2 (K + kp)
//     and the rows use the factorised M (or M~), as ContactStepper's do;
//  2. ground contacts of sphere (lowest point), capsule (its two end spheres), box (its eight
//     corners) and cylinder (four rim points of each cap) shapes at the poses of q, with the
//     speculative margin `margin` plus the distance each shape can travel in the step (its
//     link's speed at the start of the step, plus gravity); depth < 0 is a gap the solver lets
//     close within the step (target depth / dt);
//  3. rows per contact: normal e_z and two tangents, J = d . Jp(point) from the link's chain to
//     the root; Y = L^-T J^T on the sparse LTDL (dense: L^-1 J^T), Yd = Y / D,
//     W = J M^-1 J^T = Y . Yd, c = J v*; PGS keeps u = sum Y lambda, so a row's velocity is
//     c + Yd . u (cost: twice the chain's dofs, not nv);
//  4. warm start from the last step's impulses (same link, contact point within warm_match in
//     the link's frame);
//  5. projected Gauss-Seidel: lambda_n >= 0, the tangent pair clamped to the disc
//     |lambda_t| <= mu lambda_n; stop when the largest impulse change of a sweep is below
//     `tolerance` or the largest velocity change below `velocity_tolerance`;
//     v' = v* + L^-1 D^-1 u;
//  6. penetration beyond `slop`: split impulse (a second, frictionless PGS on a pseudo-velocity
//     targeting erp (depth - slop) / dt, used for the positions only) or Baumgarte (the normal
//     target raised to erp (depth - slop) / dt);
//  7. q' = q (+) dt v' (split impulse: with the pseudo-velocity added).
// On the host backends the result is bit for bit ContactStepper's for SemiImplicitEuler (same
// operations in the same order); for ImplicitFast v* differs by rounding (ContactStepper forms
// v + dt (M~^-1 f), the kernel v + M~^-1 (dt f), as rigid::step does), ~1e-16 relative.
// At most `max_contacts` contacts per instance and step: beyond it the deepest are kept (a new
// contact replaces the shallowest kept one if deeper) and the dropped ones are counted.
#include "kernels/rigid/link.hpp"
#include "kernels/rigid/pgs_contact.hpp"
#include "kernels/rigid/position_correction.hpp"
#include "kernels/rigid/step.hpp"

namespace splatsim::rigid {

// A shape of a model that collides with the ground, prepared on the host.
struct BatchShape {
  int type = 0;  // ShapeType: Sphere, Box, Capsule or Cylinder
  int link = 0;  // model-local link (never -1: world-fixed shapes never touch the ground)
  V3 pos{{0, 0, 0}};     // in the link frame
  M3 Rl{};               // quat_to_mat(shape quat)
  V3 size{{0, 0, 0}};    // model.hpp's convention
  double bound = 0;      // bounding-sphere radius (shape_bound)
  double mu = 0.5;       // friction with the ground (pair rule applied)
};

// Solver settings as the kernel reads them (trivially copyable).
struct GroundSolverParams {
  int iterations = 50;
  double tolerance = 1e-10, velocity_tolerance = 1e-5;
  double margin = 0.005;
  int correction = static_cast<int>(PositionCorrection::SplitImpulse);
  double erp = 0.2, slop = 1e-4;
  double warm_start = 1.0, warm_match = 2e-3;
  int max_contacts = 16;
};

// Per-instance statistics, kGroundStats ints each (a host-mirrored array of ArticulationBatch).
enum GroundStat : int {
  kStatPrevious = 0,     // contacts kept for the next step's warm start
  kStatContacts = 1,     // contacts in the last step
  kStatIterations = 2,   // PGS sweeps of the last step (velocity pass)
  kStatDropped = 3,      // contacts dropped over max_contacts, summed since enabling
  kStatOverflowSteps = 4,// steps in which some were dropped
  kGroundStats = 5
};

// Doubles and ints of one instance's contact buffers (C = max_contacts).
KOKKOS_INLINE_FUNCTION constexpr int ground_work_doubles(int nv, int C) { return 6 * nv + C * (31 + 6 * nv); }
KOKKOS_INLINE_FUNCTION constexpr int ground_work_ints(int nv, int C) { return C * (3 + nv); }

struct GroundWork {
  double *vpre, *u, *up, *x0, *x1, *x2;  // nv each
  double *pt, *local, *W, *c, *bpos, *lam, *prev_local, *prev_imp;  // 3 C each
  double *G;                              // 2 C
  double *depth, *mu, *bvel;              // C each (bvel: normal rows; tangent targets are 0)
  double *Y, *Yd;                         // 3 nv C: contact k at 3 nv k, row e at + e nn[k]
  int *link, *nn, *prev_link;             // C each
  int *idx;                               // nv C: contact k's dofs (ascending) at nv k
  int *stat;                              // kGroundStats
  int nv, C;
};

KOKKOS_INLINE_FUNCTION GroundWork carve_ground_work(double* p, int* ip, int* stat, int nv, int C) {
  GroundWork g;
  g.nv = nv;
  g.C = C;
  g.vpre = p; p += nv;
  g.u = p; p += nv;
  g.up = p; p += nv;
  g.x0 = p; p += nv;
  g.x1 = p; p += nv;
  g.x2 = p; p += nv;
  g.pt = p; p += 3 * C;
  g.local = p; p += 3 * C;
  g.W = p; p += 3 * C;
  g.c = p; p += 3 * C;
  g.bpos = p; p += 3 * C;
  g.lam = p; p += 3 * C;
  g.prev_local = p; p += 3 * C;
  g.prev_imp = p; p += 3 * C;
  g.G = p; p += 2 * C;
  g.depth = p; p += C;
  g.mu = p; p += C;
  g.bvel = p; p += C;
  g.Y = p; p += 3 * nv * C;
  g.Yd = p;
  g.link = ip; ip += C;
  g.nn = ip; ip += C;
  g.prev_link = ip; ip += C;
  g.idx = ip;
  g.stat = stat;
  return g;
}

// ---------------------------------------------------------------- geometry
// ContactStepper's tangent basis (contacts.cpp): t1 = n x a / |n x a|, t2 = n x t1.
KOKKOS_INLINE_FUNCTION void ground_tangents(const V3& n, V3& t1, V3& t2) {
  const V3 a = kmath::abs(n[0]) < 0.577 ? V3{{1, 0, 0}} : (kmath::abs(n[1]) < 0.577 ? V3{{0, 1, 0}} : V3{{0, 0, 1}});
  t1 = cross(n, a);
  t1 = (1.0 / norm(t1)) * t1;
  t2 = cross(n, t1);
}

// Appends a contact, or (full) replaces the shallowest kept one if this one is deeper.
KOKKOS_INLINE_FUNCTION void ground_push(const GroundWork& g, int& nc, int& dropped, int link, const V3& p,
                                        double depth, double mu) {
  int k = nc;
  if (nc >= g.C) {
    ++dropped;
    k = 0;
    for (int j = 1; j < g.C; ++j)
      if (g.depth[j] < g.depth[k]) k = j;
    if (!(depth > g.depth[k])) return;
  } else {
    ++nc;
  }
  g.link[k] = link;
  for (int e = 0; e < 3; ++e) g.pt[3 * k + e] = p[e];
  g.depth[k] = depth;
  g.mu[k] = mu;
}

KOKKOS_INLINE_FUNCTION V3 mat_col(const M3& R, int k) { return V3{{R(0, k), R(1, k), R(2, k)}}; }

// Contacts of one shape (world pose R, x) with the ground; margin as collide_ground's.
KOKKOS_INLINE_FUNCTION void ground_shape_contacts(const BatchShape& s, const M3& R, const V3& x, double margin,
                                                  const GroundWork& g, int& nc, int& dropped) {
  switch (static_cast<ShapeType>(s.type)) {
    case ShapeType::Sphere: {
      const double r = s.size[0], d = r - x[2];
      if (d > -margin) ground_push(g, nc, dropped, s.link, V3{{x[0], x[1], x[2] - r}}, d, s.mu);
      break;
    }
    case ShapeType::Box:
      for (int i = 0; i < 8; ++i) {
        const V3& h = s.size;
        const V3 l{{(i & 1) ? h[0] : -h[0], (i & 2) ? h[1] : -h[1], (i & 4) ? h[2] : -h[2]}};
        const V3 v = x + R * l;
        if (-v[2] > -margin) ground_push(g, nc, dropped, s.link, v, -v[2], s.mu);
      }
      break;
    case ShapeType::Capsule: {
      const V3 a = s.size[1] * mat_col(R, 2);
      const V3 p[2] = {x - a, x + a};
      const int n = s.size[1] > 0 ? 2 : 1;
      for (int i = 0; i < n; ++i) {
        const double r = s.size[0], d = r - p[i][2];
        if (d > -margin) ground_push(g, nc, dropped, s.link, V3{{p[i][0], p[i][1], p[i][2] - r}}, d, s.mu);
      }
      break;
    }
    case ShapeType::Cylinder: {
      const V3 ax = mat_col(R, 2);
      V3 u = V3{{0, 0, -1}} + ax[2] * ax;  // towards the lowest rim point
      u = norm(u) > 1e-9 ? (1.0 / norm(u)) * u : mat_col(R, 0);
      const V3 v = cross(ax, u);
      const double r = s.size[0];
      const V3 dirs[4] = {u, v, -1.0 * u, -1.0 * v};
      for (int si = 0; si < 2; ++si) {
        const double sz = si == 0 ? -1.0 : 1.0;
        const V3 cc = x + (sz * s.size[1]) * ax;
        for (int k = 0; k < 4; ++k) {
          const V3 p = cc + r * dirs[k];
          if (-p[2] > -margin) ground_push(g, nc, dropped, s.link, p, -p[2], s.mu);
        }
      }
      break;
    }
    case ShapeType::Mesh: break;  // never prepared for the kernel (skipped or rejected on the host)
  }
}

// Ground contacts of all shapes at the poses w.st (velocities w.sv from the RNEA pass); returns
// the count (<= C), adds the dropped ones to `dropped`.
KOKKOS_INLINE_FUNCTION int find_ground_contacts(const StepConfig& c, const BatchShape* shapes, int nshapes,
                                                const GroundSolverParams& p, const StepWork& w, const GroundWork& g,
                                                int& dropped) {
  int nc = 0;
  const double gdt = norm(c.gravity) * c.dt;
  for (int i = 0; i < nshapes; ++i) {
    const BatchShape& s = shapes[i];
    const LinkState& ls = w.st[s.link];
    const double* sv = w.sv[s.link];
    const double om = kmath::sqrt(sv[0] * sv[0] + sv[1] * sv[1] + sv[2] * sv[2]);
    const double vo = kmath::sqrt(sv[3] * sv[3] + sv[4] * sv[4] + sv[5] * sv[5]);
    const double span = norm(s.pos) + s.bound;  // as ContactStepper: translation uncapped, rotation within the span
    const double reach = c.dt * (vo + gdt) + kmath::min(c.dt * om * span, 2 * span);
    const double margin = p.margin + reach;
    const M3 R = ls.Rw * s.Rl;
    const V3 x = ls.pw + ls.Rw * s.pos;
    if (x[2] - s.bound > margin) continue;
    ground_shape_contacts(s, R, x, margin, g, nc, dropped);
  }
  return nc;
}

// ---------------------------------------------------------------- rows and solve
// x <- L^-1 D^-1 x (sparse LTDL) or L^-T D^-1 x (dense): ContactStepper::finish_solve.
KOKKOS_INLINE_FUNCTION void ground_finish_solve(const StepConfig& c, const double* LD, double* x) {
  const int nv = c.nv;
  for (int i = 0; i < nv; ++i) x[i] /= LD[i * nv + i];
  if (c.dense) {
    for (int i = nv - 1; i >= 0; --i)
      for (int k = i + 1; k < nv; ++k) x[i] -= LD[k * nv + i] * x[k];
    return;
  }
  for (int i = 0; i < nv; ++i)
    for (int j = c.dof_parent[i]; j >= 0; j = c.dof_parent[j]) x[i] -= LD[i * nv + j] * x[j];
}

// Y, Yd, W, c, G, targets of contact k (ContactStepper::build_rows, ground contacts only).
KOKKOS_INLINE_FUNCTION void ground_build_rows(const StepConfig& c, const GroundSolverParams& p, const StepWork& w,
                                              const GroundWork& g, int k, const double* vstar) {
  const int nv = c.nv;
  const double* LD = w.M;
  const int l = g.link[k];
  int* idx = g.idx + nv * k;
  double *x0 = g.x0, *x1 = g.x1, *x2 = g.x2;
  // The chain's dofs in ascending order (links are topologically ordered); dense: all dofs.
  int nn = 0;
  if (c.dense) {
    nn = nv;
    for (int d = 0; d < nv; ++d) { idx[d] = d; x0[d] = 0; x1[d] = 0; x2[d] = 0; }
  } else {
    for (int j = l; j >= 0; j = c.links[j].parent) nn += c.links[j].nv;
    int pos = nn;
    for (int j = l; j >= 0; j = c.links[j].parent) {
      pos -= c.links[j].nv;
      for (int q = 0; q < c.links[j].nv; ++q) idx[pos + q] = c.links[j].dadr + q;
    }
  }
  g.nn[k] = nn;
  const V3 pt{{g.pt[3 * k], g.pt[3 * k + 1], g.pt[3 * k + 2]}};
  V3 d[3];
  d[0] = V3{{0, 0, 1}};
  ground_tangents(d[0], d[1], d[2]);
  // Point Jacobian columns, projected on the three directions.
  for (int j = l; j >= 0; j = c.links[j].parent) {
    const Link& L = c.links[j];
    const LinkState& s = w.st[j];
    const V3 r = pt - s.pw;
    for (int q = 0; q < L.nv; ++q) {
      const V3 om = s.Rw * V3{{s.S[q][0], s.S[q][1], s.S[q][2]}};
      const V3 v = s.Rw * V3{{s.S[q][3], s.S[q][4], s.S[q][5]}} + cross(om, r);
      const V3 col = V3{{0, 0, 0}} + 1.0 * v;  // ContactStepper accumulates into zeroed columns
      const int dd = L.dadr + q;
      x0[dd] = dot(d[0], col);
      x1[dd] = dot(d[1], col);
      x2[dd] = dot(d[2], col);
    }
  }
  double vn0 = 0, cs[3] = {0, 0, 0};
  for (int q = 0; q < nn; ++q) {
    const int i = idx[q];
    vn0 += x0[i] * g.vpre[i];
    cs[0] += x0[i] * vstar[i];
    cs[1] += x1[i] * vstar[i];
    cs[2] += x2[i] * vstar[i];
  }
  for (int e = 0; e < 3; ++e) g.c[3 * k + e] = cs[e];
  double* xs[3] = {x0, x1, x2};
  if (c.dense) {  // each row: c recomputed (same sum), then L^-1 x
    for (int e = 0; e < 3; ++e) {
      double* x = xs[e];
      double cv = 0;
      for (int q = 0; q < nn; ++q) cv += x[idx[q]] * vstar[idx[q]];
      g.c[3 * k + e] = cv;
      for (int i = 0; i < nv; ++i)
        for (int m = 0; m < i; ++m) x[i] -= LD[i * nv + m] * x[m];
    }
  } else {  // the three rows share the chain: one pass of L^-T over them
    for (int q = nn - 1; q >= 0; --q) {
      const int i = idx[q];
      for (int j = c.dof_parent[i]; j >= 0; j = c.dof_parent[j]) {
        const double lij = LD[i * nv + j];
        x0[j] -= lij * x0[i];
        x1[j] -= lij * x1[i];
        x2[j] -= lij * x2[i];
      }
    }
  }
  double* Y = g.Y + 3 * nv * k;
  double* Yd = g.Yd + 3 * nv * k;
  for (int e = 0; e < 3; ++e) {
    const double* x = xs[e];
    double Wr = 0;
    for (int q = 0; q < nn; ++q) {
      const int i = idx[q];
      const double y = x[i], yd = y / LD[i * nv + i];
      Y[e * nn + q] = y;
      Yd[e * nn + q] = yd;
      Wr += y * yd;
    }
    g.W[3 * k + e] = Wr;
  }
  // Targets (no restitution): speculative gap closes within the step; penetration correction.
  const double depth = g.depth[k];
  double b = 0;
  if (depth < 0) {
    b = depth / c.dt;
  } else if (p.correction == static_cast<int>(PositionCorrection::Baumgarte)) {
    b = kmath::max(b, p.erp / c.dt * kmath::max(depth - p.slop, 0.0));
  }
  g.bvel[k] = b;
  g.bpos[3 * k] = p.correction == static_cast<int>(PositionCorrection::SplitImpulse)
                      ? p.erp / c.dt * kmath::max(depth - p.slop, 0.0)
                      : 0.0;
  g.bpos[3 * k + 1] = 0;
  g.bpos[3 * k + 2] = 0;
  // Coupling of the normal impulse into the tangent velocities: Yd_t . Y_n.
  for (int e = 1; e < 3; ++e) {
    double s = 0;
    for (int q = 0; q < nn; ++q) s += Yd[e * nn + q] * Y[q];
    g.G[2 * k + e - 1] = s;
  }
}

// PGS sweeps over the nc contacts (ContactStepper::pgs without limit rows). friction: the
// velocity pass with targets bvel (normal) and 0 (tangents) from c = J v*; else the split
// pass: normal rows only, c = 0, targets bpos. lam (3 nc) and u (nv) are updated in place.
KOKKOS_INLINE_FUNCTION int ground_pgs(const GroundSolverParams& p, const GroundWork& g, int nc, bool friction,
                                      double* lam, double* u) {
  const int nv = g.nv;
  int it = 0;
  for (; it < p.iterations; ++it) {
    double change = 0, vchange = 0;
    for (int k = 0; k < nc; ++k) {
      const int r = 3 * k;
      const double zero[3] = {0, 0, 0};
      const double b[3] = {friction ? g.bvel[k] : g.bpos[r], 0.0, 0.0};  // tangent targets are 0
      pgs_contact_update(g.nn[k], g.idx + nv * k, g.Y + 3 * nv * k, g.Yd + 3 * nv * k, g.W + r, g.G + 2 * k,
                         friction ? g.c + r : zero, b, g.mu[k], friction, lam + r, u, change, vchange);
    }
    if (change < p.tolerance || vchange < p.velocity_tolerance) { ++it; break; }
  }
  return it;
}

// One step with ground contacts (see the header comment). Integrator: SemiImplicitEuler or
// ImplicitFast (the host checks). Returns false if M (M~) was not positive definite; qpos/qvel
// are then untouched but for qvel's free update (the caller restores its copy).
KOKKOS_INLINE_FUNCTION bool ground_contact_step(const StepConfig& c, const BatchShape* shapes, int nshapes,
                                                const GroundSolverParams& p, double* qpos, double* qvel,
                                                const StepWork& w, const GroundWork& g) {
  const double h = c.dt;
  const int nv = c.nv;
  // 1. free velocity, rigid::step's arithmetic.
  for (int i = 0; i < nv; ++i) g.vpre[i] = qvel[i];
  if (!free_velocity_update(c, qpos, qvel, w)) return false;
  // 2. contacts at q.
  int dropped = 0;
  const int nc = find_ground_contacts(c, shapes, nshapes, p, w, g, dropped);
  g.stat[kStatContacts] = nc;
  g.stat[kStatDropped] += dropped;
  if (dropped > 0) ++g.stat[kStatOverflowSteps];
  if (nc == 0) {
    g.stat[kStatPrevious] = 0;
    g.stat[kStatIterations] = 0;
    integrate_qpos(c.links, c.n, qpos, qvel, h);
    return true;
  }
  // 3. rows, warm start.
  for (int k = 0; k < nc; ++k) ground_build_rows(c, p, w, g, k, qvel);
  for (int i = 0; i < nv; ++i) { g.u[i] = 0; g.up[i] = 0; }
  const int nprev = g.stat[kStatPrevious];
  for (int k = 0; k < nc; ++k) {
    const LinkState& ls = w.st[g.link[k]];
    const V3 pt{{g.pt[3 * k], g.pt[3 * k + 1], g.pt[3 * k + 2]}};
    const V3 loc = mtv(ls.Rw, pt - ls.pw);
    for (int e = 0; e < 3; ++e) { g.local[3 * k + e] = loc[e]; g.lam[3 * k + e] = 0; }
  }
  if (p.warm_start > 0)
    for (int k = 0; k < nc; ++k) {
      const V3 loc{{g.local[3 * k], g.local[3 * k + 1], g.local[3 * k + 2]}};
      for (int o = 0; o < nprev; ++o) {
        const V3 pl{{g.prev_local[3 * o], g.prev_local[3 * o + 1], g.prev_local[3 * o + 2]}};
        if (g.prev_link[o] != g.link[k] || norm(pl - loc) > p.warm_match) continue;
        const int nn = g.nn[k];
        const int* idx = g.idx + nv * k;
        const double* Y = g.Y + 3 * nv * k;
        for (int e = 0; e < 3; ++e) {
          const double lv = p.warm_start * g.prev_imp[3 * o + e];
          g.lam[3 * k + e] = lv;
          for (int q = 0; q < nn; ++q) g.u[idx[q]] += Y[e * nn + q] * lv;
        }
        break;
      }
    }
  // 4. PGS with friction; impulses kept for the next step's warm start.
  g.stat[kStatIterations] = ground_pgs(p, g, nc, true, g.lam, g.u);
  for (int k = 0; k < nc; ++k) {
    g.prev_link[k] = g.link[k];
    for (int e = 0; e < 3; ++e) {
      g.prev_imp[3 * k + e] = g.lam[3 * k + e];
      g.prev_local[3 * k + e] = g.local[3 * k + e];
    }
  }
  g.stat[kStatPrevious] = nc;
  ground_finish_solve(c, w.M, g.u);
  for (int i = 0; i < nv; ++i) qvel[i] += g.u[i];
  // 5. split impulse (pseudo-velocity for the positions only), then positions.
  bool split = false;
  if (p.correction == static_cast<int>(PositionCorrection::SplitImpulse))
    for (int r = 0; r < 3 * nc; ++r) split = split || g.bpos[r] > 0;
  if (split) {
    for (int r = 0; r < 3 * nc; ++r) g.lam[r] = 0;
    ground_pgs(p, g, nc, false, g.lam, g.up);
    ground_finish_solve(c, w.M, g.up);
    for (int i = 0; i < nv; ++i) g.up[i] += qvel[i];
    integrate_qpos(c.links, c.n, qpos, g.up, h);
  } else {
    integrate_qpos(c.links, c.n, qpos, qvel, h);
  }
  return true;
}

}  // namespace splatsim::rigid
