#pragma once
// PD targets of a scripted robot (scene keyframes): targets are linear in time between
// keyframes, held before the first and after the last; the velocity target is the slope of
// the segment (zero while holding), so a tracking joint does not lag by kp^-1 kd v.
#include <cstddef>
#include <vector>

namespace splatsim::rigid {

class PdSchedule {
 public:
  PdSchedule() = default;
  // `targets[k]` holds one value per controlled dof at `times[k]` (increasing).
  PdSchedule(std::vector<double> times, std::vector<std::vector<double>> targets)
      : times_(std::move(times)), targets_(std::move(targets)) {}

  bool empty() const { return times_.empty(); }
  std::size_t dofs() const { return targets_.empty() ? 0 : targets_[0].size(); }

  // q*(t) and q*'(t) for every controlled dof.
  void at(double t, double* q, double* qd) const {
    const std::size_t n = dofs(), k = times_.size();
    if (k == 0) return;
    if (t <= times_[0] || k == 1) return hold(0, q, qd);
    if (t >= times_[k - 1]) return hold(k - 1, q, qd);
    std::size_t s = 0;
    while (times_[s + 1] < t) ++s;
    const double h = times_[s + 1] - times_[s], a = (t - times_[s]) / h;
    for (std::size_t i = 0; i < n; ++i) {
      q[i] = (1 - a) * targets_[s][i] + a * targets_[s + 1][i];
      qd[i] = (targets_[s + 1][i] - targets_[s][i]) / h;
    }
  }

 private:
  void hold(std::size_t k, double* q, double* qd) const {
    for (std::size_t i = 0; i < dofs(); ++i) {
      q[i] = targets_[k][i];
      qd[i] = 0;
    }
  }
  std::vector<double> times_;
  std::vector<std::vector<double>> targets_;
};

}  // namespace splatsim::rigid
