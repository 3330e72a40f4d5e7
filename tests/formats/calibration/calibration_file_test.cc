#include "formats/calibration/calibration_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "core/geometry/rotation.h"
#include "core/util/error.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

using test::ExpectInputError;
using test::LineOf;

const std::string kFile = "rig.yaml";

const std::string kCalibration = R"(format: mc.calibration
format_version: 1
up_axis: z
frame_rate_hz: 30
capture_volume:
  min: [-1.5, -1.5, 0.0]
  max: [1.5, 1.5, 2.0]
cameras:
  - id: cam01
    serial: "GV01"
    image_size: [1024, 768]
    intrinsics: {fx: 1100.0, fy: 1105.5, cx: 511.5, cy: 383.5}
    distortion: [-0.1, 0.02, 0.001, -0.002, 0.0005]
    world_from_camera:
      rotation: [[1, 0, 0], [0, 0, 1], [0, -1, 0]]
      translation: [0, -3, 1.2]
  - id: cam02
    image_size: [640, 480]
    intrinsics:
      fx: 800
      fy: 800
      cx: 319.5
      cy: 239.5
    world_from_camera:
      rotation:
        - [0, 0, 1]
        - [-1, 0, 0]
        - [0, -1, 0]
      translation: [-3, 0, 1.5]
)";

// kCalibration with its first `from` replaced by `to`.
std::string Edit(const std::string& from, const std::string& to) {
  return test::ReplaceFirst(kCalibration, from, to);
}

void ExpectCalibrationError(const std::string& text, const std::string& needle,
                            const std::vector<std::string>& words) {
  ExpectInputError([&] { ParseCalibrationYaml(text, kFile); }, kFile, LineOf(text, needle), words);
}

void ExpectSameCalibration(const Calibration& a, const Calibration& b, double tolerance) {
  EXPECT_EQ(a.up_axis, b.up_axis);
  EXPECT_NEAR(a.frame_rate_hz, b.frame_rate_hz, tolerance);
  EXPECT_EQ(a.has_capture_volume, b.has_capture_volume);
  EXPECT_LE((a.volume_min - b.volume_min).norm(), tolerance);
  EXPECT_LE((a.volume_max - b.volume_max).norm(), tolerance);
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (size_t i = 0; i < a.cameras.size(); ++i) {
    const Camera& x = a.cameras[i];
    const Camera& y = b.cameras[i];
    SCOPED_TRACE(x.id);
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.serial, y.serial);
    EXPECT_EQ(x.width, y.width);
    EXPECT_EQ(x.height, y.height);
    EXPECT_LE((x.intrinsics.ToVector() - y.intrinsics.ToVector()).cwiseAbs().maxCoeff(), tolerance);
    EXPECT_LE((x.world_from_camera.RotationMatrix() - y.world_from_camera.RotationMatrix())
                  .cwiseAbs()
                  .maxCoeff(),
              tolerance);
    EXPECT_LE((x.world_from_camera.translation - y.world_from_camera.translation).norm(),
              tolerance);
  }
}

TEST(CalibrationFile, ParsesEveryField) {
  const Calibration c = ParseCalibrationYaml(kCalibration, kFile);
  EXPECT_EQ(c.up_axis, "z");
  EXPECT_EQ(c.UpVector(), Eigen::Vector3d::UnitZ());
  EXPECT_DOUBLE_EQ(c.frame_rate_hz, 30);
  EXPECT_TRUE(c.has_capture_volume);
  EXPECT_EQ(c.volume_min, Eigen::Vector3d(-1.5, -1.5, 0));
  EXPECT_EQ(c.volume_max, Eigen::Vector3d(1.5, 1.5, 2));
  ASSERT_EQ(c.cameras.size(), 2u);
  EXPECT_EQ(c.FindCamera("cam02"), 1);
  EXPECT_EQ(c.FindCamera("cam03"), -1);
  const Camera& a = c.cameras[0];
  EXPECT_EQ(a.id, "cam01");
  EXPECT_EQ(a.serial, "GV01");
  EXPECT_EQ(a.width, 1024);
  EXPECT_EQ(a.height, 768);
  EXPECT_DOUBLE_EQ(a.intrinsics.fy, 1105.5);
  EXPECT_DOUBLE_EQ(a.intrinsics.cy, 383.5);
  EXPECT_DOUBLE_EQ(a.intrinsics.k1, -0.1);
  EXPECT_DOUBLE_EQ(a.intrinsics.p2, -0.002);
  EXPECT_DOUBLE_EQ(a.intrinsics.k3, 0.0005);
  // Rows of the rotation: the camera's z axis (third column) looks along +y.
  const Eigen::Matrix3d r = a.world_from_camera.RotationMatrix();
  EXPECT_LT((r.col(2) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-15);
  EXPECT_LT((r.col(1) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-15);
  EXPECT_EQ(a.world_from_camera.translation, Eigen::Vector3d(0, -3, 1.2));
  const Camera& b = c.cameras[1];
  EXPECT_EQ(b.serial, "");
  EXPECT_FALSE(b.intrinsics.HasDistortion());  // distortion is optional
  EXPECT_LT((b.world_from_camera.RotationMatrix().col(2) - Eigen::Vector3d(1, 0, 0)).norm(), 1e-15);
}

TEST(CalibrationFile, DefaultsAndUpAxes) {
  const std::string minimal = R"(format: mc.calibration
format_version: 1.4
cameras:
  - id: only
    image_size: [10, 10]
    intrinsics: {fx: 1, fy: 1, cx: 4.5, cy: 4.5}
    world_from_camera: {rotation: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], translation: [0, 0, 0]}
)";
  Calibration c = ParseCalibrationYaml(minimal, kFile);
  EXPECT_EQ(c.up_axis, "z");
  EXPECT_EQ(c.frame_rate_hz, 0);
  EXPECT_FALSE(c.has_capture_volume);
  for (const char* axis : {"x", "y", "z", "-x", "-y", "-z"}) {
    c.up_axis = axis;
    const Calibration back = ParseCalibrationYaml(CalibrationToYaml(c), kFile);
    EXPECT_EQ(back.up_axis, axis);
    EXPECT_DOUBLE_EQ(back.UpVector().norm(), 1);
  }
  c.up_axis = "-y";
  EXPECT_EQ(c.UpVector(), Eigen::Vector3d(0, -1, 0));
}

TEST(CalibrationFile, RoundTripIsExact) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  Calibration c;
  c.up_axis = "-y";
  c.frame_rate_hz = 119.88;
  c.has_capture_volume = true;
  c.volume_min = Eigen::Vector3d(-2.1, -0.3, -1.7);
  c.volume_max = Eigen::Vector3d(2.1, 2.25, 1.7);
  for (int i = 0; i < 12; ++i) {
    Camera camera;
    camera.id = i == 0 ? "cam: odd #0" : "cam" + std::to_string(i);
    camera.serial = i % 2 ? "" : std::to_string(100000 + i);  // digits: read back as text
    camera.width = 640 + 64 * i;
    camera.height = 480 + 32 * i;
    camera.intrinsics.fx = 900 + 50 * n(rng);
    camera.intrinsics.fy = camera.intrinsics.fx * (1 + 1e-3 * n(rng));
    camera.intrinsics.cx = camera.width / 2.0 + n(rng);
    camera.intrinsics.cy = camera.height / 2.0 + n(rng);
    camera.intrinsics.k1 = 0.1 * n(rng);
    camera.intrinsics.k2 = 0.01 * n(rng);
    camera.intrinsics.p1 = 1e-4 * n(rng);
    camera.intrinsics.p2 = 1e-4 * n(rng);
    camera.intrinsics.k3 = 1e-3 * n(rng);
    camera.world_from_camera =
        Rigid3d(Eigen::Matrix3d(ExpSO3(Eigen::Vector3d(n(rng), n(rng), n(rng)))),
                Eigen::Vector3d(n(rng), n(rng), n(rng)) * 3);
    c.cameras.push_back(camera);
  }
  const std::string yaml = CalibrationToYaml(c);
  const Calibration back = ParseCalibrationYaml(yaml, "round.yaml");
  ExpectSameCalibration(c, back, 1e-12);
  Calibration again = back;
  for (int i = 0; i < 5; ++i) again = ParseCalibrationYaml(CalibrationToYaml(again), "again.yaml");
  ExpectSameCalibration(c, again, 1e-12);
  EXPECT_EQ(back.cameras[0].id, "cam: odd #0");
  EXPECT_EQ(back.cameras[0].serial, "100000");
}

TEST(CalibrationFile, WriteIsAtomicAndReadable) {
  test::TempDir dir;
  const Calibration c = ParseCalibrationYaml(kCalibration, kFile);
  const std::string path = dir.File("rig.yaml");
  WriteCalibrationFile(path, c);
  ExpectSameCalibration(c, ReadCalibrationFile(path), 1e-15);
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_EQ(entry.path().filename(), "rig.yaml");  // no temporary left behind
    ++files;
  }
  EXPECT_EQ(files, 1);
  // Into a directory that does not exist: an InputError, and nothing written.
  const std::string bad = dir.File("missing/rig.yaml");
  EXPECT_THROW(WriteCalibrationFile(bad, c), InputError);
  EXPECT_FALSE(std::filesystem::exists(bad));
  // Reading a missing file names it.
  try {
    ReadCalibrationFile(dir.File("absent.yaml"));
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir.File("absent.yaml"));
  }
  // Errors from a file name the file.
  const std::string broken = dir.File("broken.yaml");
  const std::string text = Edit("fx: 1100.0", "fx: -1100.0");
  test::WriteTextFile(broken, text);
  ExpectInputError([&] { ReadCalibrationFile(broken); }, broken, LineOf(text, "fx: -1100.0"),
                   {"camera 'cam01': fx must be > 0"});
}

// --- Bad input: the file, the line and the key words. ---

TEST(CalibrationFileErrors, RotationNotOrthonormal) {
  ExpectCalibrationError(
      Edit("[[1, 0, 0], [0, 0, 1], [0, -1, 0]]", "[[1, 0, 0], [0, 0, 1], [0, -1, 0.01]]"), "0.01]]",
      {"camera 'cam01'", "world_from_camera.rotation is not orthonormal"});
}

TEST(CalibrationFileErrors, RotationOfTheSecondCameraNamesIt) {
  const std::string text = Edit("        - [0, -1, 0]\n", "        - [0, -1.1, 0]\n");
  ExpectInputError([&] { ParseCalibrationYaml(text, kFile); }, kFile,
                   LineOf(text, "        - [0, 0, 1]"), {"camera 'cam02'", "not orthonormal"});
}

TEST(CalibrationFileErrors, RotationIsAReflection) {
  ExpectCalibrationError(
      Edit("[[1, 0, 0], [0, 0, 1], [0, -1, 0]]", "[[1, 0, 0], [0, 0, 1], [0, 1, 0]]"), "[0, 1, 0]]",
      {"camera 'cam01'", "determinant -1"});
}

TEST(CalibrationFileErrors, RotationShape) {
  ExpectCalibrationError(Edit("[[1, 0, 0], [0, 0, 1], [0, -1, 0]]", "[[1, 0, 0], [0, 0, 1]]"),
                         "[[1, 0, 0], [0, 0, 1]]",
                         {"'rotation' of 'world_from_camera' of camera 'cam01' has 2 rows"});
  ExpectCalibrationError(
      Edit("[[1, 0, 0], [0, 0, 1], [0, -1, 0]]", "[[1, 0, 0], [0, 0, 1], [0, -1]]"), "[0, -1]]",
      {"has 2 values; it needs 3"});
}

TEST(CalibrationFileErrors, NaNAndInfinityAnywhere) {
  ExpectCalibrationError(Edit("translation: [0, -3, 1.2]", "translation: [0, .nan, 1.2]"), ".nan",
                         {"is NaN"});
  ExpectCalibrationError(Edit("cx: 511.5", "cx: .inf"), "cx: .inf", {"'cx'", "is infinite"});
  ExpectCalibrationError(Edit("-0.002, 0.0005]", "-0.002, -.Inf]"), "-.Inf", {"is infinite"});
  ExpectCalibrationError(Edit("max: [1.5, 1.5, 2.0]", "max: [1.5, .NaN, 2.0]"), ".NaN", {"is NaN"});
  ExpectCalibrationError(Edit("frame_rate_hz: 30", "frame_rate_hz: .inf"), "frame_rate_hz",
                         {"frame_rate_hz", "is infinite"});
  ExpectCalibrationError(Edit("[1, 0, 0], [0, 0, 1]", "[1, 0, 0], [0, .nan, 1]"), ".nan",
                         {"is NaN"});
}

TEST(CalibrationFileErrors, ImageSize) {
  ExpectCalibrationError(Edit("image_size: [1024, 768]", "image_size: [1024, 0]"), "[1024, 0]",
                         {"camera 'cam01': image_size 1024 x 0 is not positive"});
  ExpectCalibrationError(Edit("image_size: [640, 480]", "image_size: [-640, 480]"), "[-640, 480]",
                         {"camera 'cam02'", "not positive"});
  ExpectCalibrationError(Edit("image_size: [1024, 768]", "image_size: [1024.5, 768]"), "1024.5",
                         {"must be an integer"});
  ExpectCalibrationError(Edit("image_size: [1024, 768]", "image_size: [1024]"), "[1024]",
                         {"has 1 values; it needs 2"});
}

TEST(CalibrationFileErrors, FocalLengths) {
  ExpectCalibrationError(Edit("fx: 1100.0", "fx: 0"), "fx: 0", {"camera 'cam01': fx must be > 0"});
  ExpectCalibrationError(Edit("      fy: 800", "      fy: -800"), "fy: -800",
                         {"camera 'cam02': fy must be > 0"});
}

TEST(CalibrationFileErrors, DuplicateCameraIds) {
  const std::string text = Edit("id: cam02", "id: cam01");
  ExpectInputError([&] { ParseCalibrationYaml(text, kFile); }, kFile,
                   LineOf(kCalibration, "id: cam02"),
                   {"duplicate camera id 'cam01'",
                    "first at line " + std::to_string(LineOf(kCalibration, "id: cam01"))});
}

TEST(CalibrationFileErrors, DistortionCount) {
  ExpectCalibrationError(
      Edit("[-0.1, 0.02, 0.001, -0.002, 0.0005]", "[-0.1, 0.02, 0.001, -0.002]"), "distortion",
      {"camera 'cam01': distortion has 4 values; it needs 5", "k1, k2, p1, p2, k3"});
  ExpectCalibrationError(Edit("distortion: [-0.1, 0.02, 0.001, -0.002, 0.0005]", "distortion: 0.1"),
                         "distortion", {"must be a list of 5 numbers"});
}

TEST(CalibrationFileErrors, UnknownKeys) {
  ExpectCalibrationError(
      Edit("    serial:", "    serail:"), "serail",
      {"unknown key 'serail' in camera 'cam01'", "did you mean 'serial'?",
       "valid keys: id, serial, image_size, intrinsics, distortion, world_from_camera"});
  ExpectCalibrationError(Edit("frame_rate_hz: 30", "frame_rate: 30"), "frame_rate",
                         {"unknown key 'frame_rate' in the file", "did you mean 'frame_rate_hz'?"});
  ExpectCalibrationError(Edit("cx: 511.5", "k1: 511.5"), "k1: 511.5",
                         {"unknown key 'k1'", "valid keys: fx, fy, cx, cy"});
  ExpectCalibrationError(Edit("      translation: [-3, 0, 1.5]", "      position: [-3, 0, 1.5]"),
                         "position",
                         {"unknown key 'position'", "valid keys: rotation, translation"});
  ExpectCalibrationError(Edit("  min: [-1.5", "  low: [-1.5"), "low:", {"unknown key 'low'"});
}

TEST(CalibrationFileErrors, UpAxis) {
  ExpectCalibrationError(Edit("up_axis: z", "up_axis: up"), "up_axis",
                         {"up_axis 'up' is not one of x, y, z, -x, -y, -z"});
  ExpectCalibrationError(Edit("up_axis: z", "up_axis: Z"), "up_axis", {"up_axis 'Z'"});
}

TEST(CalibrationFileErrors, VolumeMinAboveMax) {
  ExpectCalibrationError(Edit("max: [1.5, 1.5, 2.0]", "max: [1.5, -1.6, 2.0]"),
                         "max:", {"capture_volume min y = -1.5 is above max y = -1.6"});
  ExpectCalibrationError(Edit("  max: [1.5, 1.5, 2.0]\n", ""), "capture_volume",
                         {"'capture_volume' of the file has no 'max'"});
}

TEST(CalibrationFileErrors, MissingFields) {
  ExpectCalibrationError(
      Edit("    intrinsics: {fx: 1100.0, fy: 1105.5, cx: 511.5, cy: 383.5}\n", ""), "id: cam01",
      {"camera 'cam01' has no 'intrinsics'"});
  ExpectCalibrationError(
      Edit("{fx: 1100.0, fy: 1105.5, cx: 511.5, cy: 383.5}", "{fx: 1100.0, fy: 1105.5, cx: 511.5}"),
      "    intrinsics: {fx: 1100.0", {"'intrinsics' of camera 'cam01' has no 'cy'"});
  ExpectCalibrationError(Edit("  - id: cam02\n", "  - serial: x\n"), "serial: x",
                         {"camera 2 has no 'id'"});
  const std::string no_translation = Edit("      translation: [0, -3, 1.2]\n", "");
  ExpectInputError([&] { ParseCalibrationYaml(no_translation, kFile); }, kFile,
                   LineOf(no_translation, "rotation: [[1, 0, 0], [0, 0, 1]") - 1,
                   {"'world_from_camera' of camera 'cam01' has no 'translation'"});
  ExpectInputError(
      [] { ParseCalibrationYaml("format: mc.calibration\nformat_version: 1\n", kFile); }, kFile, 1,
      {"has no 'cameras'"});
  ExpectInputError(
      [] {
        ParseCalibrationYaml("format: mc.calibration\nformat_version: 1\ncameras: []\n", kFile);
      },
      kFile, 3, {"the calibration has no cameras"});
}

TEST(CalibrationFileErrors, WrongTypes) {
  ExpectCalibrationError(Edit("fx: 1100.0", "fx: 1100.0px"), "1100.0px",
                         {"'fx' of 'intrinsics' of camera 'cam01' must be a number"});
  ExpectCalibrationError(Edit("  - id: cam02", "  - id: [cam02]"), "[cam02]",
                         {"must be a text value"});
  const std::string map_not_list =
      kCalibration.substr(0, kCalibration.find("cameras:")) + "cameras: {id: cam01}\n";
  ExpectCalibrationError(map_not_list,
                         "cameras:", {"'cameras' of the file must be a list, not a mapping"});
}

TEST(CalibrationFileErrors, FormatAndVersion) {
  ExpectCalibrationError(Edit("format: mc.calibration", "format: mc.model"), "format: mc.model",
                         {"format is 'mc.model'", "'mc.calibration'"});
  ExpectCalibrationError(Edit("format_version: 1", "format_version: 2.0"), "format_version",
                         {"format_version 2.0 is newer than this reader", "1.x"});
  ExpectCalibrationError(Edit("format_version: 1", "format_version: 0.9"), "format_version",
                         {"older than any version"});
}

TEST(CalibrationFileErrors, SyntaxErrorAndDuplicateKey) {
  ExpectCalibrationError(Edit("translation: [0, -3, 1.2]", "translation: [0, -3, 1.2]]"), "1.2]]",
                         {"YAML syntax error"});
  ExpectCalibrationError(
      Edit("    serial: \"GV01\"\n", "    serial: \"GV01\"\n    serial: \"GV02\"\n"), "GV02",
      {"key 'serial' appears twice in camera 'cam01'"});
}

TEST(CalibrationFileErrors, DamagedFilesNeverCrash) {
  std::mt19937 rng(2024);
  const std::string alphabet = "[]{}:,-#&*!|>'\"% \n\t0123456789.eE-+infa";
  int refused = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const std::string text = test::DamageText(kCalibration, alphabet, 4, rng);
    try {
      const Calibration c = ParseCalibrationYaml(text, kFile);
      for (const Camera& camera : c.cameras) {
        EXPECT_GT(camera.intrinsics.fx, 0);
        EXPECT_TRUE(camera.world_from_camera.translation.allFinite());
      }
    } catch (const InputError& error) {
      ++refused;
      EXPECT_EQ(error.file(), kFile);
      EXPECT_EQ(error.place().rfind("line ", 0), 0u) << error.what();
    } catch (const std::exception& other) {
      ADD_FAILURE() << "not an InputError: " << other.what() << "\n" << text;
    }
  }
  EXPECT_GT(refused, 1000);
}

}  // namespace
}  // namespace mc
