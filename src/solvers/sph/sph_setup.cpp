#include "solvers/sph/sph_setup.hpp"

#include <array>
#include <cmath>
#include <functional>

#include "backends/exec_space.hpp"
#include "common/errors.hpp"
#include "kernels/sph/smoothing_kernel.hpp"
#include "solvers/mpm/mpm_colliders.hpp"
#include "scene/scene_table.hpp"
#include "solvers/sph/sph_keys.hpp"

namespace splatsim {

namespace {

std::vector<Vec3d> lattice_in(const Aabb& box, double r, const std::function<bool(const Vec3d&)>& inside) {
  std::vector<Vec3d> out;
  const double s = 2 * r;
  long n[3];
  for (int a = 0; a < 3; ++a) n[a] = static_cast<long>(std::floor((box.hi[a] - box.lo[a]) / s + 1e-9));
  for (long i = 0; i < n[0]; ++i)
    for (long j = 0; j < n[1]; ++j)
      for (long k = 0; k < n[2]; ++k) {
        const Vec3d q{box.lo[0] + r + s * double(i), box.lo[1] + r + s * double(j), box.lo[2] + r + s * double(k)};
        if (inside(q)) out.push_back(q);
      }
  return out;
}

// Lattice points of a mesh's bounding box where its SDF is negative (evaluated on the device).
std::vector<Vec3d> lattice_in_mesh(const ObjectSpec& o, const LoadedMesh& mesh, double r) {
  const Aabb box = mesh_bounds(mesh.mesh);
  const std::vector<Vec3d> candidates = lattice_in(box, r, [](const Vec3d&) { return true; });
  const int n = static_cast<int>(candidates.size());
  const auto sdf = make_shape_sdf(o.shape, &mesh, 0, r);
  Kokkos::View<Real* [3], Device> x("splatsim::sph::fill_candidates", n);
  auto hx = Kokkos::create_mirror_view(x);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) hx(i, a) = Real(candidates[size_t(i)][a]);
  Kokkos::deep_copy(x, hx);
  Kokkos::View<int*, Device> in("splatsim::sph::fill_inside", n);
  Kokkos::parallel_for(
      "splatsim::sph::fill_mesh", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
        const Real q[3] = {x(i, 0), x(i, 1), x(i, 2)};
        in(i) = sdf.distance(q) < Real(0) ? 1 : 0;
      });
  const auto hin = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), in);
  std::vector<Vec3d> out;
  for (int i = 0; i < n; ++i)
    if (hin(i)) out.push_back(candidates[size_t(i)]);
  return out;
}

}  // namespace

std::vector<SphObjectInit> prepare_sph_objects(const Scene& scene, const Assets& assets, const std::vector<int>& ids) {
  const double r = sph_settings(scene).particle_radius;
  std::vector<SphObjectInit> out;
  for (int id : ids) {
    const ObjectSpec& o = scene.objects[size_t(id)];
    SphObjectInit init;
    init.scene_index = id;
    if (o.from_splat)
      throw InputError("object '" + o.name + "' (sph): fluid objects are shapes or meshes, not splat selections");
    if (o.shape.kind == ShapeKind::Mesh) {
      init.particles = lattice_in_mesh(o, *assets.object_meshes[size_t(id)], r);
    } else {
      const Shape& s = o.shape;
      init.particles = lattice_in(s.bounds(), r, [&](const Vec3d& q) { return s.contains(q); });
    }
    for (Vec3d& q : init.particles)  // never outside the domain
      for (int a = 0; a < 3; ++a) q[a] = std::min(std::max(q[a], scene.domain.min[a]), scene.domain.max[a]);
    if (init.particles.empty())
      throw InputError("object '" + o.name + "' is too small for sph.particle_radius = " + fmt_number(r) +
                       " m: no particle (spacing " + fmt_number(2 * r) + " m) fits inside it");
    out.push_back(std::move(init));
  }
  return out;
}

double sph_lattice_kernel_sum(int kernel_kind, double h, double r) {
  const auto K = sph::SmoothingKernel<double>::make(kernel_kind, h);
  const int m = static_cast<int>(std::ceil(h / (2 * r))) + 1;
  double s = 0;
  for (int i = -m; i <= m; ++i)
    for (int j = -m; j <= m; ++j)
      for (int k = -m; k <= m; ++k) s += K.W(2 * r * std::sqrt(double(i * i + j * j + k * k)));
  return s;
}

std::array<double, 2> sph_wall_overlap(int kernel_kind, double h, double r) {
  const auto K = sph::SmoothingKernel<double>::make(kernel_kind, h);
  const int m = static_cast<int>(std::ceil(h / (2 * r))) + 1;
  double full = 0, one = 0, two = 0, three = 0;
  for (int i = -m; i <= m; ++i)
    for (int j = -m; j <= m; ++j)
      for (int k = -m; k <= m; ++k) {
        const double w = K.W(2 * r * std::sqrt(double(i * i + j * j + k * k)));
        full += w;
        if (i <= -1) one += w;
        if (i <= -1 && j <= -1) two += w;
        if (i <= -1 && j <= -1 && k <= -1) three += w;
      }
  one /= full, two /= full, three /= full;
  return {two / (one * one), three / (one * one * one)};
}

std::vector<double> sph_boundary_table(int kernel_kind, double h, double r, int n) {
  const auto K = sph::SmoothingKernel<double>::make(kernel_kind, h);
  // A(s) = 2 pi int_|s|^h W(q) q dq (the kernel integrated over the plane at distance s) and
  // Psi(d) = int_d^h A(s) ds, by the trapezoid rule on a fine grid from h down to -h.
  const int fine = 64 * (n - 1);
  const double ds = 2 * h / fine;
  std::vector<double> A(size_t(fine) + 1), P(size_t(fine) + 1);
  // A on |s| = k ds, k = 0 .. fine/2.
  std::vector<double> Ah(size_t(fine / 2) + 1, 0.0);
  for (int k = fine / 2 - 1; k >= 0; --k) {
    const double q0 = k * ds, q1 = (k + 1) * ds;
    Ah[size_t(k)] = Ah[size_t(k) + 1] + 2 * M_PI * 0.5 * ds * (K.W(q0) * q0 + K.W(q1) * q1);
  }
  for (int k = 0; k <= fine; ++k) A[size_t(k)] = Ah[size_t(std::abs(k - fine / 2))];  // s = -h + k ds
  P[size_t(fine)] = 0;
  for (int k = fine - 1; k >= 0; --k) P[size_t(k)] = P[size_t(k) + 1] + 0.5 * ds * (A[size_t(k)] + A[size_t(k) + 1]);
  // Calibration: the lattice's missing layers at d = r (the first layer off a wall) and d = 3 r
  // (the second), and the scale c(d) between them, so both layers start at the rest density.
  const int m = static_cast<int>(std::ceil(h / (2 * r))) + 1;
  double full = 0, miss1 = 0, miss3 = 0;
  for (int i = -m; i <= m; ++i)
    for (int j = -m; j <= m; ++j)
      for (int k = -m; k <= m; ++k) {
        const double w = K.W(2 * r * std::sqrt(double(i * i + j * j + k * k)));
        full += w;
        if (k <= -1) miss1 += w;
        if (k <= -2) miss3 += w;
      }
  auto psi_at = [&](double d) {
    const double at = (d + h) / ds;
    const int kk = std::min(static_cast<int>(at), fine - 1);
    const double w = at - kk;
    return (1 - w) * P[size_t(kk)] + w * P[size_t(kk) + 1];
  };
  const double c1 = miss1 / full / psi_at(r);
  const double p3 = psi_at(3 * r);
  const double c3 = p3 > 0 ? miss3 / full / p3 : c1;
  auto scale = [&](double d) {
    if (d <= r) return c1;
    if (d >= 3 * r) return c3;
    const double w = (d - r) / (2 * r);
    return (1 - w) * c1 + w * c3;
  };
  std::vector<double> out(size_t(n) * 2);
  const double step = 2 * h / (n - 1);
  for (int k = 0; k < n; ++k) {
    const double d = -h + k * step;
    out[size_t(k) * 2] = scale(d) * P[size_t(k) * 64];
  }
  // A, the gradient's magnitude, is calibrated on its own: at d = r and d = 3 r it equals the
  // gradient sum_missing grad W / sum_all W of the lattice layers the wall replaces, so the
  // density gradient of a resting lattice particle (fluid plus wall) is zero and a pressure field
  // pushes it no more than its neighbours (no spurious force at the wall). In between and beyond
  // the continuum's A = -dPsi/dd scaled by the interpolated factor.
  double g1 = 0, g3 = 0;  // |sum grad W| of the missing layers, per unit of sum W
  for (int i = -m; i <= m; ++i)
    for (int j = -m; j <= m; ++j)
      for (int k = -m; k <= m; ++k) {
        const double len = 2 * r * std::sqrt(double(i * i + j * j + k * k));
        const double gz = K.grad_factor(len) * (-2 * r * k);  // z-component of grad_i W(x_i - x_j), x_i = 0
        if (k <= -1) g1 += gz;
        if (k <= -2) g3 += gz;
      }
  g1 = std::abs(g1) / full, g3 = std::abs(g3) / full;
  auto a_at = [&](double d) {
    const double at = (d + h) / ds;
    const int kk = std::min(static_cast<int>(at), fine - 1);
    const double w = at - kk;
    return (1 - w) * A[size_t(kk)] + w * A[size_t(kk) + 1];
  };
  const double a1 = g1 / a_at(r);
  const double a3 = a_at(3 * r) > 0 ? g3 / a_at(3 * r) : a1;
  for (int k = 0; k < n; ++k) {
    const double d = -h + k * step;
    const double c = d <= r ? a1 : d >= 3 * r ? a3 : a1 + (a3 - a1) * (d - r) / (2 * r);
    out[size_t(k) * 2 + 1] = c * A[size_t(k) * 64];
  }
  return out;
}

}  // namespace splatsim
