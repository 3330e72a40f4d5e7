#pragma once

// Camera calibration files (YAML, `format: mc.calibration`, formats/SPEC.md).
//
// Reading is strict: a rotation that is not orthonormal with determinant +1
// (tolerance 1e-6; the camera and the field are named), NaN or infinity
// anywhere, an image size <= 0, fx or fy <= 0, duplicate camera ids, a
// distortion list that is not 5 values, unknown keys, a bad up_axis, a
// capture volume with min > max, a wrong format or a newer format_version
// throw InputError with the file and the line. Writing is exact:
// ParseCalibrationYaml(CalibrationToYaml(c)) reproduces c to ~1e-15.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/geometry/camera.h"

namespace mc {

struct Calibration {
  // The world's up direction: x, y, z, -x, -y or -z.
  std::string up_axis = "z";
  double frame_rate_hz = 0;  // the rig's nominal rate; 0: not given
  bool has_capture_volume = false;
  Eigen::Vector3d volume_min = Eigen::Vector3d::Zero();  // m, world frame
  Eigen::Vector3d volume_max = Eigen::Vector3d::Zero();
  std::vector<Camera> cameras;

  // The index of the camera with this id, or -1.
  int FindCamera(const std::string& id) const;
  // up_axis as a unit vector of the world frame.
  Eigen::Vector3d UpVector() const;
};

Calibration ReadCalibrationFile(const std::string& path);
// `source_name` stands for the file in errors (stage files embed the text).
Calibration ParseCalibrationYaml(const std::string& text, const std::string& source_name);
std::string CalibrationToYaml(const Calibration& calibration);
// Writes CalibrationToYaml atomically: the file appears only when complete.
void WriteCalibrationFile(const std::string& path, const Calibration& calibration);

}  // namespace mc
