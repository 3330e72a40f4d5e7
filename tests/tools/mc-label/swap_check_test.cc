// The swap check (pipeline/labeling/swap_check.h): a pair of hand labels
// exchanged on the 20-marker human41 set is found as ambiguous and exchanged
// back in the joint space; right labels stay; unambiguous pairs are not tried.
// Two markers of one rigid link exchanged are found by their residual and
// exchanged back. Also the neighbourhood relabeling's strategies (below).

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "formats/subject/model_file.h"
#include "pipeline/labeling/cluster_check.h"
#include "pipeline/labeling/relabel.h"
#include "pipeline/labeling/swap_check.h"
#include "pipeline/labeling/tracker.h"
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

// The neighbourhood relabeling (pipeline/labeling/relabel.h), one strategy at
// a time, on human41 with its 40 markers at a known pose: point m is marker
// m's (and one ghost far away); a frame is set up as the tracker leaves it
// before relabeling (some markers unlabeled, the pose solved on the others
// from a prior that holds the unlabeled limb at a stale pose).
namespace mc {
namespace {

struct RelabelScene {
  RelabelScene()
      : model(ReadModelFile((test::SourceDir() / "models" / "human41.yaml").string())),
        fit(model, TrackerOptions::DefaultIkOptions()) {
    truth = model.DefaultPose();
    Bend("knee_l", 0.5);
    Bend("elbow_l", 0.6);
    KinematicsData fk(model);
    ForwardKinematics(model, truth, &fk);
    points = fk.marker_in_world;
    points.push_back(Eigen::Vector3d(3, 3, 3));  // a ghost
    frames_unseen.assign(model.num_markers(), 0);
    taken.assign(points.size(), 0);
    fixed.assign(model.num_markers(), 0);
    exchanged.assign(model.num_markers(), 0);
    new_label.assign(model.num_markers(), 0);
    prior = truth;
  }
  void Bend(const std::string& link_name, double angle, Eigen::VectorXd* q = nullptr) {
    const Link& link = model.link(model.FindLink(link_name));
    (q != nullptr ? *q : truth)[link.first_dof] += angle;
  }
  int Marker(const char* name) const { return model.FindMarker(name); }
  // Every marker on its own point except `unlabeled`; the pose solved from
  // (and towards) `held`; taken and fixed as the tracker marks them.
  void Frame(const std::vector<const char*>& unlabeled, const Eigen::VectorXd& held) {
    std::vector<int>& labels = fit.labels();
    for (int m = 0; m < model.num_markers(); ++m) labels[m] = m;
    for (const char* name : unlabeled) labels[Marker(name)] = -1;
    Resolve(held);
  }
  void Resolve(const Eigen::VectorXd& held) {
    prior = held;
    fit.q() = held;
    fit.SetTargets(points.data());
    fit.Solve(prior);
    std::fill(taken.begin(), taken.end(), 0);
    for (int m = 0; m < model.num_markers(); ++m) {
      const int p = fit.labels()[m];
      if (p >= 0) taken[p] = 1;
      fixed[m] = p >= 0 ? 1 : 0;
    }
  }
  RelabelFrame View() const {
    RelabelFrame frame;
    frame.points = points.data();
    frame.num_points = static_cast<int>(points.size());
    frame.limit_m = 0.008;
    frame.frames_unseen = frames_unseen.data();
    frame.taken = taken.data();
    frame.fixed = fixed.data();
    frame.prior = &prior;
    return frame;
  }
  // Markers whose label is not their own point.
  int Wrong() const {
    int wrong = 0;
    for (int m = 0; m < model.num_markers(); ++m) wrong += fit.labels()[m] != m;
    return wrong;
  }
  double Turn(const char* link_name) const {
    const Link& link = model.link(model.FindLink(link_name));
    return (fit.q().segment(link.first_dof, link.num_dof) -
            truth.segment(link.first_dof, link.num_dof))
        .cwiseAbs()
        .maxCoeff();
  }

  Model model;
  FrameFit fit;
  Eigen::VectorXd truth, prior;
  std::vector<Eigen::Vector3d> points;
  std::vector<int> frames_unseen;
  std::vector<uint8_t> taken, fixed, exchanged, new_label;
  RelabelOptions options;
};

const std::vector<const char*> kLeftShankAndFoot = {"LSHN", "LANK", "LHEE", "LTOE", "LMT5"};

TEST(LabelRelabel, NoSeedLeavesTheFrameAsItIs) {
  RelabelScene s;
  s.Frame({}, s.truth);
  const Eigen::VectorXd q = s.fit.q();
  Relabeler relabeler(s.model, s.options, static_cast<int>(s.points.size()));
  EXPECT_FALSE(relabeler.Run(s.View(), &s.fit, s.exchanged.data(), s.new_label.data()));
  EXPECT_EQ(s.Wrong(), 0);
  EXPECT_EQ(s.fit.q(), q);
}

TEST(LabelRelabel, IcpLabelsALimbHeldAtAStalePose) {
  RelabelScene s;
  Eigen::VectorXd held = s.truth;
  s.Bend("knee_l", -0.4, &held);  // the ankle ~17 cm off its point
  s.Frame(kLeftShankAndFoot, held);
  ASSERT_EQ(s.Wrong(), 5);
  Relabeler relabeler(s.model, s.options, static_cast<int>(s.points.size()));
  ASSERT_TRUE(relabeler.Begin(s.View(), &s.fit));
  EXPECT_FALSE(relabeler.reach_only());
  for (const char* name : kLeftShankAndFoot) EXPECT_TRUE(relabeler.region()[s.Marker(name)]);
  EXPECT_FALSE(relabeler.region()[s.Marker("RHEE")]);
  EXPECT_TRUE(relabeler.Icp());
  relabeler.Finish(true, s.exchanged.data(), s.new_label.data());
  EXPECT_EQ(s.Wrong(), 0);
  EXPECT_LT(s.Turn("knee_l"), 0.01);
  for (const char* name : kLeftShankAndFoot) EXPECT_TRUE(s.new_label[s.Marker(name)]) << name;
  EXPECT_FALSE(s.exchanged[s.Marker("LHEE")]);
}

TEST(LabelRelabel, LinkPairExchangesUndoASwapThatKeepsASeedOut) {
  RelabelScene s;
  // The heel and toe labels exchanged turn the foot; its third marker's
  // point is then off its prediction and stays unlabeled.
  s.Frame({"LMT5"}, s.truth);
  std::swap(s.fit.labels()[s.Marker("LHEE")], s.fit.labels()[s.Marker("LTOE")]);
  s.Resolve(s.truth);
  Relabeler relabeler(s.model, s.options, static_cast<int>(s.points.size()));
  ASSERT_TRUE(relabeler.Begin(s.View(), &s.fit));
  EXPECT_TRUE(relabeler.LinkPairExchanges());
  relabeler.Finish(true, s.exchanged.data(), s.new_label.data());
  EXPECT_EQ(s.Wrong(), 0);
  EXPECT_TRUE(s.exchanged[s.Marker("LHEE")] && s.exchanged[s.Marker("LTOE")]);
  EXPECT_TRUE(s.new_label[s.Marker("LMT5")]);
}

TEST(LabelRelabel, HandOversGiveAHiddenChainsPointToItsMarker) {
  RelabelScene s;
  Eigen::VectorXd held = s.truth;
  s.Bend("knee_l", -0.3, &held);
  s.Frame(kLeftShankAndFoot, held);
  Relabeler relabeler(s.model, s.options, static_cast<int>(s.points.size()));
  ASSERT_TRUE(relabeler.Begin(s.View(), &s.fit));
  // An ICP that put the ankle marker on the heel's point and left the heel
  // out.
  std::vector<int> icp(s.model.num_markers());
  for (int m = 0; m < s.model.num_markers(); ++m) icp[m] = m;
  icp[s.Marker("LANK")] = s.Marker("LHEE");
  icp[s.Marker("LHEE")] = -1;
  EXPECT_TRUE(relabeler.HandOvers(icp));
  relabeler.Finish(true, s.exchanged.data(), s.new_label.data());
  EXPECT_EQ(s.Wrong(), 0);
  EXPECT_LT(s.Turn("knee_l"), 0.01);
}

TEST(LabelRelabel, ReachTriesFindAFastLimbFarFromItsHeldPose) {
  RelabelScene s;
  // The forearm swung on while it was held: its markers unseen for a frame,
  // the elbow 1.5 rad from its held value (the wrist ~35 cm off).
  Eigen::VectorXd held = s.truth;
  s.Bend("elbow_l", -1.5, &held);
  const std::vector<const char*> forearm = {"LFRM", "LWRA", "LWRB", "LFIN"};
  s.Frame(forearm, held);
  for (const char* name : forearm) s.frames_unseen[s.Marker(name)] = 1;
  Relabeler relabeler(s.model, s.options, static_cast<int>(s.points.size()));
  ASSERT_TRUE(relabeler.Begin(s.View(), &s.fit));
  EXPECT_TRUE(relabeler.ReachTries());
  relabeler.Finish(true, s.exchanged.data(), s.new_label.data());
  EXPECT_EQ(s.Wrong(), 0);
  EXPECT_LT(s.Turn("elbow_l"), 0.02);
}

TEST(LabelRelabel, FromRestRestartsTheRegionAtTheModelsRestPose) {
  RelabelScene s;
  // The true leg at rest; held far from it (the strategy alone: the ICP
  // from the held pose finds this leg too).
  s.truth = s.model.DefaultPose();
  KinematicsData fk(s.model);
  ForwardKinematics(s.model, s.truth, &fk);
  std::copy(fk.marker_in_world.begin(), fk.marker_in_world.end(), s.points.begin());
  Eigen::VectorXd held = s.truth;
  s.Bend("knee_l", 1.3, &held);
  s.Bend("ankle_l", 0.6, &held);
  s.Frame(kLeftShankAndFoot, held);
  for (const char* name : kLeftShankAndFoot) s.frames_unseen[s.Marker(name)] = 10;
  Relabeler relabeler(s.model, s.options, static_cast<int>(s.points.size()));
  ASSERT_TRUE(relabeler.Begin(s.View(), &s.fit));
  EXPECT_TRUE(relabeler.FromRest());
  relabeler.Finish(true, s.exchanged.data(), s.new_label.data());
  EXPECT_EQ(s.Wrong(), 0);
  EXPECT_LT(s.Turn("knee_l"), 0.01);
}

TEST(LabelRelabel, KeepBestKeepsMoreLabelsWithinTheLimitOnly) {
  RelabelScene s;
  s.Frame({"LMT5", "RMT5"}, s.truth);
  Relabeler relabeler(s.model, s.options, static_cast<int>(s.points.size()));
  ASSERT_TRUE(relabeler.Begin(s.View(), &s.fit));
  EXPECT_FALSE(relabeler.KeepBest());  // as many as before
  // One more, on a ghost: over the limit.
  s.fit.labels()[s.Marker("LMT5")] = static_cast<int>(s.points.size()) - 1;
  s.fit.SetTargets(s.points.data());
  s.fit.Solve(s.prior);
  EXPECT_FALSE(relabeler.KeepBest());
  // One more, right.
  s.fit.labels()[s.Marker("LMT5")] = s.Marker("LMT5");
  s.fit.SetTargets(s.points.data());
  s.fit.Solve(s.prior);
  EXPECT_TRUE(relabeler.KeepBest());
  EXPECT_FALSE(relabeler.KeepBest());  // no more than the best now
  // Not kept: the frame as it was.
  relabeler.Finish(false, s.exchanged.data(), s.new_label.data());
  EXPECT_EQ(s.fit.labels()[s.Marker("LMT5")], -1);
}

TEST(LabelRelabel, RunRelabelsAndMarksTheNewLabels) {
  RelabelScene s;
  Eigen::VectorXd held = s.truth;
  s.Bend("knee_l", -0.4, &held);
  s.Frame(kLeftShankAndFoot, held);
  Relabeler relabeler(s.model, s.options, static_cast<int>(s.points.size()));
  EXPECT_TRUE(relabeler.Run(s.View(), &s.fit, s.exchanged.data(), s.new_label.data()));
  EXPECT_EQ(s.Wrong(), 0);
  for (const char* name : kLeftShankAndFoot) EXPECT_TRUE(s.new_label[s.Marker(name)]) << name;
}

}  // namespace
}  // namespace mc

// The turned-cluster check (pipeline/labeling/cluster_check.h) on human41 with
// its 40 markers: the head's four markers turned by 180 degrees about its
// vertical axis (a labeling that fits the rectangle of the head markers) is
// found by the head's turn from the chest, and its right labels proposed; a
// pose in range is not touched; the tracker relabels a head it was started
// turned (the neck's limits lifted, as a calibrated BVH skeleton has none).
namespace mc {
namespace {

struct TurnedHead {
  explicit TurnedHead(bool lift_limits = true)
      : model(ReadModelFile((test::SourceDir() / "models" / "human41.yaml").string())) {
    ReadMarkerSetFile((test::SourceDir() / "models" / "human41.markers40.yaml").string(), &model);
    for (int d = 0; d < model.num_dof() && lift_limits; ++d) {  // a skeleton without limits
      model.mutable_dof(d).lower = -std::numeric_limits<double>::infinity();
      model.mutable_dof(d).upper = std::numeric_limits<double>::infinity();
    }
    // The head's markers a rectangle centred on the neck's axis (the head's
    // origin is 25 mm in front of it): turned by half a turn they fit as
    // well as right, the case the residual cannot tell apart.
    const std::pair<const char*, Eigen::Vector3d> rectangle[] = {{"LFHD", {0.075, 0.06, 0.09}},
                                                                 {"RFHD", {0.075, -0.06, 0.09}},
                                                                 {"LBHD", {-0.125, 0.06, 0.09}},
                                                                 {"RBHD", {-0.125, -0.06, 0.09}}};
    for (const auto& [name, offset] : rectangle) {
      model.mutable_marker(model.FindMarker(name)).marker_in_link = offset;
    }
    pose = model.DefaultPose();
    KinematicsData fk(model);
    ForwardKinematics(model, pose, &fk);
    points = fk.marker_in_world;  // point m is marker m's
    const Link& neck = model.link(model.FindLink("neck"));
    turned = pose;
    // The neck's ball joint turned half a turn about the body's vertical.
    const Eigen::Matrix3d world_from_joint = fk.world_from_link_rotation[model.FindLink("neck")];
    turned.segment<3>(neck.first_dof) = world_from_joint.transpose() * Eigen::Vector3d(0, 0, M_PI);
    ForwardKinematics(model, turned, &fk);
    labels.resize(model.num_markers());
    for (int m = 0; m < model.num_markers(); ++m) labels[m] = m;
    // The turned labels: each head marker on the point nearest its turned
    // position.
    for (const char* name : {"LFHD", "RFHD", "LBHD", "RBHD"}) {
      const int m = model.FindMarker(name);
      head.push_back(m);
      double best = 1e9;
      for (const char* other : {"LFHD", "RFHD", "LBHD", "RBHD"}) {
        const int k = model.FindMarker(other);
        const double d = (fk.marker_in_world[m] - points[k]).norm();
        if (d < best) best = d, labels[m] = k;
      }
    }
  }
  int HeadCluster(const ClusterChecker& checker) const {
    for (int i = 0; i < checker.num_clusters(); ++i) {
      if (checker.cluster(i).link == model.FindLink("head")) return i;
    }
    return -1;
  }
  Model model;
  Eigen::VectorXd pose, turned;
  std::vector<Eigen::Vector3d> points;
  std::vector<int> labels, head;
};

TEST(LabelClusterCheck, ClustersAreRigidLinksWithTheirParentsMarkersNearTheJoint) {
  TurnedHead h;
  ClusterChecker checker(h.model, ClusterCheckOptions());
  const int head = h.HeadCluster(checker);
  ASSERT_GE(head, 0);
  EXPECT_EQ(checker.cluster(head).num_on_link, 4);
  EXPECT_EQ(checker.cluster(head).reference, h.model.FindLink("chest"));
  bool foot = false;
  for (int i = 0; i < checker.num_clusters(); ++i) {
    const ClusterChecker::Cluster& c = checker.cluster(i);
    if (c.link != h.model.FindLink("ankle_r")) continue;
    foot = true;
    EXPECT_EQ(c.num_on_link, 3);  // RHEE, RTOE, RMT5
    EXPECT_NE(std::find(c.markers.begin(), c.markers.end(), h.model.FindMarker("RANK")),
              c.markers.end());
  }
  EXPECT_TRUE(foot);
}

TEST(LabelClusterCheck, FindsATurnedHeadAndProposesItsRightLabels) {
  TurnedHead h;
  int moved = 0;
  for (int m : h.head) moved += h.labels[m] != m;
  ASSERT_EQ(moved, 4);  // the half turn exchanges front and back, left and right
  ClusterChecker checker(h.model, ClusterCheckOptions());
  const int head = h.HeadCluster(checker);
  KinematicsData fk(h.model);
  ForwardKinematics(h.model, h.turned, &fk);
  EXPECT_GT(checker.Turn(head, fk), 3.0);
  ASSERT_EQ(checker.Find(fk, h.turned, h.labels.data()), 1);
  EXPECT_EQ(checker.turned()[0], head);
  ASSERT_TRUE(checker.Propose(head, fk, h.points.data(), false, h.labels.data()));
  for (int m = 0; m < h.model.num_markers(); ++m) EXPECT_EQ(h.labels[m], m);
  // With fewer than three head markers labeled nothing is tried.
  std::vector<int> sparse = h.labels;
  sparse[h.head[0]] = sparse[h.head[1]] = -1;
  EXPECT_EQ(checker.Find(fk, h.turned, sparse.data()), 0);
}

// With the neck's limits the IK holds a turned head on a limit, short of
// any turn threshold: found by the limit, and its right labels proposed
// because they fit clearly better; right labels there are not changed.
TEST(LabelClusterCheck, AHeadHeldOnALimitIsTriedByTheFit) {
  TurnedHead h(/*lift_limits=*/false);
  ClusterChecker checker(h.model, ClusterCheckOptions());
  const int head = h.HeadCluster(checker);
  const Link& neck = h.model.link(h.model.FindLink("neck"));
  Eigen::VectorXd q = h.pose;
  q[neck.first_dof + 2] = h.model.dof(neck.first_dof + 2).upper;
  ASSERT_TRUE(std::isfinite(q[neck.first_dof + 2]));
  KinematicsData fk(h.model);
  ForwardKinematics(h.model, q, &fk);
  EXPECT_LT(checker.Turn(head, fk), ClusterCheckOptions().max_turn_rad);
  ASSERT_EQ(checker.Find(fk, q, h.labels.data()), 1);
  EXPECT_TRUE(checker.at_limit()[0]);
  std::vector<int> right(h.model.num_markers());
  for (int m = 0; m < h.model.num_markers(); ++m) right[m] = m;
  ASSERT_TRUE(checker.Propose(head, fk, h.points.data(), true, h.labels.data()));
  EXPECT_EQ(h.labels, right);
  EXPECT_FALSE(checker.Propose(head, fk, h.points.data(), true, right.data()));
}

TEST(LabelClusterCheck, RightLabelsInRangeAreNotTried) {
  TurnedHead h;
  for (int m = 0; m < h.model.num_markers(); ++m) h.labels[m] = m;
  ClusterChecker checker(h.model, ClusterCheckOptions());
  KinematicsData fk(h.model);
  Eigen::VectorXd q = h.pose;
  const Link& neck = h.model.link(h.model.FindLink("neck"));
  q[neck.first_dof + 2] += 1.2;  // the head turned 69 degrees: a pose
  ForwardKinematics(h.model, q, &fk);
  EXPECT_EQ(checker.Find(fk, q, h.labels.data()), 0);
  // And the check off finds nothing.
  ClusterCheckOptions off;
  off.max_turn_rad = 0;
  ClusterChecker none(h.model, off);
  ForwardKinematics(h.model, h.turned, &fk);
  EXPECT_EQ(none.Find(fk, h.turned, h.labels.data()), 0);
}

TEST(LabelClusterCheck, TrackerRelabelsAHeadStartedTurned) {
  for (const bool check : {true, false}) {
    SCOPED_TRACE(check ? "check on" : "check off");
    TurnedHead h;
    TrackerOptions options;
    if (!check) options.cluster.max_turn_rad = 0;
    Tracker tracker(h.model, options, static_cast<int>(h.points.size()));
    tracker.Start(h.turned);
    const int M = h.model.num_markers();
    std::vector<int32_t> point(M);
    std::vector<uint8_t> flags(M);
    std::vector<float> confidence(M);
    std::vector<double> q(h.model.num_dof());
    FrameLabelsView view{point.data(), flags.data(), confidence.data(), q.data()};
    int fixed = 0, right = 0, link = -1;
    for (int frame = 0; frame < 3; ++frame) {
      const TrackStep step = tracker.Step(h.points.data(), static_cast<int>(h.points.size()), view);
      fixed += step.num_clusters_fixed;
      if (step.cluster_fixed_link >= 0) link = step.cluster_fixed_link;
    }
    EXPECT_EQ(link, check ? h.model.FindLink("head") : -1);
    for (int m : h.head) right += point[m] == m;
    if (check) {
      EXPECT_EQ(fixed, 1);
      EXPECT_EQ(right, 4);
    } else {
      EXPECT_EQ(fixed, 0);
      EXPECT_LT(right, 4);  // the turned head fits: it stays
    }
  }
}

}  // namespace
}  // namespace mc
