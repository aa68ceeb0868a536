// libFuzzer target for the MJCF loader (src/rigid/mjcf_loader.cpp: tinyxml2 + the project's
// model builder, <include> resolution, defaults, keyframes) and `splatsim info`'s robot report.
// Input: the MJCF text, written as robot.xml; the folder also holds part.xml (a valid
// fragment to <include>), the input itself (self-inclusion: a cycle), small meshes and the
// files the seed robots include (common/*.xml: scripts/fuzz.sh passes their folder as
// SPLATSIM_FUZZ_MJCF_INCLUDES).
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

#include "common/errors.hpp"
#include "fuzz_support.hpp"
#include "rigid/mjcf_loader.hpp"
#include "rigid/robot_info.hpp"
#include "robot_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const splatsim_fuzz::WorkDir work = [] {
    splatsim_fuzz::WorkDir w;
    splatsim_fuzz::add_robot_assets(w);
    if (const char* inc = std::getenv("SPLATSIM_FUZZ_MJCF_INCLUDES"))  // the seeds' included files
      for (const char* name : {"visual.xml", "skybox.xml", "materials.xml"}) {
        std::ifstream in(std::string(inc) + "/" + name, std::ios::binary);
        const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        if (!text.empty()) w.write(std::string("common/") + name, text);
      }
    w.write("part.xml",
            std::string("<mujoco><worldbody><body name=\"inc\" pos=\"0 0 1\"><joint type=\"hinge\"/>"
                        "<geom type=\"capsule\" size=\"0.05 0.2\"/></body></worldbody></mujoco>\n"));
    return w;
  }();
  const std::string path = work.write("robot.xml", data, size);
  try {
    const splatsim::rigid::MjcfLoadResult r = splatsim::rigid::load_mjcf(path);
    splatsim_fuzz::check_model(r.model);
    for (const auto& k : r.keyframes)
      if (k.problem.empty()) splatsim_fuzz::expect(int(k.qpos.size()) == r.model.nq);
    (void)splatsim::rigid::robot_info_text(path);
  } catch (const splatsim::InputError&) {
    // a malformed or physically invalid robot, reported with file, element and line
  }
  return 0;
}
