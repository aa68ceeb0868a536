#include "rigid/contact_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "geometry/sdf_factory.hpp"
#include "rigid/dynamics.hpp"

namespace splatsim::rigid {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxPerDirection = 8;  // contacts kept per feature-point query direction

V3 col(const M3& R, int k) { return V3{{R(0, k), R(1, k), R(2, k)}}; }
int link_of(const WorldShape& w) { return w.s->link; }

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

// Two spheres (xa, ra) of link a and (xb, rb) of link b; `fallback` normal for coincident centres.
void sphere_sphere(int a, const V3& xa, double ra, int b, const V3& xb, double rb, const V3& fallback, double margin,
                   double mu, std::vector<Contact>& out) {
  const V3 d = xa - xb;
  const double dist = norm(d), depth = ra + rb - dist;
  if (depth <= -margin) return;
  const V3 n = dist > 1e-12 ? (1.0 / dist) * d : fallback;
  push(out, a, b, xb + (rb - 0.5 * depth) * n, n, depth, mu);
}

// Sphere (centre x, radius r, link a) against box B; normal from the box to the sphere.
void sphere_box(int a, const V3& x, double r, const WorldShape& B, double margin, double mu, std::vector<Contact>& out) {
  const V3 pl = mtv(B.R, x - B.c);
  V3 q = pl;
  bool inside = true;
  for (int k = 0; k < 3; ++k) {
    const double h = B.s->size[k];
    if (q[k] > h) { q[k] = h; inside = false; }
    if (q[k] < -h) { q[k] = -h; inside = false; }
  }
  if (inside) {  // centre inside: push out through the nearest face
    int kb = 0;
    double pen = kInf;
    for (int k = 0; k < 3; ++k) {
      const double p = B.s->size[k] - std::abs(pl[k]);
      if (p < pen) { pen = p; kb = k; }
    }
    const double sg = pl[kb] >= 0 ? 1.0 : -1.0;
    V3 qs = pl;
    qs[kb] = sg * B.s->size[kb];
    push(out, a, link_of(B), B.c + B.R * qs, sg * col(B.R, kb), r + pen, mu);
    return;
  }
  const V3 diff = pl - q;
  const double dist = norm(diff), depth = r - dist;
  if (depth <= -margin || dist < 1e-15) return;
  push(out, a, link_of(B), B.c + B.R * q, (1.0 / dist) * (B.R * diff), depth, mu);
}

V3 box_vertex(const WorldShape& w, int i) {
  const V3& h = w.s->size;
  const V3 l{{(i & 1) ? h[0] : -h[0], (i & 2) ? h[1] : -h[1], (i & 4) ? h[2] : -h[2]}};
  return w.c + w.R * l;
}

// Box-box on the six face axes; normal from B to A.
void box_box(const WorldShape& A, const WorldShape& B, double margin, double mu, std::vector<Contact>& out) {
  const V3 d = A.c - B.c;
  double best = kInf;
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
    push(out, link_of(A), link_of(B), Rf.c + Rf.R * poly[i], n, dep, mu);
  }
}

// Ends of a capsule/cylinder axis (local z).
void axis_ends(const WorldShape& w, V3& p0, V3& p1) {
  const V3 a = w.s->size[1] * col(w.R, 2);
  p0 = w.c - a;
  p1 = w.c + a;
}

V3 closest_on_segment(const V3& p0, const V3& p1, const V3& x) {
  const V3 d = p1 - p0;
  const double dd = dot(d, d);
  const double t = dd > 0 ? std::min(1.0, std::max(0.0, dot(x - p0, d) / dd)) : 0.0;
  return p0 + t * d;
}

// Closest points of segments [p1, q1] and [p2, q2] (Ericson, Real-Time Collision Detection 5.1.9).
void closest_segments(const V3& p1, const V3& q1, const V3& p2, const V3& q2, V3& c1, V3& c2) {
  const V3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = dot(d1, d1), e = dot(d2, d2), f = dot(d2, r), eps = 1e-18;
  double s = 0, t = 0;
  auto clamp01 = [](double x) { return std::min(1.0, std::max(0.0, x)); };
  if (a <= eps && e <= eps) {
  } else if (a <= eps) {
    t = clamp01(f / e);
  } else {
    const double c = dot(d1, r);
    if (e <= eps) {
      s = clamp01(-c / a);
    } else {
      const double b = dot(d1, d2), den = a * e - b * b;
      s = den > 0 ? clamp01((b * f - c * e) / den) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) { t = 0; s = clamp01(-c / a); }
      else if (t > 1) { t = 1; s = clamp01((b - c) / a); }
    }
  }
  c1 = p1 + s * d1;
  c2 = p2 + t * d2;
}

void capsule_capsule(const WorldShape& A, const WorldShape& B, double margin, double mu, std::vector<Contact>& out) {
  V3 a0, a1, b0, b1;
  axis_ends(A, a0, a1);
  axis_ends(B, b0, b1);
  const double ra = A.s->size[0], rb = B.s->size[0];
  const V3 da = a1 - a0, db = b1 - b0;
  const double la = norm(da), lb = norm(db);
  V3 fb = cross(da, db);
  fb = norm(fb) > 1e-12 ? (1.0 / norm(fb)) * fb : V3{{0, 0, 1}};
  if (la > 1e-12 && lb > 1e-12 && norm(cross(da, db)) < 0.05 * la * lb) {
    // Nearly parallel: one contact at each end of the overlap of B's projection on A.
    const double s0 = dot(b0 - a0, da) / (la * la), s1 = dot(b1 - a0, da) / (la * la);
    const double lo = std::max(0.0, std::min(s0, s1)), hi = std::min(1.0, std::max(s0, s1));
    if (hi - lo > 1e-9) {
      for (double s : {lo, hi}) {
        const V3 x = a0 + s * da;
        sphere_sphere(link_of(A), x, ra, link_of(B), closest_on_segment(b0, b1, x), rb, fb, margin, mu, out);
      }
      return;
    }
  }
  V3 ca, cb;
  closest_segments(a0, a1, b0, b1, ca, cb);
  sphere_sphere(link_of(A), ca, ra, link_of(B), cb, rb, fb, margin, mu, out);
}

// Capsule C against box B: sphere-box at the segment ends and at the ends of the stretch of
// the segment closest to the box (one point where the segment crosses an edge, the two ends of
// the part lying flat over a face).
void capsule_box(const WorldShape& C, const WorldShape& B, double margin, double mu, std::vector<Contact>& out) {
  V3 p0, p1;
  axis_ends(C, p0, p1);
  const double r = C.s->size[0], len = 2 * C.s->size[1];
  const V3 l0 = mtv(B.R, p0 - B.c), l1 = mtv(B.R, p1 - B.c);
  auto dist = [&](double t) {  // distance from the segment point t to the box (0 inside), convex in t
    double s = 0;
    for (int k = 0; k < 3; ++k) {
      const double x = l0[k] + t * (l1[k] - l0[k]), h = B.s->size[k];
      const double e = std::max(0.0, std::abs(x) - h);
      s += e * e;
    }
    return std::sqrt(s);
  };
  double ts[4] = {0, 1, 0, 1};
  int nt = 2;
  if (len > 1e-12) {
    const double g = 0.5 * (std::sqrt(5.0) - 1);
    double lo = 0, hi = 1, x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo), f1 = dist(x1), f2 = dist(x2);
    for (int it = 0; it < 40; ++it) {
      if (f1 < f2) { hi = x2; x2 = x1; f2 = f1; x1 = hi - g * (hi - lo); f1 = dist(x1); }
      else { lo = x1; x1 = x2; f1 = f2; x2 = lo + g * (hi - lo); f2 = dist(x2); }
    }
    // Ends of the flat stretch {t : dist(t) <= fm + 1e-10 r} (an interval: dist is convex).
    const double tm = 0.5 * (lo + hi), fm = dist(tm), tol = fm + 1e-10 * r;
    double a = 0, b = tm;
    if (dist(0) > tol)
      for (int it = 0; it < 40; ++it) { const double m = 0.5 * (a + b); (dist(m) > tol ? a : b) = m; }
    else b = 0;
    ts[nt++] = b;
    a = tm; b = 1;
    if (dist(1) > tol)
      for (int it = 0; it < 40; ++it) { const double m = 0.5 * (a + b); (dist(m) > tol ? b : a) = m; }
    else a = 1;
    ts[nt++] = a;
  }
  double kept[4];
  int nk = 0;
  for (int i = 0; i < nt; ++i) {
    bool dup = false;
    for (int k = 0; k < nk; ++k) dup = dup || std::abs(ts[i] - kept[k]) * len < 0.25 * r;
    if (dup) continue;
    kept[nk++] = ts[i];
    sphere_box(link_of(C), p0 + ts[i] * (p1 - p0), r, B, margin, mu, out);
  }
}

// ---------------------------------------------------------------- feature points against SDFs
struct Feature {
  V3 x;
  double r;
};

void feature_points(const WorldShape& w, std::vector<Feature>& f) {
  f.clear();
  const CollisionShape& s = *w.s;
  switch (s.type) {
    case ShapeType::Sphere: f.push_back({w.c, s.size[0]}); break;
    case ShapeType::Capsule: {
      const double r = s.size[0], h = s.size[1];
      const int n = h > 0 ? std::min(16, std::max(2, static_cast<int>(std::ceil(2 * h / std::max(r, 1e-9))) + 1)) : 1;
      for (int i = 0; i < n; ++i) f.push_back({w.c + ((n > 1 ? -h + 2 * h * i / (n - 1) : 0.0)) * col(w.R, 2), r});
      break;
    }
    case ShapeType::Box: {
      const V3& h = s.size;
      for (int i = 0; i < 27; ++i) {  // corners, edge midpoints, face centres: {-1, 0, 1}^3 minus the centre
        const int c[3] = {i % 3 - 1, (i / 3) % 3 - 1, i / 9 - 1};
        if (c[0] == 0 && c[1] == 0 && c[2] == 0) continue;
        f.push_back({w.c + w.R * V3{{c[0] * h[0], c[1] * h[1], c[2] * h[2]}}, 0.0});
      }
      break;
    }
    case ShapeType::Cylinder: {
      const double r = s.size[0], h = s.size[1], rho = std::min(r, h);
      const V3 ex = col(w.R, 0), ey = col(w.R, 1), ez = col(w.R, 2);
      for (double sz : {-1.0, 1.0}) {
        const V3 cc = w.c + (sz * h) * ez;
        f.push_back({cc, 0.0});
        for (int k = 0; k < 8; ++k) {
          const double a = k * 0.7853981633974483;
          f.push_back({cc + (r * std::cos(a)) * ex + (r * std::sin(a)) * ey, 0.0});
        }
      }
      // Axis spheres of radius min(r, h) inside the cylinder (its side against rounded shapes).
      const double span = h - rho;
      const int n = span > 0 ? static_cast<int>(std::ceil(2 * span / std::max(rho, 1e-9))) + 1 : 1;
      for (int i = 0; i < n; ++i) f.push_back({w.c + (n > 1 ? -span + 2 * span * i / (n - 1) : 0.0) * ez, rho});
      break;
    }
    case ShapeType::Mesh:
      for (const V3& v : w.mesh->vertices) f.push_back({w.c + w.R * v, 0.0});
      break;
  }
}

HostSdf place(geometry::SdfShape<double> s, const WorldShape& w) {
  double R[3][3], t[3];
  for (int i = 0; i < 3; ++i) {
    t[i] = w.c[i];
    for (int j = 0; j < 3; ++j) R[i][j] = w.R(i, j);
  }
  return geometry::make_sdf_sampler<double, HostDevice>(geometry::sdf_place(s, R, t));
}

HostSdf sdf_of(const WorldShape& w) {
  const V3& z = w.s->size;
  switch (w.s->type) {
    case ShapeType::Sphere: return place(geometry::sdf_sphere(z[0]), w);
    case ShapeType::Box: return place(geometry::sdf_box(z[0], z[1], z[2]), w);
    case ShapeType::Capsule: return place(geometry::sdf_capsule(z[0], z[1]), w);
    case ShapeType::Cylinder: return place(geometry::sdf_cylinder(z[0], z[1]), w);
    case ShapeType::Mesh: break;
  }
  HostSdf s = w.sdf;
  for (int i = 0; i < 3; ++i) {
    s.shape.t[i] = w.c[i];
    for (int j = 0; j < 3; ++j) s.shape.R[i][j] = w.R(i, j);
  }
  return s;
}

// Keeps at most kMaxPerDirection of `c`: the deepest, then each time the one farthest from
// those kept (the extremes of a contact patch, which is what holds a body up).
void reduce_and_push(std::vector<Contact>& c, std::vector<Contact>& out) {
  if (c.size() <= static_cast<std::size_t>(kMaxPerDirection)) {
    out.insert(out.end(), c.begin(), c.end());
    return;
  }
  // Start from the first candidate (feature points come in a fixed order), not the deepest: a
  // resting body rocks by round-off, and a deepest-first pick then changes the contact set
  // every step, which defeats warm starting and makes it jitter.
  thread_local std::vector<double> dmin;
  dmin.assign(c.size(), kInf);
  std::size_t pick = 0;
  for (int k = 0; k < kMaxPerDirection; ++k) {
    out.push_back(c[pick]);
    dmin[pick] = -1;
    std::size_t next = pick;
    double best = -1;
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (dmin[i] < 0) continue;
      const V3 d = c[i].point - c[pick].point;
      dmin[i] = std::min(dmin[i], dot(d, d));
      if (dmin[i] > best) { best = dmin[i]; next = i; }
    }
    if (best <= 0) break;
    pick = next;
  }
}

// Feature points of A against the SDF of B (link_b); normal from B to A.
void points_vs_sdf(const WorldShape& A, const HostSdf& sdf, int link_b, double margin, double mu,
                   std::vector<Contact>& out) {
  thread_local std::vector<Feature> f;
  thread_local std::vector<Contact> cand;
  feature_points(A, f);
  cand.clear();
  for (const Feature& p : f) {
    double n[3];
    const double d = sdf.distance_normal(p.x.v, n);
    const double depth = p.r - d;
    if (depth <= -margin) continue;
    const V3 nn{{n[0], n[1], n[2]}};
    push(cand, link_of(A), link_b, p.x - (p.r - 0.5 * depth) * nn, nn, depth, mu);
  }
  reduce_and_push(cand, out);
}

void both_ways(const WorldShape& A, const WorldShape& B, double margin, double mu, std::vector<Contact>& out) {
  points_vs_sdf(A, sdf_of(B), link_of(B), margin, mu, out);
  points_vs_sdf(B, sdf_of(A), link_of(A), margin, mu, out);
}

}  // namespace

double shape_bound(const CollisionShape& s, const ShapeMesh* mesh) {
  const V3& z = s.size;
  switch (s.type) {
    case ShapeType::Sphere: return z[0];
    case ShapeType::Box: return norm(z);
    case ShapeType::Capsule: return z[0] + z[1];
    case ShapeType::Cylinder: return std::sqrt(z[0] * z[0] + z[1] * z[1]);
    case ShapeType::Mesh: {
      double r = 0;
      if (mesh)
        for (const V3& v : mesh->vertices) r = std::max(r, norm(v));
      return r;
    }
  }
  return 0;
}

void collide_ground(const WorldShape& w, double margin, double mu, std::vector<Contact>& out) {
  const V3 ez{{0, 0, 1}};
  const int a = link_of(w);
  const CollisionShape& s = *w.s;
  switch (s.type) {
    case ShapeType::Sphere: {
      const double r = s.size[0], d = r - w.c[2];
      if (d > -margin) push(out, a, -1, V3{{w.c[0], w.c[1], w.c[2] - r}}, ez, d, mu);
      break;
    }
    case ShapeType::Box:
      for (int i = 0; i < 8; ++i) {
        const V3 v = box_vertex(w, i);
        if (-v[2] > -margin) push(out, a, -1, v, ez, -v[2], mu);
      }
      break;
    case ShapeType::Capsule: {
      V3 p[2];
      axis_ends(w, p[0], p[1]);
      const int n = s.size[1] > 0 ? 2 : 1;
      for (int i = 0; i < n; ++i) {
        const double r = s.size[0], d = r - p[i][2];
        if (d > -margin) push(out, a, -1, V3{{p[i][0], p[i][1], p[i][2] - r}}, ez, d, mu);
      }
      break;
    }
    case ShapeType::Cylinder: {
      const V3 ax = col(w.R, 2);
      V3 u = V3{{0, 0, -1}} + ax[2] * ax;  // -z without its axial part: towards the lowest rim point
      u = norm(u) > 1e-9 ? (1.0 / norm(u)) * u : col(w.R, 0);
      const V3 v = cross(ax, u);
      const double r = s.size[0];
      for (double sz : {-1.0, 1.0}) {
        const V3 cc = w.c + (sz * s.size[1]) * ax;
        for (const V3& d : {u, v, -1.0 * u, -1.0 * v}) {
          const V3 p = cc + r * d;
          if (-p[2] > -margin) push(out, a, -1, p, ez, -p[2], mu);
        }
      }
      break;
    }
    case ShapeType::Mesh: {
      thread_local std::vector<Contact> cand;
      cand.clear();
      for (const V3& v0 : w.mesh->vertices) {
        const V3 p = w.c + w.R * v0;
        if (-p[2] > -margin) push(cand, a, -1, p, ez, -p[2], mu);
      }
      reduce_and_push(cand, out);
      break;
    }
  }
}

void collide_static(const WorldShape& A, const HostSdf& sdf, double margin, double mu, std::vector<Contact>& out) {
  points_vs_sdf(A, sdf, -1, margin, mu, out);
}

void collide_shapes(const WorldShape& A, const WorldShape& B, double margin, double mu, std::vector<Contact>& out) {
  const ShapeType ta = A.s->type, tb = B.s->type;
  if (static_cast<int>(ta) > static_cast<int>(tb)) {
    collide_shapes(B, A, margin, mu, out);
    return;
  }
  const int la = link_of(A), lb = link_of(B);
  switch (ta) {
    case ShapeType::Sphere:
      switch (tb) {
        case ShapeType::Sphere:
          sphere_sphere(la, A.c, A.s->size[0], lb, B.c, B.s->size[0], V3{{0, 0, 1}}, margin, mu, out);
          return;
        case ShapeType::Box: sphere_box(la, A.c, A.s->size[0], B, margin, mu, out); return;
        case ShapeType::Capsule: {
          V3 b0, b1;
          axis_ends(B, b0, b1);
          sphere_sphere(la, A.c, A.s->size[0], lb, closest_on_segment(b0, b1, A.c), B.s->size[0], col(B.R, 0), margin,
                        mu, out);
          return;
        }
        default: points_vs_sdf(A, sdf_of(B), lb, margin, mu, out); return;  // cylinder: exact at the centre
      }
    case ShapeType::Box:
      switch (tb) {
        case ShapeType::Box: box_box(A, B, margin, mu, out); return;
        case ShapeType::Capsule: capsule_box(B, A, margin, mu, out); return;
        default: both_ways(A, B, margin, mu, out); return;
      }
    case ShapeType::Capsule:
      if (tb == ShapeType::Capsule) capsule_capsule(A, B, margin, mu, out);
      else both_ways(A, B, margin, mu, out);
      return;
    default: both_ways(A, B, margin, mu, out); return;
  }
}

}  // namespace splatsim::rigid
