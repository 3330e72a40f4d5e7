// Two-marker wands (`format: mc.wand` with two markers: only their distance
// is known). mc-synth waves a 500 mm two-marker wand through the default
// studio with 0.05 px centroid noise; the calibration starts from intrinsics
// 2 % off and no extrinsics, exactly as the three-marker accuracy test
// (cameras_wand_accuracy_test.cc), and is held to the targets after
// the same similarity alignment (no floor trial: the world frame is a
// convention). Ghost blobs make camera-frames with more than two blobs: they
// must be skipped and counted, never mistaken for the wand.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>

#include "core/util/error.h"
#include "formats/calibration/calibration_file.h"
#include "formats/calibration/wand_file.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"
#include "tools/mc-calibrate/wand_calibration.h"
#include "tools/mc-synth/synth.h"

namespace mc {
namespace {

constexpr double kNoisePx = 0.05;

TEST(CamerasTwoMarkerWand, WandFilesWithTwoMarkers) {
  const Wand wand = ParseWandYaml(
      "format: mc.wand\nformat_version: 1\nmarkers:\n  - {name: tip, position: 0.1}\n"
      "  - {name: tail, position: 0.6}\n",
      "two.yaml");
  EXPECT_EQ(wand.marker_count, 2);
  EXPECT_EQ(wand.marker_names[1], "tail");
  EXPECT_NEAR(wand.length_m(), 0.5, 1e-12);
  const Wand again = ParseWandYaml(WandToYaml(wand), "again.yaml");
  EXPECT_EQ(again.marker_count, 2);
  EXPECT_NEAR(again.length_m(), 0.5, 1e-12);
  EXPECT_EQ(Wand::TwoMarker(0.25).length_m(), 0.25);
  const InputError four = test::ExpectInputError([] {
    ParseWandYaml(
        "format: mc.wand\nformat_version: 1\nmarkers:\n  - {name: a, position: 0}\n"
        "  - {name: b, position: 0.1}\n  - {name: c, position: 0.3}\n  - {name: d, "
        "position: 0.5}\n",
        "four.yaml");
  });
  EXPECT_CONTAINS(four.problem(), "it needs 2 or 3");
  const InputError one = test::ExpectInputError([] {
    ParseWandYaml("format: mc.wand\nformat_version: 1\nmarkers:\n  - {name: a, position: 0}\n",
                  "one.yaml");
  });
  EXPECT_CONTAINS(one.problem(), "1 markers");
}

// recovered world -> true world: rotation (chordal mean of the orientation
// differences), then scale and translation by least squares on the centres.
Calibration AlignedToTruth(const Calibration& recovered, const Calibration& truth,
                           double* scale_out) {
  const size_t C = truth.cameras.size();
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (size_t c = 0; c < C; ++c) {
    sum += truth.cameras[c].world_from_camera.RotationMatrix() *
           recovered.cameras[c].world_from_camera.RotationMatrix().transpose();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() > 0 ? 1 : -1;
  const Eigen::Matrix3d rotation = svd.matrixU() * d * svd.matrixV().transpose();
  Eigen::Vector3d mean_from = Eigen::Vector3d::Zero(), mean_to = Eigen::Vector3d::Zero();
  for (size_t c = 0; c < C; ++c) {
    mean_from += rotation * recovered.cameras[c].CenterInWorld();
    mean_to += truth.cameras[c].CenterInWorld();
  }
  mean_from /= C;
  mean_to /= C;
  double numerator = 0, denominator = 0;
  for (size_t c = 0; c < C; ++c) {
    const Eigen::Vector3d a = rotation * recovered.cameras[c].CenterInWorld() - mean_from;
    numerator += a.dot(truth.cameras[c].CenterInWorld() - mean_to);
    denominator += a.squaredNorm();
  }
  const double scale = numerator / denominator;
  *scale_out = scale;
  Calibration aligned = recovered;
  for (Camera& camera : aligned.cameras) {
    camera.world_from_camera =
        Rigid3d(Eigen::Quaterniond(rotation * camera.world_from_camera.RotationMatrix()),
                scale * (rotation * camera.world_from_camera.translation - mean_from) + mean_to);
  }
  return aligned;
}

struct Errors {
  double centre_mm = 0, angle_deg = 0, focal = 0;
};

Errors WorstErrors(const Calibration& aligned, const Calibration& truth) {
  Errors e;
  for (size_t c = 0; c < truth.cameras.size(); ++c) {
    const Camera& t = truth.cameras[c];
    const Camera& a = aligned.cameras[c];
    e.centre_mm = std::max(e.centre_mm, 1000 * (a.CenterInWorld() - t.CenterInWorld()).norm());
    e.angle_deg = std::max(
        e.angle_deg,
        a.world_from_camera.rotation.angularDistance(t.world_from_camera.rotation) * 180 / M_PI);
    e.focal = std::max({e.focal, std::abs(a.intrinsics.fx / t.intrinsics.fx - 1),
                        std::abs(a.intrinsics.fy / t.intrinsics.fy - 1)});
  }
  return e;
}

TEST(CamerasTwoMarkerWand, DefaultStudioFromATwoMarkerWave) {
  test::TempDir dir;
  const std::string wand_path = dir.File("wand2.yaml");
  test::WriteTextFile(wand_path, WandToYaml(Wand::TwoMarker(0.5)));
  const Calibration truth =
      ReadCalibrationFile((test::SourceDir() / "models/studio10.yaml").string());
  Calibration initial = truth;
  for (size_t c = 0; c < initial.cameras.size(); ++c) {
    CameraIntrinsics& k = initial.cameras[c].intrinsics;
    k.fx *= 1.02;
    k.fy *= 1.02;
    k.cx += (c % 2 ? 10 : -10);
    k.cy += (c % 3 ? 8 : -8);
    k.k1 = k.k2 = k.p1 = k.p2 = k.k3 = 0;
    initial.cameras[c].world_from_camera = Rigid3d();
  }
  const std::string initial_path = dir.File("initial.yaml");
  WriteCalibrationFile(initial_path, initial);

  SynthOptions synth;
  synth.wand = wand_path;
  synth.duration_s = 40;
  synth.studio.centroid_noise_px = kNoisePx;
  synth.studio.ghost_rate = 0.05;  // a ghost in ~10 % of the camera-frames
  synth.studio.seed = 41;
  synth.centroids_path = dir.File("wave2.c2d.h5");
  synth.threads = 2;
  RunSynth(synth);

  CameraCalibrationOptions options;
  options.wand_trial_path = synth.centroids_path;
  options.wand_path = wand_path;
  options.intrinsics_path = initial_path;
  options.output_path = dir.File("studio.yaml");
  options.report_path = dir.File("report.json");
  options.threads = 2;
  const CameraCalibrationSummary summary = RunCameraCalibration(options);
  std::printf("%s\n", summary.report.Text().c_str());
  const Calibration recovered = ReadCalibrationFile(options.output_path);
  ASSERT_EQ(recovered.cameras.size(), truth.cameras.size());

  double scale = 0;
  const Errors e = WorstErrors(AlignedToTruth(recovered, truth, &scale), truth);
  const double rms_per_axis = summary.report.rms_px / std::sqrt(2.0);
  int64_t crowded = 0, ambiguous = 0, samples = 0;
  for (const CameraReport& r : summary.report.cameras) {
    crowded += r.crowded;
    ambiguous += r.ambiguous_ends;
    samples += r.samples;
  }
  std::printf(
      "[two-marker wand] scale %.6f; worst camera centre %.3f mm, orientation %.5f deg, focal "
      "%.4f %%; reprojection RMS %.4f px per axis (noise %.3f); wand length mean %.4f mm SD "
      "%.4f mm; %lld crowded camera-frames skipped, %lld sightings with ambiguous ends, %lld "
      "samples\n",
      scale, e.centre_mm, e.angle_deg, 100 * e.focal, rms_per_axis, kNoisePx,
      summary.report.wand_length_mean_mm, summary.report.wand_length_sd_mm,
      static_cast<long long>(crowded), static_cast<long long>(ambiguous),
      static_cast<long long>(samples));
  EXPECT_TRUE(summary.report.two_marker_wand);
  EXPECT_GT(crowded, 500);        // the ghosts' camera-frames, skipped and counted
  EXPECT_NEAR(scale, 1.0, 1e-3);  // the wand's length alone sets the scale
  EXPECT_LT(e.centre_mm, 1.0);
  EXPECT_LT(e.angle_deg, 0.01);
  EXPECT_LT(e.focal, 0.001);
  EXPECT_LT(rms_per_axis, 1.2 * kNoisePx);
  EXPECT_LT(summary.report.wand_length_sd_mm, 0.3);
  EXPECT_NEAR(summary.report.wand_length_mean_mm, 500, 0.3);
  // Wrongly matched ends would reproject tens of px off and be dropped.
  EXPECT_LT(summary.report.adjustment.outliers, samples / 200);
}

}  // namespace
}  // namespace mc
