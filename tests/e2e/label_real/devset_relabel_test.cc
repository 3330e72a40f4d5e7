// A regression guard from issue 21's development set that needs no
// ../shared/data: BTKData's shd01.c3d (tests/data/devset, Vicon Plug-in Gait
// upper body, 27 markers, 250 Hz, fast arm motion) with its labels stripped,
// shuffled, 5 % dropped and 3 % ghosts added, labeled with human41 calibrated
// from the trial's own labels on the links-only marker set
// devset_markers/pig_upper27.yaml, scored by mc-eval. devset.sh prints this and
// every other trial of the set.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "tests/support/test_support.h"

namespace mc {
namespace {

using test::JsonValue;
using test::Models;

void RunTool(const std::string& command) {
  const test::CommandResult run = test::RunCommand(command);
  ASSERT_EQ(run.exit_code, 0) << command << "\n" << run.err;
}

TEST(LabelDevset, PlugInGaitUpperBodyAt250HzWithLinksOnlyMarkers) {
#if defined(__SANITIZE_ADDRESS__)
  // 170 s under ASan+UBSan with two seeds (the calibration ~55 s, each
  // labeling of 237 frames ~60 s, on the shared 2-core machine); the stages'
  // own tests cover them under the sanitizers, this one guards the figure.
  GTEST_SKIP() << "skipped under the sanitizers (too slow); run in the Release build";
#endif
  const std::string c3d = (test::SourceDir() / "tests/data/devset/shd01.c3d").string();
  const std::string markers =
      (test::SourceDir() / "tests/e2e/label_real/devset_markers/pig_upper27.yaml").string();
  const std::vector<int> seeds = {1, 2, 3, 4, 5};
  test::TempDir dir;
  const std::string labels = dir.File("trial.labels.h5");
  const std::string model = dir.File("subject.yaml");
  RunTool(test::ToolPath("mc-import") + " -q " + c3d + " -o " + labels + " --strip-subject-prefix");
  RunTool(test::ToolPath("mc-calibrate") + " -q subject " + Models("human41.yaml") + " --markers " +
          markers + " --trial " + labels + " -o " + model +
          " --max-frames 100 --max-iterations 20 --threads 2");
  double with_point = 0, correct = 0, wrong = 0, swap_max = 0, worst_seed = 1;
  for (const int seed : seeds) {
    const std::string points = dir.File("s" + std::to_string(seed) + ".m3d.h5");
    const std::string out = dir.File("s" + std::to_string(seed) + ".labels.h5");
    RunTool(test::ToolPath("mc-import") + " -q " + c3d + " -o " + points +
            " --strip-subject-prefix --as-points --shuffle --drop-fraction 0.05"
            " --ghost-fraction 0.03 --seed " +
            std::to_string(seed));
    RunTool(test::ToolPath("mc-label") + " -q " + points + " --model " + model + " --up z -o " +
            out);
    const test::CommandResult eval = test::RunCommand(test::ToolPath("mc-eval") + " --json " + out);
    ASSERT_EQ(eval.exit_code, 0) << eval.err;
    std::fprintf(stderr, "seed %d: %s\n", seed, eval.out.c_str());
    with_point += JsonValue(eval.out, "marker_frames_with_point");
    correct += JsonValue(eval.out, "correct_with_point");
    worst_seed = std::min(worst_seed, JsonValue(eval.out, "correct_with_point") /
                                          JsonValue(eval.out, "marker_frames_with_point"));
    wrong += JsonValue(eval.out, "wrong");
    swap_max = std::max(swap_max, JsonValue(eval.out, "swap_max_frames"));
  }
  std::fprintf(stderr,
               "pooled: correct %.3f %% of the marker-frames with a point, longest swap %.0f\n",
               100 * correct / with_point, swap_max);
  // Issue 21's targets are 99.9 % on every seed and no wrong run over 3
  // frames. Before the track check (track_check.h) 99.68 %: RWRA left
  // unlabeled 20 frames a seed while its point drifts from its rigid place
  // (human41's forearm does not pronate, and RWRA is the radial one of the
  // wrist pair), seed 2's head turned for 2 frames.
  // With the calibration's soft joint-limit bound for links-only sets
  // (subject_bundle.h, limit_sigma) RWRA is dropped in frames 134-198, and
  // the hand's RFIN took its point in 1-5 of them, which made the track
  // check take the whole gap for a 57-65 frame exchange and give nothing
  // back: 98.929, 100, 99.257, 99.028, 100 %. Since the check counts only
  // the frames another marker holds, 100 % on all five. Before fbd24c1 the
  // calibrated model's last digits depended on the tool's path, and seed 1
  // went from 99.918 % to 94.3 % (the head turned, 26 frames) with them: the
  // labeling is that sensitive.
  EXPECT_EQ(wrong, 0);
  EXPECT_LE(swap_max, 3);
  EXPECT_GE(worst_seed, 0.999);
}

}  // namespace
}  // namespace mc
