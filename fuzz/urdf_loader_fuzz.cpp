// libFuzzer target for the URDF loader (src/rigid/urdf_loader.cpp, urdfdom + the project's own
// checks) and `splatsim info`'s robot report (src/rigid/robot_info.cpp).
// Input: one option byte (bit 0: floating base, bit 1: visual shapes, bit 2: also `info`'s report,
// which reads the visual meshes: assimp's OBJ reader takes ~0.3 s an input under ASan, so only
// inputs that ask for it pay), then the URDF text, written as robot.urdf next to small meshes
// under meshes/ (fuzz_support.hpp).
#include <string>

#include "common/errors.hpp"
#include "fuzz_support.hpp"
#include "rigid/robot_info.hpp"
#include "rigid/urdf_loader.hpp"
#include "robot_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const splatsim_fuzz::WorkDir work = [] {
    splatsim_fuzz::WorkDir w;
    splatsim_fuzz::add_robot_assets(w);
    return w;
  }();
  if (size == 0) return 0;
  splatsim::rigid::UrdfLoadOptions opt;
  opt.floating_base = data[0] & 1;
  opt.visual_shapes = data[0] & 2;
  const std::string path = work.write("robot.urdf", data + 1, size - 1);
  try {
    const splatsim::rigid::UrdfLoadResult r = splatsim::rigid::load_urdf(path, opt);
    splatsim_fuzz::check_model(r.model);
    for (const auto& g : r.geoms) splatsim_fuzz::expect(g.body >= 0 && g.body < r.model.nbodies());
    if (data[0] & 4) (void)splatsim::rigid::robot_info_text(path);
  } catch (const splatsim::InputError&) {
    // a malformed or physically invalid robot, reported with file, link and reason
  }
  return 0;
}
