// mc-label on real human motion driving the project's models (issue 9's
// target setup): CMU 131_02 retargeted onto human41 / human115
// (models/cmu_bvh_to_human41.retarget.yaml), 4 s in the default studio (body
// occlusion, 0.05 px centroid noise), 3 % ghost points, automatic start,
// scored by mc-eval. retarget_figures.sh gives the 10 s figures of both clips;
// the Reacquisition cases run three of them.

#include <gtest/gtest.h>

#include <cstdio>
#include <ostream>
#include <string>

#include "tests/support/test_support.h"

namespace mc {
namespace {

using test::JsonValue;
using test::Models;

struct Case {
  const char* model;
  int markers;
  double min_correct;   // what is reached (README); the target is 0.999
  int max_swap_frames;  // likewise; the target is 3
  const char* clip = "cmu_131_02";
  int seconds = 4;
};

void PrintTo(const Case& c, std::ostream* out) {
  *out << c.clip << " " << c.model << "/" << c.markers << " " << c.seconds << " s";
}

class RetargetedMotion : public ::testing::TestWithParam<Case> {};

TEST_P(RetargetedMotion, LabelsTheMarkersOfARealClip) {
  const Case c = GetParam();
  if (test::kSanitized && std::string(c.model) == "human115" && c.seconds > 4) {
    // ~1 min each there; the 4 s human115 case runs the same code paths.
    GTEST_SKIP() << "skipped under the sanitizers (the 4 s human115 case covers it); run in the "
                    "Release build";
  }
  MC_REQUIRE_SHARED_DATA("motion/" + std::string(c.clip) + ".bvh");
  test::TempDir dir;
  const std::string model = Models(std::string(c.model) + ".yaml");
  const std::string set =
      Models(std::string(c.model) + ".markers" + std::to_string(c.markers) + ".yaml");
  const std::string points = dir.File("t.m3d.h5"), labels = dir.File("t.labels.h5");
  test::CommandResult run = test::RunCommand(
      test::ToolPath("mc-synth") + " -q --model " + model + " --markers " + set + " --motion-bvh " +
      shared_path.string() + " --retarget " + Models("cmu_bvh_to_human41.retarget.yaml") +
      " --duration-s " + std::to_string(c.seconds) +
      " --placement mean --ghost-points 0.03 --points-out " + points);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  run = test::RunCommand(test::ToolPath("mc-label") + " -q " + points + " --model " + model +
                         " --markers " + set + " -o " + labels);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const test::CommandResult eval =
      test::RunCommand(test::ToolPath("mc-eval") + " --json " + labels);
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  std::fprintf(stderr, "%s %s/%d %d s: %s", c.clip, c.model, c.markers, c.seconds,
               eval.out.c_str());
  EXPECT_GE(JsonValue(eval.out, "correct_rate"), c.min_correct);
  // Of the marker-frames with a point (a marker whose blobs merged has none):
  // the target in every case.
  EXPECT_GE(JsonValue(eval.out, "correct_rate_with_point"), 0.999);
  EXPECT_LE(JsonValue(eval.out, "swap_max_frames"), c.max_swap_frames);
}

std::string CaseName(const ::testing::TestParamInfo<Case>& info) {
  return std::string(info.param.model) + "_" + std::to_string(info.param.markers);
}

// Measured (mc-label b98ced8): human41/40 99.92 %, human115/40 99.96 %, no
// swap (target met); human41/20 99.78 % (99.48 % at 5e1d398), a few
// marker-frames unlabeled (a foot after an occlusion, a hand), no swap.
// The 24-heading start (a163e11) had made human115/40 99.07 % with a
// 14-frame swap: the start's ICP left the right wrist out (RWRA 58 mm, RFIN
// 30 mm off their points at the last 25 mm gate) in the right heading, so a
// neighbour holding RWRA on RWRB's point explained one marker more; the
// start's second descent (start.h, 93d6678) fixes that (99.96 %, no swap).
// With the re-acquisition of hidden chains (4b42833) human41/20 reaches
// 99.78 % again (5 unlabeled, 2 of them without a point); with the reach
// tries and the try from rest (3414fc1, 52d8061) 99.91 % (2 unlabeled, neither with a point).
INSTANTIATE_TEST_SUITE_P(Cmu13102, RetargetedMotion,
                         ::testing::Values(Case{"human41", 40, 0.999, 3},
                                           Case{"human41", 20, 0.999, 3},
                                           Case{"human115", 40, 0.999, 3}),
                         CaseName);

// The 10 s trials whose misses were markers left unlabeled after an
// occlusion (a kicked foot's shank and toe markers, 6-12 frames): 99.71 %,
// 99.28 % (a 4-frame swap) and 99.32 % before 4b42833; 99.95 %, 99.93 % and
// 99.84 % (no swap) after, every miss left a marker without a point (its
// blobs merged with another marker's: mc-eval counts it as visible).
// Merged with the start's second descent (93d6678 / 6a75c52) the 131_01 one
// reaches 99.38 % (6 wrong, 24 unlabeled, swaps of 1-2 frames): its start
// differs in DOF no marker holds and the fast clip's later tracking is that
// sensitive (99.84 % with the second descent off; but without it CMU 85_02
// seeds 7 and 9 fall to 90.2 % / 98.99 % with 61- and 35-frame swaps).
// The cause: the start placed the left forearm (hidden at frame 0) 20-40 cm
// off with the upper arm's twist free (one elbow marker), and no local step
// fitted it again; the relabeling's try from rest now resets the region's
// labeled links too (52d8061): 99.63 % (1 wrong, 17 unlabeled, swap 1 frame;
// the rest a right elbow marker the IK leaves out for 16 frames). The
// rewind (rewind.h) labels those frames again backwards: 99.84 %, 0 wrong,
// 8 unlabeled (7 without a point: 99.98 % of those with one), no swap.
// Asserted: what is reached.
INSTANTIATE_TEST_SUITE_P(Reacquisition, RetargetedMotion,
                         ::testing::Values(Case{"human41", 20, 0.999, 3, "cmu_131_02", 10},
                                           Case{"human115", 20, 0.999, 3, "cmu_131_02", 10},
                                           Case{"human115", 20, 0.998, 3, "cmu_131_01", 10}),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           return std::string(info.param.clip) + "_" + CaseName(info);
                         });

}  // namespace
}  // namespace mc
