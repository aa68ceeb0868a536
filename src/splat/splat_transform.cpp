#include "splat/splat_transform.hpp"

#include <cmath>

#include "kernels/math/small_matrix.hpp"
#include "kernels/splat/sh_rotation.hpp"
#include "splat/selection.hpp"
#include "splat/sh_tables.hpp"

namespace splatsim {

bool SplatTransform::identity() const {
  static const std::array<double, 9> I{{1, 0, 0, 0, 1, 0, 0, 0, 1}};
  return scale == 1 && R == I && t[0] == 0 && t[1] == 0 && t[2] == 0;
}

SplatTransform splat_transform_of(const SplatSpec& splat) {
  SplatTransform tf;
  tf.scale = splat.scale;
  tf.R = euler_xyz_deg_to_matrix(splat.rotation_deg);
  for (int a = 0; a < 3; ++a) tf.t[std::size_t(a)] = splat.translation[a];
  return tf;
}

namespace {
// x -> s R x + t with R, s, t given (the inverse is the same map with R^T, 1/s, -R^T t / s).
void apply(GaussianCloud& c, double s, const std::array<double, 9>& R, const std::array<double, 3>& t) {
  // The rotation's unit quaternion (w, x, y, z) (Shepperd's method: R is orthonormal here).
  double q[4];
  const double tr = R[0] + R[4] + R[8];
  if (tr > 0) {
    const double k = 2 * std::sqrt(1 + tr);
    q[0] = 0.25 * k; q[1] = (R[7] - R[5]) / k; q[2] = (R[2] - R[6]) / k; q[3] = (R[3] - R[1]) / k;
  } else if (R[0] > R[4] && R[0] > R[8]) {
    const double k = 2 * std::sqrt(1 + R[0] - R[4] - R[8]);
    q[0] = (R[7] - R[5]) / k; q[1] = 0.25 * k; q[2] = (R[1] + R[3]) / k; q[3] = (R[2] + R[6]) / k;
  } else if (R[4] > R[8]) {
    const double k = 2 * std::sqrt(1 + R[4] - R[0] - R[8]);
    q[0] = (R[2] - R[6]) / k; q[1] = (R[1] + R[3]) / k; q[2] = 0.25 * k; q[3] = (R[5] + R[7]) / k;
  } else {
    const double k = 2 * std::sqrt(1 + R[8] - R[0] - R[4]);
    q[0] = (R[3] - R[1]) / k; q[1] = (R[2] + R[6]) / k; q[2] = (R[5] + R[7]) / k; q[3] = 0.25 * k;
  }
  const double log_s = std::log(s);
  Mat3<double> Rm;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Rm(i, j) = R[std::size_t(i * 3 + j)];
  const int K = c.rest_per_gaussian() / 3;
  const ShRotationTables& tab = sh_rotation_tables();
  double rest[45];
  for (std::size_t g = 0; g < c.count; ++g) {
    float* x = &c.xyz[g * 3];
    const double p[3] = {x[0], x[1], x[2]};
    for (int a = 0; a < 3; ++a) x[a] = float(s * (R[a * 3] * p[0] + R[a * 3 + 1] * p[1] + R[a * 3 + 2] * p[2]) + t[a]);
    if (!c.normal.empty()) {
      float* n = &c.normal[g * 3];
      const double m[3] = {n[0], n[1], n[2]};
      for (int a = 0; a < 3; ++a) n[a] = float(R[a * 3] * m[0] + R[a * 3 + 1] * m[1] + R[a * 3 + 2] * m[2]);
    }
    for (int a = 0; a < 3; ++a) c.scale[g * 3 + a] = float(c.scale[g * 3 + a] + log_s);
    float* r = &c.rot[g * 4];
    const double w = r[0], rx = r[1], ry = r[2], rz = r[3];  // q_R * q: orientation R R_g
    r[0] = float(q[0] * w - q[1] * rx - q[2] * ry - q[3] * rz);
    r[1] = float(q[0] * rx + q[1] * w + q[2] * rz - q[3] * ry);
    r[2] = float(q[0] * ry - q[1] * rz + q[2] * w + q[3] * rx);
    r[3] = float(q[0] * rz + q[1] * ry - q[2] * rx + q[3] * w);
    if (K > 0) {
      float* f = &c.f_rest[g * std::size_t(3 * K)];
      for (int k = 0; k < 3 * K; ++k) rest[k] = f[k];
      rotate_sh_channels(Rm, c.sh_degree, tab, rest, 3, K);
      for (int k = 0; k < 3 * K; ++k) f[k] = float(rest[k]);
    }
  }
}
}  // namespace

void to_simulation_frame(GaussianCloud& cloud, const SplatTransform& tf) {
  if (!tf.identity()) apply(cloud, tf.scale, tf.R, tf.t);
}

void to_capture_frame(GaussianCloud& cloud, const SplatTransform& tf) {
  if (tf.identity()) return;
  std::array<double, 9> Rt;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Rt[std::size_t(i * 3 + j)] = tf.R[std::size_t(j * 3 + i)];
  std::array<double, 3> t;
  for (int a = 0; a < 3; ++a)
    t[std::size_t(a)] = -(Rt[std::size_t(a * 3)] * tf.t[0] + Rt[std::size_t(a * 3 + 1)] * tf.t[1] +
                          Rt[std::size_t(a * 3 + 2)] * tf.t[2]) / tf.scale;
  apply(cloud, 1 / tf.scale, Rt, t);
}

}  // namespace splatsim
