// Two-marker wands (`format: mc.wand` with two markers: only their distance
// is known). mc-synth waves a 500 mm two-marker wand through the default
// studio with 0.05 px centroid noise; the calibration starts from intrinsics
// 2 % off and no extrinsics, exactly as the three-marker accuracy test
// (cameras_wand_accuracy_test.cc), and is held to the targets after
// the same similarity alignment (no floor trial: the world frame is a
// convention). Ghost blobs make camera-frames with more than two blobs: they
// must be skipped and counted, never mistaken for the wand.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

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

TEST(CamerasTwoMarkerWand, DefaultStudioFromATwoMarkerWave) {
  test::TempDir dir;
  const std::string wand_path = dir.File("wand2.yaml");
  test::WriteTextFile(wand_path, WandToYaml(Wand::TwoMarker(0.5)));
  const Calibration truth =
      ReadCalibrationFile((test::SourceDir() / "models/studio10.yaml").string());
  const std::string initial_path = dir.File("initial.yaml");
  WriteCalibrationFile(initial_path, test::PerturbedIntrinsics(truth));

  SynthOptions synth;
  synth.wand = wand_path;
  synth.duration_s = 40;
  synth.studio.centroid_noise_px = kNoisePx;
  synth.studio.ghost_rate = 0.05;  // a ghost in ~10 % of the camera-frames
  synth.studio.seed = 41;
  synth.centroids_path = dir.File("wave2.c2d.h5");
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
  std::printf("%s\n", summary.report.Report().c_str());
  const Calibration recovered = ReadCalibrationFile(options.output_path);
  ASSERT_EQ(recovered.cameras.size(), truth.cameras.size());

  const test::Similarity gauge = test::AlignGauge(recovered, truth);
  const double scale = gauge.scale;
  const test::CameraErrors e = test::WorstCameraErrors(test::Aligned(recovered, gauge), truth);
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
