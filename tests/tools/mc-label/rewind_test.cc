// The rewind (pipeline/labeling/rewind.h): windows the forward pass tracked
// poorly are labeled again backwards and merged frame by frame.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/util/options_check.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/truth.h"
#include "formats/subject/model_file.h"
#include "pipeline/labeling/label.h"
#include "pipeline/labeling/rewind.h"
#include "tests/tools/mc-label/label_trial.h"

namespace mc {
namespace {

using test::ModelPath;

// Whether some frame has one point under two labels.
bool SomePointLabeledTwice(const LabelsData& labels) {
  for (int t = 0; t < labels.num_frames; ++t) {
    std::vector<int32_t> taken;
    for (int m = 0; m < labels.num_markers(); ++m) {
      const int32_t p = labels.point_index[labels.Slot(t, m)];
      if (p < 0) continue;
      for (int32_t q : taken) {
        if (q == p) return true;
      }
      taken.push_back(p);
    }
  }
  return false;
}

// A whole arm hidden for a second comes back while the tracker carries it
// in the pose it was hidden in: forwards, its shoulder is re-acquired at
// once and some of the other six markers a few frames later (their points
// far from the held arm; 6 frames before the reach tries, 1-2 since). Their
// points can be followed back from there, so the rewind labels those frames
// from the side where the arm is labeled.
TEST(LabelRewind, LabelsTheFramesBeforeALateReacquisition) {
  test::TempDir dir;
  const Model model = ReadModelFile(ModelPath("human41"));
  constexpr int64_t kHideBegin = 40, kHideEnd = 70;  // 1 s at 30 Hz
  const std::vector<char> arm =
      test::SynthesizeHiddenLeftArm(dir, "t", model, kHideBegin, kHideEnd);
  const PointsData points = ReadPointsFile(dir.File("t.m3d.h5"));
  const TruthData truth = *ReadTruth(dir.File("t.m3d.h5"));

  LabelOptions no_rewind;
  no_rewind.rewind = false;
  const test::LabeledTrial before = LabelAndScore(dir, "t", ModelPath("human41"), "", no_rewind);
  const test::LabeledTrial after = LabelAndScore(dir, "t", ModelPath("human41"), "");
  const test::ChosenMarkersScore arm_before =
      test::ScoreChosenMarkers(before.labels, points, truth, arm, kHideEnd, kHideEnd + 15);
  const test::ChosenMarkersScore arm_after =
      test::ScoreChosenMarkers(after.labels, points, truth, arm, kHideEnd, kHideEnd + 15);
  std::printf(
      "arm back from hiding, 15 frames: %lld / %lld correct without the rewind, %lld with "
      "(rewind: %d windows, %lld frames run, %lld relabeled)\n  without: %s\n  with:    %s\n",
      static_cast<long long>(arm_before.correct), static_cast<long long>(arm_before.points),
      static_cast<long long>(arm_after.correct), after.summary.rewind_windows,
      static_cast<long long>(after.summary.rewind_frames_run),
      static_cast<long long>(after.summary.rewind_frames_relabeled),
      test::Describe(before.score).c_str(), test::Describe(after.score).c_str());

  // The trial shows what the rewind is for: forwards the arm comes back late
  // (measured: 101 of 105 correct; 69 before the forward pass's reach tries).
  ASSERT_LT(arm_before.correct, arm_before.points);
  EXPECT_EQ(before.summary.rewind_frames_relabeled, 0);
  // With it, the arm is labeled from its return on (measured: 105 of 105).
  EXPECT_EQ(arm_after.correct, arm_after.points);
  EXPECT_GT(after.summary.rewind_frames_relabeled, 0);
  EXPECT_GT(after.score.correct, before.score.correct) << test::Describe(after.score);
  EXPECT_LE(after.score.wrong, before.score.wrong);
  EXPECT_LE(after.score.swap_max_frames, 3);
  // No new ghost labels (a lone marker of the hidden arm may take one
  // forwards, tools/mc-label/README.md).
  const int64_t ghosts_before = test::LabelsOnGhosts(before.labels, dir.File("t.m3d.h5"));
  EXPECT_LE(test::LabelsOnGhosts(after.labels, dir.File("t.m3d.h5")), ghosts_before);
  EXPECT_FALSE(SomePointLabeledTwice(after.labels));
  // The re-acquired flag keeps its forward meaning in the frames the rewind
  // changed: each arm marker is flagged once, at its first frame back.
  for (int m = 0; m < model.num_markers(); ++m) {
    if (!arm[m]) continue;
    int flagged = 0;
    for (int64_t t = kHideEnd; t < kHideEnd + 15; ++t) {
      flagged += (after.labels.flags[after.labels.Slot(t, m)] & kLabelReacquired) != 0;
    }
    EXPECT_EQ(flagged, 1) << model.marker(m).name;
  }
}

// The evaluation value that merges two passes' labels of one frame.
TEST(LabelRewind, EvaluationPrefersMoreLabelsThenAClearlyLowerResidual) {
  EXPECT_TRUE(Rewinder::FirstIsBetter(20, 0.002, 19, 0.0005));
  EXPECT_FALSE(Rewinder::FirstIsBetter(19, 0.0005, 20, 0.002));
  EXPECT_TRUE(Rewinder::FirstIsBetter(20, 0.0004, 20, 0.0012));
  // Within a factor of two the labeling already kept stays (ambiguous
  // pairs on ball joints fit either way).
  EXPECT_FALSE(Rewinder::FirstIsBetter(20, 0.0003, 20, 0.0004));
  EXPECT_FALSE(Rewinder::FirstIsBetter(0, std::nan(""), 0, std::nan("")));
}

TEST(LabelRewind, OptionsNameTheBrokenField) {
  RewindOptions options;
  options.Validate();
  options.agree_frames = 0;
  try {
    options.Validate();
    FAIL() << "agree_frames 0 accepted";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("RewindOptions.agree_frames"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace mc
