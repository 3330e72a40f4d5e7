// `mc-calibrate intrinsics` against a camera whose intrinsics are known: board
// images rendered through a pinhole camera with strong barrel distortion
// (tools/mc-calibrate/board_rendering.h: anti-aliased, 2 grey levels of
// noise), 640x480, one checkerboard and one ChArUco set (the ChArUco board
// partly outside the image in several views). The recovered focal length,
// principal point and the whole projection over the image are compared with
// the truth.

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "core/geometry/camera.h"
#include "core/geometry/rotation.h"
#include "formats/calibration/calibration_file.h"
#include "tests/support/test_support.h"
#include "tools/mc-calibrate/board_rendering.h"
#include "tools/mc-calibrate/intrinsics_run.h"

namespace mc {
namespace {

constexpr int kWidth = 640, kHeight = 480;

// ~75 degrees across, barrel distortion of ~13 % at the image corners.
CameraIntrinsics TrueIntrinsics() {
  CameraIntrinsics k;
  k.fx = 420.0;
  k.fy = 421.5;
  k.cx = 322.4;
  k.cy = 236.8;
  k.k1 = -0.30;
  k.k2 = 0.11;
  k.p1 = 0.0008;
  k.p2 = -0.0006;
  k.k3 = -0.015;
  return k;
}

Eigen::Vector2d ProjectInCamera(const CameraIntrinsics& k, const Eigen::Vector3d& p) {
  Eigen::Vector2d pixel(NAN, NAN);
  ProjectCameraPoint(k, p, &pixel);
  return pixel;
}

// The board's corners and printed outline in the board frame.
std::vector<Eigen::Vector3d> Outline(const Board& board) {
  const double s = board.square_size_m;
  const double x0 = board.type == BoardType::kCheckerboard ? -s : 0.0;
  const double x1 = x0 + board.WidthM(), y1 = x0 + board.HeightM();
  return {{x0, x0, 0}, {x1, x0, 0}, {x1, y1, 0}, {x0, y1, 0}};
}

// Board poses spread over the image: the board's centre aimed at points of a
// 3 x 3 grid reaching to the image edges, tilted 20-40 degrees about turning
// axes, at 0.3-0.5 m. Each target is pulled towards the image centre until the
// whole printed board is inside the image, except every third pose when
// `partial`: that one is pulled only until its centre is 1/8 of the image in
// from the edge, so part of the board is outside.
std::vector<Rigid3d> BoardPoses(const Board& board, const CameraIntrinsics& k, bool partial,
                                int count) {
  std::vector<Rigid3d> poses;
  const std::vector<Eigen::Vector3d> outline = Outline(board);
  const Eigen::Vector3d centre = (outline[0] + outline[2]) / 2;
  for (int i = 0; i < count; ++i) {
    const double gx = (i % 3) - 1.0, gy = ((i / 3) % 3) - 1.0;
    const double tilt = (20.0 + 20.0 * ((i * 7) % 5) / 4.0) * M_PI / 180;
    const double direction = i * 2.4;  // turns the tilt axis from view to view
    const double spin = ((i * 5) % 7 - 3) * 8.0 * M_PI / 180;
    const double depth = 0.3 + 0.2 * ((i * 3) % 4) / 3.0;
    const Eigen::Vector3d axis(std::cos(direction), std::sin(direction), 0);
    const Eigen::Matrix3d rotation = ExpSO3(Eigen::Vector3d(0, 0, spin)) * ExpSO3(tilt * axis);
    const bool whole = !(partial && i % 3 == 0);
    for (double pull = 1.0; pull > 0.0; pull -= 0.04) {
      const Eigen::Vector2d target(k.cx + pull * gx * (whole ? 0.5 : 0.375) * kWidth,
                                   k.cy + pull * gy * (whole ? 0.5 : 0.375) * kHeight);
      Eigen::Vector2d normalized;
      Undistort(k, Eigen::Vector2d((target.x() - k.cx) / k.fx, (target.y() - k.cy) / k.fy),
                &normalized);
      const Eigen::Vector3d position = depth * Eigen::Vector3d(normalized.x(), normalized.y(), 1);
      const Rigid3d camera_from_board(rotation, position - rotation * centre);
      bool inside = true;
      for (const Eigen::Vector3d& p : outline) {
        const Eigen::Vector2d pixel = ProjectInCamera(k, camera_from_board * p);
        inside = inside && pixel.x() > 4 && pixel.y() > 4 && pixel.x() < kWidth - 5 &&
                 pixel.y() < kHeight - 5;
      }
      if (!whole || inside) {
        poses.push_back(camera_from_board);
        break;
      }
    }
  }
  return poses;
}

struct ProjectionError {
  double rms_px = 0, max_px = 0;
};

// Where the estimate puts each ray the true camera sees at a grid of pixels;
// with `grid` (the report's coverage grid) only in the cells the board's
// corners covered.
ProjectionError CompareProjection(const CameraIntrinsics& truth, const CameraIntrinsics& estimate,
                                  const IntrinsicsSummary* grid = nullptr,
                                  const Eigen::Matrix3d& turn = Eigen::Matrix3d::Identity(),
                                  std::vector<Eigen::Vector2d>* residuals = nullptr) {
  ProjectionError error;
  double sum = 0;
  int n = 0;
  for (int y = 0; y <= 24; ++y) {
    for (int x = 0; x <= 32; ++x) {
      const Eigen::Vector2d pixel(x * (kWidth - 1) / 32.0, y * (kHeight - 1) / 24.0);
      if (grid) {
        const int gx = std::min(static_cast<int>((pixel.x() + 0.5) / kWidth * grid->grid_columns),
                                grid->grid_columns - 1);
        const int gy = std::min(static_cast<int>((pixel.y() + 0.5) / kHeight * grid->grid_rows),
                                grid->grid_rows - 1);
        if (grid->grid[gy * grid->grid_columns + gx] == 0) continue;
      }
      Eigen::Vector2d normalized;
      EXPECT_TRUE(Undistort(
          truth,
          Eigen::Vector2d((pixel.x() - truth.cx) / truth.fx, (pixel.y() - truth.cy) / truth.fy),
          &normalized));
      const Eigen::Vector2d back =
          ProjectInCamera(estimate, turn * Eigen::Vector3d(normalized.x(), normalized.y(), 1));
      if (residuals) residuals->push_back(back - pixel);
      const double e = (back - pixel).norm();
      sum += e * e;
      ++n;
      error.max_px = std::max(error.max_px, std::isfinite(e) ? e : 1e9);
    }
  }
  error.rms_px = std::sqrt(sum / n);
  return error;
}

// The turn of the camera that best aligns the estimate's projection with the
// truth's (Gauss-Newton, numerical Jacobian): what extrinsics absorb in use,
// e.g. a principal point off by d px.
Eigen::Matrix3d BestTurn(const CameraIntrinsics& truth, const CameraIntrinsics& estimate) {
  Eigen::Matrix3d turn = Eigen::Matrix3d::Identity();
  for (int iteration = 0; iteration < 6; ++iteration) {
    std::vector<Eigen::Vector2d> r0;
    CompareProjection(truth, estimate, nullptr, turn, &r0);
    Eigen::MatrixXd j(2 * r0.size(), 3);
    for (int a = 0; a < 3; ++a) {
      std::vector<Eigen::Vector2d> r1;
      CompareProjection(truth, estimate, nullptr, ExpSO3(1e-6 * Eigen::Vector3d::Unit(a)) * turn,
                        &r1);
      for (size_t i = 0; i < r0.size(); ++i) j.block<2, 1>(2 * i, a) = (r1[i] - r0[i]) / 1e-6;
    }
    Eigen::VectorXd r(2 * r0.size());
    for (size_t i = 0; i < r0.size(); ++i) r.segment<2>(2 * i) = r0[i];
    const Eigen::Vector3d step = (j.transpose() * j).ldlt().solve(-j.transpose() * r);
    turn = ExpSO3(step) * turn;
  }
  return turn;
}

struct CaseResult {
  CalibrateIntrinsicsSummary summary;
  ProjectionError projection;      // the whole camera model
  ProjectionError turned;          // the whole model after the best turn of the camera
  ProjectionError turned_covered;  // the same where the board's corners were
  int poses = 0;
};

CaseResult CalibrateRendered(const Board& board, bool partial, int count,
                             const test::TempDir& dir) {
  const CameraIntrinsics truth = TrueIntrinsics();
  const BoardRenderer renderer(board, truth, kWidth, kHeight);
  const std::vector<Rigid3d> poses = BoardPoses(board, truth, partial, count);
  std::filesystem::create_directories(dir.path() / "cam1");
  for (size_t i = 0; i < poses.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "view%02zu.png", i);
    EXPECT_TRUE(
        cv::imwrite((dir.path() / "cam1" / name).string(), renderer.Render(poses[i], 100 + i)));
  }
  test::WriteTextFile(dir.File("board.yaml"), BoardToYaml(board));
  CalibrateIntrinsicsOptions options;
  options.board_path = dir.File("board.yaml");
  options.cameras = {{"cam1", (dir.path() / "cam1").string()}};
  options.output_path = dir.File("out.yaml");
  options.threads = 2;
  CaseResult result;
  result.poses = static_cast<int>(poses.size());
  result.summary = RunCalibrateIntrinsics(options);
  const Calibration written = ReadCalibrationFile(options.output_path);
  EXPECT_EQ(written.cameras.size(), 1u);
  result.projection = CompareProjection(truth, written.cameras[0].intrinsics);
  const CameraIntrinsics& estimate = written.cameras[0].intrinsics;
  const Eigen::Matrix3d turn = BestTurn(truth, estimate);
  result.turned = CompareProjection(truth, estimate, nullptr, turn);
  result.turned_covered = CompareProjection(truth, estimate, &result.summary.cameras.at(0), turn);
  return result;
}

void ExpectRecovered(const CaseResult& result) {
  const CameraIntrinsics truth = TrueIntrinsics();
  ASSERT_EQ(result.summary.cameras.size(), 1u);
  const IntrinsicsSummary& camera = result.summary.cameras[0];
  const CameraIntrinsics& k = camera.intrinsics;
  std::cout << camera.Report() << "projection vs truth over the image: RMS "
            << result.projection.rms_px << " px, max " << result.projection.max_px
            << " px; after the best turn: RMS " << result.turned.rms_px << " px, max "
            << result.turned.max_px << " px; where the board was: RMS "
            << result.turned_covered.rms_px << " px, max " << result.turned_covered.max_px
            << " px\n"
            << "focal error " << 100 * (k.fx / truth.fx - 1) << " % / "
            << 100 * (k.fy / truth.fy - 1) << " %, principal point error " << k.cx - truth.cx
            << " / " << k.cy - truth.cy << " px\n";
  EXPECT_GE(camera.views_used, result.poses - 2);
  EXPECT_LT(std::abs(k.fx / truth.fx - 1), 0.002);
  EXPECT_LT(std::abs(k.fy / truth.fy - 1), 0.002);
  EXPECT_LT(std::abs(k.cx - truth.cx), 1.0);
  EXPECT_LT(std::abs(k.cy - truth.cy), 1.0);
  // The whole model against the truth, up to the turn of the camera that
  // extrinsics absorb (a principal point off by d px moves every pixel by ~d):
  // where the board was seen, and over the whole image, whose extreme corners
  // the polynomial reaches by extrapolation. Measured (README): checkerboard
  // 0.39 / 1.42 px (RMS / max where seen; its focal length is 0.17 % off),
  // ChArUco 0.11 / 0.69 px.
  EXPECT_LT(result.turned_covered.rms_px, 0.5);
  EXPECT_LT(result.turned_covered.max_px, 1.6);
  EXPECT_LT(result.turned.max_px, 3.0);
  EXPECT_LT(result.projection.rms_px, 1.0);
  EXPECT_LT(camera.rms_px, 0.2);
  EXPECT_GT(camera.coverage, 0.8);
  // The reported SDs are honest: the errors lie within a few of them.
  EXPECT_LT(std::abs(k.fx - truth.fx), 5 * camera.standard_deviations[0] + 0.05);
  EXPECT_LT(std::abs(k.cx - truth.cx), 5 * camera.standard_deviations[2] + 0.05);
}

TEST(IntrinsicsAccuracy, CheckerboardRecoversAStronglyDistortedCamera) {
  test::TempDir dir;
  Board board;  // 9 x 6 inner corners of 25 mm
  board.type = BoardType::kCheckerboard;
  board.columns = 9;
  board.rows = 6;
  board.square_size_m = 0.025;
  ExpectRecovered(CalibrateRendered(board, /*partial=*/false, 18, dir));
}

TEST(IntrinsicsAccuracy, CharucoRecoversAStronglyDistortedCameraFromPartlyVisibleBoards) {
  test::TempDir dir;
  const Board board =
      ReadBoardFile((test::SourceDir() / "tools/mc-calibrate/charuco.board.yaml").string());
  const CaseResult result = CalibrateRendered(board, /*partial=*/true, 18, dir);
  ExpectRecovered(result);
  // Some views saw only part of the board, and were used.
  int partial = 0;
  for (const IntrinsicsViewResult& view : result.summary.cameras[0].views) {
    if (view.used && view.corners < board.NumCorners()) ++partial;
  }
  std::cout << partial << " views with part of the board\n";
  EXPECT_GE(partial, 3);
}

}  // namespace
}  // namespace mc
