#pragma once

// The rigid motion that best carries one set of points onto another (Kabsch).
//
// Not a wrapper of Eigen::umeyama: umeyama returns an arbitrary rotation for
// collinear points without saying so, wants 3xN matrices (the callers hold
// std::vector<Vector3d> or pick markers by index), and rounds differently
// (means by rowwise().mean(), covariance over n, target x source order), so
// moving the callers onto it would change their outputs in the last bits. The
// test checks that both agree to 1e-12 where both are defined.

#include <optional>
#include <span>

#include <Eigen/Core>

#include "core/geometry/rigid3.h"

namespace mc {

// The least-squares rigid motion target_from_source: the rotation R (a proper
// one: det R = +1, reflections fixed) and translation t minimising
// sum_i |target_i - (R source_i + t)|^2. The two spans pair up by index.
struct RigidFit {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3d ToRigid3d() const { return Rigid3d(rotation, translation); }
};

// nullopt when there are fewer than 3 pairs or the source points (with the
// targets) are collinear: the turn about their line is then not determined.
std::optional<RigidFit> FitRigid(std::span<const Eigen::Vector3d> source,
                                 std::span<const Eigen::Vector3d> target);

}  // namespace mc
