#pragma once
// A short summary of a Gaussian cloud (what `splatsim info` prints), as text or JSON.
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "io/gaussian_cloud.hpp"

namespace splatsim {

struct PlyInfo {
  std::size_t count = 0;
  int sh_degree = 0;
  bool has_normals = false;
  // Ranges over the finite values only (NaN/Inf are left out and counted in nonfinite);
  // all NaN when there is no finite value (count 0).
  std::array<double, 3> bbox_min{};   // m
  std::array<double, 3> bbox_max{};
  double opacity_min = 0, opacity_max = 0;  // sigmoid(logit), 0..1
  double scale_min = 0, scale_max = 0;      // exp(log scale) over all three axes, m
  std::size_t nonfinite = 0;                // Gaussians with a NaN/Inf position, opacity or scale
  std::vector<std::string> extras;          // names of the extra properties, in file order
};

PlyInfo ply_info(const GaussianCloud& cloud);

// A few human-readable lines, '\n'-separated, without a trailing newline.
std::string format_ply_info(const PlyInfo& info);

// {"count", "sh_degree", "has_normals", "bbox": {"min": [..], "max": [..]},
//  "opacity": {"min", "max"}, "scale": {"min", "max"}, "nonfinite", "extras": [..]}
// (pretty-printed, 2-space indent; a range with no finite value is null).
std::string ply_info_json(const PlyInfo& info);

}  // namespace splatsim
