#include "pipeline/labeling/frame_fit.h"

#include <cmath>
#include <limits>

namespace mc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

FrameFit::FrameFit(const Model& model, const MarkerIkOptions& ik)
    : model_(model),
      ik_(ik),
      labels_(model.num_markers(), -1),
      residual_(model.num_markers(), kNaN),
      q_(model.num_dof()),
      targets_(model.num_markers(), 3),
      workspace_(model),
      fk_(model) {}

void FrameFit::SetTargets(const Eigen::Vector3d* points) {
  for (int m = 0; m < model_.num_markers(); ++m) {
    if (labels_[m] >= 0) {
      targets_.row(m) = points[labels_[m]].transpose();
    } else {
      targets_.row(m).setConstant(kNaN);
    }
  }
}

void FrameFit::Solve(const Eigen::VectorXd& prior) {
  SolveMarkerIk(model_, ik_, targets_, prior, &q_, &workspace_, &summary_);
  iterations_ += summary_.iterations;
  ComputeResiduals();
}

void FrameFit::ComputeResiduals() {
  // The workspace holds forward kinematics at q_ for the links of present
  // markers (the solver skips the others).
  const KinematicsData& fk = workspace_.kinematics();
  for (int m = 0; m < model_.num_markers(); ++m) {
    residual_[m] =
        labels_[m] >= 0 ? (fk.marker_in_world[m] - targets_.row(m).transpose()).norm() : kNaN;
  }
}

int FrameFit::DropOutliers(double limit, int max_drops, const Eigen::VectorXd& prior) {
  int dropped = 0;
  for (; dropped < max_drops; ++dropped) {
    int worst = -1;
    double worst_r = limit;
    for (int m = 0; m < model_.num_markers(); ++m) {
      if (labels_[m] >= 0 && residual_[m] > worst_r) worst_r = residual_[m], worst = m;
    }
    if (worst < 0) break;
    labels_[worst] = -1;
    targets_.row(worst).setConstant(kNaN);
    Solve(prior);
  }
  return dropped;
}

const KinematicsData& FrameFit::SolvedKinematics() {
  ForwardKinematics(model_, q_, &fk_);
  return fk_;
}

int FrameFit::LabeledWithinLimit(double limit) const {
  if (!usable()) return -1;
  int labeled = 0;
  for (int m = 0; m < model_.num_markers(); ++m) {
    if (labels_[m] < 0) continue;
    if (residual_[m] > limit) return -1;
    ++labeled;
  }
  return labeled;
}

double FrameFit::LabeledRmsResidual() const {
  double sum_r2 = 0;
  int labeled = 0;
  for (int m = 0; m < model_.num_markers(); ++m) {
    if (labels_[m] < 0) continue;
    sum_r2 += residual_[m] * residual_[m];
    ++labeled;
  }
  return labeled > 0 ? std::sqrt(sum_r2 / labeled) : 0.0;
}

}  // namespace mc
