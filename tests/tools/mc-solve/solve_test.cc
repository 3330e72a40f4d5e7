// mc-solve on virtual-studio trials (mc-synth in-process): exact labels give
// the true pose, 1 mm noise a small joint error, the truth is never read, gaps
// and bad input are handled.

#include "tools/mc-solve/solve.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "core/kinematics/kinematics.h"
#include "core/kinematics/marker_ik.h"
#include "core/kinematics/model.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/pose_file.h"
#include "formats/stage/truth.h"
#include "formats/subject/model_file.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"
#include "tools/mc-eval/score_pose.h"
#include "tools/mc-synth/motion.h"
#include "tools/mc-synth/synth.h"

namespace mc {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string MarkerSet(const std::string& model, int count) {
  return (test::SourceDir() / "models" / (model + ".markers" + std::to_string(count) + ".yaml"))
      .string();
}

// A virtual-studio labels file: `model` with its 40 markers, no occlusion
// unless asked, `noise_m` label noise.
void Synthesize(const std::string& model, double duration_s, double noise_m, bool occlusion,
                const std::string& labels_path) {
  SynthOptions synth;
  synth.model = model;
  synth.markers = MarkerSet(model, 40);
  synth.duration_s = duration_s;
  synth.studio.label_noise_m = noise_m;
  synth.studio.body_occlusion = occlusion;
  synth.labels_path = labels_path;
  synth.threads = 2;
  RunSynth(synth);
}

SolveSummary Solve(const std::string& in, const std::string& out, double prior_weight = 1e-4,
                   int threads = 2, int max_iterations = 20) {
  SolveOptions options;
  options.input_path = in;
  options.output_path = out;
  options.prior_weight = prior_weight;
  options.threads = threads;
  options.max_iterations = max_iterations;
  options.command_line = "mc-solve " + in + " -o " + out;
  return RunSolve(options);
}

// Largest angle (deg) between the true and the solved world orientation of
// the links carrying at least two markers (those of `only` when not empty,
// else all but those of `except`), over all frames.
double SegmentErrorDeg(const Model& model, const PoseData& pose, const TruthData& truth,
                       const std::vector<std::string>& only = {},
                       const std::vector<std::string>& except = {}, double* rms_deg = nullptr) {
  double sum_squares = 0;
  int64_t count_angles = 0;
  auto listed = [](const std::vector<std::string>& names, const std::string& name) {
    return std::find(names.begin(), names.end(), name) != names.end();
  };
  std::vector<int> count(model.num_links(), 0);
  for (const Marker& marker : model.markers()) ++count[marker.link];
  KinematicsData solved(model), real(model);
  double worst = 0;
  for (int t = 0; t < pose.num_frames; ++t) {
    const Eigen::Map<const Eigen::VectorXd> q(pose.q.data() + t * model.num_dof(), model.num_dof());
    const Eigen::Map<const Eigen::VectorXd> q_true(truth.q.data() + t * model.num_dof(),
                                                   model.num_dof());
    ForwardKinematics(model, q, &solved);
    ForwardKinematics(model, q_true, &real);
    for (int l = 0; l < model.num_links(); ++l) {
      const std::string& name = model.link(l).name;
      if (count[l] < 2 || (!only.empty() && !listed(only, name)) || listed(except, name)) continue;
      const Eigen::AngleAxisd delta(real.world_from_link_rotation[l].transpose() *
                                    solved.world_from_link_rotation[l]);
      const double deg = std::abs(delta.angle()) * 180 / kPi;
      worst = std::max(worst, deg);
      sum_squares += deg * deg;
      ++count_angles;
    }
  }
  if (rms_deg != nullptr) *rms_deg = std::sqrt(sum_squares / std::max<int64_t>(1, count_angles));
  return worst;
}

class SolveModelTest : public ::testing::TestWithParam<const char*> {};

TEST_P(SolveModelTest, ExactLabelsGiveTheTruePose) {
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5"), out = dir.File("t.pose.h5");
  Synthesize(GetParam(), 3.0, 0.0, /*occlusion=*/false, labels);
  // Without a prior human115's redundant chains (lumbar, neck, shoulder
  // girdles) are nearly singular and Levenberg-Marquardt crawls along them:
  // give it the iterations (core/kinematics/README.md).
  const bool big = std::string(GetParam()) == "human115";
  const SolveSummary summary =
      Solve(labels, out, /*prior_weight=*/1e-10, /*threads=*/2, big ? 200 : 20);
  const PoseData pose = ReadPoseFile(out);
  const TruthData truth = *ReadTruth(labels);
  const Model model = ParseModelYaml(pose.trial.model_yaml, out);
  ASSERT_EQ(pose.num_frames, truth.num_frames);
  EXPECT_EQ(summary.failed, 0);
  EXPECT_EQ(summary.too_few_markers, 0);
  EXPECT_GE(summary.converged, pose.num_frames - 1);
  for (int t = 0; t < pose.num_frames; ++t) {
    EXPECT_LT(pose.residual_max_m[t], 1e-5f) << "frame " << t;
    EXPECT_EQ(pose.status[t] & kPoseFailed, 0u) << "frame " << t;
  }
  for (float r : pose.marker_residual_m) EXPECT_LT(r, 1e-5f);
  const PoseScore score = ScorePose(pose, model, truth);
  EXPECT_EQ(score.scored_frames, pose.num_frames);
  if (model.num_dof() < 100) {
    // Every DOF of these models is observable with 40 markers.
    for (const JointScore& joint : score.joints) {
      EXPECT_LT(joint.max_deg, 0.01) << GetParam() << " " << joint.name;
    }
    EXPECT_LT(score.root_max_mm, 0.01);
  }
  // Segments with two or more markers. In human115 spine2 (T10, STRN) and
  // chest (C7, CLAV) sit above the lumbar chain spine-spine1-spine2, whose
  // 9 DOF show only as spine2's pose: observable in theory, but so weakly
  // that the solver stops (residual < 0.01 mm) up to ~0.25 deg off there.
  const std::vector<std::string> weak =
      big ? std::vector<std::string>{"spine2", "chest"} : std::vector<std::string>{};
  EXPECT_LT(SegmentErrorDeg(model, pose, truth, {}, weak), 0.01) << GetParam();
  if (big) {
    EXPECT_LT(SegmentErrorDeg(model, pose, truth, weak), 0.5);
  }
}

TEST_P(SolveModelTest, OneMillimetreNoise) {
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5"), out = dir.File("t.pose.h5");
  Synthesize(GetParam(), 10.0, 0.001, /*occlusion=*/true, labels);
  const SolveSummary summary = Solve(labels, out);
  const PoseData pose = ReadPoseFile(out);
  const TruthData truth = *ReadTruth(labels);
  const Model model = ParseModelYaml(pose.trial.model_yaml, out);
  const PoseScore score = ScorePose(pose, model, truth);
  double segment_rms_deg = 0;
  const double segment_max_deg = SegmentErrorDeg(model, pose, truth, {}, {}, &segment_rms_deg);
  std::printf(
      "[ figures  ] %s, 40 markers, 1 mm label noise, occlusion: joint angle RMS %.3f deg "
      "(max %.2f), segments with 2+ markers RMS %.3f deg (max %.2f), root %.2f mm RMS, "
      "residual %.3f mm RMS; %lld/%lld converged, %lld failed, %lld recovered, "
      "iterations median %.0f p99 %.0f\n",
      GetParam(), score.angle_rms_deg, score.angle_max_deg, segment_rms_deg, segment_max_deg,
      score.root_rms_mm, score.residual_rms_mm, static_cast<long long>(summary.converged),
      static_cast<long long>(summary.frames), static_cast<long long>(summary.failed),
      static_cast<long long>(summary.recovered), summary.median_iterations, summary.p99_iterations);
  RecordProperty("joint_angle_rms_deg", std::to_string(score.angle_rms_deg));
  EXPECT_EQ(summary.failed, 0);
  // 1 mm per axis is ~1.7 mm per marker; the fit absorbs some of it.
  EXPECT_GT(score.residual_rms_mm, 0.5);
  EXPECT_LT(score.residual_rms_mm, 2.0);
  EXPECT_LT(score.root_rms_mm, 5.0);
  // Fingers and other unobservable joints of human115 are held, not fitted.
  EXPECT_LT(score.angle_rms_deg, model.num_dof() < 100 ? 3.0 : 10.0);
  EXPECT_LT(segment_rms_deg, 2.0);
}

INSTANTIATE_TEST_SUITE_P(Models, SolveModelTest,
                         ::testing::Values("human20", "human34", "human41", "human115"));

// The per-frame solve of mc-solve's defaults (prior 1e-4 towards the previous
// frame) stops at the optimum of its cost, also on human115's redundant
// chains, and on this stretch of motion that optimum is unique: a very tight
// Newton solve from the solution and one from the true pose end on the same
// markers. bench/solve_bench and bench/simbody/simbody_bench measure the
// same over 600 / 300 frames (tools/mc-solve/README.md, "human115 at
// 10 um"). Measured here: at most 0.8 um from the optimum, the two optima
// within 0.0001 um.
TEST(SolveTest, Human115PerFrameSolvesReachTheirUniqueOptimum) {
  Model model = ReadModelFile((test::SourceDir() / "models" / "human115.yaml").string());
  ReadMarkerSetFile(MarkerSet("human115", 40), &model);
  ProceduralMotionOptions motion;
  motion.duration_s = test::kSanitized ? 0.5 : 3.0;
  const Eigen::MatrixXd truth = ProceduralMotion(model, motion);
  MarkerIkOptions options;  // mc-solve's: prior 1e-4, 20 iterations
  MarkerIkOptions tight;    // the same cost, solved to rounding
  tight.step_tolerance = 1e-12;
  tight.cost_tolerance = 1e-15;
  tight.max_iterations = 2000;
  tight.second_order = true;
  MarkerIkWorkspace workspace(model), tight_workspace(model);
  MarkerIkSummary summary, tight_summary;
  KinematicsData data(model), optimum(model);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 1e-3);
  auto rms = [&](const KinematicsData& a, const KinematicsData& b) {
    double sum = 0;
    for (int m = 0; m < model.num_markers(); ++m) {
      sum += (a.marker_in_world[m] - b.marker_in_world[m]).squaredNorm();
    }
    return std::sqrt(sum / model.num_markers());
  };
  Eigen::VectorXd q = truth.row(0).transpose();
  double worst_distance = 0, worst_spread = 0;
  for (int t = 0; t < truth.rows(); ++t) {
    const Eigen::VectorXd q_true = truth.row(t).transpose();
    ForwardKinematics(model, q_true, &data);
    MarkerPositions targets(model.num_markers(), 3);
    for (int m = 0; m < model.num_markers(); ++m) {
      for (int c = 0; c < 3; ++c) targets(m, c) = data.marker_in_world[m][c] + noise(rng);
    }
    const Eigen::VectorXd prior = q;
    SolveMarkerIk(model, options, targets, &q, &workspace, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
    Eigen::VectorXd x = q;
    SolveMarkerIk(model, tight, targets, prior, &x, &tight_workspace, &tight_summary);
    optimum = tight_workspace.kinematics();
    const double distance = rms(workspace.kinematics(), optimum);
    EXPECT_LT(distance, 3e-6) << "frame " << t;
    x = q_true;
    SolveMarkerIk(model, tight, targets, prior, &x, &tight_workspace, &tight_summary);
    const double spread = rms(tight_workspace.kinematics(), optimum);
    EXPECT_LT(spread, 0.1e-6) << "frame " << t;
    worst_distance = std::max(worst_distance, distance);
    worst_spread = std::max(worst_spread, spread);
  }
  std::printf(
      "[ figures  ] human115/40, %d frames: at most %.3f um from the optimum, optima from the "
      "solution and from the truth within %.4f um\n",
      static_cast<int>(truth.rows()), worst_distance * 1e6, worst_spread * 1e6);
}

// The truth is never read: a copy without it gives the same pose, bit for bit.
TEST(SolveTest, SameOutputWithoutTruth) {
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5"), bare = dir.File("bare.labels.h5");
  Synthesize("human41", 2.0, 0.001, true, labels);
  CopyWithoutTruth(labels, bare);
  Solve(labels, dir.File("a.pose.h5"));
  Solve(bare, dir.File("b.pose.h5"));
  const PoseData a = ReadPoseFile(dir.File("a.pose.h5"));
  const PoseData b = ReadPoseFile(dir.File("b.pose.h5"));
  ASSERT_EQ(a.q.size(), b.q.size());
  EXPECT_EQ(0, std::memcmp(a.q.data(), b.q.data(), a.q.size() * sizeof(double)));
  EXPECT_EQ(a.status, b.status);
  ASSERT_EQ(a.marker_residual_m.size(), b.marker_residual_m.size());
  EXPECT_EQ(0, std::memcmp(a.marker_residual_m.data(), b.marker_residual_m.data(),
                           a.marker_residual_m.size() * sizeof(float)));
  EXPECT_EQ(a.trial.model_yaml, b.trial.model_yaml);
  EXPECT_EQ(a.coordinate_names, b.coordinate_names);
}

// Chunks are fixed, so the thread count does not change the output; the pose
// file carries the trial forward with its provenance.
TEST(SolveTest, ThreadCountDoesNotChangeTheOutputAndProvenanceIsKept) {
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5");
  Synthesize("human20", 20.0, 0.001, true, labels);  // 600 frames: three chunks
  Solve(labels, dir.File("one.pose.h5"), 1e-4, 1);
  Solve(labels, dir.File("two.pose.h5"), 1e-4, 2);
  const PoseData one = ReadPoseFile(dir.File("one.pose.h5"));
  const PoseData two = ReadPoseFile(dir.File("two.pose.h5"));
  EXPECT_EQ(0, std::memcmp(one.q.data(), two.q.data(), one.q.size() * sizeof(double)));
  EXPECT_EQ(one.status, two.status);
  const LabelsData in = ReadLabelsFile(labels);
  EXPECT_EQ(one.trial.frame_index, in.trial.frame_index);
  EXPECT_EQ(one.trial.frame_rate_hz, in.trial.frame_rate_hz);
  EXPECT_EQ(one.trial.calibration_yaml, in.trial.calibration_yaml);
  const Provenance provenance = ReadProvenance(dir.File("one.pose.h5"));
  EXPECT_EQ(provenance.creator, "mc-solve");
  ASSERT_EQ(provenance.inputs.size(), 1u);
  EXPECT_EQ(provenance.inputs[0], labels);
  ASSERT_FALSE(provenance.history.empty());
  EXPECT_CONTAINS(provenance.history.back(), "mc-synth");
}

// Frames without enough markers: at the start there is no pose (failed, NaN);
// later the last pose is held; the frame after a gap starts again and fits.
TEST(SolveTest, GapsHoldThePoseAndTheTrialGoesOn) {
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5"), gappy = dir.File("gap.labels.h5");
  Synthesize("human41", 2.0, 0.0, false, labels);
  LabelsData data = ReadLabelsFile(labels);
  const int M = data.num_markers();
  auto blank = [&](int t, int keep) {
    for (int m = keep; m < M; ++m) {
      for (int k = 0; k < 3; ++k) data.position[3 * data.Slot(t, m) + k] = std::nan("");
    }
  };
  blank(0, 0);
  blank(1, 2);
  for (int t = 20; t < 23; ++t) blank(t, 0);
  Provenance provenance;
  provenance.creator = "solve_test";
  WriteLabelsFile(gappy, data, provenance);
  const SolveSummary summary = Solve(gappy, dir.File("t.pose.h5"), 1e-10);
  const PoseData pose = ReadPoseFile(dir.File("t.pose.h5"));
  const TruthData truth = *ReadTruth(labels);
  EXPECT_EQ(summary.too_few_markers, 5);
  EXPECT_EQ(summary.failed, 2);
  const int D = pose.num_coordinates();
  for (int t : {0, 1}) {
    EXPECT_EQ(pose.status[t], kPoseTooFewMarkers | kPoseFailed);
    EXPECT_TRUE(std::isnan(pose.q[t * D]));
    EXPECT_TRUE(std::isnan(pose.residual_rms_m[t]));
  }
  for (int t = 20; t < 23; ++t) {
    EXPECT_EQ(pose.status[t], kPoseTooFewMarkers);
    for (int i = 0; i < D; ++i) EXPECT_EQ(pose.q[t * D + i], pose.q[19 * D + i]);
  }
  for (int t : {2, 23}) {
    EXPECT_NE(pose.status[t] & kPoseConverged, 0u) << t;
    EXPECT_LT(pose.residual_max_m[t], 1e-5f) << t;
    for (int i = 0; i < D; ++i) EXPECT_NEAR(pose.q[t * D + i], truth.q[t * D + i], 1e-5) << t;
  }
}

// A marker jumps far off in one frame: the residual jump is caught, the frame
// is solved again from the default pose, and the trial goes on.
TEST(SolveTest, ResidualJumpIsRetriedAndFlagged) {
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5"), moved = dir.File("moved.labels.h5");
  Synthesize("human41", 2.0, 0.0, false, labels);
  LabelsData data = ReadLabelsFile(labels);
  // Frame 30: the whole subject turned by 180 degrees about the vertical
  // through its mean marker: the warm start is far off.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int m = 0; m < data.num_markers(); ++m) mean += data.Position(30, m);
  mean /= data.num_markers();
  for (int m = 0; m < data.num_markers(); ++m) {
    double* p = &data.position[3 * data.Slot(30, m)];
    p[0] = 2 * mean.x() - p[0];
    p[1] = 2 * mean.y() - p[1];
  }
  Provenance provenance;
  provenance.creator = "solve_test";
  WriteLabelsFile(moved, data, provenance);
  Solve(moved, dir.File("t.pose.h5"), 1e-10);
  const PoseData pose = ReadPoseFile(dir.File("t.pose.h5"));
  EXPECT_NE(pose.status[30] & kPoseRecoveredFlip, 0u);
  EXPECT_LT(pose.residual_rms_m[30], 1e-4f);
  EXPECT_LT(pose.residual_max_m[31], 1e-5f);
  EXPECT_EQ(pose.status[31] & kPoseFailed, 0u);
}

// Markers are matched by name: a file marker the model lacks is ignored, a
// model marker the file lacks is missing in every frame (NaN residual).
TEST(SolveTest, MarkersMatchedByName) {
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5"), renamed = dir.File("renamed.labels.h5");
  Synthesize("human41", 1.0, 0.0, false, labels);
  LabelsData data = ReadLabelsFile(labels);
  const std::string lost = data.marker_names[5];
  data.marker_names[5] = "EXTRA";
  Provenance provenance;
  provenance.creator = "solve_test";
  WriteLabelsFile(renamed, data, provenance);
  const SolveSummary summary = Solve(renamed, dir.File("t.pose.h5"), 1e-10);
  EXPECT_EQ(summary.ignored_markers, std::vector<std::string>{"EXTRA"});
  EXPECT_EQ(summary.absent_markers, std::vector<std::string>{lost});
  EXPECT_EQ(summary.num_markers_used, data.num_markers() - 1);
  const PoseData pose = ReadPoseFile(dir.File("t.pose.h5"));
  const int lost_index =
      static_cast<int>(std::find(pose.marker_names.begin(), pose.marker_names.end(), lost) -
                       pose.marker_names.begin());
  ASSERT_LT(lost_index, pose.num_markers());
  const TruthData truth = *ReadTruth(labels);
  for (int t = 0; t < pose.num_frames; ++t) {
    EXPECT_TRUE(std::isnan(pose.marker_residual_m[t * pose.num_markers() + lost_index]));
    EXPECT_NE(pose.status[t] & kPoseConverged, 0u);
    EXPECT_LT(pose.residual_max_m[t], 1e-5f);
  }
}

// Bad input through the executable: exit 1, the file named.
class SolveCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(std::filesystem::exists(test::ToolPath("mc-solve")))
        << test::ToolPath("mc-solve") << " is not built";
    Synthesize("human20", 1.0, 0.0, true, labels_);
  }
  test::CommandResult Run(const std::string& args) {
    return test::RunCommand(test::ToolPath("mc-solve") + " " + args);
  }
  test::TempDir dir_;
  std::string labels_ = dir_.File("t.labels.h5");
};

TEST_F(SolveCliTest, SolvesAndSummarises) {
  const test::CommandResult result = Run(labels_ + " -o " + dir_.File("t.pose.h5"));
  EXPECT_EQ(result.exit_code, 0) << result.err;
  EXPECT_CONTAINS(result.err, "converged");
  EXPECT_TRUE(result.out.empty());
  EXPECT_EQ(ReadPoseFile(dir_.File("t.pose.h5")).num_frames, 30);
}

TEST_F(SolveCliTest, LabelsWithoutModel) {
  LabelsData data = ReadLabelsFile(labels_);
  data.trial.model_yaml.clear();
  const std::string bare = dir_.File("bare.labels.h5");
  Provenance provenance;
  provenance.creator = "solve_test";
  WriteLabelsFile(bare, data, provenance);
  const test::CommandResult result = Run(bare + " -o " + dir_.File("x.pose.h5"));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_CONTAINS(result.err, bare);
  EXPECT_CONTAINS(result.err, "--model");
  EXPECT_FALSE(std::filesystem::exists(dir_.File("x.pose.h5")));
  // With --model it works.
  const std::string model = (test::SourceDir() / "models" / "human20.yaml").string();
  const test::CommandResult with =
      Run(bare + " -o " + dir_.File("x.pose.h5") + " --model " + model + " --marker-weight LFWT=2");
  EXPECT_EQ(with.exit_code, 0) << with.err;
  // The model file's 40 markers include ones the synthesized set lacks or not:
  // either way the output names the model's markers.
  EXPECT_EQ(ReadPoseFile(dir_.File("x.pose.h5")).num_markers(), ReadModelFile(model).num_markers());
}

TEST_F(SolveCliTest, WrongFileKind) {
  SynthOptions synth;
  synth.model = "human20";
  synth.duration_s = 0.5;
  synth.pose_path = dir_.File("p.pose.h5");
  RunSynth(synth);
  const test::CommandResult result = Run(synth.pose_path + " -o " + dir_.File("x.pose.h5"));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_CONTAINS(result.err, synth.pose_path);
  EXPECT_CONTAINS(result.err, "mc.labels");
}

TEST_F(SolveCliTest, TooFewCommonMarkers) {
  Model model = ReadModelFile((test::SourceDir() / "models" / "human20.yaml").string());
  for (int m = 0; m < model.num_markers(); ++m) {
    model.mutable_marker(m).name = (m < 2 ? "" : "X") + model.marker(m).name;
  }
  const std::string path = dir_.File("renamed.yaml");
  WriteModelFile(path, model);
  const test::CommandResult result =
      Run(labels_ + " -o " + dir_.File("x.pose.h5") + " --model " + path);
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_CONTAINS(result.err, labels_);
  EXPECT_CONTAINS(result.err, "at least 3");
}

TEST_F(SolveCliTest, UnknownMarkerWeightAndUsageErrors) {
  const test::CommandResult unknown =
      Run(labels_ + " -o " + dir_.File("x.pose.h5") + " --marker-weight NOPE=1");
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_CONTAINS(unknown.err, "NOPE");
  EXPECT_EQ(Run(labels_ + " -o " + dir_.File("x.pose.h5") + " --marker-weight LFWT").exit_code, 2);
  EXPECT_EQ(Run(labels_ + " -o " + dir_.File("x.pose.h5") + " --prior-weight -1").exit_code, 2);
  EXPECT_EQ(Run(labels_).exit_code, 2);
}

}  // namespace
}  // namespace mc
