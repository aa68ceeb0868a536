#pragma once
// The execution space a kernel test runs on; CMake builds each tests/kernels file once per
// enabled backend with SPLATSIM_TEST_EXEC_SPACE set. Host tests use the engine's ExecSpace.
#include "backends/exec_space.hpp"

namespace splatsim::test {
#ifdef SPLATSIM_TEST_EXEC_SPACE
using TestExecSpace = SPLATSIM_TEST_EXEC_SPACE;
#else
using TestExecSpace = splatsim::ExecSpace;
#endif
using TestDevice = Kokkos::Device<TestExecSpace, TestExecSpace::memory_space>;
}  // namespace splatsim::test
