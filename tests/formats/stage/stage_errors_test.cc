#include <gtest/gtest.h>

#include <filesystem>

#include "core/util/error.h"
#include "formats/hdf5/hdf5_file.h"
#include "formats/stage/centroids_file.h"
#include "formats/stage/labels_file.h"
#include "formats/stage/points_file.h"
#include "formats/stage/pose_file.h"
#include "formats/stage/provenance.h"
#include "tests/formats/stage/stage_test_data.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

using test::ExpectInputError;

// Writes a sample centroids file, lets `damage` change it, returns its path.
template <typename Damage>
std::string DamagedCentroids(const test::TempDir& dir, Damage damage) {
  std::string path = dir.File("damaged.c2d.h5");
  std::filesystem::remove(path);
  WriteCentroidsFile(path, test::SampleCentroids(), test::SampleProvenance("mc-centroid"));
  h5::File file = h5::File::Open(path, h5::File::Mode::kReadWrite);
  damage(file);
  file.Close();
  return path;
}

TEST(StageErrors, WrongKindIsRefusedNamingBothKinds) {
  test::TempDir dir;
  std::string path = dir.File("x.h5");
  WritePointsFile(path, test::SamplePoints(), test::SampleProvenance("mc-triangulate"));
  InputError error = ExpectInputError([&] { ReadCentroidsFile(path); });
  EXPECT_EQ(error.file(), path);
  EXPECT_STREQ(error.what(),
               (path + ": is a mc.points file (3D points, from mc-triangulate, *.m3d.h5), but a "
                       "mc.centroids file is needed here. Fix: give a mc.centroids file (2D "
                       "centroids, from mc-centroid, *.c2d.h5)")
                   .c_str());
  EXPECT_CONTAINS(ExpectInputError([&] { ReadLabelsFile(path); }).problem(), "mc.labels");
  EXPECT_CONTAINS(ExpectInputError([&] { ReadPoseFile(path); }).problem(), "mc.pose");
  EXPECT_EQ(ReadFileKind(path), FileKind::kPoints);
  EXPECT_STREQ(FileKindFormat(FileKind::kFrames), "mc.frames");
}

TEST(StageErrors, NewerMajorVersionIsRefusedMinorAccepted) {
  test::TempDir dir;
  std::string minor = DamagedCentroids(
      dir, [](h5::File& file) { file.WriteStringAttribute("/", "format_version", "1.7"); });
  EXPECT_EQ(ReadCentroidsFile(minor).num_frames(), 5);

  std::string newer = DamagedCentroids(
      dir, [](h5::File& file) { file.WriteStringAttribute("/", "format_version", "2.0"); });
  InputError error = ExpectInputError([&] { ReadCentroidsFile(newer); });
  EXPECT_EQ(error.place(), "root attribute 'format_version'");
  EXPECT_CONTAINS(error.problem(),
                  "format_version 2.0, newer than the version this build reads (1.x)");
  EXPECT_CONTAINS(error.remedy(), "update the toolchain");
  EXPECT_THROW(ReadFileKind(newer), InputError);
  EXPECT_THROW(ReadProvenance(newer), InputError);

  std::string garbled = DamagedCentroids(
      dir, [](h5::File& file) { file.WriteStringAttribute("/", "format_version", "one"); });
  EXPECT_CONTAINS(ExpectInputError([&] { ReadCentroidsFile(garbled); }).problem(),
                  "not a MAJOR.MINOR version");
}

TEST(StageErrors, NotAStageFile) {
  test::TempDir dir;
  std::string other = dir.File("other.h5");
  {
    h5::File file = h5::File::Create(other);
    file.WriteDataset<double>("/data", std::vector<double>{1, 2}, {2});
    file.Close();
  }
  EXPECT_CONTAINS(ExpectInputError([&] { ReadCentroidsFile(other); }).problem(),
                  "not a stage file (no 'format' attribute)");
  std::string unknown = DamagedCentroids(
      dir, [](h5::File& file) { file.WriteStringAttribute("/", "format", "mc.wand"); });
  InputError error = ExpectInputError([&] { ReadFileKind(unknown); });
  EXPECT_EQ(error.place(), "root attribute 'format'");
  EXPECT_CONTAINS(error.problem(), "'mc.wand'");

  std::string yaml = dir.File("model.yaml");
  test::WriteTextFile(yaml, "format: mc.model\n");
  InputError text = ExpectInputError([&] { ReadPoseFile(yaml); });
  EXPECT_EQ(text.file(), yaml);
  EXPECT_CONTAINS(text.problem(), "not an HDF5 file");

  InputError missing = ExpectInputError([&] { ReadLabelsFile(dir.File("absent.labels.h5")); });
  EXPECT_CONTAINS(missing.problem(), "does not exist");
}

TEST(StageErrors, TruncatedFileNamesTheFile) {
  test::TempDir dir;
  std::string path = dir.File("t.labels.h5");
  WriteLabelsFile(path, test::SampleLabels(200, 20), test::SampleProvenance("mc-label"));
  std::filesystem::resize_file(path, std::filesystem::file_size(path) * 2 / 3);
  InputError error = ExpectInputError([&] { ReadLabelsFile(path); });
  EXPECT_EQ(error.file(), path);
  EXPECT_CONTAINS(error.problem(), "truncated");
}

TEST(StageErrors, MissingDatasetIsNamed) {
  test::TempDir dir;
  std::string path = DamagedCentroids(dir, [](h5::File& file) { file.Delete("/centroids/peak"); });
  InputError error = ExpectInputError([&] { ReadCentroidsFile(path); });
  EXPECT_EQ(error.file(), path);
  EXPECT_EQ(error.place(), "/centroids/peak");
  EXPECT_CONTAINS(error.problem(), "missing");

  std::string no_model = DamagedCentroids(dir, [](h5::File& file) { file.Delete("/model"); });
  EXPECT_EQ(ExpectInputError([&] { ReadCentroidsFile(no_model); }).place(), "/model");

  std::string no_rate =
      DamagedCentroids(dir, [](h5::File& file) { file.DeleteAttribute("/", "frame_rate_hz"); });
  EXPECT_EQ(ExpectInputError([&] { ReadCentroidsFile(no_rate); }).place(),
            "root attribute 'frame_rate_hz'");
}

TEST(StageErrors, WrongDimsAndTypesAreNamed) {
  test::TempDir dir;
  std::string short_y = DamagedCentroids(dir, [](h5::File& file) {
    file.Delete("/centroids/y");
    file.WriteDataset<float>("/centroids/y", std::vector<float>(3, 0.f), {3});
  });
  InputError error = ExpectInputError([&] { ReadCentroidsFile(short_y); });
  EXPECT_EQ(error.place(), "/centroids/y");
  EXPECT_CONTAINS(error.problem(), "has shape [3] but [");

  std::string flat_status = DamagedCentroids(dir, [](h5::File& file) {
    file.Delete("/centroids/status");
    file.WriteDataset<uint8_t>("/centroids/status", std::vector<uint8_t>(15, 0), {15});
  });
  EXPECT_EQ(ExpectInputError([&] { ReadCentroidsFile(flat_status); }).place(), "/centroids/status");

  std::string float_flags = DamagedCentroids(dir, [](h5::File& file) {
    h5::Dims dims = file.OpenDataset("/centroids/flags").dims();
    file.Delete("/centroids/flags");
    file.WriteDataset<float>("/centroids/flags", std::vector<float>(dims[0], 0.f), dims);
  });
  InputError type = ExpectInputError([&] { ReadCentroidsFile(float_flags); });
  EXPECT_EQ(type.place(), "/centroids/flags");
  EXPECT_CONTAINS(type.problem(), "floating-point");

  std::string text_index = DamagedCentroids(dir, [](h5::File& file) {
    file.Delete("/frame_index");
    file.WriteString("/frame_index", "0 1 2 3 4");
  });
  EXPECT_EQ(ExpectInputError([&] { ReadCentroidsFile(text_index); }).place(), "/frame_index");
}

TEST(StageErrors, InconsistentContentIsNamed) {
  test::TempDir dir;
  std::string decreasing = DamagedCentroids(dir, [](h5::File& file) {
    std::vector<int64_t> offsets = file.ReadDataset<int64_t>("/centroids/offsets", {16});
    std::swap(offsets[3], offsets[4]);
    offsets[3] += 1;
    file.Delete("/centroids/offsets");
    file.WriteDataset<int64_t>("/centroids/offsets", offsets, {16});
  });
  InputError error = ExpectInputError([&] { ReadCentroidsFile(decreasing); });
  EXPECT_EQ(error.place(), "/centroids/offsets");
  EXPECT_CONTAINS(error.problem(), "decreases at index");

  std::string bad_status = DamagedCentroids(dir, [](h5::File& file) {
    file.Delete("/centroids/status");
    file.WriteDataset<uint8_t>("/centroids/status", std::vector<uint8_t>(15, 9), {5, 3});
  });
  InputError status = ExpectInputError([&] { ReadCentroidsFile(bad_status); });
  EXPECT_EQ(status.place(), "/centroids/status");
  EXPECT_CONTAINS(status.problem(), "value 9");

  std::string backwards = DamagedCentroids(dir, [](h5::File& file) {
    file.Delete("/frame_index");
    file.WriteDataset<int64_t>("/frame_index", std::vector<int64_t>{0, 1, 2, 2, 3}, {5});
  });
  InputError frames = ExpectInputError([&] { ReadCentroidsFile(backwards); });
  EXPECT_EQ(frames.place(), "/frame_index");
  EXPECT_CONTAINS(frames.problem(), "not strictly increasing");

  std::string twice = DamagedCentroids(dir, [](h5::File& file) {
    file.Delete("/camera_ids");
    file.WriteStringList("/camera_ids", {"cam01", "cam02", "cam01"});
  });
  EXPECT_CONTAINS(ExpectInputError([&] { ReadCentroidsFile(twice); }).problem(),
                  "holds 'cam01' twice");

  // Points: a ray names a camera the file does not have.
  std::string points = dir.File("p.m3d.h5");
  WritePointsFile(points, test::SamplePoints(), test::SampleProvenance("mc-triangulate"));
  {
    h5::File file = h5::File::Open(points, h5::File::Mode::kReadWrite);
    std::vector<int32_t> cameras = file.ReadDataset<int32_t>("/points/ray_camera", {h5::kAnyDim});
    cameras[1] = 7;
    file.Delete("/points/ray_camera");
    file.WriteDataset<int32_t>("/points/ray_camera", cameras, {cameras.size()});
    file.Close();
  }
  InputError ray = ExpectInputError([&] { ReadPointsFile(points); });
  EXPECT_EQ(ray.place(), "/points/ray_camera");
  EXPECT_CONTAINS(ray.problem(), "value 7 at index 1 is outside [0, 3)");
}

TEST(StageErrors, DamagedBytesNeverCrash) {
  // Overwrite a stretch in the middle of a file: the reader either still
  // reads it (the damage hit unused or raw bytes) or throws InputError.
  test::TempDir dir;
  std::string path = dir.File("t.pose.h5");
  WritePoseFile(path, test::SamplePose(50, 30, 10), test::SampleProvenance("mc-solve"));
  uintmax_t size = std::filesystem::file_size(path);
  for (int trial = 0; trial < 8; ++trial) {
    std::string damaged = dir.File("d" + std::to_string(trial) + ".pose.h5");
    std::filesystem::copy_file(path, damaged);
    {
      std::FILE* file = std::fopen(damaged.c_str(), "r+b");
      ASSERT_NE(file, nullptr);
      std::fseek(file, static_cast<long>(size * (trial + 1) / 10), SEEK_SET);
      std::vector<char> junk(64, static_cast<char>(0xA5 + trial));
      std::fwrite(junk.data(), 1, junk.size(), file);
      std::fclose(file);
    }
    try {
      ReadPoseFile(damaged);
    } catch (const InputError& error) {
      EXPECT_EQ(error.file(), damaged);
    }
  }
}

TEST(StageErrorsDeathTest, WritingInconsistentDataIsABug) {
  test::TempDir dir;
  CentroidsData data = test::SampleCentroids();
  data.status.pop_back();
  EXPECT_DEATH(WriteCentroidsFile(dir.File("bad.c2d.h5"), data, test::SampleProvenance("x")),
               "WriteCentroids: /centroids/status: has 14 values, but frames × cameras needs 15");
  PoseData pose = test::SamplePose();
  pose.num_frames = 4;
  EXPECT_DEATH(WritePoseFile(dir.File("bad.pose.h5"), pose, test::SampleProvenance("x")),
               "/frame_index: has 5 frames, but the pose has 4");
  EXPECT_FALSE(std::filesystem::exists(dir.File("bad.pose.h5")));
}

}  // namespace
}  // namespace mc
