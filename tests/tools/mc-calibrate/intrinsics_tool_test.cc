// `mc-calibrate intrinsics` as a user runs it: merged into an existing studio
// calibration (the camera's intrinsics replaced, everything else kept), a
// JSON report, and bad input: a broken board file (named with its line), a
// camera the calibration lacks, an unreadable image, images without the
// board, a malformed --camera; each a clear message, the exit code, and no
// output file.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "core/geometry/rotation.h"
#include "formats/calibration/calibration_file.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"
#include "tools/mc-calibrate/board_rendering.h"

namespace mc {
namespace {

constexpr int kWidth = 640, kHeight = 480;

CameraIntrinsics TrueIntrinsics() {
  CameraIntrinsics k;
  k.fx = 430;
  k.fy = 430;
  k.cx = 318;
  k.cy = 242;
  k.k1 = -0.28;
  k.k2 = 0.09;
  k.k3 = -0.01;
  return k;
}

std::string BoardPath() {
  return (test::SourceDir() / "tools/mc-calibrate/charuco.board.yaml").string();
}

// Eight views of the ChArUco board, tilted 25-35 degrees in turning directions.
class IntrinsicsTool : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    const Board board = ReadBoardFile(BoardPath());
    BoardRenderingOptions rendering;
    rendering.supersampling = 2;  // enough here; keeps the sanitizer build quick
    const BoardRenderer renderer(board, TrueIntrinsics(), kWidth, kHeight, rendering);
    std::filesystem::create_directories(dir_->path() / "cam2");
    const Eigen::Vector3d centre(board.WidthM() / 2, board.HeightM() / 2, 0);
    for (int i = 0; i < 8; ++i) {
      const double direction = i * 2.4, tilt = (25 + 10 * (i % 2)) * M_PI / 180;
      const Eigen::Matrix3d r =
          ExpSO3(tilt * Eigen::Vector3d(std::cos(direction), std::sin(direction), 0));
      const Eigen::Vector3d at((i % 3 - 1) * 0.09, (i % 2 - 0.5) * 0.12, 0.42);
      cv::imwrite((dir_->path() / "cam2" / ("v" + std::to_string(i) + ".png")).string(),
                  renderer.Render(Rigid3d(r, at - r * centre), i));
    }
    // A studio of two cameras, with a capture volume and a frame rate.
    Calibration studio;
    studio.frame_rate_hz = 30;
    studio.has_capture_volume = true;
    studio.volume_min = Eigen::Vector3d(-1, -1, 0);
    studio.volume_max = Eigen::Vector3d(1, 1, 2);
    for (int i = 1; i <= 2; ++i) {
      Camera camera;
      camera.id = "cam" + std::to_string(i);
      camera.serial = "SN" + std::to_string(i);
      camera.width = kWidth;
      camera.height = kHeight;
      camera.intrinsics.fx = camera.intrinsics.fy = 500 + i;
      camera.intrinsics.cx = 320;
      camera.intrinsics.cy = 240;
      camera.intrinsics.k1 = 0.01 * i;
      camera.world_from_camera =
          Rigid3d(ExpSO3(Eigen::Vector3d(0.1 * i, -0.2, 0.3)), Eigen::Vector3d(i, 2, 1.5));
      studio.cameras.push_back(camera);
    }
    WriteCalibrationFile(dir_->File("studio.yaml"), studio);
  }
  static void TearDownTestSuite() { delete dir_; }

  static test::CommandResult Run(const std::string& arguments) {
    return test::RunCommand(test::ToolPath("mc-calibrate") + " intrinsics " + arguments);
  }

  static test::TempDir* dir_;
};
test::TempDir* IntrinsicsTool::dir_ = nullptr;

TEST_F(IntrinsicsTool, MergesIntoAStudioKeepingEverythingElse) {
  const std::string out = dir_->File("merged.yaml");
  const test::CommandResult result =
      Run("--board " + BoardPath() + " --camera cam2=" + dir_->File("cam2") + " --into " +
          dir_->File("studio.yaml") + " -o " + out + " --report " + dir_->File("report.json"));
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_CONTAINS(result.err, "camera cam2 (640x480): 8 of 8 images used");
  EXPECT_CONTAINS(result.err, "worst views:");
  EXPECT_CONTAINS(result.err, "warning: camera cam2: only 8 views used");
  const Calibration before = ReadCalibrationFile(dir_->File("studio.yaml"));
  const Calibration after = ReadCalibrationFile(out);
  ASSERT_EQ(after.cameras.size(), 2u);
  EXPECT_EQ(after.frame_rate_hz, before.frame_rate_hz);
  EXPECT_EQ(after.up_axis, before.up_axis);
  EXPECT_EQ(after.volume_min, before.volume_min);
  EXPECT_EQ(after.volume_max, before.volume_max);
  // cam1 untouched, cam2 keeps its id, serial, size and pose: value-equal (a
  // rotation read and written again may differ in its last digit, ~1e-16).
  auto expect_same_pose = [](const Camera& a, const Camera& b) {
    EXPECT_EQ(a.world_from_camera.translation, b.world_from_camera.translation);
    EXPECT_LT((a.world_from_camera.RotationMatrix() - b.world_from_camera.RotationMatrix())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-14);
  };
  const Camera& cam1 = after.cameras[0];
  EXPECT_EQ(cam1.id, "cam1");
  EXPECT_EQ(cam1.serial, "SN1");
  EXPECT_EQ(cam1.intrinsics.ToVector(), before.cameras[0].intrinsics.ToVector());
  expect_same_pose(cam1, before.cameras[0]);
  const Camera& cam2 = after.cameras[1];
  EXPECT_EQ(cam2.id, "cam2");
  EXPECT_EQ(cam2.serial, "SN2");
  EXPECT_EQ(cam2.width, kWidth);
  EXPECT_EQ(cam2.height, kHeight);
  expect_same_pose(cam2, before.cameras[1]);
  // The new intrinsics are the rendering camera's (loosely: 8 views only).
  const CameraIntrinsics truth = TrueIntrinsics();
  EXPECT_NEAR(cam2.intrinsics.fx, truth.fx, 0.01 * truth.fx);
  EXPECT_NEAR(cam2.intrinsics.cx, truth.cx, 4);
  EXPECT_NEAR(cam2.intrinsics.k1, truth.k1, 0.03);
  std::ifstream report(dir_->File("report.json"));
  const std::string json((std::istreambuf_iterator<char>(report)), {});
  EXPECT_CONTAINS(json, "\"format\": \"mc.intrinsics_report\"");
  EXPECT_CONTAINS(json, "\"views_used\": 8");
  EXPECT_CONTAINS(json, "\"standard_deviations\"");
}

TEST_F(IntrinsicsTool, BadInputGivesAClearErrorAndNoOutput) {
  const std::string out = dir_->File("bad.yaml");
  const std::string images = " --camera cam2=" + dir_->File("cam2");
  // A board file with too few columns, named with its line.
  test::WriteTextFile(dir_->File("bad.board.yaml"),
                      "format: mc.board\nformat_version: 1\ntype: charuco\ncolumns: 2\nrows: 5\n"
                      "square_size: 0.04\nmarker_size: 0.03\ndictionary: DICT_4X4_50\n");
  test::CommandResult r = Run("--board " + dir_->File("bad.board.yaml") + images + " -o " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "bad.board.yaml");
  EXPECT_CONTAINS(r.err, "line 4");
  EXPECT_CONTAINS(r.err, "columns is 2");
  // A dictionary with a typo: the nearest is suggested.
  test::WriteTextFile(dir_->File("typo.board.yaml"),
                      "format: mc.board\nformat_version: 1\ntype: charuco\ncolumns: 7\nrows: 5\n"
                      "square_size: 0.04\nmarker_size: 0.03\ndictionary: DICT_4x4_50\n");
  r = Run("--board " + dir_->File("typo.board.yaml") + images + " -o " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "line 8");
  EXPECT_CONTAINS(r.err, "DICT_4X4_50");
  // A camera the calibration to merge into lacks.
  r = Run("--board " + BoardPath() + " --camera cam7=" + dir_->File("cam2") + " --into " +
          dir_->File("studio.yaml") + " -o " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "no camera 'cam7'");
  EXPECT_CONTAINS(r.err, "cam1, cam2");
  // An unreadable image, named.
  std::filesystem::create_directories(dir_->path() / "broken");
  std::filesystem::copy_file(dir_->path() / "cam2" / "v0.png", dir_->path() / "broken" / "a.png");
  test::WriteTextFile(dir_->File("broken/b.png"), "not a png");
  r = Run("--board " + BoardPath() + " --camera cam2=" + dir_->File("broken") + " -o " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "b.png");
  EXPECT_CONTAINS(r.err, "cannot be read as an image");
  // Images without the board.
  std::filesystem::create_directories(dir_->path() / "blank");
  for (int i = 0; i < 3; ++i) {
    cv::imwrite(dir_->File("blank/" + std::to_string(i) + ".pgm"),
                cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(128)));
  }
  r = Run("--board " + BoardPath() + " --camera 'cam2=" + dir_->File("blank") + "/*.pgm' -o " +
          out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "found in none of its 3 images");
  // A glob matching nothing.
  r = Run("--board " + BoardPath() + " --camera 'cam2=" + dir_->File("none") + "/*.png' -o " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "no image file matches");
  // A malformed --camera: a usage error.
  r = Run("--board " + BoardPath() + " --camera " + dir_->File("cam2") + " -o " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_CONTAINS(r.err, "CAMERA_ID=IMAGES");
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace mc
