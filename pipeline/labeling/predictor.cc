#include "pipeline/labeling/predictor.h"

#include <Eigen/Dense>

#include "core/kinematics/kinematics.h"
#include "core/util/error.h"

namespace mc {

std::string PredictorSpec::Name() const {
  return "K" + std::to_string(order) + "F" + std::to_string(history);
}

std::vector<double> PolynomialExtrapolationWeights(int order, int history) {
  MC_CHECK(order >= 0 && history >= order + 1) << "K=" << order << " F=" << history;
  // Samples at s = 0, -1, ..., -(F-1); the fitted c = (A^T A)^-1 A^T x, the
  // prediction at s = 1 is e^T c with e = (1, 1, ..., 1).
  Eigen::MatrixXd a(history, order + 1);
  for (int i = 0; i < history; ++i) {
    double power = 1;
    for (int k = 0; k <= order; ++k) {
      a(i, k) = power;
      power *= -static_cast<double>(i);
    }
  }
  const Eigen::VectorXd e = Eigen::VectorXd::Ones(order + 1);
  // w^T = e^T (A^T A)^-1 A^T, i.e. w = A (A^T A)^-1 e.
  const Eigen::VectorXd y = (a.transpose() * a).ldlt().solve(e);
  const Eigen::VectorXd w = a * y;
  return std::vector<double>(w.data(), w.data() + w.size());
}

PoseHistory::PoseHistory(const Model& model, int capacity)
    : model_(model),
      capacity_(capacity),
      poses_(capacity, Eigen::VectorXd::Zero(model.num_dof())),
      step_(model.num_dof()),
      sum_(model.num_dof()) {
  MC_CHECK(capacity >= 1);
}

void PoseHistory::Push(const Eigen::VectorXd& q) {
  head_ = (head_ + 1) % capacity_;
  poses_[head_] = q;
  size_ = std::min(size_ + 1, capacity_);
}

void PoseHistory::Predict(const std::vector<double>& weights, Eigen::VectorXd* q_out) {
  const int history = static_cast<int>(weights.size());
  MC_CHECK(history <= size_) << history << " poses needed, " << size_ << " held";
  const Eigen::VectorXd& latest = Get(0);
  sum_.setZero();
  for (int i = 1; i < history; ++i) {
    Difference(model_, latest, Get(i), step_);
    sum_ += weights[i] * step_;
  }
  Integrate(model_, latest, sum_, *q_out);
}

void PoseHistory::Hold(int first, int count, const Eigen::VectorXd& q) {
  for (int i = 0; i < size_; ++i) {
    poses_[(head_ - i + capacity_) % capacity_].segment(first, count) = q.segment(first, count);
  }
}

}  // namespace mc
