#pragma once

// Bundle adjustment of camera poses and board poses on board corner
// observations (Ceres): the residual of a corner is its projection through
// camera_from_world * world_from_board minus where the camera saw it (px).
// The board's known geometry fixes the scale; one camera is held for the
// gauge. Intrinsics are held (they come from each camera's own intrinsic
// calibration, as in caliscope). Huber loss; then observations beyond
// outlier_sigmas robust SDs are dropped and the problem solved again, until
// none is.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "tools/mc-calibrate/board_observations.h"

namespace ceres {
class CostFunction;
}

namespace mc {

struct BoardBundleOptions {
  int fixed_camera = 0;         // index into the cameras: held for the gauge
  double huber_px = 1.0;        // Huber loss scale
  double outlier_sigmas = 5.0;  // drop beyond this many robust (MAD) SDs of the residual length
  int max_rounds = 4;
  int max_iterations = 100;

  void Validate() const;  // UsageError naming the field
};

// The adjustment's data: cameras and one board pose per moment, with the
// observations that link them (camera and board as indices).
struct BoardBundle {
  std::vector<Camera> cameras;
  std::vector<int> board_sync_index;  // per board pose
  std::vector<Rigid3d> world_from_board;
  struct Observation {
    int camera = 0, board = 0;
    Eigen::Vector3d corner_in_board = Eigen::Vector3d::Zero();
    Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
    bool inlier = true;
  };
  std::vector<Observation> observations;
};

struct BoardBundleSummary {
  int rounds = 0;
  int iterations = 0;
  int64_t observations = 0;
  int64_t outliers = 0;
  double initial_rms_px = 0;          // of the residual's length, all observations
  double final_rms_px = 0;            // inliers
  std::vector<double> camera_rms_px;  // inliers, per camera
  bool converged = false;
  std::string message;
};

// Builds the bundle: caliscope's camera `N` is the camera with id "camN";
// each moment's board pose starts from caliscope's triangulated corners
// (rigid fit of the board's corners to them, >= 4 corners; moments with fewer
// are left out and counted in `moments_left_out`).
BoardBundle MakeBoardBundle(const std::vector<Camera>& cameras,
                            const std::vector<BoardObservation>& observations,
                            const TriangulatedCorners& triangulated, int* moments_left_out);

// The reprojection residual of one observation (px), or NaN when it falls
// behind the camera or beyond the distortion's fold.
Eigen::Vector2d BoardResidual(const BoardBundle& bundle, const BoardBundle::Observation& o);

// The cost of one corner (2 residuals, px; blocks camera_from_world [r t] and
// world_from_board [r t], r a rotation vector: x_in_b = Exp(r) x_in_a + t),
// with analytic Jacobians from the camera model (tested against numerical ones).
ceres::CostFunction* MakeBoardCornerCost(const CameraIntrinsics& intrinsics,
                                         const Eigen::Vector3d& corner_in_board,
                                         const Eigen::Vector2d& pixel);

BoardBundleSummary AdjustBoardBundle(const BoardBundleOptions& options, BoardBundle* bundle);

// Per-view RMS of each camera's observations when the board pose is fitted
// to that camera alone (OpenCV solvePnP + LM refinement): the figure an
// intrinsic calibration reports. Returns the RMS over all such views.
double PerViewBoardFitRms(const BoardBundle& bundle, int camera, int min_corners = 6);

}  // namespace mc
