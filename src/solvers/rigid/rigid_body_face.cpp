// The rigid solver's body face (solvers/faces.hpp): link poses and twists, the collision
// shapes' SDFs on the device, and the fixed-point impulse accumulator couplers write into.
#include <cmath>

#include "geometry/sdf_factory.hpp"
#include "kernels/rigid/dynamics.hpp"
#include "solvers/rigid/rigid_solver.hpp"

namespace splatsim {

using rigid::M3;
using rigid::V3;

namespace {
// 2^-40 N s (and N m s) per unit: ~1e-12 resolution per contribution, 8e6 N s of headroom per link
// and substep. Powers of two keep q * quantum exact in double.
constexpr double kImpulseQuantum = 1.0 / 1099511627776.0;

// Half extents of the shape's solid in its own frame (mesh: the baked field's box).
void local_box(const rigid::CollisionShape& c, const rigid::ShapeMesh* mesh, double lo[3], double hi[3]) {
  const double r = c.size[0], h = c.size[1];
  double e[3] = {c.size[0], c.size[1], c.size[2]};
  switch (c.type) {
    case rigid::ShapeType::Sphere: e[0] = e[1] = e[2] = r; break;
    case rigid::ShapeType::Capsule: e[0] = e[1] = r; e[2] = h + r; break;
    case rigid::ShapeType::Cylinder: e[0] = e[1] = r; e[2] = h; break;
    case rigid::ShapeType::Box: break;
    case rigid::ShapeType::Mesh:
      for (int a = 0; a < 3; ++a) {
        lo[a] = mesh->sdf_origin[a];
        hi[a] = mesh->sdf_origin[a] + (mesh->sdf_n[a] - 1) * mesh->sdf_dx;
      }
      return;
  }
  for (int a = 0; a < 3; ++a) {
    lo[a] = -e[a];
    hi[a] = e[a];
  }
}

geometry::SdfShape<Real> analytic_shape(const rigid::CollisionShape& c) {
  const Real r = Real(c.size[0]), h = Real(c.size[1]);
  switch (c.type) {
    case rigid::ShapeType::Sphere: return geometry::sdf_sphere<Real>(r);
    case rigid::ShapeType::Capsule: return geometry::sdf_capsule<Real>(r, h);
    case rigid::ShapeType::Cylinder: return geometry::sdf_cylinder<Real>(r, h);
    default: return geometry::sdf_box<Real>(Real(c.size[0]), Real(c.size[1]), Real(c.size[2]));
  }
}
}  // namespace

void RigidSolver::build_body_face() {
  const rigid::ArticulationModel& m = stepper_->model();  // its meshes carry the baked fields
  std::vector<geometry::SdfGrid<Device>> grids(m.meshes.size());
  for (std::size_t i = 0; i < stepper_->shapes.size(); ++i) {
    const rigid::CollisionShape& c = stepper_->shapes[i];
    if (c.contype == 0 && c.conaffinity == 0) continue;  // never collides: no SDF for couplers either
    BodyShape b;
    b.link = c.link;
    b.friction = c.friction;
    b.name = c.link >= 0 ? model_.link_names[static_cast<std::size_t>(c.link)] : "world";
    if (c.type == rigid::ShapeType::Mesh) {
      const rigid::ShapeMesh& mesh = m.meshes[static_cast<std::size_t>(c.mesh)];
      geometry::SdfGrid<Device>& g = grids[static_cast<std::size_t>(c.mesh)];
      if (g.dist.size() == 0) {  // one device copy per mesh, shared by the shapes using it
        g.dist = decltype(g.dist)("splatsim::rigid::face_sdf", mesh.sdf_n[0], mesh.sdf_n[1], mesh.sdf_n[2]);
        Kokkos::View<const float***, Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryTraits<Kokkos::Unmanaged>>
            host(mesh.sdf.data(), mesh.sdf_n[0], mesh.sdf_n[1], mesh.sdf_n[2]);
        Kokkos::deep_copy(g.dist, host);
        g.dx = mesh.sdf_dx;
        for (int a = 0; a < 3; ++a) {
          g.n[a] = mesh.sdf_n[a];
          g.origin[a] = mesh.sdf_origin[a];
        }
      }
      b.sdf = geometry::make_sdf_sampler<Real, Device>(g);
    } else {
      b.sdf = geometry::make_sdf_sampler<Real, Device>(analytic_shape(c));
    }
    face_.shapes.push_back(std::move(b));
    face_shape_.push_back(static_cast<int>(i));
  }
  face_.link_names = model_.link_names;
  face_.links = decltype(face_.links)("splatsim::rigid::face_links", static_cast<std::size_t>(model_.nlinks()));
  face_.impulse = decltype(face_.impulse)("splatsim::rigid::face_impulse", static_cast<std::size_t>(model_.nlinks()));
  face_.linear_quantum = kImpulseQuantum;
  face_.angular_quantum = kImpulseQuantum;
  refresh_body_face(qvel_);
}

void RigidSolver::refresh_body_face(const std::vector<double>& qvel) {
  // Twists by the joint recursion: w = w_parent + Rw S_ang qd, v_o = v_parent + w_parent x (o - o_parent) + Rw S_lin qd.
  const int n = model_.nlinks();
  std::vector<V3> v(static_cast<std::size_t>(n)), w(static_cast<std::size_t>(n));
  std::vector<int> dynamic(static_cast<std::size_t>(n), 0);
  auto hl = Kokkos::create_mirror_view(face_.links);  // every entry is written below
  for (int l = 0; l < n; ++l) {
    const rigid::Link& L = model_.links[static_cast<std::size_t>(l)];
    const rigid::LinkState& s = st_[static_cast<std::size_t>(l)];
    V3 vl{{0, 0, 0}}, wl{{0, 0, 0}};
    int dyn = L.nv > 0;
    if (L.parent >= 0) {
      const std::size_t p = static_cast<std::size_t>(L.parent);
      wl = w[p];
      vl = v[p] + cross(w[p], s.pw - st_[p].pw);
      dyn = dyn || dynamic[p];
    }
    for (int k = 0; k < L.nv; ++k) {
      const double qd = qvel[static_cast<std::size_t>(L.dadr + k)];
      wl = wl + qd * (s.Rw * V3{{s.S[k][0], s.S[k][1], s.S[k][2]}});
      vl = vl + qd * (s.Rw * V3{{s.S[k][3], s.S[k][4], s.S[k][5]}});
    }
    v[static_cast<std::size_t>(l)] = vl;
    w[static_cast<std::size_t>(l)] = wl;
    dynamic[static_cast<std::size_t>(l)] = dyn;
    BodyLinkState& b = hl(l);
    const V3 com = s.pw + s.Rw * L.com;
    for (int a = 0; a < 3; ++a) {
      b.p[a] = Real(s.pw[a]);
      b.v[a] = Real(vl[a]);
      b.w[a] = Real(wl[a]);
      b.com[a] = Real(com[a]);
      for (int c = 0; c < 3; ++c) b.R[a][c] = Real(s.Rw(a, c));
    }
    b.mass = dyn ? Real(L.mass) : Real(0);
    b.dynamic = dyn;
  }
  Kokkos::deep_copy(face_.links, hl);
  // Place every shape's field in the world: x_world = Rw (R_s x + p_s) + o.
  const rigid::ArticulationModel& m = stepper_->model();
  for (std::size_t k = 0; k < face_.shapes.size(); ++k) {
    const rigid::CollisionShape& c = stepper_->shapes[static_cast<std::size_t>(face_shape_[k])];
    M3 R = rigid::quat_to_mat(c.quat);
    V3 t = c.pos;
    if (c.link >= 0) {
      const rigid::LinkState& s = st_[static_cast<std::size_t>(c.link)];
      R = s.Rw * R;
      t = s.pw + s.Rw * c.pos;
    }
    BodyShape& b = face_.shapes[k];
    for (int i = 0; i < 3; ++i) {
      b.sdf.shape.t[i] = Real(t[i]);
      for (int j = 0; j < 3; ++j) b.sdf.shape.R[i][j] = Real(R(i, j));
    }
    double lo[3], hi[3];
    local_box(c, c.type == rigid::ShapeType::Mesh ? &m.meshes[static_cast<std::size_t>(c.mesh)] : nullptr, lo, hi);
    for (int a = 0; a < 3; ++a) {  // world box of the transformed local box
      double wlo = t[a], whi = t[a];
      for (int j = 0; j < 3; ++j) {
        const double e1 = R(a, j) * lo[j], e2 = R(a, j) * hi[j];
        wlo += std::min(e1, e2);
        whi += std::max(e1, e2);
      }
      b.lo[a] = Real(wlo);
      b.hi[a] = Real(whi);
    }
  }
}

void RigidSolver::apply_face_impulses(double dt) {
  if (face_.impulse.extent(0) == 0) return;
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), face_.impulse);
  bool any = false;
  for (int l = 0; l < model_.nlinks(); ++l) {
    V3 J{{0, 0, 0}}, L{{0, 0, 0}};
    bool nonzero = false;
    for (int a = 0; a < 3; ++a) {
      J[a] = double(h(l, a)) * face_.linear_quantum;
      L[a] = double(h(l, 3 + a)) * face_.angular_quantum;
      nonzero = nonzero || h(l, a) != 0 || h(l, 3 + a) != 0;
    }
    if (!nonzero) continue;
    any = true;
    // The impulse over the substep as a constant wrench: force J/dt at the link origin, torque L/dt.
    const V3 origin = st_[static_cast<std::size_t>(l)].pw;
    apply_force(l, (1.0 / dt) * J, origin, (1.0 / dt) * L);
  }
  if (any) Kokkos::deep_copy(face_.impulse, 0LL);
}

}  // namespace splatsim
