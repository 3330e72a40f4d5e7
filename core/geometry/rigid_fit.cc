#include "core/geometry/rigid_fit.h"

#include <Eigen/SVD>
#include <algorithm>

#include "core/util/error.h"

namespace mc {

std::optional<RigidFit> FitRigid(std::span<const Eigen::Vector3d> source,
                                 std::span<const Eigen::Vector3d> target) {
  MC_CHECK(source.size() == target.size()) << source.size() << " vs " << target.size();
  const int n = static_cast<int>(source.size());
  if (n < 3) return std::nullopt;
  Eigen::Vector3d source_mean = Eigen::Vector3d::Zero(), target_mean = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    source_mean += source[i];
    target_mean += target[i];
  }
  source_mean /= n;
  target_mean /= n;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n; ++i) {
    covariance += (source[i] - source_mean) * (target[i] - target_mean).transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d& s = svd.singularValues();
  if (!(s(1) > 1e-9 * std::max(s(0), 1e-300))) return std::nullopt;  // collinear
  Eigen::Matrix3d fix = Eigen::Matrix3d::Identity();
  fix(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  RigidFit fit;
  fit.rotation = svd.matrixV() * fix * svd.matrixU().transpose();
  fit.translation = target_mean - fit.rotation * source_mean;
  return fit;
}

}  // namespace mc
