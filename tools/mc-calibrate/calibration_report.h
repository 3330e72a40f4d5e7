#pragma once

// What a camera calibration tells its user: per camera the reprojection RMS,
// the wand samples and how they cover the image, an estimated 3D accuracy;
// overall the wand length as the calibration triangulates it; and warnings
// that name the camera that needs attention. Text for stderr, JSON for
// --report.

#include <string>
#include <vector>

#include "formats/calibration/wand_file.h"
#include "tools/mc-calibrate/wand_bundle_adjustment.h"
#include "tools/mc-calibrate/wand_refine.h"

namespace mc {

struct CalibrationReportOptions {
  int grid_columns = 8, grid_rows = 8;  // the coverage grid over each image
  // A camera is poorly covered below min_coverage of its grid cells, or below
  // relative_coverage x the median camera's.
  double min_coverage = 0.15;
  double relative_coverage = 0.5;
  double residual_outlier_factor = 2.0;  // camera RMS over this x the median camera's
  double min_residual_warning_px = 0.1;  // never warn below this RMS
};

struct CameraReport {
  std::string id;
  int64_t sightings = 0;  // camera-frames where the wand was found
  int64_t samples = 0;    // marker observations kept by the adjustment
  int64_t outliers = 0;
  // Camera-frames skipped by the detection: more blobs than it takes (for a
  // two-marker wand: more than two), and two-marker sightings whose ends could
  // not be matched with the other cameras'.
  int64_t crowded = 0;
  int64_t ambiguous_ends = 0;
  double rms_px = 0;          // of the residual's length (OpenCV's convention); per axis: / sqrt(2)
  double coverage = 0;        // fraction of grid cells with samples
  std::vector<int> grid;      // rows x columns sample counts, row-major, top row first
  double median_depth_m = 0;  // of its samples
  // rms_px / focal * median depth: the lateral error of one of its rays (mm).
  double ray_accuracy_mm = 0;
};

struct CalibrationReport {
  std::vector<CameraReport> cameras;
  int grid_columns = 8, grid_rows = 8;
  bool two_marker_wand = false;
  int64_t wand_frames = 0;  // frames triangulated for the length statistics
  double wand_length_nominal_mm = 0;
  double wand_length_mean_mm = 0;
  double wand_length_sd_mm = 0;
  double rms_px = 0;  // all inliers
  WandBundleAdjustmentSummary adjustment;
  bool has_floor = false;  // the world frame came from a floor trial
  int floor_markers = 0;
  double floor_fit_rms_mm = 0;
  // --refine: how each camera differs from the previous calibration (whose
  // world frame the result keeps).
  bool refined = false;
  CameraMoves moves;
  std::vector<std::string> warnings;

  // Fills `refined` and `moves`, and warns about each moved camera (and when
  // fewer than half the cameras stayed, so that the world frame is doubtful).
  void AddMoves(const CameraMoves& camera_moves);

  std::string Report() const;  // several lines for stderr
  std::string Json() const;
};

// `sightings_per_camera`: from the detection. The wand length comes from each
// marker triangulated freely from its inlier observations (at least two cameras).
CalibrationReport BuildCalibrationReport(const WandBundle& bundle, const Wand& wand,
                                         const std::vector<int64_t>& sightings_per_camera,
                                         const WandBundleAdjustmentSummary& adjustment,
                                         const CalibrationReportOptions& options);

}  // namespace mc
