#pragma once
// Host-side 3D Gaussian Splatting data in the INRIA .ply conventions:
// opacity as a logit, scale as log(sigma), rotation as a quaternion (w, x, y, z),
// colours as spherical-harmonic coefficients (f_dc = degree 0; f_rest channel-major).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace splatsim {

struct GaussianCloud {
  std::size_t count = 0;
  int sh_degree = 0;                 // 0..3: f_rest has 3 * ((deg + 1)^2 - 1) values
  bool has_normals = true;
  std::vector<float> xyz;            // count * 3, m
  std::vector<float> normal;         // count * 3 (zeros in trained files)
  std::vector<float> f_dc;           // count * 3
  std::vector<float> f_rest;         // count * rest_per_gaussian(), in file order f_rest_0..
  std::vector<float> opacity;        // count, logit
  std::vector<float> scale;          // count * 3, log of the standard deviations
  std::vector<float> rot;            // count * 4, (w, x, y, z)
  struct Extra {
    std::string name;
    std::vector<float> values;       // count
  };
  std::vector<Extra> extras;         // other per-vertex float properties, carried through

  int rest_per_gaussian() const { return 3 * ((sh_degree + 1) * (sh_degree + 1) - 1); }
  void resize(std::size_t n);        // sizes every array for n Gaussians
  GaussianCloud subset(const std::vector<std::uint32_t>& indices) const;  // same layout, those rows
  void append(const GaussianCloud& other);  // rows of a cloud with the same layout
};

constexpr double kShC0 = 0.28209479177387814;  // Y_0^0: colour = 0.5 + kShC0 * f_dc

}  // namespace splatsim
