#pragma once
// Execution and memory spaces of this build, chosen by SPLATSIM_BACKEND at configure time.
#include <Kokkos_Core.hpp>

namespace splatsim {
#if defined(SPLATSIM_BACKEND_SERIAL)
using ExecSpace = Kokkos::Serial;
#elif defined(SPLATSIM_BACKEND_OPENMP)
using ExecSpace = Kokkos::OpenMP;
#elif defined(SPLATSIM_BACKEND_CUDA)
using ExecSpace = Kokkos::Cuda;
#elif defined(SPLATSIM_BACKEND_HIP)
#if KOKKOS_VERSION >= 40000
using ExecSpace = Kokkos::HIP;
#else
using ExecSpace = Kokkos::Experimental::HIP;
#endif
#else
using ExecSpace = Kokkos::DefaultExecutionSpace;
#endif
using MemSpace = ExecSpace::memory_space;
using Device = Kokkos::Device<ExecSpace, MemSpace>;

#if defined(SPLATSIM_SINGLE_PRECISION)
using Real = float;
#else
using Real = double;
#endif

// Host-side summary of the backend for banners, plan output and summary.json.
inline const char* exec_space_name() { return ExecSpace::name(); }
}  // namespace splatsim
