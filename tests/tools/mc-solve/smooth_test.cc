// mc-solve --smooth on virtual-studio trials: the batch refinement must give
// lower joint-angle error than the per-frame solve on noisy labels (scored
// against mc-synth's truth with mc-eval's pose scoring), keep the marker fit,
// not depend on the thread count, and leave frames without a pose alone.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "core/kinematics/model.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/pose_file.h"
#include "formats/stage/provenance.h"
#include "formats/stage/truth.h"
#include "formats/subject/model_file.h"
#include "tests/support/test_support.h"
#include "tools/mc-eval/score_pose.h"
#include "tools/mc-solve/solve.h"
#include "tools/mc-synth/synth.h"

namespace mc {
namespace {

// A virtual-studio labels file: `model` with its 40 markers, body occlusion,
// `noise_m` label noise per coordinate.
void Synthesize(const std::string& model, double duration_s, double noise_m,
                const std::string& labels_path) {
  SynthOptions synth;
  synth.model = model;
  synth.markers = (test::SourceDir() / "models" / (model + ".markers40.yaml")).string();
  synth.duration_s = duration_s;
  synth.studio.label_noise_m = noise_m;
  synth.studio.body_occlusion = true;
  synth.labels_path = labels_path;
  synth.threads = 2;
  RunSynth(synth);
}

SolveSummary Solve(const std::string& in, const std::string& out, bool smooth, int threads = 2) {
  SolveOptions options;
  options.input_path = in;
  options.output_path = out;
  options.threads = threads;
  options.smooth = smooth;
  options.command_line = "mc-solve " + in + " -o " + out + (smooth ? " --smooth" : "");
  return RunSolve(options);
}

PoseScore Score(const std::string& pose_path, const std::string& labels_path) {
  const PoseData pose = ReadPoseFile(pose_path);
  const Model model = ParseModelYaml(pose.trial.model_yaml, pose_path);
  return ScorePose(pose, model, *ReadTruth(labels_path));
}

class SmoothModelTest : public ::testing::TestWithParam<const char*> {};

TEST_P(SmoothModelTest, LowerJointErrorThanPerFrameOnNoisyLabels) {
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5");
  Synthesize(GetParam(), 4.0, 0.001, labels);
  const SolveSummary per_frame = Solve(labels, dir.File("frame.pose.h5"), false);
  const SolveSummary smoothed = Solve(labels, dir.File("smooth.pose.h5"), true);
  const PoseScore a = Score(dir.File("frame.pose.h5"), labels);
  const PoseScore b = Score(dir.File("smooth.pose.h5"), labels);
  std::printf(
      "[ figures  ] %s, 40 markers, 1 mm label noise: joint angle RMS per-frame %.3f deg, "
      "--smooth %.3f deg (x%.2f); root %.3f -> %.3f mm; residual %.3f -> %.3f mm; "
      "%lld windows, %lld iterations\n",
      GetParam(), a.angle_rms_deg, b.angle_rms_deg, b.angle_rms_deg / a.angle_rms_deg,
      a.root_rms_mm, b.root_rms_mm, a.residual_rms_mm, b.residual_rms_mm,
      static_cast<long long>(smoothed.smooth.windows),
      static_cast<long long>(smoothed.smooth.iterations));
  EXPECT_FALSE(per_frame.smoothed);
  ASSERT_TRUE(smoothed.smoothed);
  EXPECT_EQ(smoothed.smooth.frames, smoothed.frames);
  EXPECT_EQ(b.scored_frames, a.scored_frames);
  // Measured ~0.55-0.6x on these models; the bound leaves room for seeds.
  EXPECT_LT(b.angle_rms_deg, 0.8 * a.angle_rms_deg);
  EXPECT_LT(b.angle_max_deg, a.angle_max_deg);
  EXPECT_LT(b.root_rms_mm, a.root_rms_mm);
  // The fit gives up a little of the noise it had absorbed, no more.
  EXPECT_GT(b.residual_rms_mm, 0.5);
  EXPECT_LT(b.residual_rms_mm, 1.15 * a.residual_rms_mm);
  EXPECT_LT(smoothed.smooth.final_cost, smoothed.smooth.initial_cost);
}

INSTANTIATE_TEST_SUITE_P(Models, SmoothModelTest, ::testing::Values("human20", "human41"));

// Windows are fixed by the frame numbers, so threads do not change the output;
// the residuals written are those of the smoothed poses.
TEST(SmoothTest, ThreadCountDoesNotChangeTheOutput) {
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5");
  Synthesize("human20", 5.0, 0.001, labels);  // 150 frames: 3 windows
  Solve(labels, dir.File("one.pose.h5"), true, 1);
  Solve(labels, dir.File("two.pose.h5"), true, 2);
  const PoseData one = ReadPoseFile(dir.File("one.pose.h5"));
  const PoseData two = ReadPoseFile(dir.File("two.pose.h5"));
  ASSERT_EQ(one.q.size(), two.q.size());
  EXPECT_EQ(0, std::memcmp(one.q.data(), two.q.data(), one.q.size() * sizeof(double)));
  EXPECT_EQ(one.status, two.status);
  EXPECT_EQ(0, std::memcmp(one.residual_rms_m.data(), two.residual_rms_m.data(),
                           one.residual_rms_m.size() * sizeof(float)));
  const Provenance provenance = ReadProvenance(dir.File("one.pose.h5"));
  EXPECT_NE(provenance.command_line.find("--smooth"), std::string::npos);
}

// Frames without a pose (no markers at the start of the trial: failed, NaN)
// stay NaN; the rest is smoothed around them.
TEST(SmoothTest, FramesWithoutPoseAreLeftAlone) {
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5"), gappy = dir.File("gap.labels.h5");
  Synthesize("human20", 3.0, 0.001, labels);
  LabelsData data = ReadLabelsFile(labels);
  const int M = data.num_markers();
  for (int t = 0; t < 5; ++t) {
    for (int m = 0; m < M; ++m) {
      for (int k = 0; k < 3; ++k) data.position[3 * data.Slot(t, m) + k] = NAN;
      data.flags[data.Slot(t, m)] = 0;
    }
  }
  Provenance provenance;
  provenance.creator = "smooth_test";
  const TruthData truth = *ReadTruth(labels);
  WriteLabelsFile(gappy, data, provenance, &truth);
  const SolveSummary summary = Solve(gappy, dir.File("t.pose.h5"), true);
  const PoseData pose = ReadPoseFile(dir.File("t.pose.h5"));
  const int dof = pose.num_coordinates();
  EXPECT_EQ(summary.smooth.frames, pose.num_frames - 5);
  for (int t = 0; t < pose.num_frames; ++t) {
    for (int i = 0; i < dof; ++i) {
      EXPECT_EQ(std::isnan(pose.q[t * dof + i]), t < 5) << "frame " << t;
    }
    if (t >= 5) {
      EXPECT_LT(pose.residual_max_m[t], 0.006f) << "frame " << t;
    }
  }
}

TEST(SmoothCliTest, RunsAndRejectsBadOptions) {
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5");
  Synthesize("human20", 1.0, 0.001, labels);
  const std::string tool = test::ToolPath("mc-solve");
  const test::CommandResult ok =
      test::RunCommand(tool + " " + labels + " -o " + dir.File("a.pose.h5") + " --smooth");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.err.find("--smooth:"), std::string::npos) << ok.err;
  for (const char* bad : {"--smooth-window 2", "--smooth-rotation-accel-rad-s2 0",
                          "--smooth-noise-mm -1", "--smooth-iterations 0"}) {
    const test::CommandResult result =
        test::RunCommand(tool + " " + labels + " -o " + dir.File("b.pose.h5") + " --smooth " + bad);
    EXPECT_EQ(result.exit_code, 2) << bad << ": " << result.err;
  }
}

}  // namespace
}  // namespace mc
