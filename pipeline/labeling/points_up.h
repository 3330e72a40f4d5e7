#pragma once

// The world's up direction for a points file, which the labeler's start
// search turns the subject about.

#include <Eigen/Core>
#include <string>

#include "formats/stage/points_file.h"

namespace mc {

// up_axis ("z", "-y", ...; --up) when not empty, else the calibration's
// (calibration_path, --calib, else the one the points file carries).
// *calibration_yaml: that calibration's text (empty when none). Throws
// InputError naming points_path when there is neither, UsageError for a
// bad up_axis.
Eigen::Vector3d ResolveUpAxis(const PointsData& points, const std::string& points_path,
                              const std::string& up_axis, const std::string& calibration_path,
                              std::string* calibration_yaml);

}  // namespace mc
