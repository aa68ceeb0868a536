// libFuzzer target for the scene parser (src/scene/, with every solver's, material's and
// coupler's registered keys) and the planner that reads its result (src/plan/plan.cpp).
// Input: the text of a scene .toml. A parsed scene must hold what the parser promises (below);
// the plan is then made from it, as `splatsim plan` does. Built by fuzz/CMakeLists.txt (the
// sanitize preset), run by scripts/fuzz.sh.
#include <cmath>
#include <string>

#include "common/errors.hpp"
#include "couplers/registry.hpp"
#include "fuzz_support.hpp"
#include "plan/plan.hpp"
#include "scene/scene.hpp"
#include "solvers/registry.hpp"

using splatsim_fuzz::expect;

namespace {

bool finite(const splatsim::Vec3d& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

// What parse_scene guarantees about a scene it returns.
void check_scene(const splatsim::Scene& s) {
  expect(!s.objects.empty());
  expect(s.sim.duration > 0 && std::isfinite(s.sim.duration));
  expect(s.sim.fps > 0 && std::isfinite(s.sim.fps));
  expect(s.sim.max_dt > 0 && s.sim.cfl > 0);
  expect(finite(s.sim.gravity));
  expect(finite(s.domain.min) && finite(s.domain.max));
  for (int a = 0; a < 3; ++a) expect(s.domain.min[a] < s.domain.max[a]);
  for (const splatsim::ObjectSpec& o : s.objects) {
    expect(!o.name.empty() && !o.solver.empty());
    expect(finite(o.velocity));
    expect(o.opacity > 0 && o.opacity < 1);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const splatsim::Scene scene = splatsim::parse_scene(text, "/fuzz/scene.toml");
    check_scene(scene);
    const splatsim::Plan plan = splatsim::make_plan(scene, splatsim::SolverRegistry::builtin());
    expect(!plan.solvers.empty());
    (void)splatsim::plan_text(scene, plan);
  } catch (const splatsim::InputError&) {
    // malformed or out-of-range scene, reported with file, line and key
  }
  return 0;
}
