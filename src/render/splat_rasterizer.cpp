#include "render/splat_rasterizer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <Kokkos_Sort.hpp>

#include "io/gaussian_cloud.hpp"
#include "kernels/render/blend_tile_row.hpp"
#include "kernels/render/project_gaussian.hpp"
#include "kernels/render/tile_keys.hpp"

namespace splatsim {

using render::PinholeCamera;
using render::TileKeyLayout;
using render::kTileSize;

void SplatRasterizer::upload(const std::vector<const GaussianCloud*>& clouds) {
  n_ = 0;
  degree_ = 0;
  for (const GaussianCloud* c : clouds) {
    n_ += c->count;
    degree_ = std::max(degree_, c->sh_degree);
  }
  xyz_ = Kokkos::View<float* [3], Device>("render_xyz", n_);
  scale_ = Kokkos::View<float* [3], Device>("render_scale", n_);
  rot_ = Kokkos::View<float* [4], Device>("render_rot", n_);
  opacity_ = Kokkos::View<float*, Device>("render_opacity", n_);
  sh_ = Kokkos::View<float* [3][16], Device>("render_sh", n_);
  auto hx = Kokkos::create_mirror_view(xyz_);
  auto hs = Kokkos::create_mirror_view(scale_);
  auto hr = Kokkos::create_mirror_view(rot_);
  auto ho = Kokkos::create_mirror_view(opacity_);
  auto hsh = Kokkos::create_mirror_view(sh_);
  std::size_t row = 0;
  for (const GaussianCloud* c : clouds) {
    const int k = (c->sh_degree + 1) * (c->sh_degree + 1) - 1;  // f_rest per channel
    for (std::size_t g = 0; g < c->count; ++g, ++row) {
      for (int a = 0; a < 3; ++a) {
        hx(row, a) = c->xyz[3 * g + a];
        hs(row, a) = std::exp(c->scale[3 * g + a]);
      }
      for (int a = 0; a < 4; ++a) hr(row, a) = c->rot[4 * g + a];
      ho(row) = 1.f / (1.f + std::exp(-c->opacity[g]));
      for (int ch = 0; ch < 3; ++ch) {
        hsh(row, ch, 0) = c->f_dc[3 * g + ch];
        for (int i = 1; i < 16; ++i)
          hsh(row, ch, i) = i <= k ? c->f_rest[g * 3 * k + ch * k + (i - 1)] : 0.f;
      }
    }
  }
  Kokkos::deep_copy(xyz_, hx);
  Kokkos::deep_copy(scale_, hs);
  Kokkos::deep_copy(rot_, hr);
  Kokkos::deep_copy(opacity_, ho);
  Kokkos::deep_copy(sh_, hsh);
}

namespace {

struct Projected {
  Kokkos::View<float* [2], Device> uv;
  Kokkos::View<float* [3], Device> conic, rgb;
  Kokkos::View<float*, Device> depth;
  Kokkos::View<int* [4], Device> rect;            // tx0 ty0 tx1 ty1
  Kokkos::View<std::uint64_t*, Device> offsets;  // exclusive scan of tiles touched; n + 1 entries
};

// Per Gaussian: footprint, colour for the view direction, tiles touched.
void project_all(const PinholeCamera& cam, int degree, const Kokkos::View<float* [3], Device>& xyz,
                 const Kokkos::View<float* [3], Device>& scale, const Kokkos::View<float* [4], Device>& rot,
                 const Kokkos::View<float*, Device>& opacity, const Kokkos::View<float* [3][16], Device>& sh, Projected& p) {
  const std::size_t n = xyz.extent(0);
  auto uv = p.uv;
  auto conic = p.conic;
  auto rgb = p.rgb;
  auto depth = p.depth;
  auto rect = p.rect;
  auto offsets = p.offsets;
  Kokkos::parallel_for(
      "render_project", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const std::size_t g) {
        const float mean[3] = {xyz(g, 0), xyz(g, 1), xyz(g, 2)};
        const float s[3] = {scale(g, 0), scale(g, 1), scale(g, 2)};
        const Quat<float> q{rot(g, 0), rot(g, 1), rot(g, 2), rot(g, 3)};
        const render::ScreenSplat ss = render::project_gaussian(cam, mean, s, q, opacity(g));
        uv(g, 0) = ss.u;
        uv(g, 1) = ss.v;
        conic(g, 0) = ss.ca;
        conic(g, 1) = ss.cb;
        conic(g, 2) = ss.cc;
        depth(g) = ss.depth;
        rect(g, 0) = ss.tx0;
        rect(g, 1) = ss.ty0;
        rect(g, 2) = ss.tx1;
        rect(g, 3) = ss.ty1;
        offsets(g) = ss.visible ? static_cast<std::uint64_t>(ss.tx1 - ss.tx0) * static_cast<std::uint64_t>(ss.ty1 - ss.ty0) : 0;
        if (!ss.visible) return;
        Vec3<float> dir = vec3(mean[0] - cam.pos[0], mean[1] - cam.pos[1], mean[2] - cam.pos[2]);
        const float len = norm(dir);
        dir = (1.f / len) * dir;
        for (int c = 0; c < 3; ++c) {
          float k[16];
          for (int i = 0; i < 16; ++i) k[i] = sh(g, c, i);
          rgb(g, c) = render::splat_colour(degree, k, dir);
        }
      });
}

}  // namespace

RenderedImage SplatRasterizer::render(const PinholeCamera& cam, const float background[3]) {
  const std::size_t n = n_;
  const int ntx = (cam.width + kTileSize - 1) / kTileSize, nty = (cam.height + kTileSize - 1) / kTileSize;
  const std::size_t tiles = static_cast<std::size_t>(ntx) * nty;
  Projected p;
  p.uv = Kokkos::View<float* [2], Device>("render_uv", n);
  p.conic = Kokkos::View<float* [3], Device>("render_conic", n);
  p.rgb = Kokkos::View<float* [3], Device>("render_rgb", n);
  p.depth = Kokkos::View<float*, Device>("render_depth", n);
  p.rect = Kokkos::View<int* [4], Device>("render_rect", n);
  p.offsets = Kokkos::View<std::uint64_t*, Device>("render_offsets", n + 1);
  auto now = [] {
    Kokkos::fence();
    return std::chrono::steady_clock::now();
  };
  auto secs = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  const auto t0 = now();
  project_all(cam, degree_, xyz_, scale_, rot_, opacity_, sh_, p);

  // Exclusive scan: offsets(g) = first pair slot of Gaussian g, offsets(n) = number of pairs.
  auto offsets = p.offsets;
  std::uint64_t pairs = 0;
  std::size_t visible = 0;
  Kokkos::parallel_reduce(
      "render_count_visible", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const std::size_t g, std::size_t& v) { v += offsets(g) > 0 ? 1 : 0; }, visible);
  Kokkos::parallel_scan(
      "render_scan", Kokkos::RangePolicy<ExecSpace>(0, n + 1),
      KOKKOS_LAMBDA(const std::size_t g, std::uint64_t& sum, const bool final) {
        const std::uint64_t c = offsets(g);
        if (final) offsets(g) = sum;
        sum += c;
      },
      pairs);
  stats_ = RenderStats{};
  stats_.gaussians = n;
  stats_.visible = visible;
  stats_.pairs = static_cast<std::size_t>(pairs);

  const TileKeyLayout layout = render::tile_key_layout(std::max<std::size_t>(n, 1), std::max<std::size_t>(tiles, 1));
  if (pairs >= (std::uint64_t(1) << 32))
    throw std::runtime_error("render: more than 2^32 (tile, Gaussian) pairs in one frame");
  if (layout.depth_bits < 12)
    throw std::runtime_error("render: too many Gaussians for this image size (sort key has under 12 depth bits)");
  Kokkos::View<std::uint64_t*, Device> keys("render_keys", pairs);
  {
    auto rect = p.rect;
    auto depth = p.depth;
    Kokkos::parallel_for(
        "render_emit_keys", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const std::size_t g) {
          std::uint64_t slot = offsets(g);
          if (offsets(g + 1) == slot) return;
          for (int ty = rect(g, 1); ty < rect(g, 3); ++ty)
            for (int tx = rect(g, 0); tx < rect(g, 2); ++tx)
              keys(slot++) = layout.make(static_cast<std::uint32_t>(ty * ntx + tx), depth(g), static_cast<std::uint32_t>(g));
        });
  }
  const auto t1 = now();
  if (pairs > 1) Kokkos::sort(keys);
  const auto t2 = now();

  // Each tile's range [range(t,0), range(t,1)) of the sorted keys; written once per boundary.
  Kokkos::View<std::uint64_t* [2], Device> range("render_tile_range", tiles);
  Kokkos::parallel_for(
      "render_tile_ranges", Kokkos::RangePolicy<ExecSpace>(0, pairs), KOKKOS_LAMBDA(const std::uint64_t i) {
        const std::uint32_t t = layout.tile(keys(i));
        if (i == 0 || layout.tile(keys(i - 1)) != t) range(t, 0) = i;
        if (i + 1 == pairs || layout.tile(keys(i + 1)) != t) range(t, 1) = i + 1;
      });

  // Gather what blending reads into sort order.
  Kokkos::View<float* [render::kPackedFloats], Kokkos::LayoutRight, Device> packed("render_packed", pairs);
  {
    auto uv = p.uv;
    auto conic = p.conic;
    auto rgb = p.rgb;
    auto opacity = opacity_;
    Kokkos::parallel_for(
        "render_gather", Kokkos::RangePolicy<ExecSpace>(0, pairs), KOKKOS_LAMBDA(const std::uint64_t i) {
          const std::uint32_t g = layout.index(keys(i));
          packed(i, render::kU) = uv(g, 0);
          packed(i, render::kV) = uv(g, 1);
          packed(i, render::kConicA) = conic(g, 0);
          packed(i, render::kConicB) = conic(g, 1);
          packed(i, render::kConicC) = conic(g, 2);
          packed(i, render::kOpacity) = opacity(g);
          packed(i, render::kRed) = rgb(g, 0);
          packed(i, render::kGreen) = rgb(g, 1);
          packed(i, render::kBlue) = rgb(g, 2);
        });
  }
  Kokkos::View<float** [3], Kokkos::LayoutRight, Device> image("render_image", cam.height, cam.width);
  Kokkos::View<float**, Kokkos::LayoutRight, Device> trans("render_transmittance", cam.height, cam.width);
  const float bg0 = background ? background[0] : 0.f, bg1 = background ? background[1] : 0.f,
              bg2 = background ? background[2] : 0.f;
  const int width = cam.width, height = cam.height;
  using Team = Kokkos::TeamPolicy<ExecSpace>;
  Kokkos::parallel_for(
      "render_blend_tiles", Team(static_cast<int>(tiles), Kokkos::AUTO),
      KOKKOS_LAMBDA(const typename Team::member_type& team) {
        const int t = team.league_rank();
        const int tx = t % ntx, ty = t / ntx;
        const std::uint32_t begin = static_cast<std::uint32_t>(range(t, 0)), end = static_cast<std::uint32_t>(range(t, 1));
        // One thread per run of render::kRun pixels of a tile row.
        constexpr int runs_per_row = kTileSize / render::kRun;
        Kokkos::parallel_for(Kokkos::TeamThreadRange(team, kTileSize * runs_per_row), [&](const int k) {
          const int x0 = tx * kTileSize + (k % runs_per_row) * render::kRun, y = ty * kTileSize + k / runs_per_row;
          if (x0 >= width || y >= height) return;
          render::PixelResult r[render::kRun];
          render::blend_run(x0 + 0.5f, y + 0.5f, packed, begin, end, r);
          for (int j = 0; j < render::kRun && x0 + j < width; ++j) {
            const int x = x0 + j;
            image(y, x, 0) = r[j].rgb[0] + r[j].transmittance * bg0;
            image(y, x, 1) = r[j].rgb[1] + r[j].transmittance * bg1;
            image(y, x, 2) = r[j].rgb[2] + r[j].transmittance * bg2;
            trans(y, x) = r[j].transmittance;
          }
        });
      });

  const auto t3 = now();
  stats_.project_s = secs(t0, t1);
  stats_.sort_s = secs(t1, t2);
  stats_.blend_s = secs(t2, t3);
  RenderedImage out;
  out.width = width;
  out.height = height;
  out.rgb.resize(static_cast<std::size_t>(width) * height * 3);
  out.transmittance.resize(static_cast<std::size_t>(width) * height);
  Kokkos::View<float** [3], Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryTraits<Kokkos::Unmanaged>> hi(
      out.rgb.data(), height, width);
  Kokkos::View<float**, Kokkos::LayoutRight, Kokkos::HostSpace, Kokkos::MemoryTraits<Kokkos::Unmanaged>> ht(
      out.transmittance.data(), height, width);
  Kokkos::deep_copy(hi, image);
  Kokkos::deep_copy(ht, trans);
  return out;
}

}  // namespace splatsim
