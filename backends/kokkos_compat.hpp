#pragma once
// The one place that hides Kokkos version differences from kernels.
//  - math: Kokkos::Experimental:: in 3.4-3.6, Kokkos:: from 3.7, Experimental gone in 4.3
//  - ScatterView lives in Kokkos::Experimental in every supported version.
//  - atomics: Kokkos::atomic_increment/atomic_decrement are deprecated in 4.x and gone when
//    Kokkos_ENABLE_DEPRECATED_CODE_4=OFF (as in 5.0); their replacements atomic_inc/atomic_dec
//    do not exist in 3.4.  Use Kokkos::atomic_add(p, T(1)) / atomic_fetch_add, valid in all.
#include <Kokkos_Core.hpp>
#include <Kokkos_ScatterView.hpp>
#include <type_traits>

namespace splatsim::kmath {
#if KOKKOS_VERSION >= 30700
using Kokkos::abs;
using Kokkos::cbrt;
using Kokkos::cos;
using Kokkos::exp;
using Kokkos::fabs;
using Kokkos::floor;
using Kokkos::fmax;
using Kokkos::fmin;
using Kokkos::isfinite;
using Kokkos::log;
using Kokkos::pow;
using Kokkos::sin;
using Kokkos::sqrt;
#else
using Kokkos::Experimental::cbrt;
using Kokkos::Experimental::cos;
using Kokkos::Experimental::exp;
using Kokkos::Experimental::fabs;
using Kokkos::Experimental::floor;
using Kokkos::Experimental::fmax;
using Kokkos::Experimental::fmin;
using Kokkos::Experimental::isfinite;
using Kokkos::Experimental::log;
using Kokkos::Experimental::pow;
using Kokkos::Experimental::sin;
using Kokkos::Experimental::sqrt;
template <class T>
KOKKOS_INLINE_FUNCTION T abs(T x) { return fabs(x); }
#endif

template <class T>
KOKKOS_INLINE_FUNCTION constexpr T min(T a, T b) { return b < a ? b : a; }
template <class T>
KOKKOS_INLINE_FUNCTION constexpr T max(T a, T b) { return a < b ? b : a; }
template <class T>
KOKKOS_INLINE_FUNCTION constexpr T clamp(T x, T lo, T hi) { return x < lo ? lo : (hi < x ? hi : x); }

// Machine epsilon without std::numeric_limits (not device-callable everywhere).
template <class T> struct Eps;
template <> struct Eps<float> { static constexpr float value = 1.1920929e-7f; };
template <> struct Eps<double> { static constexpr double value = 2.220446049250313e-16; };
}  // namespace splatsim::kmath

namespace splatsim {
namespace ksv = Kokkos::Experimental;  // ScatterView, ScatterSum, contribute, ...

// Whether a ScatterView type keeps one copy per thread (ScatterDuplicated: OpenMP) or scatters
// atomically into the one view (GPUs). Read from the type's own template argument, since
// ScatterView::internal_view_type is private from Kokkos 4.
template <class SV> struct scatter_is_duplicated;
template <class D, class L, class Dev, class Op, class Dup, class Contr>
struct scatter_is_duplicated<ksv::ScatterView<D, L, Dev, Op, Dup, Contr>>
    : std::is_same<Dup, ksv::ScatterDuplicated> {};
}
