#pragma once

// One camera's intrinsics from views of a calibration board (OpenCV's
// calibrateCamera: Zhang's homography start, then Levenberg-Marquardt over the
// intrinsics and one board pose per view), with the figures that say whether
// to trust it: per-view RMS and the worst views, coverage of the image,
// parameter standard deviations, and warnings.
//
// Distortion model: OpenCV's k1 k2 p1 p2 k3 (the project's camera model,
// core/geometry/camera.h), or k1 k2 p1 p2 with k3 held at 0. OpenCV's rational
// model (k4..k6) is not offered: the calibration YAML stores five coefficients.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "tools/mc-calibrate/board_detection.h"
#include "tools/mc-calibrate/board_file.h"

namespace mc {

enum class DistortionModel { kK3, kK1K2 };

struct IntrinsicsOptions {
  DistortionModel distortion = DistortionModel::kK3;
  bool fix_principal_point = false;
  bool zero_tangential = false;
  int min_corners = 8;  // per view (a checkerboard view always has all)
  int min_views = 4;    // fewer: an error
  // A view whose RMS is over max(outlier_view_factor x the median view's,
  // min_outlier_view_rms_px) is dropped and the camera calibrated again once.
  double outlier_view_factor = 3.0;
  double min_outlier_view_rms_px = 0.5;
  // Warnings.
  int recommended_views = 10;
  double min_coverage = 0.5;  // of the coverage grid's cells
  int grid_columns = 8, grid_rows = 8;
  int worst_views_reported = 3;

  // Throws UsageError naming the field that breaks a rule.
  void Validate() const;
};

// One image: its name (file) and what detection found, or why not.
struct IntrinsicsViewInput {
  std::string name;
  bool detected = false;
  std::string rejected_why;  // when !detected
  BoardView view;
};

struct IntrinsicsViewResult {
  std::string name;
  int corners = 0;
  bool used = false;
  std::string rejected_why;  // when !used
  double rms_px = 0;         // of the residual's length; 0 when not detected
};

struct IntrinsicsSummary {
  std::string camera_id;
  int width = 0, height = 0;
  DistortionModel distortion = DistortionModel::kK3;
  CameraIntrinsics intrinsics;
  // Standard deviations in the order of CameraIntrinsics::ToVector (fx fy cx
  // cy k1 k2 p1 p2 k3), from the fit's covariance scaled by its residual.
  Eigen::Matrix<double, CameraIntrinsics::kNumParams, 1> standard_deviations;
  int images = 0;
  int views_used = 0;
  int64_t corners_used = 0;
  double rms_px = 0;  // all corners of the used views, of the residual's length
  std::vector<IntrinsicsViewResult> views;  // every image, in input order
  std::vector<int> worst_views;             // indices into `views`, worst first
  double coverage = 0;                      // fraction of grid cells with corners
  int grid_columns = 8, grid_rows = 8;
  std::vector<int> grid;  // corner counts, row-major, top row first
  std::vector<std::string> warnings;

  std::string Report() const;
  std::string Json() const;
};

// Calibrates one camera from its views (images of width x height). Throws
// InputError (naming `camera_id` and `source`) when no image shows the board
// or fewer than options.min_views do.
IntrinsicsSummary CalibrateIntrinsics(const Board& board, const std::string& camera_id,
                                      const std::string& source, int width, int height,
                                      const std::vector<IntrinsicsViewInput>& inputs,
                                      const IntrinsicsOptions& options);

}  // namespace mc
