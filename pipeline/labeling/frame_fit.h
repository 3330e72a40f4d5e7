#pragma once

// One frame's labels and the pose solved on them: the state that every
// phase of the tracking loop (tracker.h) and the neighbourhood relabeling
// (relabel.h) change and judge. Marker IK (core/kinematics) on the labeled
// markers, their residuals, and the outlier test.

#include <Eigen/Core>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "core/kinematics/model.h"

namespace mc {

class FrameFit {
 public:
  FrameFit(const Model& model, const MarkerIkOptions& ik);

  // Per marker: the index of its point in the frame, -1 unlabeled.
  std::vector<int>& labels() { return labels_; }
  const std::vector<int>& labels() const { return labels_; }
  // Per marker: its residual after the last solve, NaN unlabeled.
  std::vector<double>& residual() { return residual_; }
  const std::vector<double>& residual() const { return residual_; }
  Eigen::VectorXd& q() { return q_; }
  const Eigen::VectorXd& q() const { return q_; }
  MarkerPositions& targets() { return targets_; }
  MarkerIkSummary& summary() { return summary_; }
  const MarkerIkSummary& summary() const { return summary_; }
  bool usable() const { return summary_.IsSolutionUsable(); }
  // IK iterations since the last ResetIterations.
  int iterations() const { return iterations_; }
  void ResetIterations() { iterations_ = 0; }

  // The labeled markers' points as IK targets (NaN for the others).
  void SetTargets(const Eigen::Vector3d* points);
  // Solves from q() on the targets, pulled towards `prior`; residuals after.
  void Solve(const Eigen::VectorXd& prior);
  // Unlabels the worst marker while its residual exceeds limit (at most
  // max_drops), solving again each time; returns how many.
  int DropOutliers(double limit, int max_drops, const Eigen::VectorXd& prior);
  // Forward kinematics of every marker at q(), also those the solve left out
  // (their links are stale in the IK workspace).
  const KinematicsData& SolvedKinematics();
  // The markers labeled now, or -1 when the solve is unusable or a labeled
  // residual exceeds limit.
  int LabeledWithinLimit(double limit) const;
  double LabeledRmsResidual() const;  // of the labeled markers; 0 none

 private:
  void ComputeResiduals();

  const Model& model_;
  MarkerIkOptions ik_;
  std::vector<int> labels_;
  std::vector<double> residual_;
  Eigen::VectorXd q_;
  MarkerPositions targets_;
  MarkerIkWorkspace workspace_;
  MarkerIkSummary summary_;
  KinematicsData fk_;
  int iterations_ = 0;
};

}  // namespace mc
