#pragma once
// `splatsim run`: plan, build the world, step frame by frame, write every output.
#include <ostream>
#include <string>

#include "scene/scene.hpp"

namespace splatsim {

struct RunOptions {
  std::string out_dir;              // overrides scene.output.dir when not empty
  std::ostream* progress = nullptr;  // one line per frame; null for silence
  // An output folder that holds a run (summary.json, ply/, state/ or checkpoint/) is refused
  // unless `overwrite` (its outputs are removed first) or `resume` (continue it from its last
  // checkpoint; `resume_anyway`: even if the scene or an asset changed since).
  bool overwrite = false;
  bool resume = false;
  bool resume_anyway = false;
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
// summary.json says "running" from the start and at every checkpoint; on SIGINT/SIGTERM the
// run finishes its frame, checkpoints, records "interrupted" and throws Interrupted.
RunResult run_scene(const Scene& scene, const RunOptions& options);

}  // namespace splatsim
