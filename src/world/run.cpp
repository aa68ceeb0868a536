#include "world/run.hpp"

#include <chrono>
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "backends/exec_space.hpp"
#include "io/atomic_file.hpp"
#include "io/hdf5_state_writer.hpp"
#include "io/ply_gaussians.hpp"
#include "common/errors.hpp"
#include "plan/plan.hpp"
#include "scene/scene_table.hpp"
#include "world/world.hpp"

namespace fs = std::filesystem;

namespace splatsim {

std::string default_out_dir(const Scene& scene) {
  if (!scene.output.dir.empty()) return scene.output.dir;
  return (fs::path("out") / fs::path(scene.path).stem()).string();
}

namespace {
std::string frame_name(int frame, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%05d%s", frame, ext);
  return buf;
}

nlohmann::json summary_json(const Scene& scene, const Assets& assets, const Plan& plan, const World& world, const RunResult& r,
                            const std::string& status, const std::string& error) {
  nlohmann::json j;
  j["scene"] = scene.path;
  j["status"] = status;
  if (!error.empty()) j["error"] = error;
  j["backend"] = exec_space_name();
  j["precision"] = sizeof(Real) == 8 ? "double" : "float";
  j["plan"] = plan_json(scene, plan, &assets);
  j["solvers"] = nlohmann::json::array();
  for (std::size_t i = 0; i < world.solvers().size(); ++i) {
    const auto& s = world.solvers()[i];
    nlohmann::json js = {{"name", s->name()}, {"particles", s->particle_count()}, {"device_bytes", s->device_bytes()},
                         {"seconds", world.solver_seconds()[i]}};
    const auto counters = s->counters();
    if (!counters.empty()) {
      js["counters"] = nlohmann::json::object();
      for (const auto& [k, v] : counters) js["counters"][k] = v;
    }
    j["solvers"].push_back(js);
  }
  j["couplers"] = nlohmann::json::array();
  // What ran: every coupler with its counters (nodes touched, impulse exchanged, ...).
  for (std::size_t i = 0; i < world.couplers().size(); ++i) {
    const auto& c = world.couplers()[i];
    nlohmann::json jc = {{"pair", c.plan.first + "-" + c.plan.second}, {"mechanism", c.plan.mechanism},
                         {"slot", slot_name(c.plan.slot)}, {"seconds", world.coupler_seconds()[i]}};
    jc["counters"] = c.coupler->counters();
    j["couplers"].push_back(jc);
  }
  j["particles"] = r.particles;
  j["frames_written"] = r.frames_written;
  j["substeps"] = r.substeps;
  j["simulated_seconds"] = world.time();
  j["wall_seconds"] = r.wall_seconds;
  j["particle_steps_per_second"] =
      r.wall_seconds > 0 ? static_cast<double>(r.particles) * static_cast<double>(r.substeps) / r.wall_seconds : 0.0;
  return j;
}
}  // namespace

RunResult run_scene(const Scene& scene, const RunOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const Assets assets = load_assets(scene);
  const Plan plan = make_plan(scene, SolverRegistry::builtin());
  World world(scene, assets, plan);  // bad input (e.g. an object too small to sample) throws before any output
  // Frames: duration x fps, the last one shorter when the duration is not a whole number of
  // frames (it ends exactly at the duration). Counted in 64 bits; beyond 1e8 frames, refused.
  const double frame_count = std::ceil(scene.sim.duration * scene.sim.fps * (1 - 1e-12));
  if (!(frame_count <= 1e8))
    throw InputError(scene.path + ": simulation.duration x simulation.fps = " + fmt_number(frame_count) +
                     " frames: more than the 1e8 a run writes");
  const int frames = std::max(1, static_cast<int>(frame_count));
  auto frame_time = [&](int f) { return f == frames ? scene.sim.duration : static_cast<double>(f) / scene.sim.fps; };
  // A time step that starts below the floor would never finish: say so before writing anything.
  if (const double dt0 = world.next_dt(); !(dt0 >= world.min_dt()))
    throw InputError(scene.path + ": the first stable time step is " + fmt_number(dt0) + " s (set by " +
                     world.dt_limiter() + "), below " + fmt_number(world.min_dt()) +
                     " s = 1e-8 of a frame: more than 1e8 substeps per frame. Check densities, moduli, "
                     "velocities and simulation.max_dt");

  RunResult r;
  r.out_dir = options.out_dir.empty() ? default_out_dir(scene) : options.out_dir;
  r.particles = world.particle_count();
  const fs::path out(r.out_dir);
  fs::create_directories(out);
  if (scene.output.ply) fs::create_directories(out / "ply");
  std::unique_ptr<Hdf5StateWriter> h5;
  if (scene.output.hdf5) h5 = std::make_unique<Hdf5StateWriter>(r.out_dir);

  // The splat's Gaussians that no object took: the static background.
  GaussianCloud background;
  if (assets.splat) {
    std::vector<std::uint32_t> idx;
    for (std::uint32_t g = 0; g < assets.splat->count; ++g)
      if (!assets.moving[g] && !assets.skipped[g]) idx.push_back(g);
    background = assets.splat_as_read->subset(idx);  // exactly as read, in the capture's frame
    if (scene.output.ply && !scene.splat.static_every_frame && background.count > 0)
      write_gaussian_ply((out / "ply" / "static.ply").string(), background);
  }
  const bool background_every_frame = scene.splat.static_every_frame && background.count > 0;

  auto write_frame = [&](int frame) {
    if (frame % scene.output.every != 0 && frame != frames) return;
    if (scene.output.ply) {
      GaussianCloud moving = world.gaussians();
      to_capture_frame(moving, assets.splat_transform);  // frames overlay the capture (identity: untouched)
      if (background_every_frame) {
        GaussianCloud all = background;
        all.append(moving);
        moving = std::move(all);
      }
      write_gaussian_ply((out / "ply" / frame_name(frame, ".ply")).string(), moving);
    }
    if (h5) h5->write(world.state(frame));
    ++r.frames_written;
  };
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };

  for (const std::string& w : assets.warnings) std::cerr << "splatsim: warning: " << w << "\n";
  for (const std::string& w : plan.warnings) std::cerr << "splatsim: warning: " << w << "\n";
  for (const auto& s : world.solvers())
    for (const std::string& w : s->warnings()) std::cerr << "splatsim: warning: " << w << "\n";
  if (options.progress)
    *options.progress << "splatsim: " << scene.path << ": " << r.particles << " particles, " << frames
                      << " frames, backend " << exec_space_name() << "\n";
  const auto loop_start = std::chrono::steady_clock::now();
  try {
    write_frame(0);
    for (int f = 1; f <= frames; ++f) {
      const long long steps_before = world.steps();
      const auto frame_start = std::chrono::steady_clock::now();
      auto last_line = std::chrono::steady_clock::now();
      world.advance_to(frame_time(f), [&] {  // a frame of many substeps still shows progress
        if (!options.progress) return;
        const auto now = std::chrono::steady_clock::now();
        if (std::chrono::duration<double>(now - last_line).count() < 2) return;
        last_line = now;
        std::ostringstream line;
        line << "frame " << f << "/" << frames << "  t = " << std::scientific << std::setprecision(6) << world.time()
             << " s  substeps " << (world.steps() - steps_before) << " so far  dt = " << std::setprecision(2)
             << world.last_dt() << " s\n";
        *options.progress << line.str() << std::flush;
      });
      write_frame(f);
      r.substeps = world.steps();
      if (options.progress) {
        const double frame_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - frame_start).count();
        const double loop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count();
        const double eta = loop_s / f * (frames - f);
        std::ostringstream line;
        line << "frame " << f << "/" << frames << "  t = " << std::fixed << std::setprecision(3) << world.time()
             << " s  substeps " << (world.steps() - steps_before) << " ("
             << std::setprecision(0) << (world.steps() - steps_before) / std::max(frame_s, 1e-9) << "/s)  dt = "
             << std::scientific << std::setprecision(2) << world.last_dt() << " s  ETA " << std::fixed
             << std::setprecision(1) << eta << " s\n";
        *options.progress << line.str() << std::flush;
      }
    }
  } catch (const NumericalError& e) {
    r.substeps = world.steps();
    r.wall_seconds = elapsed();
    write_file_atomic((out / "summary.json").string(),
                      summary_json(scene, assets, plan, world, r, "numerical_failure", e.what()).dump(2) + "\n");
    throw;
  }
  r.substeps = world.steps();
  r.wall_seconds = elapsed();
  write_file_atomic((out / "summary.json").string(), summary_json(scene, assets, plan, world, r, "ok", "").dump(2) + "\n");
  return r;
}

}  // namespace splatsim
