// mc-label on real human motion driving the project's models (issue 9's
// target setup): CMU 131_02 retargeted onto human41 / human115
// (models/cmu_bvh_to_human41.retarget.yaml), 4 s in the default studio (body
// occlusion, 0.05 px centroid noise), 3 % ghost points, automatic start,
// scored by mc-eval. retarget_figures.sh gives the 10 s figures of both clips.

#include <gtest/gtest.h>

#include <cstdio>
#include <ostream>
#include <string>

#include "tests/support/test_support.h"

namespace mc {
namespace {

std::string Models(const std::string& name) {
  return (test::SourceDir() / "models" / name).string();
}

double JsonValue(const std::string& json, const std::string& key) {
  const size_t at = json.find("\"" + key + "\":");
  if (at == std::string::npos) return -1;
  return std::stod(json.substr(at + key.size() + 3));
}

struct Case {
  const char* model;
  int markers;
  double min_correct;   // what is reached (README); the target is 0.999
  int max_swap_frames;  // likewise; the target is 3
};

void PrintTo(const Case& c, std::ostream* out) { *out << c.model << "/" << c.markers; }

class RetargetedMotion : public ::testing::TestWithParam<Case> {};

TEST_P(RetargetedMotion, LabelsTheMarkersOfARealClip) {
  MC_REQUIRE_SHARED_DATA("motion/cmu_131_02.bvh");
  const Case c = GetParam();
  test::TempDir dir;
  const std::string model = Models(std::string(c.model) + ".yaml");
  const std::string set =
      Models(std::string(c.model) + ".markers" + std::to_string(c.markers) + ".yaml");
  const std::string points = dir.File("t.m3d.h5"), labels = dir.File("t.labels.h5");
  test::CommandResult run = test::RunCommand(
      test::ToolPath("mc-synth") + " -q --model " + model + " --markers " + set + " --motion-bvh " +
      shared_path.string() + " --retarget " + Models("cmu_bvh_to_human41.retarget.yaml") +
      " --duration 4 --ghost-points 0.03 --points " + points);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  run = test::RunCommand(test::ToolPath("mc-label") + " -q " + points + " --model " + model +
                         " --markers " + set + " -o " + labels);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const test::CommandResult eval =
      test::RunCommand(test::ToolPath("mc-eval") + " --json " + labels);
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  std::fprintf(stderr, "%s/%d: %s", c.model, c.markers, eval.out.c_str());
  EXPECT_GE(JsonValue(eval.out, "correct_rate"), c.min_correct);
  EXPECT_LE(JsonValue(eval.out, "swap_max_frames"), c.max_swap_frames);
}

// Measured (Release): human41/40 99.91 %, no swap (target met); human41/20
// 99.57 %, one 1-frame swap (a few marker-frames unlabeled: a foot after an
// occlusion, a hand); human115/40 99.96 %, no swap (target met). The
// 24-heading start (a163e11) had made human115/40 99.07 % with a 14-frame
// swap: the start's ICP left the right wrist out (RWRA 58 mm, RFIN 30 mm
// off their points at the last 25 mm gate) in the right heading, so a
// neighbour holding RWRA on RWRB's point explained one marker more; the
// start's second descent (start.h) fixes that.
INSTANTIATE_TEST_SUITE_P(Cmu13102, RetargetedMotion,
                         ::testing::Values(Case{"human41", 40, 0.999, 3},
                                           Case{"human41", 20, 0.99, 3},
                                           Case{"human115", 40, 0.999, 3}),
                         [](const auto& info) {
                           return std::string(info.param.model) + "_" +
                                  std::to_string(info.param.markers);
                         });

}  // namespace
}  // namespace mc
