#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/model.h"
#include "core/kinematics/normal_equations.h"

namespace mc {

// Marker inverse kinematics: the pose q that brings the model's markers onto
// measured positions, shared by mc-solve (joint angles) and mc-label (fitting
// the labeled markers of a frame).
//
// Cost, in m^2 (no factor 1/2):
//   sum over present markers m   w_m |marker_in_world_m(q) - target_m|^2
//   + sum over DOF               prior weight   * |q (-) prior_pose|^2
//   + sum over unobserved DOF    default weight * |q (-) default_pose|^2
// where (-) is Difference (rotation vectors compare as rotations), w_m the
// model's marker weight, and a DOF is unobserved when no present marker
// depends on it (it is in no present marker link's support). The prior pose
// is the previous or predicted frame; the small default pull keeps DOF that
// no marker sees (fingers with a 40-marker set) well posed and lets an
// occluded limb relax slowly towards the default pose instead of drifting.
//
// Method: Levenberg-Marquardt in the tangent space (local rotation-vector
// increments: no gimbal lock). The normal equations J^T W J + priors have the
// tree's sparsity (DOF i and j couple only when one is an ancestor of the
// other); they are built from per-link moments of the markers, the way the
// composite-rigid-body algorithm builds a joint-space inertia matrix, and
// factored as H = L^T D L without fill-in (Featherstone's LTDL for branched
// trees): O(markers + sum of squared chain lengths) per iteration instead of
// O(markers * DOF^2 + DOF^3); DOF no marker sees cost O(1) (see
// normal_equations.h). Joint limits are bounds: coordinates on a bound whose
// gradient or step points outward are held there (an active set), a step
// that crosses bounds is projected onto them, or cut short where the first
// DOF reaches its bound when the projection does not lower the cost. A
// rotation vector with finite limits (a box on its coordinates) is stepped
// in its coordinates instead of local increments, through Jr(r), so that its
// bounds are bounds on the unknowns; limits within +-pi keep |r| away from
// 2 pi, where Jr is singular. Its priors then measure coordinate differences.
struct MarkerIkOptions {
  // Linear solves (accepted or rejected steps) at most.
  int max_iterations = 20;
  // Converged when the distance still to go (rad or m, largest tangent
  // coordinate) is below this: the step itself, or after two accepted steps
  // the rest of the geometric series their ratio predicts (Gauss-Newton
  // converges linearly near the optimum, by about residual / lever arm per
  // step). 1e-5 rad moves a marker 1 m away by 10 um; the RMS residual is
  // then within far less than 1 um of its optimum (first-order flat there).
  double step_tolerance = 1e-5;
  // ...or when the cost still to gain, estimated the same way from the last
  // decreases, is below this fraction of the cost. Along directions markers
  // barely constrain (redundant chains of 115-DOF models) the steps shrink
  // slowly while the cost is long flat: 1e-8 stops there with the RMS
  // residual within ~1e-8 / 2 of its optimum (relative).
  double cost_tolerance = 1e-8;
  // The Levenberg-Marquardt damping at the start, relative to the diagonal of
  // the normal equations (Marquardt scaling). Small: warm starts are close.
  double initial_damping = 1e-4;
  // Pull towards the prior pose, per DOF: m^2 of cost per rad^2 (rotations)
  // or per m^2 (translations). As a Gaussian motion prior the weight is
  // (marker noise / expected change per frame)^2: 1e-4 fits 1 mm noise and
  // 0.1 rad (or 0.1 m) per frame. It keeps redundant chains (spine segments
  // without markers, a scapula under an arm) well posed and quick to solve,
  // and biases a DOF that markers see with curvature h (a 5 cm lever per
  // marker: 2.5e-3 per rad^2) by weight / h of its distance to the prior:
  // small with a good prediction as the prior. Measured on models/human41
  // and human115 with their 40 markers, 1 mm noise: segment orientations are
  // as good or better than with a vanishing prior (1e-7), and human115 needs
  // 2-3x fewer iterations. Raise it for noisier markers (6 mm: ~4e-3); set it
  // near 0 for exact synthetic data when no bias is wanted.
  double prior_rotation_weight = 1e-4;
  double prior_translation_weight = 1e-4;
  // Per DOF instead of the two above when not empty (num_dof entries, >= 0):
  // OpenSim's IK coordinate tasks are such weights with the task's value in
  // the prior pose (the cost is the same sum w (q - value)^2).
  std::vector<double> dof_prior_weight;
  // Pull towards the model's default pose, unobserved DOF only. With the
  // defaults an unobserved DOF moves ~1% of the way to the default per frame.
  double default_rotation_weight = 1e-6;
  double default_translation_weight = 1e-6;
  // Newton steps: the normal equations get the residuals' curvature
  // (MarkerNormalEquations::Build's second_order) whenever that keeps them
  // positive definite (else that linearisation is solved Gauss-Newton).
  bool second_order = false;
  // Fewer present markers (finite target, weight > 0) than this: no solve.
  int min_markers = 3;

  // Throws OptionsError naming the field and the rule it breaks.
  void Validate() const;
};

enum class MarkerIkStatus {
  kConverged,      // a tolerance was met
  kHitLimit,       // converged with at least one DOF on a joint limit
  kMaxIterations,  // stopped at max_iterations: q is the best pose found
  kTooFewMarkers,  // fewer than min_markers present: q left as it was
};
const char* ToString(MarkerIkStatus status);  // "converged", "hit limit", ...

struct MarkerIkSummary {
  MarkerIkStatus status = MarkerIkStatus::kTooFewMarkers;
  int iterations = 0;  // linear solves, accepted or rejected
  int num_markers_used = 0;
  int num_dof_observed = 0;
  int num_dof_at_limit = 0;
  double initial_cost = 0;  // m^2, see MarkerIkOptions
  double final_cost = 0;
  // Distances |marker_in_world - target| over the markers used (m); NaN when
  // none was used.
  double rms_residual_m = 0;
  double max_residual_m = 0;
  std::string message;  // one line for logs

  // A pose worth keeping: anything but kTooFewMarkers.
  bool IsSolutionUsable() const { return status != MarkerIkStatus::kTooFewMarkers; }
};

// The system one iteration of SolveMarkerIk solves at a pose (for tests that
// check it against the cost): the cost (m^2, as in MarkerIkOptions), half its
// gradient and the Gauss-Newton Hessian (J^T W J + the priors' blocks) in the
// solver's step coordinates: tangent increments for unlimited rotation
// vectors (Integrate), coordinate steps for limited ones and scalar DOF; and
// the DOF the active set holds (on a bound with the gradient pushing out).
struct MarkerIkSystem {
  bool enough_markers = false;  // at least min_markers present
  double cost = 0;
  Eigen::VectorXd gradient;
  Eigen::MatrixXd hessian;
  std::vector<char> held;
};

// Everything a solve needs, sized once for a model: no allocation per frame.
// One per thread. It keeps the model's limits, default pose and joint types
// from construction: build a new one when those change.
class MarkerIkWorkspace {
 public:
  explicit MarkerIkWorkspace(const Model& model);

  // Forward kinematics at the last pose SolveMarkerIk returned (for
  // kTooFewMarkers: at the q it was given).
  const KinematicsData& kinematics() const { return current_; }

 private:
  friend class MarkerIkSolver;

  KinematicsData current_;
  KinematicsData trial_;
  Eigen::VectorXd q_, q_trial_, prior_pose_, default_pose_, lower_, upper_;
  Eigen::VectorXd gradient_, step_, diagonal_;
  Eigen::VectorXd prior_weight_, default_weight_;  // per DOF, this solve
  MarkerNormalEquations normal_;                   // the marker part at q_
  TreeSymmetricMatrix hessian_;                    // + priors
  TreeSymmetricMatrix factor_;                     // + damping, factored
  std::vector<int> dof_link_;
  std::vector<int> own_joint_start_;  // where the DOF's joint begins in its chain
  std::vector<char> scalar_dof_;      // not part of a rotation vector
  std::vector<char> present_, link_observed_, observed_, fixed_;
  int num_fixed_ = 0;
  std::vector<int> rotation_blocks_;    // first DOF of each unlimited rotation vector
  std::vector<int> coordinate_blocks_;  // ... of each limited one
  std::vector<Eigen::Quaterniond> prior_rotation_inverse_, default_rotation_inverse_;
};

// Solves for q with the default options, starting from *q (warm start), with
// the prior pose *q.
void SolveMarkerIk(const Model& model, const Eigen::Ref<const MarkerPositions>& targets,
                   Eigen::VectorXd* q, MarkerIkWorkspace* workspace, MarkerIkSummary* summary);
// The same with options.
void SolveMarkerIk(const Model& model, const MarkerIkOptions& options,
                   const Eigen::Ref<const MarkerPositions>& targets, Eigen::VectorXd* q,
                   MarkerIkWorkspace* workspace, MarkerIkSummary* summary);
// The same with a separate prior pose (e.g. warm start from the prediction,
// prior at the previous frame). prior_pose may alias *q.
void SolveMarkerIk(const Model& model, const MarkerIkOptions& options,
                   const Eigen::Ref<const MarkerPositions>& targets,
                   const Eigen::Ref<const Eigen::VectorXd>& prior_pose, Eigen::VectorXd* q,
                   MarkerIkWorkspace* workspace, MarkerIkSummary* summary);

// The system at q as given (not clamped to the limits; see MarkerIkSystem).
// Allocates: for tests and diagnostics, not the per-frame loop.
void EvaluateMarkerIkSystem(const Model& model, const MarkerIkOptions& options,
                            const Eigen::Ref<const MarkerPositions>& targets,
                            const Eigen::Ref<const Eigen::VectorXd>& prior_pose,
                            const Eigen::VectorXd& q, MarkerIkWorkspace* workspace,
                            MarkerIkSystem* system);

}  // namespace mc
