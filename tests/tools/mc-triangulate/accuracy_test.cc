// Accuracy on the virtual studio (mc-synth, default studio10 rig, human41 with
// 40 markers, body occlusion): 3D error against an oracle that triangulates
// the truly corresponding blobs with the same refinement, ghosts and missed
// markers as mc-eval counts them (ScorePoints, 15 mm gate).

#include <gtest/gtest.h>

#include <cstdio>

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
  const Outcome o = RunStudio("--duration 10 --seed 11 --centroid-noise 0.05", options, "default");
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
      RunStudio("--duration 10 --seed 12 --centroid-noise 0.05 --ghosts 0.03 --merge-factor 2",
                options, "ghosts+merges");
  ASSERT_GT(o.mine.points, 10000);
  EXPECT_EQ(o.composition.centroids_reused, 0);
  EXPECT_LE(o.mine.ghost_rate, 0.005);
  EXPECT_LE(o.mine.missed_rate, o.oracle.missed_rate + 0.001);
  EXPECT_LE(o.mine.rms_mm, 1.1 * o.oracle.rms_mm);
}

}  // namespace
}  // namespace mc
