#pragma once

// Motion prediction in joint space (the seed paper's step 1): a polynomial of
// order K fitted by least squares through the last F poses and extended one
// frame. The fit is linear in the poses, so its extrapolation is a fixed
// weighted sum of them; the weights depend only on K and F and are computed
// once.
//
// q holds rotation vectors whose increments are local (core/kinematics,
// model.h), so poses are not added directly: every past pose is expressed in
// the tangent chart at the latest pose, v_i = Difference(q_0, q_i) (v_0 = 0),
// the weights combine those, and the prediction is Integrate(q_0, sum w_i v_i).
// Within a chart of a few frames' motion this is the paper's curve fit.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/kinematics/model.h"

namespace mc {

struct PredictorSpec {
  int order = 1;    // K: 0 holds the last pose, 1 constant velocity, 2 constant acceleration
  int history = 2;  // F >= K + 1 poses
  std::string Name() const;  // "K1F2"
};

// The extrapolation weights of one (K, F): next = sum_i weights[i] * x(-i),
// i = 0 the latest frame. Sum to 1 (a constant is reproduced).
std::vector<double> PolynomialExtrapolationWeights(int order, int history);

// A ring of the last poses, newest first, with the predictors evaluated on it.
class PoseHistory {
 public:
  PoseHistory(const Model& model, int capacity);

  void Clear() { size_ = 0; }
  void Push(const Eigen::VectorXd& q);
  int size() const { return size_; }
  int capacity() const { return capacity_; }
  // The i-th newest pose (0: the latest).
  const Eigen::VectorXd& Get(int i) const { return poses_[(head_ - i + capacity_) % capacity_]; }

  // Sets coordinates [first, first + count) of every stored pose to q's: a
  // joint whose past values were wrong (a label swap fixed) is predicted to
  // hold still instead of extrapolating the jump.
  void Hold(int first, int count, const Eigen::VectorXd& q);

  // *q_out = the prediction of `spec` for the next frame, with the weights
  // `weights` (PolynomialExtrapolationWeights(spec)); needs size() >= history.
  // Allocation-free.
  void Predict(const std::vector<double>& weights, Eigen::VectorXd* q_out);

 private:
  const Model& model_;
  int capacity_;
  int size_ = 0;
  int head_ = -1;
  std::vector<Eigen::VectorXd> poses_;
  Eigen::VectorXd step_, sum_;
};

}  // namespace mc
