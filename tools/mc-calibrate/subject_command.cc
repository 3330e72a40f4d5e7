#include "tools/mc-calibrate/subject_command.h"

#include <filesystem>
#include <memory>

#include "core/util/error.h"
#include "core/util/log.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/stage_provenance.h"
#include "formats/subject/model_file.h"
#include "formats/yaml/yaml_fields.h"
#include "mocap/version.h"
#include "pipeline/labeling/points_up.h"
#include "pipeline/subject/subject_links_only.h"

namespace mc {

SubjectCalibrationSummary RunCalibrateSubject(const CalibrateSubjectOptions& options) {
  if (options.trial_paths.empty() && options.points_paths.empty()) {
    throw UsageError("give at least one --trial labels file or --points points file");
  }
  if (options.output_path.empty()) throw UsageError("-o/--output is required");
  if (!options.labels_out_paths.empty() &&
      options.labels_out_paths.size() != options.points_paths.size()) {
    throw UsageError("give one --labels-out per --points trial (" +
                     std::to_string(options.points_paths.size()) + " --points, " +
                     std::to_string(options.labels_out_paths.size()) + " --labels-out)");
  }
  std::vector<std::string> inputs = options.trial_paths;
  inputs.insert(inputs.end(), options.points_paths.begin(), options.points_paths.end());
  std::vector<std::string> outputs = options.labels_out_paths;
  outputs.push_back(options.output_path);
  if (!options.report_path.empty()) outputs.push_back(options.report_path);
  for (const std::string& input : inputs) {
    for (const std::string& output : outputs) {
      std::error_code error;
      if (std::filesystem::equivalent(input, output, error)) {
        throw UsageError("the output " + output + " would overwrite the input " + input);
      }
    }
  }
  options.calibration.Validate();
  SubjectFromPointsOptions from_points = options.from_points;
  from_points.calibration = options.calibration;
  if (!options.points_paths.empty()) from_points.Validate();
  const SubjectTemplate subject_template =
      LoadSubjectTemplate(options.template_path, options.markers_path, options.bvh_meters_per_unit);
  std::vector<TrialMarkers> trials;
  std::vector<LabelsData> trial_labels;
  for (const std::string& path : options.trial_paths) {
    trial_labels.push_back(ReadLabelsFile(path));
    const LabelsData& labels = trial_labels.back();
    trials.push_back(MatchTrialMarkers(subject_template.model, labels.marker_names, labels.position,
                                       labels.num_frames, path));
    MC_LOG(kDebug) << path << ": " << labels.num_frames << " frames, "
                   << trials.back().absent_markers.size() << " marker(s) absent, "
                   << trials.back().ignored_markers.size() << " ignored";
  }
  std::vector<PointsData> points_data;
  std::vector<std::string> calibration_yaml(options.points_paths.size());
  std::vector<PointsTrial> points_trials;
  for (size_t i = 0; i < options.points_paths.size(); ++i) {
    points_data.push_back(ReadPointsFile(options.points_paths[i]));
  }
  for (size_t i = 0; i < options.points_paths.size(); ++i) {
    PointsTrial trial;
    trial.path = options.points_paths[i];
    trial.points = &points_data[i];
    trial.up = ResolveUpAxis(points_data[i], trial.path, options.up_axis, options.calibration_path,
                             &calibration_yaml[i]);
    points_trials.push_back(trial);
  }

  SubjectCalibrationResult result;
  SubjectFromPointsResult from;
  if (points_trials.empty()) {
    result = CalibrateSubject(subject_template, trials, options.calibration);
    if (options.find_decoys) {
      std::vector<const LabelsData*> labels;
      for (const LabelsData& l : trial_labels) labels.push_back(&l);
      result.summary.decoys =
          FindDecoys(result.model, trials, labels, options.calibration.min_marker_fraction,
                     DecoyFindOptions{}, options.threads);
    }
  } else {
    from = CalibrateSubjectFromPoints(subject_template, trials, points_trials, from_points);
    result.model = from.model;
    result.summary = from.summary.calibration;
  }
  result.model.name =
      options.model_name.empty() ? subject_template.model.name + "_calibrated" : options.model_name;
  std::string header =
      "# Subject model calibrated by mc-calibrate " + std::string(kVersion) + " (subject) from";
  for (const std::string& path : inputs) header += " " + path;
  if (!points_trials.empty()) {
    header += " (unlabeled points: " + std::to_string(from.summary.rounds.size()) + " labelings, " +
              (from.summary.converged ? "converged" : "not converged") + ")";
  }
  header += "\n# template: " + options.template_path +
            (options.markers_path.empty() ? "" : ", markers: " + options.markers_path) + "\n";
  if (!options.command_line.empty()) header += "# command: " + options.command_line + "\n";
  char line[160];
  std::snprintf(line, sizeof(line),
                "# residual RMS %.2f mm over %d usable frames (%d fitted), max %.2f mm\n",
                1e3 * result.summary.all_frames_rms_m, result.summary.frames_candidates,
                result.summary.frames_used, 1e3 * result.summary.all_frames_max_m);
  header += line;
  // The report and labels first: a model under the final name means the run finished.
  if (!options.report_path.empty()) {
    yaml::WriteTextFileAtomically(
        options.report_path, points_trials.empty() ? result.summary.Json() : from.summary.Json());
  }
  for (size_t i = 0; i < options.labels_out_paths.size(); ++i) {
    LabelsData& labels = from.labels[i];
    labels.trial.model_yaml = ModelToYaml(result.model);
    labels.trial.calibration_yaml = calibration_yaml[i];
    std::vector<std::string> sources = {options.points_paths[i], options.template_path,
                                        options.markers_path, options.calibration_path};
    WriteLabelsFile(
        options.labels_out_paths[i], labels,
        StageProvenance("mc-calibrate", options.command_line, sources, {options.points_paths[i]}));
  }
  std::vector<Marker> decoys;
  for (const DecoyResult& d : result.summary.decoys) decoys.push_back(d.decoy);
  yaml::WriteTextFileAtomically(
      options.output_path, header + ModelToYaml(result.model) + DecoysToYaml(result.model, decoys));
  if (!points_trials.empty()) {
    SubjectCalibrationSummary summary = result.summary;
    summary.seconds = from.summary.seconds;
    MC_LOG(kInfo) << from.summary.Report();
    return summary;
  }
  return result.summary;
}

Subcommand AddSubjectCommand(CLI::App& parent, const CalibrateContext* context) {
  auto options = std::make_shared<CalibrateSubjectOptions>();
  auto marker_sigma_mm = std::make_shared<double>(options->calibration.bundle.marker_sigma_m * 1e3);
  auto offset_prior_mm = std::make_shared<double>(options->calibration.offset_prior_sigma_m * 1e3);
  Subcommand command;
  CLI::App* app = parent.add_subcommand(
      "subject",
      "Fits a template skeleton and marker set to one subject: where each marker sits on its "
      "link and how long each segment is, jointly with the poses of frames chosen to cover "
      "the trials' range of motion (Ceres, robust loss, priors holding what the data do not "
      "determine at the template). Writes the calibrated model YAML (for mc-label and "
      "mc-solve) and reports residuals per marker, length changes per segment and the "
      "parameters the data did not determine.");
  command.app = app;
  CalibrateSubjectOptions& o = *options;
  app->add_option("template", o.template_path,
                  "Template: a model YAML (mc.model) or a BVH skeleton (*.bvh)")
      ->required();
  app->add_option("--trial", o.trial_paths,
                  "A labeled trial (*.labels.h5: mc-label, or mc-import of C3D/TRC); repeatable");
  app->add_option("--points", o.points_paths,
                  "An unlabeled trial (*.m3d.h5: mc-triangulate, or mc-import --as-points): the "
                  "labels are found with the subject (scale first, then label, calibrate and "
                  "label again until the labels stop changing); repeatable, mixes with --trial");
  app->add_option("--labels-out", o.labels_out_paths,
                  "Write each --points trial's final labels (with the calibrated model) here, in "
                  "the order of --points");
  app->add_option("--up", o.up_axis,
                  "The world's up axis (x, y, z, -x, -y, -z) of --points files that carry no "
                  "calibration");
  app->add_option("--calibration", o.calibration_path,
                  "Calibration YAML for --points files that carry none (gives the up axis)");
  app->add_option("--max-rounds", o.from_points.max_rounds,
                  "With --points: labelings at most (label, calibrate, label again, ...)")
      ->capture_default_str();
  app->add_option("-o,--output", o.output_path, "The calibrated model to write (mc.model YAML)")
      ->required();
  app->add_option("--markers", o.markers_path,
                  "Marker set YAML (mc.markerset; a marker's offset may be left out: the data "
                  "place it); default: the template's markers");
  app->add_option("--report-out", o.report_path, "Also write the report as JSON here");
  app->add_option("--frames", o.calibration.frame_ranges,
                  "Fit these rows of every trial (A:B,C:D; A: to the end) instead of choosing "
                  "frames for coverage");
  app->add_option("--max-frames", o.calibration.max_frames,
                  "Frames chosen for coverage (farthest-point sampling in joint space)")
      ->capture_default_str();
  app->add_flag("--symmetric", o.calibration.symmetric,
                "Left and right segments share one length scale");
  app->add_option("--marker-sigma-mm", *marker_sigma_mm,
                  "Expected marker residual (mm): skin motion and noise; sets the robust loss "
                  "and the priors' strength")
      ->capture_default_str();
  app->add_option("--offset-prior-mm", *offset_prior_mm,
                  "How far (SD, mm) a marker may move from the template's offset before the "
                  "prior resists")
      ->capture_default_str();
  app->add_option("--length-prior", o.calibration.bundle.scale_prior_sigma,
                  "How far (SD, relative) a segment may change from the template's length "
                  "before the prior resists")
      ->capture_default_str();
  app->add_option("--min-marker-fraction", o.calibration.min_marker_fraction,
                  "A frame needs this fraction of the marker set's markers")
      ->capture_default_str();
  app->add_option("--max-iterations", o.calibration.bundle.max_iterations,
                  "Iterations of the joint fit at most")
      ->capture_default_str();
  app->add_option("--joint-limit-sigma", o.calibration.bundle.limit_sigma,
                  "Links-only marker sets: a fitted pose past a joint limit by this (rad; m "
                  "for a translation) costs as much as a marker one sigma off (0: the poses "
                  "not bound)")
      ->capture_default_str();
  app->add_flag("!--keep-limits", o.calibration.widen_limits.enabled,
                "Links-only marker sets: do not widen the joint limits the trial presses "
                "against (by default they are widened and the report says which)");
  app->add_option("--bvh-unit-m", o.bvh_meters_per_unit,
                  "Metres per unit of a BVH template (CMU's cgspeed files: 0.056444)")
      ->capture_default_str();
  app->add_flag("!--no-decoys", o.find_decoys,
                "Labeled trials: do not write the clusters of unlabeled points that move with a "
                "link into the model as decoys (by default they are, and mc-label keeps its "
                "markers off their points; the report lists them)");
  app->add_option("--name", o.model_name,
                  "Name of the calibrated model (default: <template>_calibrated)");
  command.run = [options, marker_sigma_mm, offset_prior_mm, context] {
    options->calibration.bundle.marker_sigma_m = *marker_sigma_mm * 1e-3;
    options->calibration.offset_prior_sigma_m = *offset_prior_mm * 1e-3;
    options->calibration.bundle.threads = context->common->threads;
    options->from_points.threads = context->common->threads;
    options->threads = context->common->threads;
    options->command_line = context->command_line;
    const SubjectCalibrationSummary summary = RunCalibrateSubject(*options);
    if (options->points_paths.empty()) {
      MC_LOG(kInfo) << summary.Report();
    }
  };
  return command;
}

}  // namespace mc
