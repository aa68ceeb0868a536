#include "rigid/contacts.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "common/errors.hpp"

namespace splatsim::rigid {

namespace {

struct WorldShape {
  const CollisionShape* s;
  V3 c;
  M3 R;
};

V3 col(const M3& R, int k) { return V3{{R(0, k), R(1, k), R(2, k)}}; }

void push(std::vector<Contact>& out, int a, int b, const V3& p, const V3& n, double depth, double mu) {
  Contact c;
  c.link_a = a;
  c.link_b = b;
  c.point = p;
  c.normal = n;
  c.depth = depth;
  c.friction = mu;
  out.push_back(c);
}

V3 box_vertex(const WorldShape& w, int i) {
  const V3& h = w.s->size;
  const V3 l{{(i & 1) ? h[0] : -h[0], (i & 2) ? h[1] : -h[1], (i & 4) ? h[2] : -h[2]}};
  return w.c + w.R * l;
}

// Box-box on the six face axes; normal from B to A.
void box_box(const WorldShape& A, const WorldShape& B, double margin, double mu, std::vector<Contact>& out) {
  const V3 d = A.c - B.c;
  double best = std::numeric_limits<double>::infinity();
  int axis = -1;
  V3 n{{0, 0, 1}};
  for (int ax = 0; ax < 6; ++ax) {
    const V3 u = ax < 3 ? col(A.R, ax) : col(B.R, ax - 3);
    double ra = 0, rb = 0;
    for (int k = 0; k < 3; ++k) {
      ra += A.s->size[k] * std::abs(dot(col(A.R, k), u));
      rb += B.s->size[k] * std::abs(dot(col(B.R, k), u));
    }
    const double s = dot(d, u);
    const double o = ra + rb - std::abs(s);
    if (o < -margin) return;
    if (o < best - 1e-12) {
      best = o;
      axis = ax;
      n = s >= 0 ? u : -1.0 * u;
    }
  }
  const bool refA = axis < 3;
  const WorldShape& Rf = refA ? A : B;
  const WorldShape& In = refA ? B : A;
  const V3 nr = refA ? -1.0 * n : n;  // outward normal of the reference face, towards In
  const int j = refA ? axis : axis - 3;
  const double sg = dot(col(Rf.R, j), nr) >= 0 ? 1.0 : -1.0;
  // Incident face: the face of In most anti-parallel to nr; clipped (Sutherland-Hodgman)
  // against the side planes of the reference face, in the reference box's frame.
  int fm = 0;
  double fs = 1, best_d = 2;
  for (int k = 0; k < 3; ++k)
    for (double sgn : {1.0, -1.0}) {
      const double dd = sgn * dot(col(In.R, k), nr);
      if (dd < best_d) { best_d = dd; fm = k; fs = sgn; }
    }
  const int u1 = (fm + 1) % 3, u2 = (fm + 2) % 3;
  const double cyc[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  V3 poly[16], tmp[16];
  int np = 4;
  for (int i = 0; i < 4; ++i) {
    V3 l{{0, 0, 0}};
    l[fm] = fs * In.s->size[fm];
    l[u1] = cyc[i][0] * In.s->size[u1];
    l[u2] = cyc[i][1] * In.s->size[u2];
    poly[i] = mtv(Rf.R, In.c + In.R * l - Rf.c);
  }
  for (int k = 0; k < 3; ++k) {
    if (k == j) continue;
    for (double sgn : {1.0, -1.0}) {  // keep sgn * x_k <= h_k
      const double hk = Rf.s->size[k];
      int nt = 0;
      for (int i = 0; i < np; ++i) {
        const V3& P = poly[i];
        const V3& Q = poly[(i + 1) % np];
        const double dp = sgn * P[k] - hk, dq = sgn * Q[k] - hk;
        if (dp <= 0 && nt < 16) tmp[nt++] = P;
        if ((dp < 0 && dq > 0) || (dp > 0 && dq < 0)) {
          const double t = dp / (dp - dq);
          if (nt < 16) tmp[nt++] = P + t * (Q - P);
        }
      }
      np = nt;
      for (int i = 0; i < np; ++i) poly[i] = tmp[i];
    }
  }
  const double hj = Rf.s->size[j];
  for (int i = 0; i < np; ++i) {
    const double dep = hj - sg * poly[i][j];
    if (dep <= -margin) continue;
    push(out, A.s->link, B.s->link, Rf.c + Rf.R * poly[i], n, dep, mu);
  }
}

// Sphere S (a) against box B (b); normal from the box to the sphere.
void sphere_box(const WorldShape& S, const WorldShape& B, double margin, double mu, std::vector<Contact>& out) {
  const double r = S.s->size[0];
  const V3 pl = mtv(B.R, S.c - B.c);
  V3 q = pl;
  bool inside = true;
  for (int k = 0; k < 3; ++k) {
    const double h = B.s->size[k];
    if (q[k] > h) { q[k] = h; inside = false; }
    if (q[k] < -h) { q[k] = -h; inside = false; }
  }
  if (inside) {
    int kb = 0;
    double pen = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) {
      const double p = B.s->size[k] - std::abs(pl[k]);
      if (p < pen) { pen = p; kb = k; }
    }
    const double sg = pl[kb] >= 0 ? 1.0 : -1.0;
    V3 qs = pl;
    qs[kb] = sg * B.s->size[kb];
    push(out, S.s->link, B.s->link, B.c + B.R * qs, sg * col(B.R, kb), r + pen, mu);
    return;
  }
  const V3 diff = pl - q;
  const double dist = norm(diff);
  const double depth = r - dist;
  if (depth <= -margin || dist < 1e-15) return;
  push(out, S.s->link, B.s->link, B.c + B.R * q, (1.0 / dist) * (B.R * diff), depth, mu);
}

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

}  // namespace

void find_contacts(const ArticulationModel& m, const std::vector<CollisionShape>& shapes,
                   const std::vector<LinkState>& st, const ContactParams& p, std::vector<Contact>& out) {
  out.clear();
  std::vector<WorldShape> ws(shapes.size());
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const CollisionShape& s = shapes[i];
    if (s.link < 0 || s.link >= m.nlinks()) throw InputError("rigid contacts: shape link index out of range");
    ws[i].s = &s;
    ws[i].R = st[s.link].Rw * quat_to_mat(s.quat);
    ws[i].c = st[s.link].pw + st[s.link].Rw * s.pos;
  }
  auto mu_of = [&](const CollisionShape& s) { return s.friction >= 0 ? s.friction : p.friction; };
  const V3 ez{{0, 0, 1}};
  if (p.ground)
    for (const WorldShape& w : ws) {
      const double mu = mu_of(*w.s);
      if (w.s->type == ShapeType::Sphere) {
        const double r = w.s->size[0], d = r - w.c[2];
        if (d > -p.margin) push(out, w.s->link, -1, V3{{w.c[0], w.c[1], w.c[2] - r}}, ez, d, mu);
      } else {
        for (int i = 0; i < 8; ++i) {
          const V3 v = box_vertex(w, i);
          if (-v[2] > -p.margin) push(out, w.s->link, -1, v, ez, -v[2], mu);
        }
      }
    }
  if (!p.self_collision) return;
  for (std::size_t i = 0; i < ws.size(); ++i)
    for (std::size_t j = i + 1; j < ws.size(); ++j) {
      const WorldShape &A = ws[i], &B = ws[j];
      if (A.s->link == B.s->link) continue;
      const double mu = std::sqrt(mu_of(*A.s) * mu_of(*B.s));
      const bool sa = A.s->type == ShapeType::Sphere, sb = B.s->type == ShapeType::Sphere;
      if (sa && sb) {
        const V3 d = A.c - B.c;
        const double dist = norm(d), depth = A.s->size[0] + B.s->size[0] - dist;
        if (depth <= -p.margin || dist < 1e-15) continue;
        const V3 n = (1.0 / dist) * d;
        push(out, A.s->link, B.s->link, B.c + (B.s->size[0] - 0.5 * depth) * n, n, depth, mu);
      } else if (sa) {
        sphere_box(A, B, p.margin, mu, out);
      } else if (sb) {
        sphere_box(B, A, p.margin, mu, out);
      } else {
        box_box(A, B, p.margin, mu, out);
      }
    }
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
  const std::size_t n = m.links.size(), nv = m.nv;
  tau.assign(nv, 0.0);
  fext.assign(6 * n, 0.0);
  dof_parent_.assign(nv, -1);
  dof_parents(model_.links.data(), model_.nlinks(), dof_parent_.data());
  st_.resize(n);
  buf_.assign(18 * n + 36 * n + nv * nv + 4 * nv, 0.0);
}

int ContactStepper::pgs(double* v, const std::vector<double>& b, bool friction, std::vector<double>& lam) {
  const int nv = model_.nv, nc = static_cast<int>(contacts_.size());
  lam.resize(3 * nc, 0.0);
  auto rowdot = [&](int r) {
    double t = 0;
    for (int i = 0; i < nv; ++i) t += J_[r * nv + i] * v[i];
    return t;
  };
  auto apply = [&](int r, double dl) {
    for (int i = 0; i < nv; ++i) v[i] += MJ_[r * nv + i] * dl;
  };
  int it = 0;
  for (; it < params.iterations; ++it) {
    double change = 0;
    for (int c = 0; c < nc; ++c) {
      const int r = 3 * c;
      if (W_[r] <= 0) continue;
      double dl = (b[r] - rowdot(r)) / W_[r];
      const double ln = std::max(0.0, lam[r] + dl);
      dl = ln - lam[r];
      lam[r] = ln;
      if (dl != 0) apply(r, dl);
      change = std::max(change, std::abs(dl));
      if (!friction) continue;
      double t[2];
      for (int k = 0; k < 2; ++k) t[k] = lam[r + 1 + k] + (W_[r + 1 + k] > 0 ? (b[r + 1 + k] - rowdot(r + 1 + k)) / W_[r + 1 + k] : 0.0);
      const double lim = contacts_[c].friction * ln, tn = std::sqrt(t[0] * t[0] + t[1] * t[1]);
      if (tn > lim) {
        const double s = tn > 0 ? lim / tn : 0.0;
        t[0] *= s;
        t[1] *= s;
      }
      for (int k = 0; k < 2; ++k) {
        const double d = t[k] - lam[r + 1 + k];
        lam[r + 1 + k] = t[k];
        if (d != 0) apply(r + 1 + k, d);
        change = std::max(change, std::abs(d));
      }
    }
    if (change < params.tolerance) { ++it; break; }
  }
  return it;
}

bool ContactStepper::step(std::vector<double>& qpos, std::vector<double>& qvel) {
  const int n = model_.nlinks(), nv = model_.nv;
  check_size("qpos", qpos.size(), model_.nq);
  check_size("qvel", qvel.size(), nv);
  check_size("tau", tau.size(), nv);
  check_size("fext", fext.size(), 6 * static_cast<std::size_t>(n));
  StepConfig c;
  c.links = model_.links.data();
  c.n = n;
  c.nq = model_.nq;
  c.nv = nv;
  c.gravity = model_.gravity;
  c.dt = dt;
  c.integrator = Integrator::SemiImplicitEuler;
  c.dense = dense;
  c.dof_parent = dof_parent_.data();
  c.tau = tau.data();
  c.fext = fext.data();
  double* p = buf_.data();
  StepWork w{};
  w.st = st_.data();
  w.sv = reinterpret_cast<double(*)[6]>(p); p += 18 * n;
  w.Ic = p; p += 36 * n;
  w.M = p; p += nv * nv;
  w.f = p; p += nv;
  double* vpre = p; p += nv;
  double* vp = p; p += nv;
  double* vtot = p;
  // 1. unconstrained velocity update (semi-implicit Euler).
  generalized_force(c, qpos.data(), qvel.data(), w, w.f);
  if (!factor_mass(c, w, 0, 0, true)) return false;
  solve_mass(c, w, w.f);
  for (int i = 0; i < nv; ++i) { vpre[i] = qvel[i]; qvel[i] += dt * w.f[i]; }
  // 2. contacts at q and their rows.
  find_contacts(model_, shapes, st_, params, contacts_);
  const int nc = static_cast<int>(contacts_.size()), rows = 3 * nc;
  J_.assign(static_cast<std::size_t>(rows) * nv, 0.0);
  MJ_.assign(static_cast<std::size_t>(rows) * nv, 0.0);
  W_.assign(rows, 0.0);
  std::vector<double> Ja(3 * nv), Jb(3 * nv), bvel(rows, 0.0), lam;
  for (int k = 0; k < nc; ++k) {
    const Contact& ct = contacts_[k];
    V3 d[3];
    d[0] = ct.normal;
    tangents(ct.normal, d[1], d[2]);
    std::fill(Ja.begin(), Ja.end(), 0.0);
    std::fill(Jb.begin(), Jb.end(), 0.0);
    if (ct.link_a >= 0) point_jacobian(model_, st_, ct.link_a, ct.point, Ja.data());
    if (ct.link_b >= 0) point_jacobian(model_, st_, ct.link_b, ct.point, Jb.data());
    for (int e = 0; e < 3; ++e) {
      const int r = 3 * k + e;
      double* Jr = &J_[static_cast<std::size_t>(r) * nv];
      double* MJr = &MJ_[static_cast<std::size_t>(r) * nv];
      for (int i = 0; i < nv; ++i) {
        double t = 0;
        for (int q = 0; q < 3; ++q) t += d[e][q] * (Ja[q * nv + i] - Jb[q * nv + i]);
        Jr[i] = t;
        MJr[i] = t;
      }
      solve_mass(c, w, MJr);
      double W = 0;
      for (int i = 0; i < nv; ++i) W += Jr[i] * MJr[i];
      W_[r] = W;
    }
    // Velocity target of the normal row.
    const int r = 3 * k;
    double vn0 = 0;
    for (int i = 0; i < nv; ++i) vn0 += J_[r * nv + i] * vpre[i];
    double b = 0;
    if (ct.depth < 0) {
      b = ct.depth / dt;  // speculative: the gap may close within this step
      // Reaches the surface within this step and bounces: bounce now (error below the margin).
      if (params.restitution > 0 && vn0 < -params.restitution_threshold && vn0 < b) b = -params.restitution * vn0;
    } else {
      if (vn0 < -params.restitution_threshold) b = -params.restitution * vn0;
      if (params.correction == PositionCorrection::Baumgarte)
        b = std::max(b, params.erp / dt * std::max(ct.depth - params.slop, 0.0));
    }
    bvel[r] = b;
  }
  // 3. PGS on velocities with friction, warm-started from matching contacts of the last step.
  lam.assign(rows, 0.0);
  local_.resize(nc);
  for (int k = 0; k < nc; ++k) {
    const Contact& ct = contacts_[k];
    local_[k] = mtv(st_[ct.link_a].Rw, ct.point - st_[ct.link_a].pw);
    if (params.warm_start <= 0) continue;
    for (std::size_t o = 0; o < previous_.size(); ++o) {
      const Contact& pc = previous_[o];
      if (pc.link_a != ct.link_a || pc.link_b != ct.link_b || norm(previous_local_[o] - local_[k]) > params.warm_match ||
          dot(pc.normal, ct.normal) < 0.99)
        continue;
      for (int e = 0; e < 3; ++e) {
        const double l = params.warm_start * pc.impulse[e];
        lam[3 * k + e] = l;
        for (int i = 0; i < nv; ++i) qvel[i] += MJ_[(3 * k + e) * nv + i] * l;
      }
      break;
    }
  }
  iterations_ = nc ? pgs(qvel.data(), bvel, true, lam) : 0;
  for (int k = 0; k < nc; ++k)
    for (int e = 0; e < 3; ++e) contacts_[k].impulse[e] = lam[3 * k + e];
  previous_ = contacts_;
  previous_local_ = local_;
  lam.assign(rows, 0.0);
  // 4. split impulse: pseudo-velocity that removes penetration, not kept.
  for (int i = 0; i < nv; ++i) { vp[i] = 0; vtot[i] = qvel[i]; }
  if (nc && params.correction == PositionCorrection::SplitImpulse) {
    std::vector<double> bpos(rows, 0.0);
    bool any = false;
    for (int k = 0; k < nc; ++k) {
      bpos[3 * k] = params.erp / dt * std::max(contacts_[k].depth - params.slop, 0.0);
      any = any || bpos[3 * k] > 0;
    }
    if (any) {
      pgs(vp, bpos, false, lam);
      for (int i = 0; i < nv; ++i) vtot[i] += vp[i];
    }
  }
  // 5. positions.
  integrate_qpos(c.links, n, qpos.data(), vtot, dt);
  return true;
}

}  // namespace splatsim::rigid
