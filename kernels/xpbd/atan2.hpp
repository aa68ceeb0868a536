#pragma once
// atan2 for device code (Kokkos:: from 3.7, Kokkos::Experimental:: before; kmath has none yet).
#include "backends/kokkos_compat.hpp"

namespace splatsim::xpbd::detail {
template <class T>
KOKKOS_INLINE_FUNCTION T atan2(T y, T x) {
#if KOKKOS_VERSION >= 30700
  return Kokkos::atan2(y, x);
#else
  return Kokkos::Experimental::atan2(y, x);
#endif
}
}  // namespace splatsim::xpbd::detail
