// mc-solve: joint angles (a pose file) from labeled marker trajectories.

#include "core/util/allocator.h"
#include "core/util/log.h"
#include "core/util/tool_main.h"
#include "tools/mc-solve/solve.h"

// Old spellings (README "Flags"): still accepted, with a warning.
constexpr mc::FlagAlias kOldSpellings[] = {
    {"--smooth-rotation-accel", "--smooth-rotation-accel-rad-s2"},
    {"--smooth-translation-accel", "--smooth-translation-accel-m-s2"},
};

int main(int argc, char** argv) {
  mc::KeepFreedMemoryForReuse();  // a short run over one file (allocator.h)
  CLI::App app{
      "Solves the subject's joint angles frame by frame from a labels file (*.labels.h5) by "
      "marker inverse kinematics, each frame warm-started from the one before, and writes a "
      "pose file (*.pose.h5) with the residuals and a status per frame. The model is the one "
      "the labels file carries unless --model names another; markers are matched by name.",
      "mc-solve"};
  mc::CommonOptions common;
  mc::AddCommonOptions(app, &common);
  mc::SolveOptions options;
  double flip_min_rms_mm = options.flip_min_rms_m * 1e3;
  app.add_option("input", options.input_path, "The labels file (*.labels.h5)")->required();
  app.add_option("-o,--output", options.output_path, "The pose file to write (*.pose.h5)")
      ->required();
  app.add_option("--model", options.model_path,
                 "Subject model YAML (mc.model) or OpenSim model (*.osim); default: the model in "
                 "the labels file");
  app.add_option("--ik-setup", options.ik_setup_path,
                 "OpenSim IK setup (Setup_IK.xml): marker task weights, coordinate tasks, "
                 "time range");
  app.add_option("--marker-weight", options.marker_weights,
                 "NAME=W sets marker NAME's weight to W (0 ignores it); repeatable");
  app.add_option("--prior-weight", options.prior_weight,
                 "Pull towards the previous frame's pose (m^2 per rad^2 or m^2); near 0 (1e-9) "
                 "for exact synthetic data")
      ->capture_default_str();
  app.add_option("--max-iterations", options.max_iterations, "Solver iterations per frame at most")
      ->capture_default_str();
  app.add_option("--flip-ratio", options.flip_ratio,
                 "A residual this many times the running median (and over --flip-min-rms-mm) "
                 "is a jump: the frame is solved again from the default pose")
      ->capture_default_str();
  app.add_option("--flip-min-rms-mm", flip_min_rms_mm,
                 "Smallest RMS residual (mm) that counts as a jump")
      ->capture_default_str();
  mc::SmoothOptions& smooth = options.smooth_options;
  double smooth_noise_mm = smooth.marker_noise_m * 1e3;
  app.add_flag("--smooth", options.smooth,
               "After the per-frame solve, refine the poses over windows of frames (Ceres) "
               "with a smoothness term on joint accelerations (offline quality)");
  app.add_option("--smooth-noise-mm", smooth_noise_mm,
                 "--smooth: marker noise (mm per coordinate) the fit assumes")
      ->capture_default_str();
  app.add_option("--smooth-rotation-accel-rad-s2", smooth.rotation_accel,
                 "--smooth: expected joint angular acceleration (rad/s^2); smaller is smoother")
      ->capture_default_str();
  app.add_option("--smooth-translation-accel-m-s2", smooth.translation_accel,
                 "--smooth: expected acceleration of translations (m/s^2)")
      ->capture_default_str();
  app.add_option("--smooth-window", smooth.window_frames, "--smooth: frames kept per window")
      ->capture_default_str();
  app.add_option("--smooth-overlap", smooth.overlap_frames,
                 "--smooth: frames solved and dropped on either side of a window")
      ->capture_default_str();
  app.add_option("--smooth-iterations", smooth.max_iterations,
                 "--smooth: Levenberg-Marquardt iterations per window at most")
      ->capture_default_str();
  return mc::RunTool(app, argc, argv, &common, kOldSpellings, [&] {
    smooth.marker_noise_m = smooth_noise_mm * 1e-3;
    options.flip_min_rms_m = flip_min_rms_mm * 1e-3;
    options.threads = common.threads;
    options.command_line = mc::CommandLineString(argc, argv);
    const mc::SolveSummary summary = mc::RunSolve(options);
    MC_LOG(kInfo) << summary.Report();
  });
}
