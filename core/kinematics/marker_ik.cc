#include "core/kinematics/marker_ik.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/geometry/rotation.h"
#include "core/util/error.h"
#include "core/util/options_check.h"

namespace mc {
namespace {

// Damping scale for a DOF whose normal-equation diagonal is (near) zero: a DOF
// with no marker and no prior weight then gets a zero step, not a NaN.
constexpr double kMinDiagonal = 1e-12;
constexpr double kMinDamping = 1e-12;
constexpr double kMaxDamping = 1e16;

void CheckFinite(double value, const char* field, bool positive) {
  if (!std::isfinite(value) || value < 0 || (positive && value == 0)) {
    ThrowOptionsError("MarkerIkOptions", field,
                      std::string("must be a finite ") + (positive ? "positive" : "non-negative") +
                          " number, got " + std::to_string(value));
  }
}

// Jr^-1(x)^T Jr^-1(x), the Gauss-Newton block of a rotation prior with
// residual x = Log(R_prior^T R). With K = Skew(x), K^2 = x x^T - |x|^2 I and
// Jr^-1 = I + K / 2 + b K^2 = c I + K / 2 + b x x^T (c = 1 - b |x|^2), the
// product is (c^2 + |x|^2 / 4) I + (2 b c + b^2 |x|^2 - 1/4) x x^T.
void PriorBlock(const Eigen::Vector3d& x, Eigen::Matrix3d* block) {
  const double theta2 = x.squaredNorm();
  double b;
  if (theta2 < 1e-4) {
    b = 1.0 / 12.0 + theta2 / 720.0;
  } else {
    // 1 / theta^2 - cot(theta / 2) / (2 theta): stable up to theta = pi.
    const double theta = std::sqrt(theta2);
    b = 1.0 / theta2 - 1.0 / (2.0 * theta * std::tan(0.5 * theta));
  }
  const double c = 1.0 - b * theta2;
  block->noalias() = (2 * b * c + b * b * theta2 - 0.25) * x * x.transpose();
  block->diagonal().array() += c * c + 0.25 * theta2;
}

}  // namespace

void MarkerIkOptions::Validate() const {
  if (max_iterations < 1) {
    ThrowOptionsError("MarkerIkOptions", "max_iterations",
                      "must be at least 1, got " + std::to_string(max_iterations));
  }
  if (min_markers < 1) {
    ThrowOptionsError("MarkerIkOptions", "min_markers",
                      "must be at least 1, got " + std::to_string(min_markers));
  }
  CheckFinite(step_tolerance, "step_tolerance", false);
  CheckFinite(cost_tolerance, "cost_tolerance", false);
  CheckFinite(initial_damping, "initial_damping", true);
  CheckFinite(prior_rotation_weight, "prior_rotation_weight", false);
  CheckFinite(prior_translation_weight, "prior_translation_weight", false);
  CheckFinite(default_rotation_weight, "default_rotation_weight", false);
  CheckFinite(default_translation_weight, "default_translation_weight", false);
  for (double weight : dof_prior_weight) CheckFinite(weight, "dof_prior_weight", false);
}

const char* ToString(MarkerIkStatus status) {
  switch (status) {
    case MarkerIkStatus::kConverged:
      return "converged";
    case MarkerIkStatus::kHitLimit:
      return "hit limit";
    case MarkerIkStatus::kMaxIterations:
      return "max iterations";
    case MarkerIkStatus::kTooFewMarkers:
      return "too few markers";
  }
  return "?";
}

MarkerIkWorkspace::MarkerIkWorkspace(const Model& model)
    : current_(model),
      trial_(model),
      q_(model.num_dof()),
      q_trial_(model.num_dof()),
      prior_pose_(model.num_dof()),
      default_pose_(model.DefaultPose()),
      lower_(model.LowerLimits()),
      upper_(model.UpperLimits()),
      gradient_(model.num_dof()),
      step_(model.num_dof()),
      diagonal_(model.num_dof()),
      prior_weight_(model.num_dof()),
      default_weight_(model.num_dof()),
      normal_(model),
      hessian_(model),
      factor_(model),
      dof_link_(model.num_dof(), -1),
      own_joint_start_(model.num_dof(), 0),
      scalar_dof_(model.num_dof(), 1),
      present_(model.num_markers(), 0),
      link_observed_(model.num_links(), 0),
      observed_(model.num_dof(), 0),
      fixed_(model.num_dof(), 0) {
  for (int k = 0; k < model.num_dof(); ++k) {
    dof_link_[k] = model.dof(k).link;
    // The chain of k ends with its joint's DOF up to k.
    own_joint_start_[k] = factor_.row_length(k) - 1 - (k - model.link(dof_link_[k]).first_dof);
  }
  for (const Link& link : model.links()) {
    const JointType type = link.joint.type;
    if (type == JointType::kBall || type == JointType::kFree) {
      const int first = link.first_dof + (type == JointType::kFree ? 3 : 0);
      bool limited = false;
      for (int k = 0; k < 3; ++k) {
        limited |= std::isfinite(lower_[first + k]) || std::isfinite(upper_[first + k]);
      }
      if (limited) {
        // Bounds on rotation-vector coordinates: solved in coordinate steps
        // (see MarkerIkOptions), like any scalar DOF.
        coordinate_blocks_.push_back(first);
        continue;
      }
      rotation_blocks_.push_back(first);
      for (int k = 0; k < 3; ++k) scalar_dof_[first + k] = 0;
      default_rotation_inverse_.push_back(
          QuaternionFromRotationVector(default_pose_.segment<3>(first)).conjugate());
    }
  }
  prior_rotation_inverse_.resize(rotation_blocks_.size());
}

// One solve: holds the references, runs Levenberg-Marquardt on the workspace.
class MarkerIkSolver {
 public:
  MarkerIkSolver(const Model& model, const MarkerIkOptions& options,
                 const Eigen::Ref<const MarkerPositions>& targets, MarkerIkWorkspace* workspace)
      : model_(model), options_(options), targets_(targets), ws_(*workspace) {}

  void Run(const Eigen::Ref<const Eigen::VectorXd>& prior_pose, Eigen::VectorXd* q,
           MarkerIkSummary* summary);
  // EvaluateMarkerIkSystem.
  void Evaluate(const Eigen::Ref<const Eigen::VectorXd>& prior_pose, const Eigen::VectorXd& q,
                MarkerIkSystem* system);

 private:
  // Checks the inputs, copies the prior and q into the workspace, finds the
  // present markers and observed DOF and sets the prior weights; returns
  // whether there are enough markers to solve.
  bool Prepare(const Eigen::Ref<const Eigen::VectorXd>& prior_pose, const Eigen::VectorXd& q);
  // The cost of pose q whose forward kinematics is in data.
  double Cost(const Eigen::VectorXd& q, const KinematicsData& data) const;
  // J^T W J + priors and the half gradient at ws_.q_ / ws_.current_.
  void BuildNormalEquations();
  // hessian_ and gradient_ from ws_.normal_: J^T W J (+ S with newton) + priors.
  void AssembleHessian(bool newton);
  // Re-expresses the normal equations of limited rotation vectors in
  // coordinate steps dr instead of local increments.
  void ToCoordinateSteps();
  // Holds scalar DOF that sit on a bound with the gradient pushing outward;
  // returns whether that set changed.
  bool UpdateActiveSet();
  // Solves (H + mu diag(H)) step = -gradient over the free DOF; false when
  // the factorization breaks down (then more damping helps).
  bool SolveDamped(double mu);
  // Holds the free DOF on a bound whose step points outward; returns whether
  // there were any.
  bool HoldOutwardSteps();
  // The largest fraction of the step that stays within the bounds.
  double FeasibleFraction() const;
  // q_trial = q (+) step (coordinate steps for limited rotation vectors),
  // clamped to the limits, and its forward kinematics; returns whether the
  // clamp moved anything.
  bool TrialPoint();
  void Finish(MarkerIkStatus status, int iterations, double initial_cost, double final_cost,
              MarkerIkSummary* summary) const;

  const Model& model_;
  const MarkerIkOptions& options_;
  const Eigen::Ref<const MarkerPositions>& targets_;
  MarkerIkWorkspace& ws_;
  int num_present_ = 0;
  bool newton_ = false;  // the Hessian assembled has the curvature term
};

double MarkerIkSolver::Cost(const Eigen::VectorXd& q, const KinematicsData& data) const {
  double cost = 0;
  for (int m = 0; m < model_.num_markers(); ++m) {
    if (!ws_.present_[m]) continue;
    const Eigen::Vector3d residual = data.marker_in_world[m] - targets_.row(m).transpose();
    cost += model_.marker(m).weight * residual.squaredNorm();
  }
  for (int k = 0; k < model_.num_dof(); ++k) {
    if (!ws_.scalar_dof_[k]) continue;
    const double to_prior = q[k] - ws_.prior_pose_[k];
    const double to_default = q[k] - ws_.default_pose_[k];
    cost += ws_.prior_weight_[k] * to_prior * to_prior +
            ws_.default_weight_[k] * to_default * to_default;
  }
  for (size_t b = 0; b < ws_.rotation_blocks_.size(); ++b) {
    const int i = ws_.rotation_blocks_[b];
    const Eigen::Quaterniond rotation = QuaternionFromRotationVector(q.segment<3>(i));
    if (ws_.prior_weight_[i] > 0) {
      cost += ws_.prior_weight_[i] *
              RotationVectorFromQuaternion(ws_.prior_rotation_inverse_[b] * rotation).squaredNorm();
    }
    if (ws_.default_weight_[i] > 0) {
      cost +=
          ws_.default_weight_[i] *
          RotationVectorFromQuaternion(ws_.default_rotation_inverse_[b] * rotation).squaredNorm();
    }
  }
  return cost;
}

void MarkerIkSolver::ToCoordinateSteps() {
  TreeSymmetricMatrix& h = ws_.hessian_;
  const int n = model_.num_dof();
  for (const int i : ws_.coordinate_blocks_) {
    // Exp(r + dr) ~= Exp(r) Exp(Jr(r) dr): local increments w = Jr dr, so
    // H <- B^T H B and g <- B^T g with B = Jr on the block, I elsewhere.
    const Eigen::Matrix3d jr = RightJacobianSO3(ws_.q_.segment<3>(i));
    const int position = h.row_length(i) - 1;  // of DOF i in every chain through it
    for (int k = i + 3; k < n; ++k) {
      if (h.row_length(k) <= position + 2 || h.chain(k)[position] != i) continue;
      double* entries = h.row(k) + position;
      const Eigen::RowVector3d row = Eigen::RowVector3d(entries[0], entries[1], entries[2]) * jr;
      for (int c = 0; c < 3; ++c) entries[c] = row[c];
    }
    double* rows[3] = {h.row(i), h.row(i + 1), h.row(i + 2)};
    for (int p = 0; p < position; ++p) {
      const Eigen::Vector3d column =
          jr.transpose() * Eigen::Vector3d(rows[0][p], rows[1][p], rows[2][p]);
      for (int r = 0; r < 3; ++r) rows[r][p] = column[r];
    }
    Eigen::Matrix3d block;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c <= r; ++c) block(r, c) = block(c, r) = rows[r][position + c];
    }
    block = jr.transpose() * block * jr;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c <= r; ++c) rows[r][position + c] = block(r, c);
    }
    ws_.gradient_.segment<3>(i) = jr.transpose() * ws_.gradient_.segment<3>(i);
  }
}

void MarkerIkSolver::BuildNormalEquations() {
  ws_.normal_.Build(model_, ws_.current_, targets_, ws_.present_, options_.second_order);
  AssembleHessian(options_.second_order);
}

void MarkerIkSolver::AssembleHessian(bool newton) {
  newton_ = newton;
  ws_.hessian_.values() = ws_.normal_.hessian().values();
  if (newton) ws_.hessian_.values() += ws_.normal_.curvature().values();
  ws_.gradient_ = ws_.normal_.gradient();
  TreeSymmetricMatrix& h = ws_.hessian_;
  ToCoordinateSteps();
  for (int k = 0; k < model_.num_dof(); ++k) {
    if (!ws_.scalar_dof_[k]) continue;
    h.diagonal(k) += ws_.prior_weight_[k] + ws_.default_weight_[k];
    ws_.gradient_[k] += ws_.prior_weight_[k] * (ws_.q_[k] - ws_.prior_pose_[k]) +
                        ws_.default_weight_[k] * (ws_.q_[k] - ws_.default_pose_[k]);
  }
  // A rotation prior's residual is Log(R_prior^T R); a local increment w moves
  // it by Jr^-1(residual) w.
  for (size_t b = 0; b < ws_.rotation_blocks_.size(); ++b) {
    const int i = ws_.rotation_blocks_[b];
    const Eigen::Quaterniond rotation = QuaternionFromRotationVector(ws_.q_.segment<3>(i));
    const double weights[2] = {ws_.prior_weight_[i], ws_.default_weight_[i]};
    const Eigen::Quaterniond* inverses[2] = {&ws_.prior_rotation_inverse_[b],
                                             &ws_.default_rotation_inverse_[b]};
    for (int p = 0; p < 2; ++p) {
      if (weights[p] == 0) continue;
      const Eigen::Vector3d residual = RotationVectorFromQuaternion(*inverses[p] * rotation);
      Eigen::Matrix3d block;
      PriorBlock(residual, &block);
      block *= weights[p];
      // Jr^-T(x) x == x: the gradient needs no Jacobian.
      ws_.gradient_.segment<3>(i) += weights[p] * residual;
      // Rows i, i+1, i+2 end with (.., i), (.., i, i+1), (.., i, i+1, i+2).
      for (int r = 0; r < 3; ++r) {
        double* row_end = &h.diagonal(i + r);
        for (int c = 0; c <= r; ++c) row_end[c - r] += block(r, c);
      }
    }
  }
}

bool MarkerIkSolver::UpdateActiveSet() {
  bool changed = false;
  ws_.num_fixed_ = 0;
  for (int k = 0; k < model_.num_dof(); ++k) {
    const double q = ws_.q_[k];
    const double g = ws_.gradient_[k];
    const char fixed =
        ws_.scalar_dof_[k] && ((q <= ws_.lower_[k] && g > 0) || (q >= ws_.upper_[k] && g < 0));
    changed |= fixed != ws_.fixed_[k];
    ws_.fixed_[k] = fixed;
    ws_.num_fixed_ += fixed;
  }
  return changed;
}

bool MarkerIkSolver::HoldOutwardSteps() {
  bool added = false;
  for (int k = 0; k < model_.num_dof(); ++k) {
    if (!ws_.scalar_dof_[k] || ws_.fixed_[k]) continue;
    const double q = ws_.q_[k];
    const double step = ws_.step_[k];
    if ((q <= ws_.lower_[k] && step < 0) || (q >= ws_.upper_[k] && step > 0)) {
      ws_.fixed_[k] = 1;
      ++ws_.num_fixed_;
      added = true;
    }
  }
  return added;
}

double MarkerIkSolver::FeasibleFraction() const {
  double alpha = 1;
  for (int k = 0; k < model_.num_dof(); ++k) {
    if (!ws_.scalar_dof_[k] || ws_.fixed_[k]) continue;
    const double step = ws_.step_[k];
    if (step > 0 && ws_.q_[k] + step > ws_.upper_[k]) {
      alpha = std::min(alpha, (ws_.upper_[k] - ws_.q_[k]) / step);
    } else if (step < 0 && ws_.q_[k] + step < ws_.lower_[k]) {
      alpha = std::min(alpha, (ws_.lower_[k] - ws_.q_[k]) / step);
    }
  }
  return std::max(alpha, 0.0);
}

bool MarkerIkSolver::TrialPoint() {
  Integrate(model_, ws_.q_, ws_.step_, ws_.q_trial_);
  for (const int i : ws_.coordinate_blocks_) {
    ws_.q_trial_.segment<3>(i) = ws_.q_.segment<3>(i) + ws_.step_.segment<3>(i);
  }
  const bool projected = ClampToLimits(model_, &ws_.q_trial_) > 0;
  ForwardKinematics(model_, ws_.q_trial_, ws_.link_observed_, &ws_.trial_);
  return projected;
}

bool MarkerIkSolver::SolveDamped(double mu) {
  const int n = model_.num_dof();
  TreeSymmetricMatrix& f = ws_.factor_;
  f.values() = ws_.hessian_.values();
  for (int k = 0; k < n; ++k) {
    if (ws_.num_fixed_ > 0) {
      // A held DOF decouples: its row and column vanish, its step is zero.
      double* row = f.row(k);
      const int* chain = f.chain(k);
      for (int p = 0; p < f.row_length(k) - 1; ++p) {
        if (ws_.fixed_[k] || ws_.fixed_[chain[p]]) row[p] = 0;
      }
    }
    if (ws_.fixed_[k]) {
      f.diagonal(k) = 1;
      ws_.diagonal_[k] = 0;
      ws_.step_[k] = 0;
      continue;
    }
    ws_.diagonal_[k] = std::max(ws_.hessian_.diagonal(k), kMinDiagonal);
    f.diagonal(k) += mu * ws_.diagonal_[k];
    ws_.step_[k] = -ws_.gradient_[k];
  }
  if (!f.FactorLtdl()) return false;
  f.SolveLtdl(ws_.step_);
  return ws_.step_.allFinite();
}

void MarkerIkSolver::Finish(MarkerIkStatus status, int iterations, double initial_cost,
                            double final_cost, MarkerIkSummary* summary) const {
  const KinematicsData& data = ws_.current_;
  double sum = 0, max = 0;
  for (int m = 0; m < model_.num_markers(); ++m) {
    if (!ws_.present_[m]) continue;
    const double distance = (data.marker_in_world[m] - targets_.row(m).transpose()).norm();
    sum += distance * distance;
    max = std::max(max, distance);
  }
  int at_limit = 0, observed = 0;
  for (int k = 0; k < model_.num_dof(); ++k) {
    at_limit += ws_.q_[k] <= ws_.lower_[k] || ws_.q_[k] >= ws_.upper_[k];
    observed += ws_.observed_[k];
  }
  if (status == MarkerIkStatus::kConverged && at_limit > 0) status = MarkerIkStatus::kHitLimit;
  summary->status = status;
  summary->iterations = iterations;
  summary->num_markers_used = num_present_;
  summary->num_dof_observed = observed;
  summary->num_dof_at_limit = at_limit;
  summary->initial_cost = initial_cost;
  summary->final_cost = final_cost;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  summary->rms_residual_m = num_present_ > 0 ? std::sqrt(sum / num_present_) : nan;
  summary->max_residual_m = num_present_ > 0 ? max : nan;
  char text[256];
  if (status == MarkerIkStatus::kTooFewMarkers) {
    std::snprintf(text, sizeof(text), "too few markers: %d present, %d needed; pose unchanged",
                  num_present_, options_.min_markers);
  } else {
    std::snprintf(text, sizeof(text),
                  "%s after %d iterations: %d markers, RMS %.4f mm, max %.4f mm, cost %.3g -> "
                  "%.3g, %d of %d DOF observed, %d at a limit",
                  ToString(status), iterations, num_present_, 1e3 * summary->rms_residual_m,
                  1e3 * summary->max_residual_m, initial_cost, final_cost, observed,
                  model_.num_dof(), at_limit);
  }
  summary->message.reserve(sizeof(text));  // allocates once per summary, not per frame
  summary->message.assign(text);
}

bool MarkerIkSolver::Prepare(const Eigen::Ref<const Eigen::VectorXd>& prior_pose,
                             const Eigen::VectorXd& q) {
  options_.Validate();
  const int n = model_.num_dof();
  MC_CHECK(static_cast<int>(ws_.dof_link_.size()) == n &&
           static_cast<int>(ws_.present_.size()) == model_.num_markers() &&
           static_cast<int>(ws_.link_observed_.size()) == model_.num_links())
      << "MarkerIkWorkspace was built for another model";
  MC_CHECK(targets_.rows() == model_.num_markers())
      << "targets have " << targets_.rows() << " rows, the model " << model_.num_markers()
      << " markers";
  MC_CHECK(q.size() == n && prior_pose.size() == n)
      << "q and the prior pose need " << n << " coordinates";
  MC_CHECK(q.allFinite() && prior_pose.allFinite()) << "q or the prior pose is not finite";
  MC_CHECK(options_.dof_prior_weight.empty() ||
           static_cast<int>(options_.dof_prior_weight.size()) == n)
      << "MarkerIkOptions.dof_prior_weight has " << options_.dof_prior_weight.size()
      << " entries, the model " << n << " DOF";

  // Copy the prior first: it may alias q.
  ws_.prior_pose_ = prior_pose;
  ws_.q_ = q;

  // Present markers, then observed links (a marker sees its link's ancestors).
  num_present_ = 0;
  std::fill(ws_.link_observed_.begin(), ws_.link_observed_.end(), 0);
  std::fill(ws_.fixed_.begin(), ws_.fixed_.end(), 0);
  for (int m = 0; m < model_.num_markers(); ++m) {
    const Marker& marker = model_.marker(m);
    ws_.present_[m] = marker.weight > 0 && targets_.row(m).allFinite();
    if (ws_.present_[m]) {
      ++num_present_;
      ws_.link_observed_[marker.link] = 1;
    }
  }
  for (int l = model_.num_links() - 1; l > 0; --l) {
    if (ws_.link_observed_[l]) ws_.link_observed_[model_.link(l).parent] = 1;
  }
  for (int k = 0; k < n; ++k) {
    ws_.observed_[k] = ws_.link_observed_[ws_.dof_link_[k]];
    // An unobserved DOF's row holds only priors within its own joint.
    ws_.factor_.SetRowStart(k, ws_.observed_[k] ? 0 : ws_.own_joint_start_[k]);
    const bool rotational = ws_.current_.dof_rotational[k];
    ws_.prior_weight_[k] =
        !options_.dof_prior_weight.empty()
            ? options_.dof_prior_weight[k]
            : (rotational ? options_.prior_rotation_weight : options_.prior_translation_weight);
    ws_.default_weight_[k] = ws_.observed_[k] ? 0
                                              : (rotational ? options_.default_rotation_weight
                                                            : options_.default_translation_weight);
  }

  for (size_t b = 0; b < ws_.rotation_blocks_.size(); ++b) {
    ws_.prior_rotation_inverse_[b] =
        QuaternionFromRotationVector(ws_.prior_pose_.segment<3>(ws_.rotation_blocks_[b]))
            .conjugate();
  }
  return num_present_ >= options_.min_markers;
}

void MarkerIkSolver::Evaluate(const Eigen::Ref<const Eigen::VectorXd>& prior_pose,
                              const Eigen::VectorXd& q, MarkerIkSystem* system) {
  system->enough_markers = Prepare(prior_pose, q);
  ForwardKinematics(model_, ws_.q_, &ws_.current_);
  system->cost = Cost(ws_.q_, ws_.current_);
  BuildNormalEquations();
  UpdateActiveSet();
  system->gradient = ws_.gradient_;
  system->hessian = ws_.hessian_.ToDense();
  system->held = ws_.fixed_;
}

void MarkerIkSolver::Run(const Eigen::Ref<const Eigen::VectorXd>& prior_pose, Eigen::VectorXd* q,
                         MarkerIkSummary* summary) {
  const int n = model_.num_dof();
  if (!Prepare(prior_pose, *q)) {
    ForwardKinematics(model_, ws_.q_, &ws_.current_);
    const double cost = Cost(ws_.q_, ws_.current_);
    Finish(MarkerIkStatus::kTooFewMarkers, 0, cost, cost, summary);
    return;
  }

  // Links no present marker depends on matter only through the priors: the
  // iterations skip their forward kinematics.
  const bool partial = std::find(ws_.link_observed_.begin(), ws_.link_observed_.end(), 0) !=
                       ws_.link_observed_.end();
  ClampToLimits(model_, &ws_.q_);
  ForwardKinematics(model_, ws_.q_, ws_.link_observed_, &ws_.current_);
  double cost = Cost(ws_.q_, ws_.current_);
  const double initial_cost = cost;

  double mu = options_.initial_damping;
  double nu = 2;
  int iterations = 0;
  double previous_step = -1;     // the last accepted step's size, -1: none
  double previous_decrease = 0;  // and the cost decrease it brought
  bool converged = false;
  while (!converged && iterations < options_.max_iterations) {
    BuildNormalEquations();
    // Steps only form a steady series while the same DOF are free.
    if (UpdateActiveSet()) previous_step = -1;
    // Retry with more damping until a step lowers the cost.
    while (iterations < options_.max_iterations) {
      ++iterations;
      bool solved = SolveDamped(mu);
      // A DOF on a bound whose step points outward (the gradient alone can
      // miss it: coupling) is held too, else clamping it would break the
      // compensating motion of its neighbours.
      for (int round = 0; solved && round < 3 && HoldOutwardSteps(); ++round) {
        previous_step = -1;
        solved = SolveDamped(mu);
      }
      if (!solved && newton_) {
        // Not positive definite with the curvature term: Gauss-Newton for
        // this linearisation.
        AssembleHessian(false);
        if (UpdateActiveSet()) previous_step = -1;
        --iterations;
        continue;
      }
      if (!solved) {
        mu = std::min(mu * nu, kMaxDamping);
        nu *= 2;
        continue;
      }
      // A step that crosses bounds is projected onto them; when that fails
      // (clamping one DOF breaks the compensating motion of others), it is
      // cut short where the first DOF reaches its bound instead.
      double alpha = 1;
      bool projected = TrialPoint();
      double trial_cost = Cost(ws_.q_trial_, ws_.trial_);
      if (!(trial_cost < cost) && projected) {
        alpha = FeasibleFraction();
        if (alpha > 0) {
          ws_.step_ *= alpha;
          projected = TrialPoint();
          trial_cost = Cost(ws_.q_trial_, ws_.trial_);
        }
      }
      const double step_size = ws_.step_.cwiseAbs().maxCoeff();
      if (trial_cost < cost) {
        // Gain ratio against the damped quadratic model (Nielsen's update),
        // for the step shortened by alpha: (2 - alpha) (-g.s) + mu s.D s.
        double predicted = 0;
        for (int k = 0; k < n; ++k) {
          predicted += ws_.step_[k] *
                       (mu * ws_.diagonal_[k] * ws_.step_[k] - (2 - alpha) * ws_.gradient_[k]);
        }
        const double rho = predicted > 0 ? (cost - trial_cost) / predicted : 0;
        const double t = 2 * rho - 1;
        if (alpha == 1) mu = std::max(mu * std::max(1.0 / 3, 1 - t * t * t), kMinDamping);
        nu = 2;
        const double decrease = cost - trial_cost;
        ws_.q_.swap(ws_.q_trial_);
        std::swap(ws_.current_, ws_.trial_);
        if (step_size < options_.step_tolerance || decrease <= options_.cost_tolerance * cost) {
          converged = true;
        } else if (previous_step > 0 && rho > 0.5 && !projected) {
          // Near the optimum Gauss-Newton steps and cost decreases shrink by a
          // steady ratio (about residual / lever arm): what is left of a
          // geometric series is ~ last * ratio / (1 - ratio).
          const double ratio = step_size / previous_step;
          const double gain_ratio = decrease / previous_decrease;
          converged = (ratio < 1 && step_size * ratio < options_.step_tolerance * (1 - ratio)) ||
                      (gain_ratio < 1 &&
                       decrease * gain_ratio < options_.cost_tolerance * (1 - gain_ratio) * cost);
        }
        previous_step = projected ? -1 : step_size;
        previous_decrease = decrease;
        cost = trial_cost;
        break;
      }
      previous_step = -1;  // a rejected step breaks the ratio estimate
      // At least the initial damping: from Gauss-Newton's tiny mu doublings
      // would take many rejections to matter.
      mu = std::min(std::max(mu, options_.initial_damping) * nu, kMaxDamping);
      nu *= 2;
      // No lower cost even this close: a minimum up to rounding.
      if (step_size < options_.step_tolerance) {
        converged = true;
        break;
      }
    }
  }
  if (partial) ForwardKinematics(model_, ws_.q_, &ws_.current_);
  *q = ws_.q_;
  Finish(converged ? MarkerIkStatus::kConverged : MarkerIkStatus::kMaxIterations, iterations,
         initial_cost, cost, summary);
}

void EvaluateMarkerIkSystem(const Model& model, const MarkerIkOptions& options,
                            const Eigen::Ref<const MarkerPositions>& targets,
                            const Eigen::Ref<const Eigen::VectorXd>& prior_pose,
                            const Eigen::VectorXd& q, MarkerIkWorkspace* workspace,
                            MarkerIkSystem* system) {
  MarkerIkSolver(model, options, targets, workspace).Evaluate(prior_pose, q, system);
}

void SolveMarkerIk(const Model& model, const Eigen::Ref<const MarkerPositions>& targets,
                   Eigen::VectorXd* q, MarkerIkWorkspace* workspace, MarkerIkSummary* summary) {
  MarkerIkSolver(model, MarkerIkOptions(), targets, workspace).Run(*q, q, summary);
}

void SolveMarkerIk(const Model& model, const MarkerIkOptions& options,
                   const Eigen::Ref<const MarkerPositions>& targets, Eigen::VectorXd* q,
                   MarkerIkWorkspace* workspace, MarkerIkSummary* summary) {
  MarkerIkSolver(model, options, targets, workspace).Run(*q, q, summary);
}

void SolveMarkerIk(const Model& model, const MarkerIkOptions& options,
                   const Eigen::Ref<const MarkerPositions>& targets,
                   const Eigen::Ref<const Eigen::VectorXd>& prior_pose, Eigen::VectorXd* q,
                   MarkerIkWorkspace* workspace, MarkerIkSummary* summary) {
  MarkerIkSolver(model, options, targets, workspace).Run(prior_pose, q, summary);
}

}  // namespace mc
