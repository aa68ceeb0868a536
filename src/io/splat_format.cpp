#include "io/splat_format.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace splatsim {

namespace {
unsigned char to_byte(double v) { return static_cast<unsigned char>(std::clamp(std::lround(v), 0L, 255L)); }
}  // namespace

std::string to_splat_bytes(const GaussianCloud& c) {
  std::string out(c.count * kSplatBytesPerGaussian, '\0');
  for (std::size_t g = 0; g < c.count; ++g) {
    char* p = &out[g * kSplatBytesPerGaussian];
    float f[6];
    for (int k = 0; k < 3; ++k) {
      f[k] = c.xyz[3 * g + k];
      f[3 + k] = std::exp(c.scale[3 * g + k]);
    }
    std::memcpy(p, f, sizeof f);  // the format is little endian, as every machine we build for
    unsigned char* b = reinterpret_cast<unsigned char*>(p + 24);
    for (int k = 0; k < 3; ++k) b[k] = to_byte(255.0 * (0.5 + kShC0 * c.f_dc[3 * g + k]));
    b[3] = to_byte(255.0 / (1.0 + std::exp(-static_cast<double>(c.opacity[g]))));
    double q[4], n = 0;
    for (int k = 0; k < 4; ++k) n += (q[k] = c.rot[4 * g + k]) * q[k];
    n = n > 0 ? 1.0 / std::sqrt(n) : 0.0;
    if (n == 0) q[0] = 1, n = 1;  // a zero quaternion in a file: the identity
    for (int k = 0; k < 4; ++k) b[4 + k] = to_byte(q[k] * n * 128.0 + 128.0);
  }
  return out;
}

}  // namespace splatsim
