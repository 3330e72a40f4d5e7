#include "tools/mc-calibrate/wand_reprojection_cost.h"

#include "core/geometry/rotation.h"

namespace mc {

bool WandReprojectionCost::Evaluate(double const* const* parameters, double* residuals,
                                    double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> rotation_vector(parameters[0]);
  const Eigen::Map<const Eigen::Vector3d> translation(parameters[0] + 3);
  const Eigen::Map<const Eigen::Matrix<double, 9, 1>> intrinsics_vector(parameters[1]);
  const Eigen::Map<const Eigen::Vector3d> first(parameters[2]);
  const Eigen::Map<const Eigen::Vector3d> axis(parameters[2] + 3);

  const Eigen::Matrix3d rotation = ExpSO3(rotation_vector);
  const Eigen::Vector3d in_world = first + along_ * axis;
  const Eigen::Vector3d in_camera = rotation * in_world + translation;
  const CameraIntrinsics intrinsics = CameraIntrinsics::FromVector(intrinsics_vector);
  Eigen::Vector2d pixel;
  Eigen::Matrix<double, 2, 3> d_pixel_d_point;
  Eigen::Matrix<double, 2, 9> d_pixel_d_intrinsics;
  const bool want_jacobians = jacobians != nullptr;
  if (!ProjectCameraPoint(intrinsics, in_camera, &pixel,
                          want_jacobians ? &d_pixel_d_point : nullptr,
                          want_jacobians ? &d_pixel_d_intrinsics : nullptr)) {
    return false;
  }
  Eigen::Map<Eigen::Vector2d> residual(residuals);
  residual = pixel - observed_;
  if (!want_jacobians) return true;

  using RowMajor2x6 = Eigen::Matrix<double, 2, 6, Eigen::RowMajor>;
  using RowMajor2x9 = Eigen::Matrix<double, 2, 9, Eigen::RowMajor>;
  const Eigen::Matrix<double, 2, 3> d_pixel_d_world = d_pixel_d_point * rotation;
  if (jacobians[0]) {
    // Exp(r + dr) ~= Exp(r) Exp(Jr(r) dr): d(R x)/dr = -R [x]x Jr(r).
    RowMajor2x6 j;
    j.leftCols<3>() =
        -d_pixel_d_point * rotation * Skew(in_world) * RightJacobianSO3(rotation_vector);
    j.rightCols<3>() = d_pixel_d_point;
    Eigen::Map<RowMajor2x6> out(jacobians[0]);
    out = j;
  }
  if (jacobians[1]) {
    Eigen::Map<RowMajor2x9> out(jacobians[1]);
    out = d_pixel_d_intrinsics;
  }
  if (jacobians[2]) {
    RowMajor2x6 j;
    j.leftCols<3>() = d_pixel_d_world;
    j.rightCols<3>() = along_ * d_pixel_d_world;
    Eigen::Map<RowMajor2x6> out(jacobians[2]);
    out = j;
  }
  return true;
}

Eigen::Matrix<double, 6, 1> CameraPoseToBlock(const Rigid3d& world_from_camera) {
  const Rigid3d camera_from_world = world_from_camera.Inverse();
  Eigen::Matrix<double, 6, 1> block;
  block.head<3>() = LogSO3(camera_from_world.RotationMatrix());
  block.tail<3>() = camera_from_world.translation;
  return block;
}

Rigid3d CameraPoseFromBlock(const double* block) {
  const Eigen::Map<const Eigen::Vector3d> rotation_vector(block);
  const Eigen::Map<const Eigen::Vector3d> translation(block + 3);
  const Rigid3d camera_from_world(ExpSO3(rotation_vector), Eigen::Vector3d(translation));
  return camera_from_world.Inverse();
}

}  // namespace mc
