#pragma once
// Host side of the rigid-body integrators (the step itself: kernels/rigid/step.hpp): a class
// owning one articulation's buffers and inputs, and energies.
#include <vector>

#include "kernels/rigid/step.hpp"
#include "rigid/dynamics.hpp"

namespace splatsim::rigid {

// ---------------------------------------------------------------- host
// Owns the model copy and buffers; inputs are public members, sized at construction
// (tau: nv, fext: 6 nlinks, pd: nv, springref: nv; all zero by default).
class ArticulationIntegrator {
 public:
  explicit ArticulationIntegrator(const ArticulationModel& m, Integrator integrator = Integrator::ImplicitFast);

  Integrator integrator;
  double dt;  // model timestep by default
  bool euler_implicit_damping = false;
  bool dense = false;
  std::vector<double> tau, fext, springref;
  std::vector<PdController> pd;

  // One step of dt; throws InputError on wrong state sizes, returns false if M was not
  // positive definite.
  bool step(std::vector<double>& qpos, std::vector<double>& qvel);
  // qacc = M^-1 f(q, v) with the current inputs.
  std::vector<double> forward(const std::vector<double>& qpos, const std::vector<double>& qvel);
  const std::vector<int>& dof_parent() const { return dof_parent_; }

 private:
  StepConfig config();
  StepWork work();
  ArticulationModel model_;
  std::vector<int> dof_parent_;
  std::vector<LinkState> st_;
  std::vector<double> buf_;
};

// Energies: kinetic 1/2 v^T M v; potential -sum m_i g . com_i + 1/2 sum K (q - springref)^2
// (hinge/slide, springref = 0).
double kinetic_energy(const ArticulationModel& m, const std::vector<double>& qpos, const std::vector<double>& qvel);
double potential_energy(const ArticulationModel& m, const std::vector<double>& qpos);

}  // namespace splatsim::rigid
