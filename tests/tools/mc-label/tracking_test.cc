// mc-label's tracking loop on virtual-studio trials scored against the truth:
// the targets of issue 9 (>= 99.9 % of the visible marker-frames labeled
// correctly, no swap longer than 3 frames) with body occlusion, 0.05 px
// centroid noise and 3 % ghost points.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/kinematics/model.h"
#include "core/util/error.h"
#include "formats/stage/points_file.h"
#include "formats/subject/model_file.h"
#include "tests/tools/mc-label/label_trial.h"

namespace mc {
namespace {

using test::LabelAndScore;
using test::ModelPath;
using test::TrialSpec;

TEST(LabelTracking, DefaultStartOnHuman41With40Markers) {
  test::TempDir dir;
  TrialSpec spec;
  test::SynthesizePoints(spec, dir, "t");
  LabelOptions options;
  options.start_mode = StartMode::kDefault;
  const test::LabeledTrial trial = LabelAndScore(dir, "t", ModelPath("human41"), "", options);
  const LabelScore& s = trial.score;
  std::printf("human41/40 default start: %s\n", test::Describe(s).c_str());
  ASSERT_GT(s.marker_frames, 0);
  EXPECT_GE(s.correct_rate, 0.999) << test::Describe(s);
  EXPECT_LE(s.swap_max_frames, 3);
  EXPECT_LT(s.rms_mm, 1.0);
  // The output carries the model, a tracking pose per frame, and the ghosts
  // among the unlabeled points.
  const Model model = ParseModelYaml(trial.labels.trial.model_yaml, "labels /model");
  EXPECT_EQ(model.num_markers(), 40);
  EXPECT_EQ(trial.labels.tracking_dof, model.num_dof());
  ASSERT_EQ(trial.labels.tracking_pose.size(),
            static_cast<size_t>(trial.labels.num_frames) * model.num_dof());
  EXPECT_TRUE(std::isfinite(trial.labels.tracking_pose[0]));
  EXPECT_GT(trial.labels.unlabeled_position.size(), 0u);
  EXPECT_EQ(s.wrong_unseen, 0);
}

}  // namespace
}  // namespace mc

namespace mc {
namespace {

struct Config {
  const char* model;
  int markers;
};

class LabelAutoStart : public ::testing::TestWithParam<Config> {};

// The targets on 40- and 20-marker sets of human41 and human115,
// started automatically.
TEST_P(LabelAutoStart, MeetsTheTargets) {
  const Config config = GetParam();
  test::TempDir dir;
  TrialSpec spec;
  spec.model = config.model;
  const std::string markers =
      (test::SourceDir() / "models" /
       (std::string(config.model) + ".markers" + std::to_string(config.markers) + ".yaml"))
          .string();
  spec.markers = markers;
  test::SynthesizePoints(spec, dir, "t");
  const test::LabeledTrial trial =
      LabelAndScore(dir, "t", ModelPath(config.model), markers, LabelOptions());
  const LabelScore& s = trial.score;
  std::printf("%s/%d auto start: %s\n", config.model, config.markers, test::Describe(s).c_str());
  ASSERT_GT(s.marker_frames, 0);
  EXPECT_GE(s.correct_rate, 0.999) << test::Describe(s);
  EXPECT_LE(s.swap_max_frames, 3);
  EXPECT_EQ(test::LabelsOnGhosts(trial.labels, dir.File("t.m3d.h5")), 0);
}

INSTANTIATE_TEST_SUITE_P(Models, LabelAutoStart,
                         ::testing::Values(Config{"human41", 40}, Config{"human41", 20},
                                           Config{"human115", 40}, Config{"human115", 20}),
                         [](const ::testing::TestParamInfo<Config>& info) {
                           return std::string(info.param.model) + "_" +
                                  std::to_string(info.param.markers);
                         });

// No T-pose: the trial begins mid-motion (walking and turning), 2.5 s in.
TEST(LabelTracking, AutoStartMidMotion) {
  test::TempDir dir;
  TrialSpec spec;
  spec.duration_s = 6;
  spec.seed = 7;
  test::SynthesizePoints(spec, dir, "t");
  test::EditTrial(dir.File("t.m3d.h5"), dir.File("t.input.m3d.h5"), 75,
                  [](int64_t, int) { return true; });
  const test::LabeledTrial trial = LabelAndScore(dir, "t", ModelPath("human41"), "");
  const LabelScore& s = trial.score;
  std::printf("human41/40 from frame 75: %s, %d start searches\n", test::Describe(s).c_str(),
              trial.summary.start_attempts);
  EXPECT_GE(s.correct_rate, 0.999) << test::Describe(s);
  EXPECT_LE(s.swap_max_frames, 3);
}

// No frame gives an accepted start (here: the left toe marker hidden
// throughout while every search must explain all 40 markers, as a crouched
// sprinter or a cloud of the system's own unlabeled trajectories keeps the
// real searches under their 60 %): tracking starts at the frame of the best
// search and labels backwards to the first frame; with a fallback that asks
// as much as an accepted start the trial is refused as before.
TEST(LabelTracking, StartsAtTheBestSearchWhenNoneIsAccepted) {
#if defined(__SANITIZE_ADDRESS__)
  // Every frame's search fails by design: 150 s there, 1.3 s in Release.
  GTEST_SKIP() << "skipped under the sanitizers (2.5 min); run in the Release build";
#endif
  test::TempDir dir;
  TrialSpec spec;
  spec.duration_s = 1.5;
  test::SynthesizePoints(spec, dir, "t");
  const int hidden = ReadModelFile(ModelPath("human41")).FindMarker("LTOE");
  ASSERT_GE(hidden, 0);
  test::EditTrial(dir.File("t.m3d.h5"), dir.File("t.input.m3d.h5"), 0,
                  [&](int64_t, int marker) { return marker != hidden; });
  LabelOptions options;
  options.start.min_fraction = 1.0;
  const test::LabeledTrial trial = LabelAndScore(dir, "t", ModelPath("human41"), "", options);
  std::printf("no start accepted, from frame %lld: %s\n",
              static_cast<long long>(trial.summary.fallback_start_frame),
              test::Describe(trial.score).c_str());
  EXPECT_EQ(trial.summary.starts, 1);
  EXPECT_GE(trial.summary.fallback_start_frame, 0);
  EXPECT_EQ(trial.summary.tracked_frames, trial.labels.num_frames);
  EXPECT_GE(trial.score.correct_rate, 0.999) << test::Describe(trial.score);
  EXPECT_LE(trial.score.swap_max_frames, 3);
  options.start.fallback_fraction = 1.0;
  EXPECT_THROW(LabelAndScore(dir, "t", ModelPath("human41"), "", options), InputError);
}

// A whole arm hidden for a second must not derail the rest: the other
// markers stay labeled, the arm's markers are carried by the pose while
// unseen and re-acquired after they return (measured: the shoulder at once,
// the rest 6 frames later, when the relabeling starts the hidden links from
// rest; tools/mc-label/README.md).
TEST(LabelTracking, HiddenArmDoesNotDerailTheRest) {
  test::TempDir dir;
  const Model model = ReadModelFile(ModelPath("human41"));
  constexpr int64_t kHideBegin = 40, kHideEnd = 70;  // 1 s at 30 Hz
  const std::vector<char> arm =
      test::SynthesizeHiddenLeftArm(dir, "t", model, kHideBegin, kHideEnd);
  const test::LabeledTrial trial = LabelAndScore(dir, "t", ModelPath("human41"), "");
  std::printf("left arm hidden 1 s: %s, re-acquired %lld\n", test::Describe(trial.score).c_str(),
              static_cast<long long>(trial.summary.reacquired));
  // The rest of the body: every point of a non-arm marker carries its label.
  const PointsData points = ReadPointsFile(dir.File("t.m3d.h5"));
  const TruthData truth = *ReadTruth(dir.File("t.m3d.h5"));
  std::vector<char> others(arm.size());
  for (size_t m = 0; m < arm.size(); ++m) others[m] = !arm[m];
  const test::ChosenMarkersScore rest =
      test::ScoreChosenMarkers(trial.labels, points, truth, others, 0, trial.labels.num_frames);
  std::printf("  the other markers: %lld of %lld points labeled correctly\n",
              static_cast<long long>(rest.correct), static_cast<long long>(rest.points));
  EXPECT_GE(rest.correct, 0.999 * rest.points);
  EXPECT_LE(trial.score.swap_max_frames, 3);
  // Every arm marker is labeled again, with the re-acquired flag, within 10
  // frames of its return, and correctly from then on (the whole-trial score).
  const LabelsData& labels = trial.labels;
  for (int m = 0; m < model.num_markers(); ++m) {
    if (!arm[m]) continue;
    bool flagged = false;
    for (int64_t t = kHideEnd; t < kHideEnd + 10; ++t) {
      flagged = flagged || (labels.flags[labels.Slot(t, m)] & kLabelReacquired) != 0;
    }
    EXPECT_TRUE(flagged) << model.marker(m).name;
  }
  EXPECT_GE(trial.score.correct_rate, 0.99) << test::Describe(trial.score);
}

// Real human motion (CMU 131, BVH) driving its own skeleton (96 DOF) with the
// 40-marker set, from the clip's first frame (an arbitrary pose).
TEST(LabelTracking, RealHumanMotionFromTheClipsFirstFrame) {
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_02.bvh");
  test::TempDir dir;
  const std::string model_path =
      test::SynthesizeOnBvhSkeleton(dir, "t", shared_path.string(), 40, 5);
  const test::LabeledTrial trial = LabelAndScore(dir, "t", model_path, "");
  const LabelScore& s = trial.score;
  std::printf("cmu_131_02 40 markers: %s\n", test::Describe(s).c_str());
  EXPECT_GE(s.correct_rate, 0.999) << test::Describe(s);
  EXPECT_LE(s.swap_max_frames, 3);
}

}  // namespace
}  // namespace mc

namespace mc {
namespace {

// Fast real motion (CMU 131_01: feet up to 250-300 mm per frame at 30 Hz,
// more than a foot's marker spacing) with the 40- and 20-marker sets: a
// foot's markers swap for a frame or two, and with 20 markers a hand's
// wrist/finger pair fits the IK either way; the swap check and the
// relabeling of a seed's link (pairs on the link exchanged) keep every swap
// short.
class LabelFastMotion : public ::testing::TestWithParam<int> {};

TEST_P(LabelFastMotion, SwapsStayShort) {
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_01.bvh");
  const int markers = GetParam();
  test::TempDir dir;
  const std::string model_path =
      test::SynthesizeOnBvhSkeleton(dir, "t", shared_path.string(), markers, 4);
  const test::LabeledTrial trial = LabelAndScore(dir, "t", model_path, "");
  const LabelScore& s = trial.score;
  std::printf("cmu_131_01 %d markers: %s, swaps fixed %lld, relabeled %lld\n", markers,
              test::Describe(s).c_str(), static_cast<long long>(trial.summary.swaps_fixed),
              static_cast<long long>(trial.summary.relabeled));
  // Measured (4 s): 40 markers 99.6 % (4746/4765; 4737 before the swap
  // check's exchanges were undone where they break a rigid link's fit),
  // 20 markers 99.45 % (2364/2377; 2363 before 52d8061), longest swaps 1 and
  // 2 frames; with the rewind 99.85 % (4758/4765) and 99.75 % (2371/2377),
  // longest swaps 0 and 1; the target (99.9 %) is not met yet
  // (tools/mc-label/README.md).
  EXPECT_GE(s.correct_rate, markers == 40 ? 0.998 : 0.997) << test::Describe(s);
  EXPECT_LE(s.swap_max_frames, 3);
  EXPECT_EQ(test::LabelsOnGhosts(trial.labels, dir.File("t.m3d.h5")), 0);
}

// Over 10 s the 20-marker clip kicks and punches faster than the gates
// follow: at frame 43 the right shank's marker took the toe's point, the leg
// was held at its last pose while it swung on (30-80 cm from its points by
// frame 47), and the right foot, later the right arm, stayed unlabeled for
// 8-12 frames at a time (96.6 %). The reach tries (a free point the hidden
// chain could reach from its labeled parent, tracker.h) find them again
// within 1-2 frames: 98.8 %, longest swap 2 frames. The rewind (rewind.h)
// labels the frames the forward pass still missed again backwards.
TEST(LabelFastMotion, FastLimbsAreReacquiredOverTenSeconds) {
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_01.bvh");
  test::TempDir dir;
  const std::string model_path =
      test::SynthesizeOnBvhSkeleton(dir, "t", shared_path.string(), 20, 10);
  const test::LabeledTrial trial = LabelAndScore(dir, "t", model_path, "");
  const LabelScore& s = trial.score;
  std::printf("cmu_131_01 20 markers, 10 s: %s\n", test::Describe(s).c_str());
  // Measured: forwards 98.83 % (mc-label 52d8061; 96.6 % at 0370efe), with
  // the rewind 99.59 %; the target (99.9 %) is not met: the right elbow
  // marker stays unlabeled for frames at a time, hand pairs swap for 2.
  EXPECT_GE(s.correct_rate, 0.995) << test::Describe(s);
  EXPECT_LE(s.swap_max_frames, 3);
  EXPECT_EQ(test::LabelsOnGhosts(trial.labels, dir.File("t.m3d.h5")), 0);
  // The forward pass alone, for what the rewind adds (another half minute
  // under the sanitizers, where the labeling above covers the code paths).
  if (test::kSanitized) return;
  LabelOptions forward_only;
  forward_only.rewind = false;
  const test::LabeledTrial forward = LabelAndScore(dir, "t", model_path, "", forward_only);
  std::printf("  forward pass only: %s\n", test::Describe(forward.score).c_str());
  EXPECT_GE(forward.score.correct_rate, 0.988) << test::Describe(forward.score);
  EXPECT_GT(s.correct, forward.score.correct + 30);
}

INSTANTIATE_TEST_SUITE_P(Cmu131_01, LabelFastMotion, ::testing::Values(40, 20),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return std::to_string(info.param) + "_markers";
                         });

}  // namespace
}  // namespace mc
