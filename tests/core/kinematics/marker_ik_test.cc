#include "core/kinematics/marker_ik.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/util/options_check.h"
#include "tests/core/kinematics/test_models.h"

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegree = kPi / 180;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

MarkerPositions MarkersAt(const Model& model, const Eigen::VectorXd& q) {
  KinematicsData data(model);
  ForwardKinematics(model, q, &data);
  MarkerPositions targets(model.num_markers(), 3);
  for (int m = 0; m < model.num_markers(); ++m)
    targets.row(m) = data.marker_in_world[m].transpose();
  return targets;
}

// A start near q: every rotational tangent coordinate off by up to
// `angle`, translations by up to 5 cm.
Eigen::VectorXd Perturbed(const Model& model, const Eigen::VectorXd& q, double angle,
                          std::mt19937& rng) {
  std::uniform_real_distribution<double> uniform(-1, 1);
  Eigen::VectorXd v(model.num_dof());
  for (int k = 0; k < model.num_dof(); ++k) {
    v[k] = (model.dof(k).rotational ? angle : 0.05) * uniform(rng);
  }
  return Integrate(model, q, v);
}

// A moderate random pose of the human-like model: rotation vectors up to
// 1.2 rad, hinge and universal angles within +-1 rad, anywhere in the room.
Eigen::VectorXd HumanPose(const Model& model, std::mt19937& rng) {
  Eigen::VectorXd q = 0.5 * test::RandomPose(model, rng);
  q.head<3>() *= 2;
  return q;
}

// For exact synthetic markers: a prior that only regularizes, so that the
// solution is the exact pose rather than one pulled towards the start.
MarkerIkOptions ExactDataOptions() {
  MarkerIkOptions options;
  options.prior_rotation_weight = 1e-9;
  options.prior_translation_weight = 1e-9;
  options.default_rotation_weight = 1e-11;
  options.default_translation_weight = 1e-11;
  return options;
}

// Per DOF error: rotation angle of a ball/free rotation (rad) for each of its
// three coordinates, |difference| for everything else.
Eigen::VectorXd JointErrors(const Model& model, const Eigen::VectorXd& a,
                            const Eigen::VectorXd& b) {
  Eigen::VectorXd errors = Difference(model, a, b).cwiseAbs();
  for (const Link& link : model.links()) {
    if (link.joint.type == JointType::kBall || link.joint.type == JointType::kFree) {
      const int i = link.first_dof + (link.joint.type == JointType::kFree ? 3 : 0);
      errors.segment<3>(i).setConstant(Difference(model, a, b).segment<3>(i).norm());
    }
  }
  return errors;
}

TEST(MarkerIkTest, NoiseFreeMarkersFromTenDegreesOff) {
  std::mt19937 rng(21);
  const Model model = test::HumanLikeModel(rng, 3);
  ASSERT_EQ(model.num_dof(), 41);
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd truth = HumanPose(model, rng);
    const MarkerPositions targets = MarkersAt(model, truth);
    Eigen::VectorXd q = Perturbed(model, truth, 10 * kDegree, rng);
    SolveMarkerIk(model, ExactDataOptions(), targets, &q, &workspace, &summary);
    EXPECT_EQ(summary.status, MarkerIkStatus::kConverged) << summary.message;
    EXPECT_TRUE(summary.IsSolutionUsable());
    EXPECT_LT(summary.rms_residual_m, 1e-5) << summary.message;
    EXPECT_LT(summary.max_residual_m, 1e-5) << summary.message;
    EXPECT_LT(summary.final_cost, summary.initial_cost);
    EXPECT_EQ(summary.num_markers_used, model.num_markers());
    EXPECT_EQ(summary.num_dof_observed, model.num_dof() - 2);  // the toes carry no marker
    const Eigen::VectorXd errors = JointErrors(model, truth, q);
    for (int k = 0; k < model.num_dof(); ++k) {
      if (model.link(model.dof(k).link).name.rfind("toe", 0) == 0) continue;
      const double limit = model.dof(k).rotational ? 0.01 * kDegree : 1e-5;
      EXPECT_LT(errors[k], limit) << model.dof(k).name << " trial " << trial;
    }
    // The workspace keeps the solution's forward kinematics.
    KinematicsData data(model);
    ForwardKinematics(model, q, &data);
    for (int m = 0; m < model.num_markers(); ++m) {
      EXPECT_EQ(workspace.kinematics().marker_in_world[m], data.marker_in_world[m]);
    }
  }
}

TEST(MarkerIkTest, DefaultPriorBiasIsSmallForFrameToFrameMotion) {
  std::mt19937 rng(43);
  const Model model = test::HumanLikeModel(rng, 3);
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  double worst = 0, worst_residual = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd truth = HumanPose(model, rng);
    // 1 degree per frame and DOF: 30 deg/s at 30 fps, everywhere at once.
    Eigen::VectorXd q = Perturbed(model, truth, 1 * kDegree, rng);
    SolveMarkerIk(model, MarkersAt(model, truth), &q, &workspace, &summary);
    EXPECT_EQ(summary.status, MarkerIkStatus::kConverged) << summary.message;
    worst_residual = std::max(worst_residual, summary.max_residual_m);
    const Eigen::VectorXd errors = JointErrors(model, truth, q);
    for (int k = 0; k < model.num_dof(); ++k) {
      if (model.link(model.dof(k).link).name.rfind("toe", 0) == 0) continue;
      if (model.dof(k).rotational) worst = std::max(worst, errors[k]);
    }
  }
  // The pull is weight / curvature of the distance to the prior: here up to
  // ~3% of 1 degree, with residuals of a few hundredths of a millimetre.
  EXPECT_LT(worst, 0.05 * kDegree);
  EXPECT_LT(worst_residual, 0.05e-3);
}

// Two hinges about one axis: only their sum is observable; the prior splits
// the rest evenly (equal weights), in one well-posed solve.
TEST(MarkerIkTest, DefaultPriorSplitsARedundantPair) {
  Model model;
  Link first;
  first.name = "first";
  first.joint.type = JointType::kHinge;
  first.joint.axis = Eigen::Vector3d::UnitZ();
  model.AddLink(first);
  Link second = first;
  second.name = "second";
  second.parent = 0;
  second.parent_from_joint.translation = Eigen::Vector3d(0, 0, 0.1);  // on the axis
  model.AddLink(second);
  for (const Eigen::Vector3d& offset : {Eigen::Vector3d(0.2, 0, 0), Eigen::Vector3d(0, 0.15, 0.05),
                                        Eigen::Vector3d(-0.1, 0, 0.1)}) {
    Marker marker;
    marker.name = "m" + std::to_string(model.num_markers());
    marker.link = 1;
    marker.marker_in_link = offset;
    model.AddMarker(marker);
  }
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  const Eigen::Vector2d truth(0.4, 0.3);
  const Eigen::Vector2d prior(0.1, 0.2);
  Eigen::VectorXd q = prior;
  SolveMarkerIk(model, MarkersAt(model, truth), &q, &workspace, &summary);
  EXPECT_EQ(summary.status, MarkerIkStatus::kConverged) << summary.message;
  EXPECT_LE(summary.iterations, 4) << summary.message;
  // Stationarity: the markers feel only the sum, so both priors pull alike.
  EXPECT_NEAR(q[0] - prior[0], q[1] - prior[1], 1e-9);
  // The sum, which the markers see, is pulled by weight / curvature of its
  // distance to the prior's sum only.
  EXPECT_NEAR(q.sum(), truth.sum(), 2e-3);
  EXPECT_LT(summary.max_residual_m, 0.1e-3);
}

TEST(MarkerIkTest, RandomTreesWithEveryJointType) {
  std::mt19937 rng(23);
  for (int trial = 0; trial < 5; ++trial) {
    const Model model = test::RandomTreeModel(rng, 20, 3);
    MarkerIkWorkspace workspace(model);
    MarkerIkSummary summary;
    const Eigen::VectorXd truth = test::RandomPose(model, rng);
    Eigen::VectorXd q = Perturbed(model, truth, 10 * kDegree, rng);
    SolveMarkerIk(model, ExactDataOptions(), MarkersAt(model, truth), &q, &workspace, &summary);
    EXPECT_EQ(summary.status, MarkerIkStatus::kConverged) << summary.message;
    EXPECT_LT(summary.max_residual_m, 1e-5) << summary.message;
  }
}

TEST(MarkerIkTest, MissingAndZeroWeightMarkersAreIgnored) {
  std::mt19937 rng(25);
  Model model = test::HumanLikeModel(rng, 3);
  model.mutable_marker(5).weight = 0;
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  const Eigen::VectorXd truth = HumanPose(model, rng);
  MarkerPositions targets = MarkersAt(model, truth);
  // One of the three markers of every link missing (a NaN anywhere in the row
  // counts), and the zero-weight marker far off.
  int missing = 0;
  for (int m = 0; m < model.num_markers(); m += 3) {
    targets(m, m % 2) = kNaN;
    ++missing;
  }
  targets.row(5) << 10, 10, 10;
  Eigen::VectorXd q = Perturbed(model, truth, 10 * kDegree, rng);
  SolveMarkerIk(model, ExactDataOptions(), targets, &q, &workspace, &summary);
  EXPECT_EQ(summary.status, MarkerIkStatus::kConverged) << summary.message;
  EXPECT_EQ(summary.num_markers_used, model.num_markers() - missing - 1);
  EXPECT_LT(summary.max_residual_m, 1e-5) << summary.message;
  const Eigen::VectorXd errors = JointErrors(model, truth, q);
  for (int k = 0; k < model.num_dof(); ++k) {
    if (model.link(model.dof(k).link).name.rfind("toe", 0) == 0) continue;
    EXPECT_LT(errors[k], model.dof(k).rotational ? 0.01 * kDegree : 1e-5) << model.dof(k).name;
  }
}

// Drops every marker on the links named here.
void DropMarkersOn(const Model& model, const std::vector<std::string>& links,
                   MarkerPositions* targets) {
  for (int m = 0; m < model.num_markers(); ++m) {
    for (const std::string& name : links) {
      if (model.link(model.marker(m).link).name == name) targets->row(m).setConstant(kNaN);
    }
  }
}

TEST(MarkerIkTest, UnobservedDofHeldAtThePrior) {
  std::mt19937 rng(27);
  const Model model = test::HumanLikeModel(rng, 3);
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  const Eigen::VectorXd truth = HumanPose(model, rng);
  MarkerPositions targets = MarkersAt(model, truth);
  DropMarkersOn(model, {"elbow_l", "wrist_l", "neck"}, &targets);
  const Eigen::VectorXd prior = Perturbed(model, truth, 20 * kDegree, rng);
  const int elbow = model.link(model.FindLink("elbow_l")).first_dof;
  const int wrist = model.link(model.FindLink("wrist_l")).first_dof;
  const int neck = model.link(model.FindLink("neck")).first_dof;

  MarkerIkOptions options = ExactDataOptions();
  options.default_rotation_weight = 0;
  options.default_translation_weight = 0;
  Eigen::VectorXd q = prior;
  SolveMarkerIk(model, options, targets, &q, &workspace, &summary);
  EXPECT_EQ(summary.status, MarkerIkStatus::kConverged) << summary.message;
  EXPECT_EQ(summary.num_dof_observed, model.num_dof() - 2 - 3 - 3);
  for (const int k : {elbow, wrist, wrist + 1, neck, neck + 1, neck + 2}) {
    EXPECT_NEAR(q[k], prior[k], 1e-12) << model.dof(k).name;
  }
  // The observed rest still fits.
  EXPECT_LT(summary.max_residual_m, 1e-5) << summary.message;

  // With the default pull, an unobserved DOF settles at the weighted mean of
  // prior and default pose; a rotation vector on the geodesic between them.
  options = ExactDataOptions();
  options.default_rotation_weight = 0.25 * options.prior_rotation_weight;
  q = prior;
  SolveMarkerIk(model, options, targets, &q, &workspace, &summary);
  EXPECT_EQ(summary.status, MarkerIkStatus::kConverged) << summary.message;
  const Eigen::VectorXd defaults = model.DefaultPose();
  const double t = 0.25 / 1.25;
  for (const int k : {elbow, wrist, wrist + 1}) {
    EXPECT_NEAR(q[k], (1 - t) * prior[k] + t * defaults[k], 1e-9) << model.dof(k).name;
  }
  const Eigen::Matrix3d prior_rotation = ExpSO3(prior.segment<3>(neck));
  const Eigen::Matrix3d expected =
      prior_rotation *
      ExpSO3(t * LogSO3(prior_rotation.transpose() * ExpSO3(defaults.segment<3>(neck))));
  EXPECT_LT(LogSO3(expected.transpose() * ExpSO3(q.segment<3>(neck))).norm(), 1e-8);
}

TEST(MarkerIkTest, SeparatePriorPose) {
  std::mt19937 rng(29);
  const Model model = test::HumanLikeModel(rng, 3);
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  const Eigen::VectorXd truth = HumanPose(model, rng);
  MarkerPositions targets = MarkersAt(model, truth);
  DropMarkersOn(model, {"elbow_r", "wrist_r"}, &targets);
  const Eigen::VectorXd prior = Perturbed(model, truth, 20 * kDegree, rng);
  const int elbow = model.link(model.FindLink("elbow_r")).first_dof;
  MarkerIkOptions options = ExactDataOptions();
  options.default_rotation_weight = 0;
  // Warm start elsewhere: the unobserved elbow still ends at the prior.
  Eigen::VectorXd q = Perturbed(model, truth, 10 * kDegree, rng);
  SolveMarkerIk(model, options, targets, prior, &q, &workspace, &summary);
  EXPECT_EQ(summary.status, MarkerIkStatus::kConverged) << summary.message;
  EXPECT_NEAR(q[elbow], prior[elbow], 1e-10);
  EXPECT_LT(summary.max_residual_m, 1e-5);
}

TEST(MarkerIkTest, TooFewMarkersLeavesThePose) {
  std::mt19937 rng(31);
  const Model model = test::HumanLikeModel(rng, 2);
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  const Eigen::VectorXd truth = HumanPose(model, rng);
  MarkerPositions targets = MarkersAt(model, truth);
  targets.bottomRows(model.num_markers() - 2).setConstant(kNaN);
  const Eigen::VectorXd start = Perturbed(model, truth, 10 * kDegree, rng);
  Eigen::VectorXd q = start;
  SolveMarkerIk(model, MarkerIkOptions(), targets, &q, &workspace, &summary);
  EXPECT_EQ(summary.status, MarkerIkStatus::kTooFewMarkers);
  EXPECT_FALSE(summary.IsSolutionUsable());
  EXPECT_EQ(summary.iterations, 0);
  EXPECT_EQ(summary.num_markers_used, 2);
  EXPECT_EQ(q, start);
  EXPECT_NE(summary.message.find("too few markers"), std::string::npos);

  targets.setConstant(kNaN);
  SolveMarkerIk(model, MarkerIkOptions(), targets, &q, &workspace, &summary);
  EXPECT_EQ(summary.status, MarkerIkStatus::kTooFewMarkers);
  EXPECT_TRUE(std::isnan(summary.rms_residual_m));
}

TEST(MarkerIkTest, JointLimitsAreBounds) {
  std::mt19937 rng(33);
  Model model = test::HumanLikeModel(rng, 3);
  const int knee = model.link(model.FindLink("knee_l")).first_dof;
  const int ankle = model.link(model.FindLink("ankle_l")).first_dof;
  model.mutable_dof(knee).lower = 0;
  model.mutable_dof(knee).upper = 0.3;
  model.mutable_dof(ankle).lower = -0.2;
  Eigen::VectorXd truth = HumanPose(model, rng);
  truth[knee] = 0.6;     // beyond the limit: the markers pull past it
  truth[ankle] = -0.15;  // inside
  const MarkerPositions targets = MarkersAt(model, truth);
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  const Eigen::VectorXd start = Perturbed(model, truth, 10 * kDegree, rng);
  Eigen::VectorXd q = start;
  SolveMarkerIk(model, ExactDataOptions(), targets, &q, &workspace, &summary);
  EXPECT_EQ(summary.status, MarkerIkStatus::kHitLimit) << summary.message;
  EXPECT_TRUE(summary.IsSolutionUsable());
  EXPECT_GE(summary.num_dof_at_limit, 1);
  EXPECT_EQ(q[knee], 0.3);
  EXPECT_GT(summary.rms_residual_m, 1e-3);

  // The bounded optimum: the same as with the knee pinned at its limit.
  Model pinned = model;
  pinned.mutable_dof(knee).lower = 0.3;
  MarkerIkWorkspace pinned_workspace(pinned);
  MarkerIkSummary pinned_summary;
  Eigen::VectorXd pinned_q = start;
  SolveMarkerIk(pinned, ExactDataOptions(), targets, &pinned_q, &pinned_workspace, &pinned_summary);
  EXPECT_EQ(pinned_summary.status, MarkerIkStatus::kHitLimit) << pinned_summary.message;
  EXPECT_NEAR(pinned_summary.final_cost, summary.final_cost, 1e-12);
  EXPECT_LT(JointErrors(model, pinned_q, q).maxCoeff(), 1e-5);
}

TEST(MarkerIkTest, BallJointLimitsAreBoundsOnTheRotationVector) {
  std::mt19937 rng(49);
  Model model = test::HumanLikeModel(rng, 3);
  // Box limits on every ball joint but the root, as subject models have them.
  for (const Link& link : model.links()) {
    if (link.joint.type != JointType::kBall) continue;
    for (int k = 0; k < 3; ++k) {
      model.mutable_dof(link.first_dof + k).lower = -0.4;
      model.mutable_dof(link.first_dof + k).upper = 0.4;
    }
  }
  const int chest = model.link(model.FindLink("chest")).first_dof;
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd truth = HumanPose(model, rng);
    ClampToLimits(model, &truth);
    truth.segment<3>(chest) << 0.2, -0.1, 0.5;  // beyond the limit in z
    const MarkerPositions targets = MarkersAt(model, truth);
    Eigen::VectorXd start = Perturbed(model, truth, 10 * kDegree, rng);
    ClampToLimits(model, &start);
    Eigen::VectorXd q = start;
    SolveMarkerIk(model, ExactDataOptions(), targets, &q, &workspace, &summary);
    EXPECT_EQ(summary.status, MarkerIkStatus::kHitLimit) << summary.message;
    EXPECT_LE(summary.iterations, 12) << summary.message;
    EXPECT_EQ(q[chest + 2], 0.4);
    // The bounded optimum: as with that coordinate pinned at its limit.
    Model pinned = model;
    pinned.mutable_dof(chest + 2).lower = 0.4;
    MarkerIkWorkspace pinned_workspace(pinned);
    MarkerIkSummary pinned_summary;
    Eigen::VectorXd pinned_q = start;
    SolveMarkerIk(pinned, ExactDataOptions(), targets, &pinned_q, &pinned_workspace,
                  &pinned_summary);
    EXPECT_NEAR(pinned_summary.final_cost, summary.final_cost, 1e-8 * summary.final_cost);
    EXPECT_LT((pinned_q - q).cwiseAbs().maxCoeff(), 1e-4);
  }
}

TEST(MarkerIkTest, WarmStartedTrackingWithNoise) {
  std::mt19937 rng(35);
  const Model model = test::HumanLikeModel(rng, 3);
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  std::normal_distribution<double> noise(0, 1e-3);
  const Eigen::VectorXd a = HumanPose(model, rng);
  const Eigen::VectorXd b = HumanPose(model, rng);
  const Eigen::VectorXd path = Difference(model, a, b);
  Eigen::VectorXd q = a;
  int total_iterations = 0;
  const int frames = 60;  // 2 s at 30 fps from pose a to pose b
  for (int frame = 0; frame <= frames; ++frame) {
    const Eigen::VectorXd truth = Integrate(model, a, path * (double(frame) / frames));
    MarkerPositions targets = MarkersAt(model, truth);
    for (int m = 0; m < targets.rows(); ++m) {
      for (int c = 0; c < 3; ++c) targets(m, c) += noise(rng);
    }
    SolveMarkerIk(model, MarkerIkOptions(), targets, &q, &workspace, &summary);
    EXPECT_TRUE(summary.status == MarkerIkStatus::kConverged) << summary.message;
    // 1 mm noise per coordinate: ~1.7 mm per marker before the fit absorbs some.
    EXPECT_LT(summary.rms_residual_m, 2.5e-3) << summary.message;
    EXPECT_GT(summary.rms_residual_m, 0.5e-3) << summary.message;
    total_iterations += summary.iterations;
  }
  EXPECT_LT(total_iterations, 8 * (frames + 1));
}

// Newton steps (second_order) reach the same optimum as Gauss-Newton, in
// fewer iterations when the residuals are the noise and the prior vanishes:
// one marker per link leaves redundant directions where the curvature term
// is as large as J^T W J.
TEST(MarkerIkTest, SecondOrderStepsReachTheSameOptimumSooner) {
  std::mt19937 rng(36);
  const Model model = test::HumanLikeModel(rng, 1);
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary gauss_newton, newton;
  std::normal_distribution<double> noise(0, 1e-3);
  MarkerIkOptions options;
  options.prior_rotation_weight = options.prior_translation_weight = 1e-10;
  options.step_tolerance = 1e-10;
  options.cost_tolerance = 1e-14;
  options.max_iterations = 500;
  int gauss_newton_iterations = 0, newton_iterations = 0;
  for (int frame = 0; frame < 5; ++frame) {
    const Eigen::VectorXd truth = HumanPose(model, rng);
    MarkerPositions targets = MarkersAt(model, truth);
    for (int m = 0; m < targets.rows(); ++m) {
      for (int c = 0; c < 3; ++c) targets(m, c) += noise(rng);
    }
    const Eigen::VectorXd start = Perturbed(model, truth, 3 * kDegree, rng);
    Eigen::VectorXd q_gauss_newton = start, q_newton = start;
    options.second_order = false;
    SolveMarkerIk(model, options, targets, &q_gauss_newton, &workspace, &gauss_newton);
    options.second_order = true;
    SolveMarkerIk(model, options, targets, &q_newton, &workspace, &newton);
    EXPECT_TRUE(newton.IsSolutionUsable()) << newton.message;
    EXPECT_NEAR(newton.final_cost, gauss_newton.final_cost, 1e-6 * gauss_newton.final_cost)
        << gauss_newton.message << " / " << newton.message;
    gauss_newton_iterations += gauss_newton.iterations;
    newton_iterations += newton.iterations;
  }
  // Measured: 781 against 114.
  EXPECT_LT(2 * newton_iterations, gauss_newton_iterations);
}

TEST(MarkerIkTest, RootTurningPastPiStaysContinuous) {
  std::mt19937 rng(37);
  const Model model = test::HumanLikeModel(rng, 3);
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  Eigen::VectorXd truth = HumanPose(model, rng);
  truth.segment<3>(3) = Eigen::Vector3d(0, 2.9, 0);  // yaw about y (up)
  Eigen::VectorXd q = truth;
  for (int frame = 0; frame < 10; ++frame) {
    truth[4] += 0.1;
    SolveMarkerIk(model, ExactDataOptions(), MarkersAt(model, truth), &q, &workspace, &summary);
    EXPECT_EQ(summary.status, MarkerIkStatus::kConverged) << summary.message;
    EXPECT_NEAR(q[4], truth[4], 1e-6) << "frame " << frame;
  }
  EXPECT_GT(q[4], kPi + 0.5);
}

TEST(MarkerIkTest, TargetsInAnyLayout) {
  std::mt19937 rng(41);
  const Model model = test::HumanLikeModel(rng, 3);
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  const Eigen::VectorXd truth = HumanPose(model, rng);
  const MarkerPositions targets = MarkersAt(model, truth);
  const Eigen::VectorXd start = Perturbed(model, truth, 10 * kDegree, rng);
  Eigen::VectorXd expected = start;
  SolveMarkerIk(model, targets, &expected, &workspace, &summary);  // default options
  EXPECT_EQ(summary.status, MarkerIkStatus::kConverged) << summary.message;
  // Points as std::vector<Eigen::Vector3d>, mapped without a copy.
  std::vector<Eigen::Vector3d> points(model.num_markers());
  for (int m = 0; m < model.num_markers(); ++m) points[m] = targets.row(m).transpose();
  Eigen::VectorXd q = start;
  SolveMarkerIk(model, MarkerIkOptions(),
                Eigen::Map<const MarkerPositions>(points[0].data(), model.num_markers(), 3), &q,
                &workspace, &summary);
  EXPECT_EQ(q, expected);
  // A column-major matrix (copied on the way in).
  const Eigen::MatrixX3d column_major = targets;
  q = start;
  SolveMarkerIk(model, MarkerIkOptions(), column_major, &q, &workspace, &summary);
  EXPECT_EQ(q, expected);
}

// The cost of MarkerIkOptions written from its definition, as a residual
// vector r with cost |r|^2: markers sqrt(w) (marker - target), priors
// sqrt(weight) (q (-) prior) per DOF, the default pull on unobserved DOF.
// Limited rotation vectors compare coordinates, as the solver steps them.
class CostFromDefinition {
 public:
  CostFromDefinition(const Model& model, const MarkerIkOptions& options,
                     const MarkerPositions& targets, const Eigen::VectorXd& prior)
      : model_(model),
        options_(options),
        targets_(targets),
        prior_(prior),
        coordinate_dof_(model.num_dof(), 0),
        observed_(model.num_dof(), 0) {
    for (const Link& link : model.links()) {
      if (link.joint.type != JointType::kBall && link.joint.type != JointType::kFree) continue;
      const int first = link.first_dof + (link.joint.type == JointType::kFree ? 3 : 0);
      bool limited = false;
      for (int k = 0; k < 3; ++k) {
        limited |=
            std::isfinite(model.dof(first + k).lower) || std::isfinite(model.dof(first + k).upper);
      }
      for (int k = 0; k < 3 && limited; ++k) coordinate_dof_[first + k] = 1;
    }
    std::vector<char> link_observed(model.num_links(), 0);
    for (int m = 0; m < model.num_markers(); ++m) {
      if (Present(m)) link_observed[model.marker(m).link] = 1;
    }
    for (int l = model.num_links() - 1; l > 0; --l) {
      if (link_observed[l]) link_observed[model.link(l).parent] = 1;
    }
    for (int k = 0; k < model.num_dof(); ++k) observed_[k] = link_observed[model.dof(k).link];
  }

  bool Present(int m) const { return model_.marker(m).weight > 0 && targets_.row(m).allFinite(); }
  bool Observed(int k) const { return observed_[k]; }
  bool Scalar(int k) const {  // a coordinate the solver steps and bounds directly
    const JointType type = model_.link(model_.dof(k).link).joint.type;
    const bool rotation_vector =
        type == JointType::kBall || (type == JointType::kFree && k >= model_.link(0).first_dof + 3);
    return !rotation_vector || coordinate_dof_[k];
  }

  Eigen::VectorXd Residuals(const Eigen::VectorXd& q) const {
    const int n = model_.num_dof();
    KinematicsData data(model_);
    ForwardKinematics(model_, q, &data);
    Eigen::VectorXd r(3 * model_.num_markers() + 2 * n);
    r.setZero();
    for (int m = 0; m < model_.num_markers(); ++m) {
      if (!Present(m)) continue;
      r.segment<3>(3 * m) = std::sqrt(model_.marker(m).weight) *
                            (data.marker_in_world[m] - targets_.row(m).transpose());
    }
    const Eigen::VectorXd to_prior = Offset(prior_, q);
    const Eigen::VectorXd to_default = Offset(model_.DefaultPose(), q);
    for (int k = 0; k < n; ++k) {
      const bool rotational = model_.dof(k).rotational;
      const double prior_weight =
          rotational ? options_.prior_rotation_weight : options_.prior_translation_weight;
      const double default_weight =
          rotational ? options_.default_rotation_weight : options_.default_translation_weight;
      const int row = 3 * model_.num_markers() + 2 * k;
      r[row] = std::sqrt(prior_weight) * to_prior[k];
      if (!observed_[k]) r[row + 1] = std::sqrt(default_weight) * to_default[k];
    }
    return r;
  }
  double Cost(const Eigen::VectorXd& q) const { return Residuals(q).squaredNorm(); }

  // q moved by h along step coordinate k.
  Eigen::VectorXd Step(const Eigen::VectorXd& q, int k, double h) const {
    Eigen::VectorXd v = Eigen::VectorXd::Zero(model_.num_dof());
    v[k] = h;
    Eigen::VectorXd moved = Integrate(model_, q, v);
    if (coordinate_dof_[k]) moved = q + v;  // the other coordinates stay
    return moved;
  }

 private:
  // q (-) from: tangent differences, coordinate ones for limited rotation vectors.
  Eigen::VectorXd Offset(const Eigen::VectorXd& from, const Eigen::VectorXd& q) const {
    Eigen::VectorXd d = Difference(model_, from, q);
    for (int k = 0; k < model_.num_dof(); ++k) {
      if (coordinate_dof_[k]) d[k] = q[k] - from[k];
    }
    return d;
  }

  const Model& model_;
  const MarkerIkOptions& options_;
  const MarkerPositions& targets_;
  const Eigen::VectorXd& prior_;
  std::vector<char> coordinate_dof_, observed_;
};

// The system an iteration solves, against central differences of the cost:
// the gradient against differences of the cost, the Gauss-Newton Hessian
// against J^T J of the differenced residuals, on random trees without
// limits, with limits around the pose (coordinate steps for limited ball
// joints, nothing held) and with DOF on their bounds (held exactly when the
// gradient pushes outward).
TEST(MarkerIkSystemTest, GradientAndHessianMatchCentralDifferencesOfTheCost) {
  std::mt19937 rng(61);
  std::normal_distribution<double> noise(0, 0.01);
  int num_held = 0, num_on_bound_free = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const int kind = trial % 3;  // 0: no limits, 1: limits around q, 2: DOF on bounds
    Model model = test::RandomTreeModel(rng, 14, 2);
    const Eigen::VectorXd q = 0.7 * test::RandomPose(model, rng);
    if (kind > 0) {
      for (int k = model.link(0).first_dof + 6; k < model.num_dof(); ++k) {
        model.mutable_dof(k).lower = q[k] - 0.3;
        model.mutable_dof(k).upper = q[k] + 0.2;
      }
    }
    MarkerPositions targets = MarkersAt(model, Perturbed(model, q, 5 * kDegree, rng));
    std::uniform_int_distribution<int> link_pick(1, model.num_links() - 1);
    const int hidden_a = link_pick(rng), hidden_b = link_pick(rng);
    for (int m = 0; m < model.num_markers(); ++m) {
      const int link = model.marker(m).link;
      if (link == hidden_a || link == hidden_b || m % 7 == 3) {
        targets.row(m).setConstant(kNaN);
      } else {
        targets.row(m) += Eigen::RowVector3d(noise(rng), noise(rng), noise(rng));
      }
    }
    const Eigen::VectorXd prior = Perturbed(model, q, 8 * kDegree, rng);
    MarkerIkOptions options;
    options.prior_rotation_weight = 1e-2;
    options.prior_translation_weight = 3e-3;
    options.default_rotation_weight = 4e-3;
    options.default_translation_weight = 2e-3;

    MarkerIkSystem system;
    {
      MarkerIkWorkspace workspace(model);
      EvaluateMarkerIkSystem(model, options, targets, prior, q, &workspace, &system);
    }
    const CostFromDefinition cost(model, options, targets, prior);
    std::vector<char> expect_held(model.num_dof(), 0);
    if (kind == 2) {
      // Every other bounded DOF on the bound its gradient pushes towards
      // (held), the rest on the opposite bound (free); the bounds' values
      // change neither the cost nor the system.
      for (int k = model.link(0).first_dof + 6, i = 0; k < model.num_dof(); ++k, ++i) {
        if (!cost.Scalar(k) || std::abs(system.gradient[k]) < 1e-9) continue;
        const bool outward = i % 2 == 0;
        if ((system.gradient[k] > 0) == outward) {
          model.mutable_dof(k).lower = q[k];
        } else {
          model.mutable_dof(k).upper = q[k];
        }
        expect_held[k] = outward;
        num_held += outward;
        num_on_bound_free += !outward;
      }
      MarkerIkWorkspace workspace(model);
      EvaluateMarkerIkSystem(model, options, targets, prior, q, &workspace, &system);
    }
    ASSERT_TRUE(system.enough_markers);
    const int n = model.num_dof();
    int unobserved = 0;
    for (int k = 0; k < n; ++k) unobserved += !cost.Observed(k);
    EXPECT_NEAR(system.cost, cost.Cost(q), 1e-12 * cost.Cost(q)) << trial;

    const double h = 1e-6;
    const Eigen::VectorXd residuals = cost.Residuals(q);
    Eigen::MatrixXd jacobian(residuals.size(), n);
    Eigen::VectorXd gradient(n);
    for (int k = 0; k < n; ++k) {
      const Eigen::VectorXd plus = cost.Step(q, k, h), minus = cost.Step(q, k, -h);
      gradient[k] = (cost.Cost(plus) - cost.Cost(minus)) / (2 * h) / 2;  // the half gradient
      jacobian.col(k) = (cost.Residuals(plus) - cost.Residuals(minus)) / (2 * h);
    }
    const Eigen::MatrixXd hessian = jacobian.transpose() * jacobian;
    const double g_scale = std::max(1e-3, gradient.cwiseAbs().maxCoeff());
    const double h_scale = hessian.cwiseAbs().maxCoeff();
    EXPECT_LT((system.gradient - gradient).cwiseAbs().maxCoeff(), 1e-6 * g_scale)
        << "trial " << trial << " (kind " << kind << ", " << n << " DOF, " << unobserved
        << " unobserved)";
    EXPECT_LT((system.hessian - hessian).cwiseAbs().maxCoeff(), 1e-6 * h_scale)
        << "trial " << trial << " (kind " << kind << ")";
    for (int k = 0; k < n; ++k) {
      EXPECT_EQ(system.held[k], expect_held[k]) << "trial " << trial << " DOF " << k;
    }
  }
  EXPECT_GT(num_held, 5);
  EXPECT_GT(num_on_bound_free, 5);
}

TEST(MarkerIkOptionsTest, ValidateNamesTheFieldAndTheRule) {
  auto expect_error = [](MarkerIkOptions options, const std::string& field,
                         const std::string& rule) {
    try {
      options.Validate();
      ADD_FAILURE() << field << ": no error";
    } catch (const OptionsError& error) {
      const std::string text = error.what();
      EXPECT_NE(text.find("MarkerIkOptions." + field), std::string::npos) << text;
      EXPECT_NE(text.find(rule), std::string::npos) << text;
    }
  };
  EXPECT_NO_THROW(MarkerIkOptions().Validate());
  MarkerIkOptions o;
  o.max_iterations = 0;
  expect_error(o, "max_iterations", "at least 1");
  o = MarkerIkOptions();
  o.min_markers = 0;
  expect_error(o, "min_markers", "at least 1");
  o = MarkerIkOptions();
  o.step_tolerance = -1;
  expect_error(o, "step_tolerance", "non-negative");
  o = MarkerIkOptions();
  o.cost_tolerance = kNaN;
  expect_error(o, "cost_tolerance", "finite");
  o = MarkerIkOptions();
  o.initial_damping = 0;
  expect_error(o, "initial_damping", "positive");
  o = MarkerIkOptions();
  o.prior_rotation_weight = -1e-6;
  expect_error(o, "prior_rotation_weight", "non-negative");
  o = MarkerIkOptions();
  o.prior_translation_weight = std::numeric_limits<double>::infinity();
  expect_error(o, "prior_translation_weight", "finite");
  o = MarkerIkOptions();
  o.default_rotation_weight = -1;
  expect_error(o, "default_rotation_weight", "non-negative");
  o = MarkerIkOptions();
  o.default_translation_weight = -1;
  expect_error(o, "default_translation_weight", "non-negative");

  // A solve validates too.
  std::mt19937 rng(39);
  const Model model = test::HumanLikeModel(rng, 2);
  MarkerIkWorkspace workspace(model);
  MarkerIkSummary summary;
  Eigen::VectorXd q = model.DefaultPose();
  o = MarkerIkOptions();
  o.max_iterations = -3;
  EXPECT_THROW(SolveMarkerIk(model, o, MarkersAt(model, q), &q, &workspace, &summary),
               OptionsError);
}

}  // namespace
}  // namespace mc
