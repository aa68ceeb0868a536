#include "couplers/body_impulses.hpp"

#include <algorithm>
#include <cmath>

namespace splatsim {

std::vector<long long> linear_totals(const BodyFace& f) {
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), f.impulse);
  std::vector<long long> t(3, 0);
  for (std::size_t l = 0; l < h.extent(0); ++l)
    for (int a = 0; a < 3; ++a) t[std::size_t(a)] += h(l, a);
  return t;
}

double shape_speed(const BodyShape& s, const BodyLinkState& b) {
  double r2 = 0, v2 = 0, w2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double far = std::max(std::abs(double(s.lo[a] - b.p[a])), std::abs(double(s.hi[a] - b.p[a])));
    r2 += far * far;
    v2 += double(b.v[a]) * double(b.v[a]);
    w2 += double(b.w[a]) * double(b.w[a]);
  }
  return std::sqrt(v2) + std::sqrt(w2 * r2);
}

double max_shape_speed(const BodyFace& face) {
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), face.links);
  double vmax = 0;
  for (const BodyShape& s : face.shapes)
    if (s.link >= 0) vmax = std::max(vmax, shape_speed(s, h(s.link)));
  return vmax;
}

double add_impulse(const BodyFace& face, const std::vector<long long>& before, const std::vector<long long>& after,
                   double total[3]) {
  double mag2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double J = double(after[std::size_t(a)] - before[std::size_t(a)]) * face.linear_quantum;
    total[a] += J;
    mag2 += J * J;
  }
  return std::sqrt(mag2);
}

}  // namespace splatsim
