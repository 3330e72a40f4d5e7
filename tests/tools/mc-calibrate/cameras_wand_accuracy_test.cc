// Accuracy of `mc-calibrate cameras` on the virtual studio: mc-synth waves the
// default wand through the default studio (studio10) with 0.05 px centroid
// noise; the calibration starts from intrinsics 2 % off (focal x 1.02, the
// principal point moved by ~10 px, no distortion) and no extrinsics. Without a
// floor trial the world frame is a convention, so the recovered cameras are
// compared after the similarity transform that best maps their centres onto
// the true ones (rotation: chordal mean of the
// orientation differences; scale and translation: least squares on the centres). Then
// mc-triangulate, given the recovered (aligned) calibration, must reconstruct a human trial as
// accurately as with the true one.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "formats/calibration/calibration_file.h"
#include "formats/calibration/floor_file.h"
#include "formats/calibration/wand_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/truth.h"
#include "tests/support/test_support.h"
#include "tests/tools/mc-calibrate/calibration_comparison.h"
#include "tools/mc-calibrate/wand_calibration.h"
#include "tools/mc-eval/score_points.h"
#include "tools/mc-synth/synth.h"

namespace mc {
namespace {

constexpr double kNoisePx = 0.05;

Calibration TrueRig() {
  return ReadCalibrationFile((test::SourceDir() / "models/studio10.yaml").string());
}

TEST(CamerasWandAccuracy, DefaultStudioFromAWandWave) {
  test::TempDir dir;
  const std::string wand_path = dir.File("wand.yaml");
  test::WriteTextFile(wand_path, WandToYaml(Wand()));
  const Calibration truth = TrueRig();
  const std::string initial_path = dir.File("initial.yaml");
  WriteCalibrationFile(initial_path, test::PerturbedIntrinsics(truth));

  SynthOptions synth;
  synth.wand = wand_path;
  synth.duration_s = 40;
  synth.studio.centroid_noise_px = kNoisePx;
  synth.studio.seed = 21;
  synth.centroids_path = dir.File("wave.c2d.h5");
  synth.threads = 2;
  RunSynth(synth);

  CalibrateCamerasOptions options;
  options.wand_trial_path = synth.centroids_path;
  options.wand_path = wand_path;
  options.intrinsics_path = initial_path;
  options.output_path = dir.File("studio.yaml");
  options.report_path = dir.File("report.json");
  options.threads = 2;
  const CalibrateCamerasSummary summary = RunCalibrateCameras(options);
  const Calibration recovered = ReadCalibrationFile(options.output_path);
  ASSERT_EQ(recovered.cameras.size(), truth.cameras.size());
  EXPECT_TRUE(std::filesystem::exists(options.report_path));

  const test::Similarity s = test::AlignGauge(recovered, truth);
  const Calibration aligned = test::Aligned(recovered, s);
  for (size_t c = 0; c < truth.cameras.size(); ++c)
    ASSERT_EQ(aligned.cameras[c].id, truth.cameras[c].id);
  const test::CameraErrors e = test::WorstCameraErrors(aligned, truth);
  const double rms_per_axis = summary.report.rms_px / std::sqrt(2.0);
  std::printf(
      "[wand] scale %.6f; worst camera centre %.3f mm, orientation %.5f deg, focal %.4f %%, "
      "principal point %.3f px; reprojection RMS %.4f px per axis (noise %.3f); wand length "
      "mean %.4f mm SD %.4f mm\n",
      s.scale, e.centre_mm, e.angle_deg, 100 * e.focal, e.principal_point_px, rms_per_axis,
      kNoisePx, summary.report.wand_length_mean_mm, summary.report.wand_length_sd_mm);
  EXPECT_NEAR(s.scale, 1.0, 1e-3);  // the wand sets the scale
  EXPECT_LT(e.centre_mm, 1.0);
  EXPECT_LT(e.angle_deg, 0.01);
  EXPECT_LT(e.focal, 0.001);
  EXPECT_LT(rms_per_axis, 1.2 * kNoisePx);
  EXPECT_LT(summary.report.wand_length_sd_mm, 0.3);
  EXPECT_NEAR(summary.report.wand_length_mean_mm, 500, 0.3);

  // With a floor trial (an L-frame lying still for 1 s) the world frame is
  // the studio's own: no alignment needed.
  const std::string floor_frame = (test::SourceDir() / "tools/mc-calibrate/lframe.yaml").string();
  SynthOptions floor_synth;
  floor_synth.static_markers = floor_frame;
  floor_synth.duration_s = 1;
  floor_synth.studio.centroid_noise_px = kNoisePx;
  floor_synth.studio.seed = 23;
  floor_synth.centroids_path = dir.File("floor.c2d.h5");
  RunSynth(floor_synth);
  CalibrateCamerasOptions with_floor = options;
  with_floor.floor_trial_path = floor_synth.centroids_path;
  with_floor.floor_frame_path = floor_frame;
  with_floor.output_path = dir.File("studio_floor.yaml");
  with_floor.report_path.clear();
  const CalibrateCamerasSummary floor_summary = RunCalibrateCameras(with_floor);
  EXPECT_EQ(floor_summary.floor.markers_matched, 4);
  const Calibration floored = ReadCalibrationFile(with_floor.output_path);
  const test::CameraErrors floor_e = test::WorstCameraErrors(floored, truth);
  std::printf(
      "[floor] L-frame fit RMS %.3f mm; without alignment: worst camera centre %.3f mm, "
      "orientation %.4f deg\n",
      floor_summary.floor.fit_rms_mm, floor_e.centre_mm, floor_e.angle_deg);
  EXPECT_LT(floor_summary.floor.fit_rms_mm, 0.5);
  EXPECT_LT(floor_e.centre_mm, 1.5);
  EXPECT_LT(floor_e.angle_deg, 0.03);
  // The capture volume written is where 3+ cameras see: on the floor, holding
  // the wand's whole path and the studio's walking area, short of the cameras.
  std::printf("[floor] %s\n", floor_summary.volume.Describe().c_str());
  ASSERT_TRUE(floored.has_capture_volume);
  EXPECT_EQ(floored.volume_min.z(), 0.0);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LE(floored.volume_min[k], floor_summary.volume.wand_min[k]) << k;
    EXPECT_GE(floored.volume_max[k], floor_summary.volume.wand_max[k]) << k;
  }
  EXPECT_LE(floored.volume_min.head<2>().maxCoeff(), -1.5);
  EXPECT_GE(floored.volume_max.head<2>().minCoeff(), 1.5);
  EXPECT_GE(floored.volume_max.z(), 2.0);
  for (const Camera& camera : truth.cameras) {
    const Eigen::Vector3d centre = camera.CenterInWorld();
    const bool camera_inside = (centre.array() > floored.volume_min.array()).all() &&
                               (centre.array() < floored.volume_max.array()).all();
    EXPECT_FALSE(camera_inside) << camera.id << " lies inside the volume";
  }

  // mc-triangulate with the recovered calibration: as accurate as the truth.
  const std::string triangulate = test::ToolPath("mc-triangulate");
  if (!std::filesystem::exists(triangulate)) {
    GTEST_SKIP() << triangulate << " is not built: the triangulation half of this test needs it";
  }
  Calibration aligned_with_volume = aligned;  // mc-triangulate bounds points by the volume
  aligned_with_volume.has_capture_volume = truth.has_capture_volume;
  aligned_with_volume.volume_min = truth.volume_min;
  aligned_with_volume.volume_max = truth.volume_max;
  WriteCalibrationFile(dir.File("aligned.yaml"), aligned_with_volume);
  SynthOptions subject;
  subject.duration_s = 3;
  subject.studio.centroid_noise_px = kNoisePx;
  subject.studio.seed = 22;
  subject.centroids_path = dir.File("human.c2d.h5");
  subject.threads = 2;
  RunSynth(subject);
  const std::optional<TruthData> human_truth = ReadTruth(subject.centroids_path);
  ASSERT_TRUE(human_truth.has_value());
  PointScore scores[2];
  const std::string calibrations[2] = {dir.File("aligned.yaml"),
                                       (test::SourceDir() / "models/studio10.yaml").string()};
  for (int i = 0; i < 2; ++i) {
    const std::string points = dir.File("human" + std::to_string(i) + ".m3d.h5");
    const test::CommandResult r =
        test::RunCommand(triangulate + " -q --threads 2 " + subject.centroids_path + " --calib " +
                         calibrations[i] + " -o " + points);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    scores[i] = ScorePoints(ReadPointsFile(points), *human_truth, 0.015);
  }
  std::printf(
      "[wand] mc-triangulate, recovered calibration: rms %.4f mm, missed %.4f %%, ghosts %.4f %%; "
      "true calibration: rms %.4f mm, missed %.4f %%, ghosts %.4f %%\n",
      scores[0].rms_mm, 100 * scores[0].missed_rate, 100 * scores[0].ghost_rate, scores[1].rms_mm,
      100 * scores[1].missed_rate, 100 * scores[1].ghost_rate);
  EXPECT_LT(scores[0].rms_mm, 1.1 * scores[1].rms_mm + 0.01);
  EXPECT_LT(scores[0].missed_rate, scores[1].missed_rate + 0.001);
  EXPECT_LT(scores[0].ghost_rate, scores[1].ghost_rate + 0.001);
}

}  // namespace
}  // namespace mc
