#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/model.h"

namespace mc {

// A symmetric num_dof x num_dof matrix with the sparsity of a kinematic tree's
// joint space: entry (i, j) may be non-zero only when one of DOF i, j is an
// ancestor of (or the same as) the other. Joint-space inertia matrices and the
// normal equations of marker fitting have this pattern, and it factors as
// H = L^T D L (leaves eliminated first) without any fill-in (Featherstone,
// "Rigid Body Dynamics Algorithms", 6.5): O(sum of squared chain lengths)
// instead of O(n^3).
//
// Stored row by row: row k holds (k, j) for the DOF j on k's chain to the
// root, ascending, ending with the diagonal (k, k). That chain is the prefix
// of LinkSupport up to k, and each ancestor's row is a prefix of it, so the
// factorization runs over contiguous spans.
class TreeSymmetricMatrix {
 public:
  explicit TreeSymmetricMatrix(const Model& model);

  int size() const { return static_cast<int>(row_offset_.size()) - 1; }
  int row_length(int k) const { return row_offset_[k + 1] - row_offset_[k]; }
  // The DOF j of row k's entries (ascending, the last is k).
  const int* chain(int k) const { return chain_.data() + row_offset_[k]; }
  double* row(int k) { return values_.data() + row_offset_[k]; }
  const double* row(int k) const { return values_.data() + row_offset_[k]; }
  double& diagonal(int k) { return values_[row_offset_[k + 1] - 1]; }
  double diagonal(int k) const { return values_[row_offset_[k + 1] - 1]; }
  // All stored entries (for copies between matrices of the same model).
  Eigen::VectorXd& values() { return values_; }
  const Eigen::VectorXd& values() const { return values_; }

  void SetZero() { values_.setZero(); }

  // Declares row k zero before position `start` (0 <= start < row_length):
  // the factorization skips those entries. A DOF that no marker sees couples
  // only within its joint, so its row starts at the joint's first DOF. The
  // caller keeps the promise; 0 (the default) promises nothing.
  void SetRowStart(int k, int start);
  int row_start(int k) const { return row_start_[k]; }
  // The full symmetric matrix (tests, debugging).
  Eigen::MatrixXd ToDense() const;

  // Factors in place into L^T D L (D on the diagonal, L's strict lower part
  // in the other entries). Returns false, leaving the values undefined, when
  // a pivot is not positive (the matrix is not positive definite). Declared
  // leading zeros (SetRowStart) are skipped.
  bool FactorLtdl();
  // With the factor: x <- H^-1 x.
  void SolveLtdl(Eigen::Ref<Eigen::VectorXd> x) const;

 private:
  std::vector<int> row_offset_;  // num_dof + 1
  std::vector<int> chain_;
  Eigen::VectorXd values_;
  std::vector<int> row_start_;  // declared leading zeros
  // Per row, where its non-zeros begin in the factor (set by FactorLtdl).
  std::vector<int> factor_row_start_;
};

// The Gauss-Newton normal equations of weighted marker fitting,
//   H = sum_m w_m J_m^T J_m,   g = sum_m w_m J_m^T (marker_in_world_m - target_m),
// over the markers with use[m] (J_m = d marker_in_world_m / d v), built the
// way the composite-rigid-body algorithm builds a joint-space inertia matrix:
// per link the weight, first and second moments of the markers of its
// subtree, then per DOF pair one 6-vector product. O(markers + sum of chain
// lengths), no per-marker Jacobian: far cheaper than accumulating J^T J
// marker by marker (O(sum of squared support sizes)).
class MarkerNormalEquations {
 public:
  explicit MarkerNormalEquations(const Model& model);

  // second_order: also the residuals' curvature term (curvature()),
  //   S = sum_m w_m sum_c r_mc d^2 marker_in_world_mc / dv^2,
  // so that H + S is the cost's full Hessian (Newton's method) rather than
  // its Gauss-Newton part. Exact for hinges, sliders and local-increment
  // rotations (balls, free joints); for coupled twists the twist's own
  // derivative is left out.
  void Build(const Model& model, const KinematicsData& data,
             const Eigen::Ref<const MarkerPositions>& targets, const std::vector<char>& use,
             bool second_order = false);

  TreeSymmetricMatrix& hessian() { return hessian_; }
  const TreeSymmetricMatrix& hessian() const { return hessian_; }
  Eigen::VectorXd& gradient() { return gradient_; }
  const Eigen::VectorXd& gradient() const { return gradient_; }
  // S of the last Build with second_order (same sparsity as hessian()).
  const TreeSymmetricMatrix& curvature() const { return curvature_; }

 private:
  TreeSymmetricMatrix hessian_;
  TreeSymmetricMatrix curvature_;
  Eigen::VectorXd gradient_;
  // Per link, over the used markers of its subtree (positions relative to the
  // root origin, for conditioning): total weight, sum w p, sum w p p^T,
  // sum w r, sum w p x r (r the residual).
  std::vector<double> weight_;
  std::vector<Eigen::Vector3d> first_moment_;
  std::vector<Eigen::Matrix3d> second_moment_;
  std::vector<Eigen::Vector3d> residual_sum_;
  std::vector<Eigen::Vector3d> residual_moment_;
  std::vector<Eigen::Matrix3d> residual_outer_;  // sum w r p^T (second_order)
  // Per DOF, the world twist of a unit increment: a point p moves by
  // angular x p + linear (p relative to the root origin).
  std::vector<Eigen::Vector3d> angular_;
  std::vector<Eigen::Vector3d> linear_;
  std::vector<int> dof_link_;
  // Per DOF, the first DOF of its joint when it is one of a local-increment
  // rotation triple (ball, free joint's rotation), else -1: second
  // derivatives within such a triple are symmetrised (Exp's second order).
  std::vector<int> rotation_triple_;
};

}  // namespace mc
