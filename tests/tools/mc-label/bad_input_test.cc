// mc-label on bad input: clear messages naming the file and what to do,
// non-zero exit codes from the binary, and frames that cannot be labeled
// flagged rather than fatal.

#include <gtest/gtest.h>

#include <random>

#include "formats/stage/points_file.h"
#include "formats/stage/provenance.h"
#include "tests/support/expect_error.h"
#include "tests/tools/mc-label/label_trial.h"

namespace mc {
namespace {

using test::ModelPath;

LabelOptions Options(const test::TempDir& dir, const std::string& input,
                     const std::string& model = ModelPath("human41")) {
  LabelOptions options;
  options.input_path = input;
  options.model_path = model;
  options.output_path = dir.File("out.labels.h5");
  return options;
}

// Rewrites a points file through `edit`.
void Rewrite(const std::string& in, const std::string& out,
             const std::function<void(PointsData*)>& edit) {
  PointsData data = ReadPointsFile(in);
  edit(&data);
  WritePointsFile(out, data, ReadProvenance(in));
}

class LabelBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    test::TrialSpec spec;
    spec.duration_s = 1.5;
    test::SynthesizePoints(spec, dir_, "t");
    input_ = dir_.File("t.input.m3d.h5");
  }
  test::TempDir dir_;
  std::string input_;
};

TEST_F(LabelBadInput, PointsWithoutCalibrationNeedTheUpAxis) {
  const std::string bare = dir_.File("bare.m3d.h5");
  Rewrite(input_, bare, [](PointsData* d) { d->trial.calibration_yaml.clear(); });
  const InputError error = test::ExpectInputError([&] { RunLabel(Options(dir_, bare)); });
  EXPECT_EQ(error.file(), bare);
  EXPECT_EQ(error.place(), "/calibration");
  EXPECT_CONTAINS(error.remedy(), "--up z");
  EXPECT_FALSE(std::filesystem::exists(dir_.File("out.labels.h5")));
  // With the up axis given it labels.
  LabelOptions options = Options(dir_, bare);
  options.up_axis = "z";
  const LabelSummary summary = RunLabel(options);
  EXPECT_GT(summary.labeled_marker_frames, 0.99 * summary.frames * summary.markers);
}

TEST_F(LabelBadInput, ModelWithFewerThanThreeMarkers) {
  const std::string model = dir_.File("two.yaml");
  test::WriteTextFile(model,
                      "format: mc.model\nformat_version: 1\nname: stick\nlinks:\n"
                      "  - {name: base, joint: free}\nmarkers:\n"
                      "  - {name: A, link: base, offset: [0, 0, 0]}\n"
                      "  - {name: B, link: base, offset: [0.1, 0, 0]}\n");
  const InputError error = test::ExpectInputError([&] { RunLabel(Options(dir_, input_, model)); });
  EXPECT_EQ(error.file(), model);
  EXPECT_CONTAINS(error.problem(), "at least 3");
}

// Keeps the first `frames` frames of `data`.
void KeepFirstFrames(PointsData* data, int64_t frames) {
  data->trial.frame_index.resize(frames);
  data->offsets.resize(frames + 1);
  const int64_t points = data->offsets.back();
  data->position.resize(points);
  data->residual_px.resize(points);
  data->ray_distance_m.resize(points);
  data->ray_offsets.resize(points + 1);
  const int64_t rays = data->ray_offsets.back();
  data->ray_camera.resize(rays);
  data->ray_centroid.resize(rays);
}

TEST_F(LabelBadInput, SubjectThatNeverAppears) {
  const std::string noise = dir_.File("noise.m3d.h5");
  Rewrite(input_, noise, [](PointsData* d) {
    // 10 frames: a search in every one (each costs ~3 s under ASan).
    KeepFirstFrames(d, 10);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1.5, 1.5);
    for (Eigen::Vector3d& x : d->position) x = Eigen::Vector3d(u(rng), u(rng), 1 + u(rng) / 1.5);
  });
  const InputError error = test::ExpectInputError([&] { RunLabel(Options(dir_, noise)); });
  EXPECT_EQ(error.file(), noise);
  EXPECT_CONTAINS(error.problem(), "never appears");
  EXPECT_FALSE(std::filesystem::exists(dir_.File("out.labels.h5")));
}

TEST_F(LabelBadInput, EmptyFramesAreUnlabeledNotFatal) {
  const std::string holes = dir_.File("holes.m3d.h5");
  constexpr int64_t kFirst = 20, kLast = 25;  // frames without any point
  Rewrite(input_, holes, [](PointsData* d) {
    PointsData out = *d;
    out.offsets = {0};
    out.position.clear();
    out.residual_px.clear();
    out.ray_distance_m.clear();
    out.ray_offsets = {0};
    out.ray_camera.clear();
    out.ray_centroid.clear();
    for (int64_t t = 0; t < d->num_frames(); ++t) {
      if (t < kFirst || t > kLast) {
        for (int64_t p = d->offsets[t]; p < d->offsets[t + 1]; ++p) {
          out.position.push_back(d->position[p]);
          out.residual_px.push_back(d->residual_px[p]);
          out.ray_distance_m.push_back(d->ray_distance_m[p]);
          for (int64_t r = d->ray_offsets[p]; r < d->ray_offsets[p + 1]; ++r) {
            out.ray_camera.push_back(d->ray_camera[r]);
            out.ray_centroid.push_back(d->ray_centroid[r]);
          }
          out.ray_offsets.push_back(static_cast<int64_t>(out.ray_camera.size()));
        }
      }
      out.offsets.push_back(out.num_points());
    }
    *d = out;
  });
  RunLabel(Options(dir_, holes));
  const LabelsData labels = ReadLabelsFile(dir_.File("out.labels.h5"));
  int64_t after = 0;
  for (int t = 0; t < labels.num_frames; ++t) {
    for (int m = 0; m < labels.num_markers(); ++m) {
      const int64_t slot = labels.Slot(t, m);
      if (t >= kFirst && t <= kLast) {
        EXPECT_EQ(labels.point_index[slot], -1);
        EXPECT_EQ(labels.flags[slot], 0);
        EXPECT_TRUE(std::isnan(labels.position[3 * slot]));
      } else if (t > kLast && labels.point_index[slot] >= 0) {
        ++after;
      }
    }
  }
  // Tracking goes on after the gap.
  EXPECT_GT(after, 0.95 * (labels.num_frames - kLast - 1) * labels.num_markers());
}

TEST_F(LabelBadInput, BinaryExitCodes) {
  const std::string bin = test::ToolPath("mc-label");
  const std::string out = dir_.File("cli.labels.h5");
  test::CommandResult ok =
      test::RunCommand(bin + " -q " + input_ + " --model " + ModelPath("human41") + " -o " + out);
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  test::CommandResult usage = test::RunCommand(
      bin + " " + input_ + " --model " + ModelPath("human41") + " -o " + out + " --start sideways");
  EXPECT_EQ(usage.exit_code, 2);
  EXPECT_CONTAINS(usage.err, "--start");
  // A labels file is not a points file.
  test::CommandResult wrong = test::RunCommand(bin + " " + out + " --model " +
                                               ModelPath("human41") + " -o " + dir_.File("x.h5"));
  EXPECT_EQ(wrong.exit_code, 1);
  EXPECT_CONTAINS(wrong.err, "mc.points");
}

}  // namespace
}  // namespace mc
