#include "pipeline/labeling/points_up.h"

#include "core/util/error.h"
#include "formats/calibration/calibration_file.h"
#include "pipeline/labeling/label.h"

namespace mc {

Eigen::Vector3d ResolveUpAxis(const PointsData& points, const std::string& points_path,
                              const std::string& up_axis, const std::string& calibration_path,
                              std::string* calibration_yaml) {
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  *calibration_yaml = points.trial.calibration_yaml;
  if (!calibration_path.empty()) {
    *calibration_yaml = CalibrationToYaml(ReadCalibrationFile(calibration_path));
  }
  if (!up_axis.empty()) {
    if (!ParseUpAxis(up_axis, &up)) {
      throw UsageError("--up must be one of x, y, z, -x, -y, -z (got '" + up_axis + "')");
    }
  } else if (!calibration_yaml->empty()) {
    const std::string source =
        calibration_path.empty() ? points_path + ": /calibration" : calibration_path;
    up = ParseCalibrationYaml(*calibration_yaml, source).UpVector();
  } else {
    throw InputError(points_path, "/calibration",
                     "the points file carries no camera calibration (no calibration provenance), "
                     "so the world's up axis is unknown",
                     "pass the calibration the points were triangulated with (--calib "
                     "CALIB.yaml), or the up axis (--up z) for points from another system");
  }
  return up;
}

}  // namespace mc
