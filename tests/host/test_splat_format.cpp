// The .splat layout that `splatsim view` embeds (io/splat_format.hpp): every field of one
// Gaussian at its byte offset, with the conversions (exp of the log scale, sigmoid of the
// opacity logit, 0.5 + C0 f_dc, the normalised quaternion at q * 128 + 128) checked by value.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "io/splat_format.hpp"

using namespace splatsim;

TEST(SplatFormat, FieldsAtTheirOffsetsWithTheViewerConventions) {
  GaussianCloud c;
  c.resize(2);
  const float xyz[6] = {1.5f, -2.25f, 0.125f, 0, 0, 0};
  const float log_scale[6] = {std::log(0.01f), std::log(0.02f), std::log(0.5f), 0, 0, 0};
  const float dc[6] = {0, 1, -1, 10, -10, 0};  // the second one saturates
  const float rot[8] = {2, 0, 0, 2, 0, 0, 0, 0};  // not normalised; the second is zero
  for (int k = 0; k < 6; ++k) c.xyz[k] = xyz[k], c.scale[k] = log_scale[k], c.f_dc[k] = dc[k];
  for (int k = 0; k < 8; ++k) c.rot[k] = rot[k];
  c.opacity[0] = 0.0f;    // sigmoid 0.5
  c.opacity[1] = 40.0f;   // sigmoid 1

  const std::string b = to_splat_bytes(c);
  ASSERT_EQ(b.size(), 2 * kSplatBytesPerGaussian);
  float f[6];
  std::memcpy(f, b.data(), sizeof f);
  EXPECT_EQ(f[0], 1.5f);
  EXPECT_EQ(f[1], -2.25f);
  EXPECT_EQ(f[2], 0.125f);
  EXPECT_NEAR(f[3], 0.01f, 1e-8);
  EXPECT_NEAR(f[4], 0.02f, 1e-8);
  EXPECT_NEAR(f[5], 0.5f, 1e-7);
  const auto* u = reinterpret_cast<const unsigned char*>(b.data());
  EXPECT_EQ(u[24], 128);                                          // 255 * 0.5, rounded
  EXPECT_EQ(u[25], std::lround(255 * (0.5 + kShC0)));            // 200
  EXPECT_EQ(u[26], std::lround(255 * (0.5 - kShC0)));            // 55
  EXPECT_EQ(u[27], 128);                                          // opacity 0.5
  EXPECT_EQ(u[28], std::lround(128 + 128 / std::sqrt(2.0)));     // w = 1/sqrt 2
  EXPECT_EQ(u[29], 128);
  EXPECT_EQ(u[30], 128);
  EXPECT_EQ(u[31], std::lround(128 + 128 / std::sqrt(2.0)));     // z = 1/sqrt 2
  const unsigned char* v = u + kSplatBytesPerGaussian;
  EXPECT_EQ(v[24], 255);  // clamped
  EXPECT_EQ(v[25], 0);
  EXPECT_EQ(v[27], 255);
  EXPECT_EQ(v[28], 255);  // zero quaternion -> identity, w = 1 -> 256 clamped to 255
  EXPECT_EQ(v[29], 128);
}
