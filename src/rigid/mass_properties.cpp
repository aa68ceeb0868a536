#include "rigid/mass_properties.hpp"

#include <cmath>
#include <string>

#include "common/errors.hpp"

namespace splatsim::rigid {

MassProperties mesh_mass_properties(const TriMesh& mesh, double density, const std::string& what) {
  if (!(density > 0)) throw InputError(what + ": density must be > 0 kg/m^3");
  // Shift to the bounding-box centre first: the tetra sums then cancel less (round-off).
  const Aabb b = mesh_bounds(mesh);
  const V3 o{{0.5 * (b.lo[0] + b.hi[0]), 0.5 * (b.lo[1] + b.hi[1]), 0.5 * (b.lo[2] + b.hi[2])}};
  double vol = 0;
  V3 first{{0, 0, 0}};
  double second[3][3] = {};  // integral of x_i x_j over the solid (about o)
  for (const auto& f : mesh.faces) {
    V3 v[3];
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) v[k][a] = mesh.vertices[f[k]][a] - o[a];
    const double det = dot(v[0], cross(v[1], v[2]));  // 6 x signed tetra volume
    vol += det / 6;
    for (int a = 0; a < 3; ++a) first[a] += det / 24 * (v[0][a] + v[1][a] + v[2][a]);
    // Integral of x_i x_j over the tetra (0, v0, v1, v2): det/120 (sum_k v_k,i v_k,j + s_i s_j).
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const double si = v[0][i] + v[1][i] + v[2][i], sj = v[0][j] + v[1][j] + v[2][j];
        second[i][j] += det / 120 * (v[0][i] * v[0][j] + v[1][i] * v[1][j] + v[2][i] * v[2][j] + si * sj);
      }
  }
  const double extent = std::max({b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]});
  if (!(vol > 1e-12 * extent * extent * extent))
    throw InputError(what + ": the mesh encloses no positive volume (" + std::to_string(vol) +
                     " m^3): it must be closed and oriented outwards to give a rigid body's mass");
  MassProperties mp;
  mp.volume = vol;
  mp.mass = density * vol;
  const V3 c = (1.0 / vol) * first;
  mp.com = o + c;
  // Covariance about the centre of mass, then I = tr(C) 1 - C.
  double C[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C[i][j] = density * (second[i][j] - vol * c[i] * c[j]);
  const double tr = C[0][0] + C[1][1] + C[2][2];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) mp.inertia(i, j) = (i == j ? tr : 0.0) - C[i][j];
  return mp;
}

M3 solid_box_inertia(double m, const V3& h) {
  M3 I{};
  I(0, 0) = m / 3 * (h[1] * h[1] + h[2] * h[2]);
  I(1, 1) = m / 3 * (h[0] * h[0] + h[2] * h[2]);
  I(2, 2) = m / 3 * (h[0] * h[0] + h[1] * h[1]);
  return I;
}

M3 solid_sphere_inertia(double m, double r) {
  M3 I{};
  for (int k = 0; k < 3; ++k) I(k, k) = 0.4 * m * r * r;
  return I;
}

M3 solid_cylinder_inertia(double m, double r, double h) {
  M3 I{};
  I(0, 0) = I(1, 1) = m * (3 * r * r + 4 * h * h) / 12;  // length 2h
  I(2, 2) = 0.5 * m * r * r;
  return I;
}

}  // namespace splatsim::rigid
