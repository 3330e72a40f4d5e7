// In-process chunk coding: what DeflateChunk and Lz4ChunkEncoder write,
// InflateChunk / Lz4DecodeChunk / DecodeChunk read back exactly, and damaged
// or mis-sized chunks are refused; a raw chunk read through Dataset::ReadChunk
// is the stored stream.

#include "formats/hdf5/chunk_compression.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "formats/hdf5/hdf5_file.h"
#include "formats/hdf5/lz4_chunk.h"
#include "tests/support/test_support.h"

namespace mc::h5 {
namespace {

// A dark marker image: a few bright blobs, some noise.
std::vector<uint8_t> MarkerImage(int width, int height, uint32_t seed) {
  std::mt19937 random(seed);
  std::vector<uint8_t> image(static_cast<size_t>(width) * height, 0);
  for (uint8_t& pixel : image) pixel = random() % 16 == 0 ? random() % 8 : 0;
  for (int blob = 0; blob < 20; ++blob) {
    const int x = random() % (width - 4), y = random() % (height - 4);
    for (int dy = 0; dy < 4; ++dy) {
      for (int dx = 0; dx < 4; ++dx) image[(y + dy) * width + x + dx] = 200 + dx + dy;
    }
  }
  return image;
}

TEST(ChunkCompression, InflateReadsWhatDeflateWrites) {
  const std::vector<uint8_t> image = MarkerImage(320, 240, 1);
  std::vector<uint8_t> chunk;
  ASSERT_EQ(DeflateChunk(image.data(), image.size(), 1, &chunk), 0u);
  EXPECT_LT(chunk.size(), image.size() / 4);
  std::vector<uint8_t> out(image.size(), 0xEE);
  ASSERT_TRUE(InflateChunk(chunk, out));
  EXPECT_EQ(out, image);
  // Cut, damaged (the zlib checksum catches it) or of another size: refused.
  EXPECT_FALSE(InflateChunk(std::span<const uint8_t>(chunk).first(chunk.size() - 5), out));
  std::vector<uint8_t> damaged = chunk;
  damaged[damaged.size() / 2] ^= 0x55;
  EXPECT_FALSE(InflateChunk(damaged, out));
  std::vector<uint8_t> small(image.size() - 1);
  EXPECT_FALSE(InflateChunk(chunk, small));
}

TEST(ChunkCompression, DecodeFollowsThePipelineAndTheFilterMask) {
  const std::vector<uint8_t> image = MarkerImage(160, 120, 2);
  std::vector<uint8_t> out(image.size());
  const std::vector<int> deflate = {1}, lz4 = {kLz4FilterId}, none = {}, shuffle_deflate = {2, 1};
  std::vector<uint8_t> zlib;
  DeflateChunk(image.data(), image.size(), 3, &zlib);
  EXPECT_EQ(DecodeChunk(deflate, 0, zlib, out), ChunkDecode::kOk);
  EXPECT_EQ(out, image);
  Lz4ChunkEncoder encoder(image.size());
  uint32_t mask = 9;
  const std::span<const uint8_t> encoded = encoder.Encode(image.data(), image.size(), &mask);
  ASSERT_EQ(mask, 0u);
  std::fill(out.begin(), out.end(), 0);
  EXPECT_EQ(DecodeChunk(lz4, 0, encoded, out), ChunkDecode::kOk);
  EXPECT_EQ(out, image);
  // Filter skipped for the chunk (bit 0), or no filter at all: the bytes as
  // they are, of exactly the image's size.
  std::fill(out.begin(), out.end(), 0);
  EXPECT_EQ(DecodeChunk(deflate, 1, image, out), ChunkDecode::kOk);
  EXPECT_EQ(out, image);
  EXPECT_EQ(DecodeChunk(none, 0, image, out), ChunkDecode::kOk);
  EXPECT_EQ(DecodeChunk(none, 0, std::span<const uint8_t>(image).first(10), out),
            ChunkDecode::kDamaged);
  EXPECT_EQ(DecodeChunk(lz4, 0, std::span<const uint8_t>(encoded).first(20), out),
            ChunkDecode::kDamaged);
  EXPECT_EQ(DecodeChunk(shuffle_deflate, 0, zlib, out), ChunkDecode::kUnsupported);
  EXPECT_FALSE(CanDecodeChunks(shuffle_deflate));
  EXPECT_TRUE(CanDecodeChunks(none));
}

TEST(ChunkCompression, ReadChunkGivesTheStoredStreamAndItsMask) {
  test::TempDir dir;
  const std::string path = dir.File("chunks.h5");
  const std::vector<uint8_t> image = MarkerImage(64, 48, 3);
  std::vector<uint8_t> chunk;
  const uint32_t written_mask = DeflateChunk(image.data(), image.size(), 1, &chunk);
  {
    File file = File::Create(path);
    DatasetOptions options;
    options.extendible = true;
    options.chunk = {1, 48, 64};
    options.deflate_level = 1;
    options.shuffle = false;
    Dataset dataset = file.CreateDataset<uint8_t>("/images", {0, 48, 64}, options);
    dataset.Resize(2);
    dataset.WriteChunk({0, 0, 0}, chunk.data(), chunk.size(), written_mask);
    file.Close();
  }
  File file = File::Open(path);
  const Dataset dataset = file.OpenDataset("/images");
  EXPECT_EQ(dataset.FilterIds(), std::vector<int>{1});
  std::vector<uint8_t> stored;
  uint32_t mask = 7;
  ASSERT_TRUE(dataset.ReadChunk({0, 0, 0}, &stored, &mask));
  EXPECT_EQ(stored, chunk);
  EXPECT_EQ(mask, written_mask);
  EXPECT_FALSE(dataset.ReadChunk({1, 0, 0}, &stored, &mask));  // never written
}

}  // namespace
}  // namespace mc::h5
