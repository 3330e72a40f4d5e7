// mc-calibrate subject as a command: a virtual-studio trial (mc-synth) with
// markers whose offsets the set leaves out, bad input refused with exit 1 and
// no output, and real trials (CMU 41 markers on the CMU BVH skeleton, Plug-in
// Gait static + walking on human41; skipped without ../shared/data).

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/kinematics/model.h"
#include "formats/stage/labels_file.h"
#include "formats/subject/model_file.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

using test::kSanitized;

using test::JsonValue;
using test::Models;

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The number after "key": in a JSON text (the report's top-level figures).

test::CommandResult Calibrate(const std::string& arguments) {
  return test::RunCommand(test::ToolPath("mc-calibrate") + " subject " + arguments +
                          " --threads 2");
}

TEST(SubjectTool, CalibratesASynthesizedTrialAndPlacesMarkersWithoutOffsets) {
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5");
  test::CommandResult synth =
      test::RunCommand(test::ToolPath("mc-synth") +
                       " -q --model human41 --duration 5 --label-noise 0.001 --labels " + labels);
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  // The 40-marker set with three offsets left out: the data place them.
  std::string set = ReadText(Models("human41.markers40.yaml"));
  const Model truth = ReadModelFile(Models("human41.yaml"));
  for (const char* name : {"LSHN", "RTHI", "LUPA"}) {
    const size_t at = set.find("{name: " + std::string(name) + ",");
    ASSERT_NE(at, std::string::npos);
    const size_t offset = set.find(", offset:", at);
    set.erase(offset, set.find('}', at) - offset);
  }
  test::WriteTextFile(dir.File("set.yaml"), set);
  const std::string out = dir.File("subject.yaml"), report = dir.File("report.json");
  const test::CommandResult run =
      Calibrate(Models("human41.yaml") + " --markers " + dir.File("set.yaml") + " --trial " +
                labels + " -o " + out + " --report " + report + " --max-frames 100");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_CONTAINS(run.err, "residual RMS");
  const Model model = ReadModelFile(out);
  ASSERT_EQ(model.num_markers(), 40);
  EXPECT_EQ(model.num_dof(), truth.num_dof());
  for (const char* name : {"LSHN", "RTHI", "LUPA"}) {
    const double error = (model.marker(model.FindMarker(name)).marker_in_link -
                          truth.marker(truth.FindMarker(name)).marker_in_link)
                             .norm();
    EXPECT_LT(error, 0.003) << name;
  }
  const std::string json = ReadText(report);
  EXPECT_LT(JsonValue(json, "all_frames_rms_m"), 0.002);
  EXPECT_GT(JsonValue(json, "all_frames_rms_m"), 0.0005);  // 1 mm noise per axis cannot vanish
  EXPECT_CONTAINS(json, "\"segments\"");
  EXPECT_CONTAINS(json, "\"undetermined\"");
}

// The model without its comment lines (they name the command line).
std::string ModelValues(const std::string& path) {
  std::istringstream in(ReadText(path));
  std::string line, values;
  while (std::getline(in, line)) {
    if (line.rfind('#', 0) != 0) values += line + "\n";
  }
  return values;
}

TEST(SubjectTool, TheSameTrialGivesTheSameModelWhateverThePathsAndThreads) {
  // Ceres orders a group's parameter blocks by address: with blocks in
  // separate heap allocations the length of argv[0] changed the last digits
  // (and, through mc-label, a labeling). A real trial (tests/data, BTKData's
  // shd01.c3d) on a links-only marker set, run through two tool paths of
  // different lengths and with one and two threads.
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5");
  ASSERT_EQ(test::RunCommand(test::ToolPath("mc-import") + " -q " +
                             (test::SourceDir() / "tests/data/devset/shd01.c3d").string() + " -o " +
                             labels + " --strip-subject-prefix")
                .exit_code,
            0);
  const std::filesystem::path long_dir = dir.path() / std::string(37, 'd');
  std::filesystem::create_directories(long_dir);
  std::filesystem::create_symlink(test::ToolPath("mc-calibrate"), long_dir / "mc-calibrate");
  const std::string arguments =
      " -q subject " + Models("human41.yaml") + " --markers " +
      (test::SourceDir() / "tests/e2e/label_real/devset_markers/pig_upper27.yaml").string() +
      " --trial " + labels +
      (kSanitized ? " --max-frames 10 --max-iterations 2" : " --max-frames 30 --max-iterations 5");
  // Under the sanitizers (57 s for three runs) the two paths only.
  std::vector<std::pair<std::string, int>> runs = {{test::ToolPath("mc-calibrate"), 2},
                                                   {(long_dir / "mc-calibrate").string(), 2}};
  if (!kSanitized) runs.push_back({test::ToolPath("mc-calibrate"), 1});
  std::vector<std::string> models;
  for (const auto& [tool, threads] : runs) {
    const std::string out = dir.File("m" + std::to_string(models.size()) + ".yaml");
    const test::CommandResult run =
        test::RunCommand(tool + arguments + " -o " + out + " --threads " + std::to_string(threads));
    ASSERT_EQ(run.exit_code, 0) << run.err;
    models.push_back(ModelValues(out));
  }
  EXPECT_EQ(models[0], models[1]) << "the tool's path changed the model";
  if (models.size() > 2) {
    EXPECT_EQ(models[0], models[2]) << "the thread count changed the model";
  }
}

TEST(SubjectTool, BadInputExitsWithAClearErrorAndNoOutput) {
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5");
  ASSERT_EQ(test::RunCommand(test::ToolPath("mc-synth") +
                             " -q --model human41 --duration 1 --labels " + labels)
                .exit_code,
            0);
  const std::string out = dir.File("subject.yaml");
  // A marker on a link the template lacks.
  test::WriteTextFile(dir.File("bad.yaml"),
                      "format: mc.markerset\nformat_version: 1\nmarkers:\n"
                      "  - {name: LFHD, link: skull, offset: [0, 0, 0]}\n");
  test::CommandResult run = Calibrate(Models("human41.yaml") + " --markers " +
                                      dir.File("bad.yaml") + " --trial " + labels + " -o " + out);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_CONTAINS(run.err, "bad.yaml");
  EXPECT_CONTAINS(run.err, "line 4");
  EXPECT_CONTAINS(run.err, "skull");
  EXPECT_FALSE(std::filesystem::exists(out));
  // A trial without most of the set's markers.
  test::WriteTextFile(dir.File("other.yaml"),
                      "format: mc.markerset\nformat_version: 1\nmarkers:\n"
                      "  - {name: A1, link: head}\n  - {name: A2, link: pelvis}\n"
                      "  - {name: LFHD, link: head}\n");
  run = Calibrate(Models("human41.yaml") + " --markers " + dir.File("other.yaml") + " --trial " +
                  labels + " -o " + out);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_CONTAINS(run.err, "t.labels.h5");
  EXPECT_CONTAINS(run.err, "only 1 of the marker set's 3 markers");
  EXPECT_FALSE(std::filesystem::exists(out));
  // No trial: a usage error.
  run = Calibrate(Models("human41.yaml") + " -o " + out);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(out));
}

// A links-only set with a labeled trial mixed with unlabeled points
// (--trial with --points): the labeled trial places the forearm pair the
// set gives no offsets for, and the report says so; a links-only marker no
// trial labels on a link nothing places is refused, naming the set and the
// fix, with no output.
TEST(SubjectTool, ALabeledTrialMixedWithPointsPlacesLinksOnlyMarkers) {
  test::TempDir dir;
  const std::string labels = dir.File("t.labels.h5"), points = dir.File("p.m3d.h5");
  ASSERT_EQ(
      test::RunCommand(test::ToolPath("mc-synth") +
                       " -q --model human41 --motion mix --duration 2 --seed 9 --labels " + labels)
          .exit_code,
      0);
  ASSERT_EQ(
      test::RunCommand(test::ToolPath("mc-synth") +
                       " -q --model human41 --rig studio10 --motion mix --duration " +
                       (kSanitized ? "1" : "2") + " --ghosts 0.03 --seed 5 --points " + points)
          .exit_code,
      0);
  std::string set = ReadText(Models("human41.markers40.yaml"));
  const auto without_offset = [](std::string text, const std::string& name) {
    const size_t at = text.find("{name: " + name + ",");
    const size_t offset = text.find(", offset:", at);
    return text.erase(offset, text.find('}', at) - offset);
  };
  set = without_offset(without_offset(set, "LWRA"), "LWRB");
  test::WriteTextFile(dir.File("set.yaml"), set);
  const std::string out = dir.File("subject.yaml"), report = dir.File("report.json");
  const std::string settings = " --up z --max-frames 50 --max-iterations 20";
  test::CommandResult run = Calibrate(Models("human41.yaml") + " --markers " +
                                      dir.File("set.yaml") + " --trial " + labels + " --points " +
                                      points + " -o " + out + " --report-out " + report + settings);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string json = ReadText(report);
  EXPECT_CONTAINS(json, "\"links_only_labeled\": [\"LWRA\", \"LWRB\"]");
  EXPECT_GT(JsonValue(json, "labeled_start_rms_m"), 0);
  EXPECT_LT(JsonValue(json, "labeled_start_rms_m"), 0.01);
  EXPECT_TRUE(std::filesystem::exists(out));
  // LFIN renamed: no trial labels it, and nothing else places the hand.
  const size_t lfin = set.find("{name: LFIN,");
  ASSERT_NE(lfin, std::string::npos);
  set.replace(lfin, set.find('}', lfin) - lfin + 1, "{name: LHAND, link: wrist_l}");
  test::WriteTextFile(dir.File("hand.yaml"), set);
  const std::string refused = dir.File("refused.yaml");
  run = Calibrate(Models("human41.yaml") + " --markers " + dir.File("hand.yaml") + " --trial " +
                  labels + " --points " + points + " -o " + refused + settings);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_CONTAINS(run.err, "hand.yaml");
  EXPECT_CONTAINS(run.err, "wrist_l (LHAND)");
  EXPECT_CONTAINS(run.err, "label those markers in a --trial");
  EXPECT_FALSE(std::filesystem::exists(refused));
}

// Every n-th frame of a labels file (the reduced form under the sanitizers:
// the range of motion kept, the frame-to-frame IK passes 1/n as long).
void KeepEveryNthFrame(const std::string& path, int n) {
  const LabelsData in = ReadLabelsFile(path);
  LabelsData out = in;
  const int M = in.num_markers();
  out.trial.frame_index.clear();
  out.position.clear(), out.confidence.clear(), out.flags.clear(), out.point_index.clear();
  out.unlabeled_offsets.assign(1, 0);
  out.unlabeled_position.clear();
  out.tracking_pose.clear();
  out.tracking_dof = 0;
  out.trial.frame_rate_hz = in.trial.frame_rate_hz / n;
  for (int t = 0; t < in.num_frames; t += n) {
    out.trial.frame_index.push_back(in.trial.frame_index[t]);
    out.position.insert(out.position.end(), in.position.begin() + 3 * in.Slot(t, 0),
                        in.position.begin() + 3 * in.Slot(t + 1, 0));
    for (int m = 0; m < M; ++m) {
      out.confidence.push_back(in.confidence[in.Slot(t, m)]);
      out.flags.push_back(in.flags[in.Slot(t, m)]);
      out.point_index.push_back(in.point_index[in.Slot(t, m)]);
    }
    out.unlabeled_offsets.push_back(0);
  }
  out.num_frames = static_cast<int>(out.trial.frame_index.size());
  WriteLabelsFile(path, out, Provenance{"subject_tool_test", "", "", {path}, {}, {}, ""});
}

// A real trial: imported (subject prefix stripped), calibrated, and the
// residual RMS over every frame measured against the goal. `settings`: the
// calibration's; every_nth: only every n-th frame of each trial.
double CalibrateRealTrial(const std::string& template_path, const std::string& markers,
                          const std::vector<std::filesystem::path>& c3d_files, double rms_goal_m,
                          const std::string& settings = "--max-frames 100 --max-iterations 20",
                          int every_nth = 1) {
  test::TempDir dir;
  std::string trials;
  for (size_t i = 0; i < c3d_files.size(); ++i) {
    const std::string labels = dir.File("trial" + std::to_string(i) + ".labels.h5");
    const test::CommandResult import =
        test::RunCommand(test::ToolPath("mc-import") + " -q " + c3d_files[i].string() + " -o " +
                         labels + " --strip-subject-prefix");
    EXPECT_EQ(import.exit_code, 0) << import.err;
    if (every_nth > 1) KeepEveryNthFrame(labels, every_nth);
    trials += " --trial " + labels;
  }
  const std::string out = dir.File("subject.yaml"), report = dir.File("report.json");
  const test::CommandResult run = Calibrate(template_path + " --markers " + markers + trials +
                                            " -o " + out + " --report " + report + " " + settings);
  EXPECT_EQ(run.exit_code, 0) << run.err;
  std::fprintf(stderr, "%s\n", run.err.c_str());
  const double rms = JsonValue(ReadText(report), "all_frames_rms_m");
  EXPECT_GT(rms, 0);
  EXPECT_LT(rms, rms_goal_m);
  const Model model = ReadModelFile(out);  // usable by mc-label and mc-solve
  EXPECT_GT(model.num_markers(), 30);
  return rms;
}

TEST(SubjectToolRealData, CmuTrialOnTheCmuSkeletonFitsWithinEightMillimetres) {
  MC_REQUIRE_SHARED_DATA("markers/cmu_85_02.c3d");
  const std::filesystem::path bvh = test::SharedDataDir() / "motion" / "cmu_131_01.bvh";
  if (!std::filesystem::exists(bvh)) GTEST_SKIP() << bvh << " is absent";
  // Measured: 4.6 mm RMS over all 810 frames (goal 8 mm). Under the
  // sanitizers (147 s there before) every 6th frame (135) and a short fit:
  // measured 4.93 mm over those 135.
  if (kSanitized) {
    CalibrateRealTrial(bvh.string(), Models("cmu_bvh.markers41.yaml"), {shared_path}, 0.008,
                       "--max-frames 30 --max-iterations 10", 6);
  } else {
    CalibrateRealTrial(bvh.string(), Models("cmu_bvh.markers41.yaml"), {shared_path}, 0.008);
  }
}

TEST(SubjectToolRealData, PlugInGaitStaticAndWalkingOnHuman41) {
  MC_REQUIRE_SHARED_DATA("markers/PiG_Calibration-FlatFoot-Full.c3d");
  const std::filesystem::path walk =
      test::SharedDataDir() / "markers" / "PiG_Motion-FlatFoot-Full.c3d";
  if (!std::filesystem::exists(walk)) GTEST_SKIP() << walk << " is absent";
  // Measured: 7.6 mm RMS over both trials; human41's forearm has no twist,
  // so the wrist markers of the swinging arms fit worst (README).
  CalibrateRealTrial(Models("human41.yaml"), Models("human41.plugin_gait.yaml"),
                     {shared_path, walk}, 0.010);
}

}  // namespace
}  // namespace mc
