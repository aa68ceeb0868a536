#include "world/run.hpp"

#include <chrono>
#include <csignal>
#include <cstdint>
#include <fstream>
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
#include "world/checkpoint.hpp"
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

// FNV-1a of a file's bytes, in hex ("missing" when it cannot be read).
std::string file_hash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "missing";
  std::uint64_t h = 1469598103934665603ull;
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    for (std::streamsize i = 0; i < in.gcount(); ++i) h = (h ^ static_cast<unsigned char>(buf[i])) * 1099511628211ull;
    if (!in) break;
  }
  std::ostringstream o;
  o << std::hex << std::setw(16) << std::setfill('0') << h;
  return o.str();
}

// Every input a resumed run must find unchanged, one "hash path" line each: the scene file, the
// splat, the mesh shapes of objects and colliders, and what the solvers were built from.
std::string input_hashes(const Scene& scene, const World& world) {
  std::vector<std::string> files{scene.path};
  if (!scene.splat.file.empty()) files.push_back(scene.splat.file);
  for (const ObjectSpec& o : scene.objects)
    if (o.shape.kind == ShapeKind::Mesh && !o.shape.file.empty()) files.push_back(o.shape.file);
  for (const ColliderSpec& c : scene.colliders)
    if (c.shape.kind == ShapeKind::Mesh) files.push_back(c.shape.file);
  for (const auto& s : world.solvers())
    for (const std::string& f : s->asset_files()) files.push_back(f);
  std::string out;
  for (const std::string& f : files) out += file_hash(f) + " " + f + "\n";
  return out;
}

// What a run writes into its folder (other files there are the user's and stay).
const char* const kRunOutputs[] = {"summary.json", "ply", "state", "state.xdmf", "checkpoint", "preview", "index.html"};

bool holds_a_run(const fs::path& out) {
  for (const char* name : {"summary.json", "ply", "state", "checkpoint"})
    if (fs::exists(out / name)) return true;
  return false;
}

// A folder of the run's output; one the file system refuses (a path through a regular file, no
// permission, disk full) is a resource failure naming it.
void make_output_folder(const fs::path& p) {
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec || !fs::is_directory(p, ec)) {
    const std::string why = ec ? ec.message() : "a file of that name is in the way";
    throw ResourceError(p.string() + ": cannot create the output folder: " + why);
  }
}

volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_stop_signal(int sig) { g_signal = sig; }

// SIGINT and SIGTERM set g_signal while a run is in progress (the previous handlers come back after).
struct StopSignals {
  void (*old_int)(int), (*old_term)(int);
  StopSignals() {
    g_signal = 0;
    old_int = std::signal(SIGINT, on_stop_signal);
    old_term = std::signal(SIGTERM, on_stop_signal);
  }
  ~StopSignals() {
    std::signal(SIGINT, old_int);
    std::signal(SIGTERM, old_term);
  }
};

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
    for (const PlanMemory::Entry& e : world.memory_estimate().solvers)  // estimated before allocating
      if (e.solver == s->name() && e.estimated) js["device_bytes_estimate"] = e.estimate.bytes;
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
  const fs::path checkpoint_file = out / "checkpoint" / "latest.ckpt";
  const std::string inputs = input_hashes(scene, world);
  int start_frame = 0;
  std::string state_index;
  if (options.resume) {
    // Continue the run in `out` from its last checkpoint; any mismatch is bad input (exit 2).
    try {
      Checkpoint c = Checkpoint::load(checkpoint_file.string());
      std::string saved_inputs;
      {
        auto run_scope = c.scope("run");
        c.value("inputs", saved_inputs);
        c.value("frame", start_frame);
        c.value("frames_written", r.frames_written);
        c.value("state_index", state_index);
      }
      if (saved_inputs != inputs && !options.resume_anyway)
        throw InputError(r.out_dir + ": cannot resume: the scene or an asset changed since the checkpoint (saved:\n" +
                         saved_inputs + "now:\n" + inputs + "); --resume-anyway resumes regardless");
      if (start_frame > frames)
        throw InputError(r.out_dir + ": cannot resume: the checkpoint is at frame " + std::to_string(start_frame) +
                         ", beyond this scene's " + std::to_string(frames) + " frames");
      world.checkpoint(c);
    } catch (const CheckpointError& e) {
      throw InputError(r.out_dir + ": cannot resume: " + e.what());
    }
  } else if (holds_a_run(out)) {
    if (!options.overwrite)
      throw InputError(r.out_dir + ": the output folder holds another run (summary.json, ply/, state/ or checkpoint/); "
                       "--overwrite replaces it, --resume continues it");
    for (const char* name : kRunOutputs) fs::remove_all(out / name);
  }
  // Checkpoints need every solver to list its state; say once when one cannot.
  bool checkpoints = scene.output.checkpoint_every > 0;
  if (checkpoints) {
    Checkpoint probe = Checkpoint::for_saving();
    try {
      world.checkpoint(probe);
    } catch (const CheckpointError& e) {
      checkpoints = false;
      if (options.progress) *options.progress << "splatsim: warning: no checkpoints (--resume impossible): " << e.what() << "\n";
    }
  }
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  auto write_summary = [&](const std::string& status, const std::string& error) {
    r.substeps = world.steps();
    r.wall_seconds = elapsed();
    write_file_atomic((out / "summary.json").string(), summary_json(scene, assets, plan, world, r, status, error).dump(2) + "\n");
  };
  // From here on, a write the file system refuses or memory that runs out is a resource failure
  // (exit 4): summary.json records it as "failed" where it can still be written.
  auto resource_guard = [&](auto&& body) {
    auto record = [&](const std::string& what) {
      try {
        write_summary("failed", what);
      } catch (const std::exception&) {  // the disk may be what failed
      }
    };
    try {
      body();
    } catch (const ResourceError& e) {
      record(e.what());
      throw;
    } catch (const fs::filesystem_error& e) {
      record(e.what());
      throw ResourceError(e.what());
    } catch (const std::exception& e) {
      if (!is_allocation_failure(e)) throw;
      const std::string what = allocation_failure_message(e);
      record(what);
      throw ResourceError(what);
    }
  };

  std::unique_ptr<Hdf5StateWriter> h5;
  GaussianCloud background;  // the splat's Gaussians that no object took: the static background
  resource_guard([&] {
    make_output_folder(out);
    if (scene.output.ply) make_output_folder(out / "ply");
    if (scene.output.hdf5) h5 = std::make_unique<Hdf5StateWriter>(r.out_dir);
    if (h5 && options.resume) h5->restore_index(state_index);
    if (assets.splat) {
      std::vector<std::uint32_t> idx;
      for (std::uint32_t g = 0; g < assets.splat->count; ++g)
        if (!assets.moving[g] && !assets.skipped[g]) idx.push_back(g);
      background = assets.splat_as_read->subset(idx);  // exactly as read, in the capture's frame
      if (scene.output.ply && !scene.splat.static_every_frame && background.count > 0)
        write_gaussian_ply((out / "ply" / "static.ply").string(), background);
    }
  });
  const bool background_every_frame = scene.splat.static_every_frame && background.count > 0;

  // Solver warnings: those of the set-up before the run, those a solver adds during it (e.g. MPM's
  // inverted particles) when their frame is done.
  std::vector<std::size_t> warned(world.solvers().size(), 0);
  auto print_solver_warnings = [&] {
    for (std::size_t i = 0; i < world.solvers().size(); ++i) {
      const std::vector<std::string> ws = world.solvers()[i]->warnings();
      for (; warned[i] < ws.size(); ++warned[i]) std::cerr << "splatsim: warning: " << ws[warned[i]] << "\n";
    }
  };
  auto write_frame = [&](int frame) {
    print_solver_warnings();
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
  // After frame f: everything a resume needs, written atomically (then summary.json, "running").
  auto save_checkpoint = [&](int f) {
    fs::create_directories(checkpoint_file.parent_path());
    Checkpoint c = Checkpoint::for_saving();
    world.checkpoint(c);
    auto run_scope = c.scope("run");
    std::string in = inputs, index = h5 ? h5->index() : std::string();
    c.value("inputs", in);
    c.value("frame", f);
    c.value("frames_written", r.frames_written);
    c.value("state_index", index);
    c.save(checkpoint_file.string());
  };

  for (const std::string& w : assets.warnings) std::cerr << "splatsim: warning: " << w << "\n";
  for (const std::string& w : plan.warnings) std::cerr << "splatsim: warning: " << w << "\n";
  print_solver_warnings();
  if (options.progress)
    *options.progress << "splatsim: " << scene.path << ": " << r.particles << " particles, " << frames
                      << " frames, backend " << exec_space_name() << "\n";
  const auto loop_start = std::chrono::steady_clock::now();
  StopSignals stop_signals;
  resource_guard([&] {
    try {
      if (!options.resume) {
        write_frame(0);
        if (checkpoints) save_checkpoint(0);
      }
      write_summary("running", "");
      for (int f = start_frame + 1; f <= frames; ++f) {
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
        const bool stop = g_signal != 0;
        if (checkpoints && (f % scene.output.checkpoint_every == 0 || f == frames || stop)) {
          save_checkpoint(f);
          write_summary("running", "");
        }
        if (stop) {
          const int sig = g_signal;
          const std::string why = std::string(sig == SIGINT ? "SIGINT" : "SIGTERM") + " after frame " + std::to_string(f) +
                                  (checkpoints ? ": checkpoint written, `splatsim run --resume` continues" : "");
          write_summary("interrupted", why);
          throw Interrupted(sig, why);
        }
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
      print_solver_warnings();  // those of the frame that failed
      write_summary("numerical_failure", e.what());
      throw;
    }
    write_summary("ok", "");
  });
  return r;
}

}  // namespace splatsim
