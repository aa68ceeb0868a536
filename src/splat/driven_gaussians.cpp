#include "splat/driven_gaussians.hpp"

#include "kernels/splat/drive_gaussians.hpp"
#include "splat/sh_tables.hpp"

namespace splatsim {

DrivenGaussians::DrivenGaussians(std::shared_ptr<const GaussianCloud> splat, std::vector<std::uint32_t> sources)
    : splat_(std::move(splat)), sources_(std::move(sources)) {
  const GaussianCloud& c = *splat_;
  const int nt = size(), K = c.rest_per_gaussian();
  rest_scale_ = decltype(rest_scale_)("splatsim::splat::rest_scale", nt);
  rest_rot_ = decltype(rest_rot_)("splatsim::splat::rest_rot", nt);
  rest_sh_ = decltype(rest_sh_)("splatsim::splat::rest_sh", nt, K);
  auto ts = Kokkos::create_mirror_view(rest_scale_);
  auto tr = Kokkos::create_mirror_view(rest_rot_);
  auto tsh = Kokkos::create_mirror_view(rest_sh_);
  for (int t = 0; t < nt; ++t) {
    const std::size_t g = sources_[static_cast<std::size_t>(t)];
    for (int a = 0; a < 3; ++a) ts(t, a) = c.scale[g * 3 + a];
    for (int a = 0; a < 4; ++a) tr(t, a) = c.rot[g * 4 + a];
    for (int j = 0; j < K; ++j) tsh(t, j) = c.f_rest[g * static_cast<std::size_t>(K) + static_cast<std::size_t>(j)];
  }
  Kokkos::deep_copy(rest_scale_, ts);
  Kokkos::deep_copy(rest_rot_, tr);
  Kokkos::deep_copy(rest_sh_, tsh);
}

std::size_t DrivenGaussians::device_bytes() const {
  return static_cast<std::size_t>(size()) * 7 * sizeof(float) + rest_sh_.span() * sizeof(float);
}

void DrivenGaussians::initial_state(Positions x, Deformations F) const {
  auto tx = Kokkos::create_mirror_view(x);
  auto tF = Kokkos::create_mirror_view(F);
  for (int t = 0; t < size(); ++t) {
    const std::size_t g = sources_[static_cast<std::size_t>(t)];
    for (int a = 0; a < 3; ++a) {
      tx(t, a) = Real(splat_->xyz[g * 3 + a]);
      for (int b = 0; b < 3; ++b) tF(t, a, b) = Real(a == b ? 1 : 0);
    }
  }
  Kokkos::deep_copy(x, tx);
  Kokkos::deep_copy(F, tF);
}

void DrivenGaussians::append(GaussianCloud& cloud, const Positions& x, const Deformations& F) const {
  const GaussianCloud& src = *splat_;
  const int nt = size(), K = src.rest_per_gaussian();
  Kokkos::View<float* [3], Device> log_scale("splatsim::splat::driven_scale", nt);
  Kokkos::View<float* [4], Device> rot("splatsim::splat::driven_rot", nt);
  Kokkos::View<float**, Device> sh("splatsim::splat::driven_sh", nt, K);
  splat::drive_gaussians(ExecSpace(), F, rest_scale_, rest_rot_, rest_sh_, src.sh_degree, sh_rotation_tables(), log_scale,
                         rot, sh);
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x);
  auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), log_scale);
  auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), rot);
  auto hsh = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sh);
  const std::size_t first = cloud.count;
  cloud.resize(first + static_cast<std::size_t>(nt));
  const int Kout = cloud.rest_per_gaussian();
  for (int t = 0; t < nt; ++t) {
    const std::size_t g = first + static_cast<std::size_t>(t), s = sources_[static_cast<std::size_t>(t)];
    for (int a = 0; a < 3; ++a) {
      cloud.xyz[g * 3 + a] = static_cast<float>(hx(t, a));
      cloud.f_dc[g * 3 + a] = src.f_dc[s * 3 + a];
      cloud.scale[g * 3 + a] = hs(t, a);
      cloud.normal[g * 3 + a] = src.normal[s * 3 + a];
    }
    for (int c = 0; c < 4; ++c) cloud.rot[g * 4 + c] = hr(t, c);
    cloud.opacity[g] = src.opacity[s];
    for (int j = 0; j < K && j < Kout; ++j) cloud.f_rest[g * std::size_t(Kout) + std::size_t(j)] = hsh(t, j);
    for (std::size_t e = 0; e < cloud.extras.size() && e < src.extras.size(); ++e)
      cloud.extras[e].values[g] = src.extras[e].values[s];
  }
}

}  // namespace splatsim
