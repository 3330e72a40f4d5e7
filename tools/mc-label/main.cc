// mc-label: unlabeled 3D points + subject model -> labeled markers (labels file).

#include "core/util/allocator.h"
#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/tool_main.h"
#include "tools/mc-label/run_label.h"

// Old spellings (README "Flags"): still accepted, with a warning.
constexpr mc::FlagAlias kOldSpellings[] = {
    {"--calib", "--calibration"},
    {"--calibration-report", "--calibration-report-out"},
};

int main(int argc, char** argv) {
  mc::KeepFreedMemoryForReuse();  // a short run over one file (allocator.h)
  CLI::App app{
      "Labels the unlabeled 3D points of a points file (*.m3d.h5) with the markers of a subject "
      "model by tracking the subject: each frame the pose is predicted from the last ones, the "
      "predicted markers take the nearest points under a gate, and marker IK on those labels "
      "gives the pose for the next frame. Tracking starts by itself from any pose. Writes a "
      "labels file (*.labels.h5) with the model copied in.",
      "mc-label"};
  mc::CommonOptions common;
  mc::AddCommonOptions(app, &common);
  mc::LabelOptions options;
  std::string start = "auto", assignment = mc::ToString(options.tracker.assignment);
  double gate_mm = options.tracker.gate_m * 1e3;
  double max_gate_mm = options.tracker.max_gate_m * 1e3;
  double outlier_mm = options.tracker.outlier_min_m * 1e3;
  bool no_backward = false, no_rewind = false, no_swap_check = false, no_cluster_check = false,
       no_track_check = false;
  mc::AutoCalibrateOptions auto_calibrate;
  app.add_option("input", options.input_path, "The points file (*.m3d.h5)")->required();
  app.add_option(
         "--model", options.model_path,
         "Subject model YAML (mc.model); with --auto-calibrate a template (model YAML or BVH)")
      ->required();
  app.add_option("--markers", options.markers_path,
                 "Marker set YAML (mc.markerset) replacing the model's markers");
  app.add_option("-o,--output", options.output_path, "The labels file to write (*.labels.h5)")
      ->required();
  app.add_option("--calibration", options.calibration_path,
                 "Calibration YAML, for points files that carry none (gives the up axis)");
  app.add_option("--up", options.up_axis,
                 "The world's up axis (x, y, z, -x, -y, -z) instead of a calibration");
  app.add_option("--start", start,
                 "How tracking starts: auto (search the subject's heading and pose) or default "
                 "(the model's default pose, centred on the points)")
      ->capture_default_str();
  app.add_option("--assignment", assignment,
                 "Labeling per frame: exact (optimal assignment on the gated candidates) or local "
                 "(nearest first, then label exchanges between neighbours)")
      ->capture_default_str();
  app.add_option("--gate-mm", gate_mm, "Gate radius around a predicted marker (mm)")
      ->capture_default_str();
  app.add_option("--max-gate-mm", max_gate_mm,
                 "The gate of a marker unseen for a while widens up to this (mm)")
      ->capture_default_str();
  app.add_option("--outlier-mm", outlier_mm,
                 "A label whose IK residual exceeds this (and 6x the running median RMS) is "
                 "dropped as a likely swap or ghost (mm)")
      ->capture_default_str();
  app.add_flag("--no-backward", no_backward,
               "Do not label the frames before a start backwards from it");
  app.add_flag("--no-rewind", no_rewind,
               "Do not label the windows the forward pass tracked poorly (markers left unlabeled "
               "beside free points) again backwards from the frame after each");
  app.add_flag("--no-swap-check", no_swap_check,
               "Do not test exchanging the labels of ambiguous marker pairs in the joint space");
  app.add_flag("--no-cluster-check", no_cluster_check,
               "Do not relabel a rigid link whose markers are labeled turned as a whole (a foot, "
               "the head: turned from its reference link beyond any pose)");
  app.add_flag("--no-track-check", no_track_check,
               "Do not check the labels along the points' tracks through time (a track labeled "
               "with one marker in most frames gives it its unlabeled frames and short runs held "
               "by another marker)");
  app.add_flag("--auto-calibrate", auto_calibrate.enabled,
               "--model (with --markers) is a template, not this subject's model: first find the "
               "subject from this trial's unlabeled points (scale first, then label, calibrate "
               "and label again until the labels stop changing; mc-calibrate subject --points), "
               "then label the trial with it");
  app.add_option("--subject-out", auto_calibrate.subject_output_path,
                 "With --auto-calibrate: also write the calibrated subject model (YAML) here");
  app.add_option("--calibration-report-out", auto_calibrate.report_path,
                 "With --auto-calibrate: also write the calibration's JSON report here");
  app.add_option("--max-rounds", auto_calibrate.from_points.max_rounds,
                 "With --auto-calibrate: labelings at most")
      ->capture_default_str();
  return mc::RunTool(app, argc, argv, &common, kOldSpellings, [&] {
    if (!mc::ParseStartMode(start, &options.start_mode)) {
      throw mc::UsageError("--start must be auto or default (got '" + start + "')");
    }
    if (!mc::ParseAssignmentMethod(assignment, &options.tracker.assignment)) {
      throw mc::UsageError("--assignment must be exact or local (got '" + assignment + "')");
    }
    options.tracker.gate_m = gate_mm * 1e-3;
    options.tracker.max_gate_m = max_gate_mm * 1e-3;
    options.tracker.outlier_min_m = outlier_mm * 1e-3;
    options.backward = !no_backward;
    options.rewind = !no_rewind;
    options.track_check = !no_track_check;
    if (no_swap_check) options.tracker.swap.max_extra_cost = 0;
    if (no_cluster_check) options.tracker.cluster.max_turn_rad = 0;
    options.threads = common.threads;
    options.command_line = mc::CommandLineString(argc, argv);
    if (!auto_calibrate.enabled &&
        (!auto_calibrate.subject_output_path.empty() || !auto_calibrate.report_path.empty())) {
      throw mc::UsageError("--subject-out and --calibration-report-out need --auto-calibrate");
    }
    auto_calibrate.from_points.calibration.bundle.threads = common.threads;
    const mc::LabelSummary summary = mc::RunLabel(options, auto_calibrate);
    MC_LOG(kInfo) << summary.Report();
  });
}
