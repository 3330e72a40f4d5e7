// mc-record's image encoding: --sparse zeroing, and LZ4 chunks in the HDF5 LZ4
// filter's layout (id 32004). The chunks are written by FramesWriter and read
// back by FramesReader and by h5py, both through Debian's hdf5-filter-plugin,
// so the layout is checked against the filter itself, not only against our own
// decoder; without the plugin, a reader names the filter and the package.

#include "tools/mc-record/chunk_encoding.h"
#include "formats/hdf5/lz4_chunk.h"
#include "formats/stage/centroids_file.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "formats/stage/frames_file.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

constexpr int kWidth = 320, kHeight = 240;

// A marker camera's image: dark, sensor noise 0-7 DN everywhere, a few
// bright discs.
std::vector<uint8_t> MarkerImage(int seed) {
  std::mt19937 random(seed);
  std::uniform_int_distribution<int> noise(0, 7);
  std::vector<uint8_t> image(kWidth * kHeight);
  for (uint8_t& pixel : image) pixel = static_cast<uint8_t>(noise(random));
  for (int blob = 0; blob < 12; ++blob) {
    const int cx = 10 + static_cast<int>(random() % (kWidth - 20));
    const int cy = 10 + static_cast<int>(random() % (kHeight - 20));
    for (int y = cy - 5; y <= cy + 5; ++y) {
      for (int x = cx - 5; x <= cx + 5; ++x) {
        const int r2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
        if (r2 <= 25) image[y * kWidth + x] = static_cast<uint8_t>(255 - 8 * r2);
      }
    }
  }
  return image;
}

std::vector<uint8_t> RandomImage(int seed) {
  std::mt19937 random(seed);
  std::vector<uint8_t> image(kWidth * kHeight);
  for (uint8_t& pixel : image) pixel = static_cast<uint8_t>(random());
  return image;
}

uint64_t BigEndian(const uint8_t* bytes, int count) {
  uint64_t value = 0;
  for (int i = 0; i < count; ++i) value = (value << 8) | bytes[i];
  return value;
}

TEST(ChunkEncoding, ZeroPixelsBelowKeepsEveryPixelAtOrAboveTheThreshold) {
  std::vector<uint8_t> image = {0, 5, 9, 10, 11, 200, 255};
  ZeroPixelsBelow(image.data(), image.size(), 1, 10);
  EXPECT_EQ(image, (std::vector<uint8_t>{0, 0, 0, 10, 11, 200, 255}));
  std::vector<uint16_t> deep = {3, 999, 1000, 4095, 65535};
  ZeroPixelsBelow(deep.data(), deep.size(), 2, 1000);
  EXPECT_EQ(deep, (std::vector<uint16_t>{0, 0, 1000, 4095, 65535}));
  ZeroPixelsBelow(deep.data(), deep.size(), 2, 0);  // off
  EXPECT_EQ(deep, (std::vector<uint16_t>{0, 0, 1000, 4095, 65535}));
}

TEST(ChunkEncoding, Lz4ChunksHaveTheFilterLayoutAndDecodeExactly) {
  h5::Lz4ChunkEncoder encoder(kWidth * kHeight);
  std::vector<uint8_t> image = MarkerImage(1);
  uint32_t mask = 7;
  std::span<const uint8_t> chunk = encoder.Encode(image.data(), image.size(), &mask);
  EXPECT_EQ(mask, 0u);
  ASSERT_GT(chunk.size(), 16u);
  EXPECT_LT(chunk.size(), image.size());
  EXPECT_EQ(BigEndian(chunk.data(), 8), image.size());            // original size
  EXPECT_EQ(BigEndian(chunk.data() + 8, 4), image.size());        // one block
  EXPECT_EQ(BigEndian(chunk.data() + 12, 4), chunk.size() - 16);  // its compressed size
  std::vector<uint8_t> decoded(image.size());
  ASSERT_TRUE(h5::Lz4DecodeChunk(chunk, decoded));
  EXPECT_EQ(decoded, image);
  // Damaged or cut chunks are refused, never overrun.
  std::vector<uint8_t> cut(chunk.begin(), chunk.end() - 5);
  EXPECT_FALSE(h5::Lz4DecodeChunk(cut, decoded));
  EXPECT_FALSE(h5::Lz4DecodeChunk(chunk, std::span<uint8_t>(decoded).first(100)));

  // Noise does not compress: the image itself, to be stored with the filter skipped.
  std::vector<uint8_t> noise = RandomImage(2);
  chunk = encoder.Encode(noise.data(), noise.size(), &mask);
  EXPECT_EQ(mask, 1u);
  EXPECT_EQ(chunk.data(), noise.data());
  EXPECT_EQ(chunk.size(), noise.size());
}

// Writes frames of two cameras: marker images (LZ4), noise (stored raw with
// the filter skipped) and a missing image, zeroed under `sparse`.
std::vector<std::vector<uint8_t>> WriteLz4File(const std::string& path, int sparse) {
  FramesWriterOptions options;
  options.compression = FrameCompression::kLz4;
  options.sparse_threshold = sparse;
  TrialInfo trial;
  trial.frame_rate_hz = 30;
  Provenance provenance;
  provenance.creator = "mc-record";
  provenance.creator_version = "test";
  FramesWriter writer =
      FramesWriter::Create(path, {{"cam01", kWidth, kHeight, 8}, {"cam02", kWidth, kHeight, 8}},
                           trial, provenance, options);
  std::vector<std::vector<uint8_t>> stored;  // frame-major: t * 2 + c; empty when missing
  std::vector<h5::Lz4ChunkEncoder> encoders(2, h5::Lz4ChunkEncoder(kWidth * kHeight));
  for (int t = 0; t < 3; ++t) {
    std::vector<std::vector<uint8_t>> images = {MarkerImage(10 + t),
                                                t == 1 ? RandomImage(20) : MarkerImage(30 + t)};
    CameraFrame frames[2];
    for (int c = 0; c < 2; ++c) {
      if (t == 2 && c == 1) {
        frames[c].status = FrameStatus::kMissing;
        stored.emplace_back();
        continue;
      }
      ZeroPixelsBelow(images[c].data(), images[c].size(), 1, sparse);
      frames[c].pixels = images[c].data();
      frames[c].chunk =
          encoders[c].Encode(images[c].data(), images[c].size(), &frames[c].chunk_filter_mask);
      stored.push_back(images[c]);
    }
    writer.WriteFrame(t, frames);
  }
  writer.Close();
  return stored;
}

TEST(ChunkEncoding, FramesReaderAndH5pyReadLz4FramesThroughTheHdf5Plugin) {
  test::TempDir dir;
  const std::string path = dir.File("lz4.frames.h5");
  const std::vector<std::vector<uint8_t>> stored = WriteLz4File(path, 8);

  FramesReader reader = FramesReader::Open(path);
  ASSERT_EQ(reader.num_frames(), 3);
  std::vector<uint8_t> image(kWidth * kHeight);
  for (int t = 0; t < 3; ++t) {
    for (int c = 0; c < 2; ++c) {
      EXPECT_EQ(reader.sparse_threshold(c), 8);
      std::string problem;
      const ImageReadStatus status = reader.ReadImage(t, c, image.data(), &problem);
      if (stored[t * 2 + c].empty()) {
        EXPECT_EQ(status, ImageReadStatus::kMissing);
        continue;
      }
      ASSERT_EQ(status, ImageReadStatus::kOk) << problem;
      EXPECT_TRUE(image == stored[t * 2 + c]) << "frame " << t << " camera " << c;
    }
  }
  // The zeroing shows: no pixel of a marker image is 1-7 any more.
  int dim = 0;
  for (uint8_t pixel : stored[0]) dim += pixel > 0 && pixel < 8;
  EXPECT_EQ(dim, 0);

  // h5py, through the same plugin: the sum of every image.
  const std::string script = dir.File("sums.py");
  test::WriteTextFile(
      script,
      "import sys, h5py\n"
      "f = h5py.File(sys.argv[1], 'r')\n"
      "for c in ('cam01', 'cam02'):\n"
      "    d = f['cameras/' + c + '/images']\n"
      "    print(c, list(d._filters), f['cameras/' + c].attrs['sparse_threshold'],\n"
      "          ' '.join(str(int(d[t].astype('u8').sum())) for t in range(3)))\n");
  const test::CommandResult h5py = test::RunCommand("/usr/bin/python3 " + script + " " + path);
  if (h5py.exit_code != 0 && h5py.err.find("No module named") != std::string::npos) {
    GTEST_SKIP() << "no h5py for /usr/bin/python3 (apt-get install python3-h5py)";
  }
  ASSERT_EQ(h5py.exit_code, 0) << h5py.err;
  for (int c = 0; c < 2; ++c) {
    std::string expected = std::string(c == 0 ? "cam01" : "cam02") + " ['32004'] 8";
    for (int t = 0; t < 3; ++t) {
      uint64_t sum = 0;
      for (uint8_t pixel : stored[t * 2 + c]) sum += pixel;
      expected += " " + std::to_string(sum);
    }
    EXPECT_CONTAINS(h5py.out, expected);
  }
}

TEST(ChunkEncoding, WithoutThePluginTheFramesReaderStillDecodesLz4) {
  // The frames reader decodes LZ4 chunks itself (formats/hdf5/lz4_chunk.h):
  // mc-centroid needs no plugin, and gives what it gives with the plugin.
  test::TempDir dir;
  const std::string path = dir.File("lz4.frames.h5");
  WriteLz4File(path, 0);
  // HDF5 looks for plugins only in HDF5_PLUGIN_PATH when it is set.
  const test::CommandResult without =
      test::RunCommand("HDF5_PLUGIN_PATH=" + dir.File("no-plugins") + " " +
                       test::ToolPath("mc-centroid") + " " + path + " -o " + dir.File("a.c2d.h5"));
  ASSERT_EQ(without.exit_code, 0) << without.err;
  const test::CommandResult with =
      test::RunCommand(test::ToolPath("mc-centroid") + " " + path + " -o " + dir.File("b.c2d.h5"));
  ASSERT_EQ(with.exit_code, 0) << with.err;
  const CentroidsData a = ReadCentroidsFile(dir.File("a.c2d.h5"));
  const CentroidsData b = ReadCentroidsFile(dir.File("b.c2d.h5"));
  EXPECT_EQ(a.offsets, b.offsets);
  ASSERT_EQ(a.centroids.size(), b.centroids.size());
  EXPECT_GT(a.centroids.size(), 0u);
  for (size_t i = 0; i < a.centroids.size(); ++i) {
    EXPECT_EQ(a.centroids[i].x, b.centroids[i].x) << i;
    EXPECT_EQ(a.centroids[i].y, b.centroids[i].y) << i;
  }
}

}  // namespace
}  // namespace mc
