#pragma once
// Sort keys of (tile, Gaussian) pairs: one 64-bit integer
//   [ tile | depth | Gaussian index ]   (high to low bits)
// so one ascending sort groups the pairs by tile and orders each tile front to back. The depth
// field is the top bits of the IEEE pattern of the positive float camera z (monotone in z);
// the index field makes every key unique, so any correct sort gives the same order (ties in the
// truncated depth fall back to the index): the image is the same for any thread count or backend.
#include <cstdint>

#include "backends/kokkos_compat.hpp"

namespace splatsim::render {

struct TileKeyLayout {
  int index_bits = 1, tile_bits = 1, depth_bits = 31;

  KOKKOS_INLINE_FUNCTION std::uint64_t make(std::uint32_t tile, float depth, std::uint32_t index) const {
    union {
      float f;
      std::uint32_t u;
    } bits;
    bits.f = depth;  // > 0: the pattern is below 2^31 and increases with depth
    const std::uint64_t d = static_cast<std::uint64_t>(bits.u & 0x7fffffffu) >> (31 - depth_bits);
    return (static_cast<std::uint64_t>(tile) << (depth_bits + index_bits)) | (d << index_bits) | index;
  }
  KOKKOS_INLINE_FUNCTION std::uint32_t tile(std::uint64_t key) const {
    return static_cast<std::uint32_t>(key >> (depth_bits + index_bits));
  }
  KOKKOS_INLINE_FUNCTION std::uint32_t index(std::uint64_t key) const {
    return static_cast<std::uint32_t>(key & ((std::uint64_t(1) << index_bits) - 1));
  }
};

// Bits to hold 0 .. n-1 (at least 1).
inline int bits_for(std::uint64_t n) {
  int b = 1;
  while ((std::uint64_t(1) << b) < n) ++b;
  return b;
}

// Layout for n Gaussians and `tiles` tiles; depth_bits < 12 (over ~2^52 pairs of the two) means
// depth would be too coarse: the caller reports it.
inline TileKeyLayout tile_key_layout(std::uint64_t n, std::uint64_t tiles) {
  TileKeyLayout l;
  l.index_bits = bits_for(n);
  l.tile_bits = bits_for(tiles);
  l.depth_bits = 64 - l.index_bits - l.tile_bits;
  if (l.depth_bits > 31) l.depth_bits = 31;
  return l;
}

}  // namespace splatsim::render
