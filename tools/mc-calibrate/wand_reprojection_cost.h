#pragma once

// The bundle adjustment's residual: where one wand marker should appear in one
// camera minus where it was seen (px), with analytic Jacobians from the camera
// model (tests/tools/mc-calibrate/cameras_bundle_test.cc checks them against
// numerical ones).
//
// Parameter blocks:
//   camera_from_world [rx ry rz tx ty tz]: x_in_camera = Exp(r) x_in_world + t
//   intrinsics        CameraIntrinsics::ToVector() (fx fy cx cy k1 k2 p1 p2 k3)
//   wand              [first marker (m), unit axis]: marker = first + s * axis

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"

namespace mc {

class WandReprojectionCost final : public ceres::SizedCostFunction<2, 6, 9, 6> {
 public:
  WandReprojectionCost(const Eigen::Vector2d& observed_pixel, double position_along_wand_m)
      : observed_(observed_pixel), along_(position_along_wand_m) {}

  // false where the marker is behind the camera or beyond the distortion's fold.
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Vector2d observed_;
  double along_;
};

// Conversions between a camera pose and the 6-vector block.
Eigen::Matrix<double, 6, 1> CameraPoseToBlock(const Rigid3d& world_from_camera);
Rigid3d CameraPoseFromBlock(const double* block);

}  // namespace mc
