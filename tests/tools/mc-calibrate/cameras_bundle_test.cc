// Unit tests of the wand calibration's parts: the reprojection cost's analytic
// Jacobians against numerical ones, the wand detector on permuted, mirrored
// and cluttered blobs, and the wand file's checks.

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "core/geometry/rotation.h"
#include "core/util/error.h"
#include "formats/calibration/wand_file.h"
#include "tests/support/expect_error.h"
#include "tools/mc-calibrate/wand_detection.h"
#include "tools/mc-calibrate/wand_reprojection_cost.h"

namespace mc {
namespace {

CameraIntrinsics TestIntrinsics() {
  CameraIntrinsics k;
  k.fx = 741;
  k.fy = 738;
  k.cx = 515;
  k.cy = 508;
  k.k1 = -0.09;
  k.k2 = 0.02;
  k.p1 = 3e-4;
  k.p2 = -2e-4;
  k.k3 = 0.004;
  return k;
}

TEST(WandReprojectionCost, AnalyticJacobiansMatchNumericalOnes) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Matrix<double, 6, 1> camera;
    camera << 0.8 * normal(rng), 0.8 * normal(rng), 0.8 * normal(rng), 0.2 * normal(rng),
        0.2 * normal(rng), 4.0;
    const Eigen::Matrix<double, 9, 1> intrinsics = TestIntrinsics().ToVector();
    // A wand in front of the camera: its world position is chosen in the
    // camera frame and mapped back.
    const Eigen::Matrix3d rotation = ExpSO3(camera.head<3>());
    const Eigen::Vector3d in_camera(0.3 * normal(rng), 0.3 * normal(rng), 3 + normal(rng) * 0.2);
    const Eigen::Vector3d first = rotation.transpose() * (in_camera - camera.tail<3>());
    Eigen::Matrix<double, 6, 1> wand;
    wand << first, Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    const double along = 0.2 + 0.1 * trial / 20.0;
    const WandReprojectionCost cost(Eigen::Vector2d(500, 500), along);

    double* blocks[3] = {camera.data(), const_cast<double*>(intrinsics.data()), wand.data()};
    const int sizes[3] = {6, 9, 6};
    std::vector<std::vector<double>> analytic(3);
    double* jacobians[3];
    for (int b = 0; b < 3; ++b) {
      analytic[b].resize(2 * sizes[b]);
      jacobians[b] = analytic[b].data();
    }
    Eigen::Vector2d residual;
    ASSERT_TRUE(cost.Evaluate(blocks, residual.data(), jacobians));
    for (int b = 0; b < 3; ++b) {
      for (int p = 0; p < sizes[b]; ++p) {
        const double h = 1e-6 * std::max(1.0, std::abs(blocks[b][p]));
        const double saved = blocks[b][p];
        Eigen::Vector2d plus, minus;
        blocks[b][p] = saved + h;
        ASSERT_TRUE(cost.Evaluate(blocks, plus.data(), nullptr));
        blocks[b][p] = saved - h;
        ASSERT_TRUE(cost.Evaluate(blocks, minus.data(), nullptr));
        blocks[b][p] = saved;
        const Eigen::Vector2d numerical = (plus - minus) / (2 * h);
        for (int r = 0; r < 2; ++r) {
          const double a = analytic[b][r * sizes[b] + p];
          EXPECT_NEAR(a, numerical[r], 1e-5 * std::max(1.0, std::abs(numerical[r])))
              << "block " << b << " parameter " << p << " row " << r << " trial " << trial;
        }
      }
    }
  }
}

TEST(WandReprojectionCost, CameraPoseBlockRoundTrips) {
  const Rigid3d world_from_camera(ExpSO3(Eigen::Vector3d(0.3, -1.2, 2.0)),
                                  Eigen::Vector3d(1, 2, 3));
  const Eigen::Matrix<double, 6, 1> block = CameraPoseToBlock(world_from_camera);
  const Rigid3d back = CameraPoseFromBlock(block.data());
  EXPECT_LT((back.translation - world_from_camera.translation).norm(), 1e-12);
  EXPECT_LT(back.rotation.angularDistance(world_from_camera.rotation), 1e-12);
}

// The images of a wand 0 / 0.2 / 0.5 m seen from 3 m, with perspective.
std::vector<Eigen::Vector2d> WandImage(const Eigen::Vector3d& first, const Eigen::Vector3d& axis) {
  std::vector<Eigen::Vector2d> pixels;
  for (double s : {0.0, 0.2, 0.5}) {
    const Eigen::Vector3d p = first + s * axis;
    pixels.emplace_back(500 + 740 * p.x() / p.z(), 500 + 740 * p.y() / p.z());
  }
  return pixels;
}

TEST(WandDetection, FindsTheWandInAnyOrderAndTellsItsEnds) {
  const Wand wand;
  const WandDetectionOptions options;
  // Strongly foreshortened: the far end 0.35 m deeper than the near one.
  const std::vector<Eigen::Vector2d> image =
      WandImage(Eigen::Vector3d(-0.2, 0.1, 2.8), Eigen::Vector3d(0.6, 0.3, 0.7).normalized());
  std::vector<int> order = {0, 1, 2};
  do {
    std::vector<Eigen::Vector2d> blobs;
    for (int i : order) blobs.push_back(image[i]);
    const auto candidates = FindWandCandidates(blobs, wand, options);
    ASSERT_EQ(candidates.size(), 1u);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(order[candidates[0][k]], k);
  } while (std::next_permutation(order.begin(), order.end()));
}

TEST(WandDetection, RejectsASymmetricTripleBentTriplesAndShortImages) {
  const Wand wand;
  const WandDetectionOptions options;
  // The middle at the midpoint: the ends cannot be told apart.
  std::vector<Eigen::Vector2d> symmetric = {{100, 100}, {200, 100}, {300, 100}};
  EXPECT_TRUE(FindWandCandidates(symmetric, wand, options).empty());
  // Bent by 10 px off the line.
  std::vector<Eigen::Vector2d> bent = {{100, 100}, {180, 110}, {300, 100}};
  EXPECT_TRUE(FindWandCandidates(bent, wand, options).empty());
  // Pointing at the camera: 6 px long.
  std::vector<Eigen::Vector2d> short_wand = {{100, 100}, {102.4, 100}, {106, 100}};
  EXPECT_TRUE(FindWandCandidates(short_wand, wand, options).empty());
  // A ghost blob away from the line leaves one candidate.
  std::vector<Eigen::Vector2d> with_ghost = {{100, 100}, {400, 250}, {180, 100}, {300, 100}};
  const auto candidates = FindWandCandidates(with_ghost, wand, options);
  ASSERT_EQ(candidates.size(), 1u);
  EXPECT_EQ(candidates[0][0], 0);
  EXPECT_EQ(candidates[0][1], 2);
  EXPECT_EQ(candidates[0][2], 3);
}

TEST(WandFile, ReadsShiftsAndRefusesSymmetricWands) {
  const Wand wand = ParseWandYaml(
      "format: mc.wand\nformat_version: 1\nmarkers:\n  - {name: a, position: 0.1}\n"
      "  - {name: b, position: 0.3}\n  - {name: c, position: 0.6}\n",
      "asym.yaml");
  EXPECT_DOUBLE_EQ(wand.marker_position_m[0], 0);
  EXPECT_NEAR(wand.length_m(), 0.5, 1e-12);
  EXPECT_NEAR(wand.distance_ratio(), 0.2 / 0.3, 1e-12);
  EXPECT_EQ(ParseWandYaml(WandToYaml(wand), "again").marker_names, wand.marker_names);

  const InputError symmetric = test::ExpectInputError([] {
    ParseWandYaml(
        "format: mc.wand\nformat_version: 1\nmarkers:\n  - {name: a, position: 0}\n"
        "  - {name: b, position: 0.25}\n  - {name: c, position: 0.5}\n",
        "sym.yaml");
  });
  EXPECT_EQ(symmetric.file(), "sym.yaml");
  EXPECT_CONTAINS(symmetric.remedy(), "asymmetric");
  // Two markers are a two-marker wand (cameras_two_marker_wand_test.cc); two
  // at the same place are not a wand.
  const InputError two = test::ExpectInputError([] {
    ParseWandYaml(
        "format: mc.wand\nformat_version: 1\nmarkers:\n  - {name: a, position: 0.5}\n"
        "  - {name: b, position: 0.5}\n",
        "two.yaml");
  });
  EXPECT_CONTAINS(two.problem(), "increase strictly");
}

}  // namespace
}  // namespace mc
