#pragma once

// The joint estimate of a subject calibration (Ceres): per-frame poses q_f,
// per-marker offsets marker_in_link_m and per-segment length scales s_g,
// minimising
//   sum_f,m rho(|marker_in_world_m(q_f; s, offsets) - measured_fm|^2 / sigma^2)
//   + sum_g ((s_g - 1) / sigma_s)^2 + sum_m |offset_m - prior_m|^2 / sigma_m^2
//   + sum_f |q_f (-) q_f,start|^2 / sigma_q^2
//   + sum_f,d (excess of q_f,d over its joint limits / sigma_l)^2
// with rho Cauchy's loss (bad frames and markers count less), priors that
// hold what the data do not determine at the template, and a weak pull of
// each pose to its IK start (it only keeps DOF no marker sees well posed).
//
// Poses are stepped in the model's tangent space (local rotation-vector
// increments, core/kinematics): the cost functions give Jacobians with
// respect to the tangent increment directly (the library's point Jacobians),
// so the pose manifold's Plus is Integrate and its Jacobian the identity by
// that convention. Forward kinematics runs once per evaluation point and
// frame (an EvaluationCallback), not once per marker. The poses are
// eliminated first (DENSE_SCHUR: the reduced system is only scales and
// offsets).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/model.h"
#include "pipeline/subject/subject_segments.h"

namespace mc {

struct SubjectBundleOptions {
  double marker_sigma_m = 0.005;   // expected marker residual (skin motion, noise)
  double robust_scale = 3.0;       // Cauchy's scale, in marker sigmas
  double scale_prior_sigma = 0.2;  // length scales, relative
  double pose_prior_sigma = 1.0;   // rad or m, towards each frame's IK start
  // The model's joint limits as a soft bound on the fitted poses: a
  // coordinate past its limit by this (rad or m) costs as much as a marker
  // one sigma off (0: no bound, the poses free). CalibrateSubject applies
  // it only when the marker set leaves some offset to the data.
  double limit_sigma = 0.02;
  int max_iterations = 100;
  int threads = 1;
};

// What is estimated; in: the start, out: the solution.
struct SubjectBundleState {
  std::vector<double> scales;            // per SegmentScales scale
  std::vector<Eigen::Vector3d> offsets;  // per model marker, marker_in_link
  std::vector<Eigen::VectorXd> poses;    // per frame
};

struct SubjectBundleProblem {
  const Model* base = nullptr;  // the template: unscaled offsets, its markers' links and weights
  const SegmentScales* segments = nullptr;
  std::vector<MarkerPositions> targets;        // per frame, rows per model marker (NaN unseen)
  std::vector<Eigen::VectorXd> pose_priors;    // per frame
  std::vector<Eigen::Vector3d> offset_priors;  // per model marker
  std::vector<double> offset_prior_sigma_m;    // per model marker
};

struct SubjectBundleSummary {
  int iterations = 0;
  double initial_cost = 0;
  double final_cost = 0;
  bool usable = false;
  bool converged = false;  // met a tolerance (not stopped by max_iterations)
  std::string message;     // Ceres' brief report
};

SubjectBundleSummary SolveSubjectBundle(const SubjectBundleProblem& problem,
                                        const SubjectBundleOptions& options,
                                        SubjectBundleState* state);

// The marker terms alone (no priors, no robust loss) at `state`: residuals
// (3 per marker and frame seen, in frame then marker order, in marker sigmas)
// and their Jacobian as Ceres assembles it, columns in tangent increments:
// each frame's pose (num_dof), then every marker's offset (3), then the
// scales. For tests and diagnostics; the solve uses the same costs.
struct SubjectBundleEvaluation {
  Eigen::VectorXd residuals;
  Eigen::MatrixXd jacobian;
};
SubjectBundleEvaluation EvaluateSubjectBundleMarkers(const SubjectBundleProblem& problem,
                                                     const SubjectBundleOptions& options,
                                                     const SubjectBundleState& state);

// The template with the state's scales and offsets.
Model CalibratedModel(const Model& base, const SegmentScales& segments,
                      const SubjectBundleState& state);

// d marker_in_world / d (scales) at the pose of `data` of `model` (the
// calibrated model base was scaled into): 3 x num_scales.
Eigen::Matrix<double, 3, Eigen::Dynamic> MarkerScaleJacobian(const Model& base,
                                                             const SegmentScales& segments,
                                                             const KinematicsData& data,
                                                             int marker);

// Marginal standard deviations of the scales and offsets at the state: the
// Gauss-Newton covariance with the marker residuals at marker_sigma_m, the
// poses eliminated without their prior (so that what only the pose prior
// holds shows as undetermined) and the scale and offset priors included.
struct SubjectUncertainty {
  std::vector<double> scale_sigma;
  std::vector<Eigen::Vector3d> offset_sigma_m;
};
SubjectUncertainty EstimateSubjectUncertainty(const SubjectBundleProblem& problem,
                                              const SubjectBundleOptions& options,
                                              const SubjectBundleState& state);

}  // namespace mc
