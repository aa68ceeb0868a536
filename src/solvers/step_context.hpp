#pragma once
// What every stage of a substep receives: the World's one clock and the execution space
// instance the stage's kernels run on. No solver or coupler keeps a time of its own.
#include <cstdint>

#include "backends/exec_space.hpp"

namespace splatsim {

struct StepContext {
  double t = 0;            // time at the start of the substep, s
  double dt = 0;           // length of the substep, s
  std::int64_t step = 0;   // index of this substep (0 for the first)
  ExecSpace exec{};        // kernels of every stage launch on this instance
  double t_end() const { return t + dt; }
};

}  // namespace splatsim
