#include "tools/mc-label/run_label.h"

#include <filesystem>
#include <string>

#include "core/util/error.h"
#include "core/util/log.h"
#include "formats/stage/stage_provenance.h"
#include "formats/subject/model_file.h"
#include "formats/yaml/yaml_fields.h"
#include "pipeline/labeling/points_up.h"

namespace mc {

LabelSummary RunLabel(const LabelOptions& options, const AutoCalibrateOptions& auto_calibrate) {
  options.Validate();
  const PointsData points = ReadPointsFile(options.input_path);
  for (const std::string& output :
       {auto_calibrate.subject_output_path, auto_calibrate.report_path}) {
    std::error_code error;
    if (!output.empty() && (output == options.output_path ||
                            std::filesystem::equivalent(output, options.input_path, error))) {
      throw UsageError("the output " + output + " would overwrite another file of the command");
    }
  }

  Model model;
  std::vector<Marker> decoys;
  SubjectTemplate subject_template;
  if (auto_calibrate.enabled) {
    subject_template = LoadSubjectTemplate(options.model_path, options.markers_path,
                                           auto_calibrate.bvh_meters_per_unit);
    model = subject_template.model;
  } else {
    model = ReadModelFile(options.model_path, &decoys);
    if (!options.markers_path.empty()) ReadMarkerSetFile(options.markers_path, &model);
  }
  const std::string& marker_source =
      options.markers_path.empty() ? options.model_path : options.markers_path;
  int weighted = 0;
  for (const Marker& marker : model.markers()) weighted += marker.weight > 0 ? 1 : 0;
  if (weighted < 3) {
    throw InputError(marker_source, "markers",
                     "model '" + model.name + "' has " + std::to_string(weighted) +
                         " markers with a weight above 0; labeling needs at least 3",
                     "attach a marker set with --markers (e.g. models/human41.markers40.yaml) or "
                     "add markers to the model");
  }

  std::string calibration_yaml;
  const Eigen::Vector3d up = ResolveUpAxis(points, options.input_path, options.up_axis,
                                           options.calibration_path, &calibration_yaml);

  LabelsData labels;
  LabelSummary summary;
  if (auto_calibrate.enabled) {
    SubjectFromPointsOptions from_points = auto_calibrate.from_points;
    from_points.label = options;
    from_points.threads = options.threads;
    SubjectFromPointsResult calibrated = CalibrateSubjectFromPoints(
        subject_template, {}, {PointsTrial{options.input_path, &points, up}}, from_points);
    MC_LOG(kInfo) << calibrated.summary.Report();
    model = std::move(calibrated.model);
    model.name += "_calibrated";
    labels = std::move(calibrated.labels[0]);
    summary = calibrated.summary.last_labeling[0];
    summary.seconds = calibrated.summary.seconds;
    if (!auto_calibrate.report_path.empty()) {
      yaml::WriteTextFileAtomically(auto_calibrate.report_path, calibrated.summary.Json());
    }
    if (!auto_calibrate.subject_output_path.empty()) {
      yaml::WriteTextFileAtomically(
          auto_calibrate.subject_output_path,
          "# Subject model calibrated by mc-label --auto-calibrate from the unlabeled points of " +
              options.input_path + "\n# template: " + options.model_path +
              (options.markers_path.empty() ? "" : ", markers: " + options.markers_path) +
              "\n# command: " + options.command_line + "\n" + ModelToYaml(model));
    }
  } else {
    // The model file's decoys (points that move with a link but are no
    // marker) hold slots of their own; a marker set given with --markers
    // replaces the markers, not the decoys.
    LabelOptions with_decoys = options;
    with_decoys.tracker.decoys = decoys;
    if (!with_decoys.tracker.decoys.empty()) {
      MC_LOG(kInfo) << options.model_path << ": " << with_decoys.tracker.decoys.size()
                    << " decoy(s) hold slots of their own";
    }
    summary = LabelPoints(model, points, up, with_decoys, &labels);
  }
  labels.trial.model_yaml = ModelToYaml(model);
  labels.trial.calibration_yaml = calibration_yaml;

  WriteLabelsFile(options.output_path, labels,
                  StageProvenance("mc-label", options.command_line,
                                  {options.input_path, options.model_path, options.markers_path,
                                   options.calibration_path},
                                  {options.input_path}));
  return summary;
}

}  // namespace mc
