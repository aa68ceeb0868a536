#pragma once
// Splat Gaussians that a solver moves (MPM tracers, rigid bodies from the splat): their rest
// shape (log scale, rotation, SH rest coefficients) on the device, and the export that writes
// them, deformed by a per-Gaussian F (Σ' = F Σ Fᵀ, SH turned by the rotation of F) at new
// centres, with their original colour, opacity, normals and extra properties.
#include <cstdint>
#include <memory>
#include <vector>

#include "backends/exec_space.hpp"
#include "io/gaussian_cloud.hpp"

namespace splatsim {

class DrivenGaussians {
 public:
  using Positions = Kokkos::View<Real* [3], Device>;
  using Deformations = Kokkos::View<Real* [3][3], Device>;

  DrivenGaussians() = default;
  // `sources`: indices into `splat` of the Gaussians, in the order of the x/F Views later.
  DrivenGaussians(std::shared_ptr<const GaussianCloud> splat, std::vector<std::uint32_t> sources);

  int size() const { return static_cast<int>(sources_.size()); }
  const std::vector<std::uint32_t>& sources() const { return sources_; }
  std::size_t device_bytes() const;
  // Initial centres and identity deformations, for a solver's own x/F Views.
  void initial_state(Positions x, Deformations F) const;
  // Appends size() Gaussians at centres x, deformed by F.
  void append(GaussianCloud& cloud, const Positions& x, const Deformations& F) const;

 private:
  std::shared_ptr<const GaussianCloud> splat_;
  std::vector<std::uint32_t> sources_;
  Kokkos::View<float* [3], Device> rest_scale_;  // log sigma
  Kokkos::View<float* [4], Device> rest_rot_;
  Kokkos::View<float**, Device> rest_sh_;        // (N, 3K) f_rest order
};

}  // namespace splatsim
