#pragma once
// MuJoCo 2.2.2 as the reference for the rigid-body tests: a model + data pair, and the relative
// error measure the tests assert on.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace splatsim::test {

struct Mj {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  explicit Mj(const std::string& path) {
    char err[1000] = "";
    m = mj_loadXML(path.c_str(), nullptr, err, sizeof(err));
    if (m) d = mj_makeData(m);
    EXPECT_NE(m, nullptr) << err;
  }
  ~Mj() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
  Mj(const Mj&) = delete;
  Mj& operator=(const Mj&) = delete;
};

// |a - b| / |b| (Euclidean norms).
inline double rel(const std::vector<double>& a, const std::vector<double>& b) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    num += (a[i] - b[i]) * (a[i] - b[i]);
    den += b[i] * b[i];
  }
  return std::sqrt(num) / std::max(std::sqrt(den), 1e-300);
}

}  // namespace splatsim::test
