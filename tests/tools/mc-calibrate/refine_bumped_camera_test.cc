// `mc-calibrate cameras --refine`: the default studio is calibrated once (a
// wand wave and an L-frame floor trial, so that the calibration sits in the
// studio's own world frame); then one camera is bumped in the virtual studio
// (1 cm and 0.5 deg), a new wand wave is rendered, and the calibration is
// refined from the old one. The bumped camera must be recovered as a fresh
// calibration would recover it and be named as moved, the others not.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/util/error.h"
#include "formats/calibration/calibration_file.h"
#include "formats/calibration/wand_file.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"
#include "tests/tools/mc-calibrate/calibration_comparison.h"
#include "tools/mc-calibrate/wand_calibration.h"
#include "tools/mc-synth/synth.h"

namespace mc {
namespace {

constexpr double kNoisePx = 0.05;
constexpr int kBumped = 3;

using test::AngleDeg;
using test::CentreErrorMm;

std::string Synthesize(const test::TempDir& dir, const std::string& name, const std::string& rig,
                       const std::string& wand, const std::string& floor, double duration_s,
                       uint64_t seed) {
  SynthOptions synth;
  synth.rig = rig;
  synth.wand = wand;
  synth.static_markers = floor;
  synth.duration_s = duration_s;
  synth.studio.centroid_noise_px = kNoisePx;
  synth.studio.seed = seed;
  synth.centroids_path = dir.File(name);
  synth.threads = 2;
  RunSynth(synth);
  return synth.centroids_path;
}

TEST(RefineBumpedCamera, RecoversAndNamesTheBumpedCameraOnly) {
  test::TempDir dir;
  const std::string wand = dir.File("wand.yaml");
  test::WriteTextFile(wand, WandToYaml(Wand()));
  const std::string studio10 = (test::SourceDir() / "models/studio10.yaml").string();
  const std::string lframe = (test::SourceDir() / "tools/mc-calibrate/lframe.yaml").string();
  const Calibration truth = ReadCalibrationFile(studio10);

  // The first calibration: from the true intrinsics (its subject is the refine).
  CalibrateCamerasOptions first;
  first.wand_trial_path = Synthesize(dir, "wave.c2d.h5", studio10, wand, "", 20, 31);
  first.floor_trial_path = Synthesize(dir, "floor.c2d.h5", studio10, "", lframe, 1, 32);
  first.floor_frame_path = lframe;
  first.wand_path = wand;
  first.intrinsics_path = studio10;
  first.output_path = dir.File("studio.yaml");
  first.threads = 2;
  RunCalibrateCameras(first);
  const Calibration old_calibration = ReadCalibrationFile(first.output_path);

  // Bump one camera: 1 cm sideways and 0.5 deg about an oblique axis.
  Calibration bumped = truth;
  Camera& camera = bumped.cameras[kBumped];
  camera.world_from_camera.translation += Eigen::Vector3d(0.006, -0.008, 0);
  camera.world_from_camera.rotation =
      (Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d(1, 2, 0.5).normalized()) *
       camera.world_from_camera.rotation)
          .normalized();
  const std::string bumped_path = dir.File("bumped.yaml");
  WriteCalibrationFile(bumped_path, bumped);

  CalibrateCamerasOptions refine;
  refine.wand_trial_path = Synthesize(dir, "wave2.c2d.h5", bumped_path, wand, "", 20, 33);
  refine.wand_path = wand;
  refine.refine_path = first.output_path;
  refine.output_path = dir.File("refined.yaml");
  refine.report_path = dir.File("refined.json");
  refine.threads = 2;
  const CalibrateCamerasSummary summary = RunCalibrateCameras(refine);
  const Calibration refined = ReadCalibrationFile(refine.output_path);
  ASSERT_EQ(refined.cameras.size(), truth.cameras.size());
  std::printf("%s\n", summary.report.Report().c_str());

  const CameraMoves& moves = summary.report.moves;
  ASSERT_TRUE(summary.report.refined);
  ASSERT_EQ(moves.cameras.size(), truth.cameras.size());
  double worst_old_mm = 0, worst_old_deg = 0, worst_refined_mm = 0, worst_refined_deg = 0;
  for (size_t c = 0; c < truth.cameras.size(); ++c) {
    SCOPED_TRACE(truth.cameras[c].id);
    EXPECT_EQ(moves.cameras[c].id, truth.cameras[c].id);
    EXPECT_EQ(moves.cameras[c].moved, static_cast<int>(c) == kBumped);
    // Both calibrations against their studio, in the floor's world frame.
    worst_old_mm =
        std::max(worst_old_mm, CentreErrorMm(old_calibration.cameras[c], truth.cameras[c]));
    worst_old_deg = std::max(worst_old_deg, AngleDeg(old_calibration.cameras[c], truth.cameras[c]));
    worst_refined_mm =
        std::max(worst_refined_mm, CentreErrorMm(refined.cameras[c], bumped.cameras[c]));
    worst_refined_deg =
        std::max(worst_refined_deg, AngleDeg(refined.cameras[c], bumped.cameras[c]));
  }
  const CameraMove& move = moves.cameras[kBumped];
  const double bumped_mm = CentreErrorMm(refined.cameras[kBumped], bumped.cameras[kBumped]);
  const double bumped_deg = AngleDeg(refined.cameras[kBumped], bumped.cameras[kBumped]);
  std::printf(
      "[refine] first calibration vs truth: worst %.3f mm, %.4f deg; refined vs bumped studio: "
      "worst %.3f mm, %.4f deg; bumped camera %.3f mm, %.4f deg off; its move reported as "
      "%.2f mm, %.3f deg (true 10 mm, 0.5 deg)\n",
      worst_old_mm, worst_old_deg, worst_refined_mm, worst_refined_deg, bumped_mm, bumped_deg,
      move.shift_mm, move.rotation_deg);
  EXPECT_NEAR(move.shift_mm, 10, 1.5);  // both calibrations' errors add up
  EXPECT_NEAR(move.rotation_deg, 0.5, 0.03);
  // The refined studio is as close to the bumped studio as the first
  // calibration was to the original (plus a margin for the new wave's noise).
  EXPECT_LT(worst_refined_mm, std::max(1.5, 1.5 * worst_old_mm));
  EXPECT_LT(worst_refined_deg, std::max(0.03, 1.5 * worst_old_deg));
  EXPECT_LT(summary.report.rms_px / std::sqrt(2.0), 1.2 * kNoisePx);
  // The warning names the moved camera, and only it.
  int moved_warnings = 0;
  for (const std::string& w : summary.report.warnings) {
    if (w.find(" moved: ") == std::string::npos) continue;
    ++moved_warnings;
    EXPECT_CONTAINS(w, "camera " + truth.cameras[kBumped].id + " moved");
  }
  EXPECT_EQ(moved_warnings, 1);
  EXPECT_CONTAINS(summary.report.Json(), "\"moved\": true");

  // Refusals: --refine with --floor, a calibration without a trial camera.
  CalibrateCamerasOptions with_floor = refine;
  with_floor.floor_trial_path = first.floor_trial_path;
  with_floor.floor_frame_path = lframe;
  EXPECT_THROW(RunCalibrateCameras(with_floor), UsageError);
  Calibration fewer = old_calibration;
  fewer.cameras.erase(fewer.cameras.begin() + 5);
  const std::string fewer_path = dir.File("fewer.yaml");
  WriteCalibrationFile(fewer_path, fewer);
  CalibrateCamerasOptions missing = refine;
  missing.refine_path = fewer_path;
  missing.output_path = dir.File("missing.yaml");
  const InputError error = test::ExpectInputError([&] { RunCalibrateCameras(missing); });
  EXPECT_EQ(error.file(), fewer_path);
  EXPECT_CONTAINS(error.problem(), "no camera '" + truth.cameras[5].id + "'");
  EXPECT_FALSE(std::filesystem::exists(missing.output_path));
}

}  // namespace
}  // namespace mc
