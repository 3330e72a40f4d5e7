// The swap check (pipeline/labeling/swap_check.h): a pair of hand labels
// exchanged on the 20-marker human41 set is found as ambiguous and exchanged
// back in the joint space; right labels stay; unambiguous pairs are not tried.
// Two markers of one rigid link exchanged are found by their residual and
// exchanged back.

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "formats/subject/model_file.h"
#include "pipeline/labeling/swap_check.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct HandPair {
  HandPair() : model(ReadModelFile((test::SourceDir() / "models" / "human41.yaml").string())) {
    ReadMarkerSetFile((test::SourceDir() / "models" / "human41.markers20.yaml").string(), &model);
    pose = model.DefaultPose();
    KinematicsData fk(model);
    ForwardKinematics(model, pose, &fk);
    points = fk.marker_in_world;  // point m is marker m's
    wrist = model.FindMarker("LWRB");
    finger = model.FindMarker("LFIN");
    labels.resize(model.num_markers());
    for (int m = 0; m < model.num_markers(); ++m) labels[m] = m;
    gates.assign(model.num_markers(), 0.15);
  }
  // IK on the labels from the prior pose; returns its cost.
  double Solve(const MarkerIkOptions& ik, Eigen::VectorXd* q, MarkerPositions* targets) {
    targets->resize(model.num_markers(), 3);
    for (int m = 0; m < model.num_markers(); ++m) {
      if (labels[m] >= 0) {
        targets->row(m) = points[labels[m]].transpose();
      } else {
        targets->row(m).setConstant(kNaN);
      }
    }
    MarkerIkWorkspace workspace(model);
    MarkerIkSummary summary;
    *q = pose;
    SolveMarkerIk(model, ik, *targets, pose, q, &workspace, &summary);
    return summary.final_cost;
  }
  Model model;
  Eigen::VectorXd pose;
  std::vector<Eigen::Vector3d> points;
  std::vector<int> labels;
  std::vector<double> gates;
  int wrist = -1, finger = -1;
};

TEST(LabelSwapCheck, ExchangesASwappedHandPairBack) {
  HandPair h;
  ASSERT_GE(h.wrist, 0);
  ASSERT_GE(h.finger, 0);
  std::swap(h.labels[h.wrist], h.labels[h.finger]);
  MarkerIkOptions ik;
  ik.max_iterations = 20;
  Eigen::VectorXd q;
  MarkerPositions targets;
  const double cost = h.Solve(ik, &q, &targets);
  EXPECT_GT(cost, 0);
  SwapChecker checker(h.model);
  // Predicted at the true markers: the wrist and finger points lie within
  // each other's gates (the pair is ambiguous), far ones do not.
  ASSERT_GE(checker.FindPairs(h.points.data(), h.gates.data(), h.labels.data(), h.points.data(),
                              std::numeric_limits<double>::infinity()),
            1);
  bool found = false;
  for (int i = 0; i < checker.num_pairs(); ++i) {
    const auto [a, b] = checker.pair(i);
    found = found || (a == std::min(h.wrist, h.finger) && b == std::max(h.wrist, h.finger));
    EXPECT_LT((h.points[a] - h.points[b]).norm(), 0.15 * std::sqrt(2.0));
  }
  ASSERT_TRUE(found);
  SwapCheckOptions options;
  options.max_pairs = SwapChecker::kMaxPairs;
  MarkerIkWorkspace workspace(h.model);
  std::vector<uint8_t> exchanged(h.model.num_markers(), 0);
  const int kept = checker.Resolve(h.model, ik, options, h.points.data(), h.pose, cost,
                                   h.labels.data(), &targets, &q, &workspace, exchanged.data());
  EXPECT_GE(kept, 1);
  EXPECT_EQ(h.labels[h.wrist], h.wrist);
  EXPECT_EQ(h.labels[h.finger], h.finger);
  EXPECT_TRUE(exchanged[h.wrist] && exchanged[h.finger]);
  for (int m = 0; m < h.model.num_markers(); ++m) EXPECT_EQ(h.labels[m], m);
  // The pose returned fits the right labels.
  EXPECT_LT((q - h.pose).cwiseAbs().maxCoeff(), 0.05);
}

TEST(LabelSwapCheck, KeepsRightLabels) {
  HandPair h;
  MarkerIkOptions ik;
  Eigen::VectorXd q;
  MarkerPositions targets;
  const double cost = h.Solve(ik, &q, &targets);
  SwapChecker checker(h.model);
  checker.FindPairs(h.points.data(), h.gates.data(), h.labels.data(), h.points.data(),
                    std::numeric_limits<double>::infinity());
  SwapCheckOptions options;
  options.max_pairs = SwapChecker::kMaxPairs;
  MarkerIkWorkspace workspace(h.model);
  std::vector<uint8_t> exchanged(h.model.num_markers(), 0);
  EXPECT_EQ(checker.Resolve(h.model, ik, options, h.points.data(), h.pose, cost, h.labels.data(),
                            &targets, &q, &workspace, exchanged.data()),
            0);
  for (int m = 0; m < h.model.num_markers(); ++m) EXPECT_EQ(h.labels[m], m);
}

TEST(LabelSwapCheck, SmallGatesFindNoPairs) {
  HandPair h;
  h.gates.assign(h.model.num_markers(), 0.01);
  SwapChecker checker(h.model);
  EXPECT_EQ(checker.FindPairs(h.points.data(), h.gates.data(), h.labels.data(), h.points.data(),
                              std::numeric_limits<double>::infinity()),
            0);
}

// Two markers of one rigid link exchanged (the left foot's toe and fifth
// metatarsal, human41 with 40 markers): no gate makes them ambiguous here
// (gates of 1 cm), but the foot cannot fit them and their residuals show it;
// the check exchanges them back. Right labels leave the residuals small and
// no pair is tried.
struct FootPair {
  FootPair() : model(ReadModelFile((test::SourceDir() / "models" / "human41.yaml").string())) {
    ReadMarkerSetFile((test::SourceDir() / "models" / "human41.markers40.yaml").string(), &model);
    pose = model.DefaultPose();
    KinematicsData fk(model);
    ForwardKinematics(model, pose, &fk);
    points = fk.marker_in_world;
    toe = model.FindMarker("LTOE");
    metatarsal = model.FindMarker("LMT5");
    labels.resize(model.num_markers());
    for (int m = 0; m < model.num_markers(); ++m) labels[m] = m;
    gates.assign(model.num_markers(), 0.01);
  }
  // IK from the true pose on the labels; fills the residuals, returns the cost.
  double Solve(const MarkerIkOptions& ik, Eigen::VectorXd* q, MarkerPositions* targets) {
    targets->resize(model.num_markers(), 3);
    for (int m = 0; m < model.num_markers(); ++m) targets->row(m) = points[labels[m]].transpose();
    MarkerIkWorkspace workspace(model);
    MarkerIkSummary summary;
    *q = pose;
    SolveMarkerIk(model, ik, *targets, pose, q, &workspace, &summary);
    KinematicsData fk(model);
    ForwardKinematics(model, *q, &fk);
    residual.resize(model.num_markers());
    for (int m = 0; m < model.num_markers(); ++m)
      residual[m] = (fk.marker_in_world[m] - points[labels[m]]).norm();
    return summary.final_cost;
  }
  Model model;
  Eigen::VectorXd pose;
  std::vector<Eigen::Vector3d> points;
  std::vector<int> labels;
  std::vector<double> gates, residual;
  int toe = -1, metatarsal = -1;
};

constexpr double kLinkResidualM = 0.004;

TEST(LabelSwapCheck, ExchangesTwoMarkersOfOneLinkBack) {
  FootPair f;
  ASSERT_GE(f.toe, 0);
  ASSERT_GE(f.metatarsal, 0);
  ASSERT_EQ(f.model.marker(f.toe).link, f.model.marker(f.metatarsal).link);
  std::swap(f.labels[f.toe], f.labels[f.metatarsal]);
  MarkerIkOptions ik;
  ik.max_iterations = 20;
  Eigen::VectorXd q;
  MarkerPositions targets;
  const double cost = f.Solve(ik, &q, &targets);
  EXPECT_GT(std::max(f.residual[f.toe], f.residual[f.metatarsal]), kLinkResidualM);
  SwapChecker checker(f.model);
  // Without the residuals only pairs across links count: none here.
  EXPECT_EQ(checker.FindPairs(f.points.data(), f.gates.data(), f.labels.data(), f.points.data(),
                              std::numeric_limits<double>::infinity()),
            0);
  ASSERT_GE(
      checker.FindPairs(f.points.data(), f.gates.data(), f.labels.data(), f.points.data(),
                        std::numeric_limits<double>::infinity(), f.residual.data(), kLinkResidualM),
      1);
  for (int i = 0; i < checker.num_pairs(); ++i) {
    const auto [a, b] = checker.pair(i);
    EXPECT_EQ(f.model.marker(a).link, f.model.marker(f.toe).link);
    EXPECT_EQ(f.model.marker(b).link, f.model.marker(f.toe).link);
  }
  SwapCheckOptions options;
  options.max_pairs = SwapChecker::kMaxPairs;
  MarkerIkWorkspace workspace(f.model);
  std::vector<uint8_t> exchanged(f.model.num_markers(), 0);
  EXPECT_EQ(checker.Resolve(f.model, ik, options, f.points.data(), f.pose, cost, f.labels.data(),
                            &targets, &q, &workspace, exchanged.data()),
            1);
  for (int m = 0; m < f.model.num_markers(); ++m) EXPECT_EQ(f.labels[m], m);
  EXPECT_TRUE(exchanged[f.toe] && exchanged[f.metatarsal]);
  EXPECT_LT((q - f.pose).cwiseAbs().maxCoeff(), 0.05);
}

TEST(LabelSwapCheck, RightLabelsOfOneLinkAreNotTried) {
  FootPair f;
  MarkerIkOptions ik;
  Eigen::VectorXd q;
  MarkerPositions targets;
  f.Solve(ik, &q, &targets);
  SwapChecker checker(f.model);
  EXPECT_EQ(
      checker.FindPairs(f.points.data(), f.gates.data(), f.labels.data(), f.points.data(),
                        std::numeric_limits<double>::infinity(), f.residual.data(), kLinkResidualM),
      0);
}

}  // namespace
}  // namespace mc
