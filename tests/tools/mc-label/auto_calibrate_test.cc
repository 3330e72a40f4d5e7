// mc-label --auto-calibrate (issue 20): one command from unlabeled points and
// a template to labels, the subject calibrated from the same trial first.
// The Plug-in Gait walk (labels stripped and shuffled, 5 % dropped, 3 %
// ghosts) with the uncalibrated human41 template, which alone does not start
// on it; scored by mc-eval against the file's own labels. Skipped without
// ../shared/data.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/kinematics/model.h"
#include "formats/subject/model_file.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

using test::JsonValue;
using test::Models;

TEST(LabelAutoCalibrate, PlugInGaitWalkFromTheTemplateInOneCommand) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "skipped under the sanitizers (minutes); run in the Release build";
#endif
  MC_REQUIRE_SHARED_DATA("markers/PiG_Motion-FlatFoot-Full.c3d");
  test::TempDir dir;
  const std::string points = dir.File("walk.m3d.h5"), labels = dir.File("walk.labels.h5");
  const std::string subject = dir.File("subject.yaml"), report = dir.File("r.json");
  const test::CommandResult import = test::RunCommand(
      test::ToolPath("mc-import") + " -q " + shared_path.string() + " -o " + points +
      " --strip-subject-prefix --as-points --shuffle --drop-fraction 0.05 --ghost-fraction 0.03 "
      "--seed 2");
  ASSERT_EQ(import.exit_code, 0) << import.err;
  const std::string label = test::ToolPath("mc-label") + " " + points + " --model " +
                            Models("human41.yaml") + " --markers " +
                            Models("human41.plugin_gait.yaml") + " --up z --threads 2 -o " + labels;
  // The template alone: the subject never appears.
  const test::CommandResult plain = test::RunCommand(label);
  EXPECT_EQ(plain.exit_code, 1);
  EXPECT_CONTAINS(plain.err, "never appears");
  EXPECT_FALSE(std::filesystem::exists(labels));

  const test::CommandResult run = test::RunCommand(label + " --auto-calibrate --subject-out " +
                                                   subject + " --calibration-report " + report);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_CONTAINS(run.err, "converged");
  const test::CommandResult eval =
      test::RunCommand(test::ToolPath("mc-eval") + " --json " + labels);
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  std::fprintf(stderr, "%s", eval.out.c_str());
  EXPECT_GE(JsonValue(eval.out, "correct_rate"), 0.999);
  EXPECT_LE(JsonValue(eval.out, "swap_max_frames"), 3);
  const Model model = ReadModelFile(subject);  // usable by mc-label and mc-solve
  EXPECT_EQ(model.num_markers(), 35);
  // Scaled first: this subject stands 1.43 m, the template 1.65 m.
  EXPECT_NEAR(JsonValue(test::RunCommand("cat " + report).out, "cloud_height_m"), 1.43, 0.05);
}

TEST(LabelAutoCalibrate, ItsOutputsNeedTheFlag) {
  test::TempDir dir;
  const test::CommandResult run =
      test::RunCommand(test::ToolPath("mc-label") + " x.m3d.h5 --model " + Models("human41.yaml") +
                       " -o " + dir.File("x.labels.h5") + " --subject-out " + dir.File("s.yaml"));
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_CONTAINS(run.err, "--auto-calibrate");
}

}  // namespace
}  // namespace mc
