#include "io/gaussian_cloud.hpp"

namespace splatsim {

// Every array is sized for n Gaussians, normal included (count * 3 even when has_normals is
// false, so that callers never need to branch before indexing). Existing values are kept; new
// Gaussians get zeros everywhere except the identity rotation (1, 0, 0, 0).
void GaussianCloud::resize(std::size_t n) {
  const std::size_t old = rot.size() / 4;
  xyz.resize(n * 3, 0.0f);
  normal.resize(n * 3, 0.0f);
  f_dc.resize(n * 3, 0.0f);
  f_rest.resize(n * static_cast<std::size_t>(rest_per_gaussian()), 0.0f);
  opacity.resize(n, 0.0f);
  scale.resize(n * 3, 0.0f);
  rot.resize(n * 4, 0.0f);
  for (std::size_t i = old; i < n; ++i) rot[4 * i] = 1.0f;
  for (Extra& e : extras) e.values.resize(n, 0.0f);
  count = n;
}

GaussianCloud GaussianCloud::subset(const std::vector<std::uint32_t>& indices) const {
  GaussianCloud out;
  out.sh_degree = sh_degree;
  out.has_normals = has_normals;
  for (const Extra& e : extras) out.extras.push_back({e.name, {}});
  out.resize(indices.size());
  const std::size_t K = static_cast<std::size_t>(rest_per_gaussian());
  for (std::size_t i = 0; i < indices.size(); ++i) {
    const std::size_t g = indices[i];
    for (int a = 0; a < 3; ++a) {
      out.xyz[i * 3 + a] = xyz[g * 3 + a];
      out.normal[i * 3 + a] = normal[g * 3 + a];
      out.f_dc[i * 3 + a] = f_dc[g * 3 + a];
      out.scale[i * 3 + a] = scale[g * 3 + a];
    }
    for (int a = 0; a < 4; ++a) out.rot[i * 4 + a] = rot[g * 4 + a];
    for (std::size_t k = 0; k < K; ++k) out.f_rest[i * K + k] = f_rest[g * K + k];
    out.opacity[i] = opacity[g];
    for (std::size_t e = 0; e < extras.size(); ++e) out.extras[e].values[i] = extras[e].values[g];
  }
  return out;
}

void GaussianCloud::append(const GaussianCloud& o) {
  auto cat = [](std::vector<float>& a, const std::vector<float>& b) { a.insert(a.end(), b.begin(), b.end()); };
  cat(xyz, o.xyz);
  cat(normal, o.normal);
  cat(f_dc, o.f_dc);
  cat(f_rest, o.f_rest);
  cat(opacity, o.opacity);
  cat(scale, o.scale);
  cat(rot, o.rot);
  for (std::size_t e = 0; e < extras.size() && e < o.extras.size(); ++e) cat(extras[e].values, o.extras[e].values);
  count += o.count;
}

}  // namespace splatsim
