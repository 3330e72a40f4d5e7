// mc-eval on files: finding the truth (own /truth, provenance, --truth),
// frame selection, file kinds, the labels comparison, and the executable.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "formats/hdf5/hdf5_file.h"
#include "tests/support/test_support.h"
#include "tests/tools/mc-eval/eval_test_data.h"
#include "tools/mc-eval/eval.h"
#include "tools/mc-eval/truth_source.h"

namespace mc {
namespace {

using eval_test::ExpectInputError;
using eval_test::MakeProvenance;
using eval_test::MakeTruth;

constexpr char kLegModel[] = R"(format: mc.model
format_version: 1
name: leg
links:
  - {name: pelvis, joint: free}
  - {name: knee, parent: pelvis, joint: hinge, axis: [0, 1, 0], offset: [0, 0, -0.4]}
markers:
  - {name: KNE, link: knee, offset: [0.05, 0, 0]}
)";

class EvalFileTest : public ::testing::Test {
 protected:
  std::string File(const std::string& name) const { return dir_.File(name); }

  // A centroids file carrying `truth` in /truth (what mc-synth writes).
  std::string WriteSynthCentroids(const std::string& name, const TruthData& truth) {
    const std::string path = File(name);
    WriteCentroidsFile(path, eval_test::PerfectCentroids(truth), MakeProvenance("mc-synth"),
                       &truth);
    return path;
  }

  test::TempDir dir_;
};

TEST_F(EvalFileTest, ScoresAFileAgainstItsOwnTruth) {
  const TruthData truth = MakeTruth(4, 3, 2);
  const std::string path = WriteSynthCentroids("trial.c2d.h5", truth);
  EvalOptions options;
  options.output_path = path;
  const EvalSummary summary = RunEval(options);
  EXPECT_EQ(summary.kind, "centroids");
  EXPECT_EQ(summary.reference_path, path);
  EXPECT_EQ(summary.reference_how, "the file itself");
  const auto& score = std::get<CentroidScore>(summary.score);
  EXPECT_EQ(score.matched, 24);
  EXPECT_EQ(score.detection_rate, 1.0);
  EXPECT_EQ(score.rms_px, 0.0);

  const std::string json = summary.Json();
  EXPECT_EQ(json.rfind("{\"kind\": \"centroids\", \"file\": \"" + path + "\"", 0), 0u) << json;
  EXPECT_CONTAINS(json, "\"truth_found_by\": \"the file itself\"");
  EXPECT_CONTAINS(json, "\"gate_px\": 2,");
  EXPECT_CONTAINS(json, "\"detection_rate\": 1,");
  EXPECT_CONTAINS(json, "\"rms_px\": 0,");
  const std::string table = summary.Report();
  EXPECT_CONTAINS(table, "centroids  rms 0.000 px  max 0.000 px");
  EXPECT_CONTAINS(table, "detected 100.0 % (24 of 24 visible)");
}

TEST_F(EvalFileTest, FollowsTheProvenanceBackToTheTruth) {
  // synth.c2d.h5 (with truth) -> points.m3d.h5 -> labels.h5, with relative
  // input paths and a calibration YAML among the inputs.
  const TruthData truth = MakeTruth(5, 3, 3);
  WriteSynthCentroids("synth.c2d.h5", truth);
  test::WriteTextFile(File("rig.yaml"), "format: mc.calibration\nformat_version: 1\n");
  WritePointsFile(File("trial.m3d.h5"), eval_test::PerfectPoints(truth),
                  MakeProvenance("mc-triangulate", {"synth.c2d.h5", "rig.yaml"}));
  WriteLabelsFile(File("trial.labels.h5"), eval_test::PerfectLabels(truth),
                  MakeProvenance("mc-label", {"trial.m3d.h5"}));

  const TruthSource source = FindTruth(File("trial.labels.h5"));
  EXPECT_EQ(std::filesystem::path(source.path).filename(), "synth.c2d.h5");
  EXPECT_EQ(source.how, "provenance");
  EXPECT_EQ(source.visited.size(), 3u);
  EXPECT_TRUE(source.truth.centroid_marker.empty());

  EvalOptions options;
  options.output_path = File("trial.labels.h5");
  const EvalSummary labels = RunEval(options);
  EXPECT_EQ(labels.kind, "labels");
  EXPECT_EQ(std::get<LabelScore>(labels.score).correct_rate, 1.0);
  options.output_path = File("trial.m3d.h5");
  const EvalSummary points = RunEval(options);
  EXPECT_EQ(points.kind, "points");
  EXPECT_EQ(std::get<PointScore>(points.score).missed, 0);
  EXPECT_EQ(std::get<PointScore>(points.score).ghosts, 0);
}

TEST_F(EvalFileTest, AMissingTruthNamesTheFileAndTheAttributeFollowed) {
  const TruthData truth = MakeTruth(3, 2, 2);
  const std::string path = File("trial.m3d.h5");
  WritePointsFile(path, eval_test::PerfectPoints(truth),
                  MakeProvenance("mc-triangulate", {"gone.c2d.h5"}));
  EvalOptions options;
  options.output_path = path;
  const InputError e = ExpectInputError([&] { RunEval(options); });
  EXPECT_EQ(e.file(), path);
  EXPECT_EQ(e.place(), "root attribute 'inputs'");
  EXPECT_CONTAINS(e.what(), "no ground truth found");
  EXPECT_CONTAINS(e.what(), "gone.c2d.h5 (named by " + path + ", not found)");
  EXPECT_CONTAINS(e.remedy(), "--truth");

  // A file without inputs says so.
  WritePointsFile(File("alone.m3d.h5"), eval_test::PerfectPoints(truth),
                  MakeProvenance("mc-triangulate"));
  options.output_path = File("alone.m3d.h5");
  EXPECT_CONTAINS(ExpectInputError([&] { RunEval(options); }).what(),
                  "alone.m3d.h5 (no /truth, no inputs)");
}

TEST_F(EvalFileTest, ExplicitTruthWinsAndMustHoldATruth) {
  const TruthData truth = MakeTruth(3, 2, 2);
  const std::string truth_path = WriteSynthCentroids("synth.c2d.h5", truth);
  const std::string path = File("trial.m3d.h5");
  WritePointsFile(path, eval_test::PerfectPoints(truth), MakeProvenance("mc-triangulate"));
  EvalOptions options;
  options.output_path = path;
  options.truth_path = truth_path;
  const EvalSummary summary = RunEval(options);
  EXPECT_EQ(summary.reference_how, "--truth");
  EXPECT_EQ(summary.reference_path, truth_path);
  EXPECT_EQ(std::get<PointScore>(summary.score).matched, 6);

  options.truth_path = path;  // holds no truth
  const InputError e = ExpectInputError([&] { RunEval(options); });
  EXPECT_EQ(e.file(), path);
  EXPECT_EQ(e.place(), "/truth");
}

TEST_F(EvalFileTest, TruthIsCutToTheScoredFramesByFrameIndex) {
  // The truth covers frames 0..5; the scored points file frames 2..4.
  const TruthData truth = MakeTruth(6, 2, 2);
  const std::string truth_path = WriteSynthCentroids("synth.c2d.h5", truth);
  const TruthData part = SelectTruthFrames(truth, {0, 1, 2, 3, 4, 5}, {2, 3, 4}, truth_path);
  EXPECT_EQ(part.num_frames, 3);
  EXPECT_EQ(part.marker_position[0], truth.marker_position[2 * 2 * 3]);
  EXPECT_EQ(part.projection_offsets.size(), 3u * 2 + 1);
  EXPECT_EQ(part.projection_x[0], truth.projection_x[truth.projection_offsets[2 * 2]]);

  PointsData points = eval_test::PerfectPoints(part);
  points.trial = eval_test::MakeTrial(3, 2);
  WritePointsFile(File("part.m3d.h5"), points, MakeProvenance("mc-triangulate", {truth_path}));
  EvalOptions options;
  options.output_path = File("part.m3d.h5");
  const PointScore s = std::get<PointScore>(RunEval(options).score);
  EXPECT_EQ(s.frames, 3);
  EXPECT_EQ(s.matched, 6);
  EXPECT_EQ(s.rms_mm, 0.0);  // against the wrong frames the points would be 2+ mm off

  points.trial = eval_test::MakeTrial(3, 7);  // frames 7..9: not in the truth
  WritePointsFile(File("late.m3d.h5"), points, MakeProvenance("mc-triangulate", {truth_path}));
  options.output_path = File("late.m3d.h5");
  const InputError e = ExpectInputError([&] { RunEval(options); });
  EXPECT_EQ(e.file(), truth_path);
  EXPECT_CONTAINS(e.what(), "has no frame 7");
}

TEST_F(EvalFileTest, WrongFileKindsAreClearErrors) {
  const std::string frames = File("trial.frames.h5");
  {
    h5::File file = h5::File::Create(frames);
    file.WriteStringAttribute("/", "format", "mc.frames");
    file.WriteStringAttribute("/", "format_version", "1.0");
    file.Close();
  }
  EvalOptions options;
  options.output_path = frames;
  InputError e = ExpectInputError([&] { RunEval(options); });
  EXPECT_EQ(e.file(), frames);
  EXPECT_CONTAINS(e.what(), "is mc.frames (images), which mc-eval does not score");

  const std::string plain = File("plain.h5");
  h5::File::Create(plain).Close();
  options.output_path = plain;
  e = ExpectInputError([&] { RunEval(options); });
  EXPECT_EQ(e.file(), plain);
  EXPECT_CONTAINS(e.what(), "not a stage file");

  const TruthData truth = MakeTruth(3, 2, 2);
  WriteLabelsFile(File("a.labels.h5"), eval_test::PerfectLabels(truth), MakeProvenance("mc-label"));
  options.output_path = File("a.labels.h5");
  options.against_path = WriteSynthCentroids("synth.c2d.h5", truth);
  e = ExpectInputError([&] { RunEval(options); });
  EXPECT_EQ(e.file(), options.against_path);
  EXPECT_CONTAINS(e.what(), "is mc.centroids, but --against compares two labels files");
}

TEST_F(EvalFileTest, ComparesTwoLabelsFiles) {
  const TruthData truth = MakeTruth(4, 3, 2);
  LabelsData a = eval_test::PerfectLabels(truth);
  WriteLabelsFile(File("a.labels.h5"), a, MakeProvenance("mc-import"));
  eval_test::SetLabel(&a, 2, 1, eval_test::TruePosition(2, 2));  // a wrong label in B
  WriteLabelsFile(File("b.labels.h5"), a, MakeProvenance("mc-label"));
  EvalOptions options;
  options.output_path = File("a.labels.h5");
  options.against_path = File("b.labels.h5");
  const EvalSummary summary = RunEval(options);
  EXPECT_EQ(summary.kind, "labels_agreement");
  const auto& r = std::get<LabelAgreement>(summary.score);
  EXPECT_EQ(r.marker_frames, 12);
  EXPECT_EQ(r.differ, 1);
  EXPECT_DOUBLE_EQ(r.agree_rate, 11.0 / 12);
  EXPECT_CONTAINS(summary.Json(), "\"against\": \"" + options.against_path + "\"");
  EXPECT_CONTAINS(summary.Report(), "labels agreement  same 91.7 %  differ 1");
}

TEST_F(EvalFileTest, ScoresAPoseFileWithItsEmbeddedModel) {
  PoseData pose;
  pose.trial = eval_test::MakeTrial(3);
  pose.trial.model_yaml = kLegModel;
  pose.coordinate_names = {"pelvis.tx", "pelvis.ty", "pelvis.tz", "pelvis.rx",
                           "pelvis.ry", "pelvis.rz", "knee.angle"};
  pose.num_frames = 3;
  for (int f = 0; f < 3; ++f) pose.q.insert(pose.q.end(), {0.1 * f, 0, 0.9, 0, 0, 0.1, 0.5});
  pose.marker_names = {"KNE"};
  pose.residual_rms_m = {0.001f, 0.001f, 0.001f};
  pose.residual_max_m = {0.002f, 0.002f, 0.002f};
  pose.marker_residual_m = {0.001f, 0.001f, 0.001f};
  pose.status.assign(3, kPoseConverged);
  TruthData truth;
  truth.num_frames = 3;
  truth.coordinate_names = pose.coordinate_names;
  truth.q = pose.q;
  truth.q[2 * 7 + 6] += 0.05;  // knee 0.05 rad off in frame 2
  WritePoseFile(File("trial.pose.h5"), pose, MakeProvenance("mc-synth"), &truth);
  EvalOptions options;
  options.output_path = File("trial.pose.h5");
  const EvalSummary summary = RunEval(options);
  EXPECT_EQ(summary.kind, "pose");
  const auto& s = std::get<PoseScore>(summary.score);
  ASSERT_EQ(s.joints.size(), 2u);
  EXPECT_NEAR(s.joints[1].max_deg, 0.05 * 180 / M_PI, 1e-9);
  EXPECT_NEAR(s.residual_rms_mm, 1.0, 1e-4);
  const std::string json = summary.Json();
  EXPECT_CONTAINS(json, "\"kind\": \"pose\"");
  EXPECT_CONTAINS(json, "\"joint_max_deg.knee\": 2.86478");
  EXPECT_EQ(json.find("gate"), std::string::npos);

  pose.trial.model_yaml.clear();
  WritePoseFile(File("bare.pose.h5"), pose, MakeProvenance("mc-synth"), &truth);
  options.output_path = File("bare.pose.h5");
  const InputError e = ExpectInputError([&] { RunEval(options); });
  EXPECT_EQ(e.place(), "/model");
}

TEST_F(EvalFileTest, MetricErrorsNameTheScoredFile) {
  // A labels file whose marker the truth lacks: the metric's error gets the
  // file name.
  const TruthData truth = MakeTruth(3, 2, 2);
  LabelsData labels = eval_test::PerfectLabels(truth);
  labels.marker_names[1] = "XTRA";
  WriteLabelsFile(File("odd.labels.h5"), labels, MakeProvenance("mc-label"), &truth);
  EvalOptions options;
  options.output_path = File("odd.labels.h5");
  const InputError e = ExpectInputError([&] { RunEval(options); });
  EXPECT_EQ(e.file(), File("odd.labels.h5"));
  EXPECT_EQ(e.place(), "/marker_names");
}

TEST(EvalOptions, ValidationNamesTheOption) {
  EvalOptions options;
  EXPECT_THROW(options.Validate(), UsageError);
  options.output_path = "x.h5";
  options.Validate();
  options.gate_px = 0;
  try {
    options.Validate();
    ADD_FAILURE() << "no UsageError";
  } catch (const UsageError& e) {
    EXPECT_CONTAINS(e.what(), "--gate-px");
  }
  options.gate_px = 2;
  options.gate_mm = std::nan("");
  EXPECT_THROW(options.Validate(), UsageError);
  options.gate_mm = 15;
  options.truth_path = "t.h5";
  options.against_path = "b.labels.h5";
  EXPECT_THROW(options.Validate(), UsageError);
}

TEST_F(EvalFileTest, TheExecutablePrintsJsonOrATableAndMapsExitCodes) {
  const std::string tool = test::ToolPath("mc-eval");
  ASSERT_TRUE(std::filesystem::exists(tool)) << tool << " is not built";
  const std::string path = WriteSynthCentroids("trial.c2d.h5", MakeTruth(3, 2, 2));

  test::CommandResult r = test::RunCommand(tool + " " + path + " --json -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("{\"kind\": \"centroids\"", 0), 0u) << r.out;
  EXPECT_EQ(r.out.back(), '\n');
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << "one line";
  EXPECT_TRUE(r.err.empty()) << r.err;

  r = test::RunCommand(tool + " " + path + " --gate-px 0.5");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "centroids  rms 0.000 px");
  EXPECT_CONTAINS(r.out, "gate 0.500 px");
  EXPECT_CONTAINS(r.err, "truth: " + path);  // the log, on stderr

  WritePointsFile(File("lost.m3d.h5"), eval_test::PerfectPoints(MakeTruth(3, 2, 2)),
                  MakeProvenance("mc-triangulate", {"trial.frames.h5"}));
  r = test::RunCommand(tool + " " + File("lost.m3d.h5") + " --json");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_CONTAINS(r.err, File("lost.m3d.h5") + ": root attribute 'inputs': no ground truth found");

  r = test::RunCommand(tool + " " + path + " --gate-mm -3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_CONTAINS(r.err, "--gate-mm");
  r = test::RunCommand(tool + " --json");
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
}  // namespace mc
