#pragma once

// Bundle adjustment of a wand wave: every camera's pose and intrinsics and
// every frame's wand pose, the wand rigid (its markers at their known
// positions along a unit axis, so its length is a hard constraint and sets the
// scale). One camera's pose is held to fix the gauge (origin, orientation).
// Robust (Huber) loss; observations that stand out by more than
// outlier_sigmas robust SDs are dropped, and the problem solved again, in
// rounds until none is dropped.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "formats/calibration/wand_file.h"

namespace mc {

struct WandBundleAdjustmentOptions {
  bool refine_focal_length = true;     // fx, fy
  bool refine_principal_point = true;  // cx, cy
  bool refine_distortion = true;       // k1, k2, p1, p2
  bool refine_k3 = false;              // rarely observable from a wand
  bool refine_extrinsics = true;       // false: only intrinsics and wand poses move
  double initial_loss_scale_px = 2.0;  // Huber scale of the first round
  double outlier_sigmas = 5.0;
  double min_outlier_threshold_px = 0.1;  // never drop residuals below this
  int max_rounds = 5;
  int max_iterations = 200;  // per round

  // Throws UsageError naming the field and the rule it breaks.
  void Validate() const;
};

struct WandObservation {
  int wand = 0;  // index into WandBundle::wand_poses
  int camera = 0;
  int marker = 0;  // 0..2, the wand file's order
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  bool outlier = false;
};

struct WandBundle {
  std::vector<Camera> cameras;
  int fixed_camera = 0;                                 // its pose is held (the gauge)
  std::vector<int64_t> wand_frames;                     // centroids row of each wand pose
  std::vector<Eigen::Matrix<double, 6, 1>> wand_poses;  // first marker (m), unit axis
  std::vector<WandObservation> observations;
};

struct WandBundleAdjustmentSummary {
  int rounds = 0;
  int iterations = 0;
  int64_t observations = 0;
  int64_t outliers = 0;
  double initial_rms_px = 0;
  double final_rms_px = 0;  // inliers
  double outlier_threshold_px = 0;
  bool converged = false;
  std::string message;  // Ceres' termination of the last round
};

// The residual (px) of one observation, or NaN where it does not project.
double WandResidualPx(const WandBundle& bundle, const Wand& wand, const WandObservation& o);

void AdjustWandBundle(const Wand& wand, const WandBundleAdjustmentOptions& options,
                      WandBundle* bundle, WandBundleAdjustmentSummary* summary);

}  // namespace mc
