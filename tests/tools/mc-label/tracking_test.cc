// mc-label's tracking loop on virtual-studio trials scored against the truth:
// the targets of issue 9 (>= 99.9 % of the visible marker-frames labeled
// correctly, no swap longer than 3 frames) with body occlusion, 0.05 px
// centroid noise and 3 % ghost points.

#include <gtest/gtest.h>

#include <cmath>

#include "core/kinematics/model.h"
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
