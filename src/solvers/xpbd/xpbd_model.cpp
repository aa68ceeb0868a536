#include "solvers/xpbd/xpbd_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>

#include "solvers/xpbd/constraints.hpp"
#include "splat/selection.hpp"

namespace splatsim {

XpbdModel::XpbdModel() {
  for_each_constraint_type(XpbdConstraints{}, [&](auto c) {
    using C = decltype(c);
    XpbdHostConstraints s;
    s.name = C::name;
    s.arity = C::arity;
    s.num_params = C::num_params;
    s.rows = C::rows;
    constraints.push_back(std::move(s));
  });
}

int XpbdModel::add_particle(const Vec3d& p, const Vec3d& vel, double mass, double r) {
  x.push_back(p);
  v.push_back(vel);
  inv_mass.push_back(mass > 0 ? 1.0 / mass : 0.0);
  radius.push_back(r);
  return static_cast<int>(x.size()) - 1;
}

XpbdHostConstraints& XpbdModel::set(const std::string& type) {
  for (XpbdHostConstraints& s : constraints)
    if (s.name == type) return s;
  throw std::logic_error("xpbd: no constraint type \"" + type + "\"");
}
const XpbdHostConstraints& XpbdModel::set(const std::string& type) const {
  return const_cast<XpbdModel*>(this)->set(type);
}

void XpbdModel::add_constraint(const std::string& type, const std::vector<int>& particles,
                               const std::vector<double>& params, double compliance, int object) {
  add_constraint(type, particles, params, std::vector<double>{compliance}, object);
}

void XpbdModel::add_constraint(const std::string& type, const std::vector<int>& particles,
                               const std::vector<double>& params, const std::vector<double>& compliances, int object) {
  XpbdHostConstraints& s = set(type);
  if (static_cast<int>(compliances.size()) != s.rows)
    throw std::logic_error("xpbd: a " + type + " constraint has " + std::to_string(s.rows) + " rows (compliances)");
  if (static_cast<int>(particles.size()) != s.arity || static_cast<int>(params.size()) != s.num_params)
    throw std::logic_error("xpbd: a " + type + " constraint takes " + std::to_string(s.arity) + " particles and " +
                           std::to_string(s.num_params) + " rest values");
  for (int p : particles)
    if (p < 0 || p >= particle_count()) throw std::logic_error("xpbd: constraint particle out of range");
  s.idx.insert(s.idx.end(), particles.begin(), particles.end());
  s.params.insert(s.params.end(), params.begin(), params.end());
  s.compliance.insert(s.compliance.end(), compliances.begin(), compliances.end());
  s.object.push_back(object);
  s.colour_start.clear();
}

TriMesh make_grid_mesh(const Vec3d& center, const Vec3d& size, const int res[3], const Vec3d& rotation_deg) {
  int normal = 2;
  for (int a = 0; a < 3; ++a)
    if (size[a] == 0) normal = a;
  const int u = (normal + 1) % 3, w = (normal + 2) % 3;  // (u, w, normal) right-handed
  const int nu = res[u], nw = res[w];
  const std::array<double, 9> R = euler_xyz_deg_to_matrix(rotation_deg);
  TriMesh m;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nw; ++j) {
      double local[3] = {0, 0, 0};
      local[u] = size[u] * (double(i) / (nu - 1) - 0.5);
      local[w] = size[w] * (double(j) / (nw - 1) - 0.5);
      std::array<double, 3> p{};
      for (int r = 0; r < 3; ++r)
        p[size_t(r)] = center[r] + R[size_t(r * 3)] * local[0] + R[size_t(r * 3 + 1)] * local[1] + R[size_t(r * 3 + 2)] * local[2];
      m.vertices.push_back(p);
    }
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>(i * nw + j); };
  for (int i = 0; i + 1 < nu; ++i)
    for (int j = 0; j + 1 < nw; ++j) {
      const std::uint32_t a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if ((i + j) % 2 == 0) {
        m.faces.push_back({a, b, c});
        m.faces.push_back({a, c, d});
      } else {
        m.faces.push_back({a, b, d});
        m.faces.push_back({b, c, d});
      }
    }
  return m;
}

namespace {
Vec3d sub(const std::array<double, 3>& a, const std::array<double, 3>& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3d cross3(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm3(const Vec3d& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
}  // namespace

int add_cloth(XpbdModel& model, const std::string& name, const TriMesh& mesh, const ClothParams& prm, const Vec3d& color,
              double opacity) {
  const int obj = static_cast<int>(model.objects.size());
  XpbdObject o;
  o.name = name;
  o.begin = model.particle_count();
  o.tri_begin = static_cast<int>(model.triangles.size());
  o.color = color;
  o.opacity = opacity;
  o.self_collision = prm.self_collision;
  const size_t nv = mesh.vertices.size();
  std::vector<double> mass(nv, 0.0);
  for (const auto& f : mesh.faces) {
    const double area = 0.5 * norm3(cross3(sub(mesh.vertices[f[1]], mesh.vertices[f[0]]), sub(mesh.vertices[f[2]], mesh.vertices[f[0]])));
    for (int k = 0; k < 3; ++k) mass[f[size_t(k)]] += prm.density * area / 3;
  }
  for (size_t i = 0; i < nv; ++i) {
    const auto& p = mesh.vertices[i];
    // A vertex of no triangle would be massless: give it the mean mass so it stays finite.
    model.add_particle({p[0], p[1], p[2]}, prm.velocity, mass[i] > 0 ? mass[i] : 1e-6, prm.thickness);
  }
  const int base = o.begin;
  // Edges: (min, max) -> the triangles' wings, with the winding direction seen in each.
  struct EdgeUse {
    int wing[2] = {-1, -1};
    int from[2] = {-1, -1};  // the edge's first vertex in that triangle's winding
    int count = 0;
  };
  std::map<std::pair<int, int>, EdgeUse> edges;
  for (const auto& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = int(f[size_t(k)]), b = int(f[size_t((k + 1) % 3)]), c = int(f[size_t((k + 2) % 3)]);
      EdgeUse& e = edges[{std::min(a, b), std::max(a, b)}];
      if (e.count < 2) {
        e.wing[e.count] = c;
        e.from[e.count] = a;
      }
      ++e.count;
    }
    model.triangles.push_back({base + int(f[0]), base + int(f[1]), base + int(f[2])});
  }
  auto pos = [&](int i) { return model.x[size_t(base + i)]; };
  for (const auto& [key, e] : edges) {
    const Vec3d pa = pos(key.first), pb = pos(key.second);
    const double len = norm3({pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]});
    model.add_constraint("distance", {base + key.first, base + key.second}, {len}, prm.stretch_compliance, obj);
  }
  for (const auto& [key, e] : edges) {
    if (e.count != 2) continue;  // boundary or non-manifold edge: no bending across it
    // A = (from, to, wingA): particles (wingA, wingB, from, to) as dihedral_bending.hpp orders them.
    const int from = e.from[0], to = from == key.first ? key.second : key.first;
    std::vector<int> ids = {base + e.wing[0], base + e.wing[1], base + from, base + to};
    Vec3<double> p[4], g[4];
    for (int k = 0; k < 4; ++k) {
      const Vec3d q = model.x[size_t(ids[size_t(k)])];
      p[k] = vec3<double>(q[0], q[1], q[2]);
    }
    bool ok = false;
    if (prm.isometric_bending) {
      double k[4];
      xpbd::IsometricBending::coefficients<double>(p, k, ok);
      if (ok) model.add_constraint("isometric_bending", ids, {k[0], k[1], k[2], k[3]}, prm.bending_compliance, obj);
      continue;
    }
    const double theta0 = xpbd::DihedralBending::angle<double>(p, nullptr, ok);
    if (!ok) continue;  // a degenerate pair of triangles has no angle to keep
    model.add_constraint("bending", ids, {std::cos(theta0), std::sin(theta0)}, prm.bending_compliance, obj);
  }
  for (const ClothParams::Pin& pin : prm.pins) {
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < nv; ++i) {
      const Vec3d q = pos(int(i));
      const double d = norm3({q[0] - pin.point[0], q[1] - pin.point[1], q[2] - pin.point[2]});
      if (d < best_d) best_d = d, best = int(i);
    }
    if (pin.compliance == 0) {
      model.inv_mass[size_t(base + best)] = 0;
      model.x[size_t(base + best)] = pin.point;
      model.v[size_t(base + best)] = {0, 0, 0};
    } else {
      model.add_constraint("attachment", {base + best}, {pin.point[0], pin.point[1], pin.point[2]}, pin.compliance, obj);
    }
  }
  o.end = model.particle_count();
  o.tri_end = static_cast<int>(model.triangles.size());
  model.objects.push_back(o);
  return obj;
}

int add_soft_body(XpbdModel& model, const std::string& name, const Vec3d& center, const Vec3d& size, const int res[3],
                  const SoftBodyParams& prm, const Vec3d& color, double opacity) {
  const std::vector<std::uint8_t> all(size_t(res[0] - 1) * size_t(res[1] - 1) * size_t(res[2] - 1), 1);
  return add_soft_body(model, name, center, size, res, all, prm, color, opacity);
}

int add_soft_body(XpbdModel& model, const std::string& name, const Vec3d& center, const Vec3d& size, const int res[3],
                  const std::vector<std::uint8_t>& keep, const SoftBodyParams& prm, const Vec3d& color, double opacity) {
  const int obj = static_cast<int>(model.objects.size());
  XpbdObject o;
  o.name = name;
  o.kind = "soft_body";
  o.begin = model.particle_count();
  o.tri_begin = static_cast<int>(model.triangles.size());
  o.tet_begin = static_cast<int>(model.tets.size());
  o.color = color;
  o.opacity = opacity;
  // Lattice vertices used by a kept cell get particles, in lattice order.
  const auto vertex = [&](int i, int j, int k) { return (i * res[1] + j) * res[2] + k; };
  const auto cell_of = [&](int i, int j, int k) { return size_t((i * (res[1] - 1) + j) * (res[2] - 1) + k); };
  std::vector<int> particle(size_t(res[0]) * size_t(res[1]) * size_t(res[2]), -1);
  for (int i = 0; i + 1 < res[0]; ++i)
    for (int j = 0; j + 1 < res[1]; ++j)
      for (int k = 0; k + 1 < res[2]; ++k)
        if (keep[cell_of(i, j, k)])
          for (int c = 0; c < 8; ++c) particle[size_t(vertex(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)))] = 0;
  std::vector<Vec3d> pos;
  for (int i = 0; i < res[0]; ++i)
    for (int j = 0; j < res[1]; ++j)
      for (int k = 0; k < res[2]; ++k) {
        if (particle[size_t(vertex(i, j, k))] < 0) continue;
        particle[size_t(vertex(i, j, k))] = o.begin + static_cast<int>(pos.size());
        const int ijk[3] = {i, j, k};
        Vec3d p{};
        for (int a = 0; a < 3; ++a) p[a] = center[a] + size[a] * (double(ijk[a]) / (res[a] - 1) - 0.5);
        pos.push_back(p);
      }
  if (pos.empty()) throw std::runtime_error("soft body '" + name + "': no lattice cell is inside");
  auto id = [&](int i, int j, int k) { return particle[size_t(vertex(i, j, k))]; };
  // Kuhn subdivision: one tet per path from corner (0,0,0) to (1,1,1) along the axes.
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  std::vector<double> mass(pos.size(), 0.0);
  auto P = [&](int g) { return pos[size_t(g - o.begin)]; };
  auto volume = [&](const std::array<int, 4>& t) {
    const Vec3d a = P(t[0]), b = P(t[1]), c = P(t[2]), d = P(t[3]);
    const Vec3d e1{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2{c[0] - a[0], c[1] - a[1], c[2] - a[2]},
        e3{d[0] - a[0], d[1] - a[1], d[2] - a[2]};
    const Vec3d x = cross3(e2, e3);
    return (e1[0] * x[0] + e1[1] * x[1] + e1[2] * x[2]) / 6;
  };
  for (int i = 0; i + 1 < res[0]; ++i)
    for (int j = 0; j + 1 < res[1]; ++j)
      for (int k = 0; k + 1 < res[2]; ++k)
        for (const auto& pm : perms) {
          if (!keep[cell_of(i, j, k)]) break;
          int c[3] = {i, j, k};
          std::array<int, 4> t{};
          t[0] = id(c[0], c[1], c[2]);
          for (int s = 0; s < 3; ++s) {
            ++c[pm[s]];
            t[size_t(s + 1)] = id(c[0], c[1], c[2]);
          }
          if (volume(t) < 0) std::swap(t[2], t[3]);
          model.tets.push_back(t);
          const double v = volume(t);
          for (int q : t) mass[size_t(q - o.begin)] += prm.density * v / 4;
        }
  for (size_t q = 0; q < pos.size(); ++q) model.add_particle(pos[q], prm.velocity, mass[q], prm.thickness);
  const double E = prm.youngs_modulus, nu = prm.poisson_ratio;
  const double mu = E / (2 * (1 + nu));
  const bool incompressible = nu >= 0.5;
  const double lambda = incompressible ? 0 : E * nu / ((1 + nu) * (1 - 2 * nu));
  // Boundary faces: a face of one tet only, wound with its normal away from the tet's fourth vertex.
  std::map<std::array<int, 3>, std::pair<int, std::array<int, 3>>> faces;
  for (int t = o.tet_begin; t < static_cast<int>(model.tets.size()); ++t) {
    const std::array<int, 4>& q = model.tets[size_t(t)];
    const double v0 = volume(q);
    // Dm = [x1 - x0, x2 - x0, x3 - x0] (columns) and its inverse, row-major.
    double Dm[3][3];
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) Dm[a][c] = P(q[size_t(c + 1)])[a] - P(q[0])[a];
    const double det = 6 * v0;
    double inv[9];
    inv[0] = (Dm[1][1] * Dm[2][2] - Dm[1][2] * Dm[2][1]) / det;
    inv[1] = (Dm[0][2] * Dm[2][1] - Dm[0][1] * Dm[2][2]) / det;
    inv[2] = (Dm[0][1] * Dm[1][2] - Dm[0][2] * Dm[1][1]) / det;
    inv[3] = (Dm[1][2] * Dm[2][0] - Dm[1][0] * Dm[2][2]) / det;
    inv[4] = (Dm[0][0] * Dm[2][2] - Dm[0][2] * Dm[2][0]) / det;
    inv[5] = (Dm[0][2] * Dm[1][0] - Dm[0][0] * Dm[1][2]) / det;
    inv[6] = (Dm[1][0] * Dm[2][1] - Dm[1][1] * Dm[2][0]) / det;
    inv[7] = (Dm[0][1] * Dm[2][0] - Dm[0][0] * Dm[2][1]) / det;
    inv[8] = (Dm[0][0] * Dm[1][1] - Dm[0][1] * Dm[1][0]) / det;
    const std::vector<int> ids(q.begin(), q.end());
    std::vector<double> prm(inv, inv + 9);
    prm.push_back(incompressible ? 1.0 : 1 + mu / lambda);  // gamma
    model.add_constraint("neo_hookean", ids, prm, {1 / (mu * v0), incompressible ? 0.0 : 1 / (lambda * v0)}, obj);
    const int fidx[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};  // outward for a positive tet
    for (const auto& f : fidx) {
      std::array<int, 3> w = {q[size_t(f[0])], q[size_t(f[1])], q[size_t(f[2])]};
      std::array<int, 3> key = w;
      std::sort(key.begin(), key.end());
      auto it = faces.find(key);
      if (it == faces.end()) faces.emplace(key, std::make_pair(1, w));
      else ++it->second.first;
    }
  }
  for (const auto& [key, f] : faces)
    if (f.first == 1) model.triangles.push_back(f.second);
  o.end = model.particle_count();
  o.tri_end = static_cast<int>(model.triangles.size());
  o.tet_end = static_cast<int>(model.tets.size());
  model.objects.push_back(o);
  return obj;
}

int add_fluid_block(XpbdModel& model, const std::string& name, const Vec3d& center, const Vec3d& size, const int res[3],
                    const FluidParams& prm, const Vec3d& color, double opacity) {
  const double s = size[0] / (res[0] - 1);
  for (int a = 1; a < 3; ++a)
    if (std::fabs(size[a] / (res[a] - 1) - s) > 1e-9 * s)
      throw std::invalid_argument("fluid '" + name + "': the lattice spacing must be the same along every axis");
  XpbdObject o;
  o.name = name;
  o.kind = "fluid";
  o.begin = model.particle_count();
  o.tri_begin = o.tri_end = static_cast<int>(model.triangles.size());
  o.color = color;
  o.opacity = opacity;
  o.spacing = s;
  o.rest_density = prm.density;
  o.xsph = prm.xsph;
  for (int i = 0; i < res[0]; ++i)
    for (int j = 0; j < res[1]; ++j)
      for (int k = 0; k < res[2]; ++k) {
        const int ijk[3] = {i, j, k};
        Vec3d p{};
        for (int a = 0; a < 3; ++a) p[a] = center[a] + size[a] * (double(ijk[a]) / (res[a] - 1) - 0.5);
        model.add_particle(p, prm.velocity, prm.density * s * s * s, 0.5 * s);
      }
  o.end = model.particle_count();
  model.objects.push_back(o);
  return static_cast<int>(model.objects.size()) - 1;
}

void colour_constraints(XpbdModel& model) {
  const size_t np = model.x.size();
  for (XpbdHostConstraints& s : model.constraints) {
    const int n = s.size();
    const int ar = s.arity;
    constexpr int kWords = 4;  // up to 256 colours
    std::vector<std::array<std::uint64_t, kWords>> used(np, std::array<std::uint64_t, kWords>{});
    std::vector<int> colour(static_cast<size_t>(n), 0);
    int colours = 0;
    for (int c = 0; c < n; ++c) {
      std::array<std::uint64_t, kWords> taken{};
      for (int k = 0; k < ar; ++k) {
        const int p = s.idx[size_t(c * ar + k)];
        if (model.inv_mass[size_t(p)] == 0) continue;  // kinematic particles never move: no conflict
        for (int wd = 0; wd < kWords; ++wd) taken[size_t(wd)] |= used[size_t(p)][size_t(wd)];
      }
      int col = -1;
      for (int wd = 0; wd < kWords && col < 0; ++wd)
        if (~taken[size_t(wd)]) {
          std::uint64_t free = ~taken[size_t(wd)];
          int bit = 0;
          while (!(free & 1u)) free >>= 1, ++bit;
          col = wd * 64 + bit;
        }
      if (col < 0) throw std::runtime_error("xpbd: more than 256 colours needed for the " + s.name + " constraints");
      colour[size_t(c)] = col;
      colours = std::max(colours, col + 1);
      for (int k = 0; k < ar; ++k) {
        const int p = s.idx[size_t(c * ar + k)];
        used[size_t(p)][size_t(col / 64)] |= std::uint64_t(1) << (col % 64);
      }
    }
    std::vector<int> order(static_cast<size_t>(n));
    for (int c = 0; c < n; ++c) order[size_t(c)] = c;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return colour[size_t(a)] < colour[size_t(b)]; });
    XpbdHostConstraints out = s;
    for (int k = 0; k < n; ++k) {
      const int c = order[size_t(k)];
      for (int j = 0; j < ar; ++j) out.idx[size_t(k * ar + j)] = s.idx[size_t(c * ar + j)];
      for (int j = 0; j < s.num_params; ++j) out.params[size_t(k * s.num_params + j)] = s.params[size_t(c * s.num_params + j)];
      for (int j = 0; j < s.rows; ++j) out.compliance[size_t(k * s.rows + j)] = s.compliance[size_t(c * s.rows + j)];
      out.object[size_t(k)] = s.object[size_t(c)];
    }
    out.colour_start.assign(size_t(colours) + 1, 0);
    for (int c = 0; c < n; ++c) ++out.colour_start[size_t(colour[size_t(c)]) + 1];
    for (int k = 0; k < colours; ++k) out.colour_start[size_t(k) + 1] += out.colour_start[size_t(k)];
    if (n == 0) out.colour_start = {0};
    s = std::move(out);
  }
}

}  // namespace splatsim
