// `mc-calibrate cameras` on bad input: too few wand sightings (the cameras and
// their counts are named), a wand never found (wrong wand file), a degenerate
// wave on one plane, and the tool's exit codes with no output left behind.

#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "core/util/error.h"
#include "formats/calibration/calibration_file.h"
#include "formats/calibration/wand_file.h"
#include "formats/stage/centroids_file.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"
#include "tools/mc-calibrate/wand_calibration.h"
#include "tools/mc-synth/synth.h"

namespace mc {
namespace {

std::string StudioPath() { return (test::SourceDir() / "models/studio10.yaml").string(); }

std::string WriteWand(const test::TempDir& dir, double middle_m) {
  Wand wand;
  wand.marker_position_m = {0, middle_m, 0.5};
  const std::string path = dir.File("wand" + std::to_string(middle_m) + ".yaml");
  test::WriteTextFile(path, WandToYaml(wand));
  return path;
}

std::string SynthWave(const test::TempDir& dir, const std::string& wand, double seconds) {
  SynthOptions synth;
  synth.wand = wand;
  synth.duration_s = seconds;
  synth.studio.seed = 31;
  synth.centroids_path = dir.File("wave" + std::to_string(seconds) + ".c2d.h5");
  RunSynth(synth);
  return synth.centroids_path;
}

CalibrateCamerasOptions Options(const test::TempDir& dir, const std::string& trial,
                                const std::string& wand) {
  CalibrateCamerasOptions options;
  options.wand_trial_path = trial;
  options.wand_path = wand;
  options.intrinsics_path = StudioPath();
  options.output_path = dir.File("studio.yaml");
  return options;
}

TEST(CamerasBadInput, TooFewSightingsNameTheCamerasAndCounts) {
  test::TempDir dir;
  const std::string wand = WriteWand(dir, 0.2);
  const std::string trial = SynthWave(dir, wand, 1.0);  // 30 frames
  const InputError e =
      test::ExpectInputError([&] { RunCalibrateCameras(Options(dir, trial, wand)); });
  EXPECT_EQ(e.file(), trial);
  EXPECT_CONTAINS(e.problem(), "too few wand sightings");
  EXPECT_CONTAINS(e.problem(), "cam01 (");
  EXPECT_CONTAINS(e.problem(), "at least 50");
  EXPECT_FALSE(std::filesystem::exists(dir.File("studio.yaml")));
}

TEST(CamerasBadInput, AWandThatDoesNotMatchIsNeverFound) {
  test::TempDir dir;
  const std::string trial = SynthWave(dir, WriteWand(dir, 0.2), 3.0);
  // The same trial read with a wand whose middle marker sits at 10 %, not 40 %.
  const std::string other = WriteWand(dir, 0.05);
  const InputError e =
      test::ExpectInputError([&] { RunCalibrateCameras(Options(dir, trial, other)); });
  EXPECT_EQ(e.file(), trial);
  EXPECT_CONTAINS(e.problem(), "never found");
  EXPECT_CONTAINS(e.remedy(), "wand file");
}

// A wand that stays on the plane z = 1 m, seen by the true studio.
std::string PlanarWave(const test::TempDir& dir) {
  const Calibration rig = ReadCalibrationFile(StudioPath());
  CentroidsData data;
  const int frames = 300;
  data.trial.frame_rate_hz = 30;
  for (int f = 0; f < frames; ++f) data.trial.frame_index.push_back(f);
  for (const Camera& camera : rig.cameras) {
    data.camera_ids.push_back(camera.id);
    data.image_sizes.push_back({camera.width, camera.height});
  }
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uniform(-1, 1);
  data.offsets.push_back(0);
  for (int f = 0; f < frames; ++f) {
    const Eigen::Vector3d first(1.2 * uniform(rng), 1.2 * uniform(rng), 1.0);
    const double angle = M_PI * uniform(rng);
    const Eigen::Vector3d axis(std::cos(angle), std::sin(angle), 0);
    for (const Camera& camera : rig.cameras) {
      for (double s : {0.0, 0.2, 0.5}) {
        Eigen::Vector2d pixel;
        if (!ProjectToPixel(camera, first + s * axis, &pixel) || !camera.InImage(pixel)) continue;
        Centroid c;
        c.x = static_cast<float>(pixel.x());
        c.y = static_cast<float>(pixel.y());
        c.radius = 2;
        c.area = 12;
        c.roundness = 1;
        data.centroids.push_back(c);
      }
      data.offsets.push_back(static_cast<int64_t>(data.centroids.size()));
      data.status.push_back(static_cast<uint8_t>(FrameStatus::kOk));
    }
  }
  const std::string path = dir.File("planar.c2d.h5");
  Provenance provenance;
  provenance.creator = "cameras_bad_input_test";
  WriteCentroidsFile(path, data, provenance);
  return path;
}

TEST(CamerasBadInput, APlanarWaveIsDegenerate) {
  test::TempDir dir;
  const std::string trial = PlanarWave(dir);
  const InputError e = test::ExpectInputError(
      [&] { RunCalibrateCameras(Options(dir, trial, WriteWand(dir, 0.2))); });
  EXPECT_EQ(e.file(), trial);
  EXPECT_CONTAINS(e.problem(), "degenerate");
  EXPECT_CONTAINS(e.remedy(), "not only in one plane");
  EXPECT_FALSE(std::filesystem::exists(dir.File("studio.yaml")));
}

TEST(CamerasBadInput, TheToolExitsOneOnBadDataAndTwoOnUsage) {
  const std::string tool = test::ToolPath("mc-calibrate");
  if (!std::filesystem::exists(tool)) GTEST_SKIP() << tool << " is not built";
  test::TempDir dir;
  const std::string wand = WriteWand(dir, 0.2);
  const std::string out = dir.File("studio.yaml");
  test::CommandResult r = test::RunCommand(tool + " cameras --wand " + wand + " " +
                                           dir.File("absent.c2d.h5") + " -o " + out);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "absent.c2d.h5");
  EXPECT_FALSE(std::filesystem::exists(out));
  r = test::RunCommand(tool + " cameras " + dir.File("absent.c2d.h5") + " -o " + out);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_CONTAINS(r.err, "--wand");
}

}  // namespace
}  // namespace mc
