// The labeling solvers against brute force, the gate, and the predictor's
// extrapolation weights; the point hash and the swap check's pair search
// (with and without the hash) against brute force.

#include "pipeline/labeling/assignment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "formats/subject/model_file.h"
#include "pipeline/labeling/point_hash.h"
#include "pipeline/labeling/predictor.h"
#include "pipeline/labeling/swap_check.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

// The optimum of the normalised cost by enumeration (markers <= 5).
double BruteForce(const AssignmentInput& in) {
  const int M = in.num_markers, N = in.num_points;
  double best = 1e300;
  std::vector<int> choice(M, -1);
  std::vector<char> used(N, 0);
  std::function<void(int, double)> go = [&](int m, double cost) {
    if (cost >= best) return;
    if (m == M) {
      best = cost;
      return;
    }
    go(m + 1, cost + 1.0);  // unlabeled
    for (int p = 0; p < N; ++p) {
      if (used[p]) continue;
      const double d2 = (in.points[p] - in.predicted[m]).squaredNorm();
      const double g2 = in.gate_m[m] * in.gate_m[m];
      if (d2 >= g2) continue;
      used[p] = 1;
      go(m + 1, cost + d2 / g2);
      used[p] = 0;
    }
  };
  go(0, 0.0);
  return best;
}

TEST(LabelAssignment, ExactMatchesBruteForceAndLocalIsNoBetter) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 0.15);
  LabelAssigner assigner;
  int local_optimal = 0;
  constexpr int kTrials = 300;
  for (int trial = 0; trial < kTrials; ++trial) {
    const int M = 2 + trial % 4, N = 1 + trial % 6;
    std::vector<Eigen::Vector3d> predicted(M), points(N);
    std::vector<double> gate(M, 0.05 + 0.05 * (trial % 3));
    for (auto& x : predicted) x = Eigen::Vector3d(u(rng), u(rng), u(rng));
    for (auto& x : points) x = Eigen::Vector3d(u(rng), u(rng), u(rng));
    AssignmentInput in;
    in.predicted = predicted.data();
    in.gate_m = gate.data();
    in.num_markers = M;
    in.points = points.data();
    in.num_points = N;
    std::vector<int> exact(M), local(M);
    const AssignmentResult e = assigner.Assign(AssignmentMethod::kExact, in, exact.data());
    const AssignmentResult l = assigner.Assign(AssignmentMethod::kLocalExchange, in, local.data());
    const double optimum = BruteForce(in);
    EXPECT_NEAR(e.cost, optimum, 1e-9) << "trial " << trial;
    EXPECT_GE(l.cost, optimum - 1e-9);
    local_optimal += std::abs(l.cost - optimum) < 1e-9;
    // One point per marker, never beyond the gate.
    for (const std::vector<int>* labels : {&exact, &local}) {
      std::vector<int> seen;
      for (int m = 0; m < M; ++m) {
        const int p = (*labels)[m];
        if (p < 0) continue;
        EXPECT_LT((points[p] - predicted[m]).norm(), gate[m]);
        seen.push_back(p);
      }
      std::sort(seen.begin(), seen.end());
      EXPECT_EQ(std::adjacent_find(seen.begin(), seen.end()), seen.end());
    }
  }
  // Local exchanges reach the optimum in most small problems.
  EXPECT_GT(local_optimal, kTrials * 8 / 10);
}

// Dense clusters (the case the exact solver exists for): every marker's gate
// holds most of the points, so one component spans the whole problem and
// its search has to reroute labels along long paths.
TEST(LabelAssignment, ExactMatchesBruteForceOnDenseClusters) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0, 0.008);
  std::uniform_real_distribution<double> spread(-0.02, 0.02);
  LabelAssigner assigner;
  const int trials = test::kSanitized ? 40 : 200;
  int max_component_rerouted = 0;
  for (int trial = 0; trial < trials; ++trial) {
    const int M = 4 + trial % 4, ghosts = trial % 3;
    std::vector<Eigen::Vector3d> predicted(M), points;
    std::vector<double> gate(M);
    for (int m = 0; m < M; ++m) {
      predicted[m] = Eigen::Vector3d(spread(rng), spread(rng), spread(rng));
      gate[m] = 0.03 + 0.005 * (m % 3);
      // A few markers unseen, the rest measured near their prediction.
      if ((trial + m) % 5 != 0) {
        points.push_back(predicted[m] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
      }
    }
    for (int g = 0; g < ghosts; ++g) points.emplace_back(spread(rng), spread(rng), spread(rng));
    std::shuffle(points.begin(), points.end(), rng);
    AssignmentInput in;
    in.predicted = predicted.data();
    in.gate_m = gate.data();
    in.num_markers = M;
    in.points = points.data();
    in.num_points = static_cast<int>(points.size());
    std::vector<int> exact(M);
    const AssignmentResult e = assigner.Assign(AssignmentMethod::kExact, in, exact.data());
    EXPECT_NEAR(e.cost, BruteForce(in), 1e-9) << "trial " << trial;
    max_component_rerouted = std::max(max_component_rerouted, e.num_exchanged);
    std::vector<int> seen;
    for (int m = 0; m < M; ++m) {
      if (exact[m] < 0) continue;
      EXPECT_LT((points[exact[m]] - predicted[m]).norm(), gate[m]);
      seen.push_back(exact[m]);
    }
    std::sort(seen.begin(), seen.end());
    EXPECT_EQ(std::adjacent_find(seen.begin(), seen.end()), seen.end());
  }
  // The optimum often gives markers other than their nearest point.
  EXPECT_GE(max_component_rerouted, 2);
}

TEST(LabelPointHash, VisitsEveryPointWithinTheRadiusOnce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::vector<Eigen::Vector3d> points(300);
  for (auto& x : points) x = Eigen::Vector3d(u(rng), u(rng), u(rng));
  points[7] = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  std::vector<uint8_t> skip(points.size(), 0);
  skip[11] = skip[12] = 1;
  PointHash hash;
  hash.Build(points.data(), static_cast<int>(points.size()), 0.08, skip.data());
  // Small radii go through the cells, 0.9 m through the scan of every point.
  for (double radius : {0.03, 0.05, 0.12, 0.9}) {
    for (int q = 0; q < 50; ++q) {
      const Eigen::Vector3d centre(u(rng), u(rng), u(rng));
      std::vector<int> got, want;
      hash.ForEachNear(centre, radius, [&](int p, const Eigen::Vector3d& x, bool in) {
        if (in) {
          EXPECT_EQ(x, points[p]);
        }
        if (in && (x - centre).norm() < radius) got.push_back(p);
      });
      for (int p = 0; p < static_cast<int>(points.size()); ++p) {
        if (!skip[p] && p != 7 && (points[p] - centre).norm() < radius) want.push_back(p);
      }
      std::sort(got.begin(), got.end());
      EXPECT_EQ(got, want) << "radius " << radius;
    }
  }
}

// The pair rule of SwapChecker::FindPairs (swap_check.h), pair by pair.
std::vector<std::pair<int, int>> PairsByBruteForce(const Model& model,
                                                   const std::vector<Eigen::Vector3d>& predicted,
                                                   const std::vector<double>& gate,
                                                   const std::vector<int>& labels,
                                                   const std::vector<Eigen::Vector3d>& points,
                                                   double max_extra, const double* residual,
                                                   double residual_limit) {
  std::vector<std::pair<int, int>> pairs;
  const int M = model.num_markers();
  for (int a = 0; a < M; ++a) {
    for (int b = a + 1; b < M; ++b) {
      const int pa = labels[a], pb = labels[b];
      if (pa < 0 || pb < 0) continue;
      const double ga2 = gate[a] * gate[a], gb2 = gate[b] * gate[b];
      const bool poor = residual != nullptr &&
                        std::max(residual[a], residual[b]) > residual_limit &&
                        (points[pa] - points[pb]).norm() < 0.12;
      const bool same_link = model.marker(a).link == model.marker(b).link;
      const double cross_a = (points[pb] - predicted[a]).squaredNorm() / ga2;
      const double cross_b = (points[pa] - predicted[b]).squaredNorm() / gb2;
      const double extra = cross_a + cross_b - (points[pa] - predicted[a]).squaredNorm() / ga2 -
                           (points[pb] - predicted[b]).squaredNorm() / gb2;
      bool pair;
      if (!poor) {
        pair = !same_link && cross_a < 1 && cross_b < 1 && extra <= max_extra;
      } else {
        pair = same_link || cross_a < 1 || cross_b < 1;
      }
      if (pair) pairs.emplace_back(a, b);
    }
  }
  return pairs;
}

// 40 markers are scanned pair by pair, 120 (each with two copies on its
// link) go through the hash of the labeled points: both must find exactly
// the rule's pairs.
TEST(LabelSwapCheck, PairSearchMatchesBruteForceWithAndWithoutTheHash) {
  for (int copies : {0, 2}) {
    Model model = ReadModelFile((test::SourceDir() / "models" / "human41.yaml").string());
    ReadMarkerSetFile((test::SourceDir() / "models" / "human41.markers40.yaml").string(), &model);
    std::mt19937 rng(17 + copies);
    std::normal_distribution<double> n(0, 1);
    const std::vector<Marker> base = model.markers();
    for (int c = 0; c < copies; ++c) {
      for (Marker m : base) {
        m.name += "_copy" + std::to_string(c);
        model.AddMarker(m);
      }
    }
    // Markers anywhere in a 40 cm cube (the links only tell which pairs
    // share one), points near them: many pairs within each other's gates.
    const int M = model.num_markers();
    std::uniform_real_distribution<double> u(0, 0.4);
    std::vector<Eigen::Vector3d> predicted(M), points(M);
    std::vector<double> gate(M), residual(M);
    std::vector<int> labels(M);
    for (int m = 0; m < M; ++m) {
      predicted[m] = Eigen::Vector3d(u(rng), u(rng), u(rng));
      points[m] = predicted[m] + 0.012 * Eigen::Vector3d(n(rng), n(rng), n(rng));
      gate[m] = 0.04 + 0.02 * (m % 3);
      labels[m] = m % 13 == 5 ? -1 : m;          // some unlabeled
      residual[m] = m % 17 == 3 ? 0.03 : 0.002;  // a few fit poorly
    }
    SwapChecker checker(model);
    for (const double* res :
         {static_cast<const double*>(nullptr), static_cast<const double*>(residual.data())}) {
      const int found = checker.FindPairs(predicted.data(), gate.data(), labels.data(),
                                          points.data(), 2.0, res, 0.01);
      std::vector<std::pair<int, int>> got;
      for (int i = 0; i < found; ++i) got.push_back(checker.pair(i));
      std::sort(got.begin(), got.end());
      const auto want = PairsByBruteForce(model, predicted, gate, labels, points, 2.0, res, 0.01);
      EXPECT_EQ(got, want) << M << " markers, residuals " << (res != nullptr);
      EXPECT_GT(want.size(), copies > 0 ? 20u : 3u) << M << " markers";
    }
  }
}

TEST(LabelAssignment, TakenPointsAndFixedMarkersAreLeftAlone) {
  std::vector<Eigen::Vector3d> predicted = {{0, 0, 0}, {0.1, 0, 0}};
  std::vector<Eigen::Vector3d> points = {{0.001, 0, 0}, {0.101, 0, 0}};
  std::vector<double> gate = {0.05, 0.05};
  std::vector<uint8_t> taken = {1, 0}, fixed = {0, 0};
  AssignmentInput in;
  in.predicted = predicted.data();
  in.gate_m = gate.data();
  in.num_markers = 2;
  in.points = points.data();
  in.num_points = 2;
  in.taken = taken.data();
  in.fixed = fixed.data();
  LabelAssigner assigner;
  std::vector<int> labels = {7, 7};
  assigner.Assign(AssignmentMethod::kExact, in, labels.data());
  EXPECT_EQ(labels[0], -1);
  EXPECT_EQ(labels[1], 1);
  fixed = {0, 1};
  labels = {7, 7};
  assigner.Assign(AssignmentMethod::kExact, in, labels.data());
  EXPECT_EQ(labels[1], 7);  // fixed: not written
}

TEST(LabelPredictor, WeightsReproducePolynomialsOfTheirOrder) {
  EXPECT_EQ(PolynomialExtrapolationWeights(0, 1), std::vector<double>({1.0}));
  const std::vector<double> k1f2 = PolynomialExtrapolationWeights(1, 2);
  EXPECT_NEAR(k1f2[0], 2, 1e-12);
  EXPECT_NEAR(k1f2[1], -1, 1e-12);
  for (int order = 0; order <= 3; ++order) {
    for (int history = order + 1; history <= 8; ++history) {
      const std::vector<double> w = PolynomialExtrapolationWeights(order, history);
      // x(s) = s^k for k <= order, sampled at s = 0, -1, ...: the prediction at 1 is 1.
      for (int k = 0; k <= order; ++k) {
        double predicted = 0;
        for (int i = 0; i < history; ++i) predicted += w[i] * std::pow(-static_cast<double>(i), k);
        EXPECT_NEAR(predicted, 1.0, 1e-9) << "K" << order << "F" << history << " s^" << k;
      }
    }
  }
}

TEST(LabelPredictor, ConstantTurnIsExtrapolatedAcrossPi) {
  // A free root turning at 0.4 rad per frame about a tilted axis: the
  // rotation vectors' local increments are constant, and the predictions
  // follow through |r| = pi.
  Model model;
  Link root;
  root.name = "root";
  root.joint.type = JointType::kFree;
  model.AddLink(root);
  PoseHistory history(model, 3);
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 0.2, 1).normalized();
  auto pose = [&](int frame) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
    q.segment<3>(0) = Eigen::Vector3d(0.01 * frame, 0, 1);
    q.segment<3>(3) = axis * 0.4 * frame;  // |r| passes pi at frame 8
    return q;
  };
  const std::vector<double> w = PolynomialExtrapolationWeights(1, 2);
  Eigen::VectorXd predicted(6);
  for (int frame = 0; frame < 14; ++frame) {
    history.Push(pose(frame));
    if (history.size() < 2) continue;
    history.Predict(w, &predicted);
    const Eigen::VectorXd expected = pose(frame + 1);
    EXPECT_LT((predicted - expected).norm(), 1e-9) << "frame " << frame;
  }
}

}  // namespace
}  // namespace mc
