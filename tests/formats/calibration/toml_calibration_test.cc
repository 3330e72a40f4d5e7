// Import of OpenCV/anipose/Pose2Sim and caliscope TOML calibrations: the real
// files in ../shared/data/calibration, and the reader's refusals.

#include "formats/calibration/toml_calibration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

std::vector<std::vector<std::string>> ReadCsv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream stream(line);
    std::string cell;
    while (std::getline(stream, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

// The cameras' conventions (camera_from_world rotation matrix and
// translation, OpenCV distortion) reproject the triangulated corners to about
// 1-2 px; a wrong convention misses by hundreds. caliscope reports 0.33-0.54
// px per camera: the gap is not explained yet (the corners file may come from
// before its last adjustment, or its "error" be another statistic), so the
// bound here is 2.5 px, and the measured RMS is printed.
TEST(TomlCalibration, CaliscopeReprojectsItsOwnCharucoCornersInItsConvention) {
  MC_REQUIRE_SHARED_DATA("calibration/caliscope");
  const Calibration calibration =
      ReadTomlCalibrationFile((shared_path / "camera_array.toml").string());
  ASSERT_EQ(calibration.cameras.size(), 4u);
  EXPECT_EQ(calibration.cameras[0].id, "cam0");
  EXPECT_EQ(calibration.cameras[0].width, 1280);
  EXPECT_EQ(calibration.cameras[0].height, 720);
  // Triangulated corners by (sync_index, keypoint_id), then every observation.
  std::map<std::pair<int, int>, Eigen::Vector3d> corners;
  for (const auto& row : ReadCsv((shared_path / "xyz_CHARUCO.csv").string())) {
    corners[{std::stoi(row[0]), std::stoi(row[2])}] =
        Eigen::Vector3d(std::stod(row[3]), std::stod(row[4]), std::stod(row[5]));
  }
  ASSERT_GT(corners.size(), 600u);
  std::vector<std::vector<double>> errors(4);
  std::vector<double> sum(4, 0);
  std::vector<int> count(4, 0);
  for (const auto& row : ReadCsv((shared_path / "xy_CHARUCO.csv").string())) {
    const auto it = corners.find({std::stoi(row[0]), std::stoi(row[3])});
    if (it == corners.end()) continue;
    const int c = std::stoi(row[1]);
    ASSERT_GE(c, 0);
    ASSERT_LT(c, 4);
    Eigen::Vector2d pixel;
    ASSERT_TRUE(ProjectToPixel(calibration.cameras[c], it->second, &pixel));
    const double e = (pixel - Eigen::Vector2d(std::stod(row[4]), std::stod(row[5]))).norm();
    sum[c] += e * e;
    errors[c].push_back(e);
    ++count[c];
  }
  const double reported[4] = {0.541, 0.401, 0.366, 0.329};  // camera_array.toml's "error"
  for (int c = 0; c < 4; ++c) {
    ASSERT_GT(count[c], 100);
    const double rms = std::sqrt(sum[c] / count[c]);
    std::sort(errors[c].begin(), errors[c].end());
    std::printf(
        "[caliscope] cam%d: %d corners, reprojection RMS %.3f px, median %.3f px (caliscope "
        "reports %.3f)\n",
        c, count[c], rms, errors[c][errors[c].size() / 2], reported[c]);
    EXPECT_LT(rms, 2.5);
  }
}

TEST(TomlCalibration, Pose2SimCamerasAreReadInTheOpenCvConvention) {
  MC_REQUIRE_SHARED_DATA("calibration/pose2sim-qualisys");
  const Calibration calibration =
      ReadTomlCalibrationFile((shared_path / "Calib_qualisys.toml").string());
  ASSERT_EQ(calibration.cameras.size(), 4u);
  const Camera& cam = calibration.cameras[0];
  EXPECT_EQ(cam.id, "cam_01");
  EXPECT_EQ(cam.width, 1088);
  EXPECT_EQ(cam.height, 1920);
  EXPECT_DOUBLE_EQ(cam.intrinsics.fx, 1681.244873046875);
  EXPECT_DOUBLE_EQ(cam.intrinsics.cy, 948.137390140625);
  EXPECT_DOUBLE_EQ(cam.intrinsics.k1, -0.000721609375);
  EXPECT_EQ(cam.intrinsics.k3, 0);
  // camera_from_world is (Rodrigues rotation, translation): the world origin
  // sits at the translation in the camera frame.
  const Eigen::Vector3d origin_in_camera = cam.camera_from_world() * Eigen::Vector3d::Zero();
  EXPECT_LT((origin_in_camera -
             Eigen::Vector3d(0.3211048899999996, 0.9563320600000009, 2.8907130499999996))
                .norm(),
            1e-12);
  // The round trip through our YAML keeps every camera.
  const Calibration back = ParseCalibrationYaml(CalibrationToYaml(calibration), "again");
  EXPECT_LT((back.cameras[3].CenterInWorld() - calibration.cameras[3].CenterInWorld()).norm(),
            1e-12);
}

TEST(TomlCalibration, RefusesWhatItCannotRepresent) {
  const std::string camera =
      "[cam_1]\nname = \"a\"\nsize = [ 100.0, 80.0]\n"
      "matrix = [ [ 90.0, 0.0, 50.0], [ 0.0, 90.0, 40.0], [ 0.0, 0.0, 1.0]]\n"
      "distortions = [ 0.1, 0.0, 0.0, 0.0]\nrotation = [ 0.0, 0.0, 0.0]\n"
      "translation = [ 0.0, 0.0, 1.0]\n";
  EXPECT_EQ(ParseTomlCalibration(camera + "fisheye = false\n", "ok.toml").cameras.size(), 1u);
  InputError e = test::ExpectInputError(
      [&] { ParseTomlCalibration(camera + "fisheye = true\n", "fish.toml"); });
  EXPECT_EQ(e.file(), "fish.toml");
  EXPECT_EQ(e.place(), "line 8");
  EXPECT_CONTAINS(e.problem(), "fisheye");
  e = test::ExpectInputError([&] {
    std::string broken = camera;
    broken.replace(broken.find("[ 0.1, 0.0, 0.0, 0.0]"), 21, "[ 0.1, 0.0]");
    ParseTomlCalibration(broken, "short.toml");
  });
  EXPECT_EQ(e.place(), "line 5");
  EXPECT_CONTAINS(e.problem(), "'distortions'");
  e = test::ExpectInputError([&] { ParseTomlCalibration("[metadata]\nerror = 0.0\n", "e.toml"); });
  EXPECT_CONTAINS(e.problem(), "no camera");
  e = test::ExpectInputError([&] { ParseTomlCalibration("[cam]\nsize = [1, 2\n", "open.toml"); });
  EXPECT_CONTAINS(e.problem(), "not closed");
}

}  // namespace
}  // namespace mc
