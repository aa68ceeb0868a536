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

}  // namespace splatsim
