#include "tools/mc-label/run_label.h"

#include <string>

#include "core/util/error.h"
#include "formats/calibration/calibration_file.h"
#include "formats/stage/stage_provenance.h"
#include "formats/subject/model_file.h"

namespace mc {

LabelSummary RunLabel(const LabelOptions& options) {
  options.Validate();
  const PointsData points = ReadPointsFile(options.input_path);

  Model model = ReadModelFile(options.model_path);
  if (!options.markers_path.empty()) ReadMarkerSetFile(options.markers_path, &model);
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

  // The world's up axis: --up, else the calibration (--calib or the file's).
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  std::string calibration_yaml = points.trial.calibration_yaml;
  if (!options.calibration_path.empty()) {
    calibration_yaml = CalibrationToYaml(ReadCalibrationFile(options.calibration_path));
  }
  if (!options.up_axis.empty()) {
    ParseUpAxis(options.up_axis, &up);
  } else if (!calibration_yaml.empty()) {
    const std::string source = options.calibration_path.empty()
                                   ? options.input_path + ": /calibration"
                                   : options.calibration_path;
    up = ParseCalibrationYaml(calibration_yaml, source).UpVector();
  } else {
    throw InputError(options.input_path, "/calibration",
                     "the points file carries no camera calibration (no calibration provenance), "
                     "so the world's up axis is unknown",
                     "pass the calibration the points were triangulated with (--calib "
                     "CALIB.yaml), or the up axis (--up z) for points from another system");
  }

  LabelsData labels;
  const LabelSummary summary = LabelPoints(model, points, up, options, &labels);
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
