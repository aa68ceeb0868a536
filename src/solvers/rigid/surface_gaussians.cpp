#include "solvers/rigid/surface_gaussians.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

namespace splatsim {

using rigid::M3;
using rigid::V3;

namespace {

std::string fmt_count(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

struct Surfel {
  V3 x, n;  // shape frame
};

double mesh_surface_area(const rigid::ShapeMesh& mesh) {
  double total = 0;
  for (std::size_t t = 0; t + 2 < mesh.triangles.size(); t += 3) {
    const V3 &a = mesh.vertices[mesh.triangles[t]], &b = mesh.vertices[mesh.triangles[t + 1]],
             &c = mesh.vertices[mesh.triangles[t + 2]];
    total += 0.5 * norm(cross(b - a, c - a));
  }
  return total;
}

// The area sample_shape covers (m^2); 0 for a mesh shape without triangles.
double shape_area(const rigid::CollisionShape& s, const rigid::ShapeMesh* mesh) {
  const double kPi = 3.14159265358979323846;
  const V3& z = s.size;
  switch (s.type) {
    case rigid::ShapeType::Sphere: return 4 * kPi * z[0] * z[0];
    case rigid::ShapeType::Box: return 8 * (z[1] * z[2] + z[0] * z[2] + z[0] * z[1]);
    case rigid::ShapeType::Capsule: return 2 * kPi * z[0] * 2 * z[1] + 4 * kPi * z[0] * z[0];
    case rigid::ShapeType::Cylinder: return 2 * kPi * z[0] * 2 * z[1] + 2 * kPi * z[0] * z[0];
    case rigid::ShapeType::Mesh: return mesh ? mesh_surface_area(*mesh) : 0;
  }
  return 0;
}

// Which shapes are drawn. What the robot looks like: a link (or the world-fixed base, -1) with
// visual-only shapes (MJCF contype = conaffinity = 0, URDF <visual>) shows those; a link without
// shows its collision shapes.
std::vector<char> drawn_shapes(const rigid::ArticulationModel& m, int shape_begin, int shape_end) {
  std::vector<char> has_visual(m.links.size() + 1, 0);
  for (int k = shape_begin; k < shape_end; ++k) {
    const rigid::CollisionShape& s = m.shapes[static_cast<std::size_t>(k)];
    if (!rigid::shape_collides(s)) has_visual[static_cast<std::size_t>(s.link + 1)] = 1;
  }
  std::vector<char> drawn(static_cast<std::size_t>(std::max(0, shape_end - shape_begin)), 0);
  for (int k = shape_begin; k < shape_end; ++k) {
    const rigid::CollisionShape& s = m.shapes[static_cast<std::size_t>(k)];
    drawn[static_cast<std::size_t>(k - shape_begin)] = rigid::shape_collides(s) != bool(has_visual[static_cast<std::size_t>(s.link + 1)]);
  }
  return drawn;
}

const rigid::ShapeMesh* mesh_of(const rigid::ArticulationModel& m, const rigid::CollisionShape& s) {
  return s.mesh >= 0 ? &m.meshes[static_cast<std::size_t>(s.mesh)] : nullptr;
}

// Area-uniform points with outward normals on one shape, in its own frame.
void sample_shape(const rigid::CollisionShape& s, const rigid::ShapeMesh* mesh, double spacing, std::mt19937_64& rng,
                  std::vector<Surfel>& out) {
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  const double kPi = 3.14159265358979323846;
  auto count = [&](double area) {  // in double first: a large shape at a fine spacing overflows an int
    const double n = std::ceil(area / (spacing * spacing));  // = surfel_count's term for this shape
    if (!(n <= kMaxSurfelsPerShape))
      throw SurfelCountError(fmt_count(n) + " surface Gaussians for a shape of " + fmt_count(area) +
                             " m^2 at gaussian_spacing = " + fmt_count(spacing) + " m (at most " +
                             fmt_count(kMaxSurfelsPerShape) + " per shape): use a larger gaussian_spacing");
    return static_cast<int>(n);
  };
  auto on_sphere = [&]() {
    V3 d{{g(rng), g(rng), g(rng)}};
    return (1.0 / std::max(norm(d), 1e-12)) * d;
  };
  const V3& z = s.size;
  switch (s.type) {
    case rigid::ShapeType::Sphere: {
      const int n = count(4 * kPi * z[0] * z[0]);
      for (int i = 0; i < n; ++i) {
        const V3 d = on_sphere();
        out.push_back({z[0] * d, d});
      }
      break;
    }
    case rigid::ShapeType::Box: {
      const double area[3] = {4 * z[1] * z[2], 4 * z[0] * z[2], 4 * z[0] * z[1]};  // one face per axis
      const int n = count(2 * (area[0] + area[1] + area[2]));
      for (int i = 0; i < n; ++i) {
        double r = u(rng) * (area[0] + area[1] + area[2]);
        const int a = r < area[0] ? 0 : r < area[0] + area[1] ? 1 : 2;
        const double sign = u(rng) < 0.5 ? -1.0 : 1.0;
        V3 x{{(2 * u(rng) - 1) * z[0], (2 * u(rng) - 1) * z[1], (2 * u(rng) - 1) * z[2]}}, nn{{0, 0, 0}};
        x[a] = sign * z[a];
        nn[a] = sign;
        out.push_back({x, nn});
      }
      break;
    }
    case rigid::ShapeType::Capsule:
    case rigid::ShapeType::Cylinder: {
      const double r = z[0], h = z[1];
      const double side = 2 * kPi * r * 2 * h;
      const double ends = s.type == rigid::ShapeType::Capsule ? 4 * kPi * r * r : 2 * kPi * r * r;
      const int n = count(side + ends);
      for (int i = 0; i < n; ++i) {
        if (u(rng) * (side + ends) < side) {
          const double t = 2 * kPi * u(rng);
          const V3 nn{{std::cos(t), std::sin(t), 0}};
          out.push_back({V3{{r * nn[0], r * nn[1], (2 * u(rng) - 1) * h}}, nn});
        } else if (s.type == rigid::ShapeType::Capsule) {
          const V3 d = on_sphere();
          out.push_back({V3{{r * d[0], r * d[1], r * d[2] + (d[2] >= 0 ? h : -h)}}, d});
        } else {
          const double t = 2 * kPi * u(rng), q = r * std::sqrt(u(rng)), sign = u(rng) < 0.5 ? -1.0 : 1.0;
          out.push_back({V3{{q * std::cos(t), q * std::sin(t), sign * h}}, V3{{0, 0, sign}}});
        }
      }
      break;
    }
    case rigid::ShapeType::Mesh: {
      if (!mesh || mesh->triangles.empty()) break;  // (splat bodies carry their own Gaussians)
      const std::size_t nt = mesh->triangles.size() / 3;
      std::vector<double> cum(nt);
      double total = 0;
      for (std::size_t t = 0; t < nt; ++t) {
        const V3 &a = mesh->vertices[mesh->triangles[3 * t]], &b = mesh->vertices[mesh->triangles[3 * t + 1]],
                 &c = mesh->vertices[mesh->triangles[3 * t + 2]];
        total += 0.5 * norm(cross(b - a, c - a));
        cum[t] = total;
      }
      const int n = count(total);
      for (int i = 0; i < n; ++i) {
        const std::size_t t = std::min<std::size_t>(nt - 1, std::lower_bound(cum.begin(), cum.end(), u(rng) * total) - cum.begin());
        const V3 &a = mesh->vertices[mesh->triangles[3 * t]], &b = mesh->vertices[mesh->triangles[3 * t + 1]],
                 &c = mesh->vertices[mesh->triangles[3 * t + 2]];
        double p = u(rng), q = u(rng);
        if (p + q > 1) {
          p = 1 - p;
          q = 1 - q;
        }
        const V3 nn = cross(b - a, c - a);
        out.push_back({a + p * (b - a) + q * (c - a), (1.0 / std::max(norm(nn), 1e-30)) * nn});
      }
      break;
    }
  }
}

// Unit quaternion (w x y z) turning +z onto the unit vector n.
void z_to(const V3& n, float* q) {
  const double c = n[2];
  double w = 1 + c, x = -n[1], y = n[0], zz = 0;  // (1 + z.n, z x n)
  if (w < 1e-9) {  // n = -z: half a turn about x
    w = 0;
    x = 1;
    y = 0;
  }
  const double l = std::sqrt(w * w + x * x + y * y + zz * zz);
  q[0] = float(w / l);
  q[1] = float(x / l);
  q[2] = float(y / l);
  q[3] = float(zz / l);
}

}  // namespace

void append_surface_gaussians(const rigid::ArticulationModel& m, const std::vector<rigid::LinkState>& st, int shape_begin,
                              int shape_end, double spacing, const Vec3d& color, double opacity, std::uint64_t seed,
                              SurfaceGaussians& out) {
  if (!out.cloud) {
    out.cloud = std::make_shared<GaussianCloud>();
    out.cloud->sh_degree = 0;
    out.cloud->has_normals = true;
  }
  GaussianCloud& c = *out.cloud;
  const float logit = static_cast<float>(std::log(opacity / (1 - opacity)));
  const float ls_t = static_cast<float>(std::log(0.6 * spacing)), ls_n = static_cast<float>(std::log(0.1 * spacing));
  std::vector<Surfel> surfels;
  const std::vector<char> drawn = drawn_shapes(m, shape_begin, shape_end);
  for (int k = shape_begin; k < shape_end; ++k) {
    const rigid::CollisionShape& s = m.shapes[static_cast<std::size_t>(k)];
    if (!drawn[static_cast<std::size_t>(k - shape_begin)]) continue;
    std::mt19937_64 rng(seed * 1000003ull + static_cast<std::uint64_t>(k));
    surfels.clear();
    sample_shape(s, mesh_of(m, s), spacing, rng, surfels);
    // Shape frame -> world at the start.
    const M3 Rs = rigid::quat_to_mat(s.quat);
    M3 R = Rs;
    V3 t = s.pos;
    if (s.link >= 0) {
      R = st[static_cast<std::size_t>(s.link)].Rw * Rs;
      t = st[static_cast<std::size_t>(s.link)].pw + st[static_cast<std::size_t>(s.link)].Rw * s.pos;
    }
    const std::size_t first = c.count;
    c.resize(first + surfels.size());
    for (std::size_t i = 0; i < surfels.size(); ++i) {
      const std::size_t gi = first + i;
      const V3 x = t + R * surfels[i].x, n = R * surfels[i].n;
      for (int a = 0; a < 3; ++a) {
        c.xyz[3 * gi + a] = float(x[a]);
        c.normal[3 * gi + a] = float(n[a]);
        c.f_dc[3 * gi + a] = float((color[a] - 0.5) / kShC0);
        c.scale[3 * gi + a] = a == 2 ? ls_n : ls_t;
      }
      z_to(n, &c.rot[4 * gi]);
      c.opacity[gi] = logit;
      out.link.push_back(s.link);
    }
  }
}

double surfel_count(const rigid::ArticulationModel& m, int shape_begin, int shape_end, double spacing) {
  const std::vector<char> drawn = drawn_shapes(m, shape_begin, shape_end);
  double n = 0;
  for (int k = shape_begin; k < shape_end; ++k) {
    const rigid::CollisionShape& s = m.shapes[static_cast<std::size_t>(k)];
    if (drawn[static_cast<std::size_t>(k - shape_begin)]) n += std::ceil(shape_area(s, mesh_of(m, s)) / (spacing * spacing));
  }
  return n;
}

}  // namespace splatsim
