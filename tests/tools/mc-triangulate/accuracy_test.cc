// Accuracy on the virtual studio (mc-synth, default studio10 rig, human41 with
// 40 markers, body occlusion): 3D error against an oracle that triangulates
// the truly corresponding blobs with the same refinement, ghosts and missed
// markers as mc-eval counts them (ScorePoints, 15 mm gate).

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "tests/tools/mc-triangulate/synth_trial.h"

namespace mc {
namespace {

constexpr double kGateM = 0.015;

struct Outcome {
  PointScore mine, oracle, studio;
  test::Composition composition;
};

Outcome RunStudio(const std::string& synth_flags, const TriangulateOptions& options,
                  const char* label) {
  Outcome outcome;
  test::SynthTrial trial;
  test::MakeSynthTrial(synth_flags, &trial);
  if (::testing::Test::HasFatalFailure()) return outcome;
  TriangulateSummary summary;
  const PointsData mine =
      TriangulateCentroids(trial.centroids, trial.calibration, options, &summary);
  outcome.mine = ScorePoints(mine, trial.truth, kGateM);
  outcome.oracle = ScorePoints(test::OraclePoints(trial, options.min_cameras), trial.truth, kGateM);
  outcome.studio = ScorePoints(ReadPointsFile(trial.studio_points), trial.truth, kGateM);
  outcome.composition = test::CompositionOf(mine, trial);
  std::printf(
      "[%s] mc-triangulate: %lld points, rms %.4f mm, max %.3f mm, ghosts %lld (%.4f %%), "
      "missed %lld (%.4f %%)\n"
      "[%s] oracle (refined): rms %.4f mm, max %.3f mm, missed %lld (%.4f %%); "
      "mc-synth's oracle (linear): rms %.4f mm\n"
      "[%s] points taking merged blobs %lld, ghost blobs %lld, blobs of two markers %lld\n%s\n",
      label, static_cast<long long>(outcome.mine.points), outcome.mine.rms_mm, outcome.mine.max_mm,
      static_cast<long long>(outcome.mine.ghosts), 100 * outcome.mine.ghost_rate,
      static_cast<long long>(outcome.mine.missed), 100 * outcome.mine.missed_rate, label,
      outcome.oracle.rms_mm, outcome.oracle.max_mm, static_cast<long long>(outcome.oracle.missed),
      100 * outcome.oracle.missed_rate, outcome.studio.rms_mm, label,
      static_cast<long long>(outcome.composition.with_merged_blob),
      static_cast<long long>(outcome.composition.with_ghost_blob),
      static_cast<long long>(outcome.composition.mixed_markers), summary.Report().c_str());
  return outcome;
}

TEST(TriangulateAccuracy, DefaultStudioComesWithinTenPercentOfTheOracle) {
  TriangulateOptions options;  // the defaults
  options.threads = 2;
  const Outcome o =
      RunStudio("--duration-s 10 --seed 11 --centroid-noise-px 0.05", options, "default");
  ASSERT_GT(o.mine.points, 10000);
  EXPECT_EQ(o.composition.centroids_reused, 0);
  EXPECT_LE(o.mine.rms_mm, 1.1 * o.oracle.rms_mm);
  EXPECT_LE(o.mine.ghost_rate, 0.001);
  EXPECT_LE(o.mine.missed_rate, o.oracle.missed_rate + 0.001);
}

TEST(TriangulateAccuracy, GhostBlobsAndMergedMarkersMakeFewGhostPoints) {
  TriangulateOptions options;
  options.threads = 2;
  const Outcome o =
      RunStudio("--duration-s 10 --seed 12 --centroid-noise-px 0.05 --ghosts 0.03 --merge-factor 2",
                options, "ghosts+merges");
  ASSERT_GT(o.mine.points, 10000);
  EXPECT_EQ(o.composition.centroids_reused, 0);
  EXPECT_LE(o.mine.ghost_rate, 0.005);
  EXPECT_LE(o.mine.missed_rate, o.oracle.missed_rate + 0.001);
  EXPECT_LE(o.mine.rms_mm, 1.1 * o.oracle.rms_mm);
}

// Marker-frames the truth puts outside [lo, hi] that at least `min_views`
// cameras see alone (a blob of that marker only).
int64_t TrulyOutside(const test::SynthTrial& trial, const Eigen::Vector3d& lo,
                     const Eigen::Vector3d& hi, int min_views) {
  const int M = trial.truth.num_markers(), C = trial.centroids.num_cameras();
  int64_t count = 0;
  std::vector<int> views(M);
  for (int64_t f = 0; f < trial.centroids.num_frames(); ++f) {
    std::fill(views.begin(), views.end(), 0);
    for (int c = 0; c < C; ++c) {
      std::vector<bool> seen(M, false);
      const IndexRange range = trial.centroids.Indices(f, c);
      for (int64_t i = range.begin; i < range.end; ++i) {
        const int m = trial.truth.centroid_marker[i];
        if (m >= 0 && !seen[m]) {
          seen[m] = true;
          ++views[m];
        }
      }
    }
    for (int m = 0; m < M; ++m) {
      const double* x = &trial.truth.marker_position[(f * M + m) * 3];
      const Eigen::Vector3d p(x[0], x[1], x[2]);
      const bool inside = (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
      if (!inside && views[m] >= min_views) ++count;
    }
  }
  return count;
}

TEST(TriangulateVolume, ASubjectLeavingTheVolumeIsCountedAndWarnedAbout) {
  test::SynthTrial trial;
  test::MakeSynthTrial(
      "--duration-s 4 --seed 31 --motion walk --centroid-noise-px 0.05 --ghosts 0.01", &trial);
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  TriangulateOptions options;
  options.threads = 2;
  // A box whose x max cuts through the walking circle (radius 0.6 m).
  options.volume_mode = VolumeMode::kGiven;
  options.volume_min = Eigen::Vector3d(-1.5, -1.5, 0);
  options.volume_max = Eigen::Vector3d(0.2, 1.5, 2.0);
  TriangulateSummary summary;
  const PointsData points =
      TriangulateCentroids(trial.centroids, trial.calibration, options, &summary);
  const int64_t truly_outside =
      TrulyOutside(trial, options.volume_min, options.volume_max, kOutsideMinRays);
  std::printf("outside the box: %lld counted, %lld marker-frames truly outside (3+ views)\n%s\n",
              static_cast<long long>(summary.outside_volume), static_cast<long long>(truly_outside),
              summary.Report().c_str());
  ASSERT_GT(truly_outside, 500);
  EXPECT_NEAR(static_cast<double>(summary.outside_volume), static_cast<double>(truly_outside),
              0.02 * truly_outside);
  EXPECT_GT(summary.OutsideShare(), kOutsideWarnShare);
  const std::string warning = summary.VolumeWarning();
  EXPECT_NE(warning.find(std::to_string(summary.outside_volume) + " points lay outside"),
            std::string::npos)
      << warning;
  EXPECT_NE(warning.find("--volume none"), std::string::npos) << warning;
  EXPECT_GT(summary.outside_max.x(), 0.2);
  EXPECT_LT(summary.outside_min.x(), 0.9);  // a walk of 0.6 m radius, a body's width beyond
  // Per frame in the file, adding up to the summary.
  ASSERT_EQ(static_cast<int64_t>(points.outside_volume.size()), points.num_frames());
  int64_t sum = 0;
  for (int32_t n : points.outside_volume) sum += n;
  EXPECT_EQ(sum, summary.outside_volume);

  // The studio's own volume holds the walk: nothing dropped, no warning.
  options.volume_mode = VolumeMode::kCalibration;
  TriangulationParams params = options.Params(trial.calibration);
  ASSERT_TRUE(params.has_volume);
  TriangulateCentroids(trial.centroids, trial.calibration, options, &summary);
  EXPECT_EQ(TrulyOutside(trial, params.volume_min, params.volume_max, kOutsideMinRays), 0);
  EXPECT_LE(summary.outside_volume, 2);  // stray blobs meeting outside by chance
  EXPECT_EQ(summary.VolumeWarning(), "");
}

}  // namespace
}  // namespace mc
