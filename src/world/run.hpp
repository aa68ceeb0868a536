#pragma once
// `splatsim run`: plan, build the world, step frame by frame, write every output.
#include <ostream>
#include <string>

#include "scene/scene.hpp"

namespace splatsim {

struct RunOptions {
  std::string out_dir;              // overrides scene.output.dir when not empty
  std::ostream* progress = nullptr;  // one line per frame; null for silence
};

struct RunResult {
  std::string out_dir;
  int frames_written = 0;
  long long substeps = 0;
  std::size_t particles = 0;
  double wall_seconds = 0;
};

// Output directory a run of `scene` writes to (scene's output.dir, else out/<scene stem>).
std::string default_out_dir(const Scene& scene);

// Throws InputError before creating anything for bad input; on NumericalError the frames
// written so far stay valid, summary.json records the failure, and the error is rethrown.
RunResult run_scene(const Scene& scene, const RunOptions& options);

}  // namespace splatsim
