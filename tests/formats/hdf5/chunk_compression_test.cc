// In-process chunk coding: what DeflateChunk and Lz4ChunkEncoder write,
// InflateChunk / Lz4DecodeChunk / DecodeChunk read back exactly, and damaged
// or mis-sized chunks are refused; a raw chunk read through Dataset::ReadChunk
// is the stored stream. Whole-dataset reads and writes of shuffled, deflated
// bulk arrays (bulk_chunks.h) store and read what HDF5's own filter pipeline
// does, and chunks deflate would hardly shrink are stored shuffled only.

#include "formats/hdf5/chunk_compression.h"

#include <gtest/gtest.h>
#include <lz4.h>
#include <lz4hc.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "core/util/error.h"
#include "formats/hdf5/bulk_chunks.h"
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

// Lz4DecodeBlock against liblz4 itself: the same bytes for what
// LZ4_compress_default and the high-compression encoder write (runs, short
// and long repeats at every kind of offset), and for damaged blocks: whatever
// liblz4 decodes, it decodes the same; nothing else it accepts (under ASan:
// without reading or writing out of bounds).
TEST(ChunkCompression, Lz4BlockDecoderGivesLiblz4sBytes) {
  std::mt19937 rng(7);
  std::vector<std::vector<uint8_t>> inputs;
  const size_t size = test::kSanitized ? 20000 : 120000;
  for (int kind = 0; kind < 6; ++kind) {
    std::vector<uint8_t> data(size, 0);
    for (size_t i = 0; i < size; ++i) {
      switch (kind) {
        case 0:  // a dark image: blobs of noise on zeros
          data[i] = (i / 700) % 9 == 0 ? static_cast<uint8_t>(rng() % 40) : 0;
          break;
        case 1:  // noise everywhere
          data[i] = static_cast<uint8_t>(rng() % 5);
          break;
        case 2:  // short periods (offsets 2-7 overlap their match)
          data[i] = static_cast<uint8_t>((i % (2 + (i / 5000) % 6)) * 37);
          break;
        case 3:  // runs of other values than zero, and copies from far back
          data[i] = i > 40000 && i % 3 ? data[i - 40000] : static_cast<uint8_t>((i / 300) % 3);
          break;
        case 4:  // text-like
          data[i] = static_cast<uint8_t>("the quick brown fox "[(i * 7 + i / 91) % 20]);
          break;
        default:  // all zero
          break;
      }
    }
    inputs.push_back(std::move(data));
  }
  int damaged_accepted = 0;
  for (size_t k = 0; k < inputs.size(); ++k) {
    const std::vector<uint8_t>& data = inputs[k];
    for (bool hc : {false, true}) {
      std::vector<uint8_t> block(LZ4_compressBound(static_cast<int>(data.size())));
      const int n =
          hc ? LZ4_compress_HC(reinterpret_cast<const char*>(data.data()),
                               reinterpret_cast<char*>(block.data()), static_cast<int>(data.size()),
                               static_cast<int>(block.size()), 9)
             : LZ4_compress_default(reinterpret_cast<const char*>(data.data()),
                                    reinterpret_cast<char*>(block.data()),
                                    static_cast<int>(data.size()), static_cast<int>(block.size()));
      ASSERT_GT(n, 0);
      block.resize(n);
      std::vector<uint8_t> out(data.size(), 0xAB);
      ASSERT_TRUE(h5::Lz4DecodeBlock(block, out)) << "input " << k << " hc " << hc;
      ASSERT_TRUE(out == data) << "input " << k << " hc " << hc;
      // Another size than the block's is refused.
      std::vector<uint8_t> shorter(data.size() - 1), longer(data.size() + 1);
      EXPECT_FALSE(h5::Lz4DecodeBlock(block, shorter));
      EXPECT_FALSE(h5::Lz4DecodeBlock(block, longer));
      // Truncated and damaged blocks.
      for (int trial = 0; trial < (test::kSanitized ? 40 : 200); ++trial) {
        std::vector<uint8_t> bad = block;
        if (trial % 4 == 0) {
          bad.resize(rng() % bad.size());
        } else {
          for (int flips = 0; flips <= trial % 3; ++flips)
            bad[rng() % bad.size()] ^= 1 + rng() % 255;
        }
        std::vector<uint8_t> ours(data.size()), theirs(data.size());
        const bool ok = h5::Lz4DecodeBlock(bad, ours);
        const int decoded = LZ4_decompress_safe(
            reinterpret_cast<const char*>(bad.data()), reinterpret_cast<char*>(theirs.data()),
            static_cast<int>(bad.size()), static_cast<int>(theirs.size()));
        if (decoded == static_cast<int>(theirs.size())) {
          ASSERT_TRUE(ok) << "input " << k << " trial " << trial;
          ASSERT_TRUE(ours == theirs) << "input " << k << " trial " << trial;
        }
        damaged_accepted += ok;
      }
    }
  }
  // Most damage is caught (some flips only change literal bytes).
  EXPECT_LT(damaged_accepted, 6 * 2 * (test::kSanitized ? 40 : 200) / 2);
}

// Decoding onto zeros, images one after another into one buffer that only
// has its written ranges cleared in between (as mc-centroid reuses it): the
// same bytes as liblz4's decode, zero outside the ranges reported, and
// damaged blocks either refused or decoded as liblz4 decodes them.
TEST(ChunkCompression, Lz4DecodeOntoZerosGivesTheImageAndWhereItMayBeNonZero) {
  std::mt19937 rng(11);
  const int width = test::kSanitized ? 200 : 640, height = test::kSanitized ? 100 : 240;
  const size_t size = static_cast<size_t>(width) * height;
  std::vector<uint8_t> buffer(size, 0);
  std::vector<ByteRange> written;
  int decoded_images = 0;
  for (int image = 0; image < 24; ++image) {
    std::vector<uint8_t> data = MarkerImage(width, height, 100 + image);
    if (image % 3 == 1) {  // runs of other values and repeats from far back
      for (size_t i = size / 2; i < size; ++i) data[i] = i % 3 ? data[i - size / 2] : 0;
    }
    if (image % 3 == 2) {  // blobs on zeros, no noise
      for (uint8_t& b : data) b = b >= 200 ? b : 0;
    }
    if (image % 6 == 5) std::fill(data.begin(), data.end(), 0);
    std::vector<uint8_t> block(LZ4_compressBound(static_cast<int>(size)));
    const int n = LZ4_compress_default(reinterpret_cast<const char*>(data.data()),
                                       reinterpret_cast<char*>(block.data()),
                                       static_cast<int>(size), static_cast<int>(block.size()));
    ASSERT_GT(n, 0);
    block.resize(n);
    for (int trial = 0; trial < (test::kSanitized ? 6 : 12); ++trial) {
      std::vector<uint8_t> bad = block;
      for (int flips = 0; flips < trial % 3; ++flips) bad[rng() % bad.size()] ^= 1 + rng() % 255;
      // The reference: the plain decoder (Lz4BlockDecoderGivesLiblz4sBytes
      // checks it against liblz4) on a fresh buffer.
      std::vector<uint8_t> plain(size, 0xAB);
      const bool plain_ok = Lz4DecodeBlock(bad, plain);
      const bool ok = Lz4DecodeBlockOntoZeros(bad, buffer, &written);
      ASSERT_EQ(ok, plain_ok) << "image " << image << " trial " << trial;
      if (!ok) {  // anything may be left: the caller clears it all
        std::fill(buffer.begin(), buffer.end(), 0);
        continue;
      }
      ASSERT_TRUE(trial % 3 != 0 || buffer == data) << "image " << image;
      ++decoded_images;
      ASSERT_TRUE(buffer == plain) << "image " << image << " trial " << trial;
      std::vector<uint8_t> outside = buffer;
      size_t last_end = 0, covered = 0;
      for (size_t r = 0; r < written.size(); ++r) {
        ASSERT_LT(written[r].begin, written[r].end);
        ASSERT_TRUE(r == 0 || written[r].begin > last_end) << "ranges sorted and apart";
        ASSERT_LE(written[r].end, size);
        std::fill(outside.begin() + written[r].begin, outside.begin() + written[r].end, 0);
        std::fill(buffer.begin() + written[r].begin, buffer.begin() + written[r].end, 0);
        last_end = written[r].end;
        covered += written[r].end - written[r].begin;
      }
      ASSERT_TRUE(std::all_of(outside.begin(), outside.end(), [](uint8_t b) { return b == 0; }))
          << "a non-zero byte outside the ranges, image " << image;
      // Zero runs are skipped: what is written stays near the bright bytes
      // (ranges merge across gaps < 64 bytes); of an all-zero image only the
      // last sequence's few literals.
      if (trial == 0 && image % 3 == 2) {
        const size_t bright = std::count_if(data.begin(), data.end(), [](uint8_t b) { return b; });
        EXPECT_LE(covered, image % 6 == 5 ? 16u : 20 * bright) << "image " << image;
      }
    }
  }
  EXPECT_GT(decoded_images, 24);  // the undamaged ones and some others
  // The chunk layout: DecodeChunkOntoZeros through the pipeline; a chunk
  // stored raw (mask bit 0) or deflated counts as written whole.
  const std::vector<uint8_t> data = MarkerImage(width, height, 7);
  Lz4ChunkEncoder encoder(size);
  uint32_t mask = 9;
  const std::span<const uint8_t> encoded = encoder.Encode(data.data(), size, &mask);
  ASSERT_EQ(mask, 0u);
  std::fill(buffer.begin(), buffer.end(), 0);
  const std::vector<int> lz4 = {kLz4FilterId}, deflate = {1};
  ASSERT_EQ(DecodeChunkOntoZeros(lz4, 0, encoded, buffer, &written), ChunkDecode::kOk);
  EXPECT_EQ(buffer, data);
  EXPECT_FALSE(written.empty());
  EXPECT_EQ(DecodeChunkOntoZeros(lz4, 1, data, buffer, &written), ChunkDecode::kOk);
  EXPECT_EQ(buffer, data);
  ASSERT_EQ(written.size(), 1u);
  EXPECT_EQ(written[0].end - written[0].begin, size);
  std::vector<uint8_t> zlib;
  DeflateChunk(data.data(), size, 1, &zlib);
  EXPECT_EQ(DecodeChunkOntoZeros(deflate, 0, zlib, buffer, &written), ChunkDecode::kOk);
  EXPECT_EQ(written.size(), 1u);
  EXPECT_EQ(
      DecodeChunkOntoZeros(lz4, 0, std::span<const uint8_t>(encoded).first(20), buffer, &written),
      ChunkDecode::kDamaged);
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

TEST(BulkChunks, ShuffleIsHdf5sByteTransposeAndUnshuffleUndoesIt) {
  // Three 4-byte elements and two trailing bytes (copied as they are).
  const std::vector<uint8_t> in = {0, 1, 2, 3, 10, 11, 12, 13, 20, 21, 22, 23, 98, 99};
  std::vector<uint8_t> shuffled(in.size()), back(in.size());
  ShuffleBytes(in.data(), in.size(), 4, shuffled.data());
  EXPECT_EQ(shuffled, (std::vector<uint8_t>{0, 10, 20, 1, 11, 21, 2, 12, 22, 3, 13, 23, 98, 99}));
  UnshuffleBytes(shuffled.data(), shuffled.size(), 4, back.data());
  EXPECT_EQ(back, in);
  // Element sizes 2, 3, 4 and 8 against the definition, with trailing bytes.
  for (size_t element_size : {2u, 3u, 4u, 8u}) {
    for (size_t elements : {2u, 15u, 16u, 17u, 33u, 1000u}) {
      const size_t size = elements * element_size + element_size / 2;
      std::vector<uint8_t> data(size);
      for (size_t i = 0; i < size; ++i) data[i] = static_cast<uint8_t>(i * 37 + i / 7);
      std::vector<uint8_t> expected(size), got(size), undone(size);
      for (size_t i = 0; i < elements; ++i) {
        for (size_t b = 0; b < element_size; ++b) {
          expected[b * elements + i] = data[i * element_size + b];
        }
      }
      std::copy(data.begin() + elements * element_size, data.end(),
                expected.begin() + elements * element_size);
      ShuffleBytes(data.data(), size, element_size, got.data());
      EXPECT_EQ(got, expected) << element_size << " x " << elements;
      UnshuffleBytes(got.data(), size, element_size, undone.data());
      EXPECT_EQ(undone, data) << element_size << " x " << elements;
    }
  }
}

// Values whose bytes differ (so a wrong shuffle or a wrong row shows).
template <typename T>
std::vector<T> Noise(size_t count, uint32_t seed) {
  std::mt19937 random(seed);
  std::vector<T> values(count);
  for (T& value : values) {
    const uint64_t bits = (uint64_t{random()} << 32) | random();
    if constexpr (std::is_floating_point_v<T>) {
      value = static_cast<T>(static_cast<double>(bits % 100000) * 0.001 - 50.0);
    } else {
      std::memcpy(&value, &bits, sizeof(T));
    }
  }
  return values;
}

// Writes through the in-process path and reads with HDF5's filter pipeline
// (H5Dread), and the other way round; several chunks, an edge chunk, rows of
// several values, with and without the shuffle, and a chunk that deflate does
// not shrink (stored raw with the filter's mask bit).
template <typename T>
void CheckBothWays(File& file, const std::string& name, const Dims& dims, hsize_t chunk_rows,
                   bool shuffle, bool incompressible) {
  hsize_t count = 1;
  for (hsize_t d : dims) count *= d;
  std::vector<T> values = Noise<T>(count, 7);
  if (!incompressible) {
    for (size_t i = 0; i < values.size(); i += 3) values[i] = T{};
  }
  DatasetOptions options;
  options.deflate_level = 1;
  options.shuffle = shuffle;
  options.chunk = dims;
  options.chunk[0] = chunk_rows;
  const hid_t memory = NativeTypeId(NumberTypeOf<T>());
  // In-process writer, HDF5 reader.
  file.WriteDataset<T>("/ours/" + name, values, dims, options);
  Dataset ours = file.OpenDataset("/ours/" + name);
  std::vector<T> read(count);
  ASSERT_GE(H5Dread(ours.id(), memory, H5S_ALL, H5S_ALL, H5P_DEFAULT, read.data()), 0);
  EXPECT_EQ(read, values) << name << ": written in-process, read by HDF5";
  // HDF5 writer, in-process reader.
  Dataset theirs = file.CreateDataset<T>("/theirs/" + name, dims, options);
  ASSERT_GE(H5Dwrite(theirs.id(), memory, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0);
  std::vector<T> fast(count);
  ASSERT_TRUE(ReadBulkChunks(theirs.id(), memory, fast.data(), count)) << name;
  EXPECT_EQ(fast, values) << name << ": written by HDF5, read in-process";
  EXPECT_EQ(theirs.Read<T>(), values) << name;
}

TEST(BulkChunks, StoreAndReadWhatHdf5sFiltersDo) {
  test::TempDir dir;
  File file = File::Create(dir.File("bulk.h5"));
  CheckBothWays<float>(file, "float_rows", {1000}, 300, true, false);
  CheckBothWays<double>(file, "xyz", {257, 3}, 64, true, false);
  CheckBothWays<int64_t>(file, "offsets", {5001}, 5001, true, false);
  CheckBothWays<uint8_t>(file, "status", {99, 10}, 40, true, false);
  CheckBothWays<uint32_t>(file, "flags_plain_deflate", {777}, 100, false, false);
  CheckBothWays<uint64_t>(file, "incompressible", {512, 2}, 128, true, true);
}

TEST(BulkChunks, ChunksDeflateWouldHardlyShrinkAreStoredShuffledOnly) {
  // Measured values (full mantissas) save ~10 % under deflate; indices and
  // constant columns far more. With the stage files' ratio the first are
  // stored shuffled with the deflate skipped in the chunk's mask, the others
  // deflated; HDF5's own pipeline reads both (any reader does); the default
  // ratio deflates every chunk that shrinks, as before.
  std::mt19937 random(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> measured(3 * 20000);
  for (double& v : measured) v = 1.5 + 0.3 * normal(random);
  std::vector<int32_t> indices(40000);
  for (size_t i = 0; i < indices.size(); ++i) indices[i] = static_cast<int32_t>(i % 10);
  const std::vector<float> constant(40000, 1.0f);
  std::vector<float> tiny(100);  // within one sample: deflated whole (if it shrinks)
  for (float& v : tiny) v = static_cast<float>(normal(random));
  EXPECT_TRUE(DeflateLikelyPays(reinterpret_cast<const uint8_t*>(tiny.data()), tiny.size() * 4, 4,
                                true, 1, 0.8));
  EXPECT_FALSE(DeflateLikelyPays(reinterpret_cast<const uint8_t*>(measured.data()),
                                 measured.size() * 8, 8, false, 1, 0.8));
  test::TempDir dir;
  const std::string path = dir.File("pays.h5");
  {
    File file = File::Create(path);
    DatasetOptions stage;
    stage.deflate_level = 1;
    stage.chunk = {8000, 3};
    stage.deflate_below_ratio = 0.8;
    file.WriteDataset<double>("/measured", measured, {20000, 3}, stage);
    DatasetOptions always = stage;
    always.deflate_below_ratio = 1.0;
    file.WriteDataset<double>("/measured_always", measured, {20000, 3}, always);
    stage.chunk = {40000};
    file.WriteDataset<int32_t>("/indices", indices, {40000}, stage);
    file.WriteDataset<float>("/constant", constant, {40000}, stage);
    file.Close();
  }
  File file = File::Open(path);
  const auto mask_of = [&](const std::string& name, const Dims& offset) {
    const std::optional<ChunkInfo> info = file.OpenDataset(name).ChunkAt(offset);
    return info.has_value() ? static_cast<int>(info->filter_mask) : -1;
  };
  // Mask bit 1: the second filter (deflate, after the shuffle) skipped.
  for (hsize_t row : {0, 8000, 16000}) EXPECT_EQ(mask_of("/measured", {row, 0}), 2) << row;
  EXPECT_EQ(mask_of("/measured_always", {0, 0}), 0);
  EXPECT_EQ(mask_of("/indices", {0}), 0);
  EXPECT_EQ(mask_of("/constant", {0}), 0);
  EXPECT_LT(file.OpenDataset("/constant").ChunkAt({0})->size, 1000u);
  // (a rank-2 dataset: the chunk offset has two coordinates)
  const std::optional<ChunkInfo> measured_chunk = file.OpenDataset("/measured").ChunkAt({0, 0});
  ASSERT_TRUE(measured_chunk.has_value());
  EXPECT_EQ(measured_chunk->size, 8000u * 3 * 8);
  // Read back the same bits, in-process and by HDF5's filter pipeline.
  EXPECT_EQ(file.ReadDataset<double>("/measured", {20000, 3}), measured);
  std::vector<double> by_hdf5(measured.size());
  ASSERT_GE(H5Dread(file.OpenDataset("/measured").id(), NativeTypeId(NumberTypeOf<double>()),
                    H5S_ALL, H5S_ALL, H5P_DEFAULT, by_hdf5.data()),
            0);
  EXPECT_EQ(by_hdf5, measured);
  EXPECT_EQ(file.ReadDataset<int32_t>("/indices", {40000}), indices);
  EXPECT_EQ(file.ReadDataset<float>("/constant", {40000}), constant);
}

TEST(BulkChunks, OtherLayoutsAndDamagedChunksAreLeftToHdf5) {
  test::TempDir dir;
  const std::string path = dir.File("bulk.h5");
  const std::vector<float> values = Noise<float>(4000, 3);
  {
    File file = File::Create(path);
    DatasetOptions deflated;
    deflated.deflate_level = 1;
    deflated.chunk = {1000};
    file.WriteDataset<float>("/deflated", values, {4000}, deflated);
    file.WriteDataset<float>("/plain", values, {4000});
    file.Close();
  }
  {
    File file = File::Open(path);
    const hid_t memory = NativeTypeId(NumberTypeOf<float>());
    std::vector<float> read(4000);
    // Not chunked: HDF5's own read.
    EXPECT_FALSE(ReadBulkChunks(file.OpenDataset("/plain").id(), memory, read.data(), 4000));
    // A memory type other than the stored one: HDF5 converts.
    std::vector<double> wide(4000);
    EXPECT_FALSE(ReadBulkChunks(file.OpenDataset("/deflated").id(),
                                NativeTypeId(NumberTypeOf<double>()), wide.data(), 4000));
    EXPECT_EQ(file.ReadDataset<double>("/deflated", {4000})[17], static_cast<double>(values[17]));
  }
  // Damage the second chunk's stream: the in-process read refuses it, and the
  // read through HDF5 says the file is damaged (not garbage values).
  haddr_t address = 0;
  {
    File file = File::Open(path);
    std::optional<ChunkInfo> info = file.OpenDataset("/deflated").ChunkAt({1000});
    ASSERT_TRUE(info.has_value());
    address = info->address;
  }
  {
    std::FILE* f = std::fopen(path.c_str(), "r+b");
    ASSERT_NE(f, nullptr);
    std::fseek(f, static_cast<long>(address) + 2, SEEK_SET);
    const uint8_t garbage[16] = {0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff,
                                 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff};
    std::fwrite(garbage, 1, sizeof(garbage), f);
    std::fclose(f);
  }
  File file = File::Open(path);
  std::vector<float> read(4000);
  EXPECT_FALSE(ReadBulkChunks(file.OpenDataset("/deflated").id(),
                              NativeTypeId(NumberTypeOf<float>()), read.data(), 4000));
  try {
    file.ReadDataset<float>("/deflated", {4000});
    ADD_FAILURE() << "a damaged chunk was read";
  } catch (const mc::InputError& error) {
    EXPECT_NE(std::string(error.what()).find("/deflated"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace mc::h5
