#include "assets/sdf_bake.hpp"

#include <Kokkos_Core.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <stdexcept>

#include "common/errors.hpp"

namespace splatsim {
namespace {

constexpr double kInv4Pi = 0.07957747154594767;

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// Signed solid angle of triangle (a, b, c) seen from the origin (a, b, c relative to the query
// point), Van Oosterom & Strackee 1983; positive when the triangle's winding is
// counter-clockwise seen from the origin's far side (the origin is behind an outward face).
inline double solid_angle(const double a[3], const double b[3], const double c[3]) {
  const double la = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  const double lb = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
  const double lc = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  const double det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                     a[2] * (b[0] * c[1] - b[1] * c[0]);
  const double ab = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const double ac = a[0] * c[0] + a[1] * c[1] + a[2] * c[2];
  const double bc = b[0] * c[0] + b[1] * c[1] + b[2] * c[2];
  const double den = la * lb * lc + ab * lc + ac * lb + bc * la;
  return 2.0 * std::atan2(det, den);
}

}  // namespace

double winding_number_exact(const TriMesh& m, const Vec3d& x) {
  double s = 0;
  for (const auto& f : m.faces) {
    double a[3], b[3], c[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = m.vertices[f[0]][k] - x[k];
      b[k] = m.vertices[f[1]][k] - x[k];
      c[k] = m.vertices[f[2]][k] - x[k];
    }
    s += solid_angle(a, b, c);
  }
  return s * kInv4Pi;
}

// ---- hierarchical winding number -------------------------------------------------------------

struct WindingNumber::Impl {
  struct Node {
    double c[3];   // area-weighted centroid
    double N[3];   // sum of area vectors (0.5 e1 x e2)
    double r2;     // squared radius about c enclosing every vertex of the cluster, times beta^2
    int left = -1, right = -1;  // children (-1: leaf)
    int begin = 0, end = 0;     // triangle range in tri order (leaf)
  };
  std::vector<Node> nodes;
  std::vector<double> tri;  // per triangle in tree order: 9 doubles (v0, v1, v2)
  const TriMesh* mesh = nullptr;
  double beta2 = 4;

  int build(std::vector<int>& order, std::vector<double>& cen, int b, int e, const TriMesh& m) {
    const int id = int(nodes.size());
    nodes.emplace_back();
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (int i = b; i < e; ++i)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], cen[3 * order[i] + k]);
        hi[k] = std::max(hi[k], cen[3 * order[i] + k]);
      }
    if (e - b <= 8) {
      nodes[id].begin = b;
      nodes[id].end = e;
    } else {
      int ax = 0;
      for (int k = 1; k < 3; ++k)
        if (hi[k] - lo[k] > hi[ax] - lo[ax]) ax = k;
      const int mid = (b + e) / 2;
      std::nth_element(order.begin() + b, order.begin() + mid, order.begin() + e,
                       [&](int p, int q) { return cen[3 * p + ax] < cen[3 * q + ax]; });
      const int l = build(order, cen, b, mid, m);
      const int r = build(order, cen, mid, e, m);
      nodes[id].left = l;
      nodes[id].right = r;
      nodes[id].begin = b;
      nodes[id].end = e;
    }
    // Moments over the range (every triangle of the subtree is in [begin, end)).
    Node& n = nodes[id];
    double A = 0, c[3] = {0, 0, 0}, N[3] = {0, 0, 0};
    for (int i = n.begin; i < n.end; ++i) {
      const auto& f = m.faces[order[i]];
      const auto &v0 = m.vertices[f[0]], &v1 = m.vertices[f[1]], &v2 = m.vertices[f[2]];
      const double e1[3] = {v1[0] - v0[0], v1[1] - v0[1], v1[2] - v0[2]};
      const double e2[3] = {v2[0] - v0[0], v2[1] - v0[1], v2[2] - v0[2]};
      const double av[3] = {0.5 * (e1[1] * e2[2] - e1[2] * e2[1]), 0.5 * (e1[2] * e2[0] - e1[0] * e2[2]),
                            0.5 * (e1[0] * e2[1] - e1[1] * e2[0])};
      const double a = std::sqrt(av[0] * av[0] + av[1] * av[1] + av[2] * av[2]);
      A += a;
      for (int k = 0; k < 3; ++k) {
        N[k] += av[k];
        c[k] += a * cen[3 * order[i] + k];
      }
    }
    for (int k = 0; k < 3; ++k) {
      n.c[k] = A > 0 ? c[k] / A : 0.5 * (lo[k] + hi[k]);
      n.N[k] = N[k];
    }
    double r2 = 0;
    for (int i = n.begin; i < n.end; ++i) {
      const auto& f = m.faces[order[i]];
      for (int v = 0; v < 3; ++v) {
        const auto& p = m.vertices[f[v]];
        const double d2 = (p[0] - n.c[0]) * (p[0] - n.c[0]) + (p[1] - n.c[1]) * (p[1] - n.c[1]) +
                          (p[2] - n.c[2]) * (p[2] - n.c[2]);
        r2 = std::max(r2, d2);
      }
    }
    n.r2 = r2 * beta2;
    return id;
  }

  double eval(const Vec3d& x) const {
    int stack[128];
    int sp = 0;
    stack[sp++] = 0;
    double s = 0;
    while (sp) {
      const Node& n = nodes[stack[--sp]];
      const double d[3] = {n.c[0] - x[0], n.c[1] - x[1], n.c[2] - x[2]};
      const double d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      if (d2 > n.r2) {  // far: dipole of the cluster
        const double inv = 1.0 / std::sqrt(d2);
        s += (n.N[0] * d[0] + n.N[1] * d[1] + n.N[2] * d[2]) * inv * inv * inv;
      } else if (n.left < 0) {
        for (int i = n.begin; i < n.end; ++i) {
          const double* t = &tri[9 * i];
          const double a[3] = {t[0] - x[0], t[1] - x[1], t[2] - x[2]};
          const double b[3] = {t[3] - x[0], t[4] - x[1], t[5] - x[2]};
          const double c[3] = {t[6] - x[0], t[7] - x[1], t[8] - x[2]};
          s += solid_angle(a, b, c);
        }
      } else {
        stack[sp++] = n.left;
        stack[sp++] = n.right;
      }
    }
    return s * kInv4Pi;
  }
};

WindingNumber::WindingNumber(const TriMesh& m, double beta) : impl_(std::make_unique<Impl>()) {
  if (m.faces.empty()) throw InputError("winding number: mesh has no faces");
  Impl& I = *impl_;
  I.mesh = &m;
  I.beta2 = beta * beta;
  const int nf = int(m.faces.size());
  std::vector<int> order(nf);
  std::iota(order.begin(), order.end(), 0);
  std::vector<double> cen(3 * std::size_t(nf));
  for (int i = 0; i < nf; ++i)
    for (int k = 0; k < 3; ++k)
      cen[3 * i + k] = (m.vertices[m.faces[i][0]][k] + m.vertices[m.faces[i][1]][k] + m.vertices[m.faces[i][2]][k]) / 3.0;
  I.nodes.reserve(2 * std::size_t(nf) / 4 + 16);
  I.build(order, cen, 0, nf, m);
  I.tri.resize(9 * std::size_t(nf));
  for (int i = 0; i < nf; ++i)
    for (int v = 0; v < 3; ++v)
      for (int k = 0; k < 3; ++k) I.tri[9 * i + 3 * v + k] = m.vertices[m.faces[order[i]][v]][k];
}
WindingNumber::~WindingNumber() = default;
WindingNumber::WindingNumber(WindingNumber&&) noexcept = default;
WindingNumber& WindingNumber::operator=(WindingNumber&&) noexcept = default;
double WindingNumber::operator()(const Vec3d& x) const { return impl_->eval(x); }
double WindingNumber::exact(const Vec3d& x) const { return winding_number_exact(*impl_->mesh, x); }

// ---- bake ------------------------------------------------------------------------------------

namespace {

SdfBake bake_impl(const embree::EmbreeScene& scene, const SdfBakeOptions& o, double t_scene) {
  const TriMesh& m = scene.mesh();
  const Aabb b = mesh_bounds(m);
  double ext[3], longest = 0;
  for (int k = 0; k < 3; ++k) {
    ext[k] = b.hi[k] - b.lo[k];
    longest = std::max(longest, ext[k]);
  }
  if (!(longest > 0) || !std::isfinite(longest)) throw InputError("SDF bake: mesh has zero extent");
  if (o.dx <= 0 && o.resolution < 2) throw InputError("SDF bake: resolution must be at least 2 cells");
  const double dx = o.dx > 0 ? o.dx : longest / o.resolution;
  const double band = o.band >= 0 ? o.band : 3 * dx;
  SdfBake out;
  auto& g = out.grid;
  g.dx = dx;
  g.band = band;
  std::size_t total = 1;
  for (int k = 0; k < 3; ++k) {
    g.origin[k] = b.lo[k] - band;
    g.n[k] = std::max(2, int(std::ceil((ext[k] + 2 * band) / dx - 1e-9)) + 1);
    total *= std::size_t(g.n[k]);
  }
  if (total > (std::size_t(1) << 31)) throw InputError("SDF bake: grid of " + std::to_string(total) + " nodes is too large");
  const int n0 = g.n[0], n1 = g.n[1], n2 = g.n[2];
  out.stats.nodes = total;

  double t0 = now_s();
  std::unique_ptr<WindingNumber> wn;
  if (o.sign == SdfSignMethod::WindingNumber) wn = std::make_unique<WindingNumber>(m, o.winding_beta);
  out.stats.seconds_bvh = t_scene + (now_s() - t0);

  Kokkos::View<float***, Kokkos::LayoutRight, Kokkos::HostSpace> hd("sdf_dist_host", n0, n1, n2);
  Kokkos::View<float****, Kokkos::LayoutRight, Kokkos::HostSpace> hg;
  if (o.gradient) hg = Kokkos::View<float****, Kokkos::LayoutRight, Kokkos::HostSpace>("sdf_grad_host", n0, n1, n2, 3);
  // Unsigned distance and the closest point direction, row by row along k.
  std::vector<float> dirs(o.gradient ? 3 * total : 0);
  const double size = std::sqrt(ext[0] * ext[0] + ext[1] * ext[1] + ext[2] * ext[2]);
  using HostExec = Kokkos::DefaultHostExecutionSpace;
  t0 = now_s();
  Kokkos::parallel_for(
      "sdf_bake_distance", Kokkos::RangePolicy<HostExec, Kokkos::Schedule<Kokkos::Dynamic>>(0, n0 * n1),
      [&](int row) {
        const int i = row / n1, j = row % n1;
        std::uint32_t prev_face = UINT32_MAX;
        for (int k = 0; k < n2; ++k) {
          const Vec3d x{g.origin[0] + i * dx, g.origin[1] + j * dx, g.origin[2] + k * dx};
          // Search radius: the distance to the previous node's closest triangle, an upper
          // bound (<= prev + dx by the 1-Lipschitz property) that is usually tight.
          double ub = std::numeric_limits<double>::infinity();
          if (prev_face != UINT32_MAX) {
            const auto& f = m.faces[prev_face];
            const Vec3d q = embree::closest_point_on_triangle(x, m.vertices[f[0]], m.vertices[f[1]], m.vertices[f[2]]);
            ub = std::sqrt((q[0] - x[0]) * (q[0] - x[0]) + (q[1] - x[1]) * (q[1] - x[1]) + (q[2] - x[2]) * (q[2] - x[2]));
            ub = ub * (1 + 1e-9) + 1e-12 * size;
          }
          embree::ClosestHit h = scene.closest_point(x, ub);
          if (!h.found()) h = scene.closest_point(x);
          prev_face = h.face;
          hd(i, j, k) = float(h.distance);
          if (o.gradient) {
            float* dr = &dirs[3 * ((std::size_t(i) * n1 + j) * n2 + k)];
            if (h.distance > 1e-9 * size) {
              for (int c = 0; c < 3; ++c) dr[c] = float((x[c] - h.point[c]) / h.distance);
            } else {  // on the surface: the face normal
              const auto& f = m.faces[h.face];
              const auto &v0 = m.vertices[f[0]], &v1 = m.vertices[f[1]], &v2 = m.vertices[f[2]];
              const double e1[3] = {v1[0] - v0[0], v1[1] - v0[1], v1[2] - v0[2]};
              const double e2[3] = {v2[0] - v0[0], v2[1] - v0[1], v2[2] - v0[2]};
              double nn[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
              const double l = std::sqrt(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]);
              for (int c = 0; c < 3; ++c) dr[c] = float(l > 0 ? nn[c] / l : (c == 2 ? 1.0 : 0.0));
              dr[0] = -dr[0], dr[1] = -dr[1], dr[2] = -dr[2];  // undone by the sign below (treated as inside)
            }
          }
        }
      });
  Kokkos::fence();
  out.stats.seconds_distance = now_s() - t0;

  // Sign.
  t0 = now_s();
  std::size_t inside = 0;
  const double thr = o.winding_threshold;
  Kokkos::parallel_reduce(
      "sdf_bake_sign", Kokkos::RangePolicy<HostExec, Kokkos::Schedule<Kokkos::Dynamic>>(0, n0 * n1),
      [&](int row, std::size_t& cnt) {
        const int i = row / n1, j = row % n1;
        for (int k = 0; k < n2; ++k) {
          const Vec3d x{g.origin[0] + i * dx, g.origin[1] + j * dx, g.origin[2] + k * dx};
          bool in;
          const float d = hd(i, j, k);
          if (d <= 1e-9 * size) in = true;  // on the surface: d = 0 either way
          else if (o.sign == SdfSignMethod::WindingNumber) in = (*wn)(x) > thr;
          else in = scene.inside_by_rays(x, o.vote_rays);
          const float s = in ? -1.f : 1.f;
          hd(i, j, k) = s * d;
          if (in) ++cnt;
          if (o.gradient) {
            const float* dr = &dirs[3 * ((std::size_t(i) * n1 + j) * n2 + k)];
            for (int c = 0; c < 3; ++c) hg(i, j, k, c) = s * dr[c];
          }
        }
      },
      inside);
  out.stats.seconds_sign = now_s() - t0;
  out.stats.inside_nodes = inside;

  t0 = now_s();
  g.dist = Kokkos::View<float***, Kokkos::LayoutRight, Device>("sdf_dist", n0, n1, n2);
  Kokkos::deep_copy(g.dist, hd);
  if (o.gradient) {
    g.grad = Kokkos::View<float****, Kokkos::LayoutRight, Device>("sdf_grad", n0, n1, n2, 3);
    Kokkos::deep_copy(g.grad, hg);
  }
  Kokkos::fence();
  out.stats.seconds_copy = now_s() - t0;
  return out;
}

}  // namespace

SdfBake bake_sdf(const embree::EmbreeScene& scene, const SdfBakeOptions& o) { return bake_impl(scene, o, 0.0); }

SdfBake bake_sdf(const TriMesh& mesh, const SdfBakeOptions& o) {
  const double t0 = now_s();
  embree::EmbreeScene scene(mesh);
  return bake_impl(scene, o, now_s() - t0);
}

}  // namespace splatsim
