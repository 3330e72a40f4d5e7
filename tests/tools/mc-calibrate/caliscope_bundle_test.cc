// caliscope's calibration of four webcams (../shared/data/calibration/
// caliscope) against its own ChArUco observations: why its triangulated
// corners reproject at 1.2-2.1 px while it reports 0.33-0.54 px, and a board
// bundle adjustment (tools/mc-calibrate/board_bundle_adjustment.h) that,
// started from caliscope's cameras moved by 2 cm / 1 degree, converges back.

#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "core/geometry/rotation.h"
#include "formats/calibration/toml_calibration.h"
#include "tests/support/test_support.h"
#include "tools/mc-calibrate/board_bundle_adjustment.h"

namespace mc {
namespace {

TEST(BoardBundle, CornerJacobiansMatchNumericalOnes) {
  CameraIntrinsics k;
  k.fx = 900;
  k.fy = 905;
  k.cx = 640;
  k.cy = 360;
  k.k1 = -0.3;
  k.k2 = 0.05;
  k.p1 = -0.004;
  k.p2 = 0.004;
  k.k3 = 0.06;
  std::unique_ptr<ceres::CostFunction> cost(
      MakeBoardCornerCost(k, Eigen::Vector3d(0.108, 0.054, 0), Eigen::Vector2d(600, 350)));
  double camera[6] = {0.3, -0.2, 0.1, 0.05, -0.02, 1.1};
  double board[6] = {-0.4, 0.25, 0.6, -0.1, 0.08, 0.2};
  double* blocks[2] = {camera, board};
  double residual[2];
  double j_camera[12], j_board[12];
  double* jacobians[2] = {j_camera, j_board};
  ASSERT_TRUE(cost->Evaluate(blocks, residual, jacobians));
  for (int b = 0; b < 2; ++b) {
    for (int p = 0; p < 6; ++p) {
      const double h = 1e-6;
      double plus[2], minus[2];
      const double saved = blocks[b][p];
      blocks[b][p] = saved + h;
      ASSERT_TRUE(cost->Evaluate(blocks, plus, nullptr));
      blocks[b][p] = saved - h;
      ASSERT_TRUE(cost->Evaluate(blocks, minus, nullptr));
      blocks[b][p] = saved;
      for (int r = 0; r < 2; ++r) {
        const double numerical = (plus[r] - minus[r]) / (2 * h);
        EXPECT_NEAR(jacobians[b][r * 6 + p], numerical, 1e-4 * (1 + std::abs(numerical)))
            << "block " << b << " parameter " << p << " residual " << r;
      }
    }
  }
}

struct Caliscope {
  Calibration calibration;
  std::vector<BoardObservation> observations;
  TriangulatedCorners triangulated;
};

Caliscope ReadCaliscope(const std::filesystem::path& dir) {
  Caliscope c;
  c.calibration = ReadTomlCalibrationFile((dir / "camera_array.toml").string());
  c.observations = ReadCaliscopeCornerObservations((dir / "xy_CHARUCO.csv").string());
  c.triangulated = ReadCaliscopeTriangulatedCorners((dir / "xyz_CHARUCO.csv").string());
  return c;
}

// caliscope's `error` per camera in camera_array.toml.
constexpr double kCaliscopeError[4] = {0.541, 0.401, 0.366, 0.329};

TEST(Caliscope, ItsReportedErrorIsTheIntrinsicCalibrationsPerViewBoardFit) {
  MC_REQUIRE_SHARED_DATA("calibration/caliscope");
  const Caliscope c = ReadCaliscope(shared_path);
  int left_out = 0;
  const BoardBundle bundle =
      MakeBoardBundle(c.calibration.cameras, c.observations, c.triangulated, &left_out);
  ASSERT_EQ(bundle.cameras.size(), 4u);
  // Its triangulated corners, each seen by the cameras with its poses.
  std::vector<double> sum(4, 0);
  std::vector<int> count(4, 0);
  for (const BoardObservation& o : c.observations) {
    const auto it = c.triangulated.find({o.sync_index, o.corner});
    if (it == c.triangulated.end()) continue;
    Eigen::Vector2d pixel;
    const Camera& camera = bundle.cameras[o.camera];
    ASSERT_TRUE(ProjectToPixel(camera, it->second, &pixel));
    sum[o.camera] += (pixel - o.pixel).squaredNorm();
    ++count[o.camera];
  }
  int close_to_reported = 0;
  for (int i = 0; i < 4; ++i) {
    const double xyz_rms = std::sqrt(sum[i] / count[i]);
    const double board_fit_rms = PerViewBoardFitRms(bundle, i);
    std::printf(
        "[caliscope] cam%d: triangulated corners %.3f px RMS (%d); board pose fitted per view "
        "in this camera alone %.3f px; caliscope's error %.3f px\n",
        i, xyz_rms, count[i], board_fit_rms, kCaliscopeError[i]);
    // The triangulated corners reproject 2-6x worse than caliscope's figure,
    // a board pose fitted per view in one camera (what calibrateCamera's RMS
    // measures) much better.
    EXPECT_GT(xyz_rms, 2 * kCaliscopeError[i]);
    EXPECT_LT(board_fit_rms, 0.9 * xyz_rms);
    if (board_fit_rms < 1.6 * kCaliscopeError[i]) ++close_to_reported;
  }
  // Within a factor 1.6 of caliscope's figure for cam0-cam2 (0.37 / 0.39 /
  // 0.58 px); cam3's views fit at 1.27 px (vs 0.33).
  EXPECT_GE(close_to_reported, 3);
}

TEST(Caliscope, ResidualsOfOneRigidBoardGrowWithTheBoardsSpeed) {
  MC_REQUIRE_SHARED_DATA("calibration/caliscope");
  const Caliscope c = ReadCaliscope(shared_path);
  BoardBundleOptions options;
  BoardBundle bundle =
      MakeBoardBundle(c.calibration.cameras, c.observations, c.triangulated, nullptr);
  AdjustBoardBundle(options, &bundle);
  // Speed of the board's centre between the neighbouring moments (m per sync step).
  std::map<int, int> board_of_sync;
  for (size_t b = 0; b < bundle.board_sync_index.size(); ++b)
    board_of_sync[bundle.board_sync_index[b]] = b;
  const Eigen::Vector3d centre_in_board(0.081, 0.108, 0);
  std::vector<std::pair<double, double>> speed_and_rms;
  for (size_t b = 0; b < bundle.board_sync_index.size(); ++b) {
    const int sync = bundle.board_sync_index[b];
    if (!board_of_sync.count(sync - 1) || !board_of_sync.count(sync + 1)) continue;
    const double speed = (bundle.world_from_board[board_of_sync[sync + 1]] * centre_in_board -
                          bundle.world_from_board[board_of_sync[sync - 1]] * centre_in_board)
                             .norm() /
                         2;
    double sum = 0;
    int n = 0;
    for (const auto& o : bundle.observations) {
      if (o.board != static_cast<int>(b) || !o.inlier) continue;
      sum += BoardResidual(bundle, o).squaredNorm();
      ++n;
    }
    if (n > 0) speed_and_rms.emplace_back(speed, std::sqrt(sum / n));
  }
  std::sort(speed_and_rms.begin(), speed_and_rms.end());
  const size_t half = speed_and_rms.size() / 2;
  double slow = 0, fast = 0, slow_speed = 0, fast_speed = 0;
  for (size_t i = 0; i < speed_and_rms.size(); ++i) {
    (i < half ? slow : fast) += speed_and_rms[i].second * speed_and_rms[i].second;
    (i < half ? slow_speed : fast_speed) += speed_and_rms[i].first;
  }
  slow = std::sqrt(slow / half);
  fast = std::sqrt(fast / (speed_and_rms.size() - half));
  std::printf(
      "[caliscope] %zu boards: the slower half (mean %.1f mm per sync step) RMS %.3f px, "
      "the faster half (%.1f mm) %.3f px\n",
      speed_and_rms.size(), 1000 * slow_speed / half, slow,
      1000 * fast_speed / (speed_and_rms.size() - half), fast);
  EXPECT_LT(slow, fast);
}

double AngleDeg(const Rigid3d& a, const Rigid3d& b) {
  return LogSO3(a.RotationMatrix().transpose() * b.RotationMatrix()).norm() * 180 / M_PI;
}

TEST(Caliscope, BundleAdjustmentFromPerturbedCamerasConvergesBack) {
  MC_REQUIRE_SHARED_DATA("calibration/caliscope");
  const Caliscope c = ReadCaliscope(shared_path);
  BoardBundleOptions options;
  int left_out = 0;
  BoardBundle reference =
      MakeBoardBundle(c.calibration.cameras, c.observations, c.triangulated, &left_out);
  const BoardBundle start = reference;
  const BoardBundleSummary reference_summary = AdjustBoardBundle(options, &reference);
  std::printf(
      "[caliscope] from its own cameras: %zu boards (%d left out), %lld observations, "
      "RMS %.3f -> %.3f px, %lld outliers, %d rounds\n",
      reference.world_from_board.size(), left_out,
      static_cast<long long>(reference_summary.observations), reference_summary.initial_rms_px,
      reference_summary.final_rms_px, static_cast<long long>(reference_summary.outliers),
      reference_summary.rounds);
  for (int i = 0; i < 4; ++i) {
    std::printf(
        "[caliscope] cam%d: RMS %.3f px (caliscope reports %.3f); moved %.1f mm %.3f deg\n", i,
        reference_summary.camera_rms_px[i], kCaliscopeError[i],
        1000 * (reference.cameras[i].CenterInWorld() - start.cameras[i].CenterInWorld()).norm(),
        AngleDeg(reference.cameras[i].world_from_camera, start.cameras[i].world_from_camera));
  }
  EXPECT_TRUE(reference_summary.converged);

  // Every camera but the gauge moved 2 cm and turned 1 degree, in random directions.
  BoardBundle perturbed = start;
  std::mt19937 random(7);
  std::normal_distribution<double> normal;
  for (size_t i = 1; i < perturbed.cameras.size(); ++i) {
    const Eigen::Vector3d shift =
        Eigen::Vector3d(normal(random), normal(random), normal(random)).normalized();
    const Eigen::Vector3d axis =
        Eigen::Vector3d(normal(random), normal(random), normal(random)).normalized();
    Rigid3d& pose = perturbed.cameras[i].world_from_camera;
    pose.translation += 0.02 * shift;
    pose.rotation = Eigen::Quaterniond(ExpSO3(M_PI / 180 * axis) * pose.RotationMatrix());
  }
  const BoardBundleSummary summary = AdjustBoardBundle(options, &perturbed);
  std::printf(
      "[caliscope] from cameras moved 2 cm / 1 deg: RMS %.3f -> %.3f px, %d rounds, %d "
      "iterations\n",
      summary.initial_rms_px, summary.final_rms_px, summary.rounds, summary.iterations);
  EXPECT_TRUE(summary.converged);
  for (size_t i = 0; i < perturbed.cameras.size(); ++i) {
    const double centre_mm =
        1000 * (perturbed.cameras[i].CenterInWorld() - reference.cameras[i].CenterInWorld()).norm();
    const double angle =
        AngleDeg(perturbed.cameras[i].world_from_camera, reference.cameras[i].world_from_camera);
    std::printf("[caliscope] cam%zu: back within %.4f mm, %.5f deg\n", i, centre_mm, angle);
    EXPECT_LT(centre_mm, 0.1) << "camera " << i;
    EXPECT_LT(angle, 0.005) << "camera " << i;
  }
  EXPECT_NEAR(summary.final_rms_px, reference_summary.final_rms_px, 1e-3);
  EXPECT_EQ(summary.outliers, reference_summary.outliers);
}

}  // namespace
}  // namespace mc
