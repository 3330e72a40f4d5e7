// mc-label on real marker data (issue 9): the CMU 85_02 and Plug-in Gait walk
// C3D files, labels stripped, the points of every frame shuffled, 5 % of them
// dropped and 3 % ghosts added (mc-import --as-points), labeled with the
// subject model calibrated from the same files (mc-calibrate subject), scored
// by mc-eval against the files' own labels. Five seeds of damage per trial,
// pooled. Skipped without ../shared/data. figures.sh here prints every seed,
// and the uncalibrated template for comparison.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/support/test_support.h"

namespace mc {
namespace {

using test::JsonValue;
using test::Models;

std::string Markers(const std::string& name) {
  return (test::SharedDataDir() / "markers" / name).string();
}

// The number after "key": in mc-eval's JSON line.

void RunTool(const std::string& command) {
  const test::CommandResult run = test::RunCommand(command);
  ASSERT_EQ(run.exit_code, 0) << command << "\n" << run.err;
}

// mc-eval's labels figures pooled over the seeds.
struct Pooled {
  double marker_frames = 0, correct = 0, wrong = 0, unlabeled = 0, wrong_unseen = 0;
  double swap_max_frames = 0;
  double CorrectRate() const { return correct / marker_frames; }
};

// Imports `c3d` as damaged points with each seed, labels it with `model`
// and scores it; prints one line per seed.
Pooled LabelDamagedTrial(const test::TempDir& dir, const std::string& c3d, const std::string& model,
                         const std::vector<int>& seeds) {
  Pooled pooled;
  for (const int seed : seeds) {
    const std::string points = dir.File("s" + std::to_string(seed) + ".m3d.h5");
    const std::string labels = dir.File("s" + std::to_string(seed) + ".labels.h5");
    RunTool(
        test::ToolPath("mc-import") + " -q " + c3d + " -o " + points +
        " --strip-subject-prefix --as-points --shuffle --drop-fraction 0.05 --ghost-fraction 0.03"
        " --seed " +
        std::to_string(seed));
    RunTool(test::ToolPath("mc-label") + " -q " + points + " --model " + model + " --up z -o " +
            labels);
    const test::CommandResult eval =
        test::RunCommand(test::ToolPath("mc-eval") + " --json " + labels);
    EXPECT_EQ(eval.exit_code, 0) << eval.err;
    std::fprintf(stderr, "seed %d: %s", seed, eval.out.c_str());
    pooled.marker_frames += JsonValue(eval.out, "marker_frames");
    pooled.correct += JsonValue(eval.out, "correct");
    pooled.wrong += JsonValue(eval.out, "wrong");
    pooled.unlabeled += JsonValue(eval.out, "unlabeled");
    pooled.wrong_unseen += JsonValue(eval.out, "wrong_unseen");
    pooled.swap_max_frames =
        std::max(pooled.swap_max_frames, JsonValue(eval.out, "swap_max_frames"));
  }
  std::fprintf(stderr,
               "pooled over %zu seeds: correct %.4f %% of %.0f visible marker-frames, wrong %.0f, "
               "unlabeled %.0f, wrong while unseen %.0f, longest swap %.0f frames\n",
               seeds.size(), 100 * pooled.CorrectRate(), pooled.marker_frames, pooled.wrong,
               pooled.unlabeled, pooled.wrong_unseen, pooled.swap_max_frames);
  return pooled;
}

// Labels files of `c3d_files` (subject prefix stripped) as mc-calibrate's trials.
std::string ImportTrials(const test::TempDir& dir, const std::vector<std::string>& c3d_files) {
  std::string trials;
  for (size_t i = 0; i < c3d_files.size(); ++i) {
    const std::string labels = dir.File("trial" + std::to_string(i) + ".labels.h5");
    RunTool(test::ToolPath("mc-import") + " -q " + c3d_files[i] + " -o " + labels +
            " --strip-subject-prefix");
    trials += " --trial " + labels;
  }
  return trials;
}

const std::vector<int> kSeeds = {1, 2, 3, 4, 5};
// Under the sanitizers one seed (the five take ~2 min there): the same code
// paths, the pooled targets per seed.
const std::vector<int> kSanitizedSeeds = {1};

TEST(LabelRealData, PlugInGaitWalkWithTheCalibratedHuman41) {
  MC_REQUIRE_SHARED_DATA("markers/PiG_Motion-FlatFoot-Full.c3d");
  const std::string static_trial = Markers("PiG_Calibration-FlatFoot-Full.c3d");
  if (!std::filesystem::exists(static_trial)) GTEST_SKIP() << static_trial << " is absent";
  test::TempDir dir;
  const std::string trials = ImportTrials(dir, {static_trial, shared_path.string()});
  const std::string model = dir.File("subject.yaml");
  RunTool(test::ToolPath("mc-calibrate") + " -q subject " + Models("human41.yaml") + " --markers " +
          Models("human41.plugin_gait.yaml") + trials + " -o " + model +
          " --max-frames 100 --max-iterations 20 --threads 2");
  const Pooled pooled = LabelDamagedTrial(dir, shared_path.string(), model,
                                          test::kSanitized ? kSanitizedSeeds : kSeeds);
  // The target. Measured 99.99 %, nothing wrong, no swap (mc-label a163e11).
  // With 12 start headings a calibrated model differing in its last digits
  // (threaded sums) flipped seed 2 to 99.27 % with a 17-frame swap; the
  // LabelPerturbedModel tests guard that.
  EXPECT_GE(pooled.CorrectRate(), 0.999);
  EXPECT_LE(pooled.swap_max_frames, 3);
  EXPECT_LE(pooled.wrong_unseen, 0.001 * pooled.marker_frames);
}

TEST(LabelRealData, Cmu8502WithTheCalibratedCmuSkeleton) {
#if defined(__SANITIZE_ADDRESS__)
  // ~25 min under ASan on the 2-core CI machine (the calibration of the 96-DOF
  // skeleton and 5 labelings of 810 frames); the stages' own tests cover them
  // under the sanitizers, this one gives the Release figures.
  GTEST_SKIP() << "skipped under the sanitizers (too slow); run in the Release build";
#endif
  MC_REQUIRE_SHARED_DATA("markers/cmu_85_02.c3d");
  const std::filesystem::path bvh = test::SharedDataDir() / "motion" / "cmu_131_01.bvh";
  if (!std::filesystem::exists(bvh)) GTEST_SKIP() << bvh << " is absent";
  test::TempDir dir;
  const std::string trials = ImportTrials(dir, {shared_path.string()});
  const std::string model = dir.File("subject.yaml");
  RunTool(test::ToolPath("mc-calibrate") + " -q subject " + bvh.string() + " --markers " +
          Models("cmu_bvh.markers41.yaml") + trials + " -o " + model +
          " --max-frames 100 --max-iterations 20 --threads 2");
  const Pooled pooled = LabelDamagedTrial(dir, shared_path.string(), model, kSeeds);
  // Measured 99.996 % pooled (Release, mc-label 52d8061), longest swap 1
  // frame: the targets are met. Before: 99.98 % and 6 frames (seed 3's left
  // foot turned at frames 597-603, gone since the relabeling's try from rest
  // resets the region's labeled links too); seed 2's 9-frame LWRA/LFIN swap
  // ended after 1 frame with the swap check's residual pairs; with 12 start
  // headings 97.98 % and 77 frames. Asserted: what is reached, so that a
  // regression fails.
  EXPECT_GE(pooled.CorrectRate(), 0.9999);
  EXPECT_LE(pooled.swap_max_frames, 3);
  EXPECT_LE(pooled.wrong_unseen, 0.002 * pooled.marker_frames);
}

}  // namespace
}  // namespace mc
