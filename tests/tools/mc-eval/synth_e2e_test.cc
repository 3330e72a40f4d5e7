// End to end: the virtual studio (mc-synth) writes every stage file with its
// truth, and mc-eval scores each as a perfect stage would score, apart from
// the noise the studio was told to add.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "formats/stage/truth.h"
#include "tests/support/test_support.h"
#include "tests/tools/mc-eval/eval_test_data.h"

namespace mc {
namespace {

// The number after "key": in a flat JSON object; NaN for null; fails the test
// when the key is absent.
double JsonNumber(const std::string& json, const std::string& key) {
  const std::string needle = "\"" + key + "\": ";
  const size_t at = json.find(needle);
  if (at == std::string::npos) {
    ADD_FAILURE() << "no key '" << key << "' in " << json;
    return std::nan("");
  }
  const char* value = json.c_str() + at + needle.size();
  if (std::string(value, 4) == "null") return std::nan("");
  return std::strtod(value, nullptr);
}

class SynthEvalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(std::filesystem::exists(test::ToolPath("mc-synth")))
        << test::ToolPath("mc-synth") << " is not built";
  }

  // Runs mc-synth with `flags`, writing the four stage files `stem`.*.
  void Synth(const std::string& stem, const std::string& flags) {
    const test::CommandResult r = test::RunCommand(
        test::ToolPath("mc-synth") + " -q --duration-s 2 " + flags + " --centroids-out " +
        File(stem + ".c2d.h5") + " --points-out " + File(stem + ".m3d.h5") + " --labels-out " +
        File(stem + ".labels.h5") + " --pose-out " + File(stem + ".pose.h5"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }

  // mc-eval --json on `file`; the JSON object.
  std::string Eval(const std::string& file, const std::string& flags = "") {
    const test::CommandResult r =
        test::RunCommand(test::ToolPath("mc-eval") + " -q --json " + file + " " + flags);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(r.err.empty()) << r.err;
    return r.out;
  }

  std::string File(const std::string& name) const { return dir_.File(name); }

  test::TempDir dir_;
};

TEST_F(SynthEvalTest, ACleanStudioScoresPerfectlyUpToItsCentroidNoise) {
  // Blobs never merge, so every centroid error is the studio's noise.
  const double noise_px = 0.1;
  Synth("clean", "--seed 5 --merge-factor 0 --centroid-noise-px " + std::to_string(noise_px));

  const std::string c = Eval(File("clean.c2d.h5"));
  EXPECT_EQ(c.rfind("{\"kind\": \"centroids\"", 0), 0u) << c;
  EXPECT_EQ(JsonNumber(c, "detection_rate"), 1.0) << c;
  EXPECT_EQ(JsonNumber(c, "false_blobs"), 0.0) << c;
  EXPECT_NEAR(JsonNumber(c, "rms_x_px"), noise_px, 0.2 * noise_px) << c;
  EXPECT_NEAR(JsonNumber(c, "rms_y_px"), noise_px, 0.2 * noise_px) << c;
  EXPECT_NEAR(JsonNumber(c, "rms_px"), std::sqrt(2.0) * noise_px, 0.2 * std::sqrt(2.0) * noise_px)
      << c;  // the 2D error of two independent axes
  EXPECT_NEAR(JsonNumber(c, "bias_x_px"), 0.0, 0.1 * noise_px) << c;
  EXPECT_LT(JsonNumber(c, "max_px"), 6 * noise_px) << c;
  EXPECT_GT(JsonNumber(c, "visible"), 1000) << c;

  const std::string p = Eval(File("clean.m3d.h5"));
  EXPECT_EQ(JsonNumber(p, "missed_rate"), 0.0) << p;
  EXPECT_EQ(JsonNumber(p, "ghost_rate"), 0.0) << p;
  EXPECT_GT(JsonNumber(p, "rms_mm"), 0.0) << p;  // triangulated from noisy centroids
  EXPECT_LT(JsonNumber(p, "max_mm"), 5.0) << p;

  const std::string l = Eval(File("clean.labels.h5"));
  EXPECT_EQ(JsonNumber(l, "correct_rate"), 1.0) << l;
  EXPECT_EQ(JsonNumber(l, "correct_rate_with_point"), 1.0) << l;
  EXPECT_EQ(JsonNumber(l, "marker_frames_with_point"), JsonNumber(l, "marker_frames")) << l;
  EXPECT_EQ(JsonNumber(l, "wrong"), 0.0) << l;
  EXPECT_EQ(JsonNumber(l, "swaps"), 0.0) << l;
  EXPECT_EQ(JsonNumber(l, "unlabeled"), 0.0) << l;
  EXPECT_EQ(JsonNumber(l, "rms_mm"), 0.0) << l;

  const std::string q = Eval(File("clean.pose.h5"));
  EXPECT_GT(JsonNumber(q, "joints"), 10) << q;
  EXPECT_NEAR(JsonNumber(q, "angle_max_deg"), 0.0, 1e-6) << q;
  EXPECT_EQ(JsonNumber(q, "root_max_mm"), 0.0) << q;
  EXPECT_EQ(JsonNumber(q, "unscored_frames"), 0.0) << q;

  // The labels file against itself agrees completely.
  const std::string a = Eval(File("clean.labels.h5"), "--against " + File("clean.labels.h5"));
  EXPECT_EQ(JsonNumber(a, "agree_rate"), 1.0) << a;
}

TEST_F(SynthEvalTest, CountsTheStudiosGhostsAndLabelNoise) {
  Synth("rough",
        "--seed 9 --merge-factor 0 --ghosts 0.05 --ghost-points 0.05 --dropout 0.05 "
        "--missing-camera-frames 0.05 --label-noise-m 0.002");
  // The studio's own account of its ghosts, from the truth it wrote.
  const std::optional<TruthData> c2d_truth = ReadTruth(File("rough.c2d.h5"));
  const std::optional<TruthData> m3d_truth = ReadTruth(File("rough.m3d.h5"));
  ASSERT_TRUE(c2d_truth && m3d_truth);
  double ghost_blobs = 0, ghost_points = 0;
  for (int32_t m : c2d_truth->centroid_marker) ghost_blobs += m == kTruthGhost;
  for (int32_t m : m3d_truth->point_marker) ghost_points += m == kTruthGhost;
  ASSERT_GT(ghost_blobs, 0);
  ASSERT_GT(ghost_points, 0);

  const std::string c = Eval(File("rough.c2d.h5"));
  EXPECT_EQ(JsonNumber(c, "false_blobs"), ghost_blobs) << c;
  EXPECT_GT(JsonNumber(c, "missing_camera_frames"), 0) << c;
  EXPECT_EQ(JsonNumber(c, "detection_rate"), 1.0) << c;  // dropped views are not visible

  const std::string p = Eval(File("rough.m3d.h5"));
  EXPECT_EQ(JsonNumber(p, "ghosts"), ghost_points) << p;
  EXPECT_EQ(JsonNumber(p, "missed"), 0.0) << p;

  // Labels 2 mm per axis off: the 3D error RMS is sqrt(3) * 2 mm.
  const std::string l = Eval(File("rough.labels.h5"));
  EXPECT_EQ(JsonNumber(l, "correct_rate"), 1.0) << l;
  EXPECT_NEAR(JsonNumber(l, "rms_mm"), std::sqrt(3.0) * 2.0, 0.2 * std::sqrt(3.0) * 2.0) << l;
  // A 3 mm gate turns the noisiest labels wrong.
  const std::string tight = Eval(File("rough.labels.h5"), "--gate-mm 3");
  EXPECT_LT(JsonNumber(tight, "correct_rate"), 0.9) << tight;
  EXPECT_GT(JsonNumber(tight, "wrong"), 0) << tight;
}

TEST_F(SynthEvalTest, ACopyWithoutTruthNeedsTruthAndScoresTheSameWithIt) {
  Synth("t", "--seed 2");
  CopyWithoutTruth(File("t.m3d.h5"), File("bare.m3d.h5"));
  const test::CommandResult r =
      test::RunCommand(test::ToolPath("mc-eval") + " " + File("bare.m3d.h5"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, File("bare.m3d.h5") + ": root attribute 'inputs'");
  EXPECT_CONTAINS(r.err, "--truth");

  const std::string own = Eval(File("t.m3d.h5"));
  const std::string given = Eval(File("bare.m3d.h5"), "--truth " + File("t.m3d.h5"));
  EXPECT_EQ(JsonNumber(given, "rms_mm"), JsonNumber(own, "rms_mm"));
  EXPECT_EQ(JsonNumber(given, "missed"), JsonNumber(own, "missed"));
  EXPECT_CONTAINS(given, "\"truth_found_by\": \"--truth\"");
}

}  // namespace
}  // namespace mc
