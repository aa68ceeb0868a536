#include "world/world.hpp"

#include <algorithm>
#include <chrono>
#include <string>

#include "common/errors.hpp"

namespace splatsim {

World::World(const Scene& scene, const Assets& assets, const Plan& plan, const SolverRegistry& registry)
    : sim_(scene.sim) {
  // Exports keep the splat's layout (SH degree, normals, extras); without one, full INRIA degree 3.
  layout_.sh_degree = assets.splat ? assets.splat->sh_degree : 3;
  layout_.has_normals = assets.splat ? assets.splat->has_normals : true;
  if (assets.splat)
    for (const GaussianCloud::Extra& e : assets.splat->extras) layout_.extras.push_back({e.name, {}});
  memory_ = estimate_plan_memory(scene, assets, plan, registry);
  check_plan_memory(scene, memory_, device_memory());
  for (const SolverPlan& s : plan.solvers)
    solvers_.push_back(registry.find(s.solver)->create(scene, assets, s.objects));
  for (const CouplerPlan& c : plan.couplers)
    couplers_.push_back({c, c.info->create(scene, *find(c.first), *find(c.second))});
  solver_seconds_.assign(solvers_.size(), 0.0);
  coupler_seconds_.assign(couplers_.size(), 0.0);
}

Solver* World::find(const std::string& name) const {
  for (const auto& s : solvers_)
    if (s->name() == name) return s.get();
  return nullptr;
}

std::size_t World::particle_count() const {
  std::size_t n = 0;
  for (const auto& s : solvers_) n += s->particle_count();
  return n;
}

double World::next_dt() const { return dt_and_limiter(nullptr); }

std::string World::dt_limiter() const {
  std::string who;
  dt_and_limiter(&who);
  return who;
}

namespace {
// Runs f, waits for its kernels, and adds the wall time to `seconds`.
template <class F>
void timed(double& seconds, F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  Kokkos::fence();
  seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

double World::dt_and_limiter(std::string* who) const {
  double dt = sim_.max_dt;
  if (who) *who = "simulation.max_dt";
  for (std::size_t i = 0; i < solvers_.size(); ++i) {
    double d = 0;
    timed(solver_seconds_[i], [&] { d = solvers_[i]->stable_dt(sim_.cfl); });
    if (d < dt && who) *who = "solver '" + solvers_[i]->name() + "'";
    dt = std::min(dt, d);
  }
  for (std::size_t i = 0; i < couplers_.size(); ++i) {
    double d = 0;
    timed(coupler_seconds_[i], [&] { d = couplers_[i].coupler->stable_dt(sim_.cfl); });
    if (d < dt && who) *who = "coupler '" + couplers_[i].plan.mechanism + "'";
    dt = std::min(dt, d);
  }
  return dt;
}

void World::couple(CouplingSlot slot, const StepContext& ctx) {
  for (std::size_t i = 0; i < couplers_.size(); ++i)
    if (couplers_[i].plan.slot == slot) timed(coupler_seconds_[i], [&] { couplers_[i].coupler->couple(ctx); });
}

double World::substep(double dt_limit) {
  StepContext ctx;
  ctx.t = time_;
  ctx.dt = std::min(next_dt(), dt_limit);
  ctx.step = steps_;
  const std::size_t n = solvers_.size();
  for (std::size_t i = 0; i < n; ++i) timed(solver_seconds_[i], [&] { solvers_[i]->predict(ctx); });
  couple(CouplingSlot::AfterPredict, ctx);
  for (std::size_t i = 0; i < n; ++i) timed(solver_seconds_[i], [&] { solvers_[i]->project(ctx); });
  couple(CouplingSlot::AfterProject, ctx);
  for (std::size_t i = 0; i < n; ++i) timed(solver_seconds_[i], [&] { solvers_[i]->finish(ctx); });
  time_ += ctx.dt;
  last_dt_ = ctx.dt;
  ++steps_;
  for (std::size_t i = 0; i < n; ++i) timed(solver_seconds_[i], [&] { solvers_[i]->check(ctx); });
  return ctx.dt;
}

void World::checkpoint(Checkpoint& c) {
  c.value("time", time_);
  c.value("steps", steps_);
  c.value("last_dt", last_dt_);
  c.vector("solver_seconds", solver_seconds_);
  c.vector("coupler_seconds", coupler_seconds_);
  for (const auto& s : solvers_) {
    auto scope = c.scope("solver." + s->name());
    s->checkpoint(c);
  }
  for (std::size_t i = 0; i < couplers_.size(); ++i) {
    auto scope = c.scope("coupler." + std::to_string(i) + "." + couplers_[i].plan.mechanism);
    couplers_[i].coupler->checkpoint(c);
  }
}

void World::advance_to(double t_end, const std::function<void()>& tick) {
  // Land exactly on t_end: never overshoot, and do not leave a sliver smaller than 1e-9 of a frame.
  while (t_end - time_ > 1e-12 * std::max(1.0, t_end)) {
    double limit = t_end - time_;
    const double dt = next_dt();
    if (!(dt >= min_dt()))  // NaN too
      throw NumericalError("numerical failure: the time step collapsed to " + std::to_string(dt) + " s at t = " +
                           std::to_string(time_) + " s (set by " + dt_limiter() + "), below " +
                           std::to_string(min_dt()) + " s = 1e-8 of a frame: the run could not finish. A state "
                           "moving absurdly fast, or an absurd stiffness or density, causes this.");
    if (tick && steps_ % 1024 == 1023) tick();
    // Round-off slivers join the last step; a remainder between 1 and 2 steps becomes two even ones.
    if (limit > dt * (1 + 1e-6) && limit < 2 * dt) limit = 0.5 * limit;
    substep(limit);
  }
  time_ = t_end;
}

StateFrame World::state(int frame) const {
  StateFrame f;
  f.frame = frame;
  f.time = time_;
  f.step = steps_;
  for (const auto& s : solvers_) s->append_state(f);
  return f;
}

GaussianCloud World::gaussians() const {
  GaussianCloud c = layout_;
  for (const auto& s : solvers_) s->append_gaussians(c);
  return c;
}

EnergyBudget World::energy() const {
  EnergyBudget e;
  for (const auto& s : solvers_) {
    const EnergyBudget es = s->energy();
    e.kinetic += es.kinetic;
    e.potential += es.potential;
    e.elastic += es.elastic;
  }
  return e;
}

}  // namespace splatsim
