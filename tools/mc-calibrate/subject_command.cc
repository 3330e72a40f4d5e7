#include "tools/mc-calibrate/subject_command.h"

#include <filesystem>
#include <memory>

#include "core/util/error.h"
#include "core/util/log.h"
#include "formats/stage/labels_file.h"
#include "formats/subject/model_file.h"
#include "formats/yaml/yaml_fields.h"
#include "mocap/version.h"

namespace mc {

SubjectCalibrationSummary RunCalibrateSubject(const SubjectCommandOptions& options) {
  if (options.trial_paths.empty()) throw UsageError("give at least one --trial labels file");
  if (options.output_path.empty()) throw UsageError("-o/--output is required");
  for (const std::string& trial : options.trial_paths) {
    std::error_code error;
    if (std::filesystem::equivalent(trial, options.output_path, error)) {
      throw UsageError("-o " + options.output_path + " would overwrite the trial " + trial);
    }
  }
  options.calibration.Validate();
  const SubjectTemplate subject_template =
      LoadSubjectTemplate(options.template_path, options.markers_path, options.bvh_meters_per_unit);
  std::vector<TrialMarkers> trials;
  for (const std::string& path : options.trial_paths) {
    const LabelsData labels = ReadLabelsFile(path);
    trials.push_back(MatchTrialMarkers(subject_template.model, labels.marker_names, labels.position,
                                       labels.num_frames, path));
    MC_LOG(kDebug) << path << ": " << labels.num_frames << " frames, "
                   << trials.back().absent_markers.size() << " marker(s) absent, "
                   << trials.back().ignored_markers.size() << " ignored";
  }
  SubjectCalibrationResult result = CalibrateSubject(subject_template, trials, options.calibration);
  result.model.name =
      options.model_name.empty() ? subject_template.model.name + "_calibrated" : options.model_name;
  std::string header =
      "# Subject model calibrated by mc-calibrate " + std::string(kVersion) + " (subject) from";
  for (const std::string& path : options.trial_paths) header += " " + path;
  header += "\n# template: " + options.template_path +
            (options.markers_path.empty() ? "" : ", markers: " + options.markers_path) + "\n";
  if (!options.command_line.empty()) header += "# command: " + options.command_line + "\n";
  char line[160];
  std::snprintf(line, sizeof(line),
                "# residual RMS %.2f mm over %d usable frames (%d fitted), max %.2f mm\n",
                1e3 * result.summary.all_frames_rms_m, result.summary.frames_candidates,
                result.summary.frames_used, 1e3 * result.summary.all_frames_max_m);
  header += line;
  // The report first: a model under the final name means the run finished.
  if (!options.report_path.empty()) {
    yaml::WriteTextFileAtomically(options.report_path, result.summary.ToJson());
  }
  yaml::WriteTextFileAtomically(options.output_path, header + ModelToYaml(result.model));
  return result.summary;
}

Subcommand AddSubjectCommand(CLI::App& parent, const CalibrateContext* context) {
  auto options = std::make_shared<SubjectCommandOptions>();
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
  SubjectCommandOptions& o = *options;
  app->add_option("template", o.template_path,
                  "Template: a model YAML (mc.model) or a BVH skeleton (*.bvh)")
      ->required();
  app->add_option("--trial", o.trial_paths,
                  "A labeled trial (*.labels.h5: mc-label, or mc-import of C3D/TRC); repeatable")
      ->required();
  app->add_option("-o,--output", o.output_path, "The calibrated model to write (mc.model YAML)")
      ->required();
  app->add_option("--markers", o.markers_path,
                  "Marker set YAML (mc.markerset; a marker's offset may be left out: the data "
                  "place it); default: the template's markers");
  app->add_option("--report", o.report_path, "Also write the report as JSON here");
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
  app->add_option("--bvh-units", o.bvh_meters_per_unit,
                  "Metres per unit of a BVH template (CMU's cgspeed files: 0.056444)")
      ->capture_default_str();
  app->add_option("--name", o.model_name,
                  "Name of the calibrated model (default: <template>_calibrated)");
  command.run = [options, marker_sigma_mm, offset_prior_mm, context] {
    options->calibration.bundle.marker_sigma_m = *marker_sigma_mm * 1e-3;
    options->calibration.offset_prior_sigma_m = *offset_prior_mm * 1e-3;
    options->calibration.bundle.threads = context->common->threads;
    options->command_line = context->command_line;
    const SubjectCalibrationSummary summary = RunCalibrateSubject(*options);
    MC_LOG(kInfo) << summary.Report();
  };
  return command;
}

}  // namespace mc
