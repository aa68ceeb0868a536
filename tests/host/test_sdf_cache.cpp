// The baked-SDF disk cache: a second bake of the same mesh and options comes from disk and is
// bit-identical; any change of mesh or options misses; a damaged file is ignored and replaced.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "assets/sdf_cache.hpp"
#include "support/test_meshes.hpp"

using namespace splatsim;
namespace fs = std::filesystem;

namespace {
std::vector<float> host_dist(const SdfBake& b) {
  const auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), b.grid.dist);
  return std::vector<float>(h.data(), h.data() + h.size());
}
}  // namespace

TEST(SdfCache, SecondBakeComesFromDiskBitIdentical) {
  const fs::path dir = fs::temp_directory_path() / ("splatsim_sdf_cache_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ::setenv("SPLATSIM_CACHE_DIR", dir.c_str(), 1);
  const TriMesh ball = test::icosphere(3, 0.2);
  SdfBakeOptions o;
  o.resolution = 24;
  bool cached = true;
  const SdfBake a = bake_sdf_cached(ball, o, &cached);
  EXPECT_FALSE(cached);
  const SdfBake b = bake_sdf_cached(ball, o, &cached);
  EXPECT_TRUE(cached);
  EXPECT_EQ(host_dist(a), host_dist(b));
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(a.grid.n[k], b.grid.n[k]);
    EXPECT_EQ(a.grid.origin[k], b.grid.origin[k]);
  }
  EXPECT_EQ(a.grid.dx, b.grid.dx);
  EXPECT_EQ(a.grid.grad.size(), b.grid.grad.size());
  // Other options or another mesh: a different key, a fresh bake.
  SdfBakeOptions o2 = o;
  o2.resolution = 25;
  EXPECT_NE(sdf_cache_key(ball, o), sdf_cache_key(ball, o2));
  TriMesh moved = ball;
  moved.vertices[0][0] += 1e-12;
  EXPECT_NE(sdf_cache_key(ball, o), sdf_cache_key(moved, o));
  // A truncated file is not trusted: baked again (and rewritten).
  ASSERT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  const fs::path file = fs::directory_iterator(dir)->path();
  fs::resize_file(file, fs::file_size(file) / 2);
  const SdfBake c = bake_sdf_cached(ball, o, &cached);
  EXPECT_FALSE(cached);
  EXPECT_EQ(host_dist(a), host_dist(c));
  bake_sdf_cached(ball, o, &cached);
  EXPECT_TRUE(cached);
  ::unsetenv("SPLATSIM_CACHE_DIR");
  fs::remove_all(dir);
}
