// mc-centroid as a stage: on the virtual studio's frames (scored against the
// truth, and on a copy without the truth), what it carries forward, damaged
// and missing camera-frames, bad inputs, image sequences, masks, threads, and
// the command line.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "formats/hdf5/hdf5_file.h"
#include "formats/stage/centroids_file.h"
#include "formats/stage/frames_file.h"
#include "formats/stage/provenance.h"
#include "formats/stage/truth.h"
#include "mocap/version.h"
#include "tests/support/damage_chunk.h"
#include "tests/support/expect_error.h"
#include "tests/support/refilter_dataset.h"
#include "tests/support/test_support.h"
#include "tests/tools/mc-centroid/centroid_test_util.h"
#include "tools/mc-centroid/centroid.h"
#include "tools/mc-centroid/mask.h"
#include "tools/mc-eval/score_centroids.h"
#include "tools/mc-synth/synth.h"

namespace mc {
namespace {

// A 2 s studio10 trial rendered by the virtual studio (in-process).
void SynthFrames(const std::string& path, bool occlusion, uint64_t seed) {
  SynthOptions synth;
  synth.duration_s = 2;
  synth.frames_path = path;
  synth.studio.centroid_noise_px = 0;
  synth.studio.body_occlusion = occlusion;
  synth.studio.seed = seed;
  synth.render.noise_dn = 2;
  synth.threads = 2;
  RunSynth(synth);
}

CentroidSummary Centroid(const std::string& in, const std::string& out, int threads = 2) {
  CentroidOptions options;
  options.input_path = in;
  options.output_path = out;
  options.threads = threads;
  options.command_line = "mc-centroid " + in + " -o " + out;
  return RunCentroid(options);
}

class StudioTrial : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    SynthFrames(dir_->File("open.frames.h5"), false, 3);
    SynthFrames(dir_->File("body.frames.h5"), true, 4);
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string File(const std::string& name) { return dir_->File(name); }
  static test::TempDir* dir_;
};
test::TempDir* StudioTrial::dir_ = nullptr;

TEST_F(StudioTrial, FindsTheStudiosMarkersAsTheTruthHasThem) {
  for (const char* stem : {"open", "body"}) {
    const std::string frames = File(std::string(stem) + ".frames.h5");
    const std::string out = File(std::string(stem) + ".c2d.h5");
    const CentroidSummary summary = Centroid(frames, out);
    EXPECT_EQ(summary.frames, 60);
    EXPECT_EQ(summary.processed, summary.camera_frames);
    const CentroidsData data = ReadCentroidsFile(out);
    const std::optional<TruthData> truth = ReadTruth(frames);
    ASSERT_TRUE(truth.has_value());
    const CentroidScore score = ScoreCentroids(data, *truth, 1.0);
    // Detection of markers that no other marker's image touches: nearest
    // other visible projection at least 6 px away (blob radius ~2.4 px here).
    int64_t isolated = 0, isolated_found = 0;
    double sum_sq = 0;
    for (int64_t t = 0; t < data.num_frames(); ++t) {
      for (int c = 0; c < data.num_cameras(); ++c) {
        const IndexRange range = truth->Projections(t, c);
        const std::span<const mc::Centroid> found = data.Range(t, c);
        for (int64_t p = range.begin; p < range.end; ++p) {
          if (!truth->projection_visible[p]) continue;
          const Eigen::Vector2d at(truth->projection_x[p], truth->projection_y[p]);
          double nearest_other = 1e9;
          for (int64_t q = range.begin; q < range.end; ++q) {
            if (q == p || !truth->projection_visible[q]) continue;
            nearest_other = std::min(nearest_other, std::hypot(truth->projection_x[q] - at.x(),
                                                               truth->projection_y[q] - at.y()));
          }
          if (nearest_other < 6.0) continue;
          ++isolated;
          double best = 1e9;
          for (const mc::Centroid& centroid : found) {
            best = std::min(best, std::hypot(centroid.x - at.x(), centroid.y - at.y()));
          }
          if (best <= 1.0) {
            ++isolated_found;
            sum_sq += best * best;
          }
        }
      }
    }
    const double rate = static_cast<double>(isolated_found) / isolated;
    const double rms = std::sqrt(sum_sq / isolated_found);
    std::printf(
        "[ figures ] studio10 %s: detected %.3f %% of all %lld visible, %.4f %% of %lld "
        "isolated (RMS %.4f px); false blobs %lld in %lld camera-frames; RMS all %.4f px\n",
        stem, 100 * score.detection_rate, static_cast<long long>(score.visible), 100 * rate,
        static_cast<long long>(isolated), rms, static_cast<long long>(score.false_blobs),
        static_cast<long long>(score.camera_frames), score.rms_px);
    EXPECT_GE(rate, 0.999) << stem;
    EXPECT_LE(rms, 0.03) << stem;
    EXPECT_GE(score.detection_rate, 0.99) << stem;
    EXPECT_LE(score.false_blob_rate, 0.05) << stem;
    EXPECT_LE(std::abs(score.bias_x_px), 0.005) << stem;
    EXPECT_LE(std::abs(score.bias_y_px), 0.005) << stem;
  }
}

TEST_F(StudioTrial, ACopyWithoutTheTruthGivesTheSameCentroids) {
  const std::string frames = File("body.frames.h5");
  CopyWithoutTruth(frames, File("bare.frames.h5"));
  ASSERT_FALSE(ReadTruth(File("bare.frames.h5")).has_value());
  Centroid(frames, File("with.c2d.h5"));
  Centroid(File("bare.frames.h5"), File("without.c2d.h5"));
  h5::File a = h5::File::Open(File("with.c2d.h5"));
  h5::File b = h5::File::Open(File("without.c2d.h5"));
  EXPECT_FALSE(a.Exists("/truth"));
  for (const char* name : {"x", "y", "area", "peak", "sum_intensity", "radius", "roundness"}) {
    const std::string path = std::string("/centroids/") + name;
    EXPECT_EQ(a.ReadDataset<float>(path, {h5::kAnyDim}), b.ReadDataset<float>(path, {h5::kAnyDim}))
        << path;
  }
  EXPECT_EQ(a.ReadDataset<uint32_t>("/centroids/flags", {h5::kAnyDim}),
            b.ReadDataset<uint32_t>("/centroids/flags", {h5::kAnyDim}));
  EXPECT_EQ(a.ReadDataset<int64_t>("/centroids/offsets", {h5::kAnyDim}),
            b.ReadDataset<int64_t>("/centroids/offsets", {h5::kAnyDim}));
  EXPECT_EQ(a.ReadDataset<uint8_t>("/centroids/status", {h5::kAnyDim, h5::kAnyDim}),
            b.ReadDataset<uint8_t>("/centroids/status", {h5::kAnyDim, h5::kAnyDim}));
  EXPECT_EQ(a.ReadDataset<int32_t>("/image_size", {h5::kAnyDim, 2}),
            b.ReadDataset<int32_t>("/image_size", {h5::kAnyDim, 2}));
  EXPECT_EQ(a.ReadStringList("/camera_ids"), b.ReadStringList("/camera_ids"));
  EXPECT_GT(a.ReadDataset<float>("/centroids/x", {h5::kAnyDim}).size(), 10000u);
}

TEST_F(StudioTrial, CarriesTheTrialAndItsProvenanceForward) {
  const std::string frames = File("body.frames.h5");
  const std::string out = File("carried.c2d.h5");
  Centroid(frames, out);
  const FramesReader reader = FramesReader::Open(frames);
  const CentroidsData data = ReadCentroidsFile(out);
  EXPECT_EQ(data.trial.frame_index, reader.trial().frame_index);
  EXPECT_EQ(data.trial.frame_rate_hz, reader.trial().frame_rate_hz);
  EXPECT_EQ(data.trial.calibration_yaml, reader.trial().calibration_yaml);
  EXPECT_FALSE(data.trial.calibration_yaml.empty());
  EXPECT_EQ(data.trial.model_yaml, reader.trial().model_yaml);
  ASSERT_EQ(data.camera_ids.size(), reader.cameras().size());
  for (size_t c = 0; c < data.camera_ids.size(); ++c) {
    EXPECT_EQ(data.camera_ids[c], reader.cameras()[c].id);
    EXPECT_EQ(data.image_sizes[c][0], reader.cameras()[c].width);
  }
  const Provenance provenance = ReadProvenance(out);
  EXPECT_EQ(provenance.creator, "mc-centroid");
  EXPECT_EQ(provenance.creator_version, kVersion);
  EXPECT_EQ(provenance.command_line, "mc-centroid " + frames + " -o " + out);
  EXPECT_EQ(provenance.inputs, std::vector<std::string>{frames});
  ASSERT_FALSE(provenance.history.empty());
  EXPECT_EQ(provenance.history.back().rfind("mc-synth ", 0), 0u) << provenance.history.back();
}

TEST_F(StudioTrial, OneThreadAndTwoGiveTheSameFile) {
  const std::string frames = File("open.frames.h5");
  Centroid(frames, File("t1.c2d.h5"), 1);
  Centroid(frames, File("t2.c2d.h5"), 2);
  const CentroidsData one = ReadCentroidsFile(File("t1.c2d.h5"));
  const CentroidsData two = ReadCentroidsFile(File("t2.c2d.h5"));
  EXPECT_EQ(one.offsets, two.offsets);
  ASSERT_EQ(one.centroids.size(), two.centroids.size());
  EXPECT_EQ(std::memcmp(one.centroids.data(), two.centroids.data(),
                        one.centroids.size() * sizeof(mc::Centroid)),
            0);
}

// ---------------------------------------------------------------------------
// Frames files made here: two cameras, known blobs.

std::vector<FrameCameraInfo> TwoCameras() { return {{"camA", 160, 120, 8}, {"camB", 96, 80, 8}}; }

// The blobs of camera c in frame t (a few, far apart, moving a little).
std::vector<RenderBlob> KnownBlobs(int t, int c) {
  std::vector<RenderBlob> blobs;
  const double dx = 0.37 * t + 5 * c;
  blobs.push_back({Eigen::Vector2d(30.3 + dx, 25.6), 3.0, 1.0});
  blobs.push_back({Eigen::Vector2d(60.1 + dx, 55.2 - 2 * c), 2.5, 1.0});
  return blobs;
}

std::vector<uint8_t> RenderKnown(const FrameCameraInfo& camera, int t, int c,
                                 const std::vector<RenderBlob>& extra = {}) {
  RenderOptions render;
  render.noise_dn = 2;
  render.noise_everywhere = true;
  std::vector<RenderBlob> blobs = KnownBlobs(t, c);
  blobs.insert(blobs.end(), extra.begin(), extra.end());
  return test::Render(camera.width, camera.height, blobs, render, 77 + 10 * t + c).bytes;
}

struct FrameSpec {
  FrameStatus status = FrameStatus::kOk;
};

// Writes `frames` frames; status[t][c] as given (kMissing: no pixels).
void WriteKnownFrames(const std::string& path, int frames,
                      const std::vector<std::vector<FrameStatus>>& status = {},
                      const std::vector<RenderBlob>& extra = {}, bool with_markers = true) {
  const std::vector<FrameCameraInfo> cameras = TwoCameras();
  TrialInfo trial;
  trial.frame_rate_hz = 100;
  Provenance provenance;
  provenance.creator = "mc-record";
  provenance.creator_version = "test";
  FramesWriter writer = FramesWriter::Create(path, cameras, trial, provenance);
  for (int t = 0; t < frames; ++t) {
    std::vector<std::vector<uint8_t>> images;
    std::vector<CameraFrame> frame(cameras.size());
    for (size_t c = 0; c < cameras.size(); ++c) {
      if (with_markers) {
        images.push_back(RenderKnown(cameras[c], t, static_cast<int>(c), extra));
      } else {
        RenderOptions render;
        render.noise_dn = 2;
        render.noise_everywhere = true;
        images.push_back(
            test::Render(cameras[c].width, cameras[c].height, extra, render, 500 + 10 * t + c)
                .bytes);
      }
    }
    for (size_t c = 0; c < cameras.size(); ++c) {
      const FrameStatus s = status.empty() ? FrameStatus::kOk : status[t][c];
      frame[c].status = s;
      frame[c].pixels = s == FrameStatus::kMissing ? nullptr : images[c].data();
    }
    writer.WriteFrame(1000 + 2 * t, frame);
  }
  writer.Close();
}

void ExpectKnownBlobs(const CentroidsData& data, int64_t t, int c) {
  const std::span<const mc::Centroid> found = data.Range(t, c);
  const std::vector<RenderBlob> blobs = KnownBlobs(static_cast<int>(t), c);
  ASSERT_EQ(found.size(), blobs.size()) << "frame " << t << " camera " << c;
  for (size_t k = 0; k < blobs.size(); ++k) {
    EXPECT_NEAR(found[k].x, blobs[k].pixel.x(), 0.06) << "frame " << t << " camera " << c;
    EXPECT_NEAR(found[k].y, blobs[k].pixel.y(), 0.06) << "frame " << t << " camera " << c;
  }
}

TEST(CentroidStage, KeepsStatusesAndSkipsDamagedImages) {
  test::TempDir dir;
  const std::string path = dir.File("trial.frames.h5");
  using S = FrameStatus;
  WriteKnownFrames(path, 6,
                   {{S::kOk, S::kOk},
                    {S::kMissing, S::kOk},
                    {S::kOk, S::kIncomplete},
                    {S::kOk, S::kOk},
                    {S::kOk, S::kOk},
                    {S::kOk, S::kMissing}});
  // Damage frame 4 of camA on disk.
  test::DamageChunk(path, "/cameras/camA/images", {4, 0, 0});
  if (HasFatalFailure()) return;
  const CentroidSummary summary = Centroid(path, dir.File("trial.c2d.h5"));
  EXPECT_EQ(summary.camera_frames, 12);
  EXPECT_EQ(summary.missing, 2);
  EXPECT_EQ(summary.incomplete, 1);
  EXPECT_EQ(summary.damaged, 1);
  EXPECT_EQ(summary.processed, 8);
  EXPECT_NE(summary.Report().find("2 missing, 1 incomplete, 1 damaged"), std::string::npos)
      << summary.Report();
  const CentroidsData data = ReadCentroidsFile(dir.File("trial.c2d.h5"));
  EXPECT_EQ(data.trial.frame_index, (std::vector<int64_t>{1000, 1002, 1004, 1006, 1008, 1010}));
  EXPECT_EQ(data.trial.frame_rate_hz, 100);
  EXPECT_EQ(data.Status(1, 0), S::kMissing);
  EXPECT_EQ(data.Status(2, 1), S::kIncomplete);
  EXPECT_EQ(data.Status(4, 0), S::kIncomplete);  // damaged: no usable image
  EXPECT_EQ(data.Status(5, 1), S::kMissing);
  for (auto [t, c] : {std::pair{1, 0}, {2, 1}, {4, 0}, {5, 1}}) {
    EXPECT_TRUE(data.Range(t, c).empty()) << t << " " << c;
  }
  for (auto [t, c] : {std::pair{0, 0}, {0, 1}, {1, 1}, {2, 0}, {3, 0}, {3, 1}, {4, 1}, {5, 0}}) {
    EXPECT_EQ(data.Status(t, c), S::kOk);
    ExpectKnownBlobs(data, t, c);
  }
}

TEST(CentroidStage, BadInputsAreClearErrorsAndLeaveNoOutput) {
  test::TempDir dir;
  const std::string out = dir.File("out.c2d.h5");
  auto expect_error = [&](const std::string& input, const std::string& fragment) {
    const InputError error = test::ExpectInputError([&] { Centroid(input, out); });
    EXPECT_CONTAINS(error.what(), fragment);
    EXPECT_FALSE(std::filesystem::exists(out)) << input;
  };
  // An empty trial.
  {
    TrialInfo trial;
    trial.frame_rate_hz = 30;
    Provenance provenance;
    provenance.creator = "mc-record";
    FramesWriter writer =
        FramesWriter::Create(dir.File("empty.frames.h5"), TwoCameras(), trial, provenance);
    writer.Close();
  }
  expect_error(dir.File("empty.frames.h5"), "no frames");
  // Not an HDF5 file at all; a truncated one.
  test::WriteTextFile(dir.File("junk.frames.h5"), std::string(5000, 'x'));
  expect_error(dir.File("junk.frames.h5"), dir.File("junk.frames.h5"));
  WriteKnownFrames(dir.File("good.frames.h5"), 4);
  const auto bytes = std::filesystem::file_size(dir.File("good.frames.h5"));
  std::filesystem::copy_file(dir.File("good.frames.h5"), dir.File("cut.frames.h5"));
  std::filesystem::resize_file(dir.File("cut.frames.h5"), bytes / 2);
  expect_error(dir.File("cut.frames.h5"), dir.File("cut.frames.h5"));
  // Another stage's file.
  Centroid(dir.File("good.frames.h5"), dir.File("good.c2d.h5"));
  expect_error(dir.File("good.c2d.h5"), "mc.frames");
  // Float pixels.
  std::filesystem::copy_file(dir.File("good.frames.h5"), dir.File("float.frames.h5"));
  {
    h5::File file = h5::File::Open(dir.File("float.frames.h5"), h5::File::Mode::kReadWrite);
    file.Delete("/cameras/camA/images");
    file.CreateDataset<float>("/cameras/camA/images", {4, 120, 160});
  }
  expect_error(dir.File("float.frames.h5"), "pixels");
  expect_error(dir.File("absent.frames.h5"), dir.File("absent.frames.h5"));
}

// An error found after the images are read (a threshold no pixel can pass,
// an output directory that does not exist) is the same on one thread and
// two and leaves nothing beside the input, not even a temporary.
TEST(CentroidStage, ErrorsAfterTheOutputIsCreatedLeaveNothing) {
  test::TempDir dir;
  const std::string input = dir.File("good.frames.h5");
  WriteKnownFrames(input, 4);
  auto files = [&] {
    return std::distance(std::filesystem::directory_iterator(dir.path()),
                         std::filesystem::directory_iterator());
  };
  for (const int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    CentroidOptions options;
    options.input_path = input;
    options.output_path = dir.File("out.c2d.h5");
    options.threads = threads;
    options.auto_threshold = false;
    options.threshold = 255;  // at the 8-bit maximum: nothing could be found
    try {
      RunCentroid(options);
      ADD_FAILURE() << "no error for a threshold of 255";
    } catch (const UsageError& error) {
      EXPECT_CONTAINS(error.what(), "at or above its maximum pixel value");
    }
    EXPECT_EQ(files(), 1);
    const std::string nowhere = dir.File("no-such-dir/out.c2d.h5");
    const InputError error = test::ExpectInputError([&] { Centroid(input, nowhere, threads); });
    EXPECT_CONTAINS(error.what(), nowhere);
    EXPECT_EQ(files(), 1);
  }
}

TEST(CentroidStage, OptionsAreCheckedBeforeAnythingIsRead) {
  CentroidOptions options;
  EXPECT_THROW(options.Validate(), UsageError);  // no input
  options.input_path = "x.frames.h5";
  EXPECT_THROW(options.Validate(), UsageError);  // no output
  options.output_path = "x.c2d.h5";
  options.Validate();
  options.images.cameras.push_back({"cam01", "dir"});
  EXPECT_THROW(options.Validate(), UsageError);  // both inputs
  options.images.cameras.clear();
  options.images.frame_rate_hz = 30;
  EXPECT_THROW(options.Validate(), UsageError);  // --rate-hz without --images
  options.images.frame_rate_hz = 0;
  options.detector.min_area = 0;
  EXPECT_THROW(options.Validate(), UsageError);
  options.detector.min_area = 2;
  options.learn_mask_fraction = 2;
  EXPECT_THROW(options.Validate(), UsageError);
}

TEST(CentroidStage, FixedAndPerCameraThresholds) {
  test::TempDir dir;
  WriteKnownFrames(dir.File("t.frames.h5"), 3);
  CentroidOptions options;
  options.input_path = dir.File("t.frames.h5");
  options.output_path = dir.File("t.c2d.h5");
  CentroidSummary summary = RunCentroid(options);
  ASSERT_EQ(summary.per_camera.size(), 2u);
  EXPECT_TRUE(summary.per_camera[0].auto_threshold);
  EXPECT_NEAR(summary.per_camera[0].noise_sd, 2.0, 0.3);
  EXPECT_EQ(summary.per_camera[0].threshold, 12);  // 6 x 2 DN above a background of 0
  options.auto_threshold = false;
  options.threshold = 40;
  options.camera_thresholds = {{"camB", 25}};
  summary = RunCentroid(options);
  EXPECT_EQ(summary.per_camera[0].threshold, 40);
  EXPECT_EQ(summary.per_camera[1].threshold, 25);
  EXPECT_FALSE(summary.per_camera[0].auto_threshold);
  const CentroidsData data = ReadCentroidsFile(options.output_path);
  for (int t = 0; t < 3; ++t) {
    for (int c = 0; c < 2; ++c) ExpectKnownBlobs(data, t, c);
  }
  options.camera_thresholds = {{"camZ", 25}};
  EXPECT_THROW(RunCentroid(options), UsageError);
  options.camera_thresholds = {{"camB", 255}};
  EXPECT_THROW(RunCentroid(options), UsageError);
}

TEST(CentroidStage, MasksFromAFileAndLearnedFromAnEmptyVolume) {
  test::TempDir dir;
  // Static reflections in every image of both recordings.
  const std::vector<RenderBlob> reflections = {{Eigen::Vector2d(20.2, 90.7), 3.0, 1.0},
                                               {Eigen::Vector2d(130.5, 10.5), 2.0, 0.8}};
  WriteKnownFrames(dir.File("trial.frames.h5"), 4, {}, reflections);
  WriteKnownFrames(dir.File("empty.frames.h5"), 5, {}, reflections, /*with_markers=*/false);
  CentroidOptions options;
  options.input_path = dir.File("trial.frames.h5");
  options.output_path = dir.File("plain.c2d.h5");
  RunCentroid(options);
  const CentroidsData plain = ReadCentroidsFile(options.output_path);
  EXPECT_EQ(plain.Range(0, 0).size(), 4u);  // 2 markers + 2 reflections

  options.output_path = dir.File("learned.c2d.h5");
  options.learn_mask_paths = {dir.File("empty.frames.h5")};
  options.write_mask_path = dir.File("learned.masks.yaml");
  const CentroidSummary summary = RunCentroid(options);
  EXPECT_GT(summary.per_camera[0].masked_pixels, 0);
  const CentroidsData learned = ReadCentroidsFile(options.output_path);
  for (int t = 0; t < 4; ++t) {
    for (int c = 0; c < 2; ++c) ExpectKnownBlobs(learned, t, c);
  }
  EXPECT_EQ(ReadProvenance(options.output_path).inputs,
            (std::vector<std::string>{dir.File("trial.frames.h5"), dir.File("empty.frames.h5")}));

  // The written masks, used as a mask file, give the same result.
  const MaskFile written = ReadMaskFile(dir.File("learned.masks.yaml"));
  ASSERT_EQ(written.cameras.size(), 2u);
  EXPECT_FALSE(written.cameras[0].rectangles.empty());
  options.learn_mask_paths.clear();
  options.write_mask_path.clear();
  options.mask_path = dir.File("learned.masks.yaml");
  options.output_path = dir.File("from_file.c2d.h5");
  RunCentroid(options);
  const CentroidsData from_file = ReadCentroidsFile(options.output_path);
  EXPECT_EQ(from_file.offsets, learned.offsets);

  // A mask file that names a camera the trial does not have.
  test::WriteTextFile(dir.File("bad.yaml"),
                      "format: mc.masks\nformat_version: 1\ncameras:\n  - id: camX\n"
                      "    rectangles: [[0, 0, 4, 4]]\n");
  options.mask_path = dir.File("bad.yaml");
  const InputError error = test::ExpectInputError([&] { RunCentroid(options); });
  EXPECT_CONTAINS(error.what(), "camera 'camX' is not in the input");
}

// The background's samples are searched as soon as their camera's threshold
// is set (by the worker that decoded them); with learned masks they are
// decoded again by the search instead. An empty volume with nothing bright
// learns empty masks, so both ways must give the same centroids, on one
// thread and two, for the 8 sample frames of 12 and the other 4.
TEST(CentroidStage, SamplesSearchedWithTheThresholdsMatchTheSearchsOwn) {
  test::TempDir dir;
  WriteKnownFrames(dir.File("trial.frames.h5"), 12);
  WriteKnownFrames(dir.File("empty.frames.h5"), 3, {}, {}, /*with_markers=*/false);
  const auto run = [&](int threads, bool learn) {
    CentroidOptions options;
    options.input_path = dir.File("trial.frames.h5");
    options.output_path = dir.File("out.c2d.h5");
    options.threads = threads;
    if (learn) options.learn_mask_paths = {dir.File("empty.frames.h5")};
    const CentroidSummary summary = RunCentroid(options);
    for (const CameraCentroidSummary& camera : summary.per_camera)
      EXPECT_EQ(camera.masked_pixels, 0);
    EXPECT_EQ(summary.processed, 24);
    return std::make_pair(ReadCentroidsFile(options.output_path), summary.detect.centroids);
  };
  const auto [reference, count] = run(1, /*learn=*/true);
  EXPECT_GT(count, 24);
  for (int threads : {1, 2}) {
    const auto [data, detected] = run(threads, /*learn=*/false);
    EXPECT_EQ(detected, count) << threads << " threads";
    EXPECT_EQ(data.offsets, reference.offsets) << threads << " threads";
    ASSERT_EQ(data.centroids.size(), reference.centroids.size());
    EXPECT_EQ(std::memcmp(data.centroids.data(), reference.centroids.data(),
                          data.centroids.size() * sizeof(mc::Centroid)),
              0)
        << threads << " threads";
  }
}

// ---------------------------------------------------------------------------
// Image sequences

TEST(CentroidStage, ReadsImageSequencesOfEachCamera) {
  test::TempDir dir;
  const std::vector<FrameCameraInfo> cameras = TwoCameras();
  std::filesystem::create_directories(dir.File("camA"));
  for (int t = 0; t < 11; ++t) {
    // camA: PNG files in a directory (natural order: 2 before 10);
    // camB: 16-bit TIFFs matched by a glob.
    const std::vector<uint8_t> a = RenderKnown(cameras[0], t, 0);
    ASSERT_TRUE(cv::imwrite(
        dir.File("camA/frame" + std::to_string(t) + ".png"),
        cv::Mat(cameras[0].height, cameras[0].width, CV_8UC1, const_cast<uint8_t*>(a.data()))));
    const std::vector<uint8_t> b = RenderKnown(cameras[1], t, 1);
    cv::Mat wide;
    cv::Mat(cameras[1].height, cameras[1].width, CV_8UC1, const_cast<uint8_t*>(b.data()))
        .convertTo(wide, CV_16UC1, 16.0);  // a 12-bit camera
    char name[64];
    std::snprintf(name, sizeof(name), "camB_%03d.tif", t);
    ASSERT_TRUE(cv::imwrite(dir.File(name), wide));
  }
  test::WriteTextFile(dir.File("notes.txt"), "not an image");
  CentroidOptions options;
  options.images.cameras = {{"camA", dir.File("camA")}, {"camB", dir.File("camB_*.tif")}};
  options.images.frame_rate_hz = 50;
  options.images.bit_depth = 12;  // camB's 16-bit files; camA's 8-bit ones stay 8
  options.output_path = dir.File("seq.c2d.h5");
  options.threads = 2;
  const CentroidSummary summary = RunCentroid(options);
  EXPECT_EQ(summary.frames, 11);
  const CentroidsData data = ReadCentroidsFile(options.output_path);
  EXPECT_EQ(data.trial.frame_rate_hz, 50);
  EXPECT_EQ(data.trial.frame_index.back(), 10);
  EXPECT_EQ(data.camera_ids, (std::vector<std::string>{"camA", "camB"}));
  for (int t = 0; t < 11; ++t) {
    for (int c = 0; c < 2; ++c) ExpectKnownBlobs(data, t, c);
  }
  EXPECT_EQ(ReadProvenance(options.output_path).inputs,
            (std::vector<std::string>{dir.File("camA"), dir.File("camB_*.tif")}));

  // Errors: unequal counts, colour images, a corrupt file, nothing matched.
  options.images.cameras = {{"camA", dir.File("camA")}, {"camB", dir.File("camB_00*.tif")}};
  EXPECT_CONTAINS(test::ExpectInputError([&] { RunCentroid(options); }).what(), "the same frames");
  std::filesystem::create_directories(dir.File("colour"));
  ASSERT_TRUE(cv::imwrite(dir.File("colour/a.png"), cv::Mat(20, 20, CV_8UC3, cv::Scalar(1, 2, 3))));
  options.images.cameras = {{"camA", dir.File("colour")}};
  EXPECT_CONTAINS(test::ExpectInputError([&] { RunCentroid(options); }).what(), "3 channels");
  std::filesystem::create_directories(dir.File("broken"));
  std::filesystem::copy_file(dir.File("camA/frame0.png"), dir.File("broken/frame0.png"));
  test::WriteTextFile(dir.File("broken/frame1.png"), "\x89PNG\r\n\x1a\n truncated");
  options.images.cameras = {{"camA", dir.File("broken")}};
  EXPECT_CONTAINS(test::ExpectInputError([&] { RunCentroid(options); }).what(),
                  dir.File("broken/frame1.png"));
  options.images.cameras = {{"camA", dir.File("nothing_*.png")}};
  EXPECT_CONTAINS(test::ExpectInputError([&] { RunCentroid(options); }).what(), "matches no image");
  // The failed runs left nothing: no output, no temporary beside it.
  int left = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    left += entry.path().filename().string().rfind(".seq.c2d.h5", 0) == 0;
  }
  EXPECT_EQ(left, 0);
}

TEST(CentroidStage, ListsImagesInNaturalOrder) {
  test::TempDir dir;
  for (const char* name : {"f10.pgm", "f2.pgm", "f1.pgm", "f02b.pgm", "x.txt"}) {
    test::WriteTextFile(dir.File(name), "");
  }
  const std::vector<std::string> files = ListImageSequence({"cam", dir.path().string()});
  std::vector<std::string> names;
  for (const std::string& f : files) names.push_back(std::filesystem::path(f).filename().string());
  EXPECT_EQ(names, (std::vector<std::string>{"f1.pgm", "f2.pgm", "f02b.pgm", "f10.pgm"}));
}

// ---------------------------------------------------------------------------
// The command line

TEST(CentroidCommandLine, ExitCodesAndStreams) {
  const std::string tool = test::ToolPath("mc-centroid");
  ASSERT_TRUE(std::filesystem::exists(tool)) << tool << " is not built";
  test::TempDir dir;
  WriteKnownFrames(dir.File("t.frames.h5"), 2);
  test::CommandResult r = test::RunCommand(tool + " --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_CONTAINS(r.out, "--auto-threshold");
  r = test::RunCommand(tool + " --version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_CONTAINS(r.out, kVersion);
  r = test::RunCommand(tool + " " + dir.File("t.frames.h5"));  // no -o
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = test::RunCommand(tool + " " + dir.File("t.frames.h5") + " -o " + dir.File("o.c2d.h5") +
                       " --threshold abc");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_CONTAINS(r.err, "--threshold takes N or CAMERA=N");
  r = test::RunCommand(tool + " " + dir.File("t.frames.h5") + " -o " + dir.File("o.c2d.h5") +
                       " --threshold 20 --auto-threshold");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = test::RunCommand(tool + " " + dir.File("absent.frames.h5") + " -o " + dir.File("o.c2d.h5"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "mc-centroid: error: " + dir.File("absent.frames.h5"));
  r = test::RunCommand(tool + " " + dir.File("t.frames.h5") + " -o " + dir.File("o.c2d.h5") +
                       " --threshold 20 --threshold camB=30 --min-area-px 3 --threads 1");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_CONTAINS(r.err, "camB: threshold 30");
  // A repeatable option before the input takes one value, not the input too.
  r = test::RunCommand(tool + " --threshold 20 --learn-mask " + dir.File("t.frames.h5") + " " +
                       dir.File("t.frames.h5") + " -o " + dir.File("m.c2d.h5"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = test::RunCommand(tool + " -q " + dir.File("t.frames.h5") + " -o " + dir.File("q.c2d.h5"));
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_TRUE(r.err.empty()) << r.err;
  const CentroidsData data = ReadCentroidsFile(dir.File("o.c2d.h5"));
  ExpectKnownBlobs(data, 1, 1);
  EXPECT_CONTAINS(ReadProvenance(dir.File("o.c2d.h5")).command_line, "--threshold camB=30");
}

// mc-centroid links libhdf5 statically (CMakeLists.txt, MC_STATIC_HDF5): it
// loads no filter plugin, even from HDF5_PLUGIN_PATH, and refuses a file
// that needs one with the fix; its OpenCV module (image sequences), which
// brings the shared libhdf5 along, still reads images as in-process.
TEST(CentroidCommandLine, StaticHdf5RefusesPluginFiltersAndStillReadsImages) {
  const std::string tool = test::ToolPath("mc-centroid");
  test::TempDir dir;
  const std::string frames = dir.File("t.frames.h5");
  WriteKnownFrames(frames, 3);
  // bzip2 (307, a plugin of hdf5-filter-plugin) on a dataset HDF5 reads itself.
  test::StoreThroughFilter(frames, "/cameras/camA/status", 307);
  test::CommandResult r =
      test::RunCommand("HDF5_PLUGIN_PATH=/usr/lib/x86_64-linux-gnu/hdf5/serial/plugins " + tool +
                       " " + frames + " -o " + dir.File("p.c2d.h5"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, frames + ": /cameras/camA/status: is compressed with HDF5 filter 307");
  EXPECT_CONTAINS(r.err, "loads no filter plugins");
  EXPECT_CONTAINS(r.err, "h5repack -f SHUF -f GZIP=4 " + frames);
  EXPECT_FALSE(std::filesystem::exists(dir.File("p.c2d.h5")));

  const std::vector<FrameCameraInfo> cameras = TwoCameras();
  std::filesystem::create_directories(dir.File("camA"));
  for (int t = 0; t < 3; ++t) {
    const std::vector<uint8_t> a = RenderKnown(cameras[0], t, 0);
    ASSERT_TRUE(cv::imwrite(
        dir.File("camA/f" + std::to_string(t) + ".png"),
        cv::Mat(cameras[0].height, cameras[0].width, CV_8UC1, const_cast<uint8_t*>(a.data()))));
  }
  r = test::RunCommand(tool + " -q --images camA=" + dir.File("camA") + " --rate-hz 50 -o " +
                       dir.File("seq.c2d.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CentroidsData data = ReadCentroidsFile(dir.File("seq.c2d.h5"));
  ASSERT_EQ(data.num_frames(), 3);
  for (int t = 0; t < 3; ++t) ExpectKnownBlobs(data, t, 0);
}

}  // namespace
}  // namespace mc
