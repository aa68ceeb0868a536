#include "assets/sdf_cache.hpp"

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <vector>

#include "io/atomic_file.hpp"

namespace splatsim {

namespace {

constexpr char kMagic[8] = {'S', 'P', 'S', 'D', 'F', '0', '0', '1'};

struct Fnv {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ull;
  }
  template <class T>
  void value(const T& v) { bytes(&v, sizeof v); }
};

struct Header {
  char magic[8];
  std::uint64_t key;
  std::int32_t n[3];
  std::int32_t has_grad;
  double origin[3], dx, band;
};

std::string path_for(std::uint64_t key) {
  const std::string dir = sdf_cache_dir();
  if (dir.empty()) return "";
  char name[32];
  std::snprintf(name, sizeof name, "%016llx.sdf", static_cast<unsigned long long>(key));
  return (std::filesystem::path(dir) / name).string();
}

bool load(const std::string& path, std::uint64_t key, SdfBake& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  Header h;
  if (!in.read(reinterpret_cast<char*>(&h), sizeof h)) return false;
  if (std::memcmp(h.magic, kMagic, 8) != 0 || h.key != key) return false;
  for (int a = 0; a < 3; ++a)
    if (h.n[a] <= 0 || h.n[a] > 4096) return false;
  const std::size_t nodes = std::size_t(h.n[0]) * std::size_t(h.n[1]) * std::size_t(h.n[2]);
  geometry::SdfGrid<Device> g;
  g.dist = decltype(g.dist)("splatsim::sdf_cache::dist", h.n[0], h.n[1], h.n[2]);
  auto hd = Kokkos::create_mirror_view(g.dist);
  if (!in.read(reinterpret_cast<char*>(hd.data()), std::streamsize(nodes * sizeof(float)))) return false;
  if (h.has_grad) {
    g.grad = decltype(g.grad)("splatsim::sdf_cache::grad", h.n[0], h.n[1], h.n[2], 3);
    auto hg = Kokkos::create_mirror_view(g.grad);
    if (!in.read(reinterpret_cast<char*>(hg.data()), std::streamsize(3 * nodes * sizeof(float)))) return false;
    Kokkos::deep_copy(g.grad, hg);
  }
  Kokkos::deep_copy(g.dist, hd);
  for (int a = 0; a < 3; ++a) {
    g.n[a] = h.n[a];
    g.origin[a] = h.origin[a];
  }
  g.dx = h.dx;
  g.band = h.band;
  out.grid = g;
  out.stats = SdfBakeStats{};
  out.stats.nodes = nodes;
  return true;
}

void store(const std::string& path, std::uint64_t key, const SdfBake& b) {
  const geometry::SdfGrid<Device>& g = b.grid;
  Header h{};
  std::memcpy(h.magic, kMagic, 8);
  h.key = key;
  for (int a = 0; a < 3; ++a) {
    h.n[a] = g.n[a];
    h.origin[a] = g.origin[a];
  }
  h.dx = g.dx;
  h.band = g.band;
  h.has_grad = g.grad.size() > 0;
  const auto hd = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), g.dist);
  std::string bytes(reinterpret_cast<const char*>(&h), sizeof h);
  bytes.append(reinterpret_cast<const char*>(hd.data()), hd.size() * sizeof(float));
  if (h.has_grad) {
    const auto hg = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), g.grad);
    bytes.append(reinterpret_cast<const char*>(hg.data()), hg.size() * sizeof(float));
  }
  try {
    std::filesystem::create_directories(std::filesystem::path(path).parent_path());
    write_file_atomic(path, bytes);
  } catch (const std::exception&) {
    // Not fatal: the cache is an optimisation (read-only home, full disk).
  }
}

}  // namespace

std::string sdf_cache_dir() {
  if (const char* d = std::getenv("SPLATSIM_CACHE_DIR"); d && *d) return d;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return (std::filesystem::path(x) / "splatsim" / "sdf").string();
  if (const char* home = std::getenv("HOME"); home && *home)
    return (std::filesystem::path(home) / ".cache" / "splatsim" / "sdf").string();
  return "";
}

std::uint64_t sdf_cache_key(const TriMesh& mesh, const SdfBakeOptions& o) {
  Fnv f;
  f.bytes(kMagic, sizeof kMagic);
  f.value(mesh.vertices.size());
  if (!mesh.vertices.empty()) f.bytes(mesh.vertices.data(), mesh.vertices.size() * sizeof(mesh.vertices[0]));
  f.value(mesh.faces.size());
  if (!mesh.faces.empty()) f.bytes(mesh.faces.data(), mesh.faces.size() * sizeof(mesh.faces[0]));
  f.value(o.resolution);
  f.value(o.dx);
  f.value(o.band);
  f.value(o.gradient);
  f.value(o.sign);
  f.value(o.winding_threshold);
  f.value(o.winding_beta);
  f.value(o.vote_rays);
  return f.h;
}

namespace {
std::ostream* g_bake_progress = nullptr;
}  // namespace

void set_sdf_bake_progress(std::ostream* out) { g_bake_progress = out; }

SdfBake bake_sdf_cached(const TriMesh& mesh, const SdfBakeOptions& options, bool* cached, const std::string& label) {
  const std::uint64_t key = sdf_cache_key(mesh, options);
  const std::string path = path_for(key);
  SdfBake b;
  if (!path.empty() && load(path, key, b)) {
    if (cached) *cached = true;
    return b;
  }
  if (cached) *cached = false;
  const auto t0 = std::chrono::steady_clock::now();
  if (g_bake_progress) *g_bake_progress << "splatsim: baking SDF for " << label << " (" << mesh.faces.size() << " triangles) ..." << std::flush;
  try {
    b = bake_sdf(mesh, options);
  } catch (...) {
    if (g_bake_progress) *g_bake_progress << std::endl;  // end the progress line before the error
    throw;
  }
  if (g_bake_progress)
    *g_bake_progress << " " << std::fixed << std::setprecision(1)
                     << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s"
                     << std::defaultfloat << std::endl;
  if (!path.empty()) store(path, key, b);
  return b;
}

}  // namespace splatsim
