#pragma once

// The per-camera figures of a calibration report (JSON, `format:
// mc.calibration_report`, written by `mc-calibrate cameras --report`;
// formats/SPEC.md "Calibration reports"), for the report's camera table.

#include <cstdint>
#include <string>
#include <vector>

namespace mc {

struct CalibrationReportCamera {
  std::string id;
  double rms_px = 0;    // NaN: the camera saw nothing (null in the file)
  double coverage = 0;  // 0..1
  double ray_accuracy_mm = 0;
  int64_t sightings = 0, samples = 0, outliers = 0;
};

struct CalibrationReportData {
  std::string path;
  double rms_px = 0;
  std::vector<CalibrationReportCamera> cameras;
  std::vector<std::string> warnings;
};

// Reads the members above and ignores the others (later versions add
// members). Throws InputError naming the file, the line and the member when it
// is not JSON, not of that format, or a member has the wrong type.
CalibrationReportData ReadCalibrationReportFile(const std::string& path);

}  // namespace mc
