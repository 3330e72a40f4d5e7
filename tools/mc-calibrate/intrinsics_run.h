#pragma once

// `mc-calibrate intrinsics`: per camera, the images of a board (a directory
// or a glob), detection, calibration (intrinsics_calibration.h), and the
// result written as a calibration YAML, or merged into an existing one
// (`--into`: the named cameras' intrinsics replaced, everything else kept).

#include <string>
#include <utility>
#include <vector>

#include "formats/calibration/calibration_file.h"
#include "tools/mc-calibrate/intrinsics_calibration.h"

namespace mc {

struct CalibrateIntrinsicsOptions {
  std::string board_path;
  // (camera id, image source): a directory (its .png .pgm .ppm .jpg .jpeg .tif
  // .tiff .bmp files, sorted by name) or a glob pattern.
  std::vector<std::pair<std::string, std::string>> cameras;
  std::string into_path;    // optional: the calibration to merge into
  std::string output_path;  // calibration YAML to write (may equal into_path)
  std::string report_path;  // optional JSON report
  IntrinsicsOptions calibration;
  int threads = 1;
};

struct CalibrateIntrinsicsSummary {
  std::vector<IntrinsicsSummary> cameras;
  Calibration calibration;  // as written
  std::string Report() const;
  std::string Json() const;
};

// The image files of one source, sorted; InputError when there are none.
std::vector<std::string> ListCalibrationImages(const std::string& source,
                                               const std::string& camera_id);

// Parses "ID=SOURCE"; UsageError when malformed.
std::pair<std::string, std::string> ParseCameraSource(const std::string& text);

CalibrateIntrinsicsSummary RunCalibrateIntrinsics(const CalibrateIntrinsicsOptions& options);

}  // namespace mc
