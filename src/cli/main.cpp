// splatsim command line: run, plan, info, render, view. Exit codes: 0 ok, 2 bad input, 3 numerical
// failure, 4 resource failure (a write refused, memory short), 128 + signal when stopped.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>
#include <Kokkos_Core.hpp>

#include "common/errors.hpp"
#include "io/ply_gaussians.hpp"
#include "io/ply_info.hpp"
#include "assets/mesh_info.hpp"
#include "rigid/robot_info.hpp"
#include "assets/assets.hpp"
#include "assets/sdf_cache.hpp"
#include "plan/memory.hpp"
#include "plan/plan.hpp"
#include "scene/scene.hpp"
#include "render/preview.hpp"
#include "render/web_view.hpp"
#include "world/run.hpp"

using namespace splatsim;

namespace {
int cmd_run(const std::string& scene_path, const std::string& out_dir, bool quiet, RunOptions opt) {
  const Scene scene = load_scene(scene_path);
  set_sdf_bake_progress(quiet ? nullptr : &std::cerr);  // first runs bake collision SDFs for seconds
  opt.out_dir = out_dir;
  opt.progress = quiet ? nullptr : &std::cout;
  const RunResult r = run_scene(scene, opt);
  std::cout << "splatsim: wrote " << r.frames_written << " frames (" << r.substeps << " substeps, " << r.particles
            << " particles, " << r.wall_seconds << " s) to " << std::filesystem::absolute(r.out_dir).string() << "\n"
            << " ";
  if (scene.output.ply) std::cout << " splats: " << r.out_dir << "/ply/frame_*.ply  ";
  if (scene.output.hdf5) std::cout << " state: " << r.out_dir << "/state.xdmf (ParaView)  ";
  std::cout << " summary: " << r.out_dir << "/summary.json\n";
  return kExitOk;
}

int cmd_plan(const std::string& scene_path, bool json) {
  const Scene scene = load_scene(scene_path);
  const Assets assets = load_assets(scene);
  for (const std::string& w : assets.warnings) std::cerr << "splatsim: warning: " << w << "\n";
  const Plan plan = make_plan(scene, SolverRegistry::builtin());
  // The memory check `run` makes before allocating (exit 4), before the fills below sample.
  const PlanMemory memory = estimate_plan_memory(scene, assets, plan);
  const DeviceMemory free = device_memory();
  check_plan_memory(scene, memory, free);
  // Everything `run` checks before simulating: each planned solver prepares its inputs (robot
  // files, joints, fills) and discards them; bad input exits 2 here as it would there.
  for (const SolverPlan& sp : plan.solvers) {
    const SolverInfo* info = SolverRegistry::builtin().find(sp.solver);
    if (info && info->validate)
      for (const std::string& w : info->validate(scene, assets, sp.objects)) std::cerr << "splatsim: warning: " << w << "\n";
  }
  if (json) {
    nlohmann::json j = plan_json(scene, plan, &assets);
    j["memory"] = plan_memory_json(memory, free);
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << plan_text(scene, plan, &assets) << plan_memory_text(memory, free);
  }
  return kExitOk;
}

// A .ply is a 3DGS splat when it has the Gaussian properties, else a triangle mesh.
int cmd_info(const std::string& path, bool json) {
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such file");
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".toml") return cmd_plan(path, json);  // a scene: its plan and memory estimate
  if (ext == ".ply") {
    try {
      std::vector<std::string> warnings;
      const PlyInfo info = ply_info(read_gaussian_ply(path, &warnings));
      for (const std::string& w : warnings) std::cerr << "splatsim: warning: " << w << "\n";
      std::cout << (json ? ply_info_json(info) : format_ply_info(info)) << "\n";
      return kExitOk;
    } catch (const InputError&) {
      // not a splat: try it as a mesh below
    }
  }
  if (rigid::looks_like_robot_path(path)) {
    std::cout << (json ? rigid::robot_info_json(path) : rigid::robot_info_text(path)) << "\n";
    return kExitOk;
  }
  if (!looks_like_mesh_path(path))
    throw InputError(path + ": unsupported file kind '" + ext +
                     "' (splat .ply, a mesh: .obj .stl .ply .gltf .glb .dae, or a robot: .urdf, MJCF .xml)");
  const MeshInfo info = mesh_info(path);
  if (const std::string w = mesh_warning(info.report, path); !w.empty()) std::cerr << "splatsim: warning: " << w << "\n";
  std::cout << (json ? mesh_info_json(info) : format_mesh_info(info)) << "\n";
  return kExitOk;
}
int cmd_render(const PreviewOptions& opt) {
  const PreviewResult r = render_preview(opt);
  std::cout << "splatsim: rendered " << r.frames << " frames to " << std::filesystem::absolute(r.png_dir).string()
            << "/frame_*.png";
  if (!r.video.empty())
    std::cout << " and " << std::filesystem::absolute(r.video).string() << " (" << r.fps << " fps)";
  else
    std::cout << " (no video: " << r.video_note << ")";
  std::cout << " in " << r.seconds << " s\n";
  return kExitOk;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"splatsim: physics for captured 3D Gaussian Splatting scenes"};
  app.require_subcommand(1);
  std::string scene_path, out_dir, file;
  bool quiet = false, json = false;

  CLI::App* run = app.add_subcommand("run", "Simulate a scene and write its frames");
  run->add_option("scene", scene_path, "Scene file (.toml)")->required();
  run->add_option("--out", out_dir, "Output directory (default: the scene's output.dir, else out/<scene name>)");
  run->add_flag("--quiet", quiet, "No progress lines");
  RunOptions run_opt;
  run->add_flag("--overwrite", run_opt.overwrite, "Replace the run the output folder holds (its frames, state, checkpoint, summary)");
  run->add_flag("--resume", run_opt.resume, "Continue the run in the output folder from its last checkpoint");
  run->add_flag("--resume-anyway", run_opt.resume_anyway, "With --resume: even if the scene or an asset changed since");

  CLI::App* plan = app.add_subcommand("plan", "Print which solvers, couplers and effects a scene needs");
  plan->add_option("scene", scene_path, "Scene file (.toml)")->required();
  plan->add_flag("--json", json, "Machine-readable output");

  CLI::App* info = app.add_subcommand(
      "info", "Describe a file: a 3DGS .ply (count, SH degree, bounds), a mesh (faces, watertight, volume), a robot (.urdf, MJCF .xml: joints, masses, shapes, actuators) or a scene (.toml: its plan, as `plan`, with the memory estimate)");
  info->add_option("file", file, "File to describe")->required();
  info->add_flag("--json", json, "Machine-readable output");

  PreviewOptions preview;
  std::string size;
  bool no_video = false;
  CLI::App* render = app.add_subcommand(
      "render", "Rasterize a run's frames (3D Gaussian Splatting) to RUN_DIR/preview/frame_*.png and preview.mp4 (with ffmpeg)");
  render->add_option("run_dir", preview.run_dir, "Output folder of splatsim run, or one splat .ply file")->required();
  render->add_option("--orbit", preview.orbit,
                     "N views of the first frame (or the .ply), the camera turned once about its up axis through the "
                     "look-at point");
  render->add_option("--out", preview.out_dir, "Folder for the PNGs and the video (default RUN_DIR/preview, or SPLAT_preview/)");
  render->add_option("--camera", preview.camera,
                     "px,py,pz,lx,ly,lz[,fov_deg]: camera position and look-at point (m), vertical field of view (degrees); "
                     "default: the scene's [camera], else framed on the Gaussians");
  render->add_option("--size", size, "WIDTHxHEIGHT in pixels (default: [camera] width and height, else 1280x720)");
  render->add_option("--scene", preview.scene_path, "Scene file for [camera] and fps (default: the one in summary.json)");
  render->add_flag("--no-video", no_video, "PNG frames only");
  render->add_flag("--quiet", quiet, "No progress lines");

  WebViewOptions web;
  CLI::App* view = app.add_subcommand(
      "view", "Write RUN_DIR/index.html: an offline page (no server) playing the run's frames as splats (three.js + gaussian-splats-3d)");
  view->add_option("run_dir", web.run_dir, "Output folder of splatsim run")->required();
  view->add_option("--scene", web.scene_path, "Scene file for [camera] and fps (default: the one in summary.json)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }

  // Kokkos is initialised only after the command line is valid; --help needs no device.
  // Unbound OpenMP threads unless the user says otherwise (silences Kokkos' binding warning).
  setenv("OMP_PROC_BIND", "false", 0);
  Kokkos::ScopeGuard kokkos(argc, argv);
  try {
    if (*run) {
      if (run_opt.resume && run_opt.overwrite) throw InputError("--resume and --overwrite exclude each other");
      if (run_opt.resume_anyway) run_opt.resume = true;
      return cmd_run(scene_path, out_dir, quiet, run_opt);
    }
    if (*plan) return cmd_plan(scene_path, json);
    if (*info) return cmd_info(file, json);
    if (*view) {
      const WebViewResult r = write_web_view(web);
      std::cout << "splatsim: wrote " << std::filesystem::absolute(r.page).string() << " (" << r.frames << " frames at "
                << r.fps << " fps, " << (r.bytes + 500000) / 1000000 << " MB): open it in a browser\n";
      return kExitOk;
    }
    if (*render) {
      if (!size.empty()) {
        int w = 0, h = 0;
        char x = 0, extra = 0;
        if (std::sscanf(size.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 16 || h < 16 || w > 8192 ||
            h > 8192)
          throw InputError("--size: '" + size + "' is not WIDTHxHEIGHT with 16..8192 pixels each");
        preview.width = w;
        preview.height = h;
      }
      preview.video = !no_video;
      preview.progress = quiet ? nullptr : &std::cout;
      preview.warnings = &std::cerr;
      return cmd_render(preview);
    }
  } catch (const InputError& e) {
    std::cerr << "splatsim: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const NumericalError& e) {
    std::cerr << "splatsim: " << e.what() << "\n";
    return kExitNumerical;
  } catch (const Interrupted& e) {
    std::cerr << "splatsim: interrupted: " << e.what() << "\n";
    return 128 + e.signal();
  } catch (const ResourceError& e) {
    std::cerr << "splatsim: error: " << e.what() << "\n";
    return kExitResource;
  } catch (const std::filesystem::filesystem_error& e) {  // its message names the path(s)
    std::cerr << "splatsim: error: " << e.what() << "\n";
    return kExitResource;
  } catch (const std::exception& e) {
    if (is_allocation_failure(e)) {
      std::cerr << "splatsim: error: " << allocation_failure_message(e) << "\n";
      return kExitResource;
    }
    std::cerr << "splatsim: internal error: " << e.what() << "\n";
    return 1;
  }
  return kExitOk;
}
