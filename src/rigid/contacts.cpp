#include "rigid/contacts.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "common/errors.hpp"
#include "kernels/rigid/pgs_contact.hpp"

namespace splatsim::rigid {

namespace {

void tangents(const V3& n, V3& t1, V3& t2) {
  const V3 a = std::abs(n[0]) < 0.577 ? V3{{1, 0, 0}} : (std::abs(n[1]) < 0.577 ? V3{{0, 1, 0}} : V3{{0, 0, 1}});
  t1 = cross(n, a);
  t1 = (1.0 / norm(t1)) * t1;
  t2 = cross(n, t1);
}

void check_size(const char* what, std::size_t got, std::size_t want) {
  if (got != want)
    throw InputError(std::string("rigid contacts: ") + what + " has " + std::to_string(got) +
                     " entries, model needs " + std::to_string(want));
}

// Pair friction: the larger given one (MuJoCo), the default where neither is given.
double pair_friction(double a, double b, double def) {
  if (a < 0 && b < 0) return def;
  return std::max(a, b);
}

bool bitmasks_meet(unsigned ta, unsigned aa, unsigned tb, unsigned ab) { return (ta & ab) || (tb & aa); }

void check_shapes(const ArticulationModel& m, const std::vector<CollisionShape>& shapes) {
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const CollisionShape& s = shapes[i];
    const std::string who = "rigid contacts: shape " + std::to_string(i);
    if (s.link < -1 || s.link >= m.nlinks()) throw InputError(who + ": link index " + std::to_string(s.link) + " out of range");
    if (s.type == ShapeType::Mesh && (s.mesh < 0 || s.mesh >= static_cast<int>(m.meshes.size())))
      throw InputError(who + ": mesh index " + std::to_string(s.mesh) + " out of range");
    if (s.type == ShapeType::Mesh && shape_collides(s) && m.meshes[s.mesh].vertices.empty())
      throw InputError(who + ": mesh '" + m.meshes[s.mesh].file + "' has no vertices (not loaded)");
  }
}

// Narrow phase over the given pairs, the ground and the static colliders.
void gather(const ArticulationModel& m, const std::vector<CollisionShape>& shapes, const std::vector<LinkState>& st,
            const ContactParams& p, const std::vector<std::array<int, 2>>& pairs, const std::vector<HostSdf>& mesh_sdf,
            const std::vector<double>& bounds, const std::vector<StaticSdf>& statics, std::vector<WorldShape>& ws,
            std::vector<Contact>& out, const double* reach = nullptr) {
  // Per-shape detection margin: the speculative margin plus how far the shape may move this step.
  auto margin = [&](std::size_t i) { return p.margin + (reach ? reach[i] : 0.0); };
  out.clear();
  ws.resize(shapes.size());
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const CollisionShape& s = shapes[i];
    WorldShape& w = ws[i];
    w.s = &s;
    const M3 Rl = quat_to_mat(s.quat);
    if (s.link >= 0) {
      w.R = st[s.link].Rw * Rl;
      w.c = st[s.link].pw + st[s.link].Rw * s.pos;
    } else {
      w.R = Rl;
      w.c = s.pos;
    }
    w.bound = bounds[i];
    if (s.type == ShapeType::Mesh) {
      w.mesh = &m.meshes[s.mesh];
      w.sdf = mesh_sdf[s.mesh];
    }
  }
  if (p.ground)
    for (std::size_t i = 0; i < ws.size(); ++i) {
      const WorldShape& w = ws[i];
      if (w.s->link < 0 || !bitmasks_meet(w.s->contype, w.s->conaffinity, m.ground.contype, m.ground.conaffinity))
        continue;
      if (w.c[2] - w.bound > margin(i)) continue;
      collide_ground(w, margin(i), pair_friction(w.s->friction, m.ground.friction, p.friction), out);
    }
  for (const auto& pr : pairs) {
    const WorldShape &A = ws[pr[0]], &B = ws[pr[1]];
    const V3 d = A.c - B.c;
    const double mg = margin(pr[0]) + margin(pr[1]) - p.margin, r = A.bound + B.bound + mg;
    if (dot(d, d) > r * r) continue;
    collide_shapes(A, B, mg, pair_friction(A.s->friction, B.s->friction, p.friction), out);
  }
  for (const StaticSdf& sc : statics)
    for (std::size_t i = 0; i < ws.size(); ++i) {
      const WorldShape& w = ws[i];
      if (w.s->link < 0 || !bitmasks_meet(w.s->contype, w.s->conaffinity, sc.contype, sc.conaffinity)) continue;
      collide_static(w, sc.sdf, margin(i), pair_friction(w.s->friction, sc.friction, p.friction), out);
    }
  for (Contact& c : out)
    if (c.link_a < 0) {  // keep link_a a moving link (the solver and warm start use its frame)
      std::swap(c.link_a, c.link_b);
      c.normal = -1.0 * c.normal;
    }
}

std::vector<HostSdf> mesh_samplers(const ArticulationModel& m, const std::vector<CollisionShape>& shapes) {
  std::vector<HostSdf> s(m.meshes.size());
  std::vector<char> used(m.meshes.size(), 0);
  for (const CollisionShape& c : shapes)
    if (c.type == ShapeType::Mesh && shape_collides(c) && !used[c.mesh]) {  // visual-only: no SDF
      used[c.mesh] = 1;
      s[c.mesh] = mesh_sampler(m.meshes[c.mesh]);
    }
  return s;
}

std::vector<double> shape_bounds(const ArticulationModel& m, const std::vector<CollisionShape>& shapes) {
  std::vector<double> b(shapes.size());
  for (std::size_t i = 0; i < shapes.size(); ++i)
    b[i] = shape_bound(shapes[i], shapes[i].type == ShapeType::Mesh ? &m.meshes[shapes[i].mesh] : nullptr);
  return b;
}

double seconds_since(std::chrono::steady_clock::time_point& t) {
  const auto now = std::chrono::steady_clock::now();
  const double s = std::chrono::duration<double>(now - t).count();
  t = now;
  return s;
}

}  // namespace

std::vector<std::array<int, 2>> collision_pairs(const ArticulationModel& m, const std::vector<CollisionShape>& shapes,
                                                const ContactParams& p) {
  check_shapes(m, shapes);
  // Weld bodies (MuJoCo's body_weldid): a body whose links are all Fixed moves with its parent.
  const int nb = std::max(m.nbodies(), 1);
  std::vector<int> parent(nb, 0), weld(nb, 0);
  std::vector<char> seen(nb, 0), moving(nb, 0);
  for (const Link& L : m.links) {
    if (L.body < 0 || L.body >= nb) continue;
    if (!seen[L.body]) {
      seen[L.body] = 1;
      parent[L.body] = L.parent >= 0 ? m.links[L.parent].body : 0;
    }
    if (L.type != JointType::Fixed) moving[L.body] = 1;
  }
  for (int b = 1; b < nb; ++b) weld[b] = moving[b] ? b : weld[parent[b]];  // parents come first
  auto body_of = [&](int link) { return link >= 0 ? m.links[link].body : 0; };
  std::vector<std::array<int, 2>> out;
  for (std::size_t i = 0; i < shapes.size(); ++i)
    for (std::size_t j = i + 1; j < shapes.size(); ++j) {
      const CollisionShape &a = shapes[i], &b = shapes[j];
      if (a.link == b.link) continue;
      if (!p.self_collision && a.group == b.group && a.link >= 0 && b.link >= 0) continue;  // within one articulation
      if (!bitmasks_meet(a.contype, a.conaffinity, b.contype, b.conaffinity)) continue;
      const int ba = body_of(a.link), bb = body_of(b.link), wa = weld[ba], wb = weld[bb];
      if (wa == wb) continue;
      if (p.filter_parent && wa != 0 && wb != 0 && (wa == weld[parent[wb]] || wb == weld[parent[wa]])) continue;
      if (p.filter_base && a.group == b.group && (a.link < 0) != (b.link < 0)) {
        const Link& L = m.links[a.link < 0 ? b.link : a.link];
        const bool jointed = L.type == JointType::Hinge || L.type == JointType::Slide || L.type == JointType::Ball;
        if (jointed && weld[parent[a.link < 0 ? wb : wa]] == 0) continue;
      }
      bool excluded = false;
      for (const auto& e : m.contact_excludes)
        excluded = excluded || (e[0] == ba && e[1] == bb) || (e[0] == bb && e[1] == ba);
      if (excluded) continue;
      out.push_back({static_cast<int>(i), static_cast<int>(j)});
    }
  return out;
}

void find_contacts(const ArticulationModel& m, const std::vector<CollisionShape>& shapes,
                   const std::vector<LinkState>& st, const ContactParams& p, std::vector<Contact>& out,
                   const std::vector<StaticSdf>& statics) {
  const auto pairs = collision_pairs(m, shapes, p);
  std::vector<WorldShape> ws;
  gather(m, shapes, st, p, pairs, mesh_samplers(m, shapes), shape_bounds(m, shapes), statics, ws, out);
}

void point_jacobian(const ArticulationModel& m, const std::vector<LinkState>& st, int link, const V3& p,
                    double* Jp) {
  const int nv = m.nv;
  for (int i = 0; i < 3 * nv; ++i) Jp[i] = 0;
  for (int j = link; j >= 0; j = m.links[j].parent) {
    const Link& L = m.links[j];
    const LinkState& s = st[j];
    const V3 r = p - s.pw;
    for (int k = 0; k < L.nv; ++k) {
      const V3 w = s.Rw * V3{{s.S[k][0], s.S[k][1], s.S[k][2]}};
      const V3 v = s.Rw * V3{{s.S[k][3], s.S[k][4], s.S[k][5]}} + cross(w, r);
      for (int q = 0; q < 3; ++q) Jp[q * nv + L.dadr + k] = v[q];
    }
  }
}

M3 box_inertia(double mass, const V3& h) {
  return diag3(mass / 3 * (h[1] * h[1] + h[2] * h[2]), mass / 3 * (h[0] * h[0] + h[2] * h[2]),
               mass / 3 * (h[0] * h[0] + h[1] * h[1]));
}

Link free_box_link(double mass, const V3& half) {
  Link L;
  L.type = JointType::Free;
  L.mass = mass;
  L.inertia = box_inertia(mass, half);
  return L;
}

ContactStepper::ContactStepper(const ArticulationModel& m, std::vector<CollisionShape> s, ContactParams p)
    : params(p), dt(m.timestep), shapes(std::move(s)), model_(m) {
  init();
}

ContactStepper::ContactStepper(const ArticulationModel& m, ContactParams p)
    : params(p), dt(m.timestep), shapes(m.shapes), model_(m) {
  init();
}

void ContactStepper::init() {
  const std::size_t n = model_.links.size(), nv = model_.nv;
  tau.assign(nv, 0.0);
  fext.assign(6 * n, 0.0);
  pd.assign(nv, PdController{});
  dof_parent_.assign(nv, -1);
  dof_parents(model_.links.data(), model_.nlinks(), dof_parent_.data());
  st_.resize(n);
  buf_.assign(18 * n + 36 * n + nv * nv + 4 * nv, 0.0);
  check_shapes(model_, shapes);
  bake_shape_meshes(model_, shapes);  // meshes of colliding shapes only
  mesh_sdf_ = mesh_samplers(model_, shapes);
  col3_.assign(nv, V3{{0, 0, 0}});
  mark_.assign(nv, 0);
}

// Half of the solve with the factorised M: Y = L^-T x (sparse LTDL, M = L^T D L: touches only
// the dofs in nz, which must be closed under ancestors) or L^-1 x (dense, M = L D L^T).
void ContactStepper::half_solve(double* x, const std::vector<int>& nz) const {
  const int nv = model_.nv;
  const double* LD = buf_.data() + 54 * model_.nlinks();  // w.M
  if (dense) {
    for (int i = 0; i < nv; ++i)
      for (int k = 0; k < i; ++k) x[i] -= LD[i * nv + k] * x[k];
    return;
  }
  for (auto it = nz.rbegin(); it != nz.rend(); ++it) {  // descending: children before parents
    const int i = *it;
    for (int j = dof_parent_[i]; j >= 0; j = dof_parent_[j]) x[j] -= LD[i * nv + j] * x[i];
  }
}

// The other half: x <- L^-1 D^-1 x (sparse) or L^-T D^-1 x (dense).
void ContactStepper::finish_solve(double* x) const {
  const int nv = model_.nv;
  const double* LD = buf_.data() + 54 * model_.nlinks();
  for (int i = 0; i < nv; ++i) x[i] /= LD[i * nv + i];
  if (dense) {
    for (int i = nv - 1; i >= 0; --i)
      for (int k = i + 1; k < nv; ++k) x[i] -= LD[k * nv + i] * x[k];
    return;
  }
  for (int i = 0; i < nv; ++i)
    for (int j = dof_parent_[i]; j >= 0; j = dof_parent_[j]) x[i] -= LD[i * nv + j] * x[j];
}

void ContactStepper::build_rows(const double* vpre, const double* vstar) {
  const int nv = model_.nv, nc = static_cast<int>(contacts_.size()), nl = static_cast<int>(limits_.size());
  const int rows = 3 * nc + nl;
  const double* LD = buf_.data() + 54 * model_.nlinks();
  W_.assign(rows, 0.0);
  G_.assign(2 * nc, 0.0);
  c_.assign(rows, 0.0);
  bvel_.assign(rows, 0.0);
  bpos_.assign(rows, 0.0);
  rbeg_.assign(rows + 1, 0);
  rnz_.clear();
  Y_.clear();
  Yd_.clear();
  thread_local std::vector<int> nz;
  thread_local std::vector<double> x, x1, x2;
  x.assign(nv, 0.0);
  x1.assign(nv, 0.0);
  x2.assign(nv, 0.0);
  auto mark = [&](int d) {
    if (!mark_[d]) { mark_[d] = 1; nz.push_back(d); }
  };
  // Point Jacobian columns (world 3-vectors per dof) of link `l` at p, added with sign sg.
  auto chain = [&](int l, const V3& p, double sg) {
    for (int j = l; j >= 0; j = model_.links[j].parent) {
      const Link& L = model_.links[j];
      const LinkState& s = st_[j];
      const V3 r = p - s.pw;
      for (int k = 0; k < L.nv; ++k) {
        const V3 om = s.Rw * V3{{s.S[k][0], s.S[k][1], s.S[k][2]}};
        const V3 v = s.Rw * V3{{s.S[k][3], s.S[k][4], s.S[k][5]}} + cross(om, r);
        const int d = L.dadr + k;
        col3_[d] = col3_[d] + sg * v;
        mark(d);
      }
    }
  };
  auto sort_nz = [&]() {
    if (dense) {
      for (int d = 0; d < nv; ++d) mark(d);
    }
    std::sort(nz.begin(), nz.end());
  };
  // Row r from the dense J in x (non-zero on nz only): c = J v*, then Y = half_solve(J), packed.
  // `solved`: x holds Y already and c_[r] is set (the contacts' fused solve).
  auto finish_row = [&](int r, bool solved) {
    if (!solved) {
      double cv = 0;
      for (int d : nz) cv += x[d] * vstar[d];
      c_[r] = cv;
      half_solve(x.data(), nz);
    }
    double W = 0;
    for (int d : nz) {
      const double y = x[d], yd = y / LD[d * nv + d];
      rnz_.push_back(d);
      Y_.push_back(y);
      Yd_.push_back(yd);
      W += y * yd;
      x[d] = 0;
    }
    W_[r] = W;
    rbeg_[r + 1] = static_cast<int>(rnz_.size());
  };
  auto target = [&](int r, double depth, double vn0, bool bounce) {
    double b = 0;
    if (depth < 0) {
      b = depth / dt;  // speculative: the gap may close within this step
      // Reaches the surface within this step and bounces: bounce now (error below the margin).
      if (bounce && params.restitution > 0 && vn0 < -params.restitution_threshold && vn0 < b)
        b = -params.restitution * vn0;
    } else {
      if (bounce && vn0 < -params.restitution_threshold) b = -params.restitution * vn0;
      if (params.correction == PositionCorrection::Baumgarte)
        b = std::max(b, params.erp / dt * std::max(depth - params.slop, 0.0));
    }
    bvel_[r] = b;
    if (params.correction == PositionCorrection::SplitImpulse)
      bpos_[r] = params.erp / dt * std::max(depth - params.slop, 0.0);
  };
  for (int k = 0; k < nc; ++k) {
    const Contact& ct = contacts_[k];
    V3 d[3];
    d[0] = ct.normal;
    tangents(ct.normal, d[1], d[2]);
    nz.clear();
    if (ct.link_a >= 0) chain(ct.link_a, ct.point, 1.0);
    if (ct.link_b >= 0) chain(ct.link_b, ct.point, -1.0);
    sort_nz();
    double vn0 = 0, cs[3] = {0, 0, 0};
    for (int i : nz) {
      x[i] = dot(d[0], col3_[i]);
      x1[i] = dot(d[1], col3_[i]);
      x2[i] = dot(d[2], col3_[i]);
      vn0 += x[i] * vpre[i];
      cs[0] += x[i] * vstar[i];
      cs[1] += x1[i] * vstar[i];
      cs[2] += x2[i] * vstar[i];
    }
    for (int e = 0; e < 3; ++e) c_[3 * k + e] = cs[e];
    if (!dense) {  // the three rows share nz: one pass of L^-T over them (as half_solve)
      for (auto it = nz.rbegin(); it != nz.rend(); ++it) {
        const int i = *it;
        for (int j = dof_parent_[i]; j >= 0; j = dof_parent_[j]) {
          const double l = LD[i * nv + j];
          x[j] -= l * x[i];
          x1[j] -= l * x1[i];
          x2[j] -= l * x2[i];
        }
      }
    }
    finish_row(3 * k, !dense);
    std::swap(x, x1);
    finish_row(3 * k + 1, !dense);
    std::swap(x, x2);
    finish_row(3 * k + 2, !dense);
    std::swap(x, x2);
    std::swap(x, x1);
    for (int i : nz) { col3_[i] = V3{{0, 0, 0}}; mark_[i] = 0; }
    target(3 * k, ct.depth, vn0, true);
    // Coupling of the normal impulse into the tangent rows' velocities: Yd_t . Y_n.
    const int q0 = rbeg_[3 * k], nn = rbeg_[3 * k + 1] - q0;
    for (int e = 1; e < 3; ++e) {
      double g = 0;
      for (int q = 0; q < nn; ++q) g += Yd_[q0 + e * nn + q] * Y_[q0 + q];
      G_[2 * k + e - 1] = g;
    }
  }
  for (int l = 0; l < nl; ++l) {
    const JointLimit& L = limits_[l];
    const int r = 3 * nc + l;
    nz.clear();
    for (int j = L.link; j >= 0; j = model_.links[j].parent)  // Y fills the ancestors of the dof
      for (int k = 0; k < model_.links[j].nv; ++k) mark(model_.links[j].dadr + k);
    sort_nz();
    for (int k = 0; k < L.ndof; ++k) x[L.dof + k] = L.J[k];
    finish_row(r, false);
    for (int i : nz) mark_[i] = 0;
    target(r, -L.gap, 0.0, false);
  }
}

// PGS in the factor's half space: J_r v = c_r + Yd_r . u with u = sum_s Y_s lambda_s, so each
// row costs twice its non-zeros (the chains of its links), not nv; v = v* + finish_solve(u).
int ContactStepper::pgs(const std::vector<double>& c, const std::vector<double>& b, bool friction,
                        std::vector<double>& lam, double* u) {
  const int nc = static_cast<int>(contacts_.size()), nl = static_cast<int>(limits_.size());
  auto rowdot = [&](int r) {
    double t = c[r];
    for (int q = rbeg_[r]; q < rbeg_[r + 1]; ++q) t += Yd_[q] * u[rnz_[q]];
    return t;
  };
  auto apply = [&](int r, double dl) {
    for (int q = rbeg_[r]; q < rbeg_[r + 1]; ++q) u[rnz_[q]] += Y_[q] * dl;
  };
  int it = 0;
  for (; it < params.iterations; ++it) {
    double change = 0, vchange = 0;
    for (int k = 0; k < nc; ++k) {
      // The contact's three rows share their dofs: one fused pass (kernels/rigid/pgs_contact.hpp).
      const int r = 3 * k, q0 = rbeg_[r], nn = rbeg_[r + 1] - q0;
      pgs_contact_update(nn, &rnz_[q0], &Y_[q0], &Yd_[q0], &W_[r], &G_[2 * k], &c[r], &b[r], contacts_[k].friction,
                         friction, &lam[r], u, change, vchange);
    }
    for (int l = 0; l < nl; ++l) {
      const int r = 3 * nc + l;
      if (W_[r] <= 0) continue;
      const double ln = std::max(0.0, lam[r] + (b[r] - rowdot(r)) / W_[r]), dl = ln - lam[r];
      lam[r] = ln;
      if (dl != 0) apply(r, dl);
      change = std::max(change, std::abs(dl));
      vchange = std::max(vchange, std::abs(dl) * W_[r]);
    }
    if (change < params.tolerance || vchange < params.velocity_tolerance) { ++it; break; }
  }
  return it;
}

bool ContactStepper::step(std::vector<double>& qpos, std::vector<double>& qvel) {
  const int n = model_.nlinks(), nv = model_.nv;
  check_size("qpos", qpos.size(), model_.nq);
  check_size("qvel", qvel.size(), nv);
  check_size("tau", tau.size(), nv);
  check_size("fext", fext.size(), 6 * static_cast<std::size_t>(n));
  check_size("pd", pd.size(), nv);
  if (integrator != Integrator::SemiImplicitEuler && integrator != Integrator::ImplicitFast)
    throw InputError("rigid contacts: ContactStepper integrates with SemiImplicitEuler or ImplicitFast only");
  auto clock = std::chrono::steady_clock::now();
  StepConfig c;
  c.links = model_.links.data();
  c.n = n;
  c.nq = model_.nq;
  c.nv = nv;
  c.gravity = model_.gravity;
  c.dt = dt;
  c.integrator = integrator;
  c.dense = dense;
  c.dof_parent = dof_parent_.data();
  c.tau = tau.data();
  c.fext = fext.data();
  c.pd = pd.data();
  double* p = buf_.data();
  StepWork w{};
  w.st = st_.data();
  w.sv = reinterpret_cast<double(*)[6]>(p); p += 18 * n;
  w.Ic = p; p += 36 * n;
  w.M = p; p += nv * nv;  // half_solve / finish_solve read the factor here (offset 54 n)
  w.f = p; p += nv;
  double* vpre = p; p += nv;
  double* u = p; p += nv;
  double* up = p;
  // 1. unconstrained velocity update.
  generalized_force(c, qpos.data(), qvel.data(), w, w.f);
  for (int i = 0; i < nv; ++i) vpre[i] = qvel[i];
  if (integrator == Integrator::ImplicitFast) {
    for (const Link& L : model_.links)  // springs at q + dt v', linearised (integrator.hpp)
      if (L.type == JointType::Hinge || L.type == JointType::Slide)
        w.f[L.dadr] -= dt * (L.stiffness + pd[L.dadr].kp) * qvel[L.dadr];
    if (!factor_mass(c, w, dt, dt * dt, false)) return false;
  } else if (!factor_mass(c, w, euler_implicit_damping ? dt : 0.0, 0, true)) {
    return false;
  }
  solve_mass(c, w, w.f);
  for (int i = 0; i < nv; ++i) qvel[i] += dt * w.f[i];
  if (profile) timing_.dynamics += seconds_since(clock);
  // 2. contacts and limits at q.
  if (pairs_for_ != shapes.size() || pairs_parent_ != params.filter_parent || pairs_self_ != params.self_collision ||
      pairs_base_ != params.filter_base) {
    pairs_ = collision_pairs(model_, shapes, params);
    bounds_ = shape_bounds(model_, shapes);
    if (mesh_sdf_.size() != model_.meshes.size()) mesh_sdf_ = mesh_samplers(model_, shapes);
    pairs_for_ = shapes.size();
    pairs_parent_ = params.filter_parent;
    pairs_self_ = params.self_collision;
    pairs_base_ = params.filter_base;
  }
  // How far each shape can move this step (link velocities from the RNEA pass, plus gravity):
  // contacts that close within the step are found however fast the shape moves, so it cannot
  // cross an obstacle thinner than its travel (speculative contacts, not capped; the guard of
  // the scene solver bounds the speed). Rotation moves a point at most across the shape's span.
  reach_.assign(shapes.size(), 0.0);
  const double g = norm(model_.gravity) * dt;
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const CollisionShape& sh = shapes[i];
    if (sh.link < 0) continue;
    const double* sv = w.sv[sh.link];
    const double om = std::sqrt(sv[0] * sv[0] + sv[1] * sv[1] + sv[2] * sv[2]);
    const double vo = std::sqrt(sv[3] * sv[3] + sv[4] * sv[4] + sv[5] * sv[5]);
    const double span = norm(sh.pos) + bounds_[i];
    reach_[i] = dt * (vo + g) + std::min(dt * om * span, 2 * span);
  }
  gather(model_, shapes, st_, params, pairs_, mesh_sdf_, bounds_, statics, ws_, contacts_, reach_.data());
  if (params.limits) find_limits(model_, qpos.data(), qvel.data(), dt, params.limit_margin, limits_);
  else limits_.clear();
  const int nc = static_cast<int>(contacts_.size()), nl = static_cast<int>(limits_.size()), rows = 3 * nc + nl;
  if (profile) timing_.collision += seconds_since(clock);
  // 3. rows, targets, warm start from matching contacts / limits of the last step.
  build_rows(vpre, qvel.data());
  lam_.assign(rows, 0.0);
  for (int i = 0; i < nv; ++i) { u[i] = 0; up[i] = 0; }
  local_.resize(nc);
  auto warm = [&](int r, double l) {
    lam_[r] = l;
    for (int q = rbeg_[r]; q < rbeg_[r + 1]; ++q) u[rnz_[q]] += Y_[q] * l;
  };
  for (int k = 0; k < nc; ++k) {
    const Contact& ct = contacts_[k];
    local_[k] = mtv(st_[ct.link_a].Rw, ct.point - st_[ct.link_a].pw);
    if (params.warm_start <= 0) continue;
    for (std::size_t o = 0; o < previous_.size(); ++o) {
      const Contact& pc = previous_[o];
      if (pc.link_a != ct.link_a || pc.link_b != ct.link_b || norm(previous_local_[o] - local_[k]) > params.warm_match ||
          dot(pc.normal, ct.normal) < 0.99)
        continue;
      for (int e = 0; e < 3; ++e) warm(3 * k + e, params.warm_start * pc.impulse[e]);
      break;
    }
  }
  if (params.warm_start > 0)
    for (int l = 0; l < nl; ++l)
      for (const JointLimit& pl : previous_limits_)
        if (pl.link == limits_[l].link && pl.side == limits_[l].side) {
          warm(3 * nc + l, params.warm_start * pl.impulse);
          break;
        }
  if (profile) timing_.rows += seconds_since(clock);
  // 4. PGS with friction, then split impulse: a pseudo-velocity that removes penetration, not kept.
  iterations_ = rows ? pgs(c_, bvel_, true, lam_, u) : 0;
  for (int k = 0; k < nc; ++k)
    for (int e = 0; e < 3; ++e) contacts_[k].impulse[e] = lam_[3 * k + e];
  for (int l = 0; l < nl; ++l) limits_[l].impulse = lam_[3 * nc + l];
  previous_ = contacts_;
  previous_local_ = local_;
  previous_limits_ = limits_;
  if (rows) {
    finish_solve(u);
    for (int i = 0; i < nv; ++i) qvel[i] += u[i];
  }
  bool split = false;
  if (rows && params.correction == PositionCorrection::SplitImpulse) {
    for (int r = 0; r < rows; ++r) split = split || bpos_[r] > 0;
    if (split) {
      lam_.assign(rows, 0.0);
      zero_.assign(rows, 0.0);
      pgs(zero_, bpos_, false, lam_, up);
      finish_solve(up);
    }
  }
  if (profile) timing_.solve += seconds_since(clock);
  // 5. positions (with the split-impulse pseudo-velocity, which is not kept).
  if (split) {
    for (int i = 0; i < nv; ++i) up[i] += qvel[i];
    integrate_qpos(c.links, n, qpos.data(), up, dt);
  } else {
    integrate_qpos(c.links, n, qpos.data(), qvel.data(), dt);
  }
  if (profile) {
    timing_.integrate += seconds_since(clock);
    ++timing_.steps;
  }
  return true;
}

}  // namespace splatsim::rigid
