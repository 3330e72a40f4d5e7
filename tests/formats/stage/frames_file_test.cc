#include "formats/stage/frames_file.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <thread>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

#include "formats/hdf5/chunk_compression.h"
#include "formats/hdf5/hdf5_file.h"
#include "formats/hdf5/lz4_chunk.h"
#include "formats/stage/centroids_file.h"
#include "tests/formats/stage/stage_test_data.h"
#include "tests/support/damage_chunk.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_support.h"

namespace mc {
namespace {

using test::ExpectInputError;

std::vector<FrameCameraInfo> TwoCameras() { return {{"cam01", 64, 48, 8}, {"cam02", 40, 30, 12}}; }

// A dark image with a few bright blobs; every 7th frame of camera 1 is noise
// (incompressible, stored raw).
std::vector<uint8_t> MakeImage(const FrameCameraInfo& camera, int frame, int camera_index) {
  std::vector<uint8_t> bytes(camera.image_bytes(), 0);
  std::mt19937 random(frame * 31 + camera_index);
  if (camera_index == 1 && frame % 7 == 3) {
    for (size_t i = 0; i + 1 < bytes.size(); i += 2) {
      uint16_t value = static_cast<uint16_t>(random());
      std::memcpy(&bytes[i], &value, 2);
    }
    return bytes;
  }
  for (int blob = 0; blob < 4; ++blob) {
    int cx = 3 + random() % (camera.width - 6), cy = 3 + random() % (camera.height - 6);
    for (int y = cy - 2; y <= cy + 2; ++y) {
      for (int x = cx - 2; x <= cx + 2; ++x) {
        size_t pixel = static_cast<size_t>(y) * camera.width + x;
        if (camera.bytes_per_pixel() == 1) {
          bytes[pixel] = static_cast<uint8_t>(200 + blob + frame);
        } else {
          uint16_t value = static_cast<uint16_t>(4000 + 10 * blob + frame);
          std::memcpy(&bytes[2 * pixel], &value, 2);
        }
      }
    }
  }
  return bytes;
}

bool Missing(int frame, int camera) { return frame == 4 && camera == 1; }
int64_t FrameIndexOf(int frame) { return 100 + frame + (frame >= 5 ? 3 : 0); }  // a gap

// Writes `frames` frames of TwoCameras() to `writer`.
// caller_deflate_level > 0: the images are deflated here at that level and
// handed to the writer as chunks (as mc-synth's workers do).
void WriteFrames(FramesWriter* writer, int first, int count, int caller_deflate_level = 0) {
  std::vector<FrameCameraInfo> cameras = TwoCameras();
  for (int t = first; t < first + count; ++t) {
    std::vector<std::vector<uint8_t>> images, chunks(2);
    std::vector<CameraFrame> frames(2);
    for (int c = 0; c < 2; ++c) {
      images.push_back(MakeImage(cameras[c], t, c));
      if (caller_deflate_level > 0 && !Missing(t, c)) {
        frames[c].chunk_filter_mask =
            h5::DeflateChunk(images[c].data(), images[c].size(), caller_deflate_level, &chunks[c]);
        frames[c].chunk = chunks[c];
      }
      frames[c].device_timestamp_ns = 1'000'000'000LL * c + 8'333'333LL * t;
      frames[c].host_timestamp_ns = 1'700'000'000'000'000'000LL + 8'333'333LL * t + c;
      if (Missing(t, c)) {
        frames[c].status = FrameStatus::kMissing;
      } else {
        frames[c].pixels = images[c].data();
        frames[c].status = t == 6 && c == 0 ? FrameStatus::kIncomplete : FrameStatus::kOk;
      }
    }
    writer->WriteFrame(FrameIndexOf(t), frames);
  }
}

TrialInfo FramesTrial() {
  TrialInfo trial = test::SampleTrial(0);
  trial.frame_rate_hz = 120;
  return trial;
}

void ExpectFrames(const FramesReader& reader, int count) {
  ASSERT_EQ(reader.num_frames(), count);
  ASSERT_EQ(reader.num_cameras(), 2);
  std::vector<FrameCameraInfo> cameras = TwoCameras();
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(reader.cameras()[c].id, cameras[c].id);
    EXPECT_EQ(reader.cameras()[c].width, cameras[c].width);
    EXPECT_EQ(reader.cameras()[c].height, cameras[c].height);
    EXPECT_EQ(reader.cameras()[c].bit_depth, cameras[c].bit_depth);
  }
  EXPECT_EQ(reader.CameraIndex("cam02"), 1);
  EXPECT_EQ(reader.CameraIndex("cam09"), -1);
  EXPECT_EQ(reader.trial().frame_rate_hz, 120);
  EXPECT_EQ(reader.trial().calibration_yaml, FramesTrial().calibration_yaml);
  ASSERT_EQ(reader.trial().frame_index.size(), static_cast<size_t>(count));
  for (int t = 0; t < count; ++t) {
    EXPECT_EQ(reader.frame_index(t), FrameIndexOf(t));
    for (int c = 0; c < 2; ++c) {
      EXPECT_EQ(reader.device_timestamp_ns(t, c), 1'000'000'000LL * c + 8'333'333LL * t);
      EXPECT_EQ(reader.host_timestamp_ns(t, c), 1'700'000'000'000'000'000LL + 8'333'333LL * t + c);
      std::vector<uint8_t> pixels(cameras[c].image_bytes(), 0xFF);
      ImageReadStatus status = reader.ReadImage(t, c, pixels.data());
      if (Missing(t, c)) {
        EXPECT_EQ(reader.status(t, c), FrameStatus::kMissing);
        EXPECT_EQ(status, ImageReadStatus::kMissing);
        EXPECT_EQ(pixels, std::vector<uint8_t>(pixels.size(), 0));
      } else {
        EXPECT_EQ(reader.status(t, c),
                  t == 6 && c == 0 ? FrameStatus::kIncomplete : FrameStatus::kOk);
        EXPECT_EQ(status, ImageReadStatus::kOk);
        EXPECT_TRUE(pixels == MakeImage(cameras[c], t, c)) << "frame " << t << " camera " << c;
      }
    }
  }
}

TEST(FramesFile, StreamsTenFramesOfTwoCamerasAndReadsThemBackPixelExact) {
  test::TempDir dir;
  std::string path = dir.File("trial.frames.h5");
  FramesWriter writer =
      FramesWriter::Create(path, TwoCameras(), FramesTrial(), test::SampleProvenance("mc-record"));
  EXPECT_FALSE(std::filesystem::exists(path));  // only the temporary while recording
  EXPECT_TRUE(std::filesystem::exists(writer.temp_path()));
  WriteFrames(&writer, 0, 5);
  writer.Flush();
  WriteFrames(&writer, 5, 5);
  EXPECT_EQ(writer.num_frames(), 10);
  writer.Close();
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(writer.temp_path()));

  FramesReader reader = FramesReader::Open(path);
  EXPECT_TRUE(reader.complete());
  ExpectFrames(reader, 10);
  EXPECT_EQ(ReadFileKind(path), FileKind::kFrames);
  EXPECT_EQ(ReadTrialInfo(path).frame_index.size(), 10u);
  EXPECT_EQ(ReadProvenance(path).creator, "mc-record");

  // The layout SPEC.md promises: one deflated chunk per image, none for a
  // missing one.
  h5::File file = h5::File::Open(path);
  h5::Dataset images = file.OpenDataset("/cameras/cam02/images");
  EXPECT_EQ(images.dims(), (h5::Dims{10, 30, 40}));
  EXPECT_EQ(images.ChunkDims(), (h5::Dims{1, 30, 40}));
  EXPECT_FALSE(images.ChunkAt({4, 0, 0}).has_value());
  std::optional<h5::ChunkInfo> dark = images.ChunkAt({0, 0, 0});
  ASSERT_TRUE(dark.has_value());
  EXPECT_EQ(dark->filter_mask, 0u);
  EXPECT_LT(dark->size, 40u * 30u * 2u / 4u);
  std::optional<h5::ChunkInfo> noise = images.ChunkAt({3, 0, 0});
  ASSERT_TRUE(noise.has_value());
  EXPECT_EQ(noise->filter_mask, 1u);  // stored raw
  EXPECT_EQ(file.ReadNumberAttribute<int64_t>("/", "frames_written"), 10);
  EXPECT_EQ(file.ReadNumberAttribute<int32_t>("/cameras/cam02", "bit_depth"), 12);
  EXPECT_EQ(file.ReadStringList("/camera_ids"), (std::vector<std::string>{"cam01", "cam02"}));
}

TEST(FramesFile, UncompressedAndThreadedWritersReadTheSame) {
  for (int variant = 0; variant < 2; ++variant) {
    test::TempDir dir;
    std::string path = dir.File("trial.frames.h5");
    FramesWriterOptions options;
    if (variant == 0) options.compression = FrameCompression::kNone;
    if (variant == 1) options.num_threads = 2;
    FramesWriter writer = FramesWriter::Create(path, TwoCameras(), FramesTrial(),
                                               test::SampleProvenance("mc-synth"), options);
    WriteFrames(&writer, 0, 10);
    writer.Close();
    ExpectFrames(FramesReader::Open(path), 10);
  }
}

// Chunks the caller deflated (in its own threads, at its own level) are
// stored byte for byte, not compressed again, and read back pixel exact.
TEST(FramesFile, CallerDeflatedChunksAreStoredAsGiven) {
  test::TempDir dir;
  std::string path = dir.File("trial.frames.h5");
  FramesWriter writer =
      FramesWriter::Create(path, TwoCameras(), FramesTrial(), test::SampleProvenance("mc-synth"));
  WriteFrames(&writer, 0, 10, /*caller_deflate_level=*/9);
  writer.Close();
  ExpectFrames(FramesReader::Open(path), 10);
  const h5::File file = h5::File::Open(path);
  const std::vector<FrameCameraInfo> cameras = TwoCameras();
  int compared = 0;
  for (int c = 0; c < 2; ++c) {
    const h5::Dataset images = file.OpenDataset("/cameras/" + cameras[c].id + "/images");
    for (int t = 0; t < 10; ++t) {
      if (Missing(t, c)) continue;
      const std::vector<uint8_t> image = MakeImage(cameras[c], t, c);
      std::vector<uint8_t> expected, stored;
      const uint32_t expected_mask = h5::DeflateChunk(image.data(), image.size(), 9, &expected);
      uint32_t mask = 7;
      ASSERT_TRUE(images.ReadChunk({static_cast<hsize_t>(t), 0, 0}, &stored, &mask));
      EXPECT_EQ(mask, expected_mask);
      EXPECT_EQ(stored, expected) << "camera " << c << " frame " << t;
      ++compared;
    }
  }
  EXPECT_GT(compared, 10);
}

// Ten frames of TwoCameras() (some missing) stored with `compression`; LZ4
// images encoded by the writer's caller, as mc-record does.
void WriteTwoCameraFrames(const std::string& path, FrameCompression compression) {
  const std::vector<FrameCameraInfo> cameras = TwoCameras();
  FramesWriterOptions options;
  options.compression = compression;
  FramesWriter writer = FramesWriter::Create(path, cameras, FramesTrial(),
                                             test::SampleProvenance("mc-record"), options);
  // One encoder per camera (each keeps its chunk until the next Encode).
  std::vector<h5::Lz4ChunkEncoder> encoders;
  for (const FrameCameraInfo& camera : cameras) encoders.emplace_back(camera.image_bytes());
  for (int t = 0; t < 10; ++t) {
    std::vector<std::vector<uint8_t>> images;
    std::vector<CameraFrame> frames(2);
    for (int c = 0; c < 2; ++c) {
      images.push_back(MakeImage(cameras[c], t, c));
      if (Missing(t, c)) {
        frames[c].status = FrameStatus::kMissing;
        continue;
      }
      frames[c].pixels = images[c].data();
      if (compression == FrameCompression::kLz4) {
        frames[c].chunk =
            encoders[c].Encode(images[c].data(), images[c].size(), &frames[c].chunk_filter_mask);
      }
    }
    writer.WriteFrame(FrameIndexOf(t), frames);
  }
  writer.Close();
}

// Reading into one reused ImageBuffer (as mc-centroid does): LZ4 images
// decoded onto zeros, and deflated ones inflated over whatever the buffer
// held, give the same pixels as a plain read, whatever was read into the
// buffer before (raw noise, a missing image, another camera's size), and
// NonZeroSpans holds every non-zero pixel.
TEST(FramesFile, AReusedImageBufferReadsTheSamePixels) {
  test::TempDir dir;
  const std::vector<FrameCameraInfo> cameras = TwoCameras();
  for (FrameCompression compression : {FrameCompression::kLz4, FrameCompression::kDeflate}) {
    const std::string path = dir.File(compression == FrameCompression::kLz4 ? "lz4.h5" : "z.h5");
    WriteTwoCameraFrames(path, compression);
    const FramesReader reader = FramesReader::Open(path);
    ImageBuffer buffer(std::max(cameras[0].image_bytes(), cameras[1].image_bytes()));
    std::vector<ImageSpan> spans;
    size_t written_lz4 = 0, read = 0;  // bytes written, of images read onto zeros
    for (int pass = 0; pass < 2; ++pass) {
      for (int t = 0; t < 10; ++t) {
        for (int c = pass; c >= 0 && c < 2; c += pass == 0 ? 1 : -1) {
          const size_t bytes = cameras[c].image_bytes();
          std::vector<uint8_t> plain(bytes, 0xFF);
          const ImageReadStatus expected = reader.ReadImage(t, c, plain.data());
          ASSERT_EQ(reader.ReadImage(t, c, &buffer), expected);
          ASSERT_TRUE(std::equal(plain.begin(), plain.end(), buffer.data()))
              << "frame " << t << " camera " << c;
          const int width = cameras[c].width, bpp = cameras[c].bytes_per_pixel();
          buffer.NonZeroSpans(width, cameras[c].height, bpp, &spans);
          for (size_t i = 1; i < spans.size(); ++i) {
            ASSERT_TRUE(spans[i].y > spans[i - 1].y ||
                        (spans[i].y == spans[i - 1].y && spans[i].x0 > spans[i - 1].x1))
                << "spans sorted and apart";
          }
          for (size_t byte = 0; byte < bytes; ++byte) {
            if (plain[byte] == 0) continue;
            const int y = static_cast<int>(byte / (width * bpp)),
                      x = static_cast<int>(byte % (width * bpp)) / bpp;
            ASSERT_TRUE(std::any_of(
                spans.begin(), spans.end(),
                [&](const ImageSpan& span) { return span.y == y && span.x0 <= x && x < span.x1; }))
                << "pixel (" << x << ", " << y << ") frame " << t << " camera " << c;
          }
          if (!buffer.all_written()) {
            for (const h5::ByteRange& r : buffer.written()) written_lz4 += r.end - r.begin;
            read += bytes;
          }
        }
      }
    }
    if (compression == FrameCompression::kLz4) {
      EXPECT_GT(read, 0u) << "no image decoded onto zeros";
      EXPECT_LT(written_lz4, read / 2) << "dark images written whole";
    } else {
      // Inflated straight over the last image, not onto zeros first (the
      // zeroing was ~6 % of a noisy deflated pass): every byte written.
      EXPECT_EQ(read, 0u) << "a deflated image was read onto zeros";
    }
  }
}

// An uninitialised buffer (ImageBuffer::Uninitialized: mc-centroid's kept
// background samples and workers' buffers, not zeroed) reads the same pixels
// as a plain read whatever it held, also where LZ4 decodes onto zeros: it
// counts as written whole, so the first such read zeroes it all.
TEST(FramesFile, AnUninitialisedImageBufferReadsTheSamePixels) {
  test::TempDir dir;
  const std::vector<FrameCameraInfo> cameras = TwoCameras();
  for (FrameCompression compression :
       {FrameCompression::kLz4, FrameCompression::kDeflate, FrameCompression::kNone}) {
    const std::string path = dir.File("u" + std::to_string(static_cast<int>(compression)) + ".h5");
    WriteTwoCameraFrames(path, compression);
    const FramesReader reader = FramesReader::Open(path);
    int compared = 0;
    for (int t = 0; t < 10; ++t) {
      for (int c = 0; c < 2; ++c) {
        const size_t bytes = cameras[c].image_bytes();
        ImageBuffer buffer = ImageBuffer::Uninitialized(bytes);
        EXPECT_TRUE(buffer.all_written());
        std::memset(buffer.data(), 0xA5, bytes);  // what the allocator may hand out
        std::vector<uint8_t> plain(bytes, 0xFF);
        const ImageReadStatus expected = reader.ReadImage(t, c, plain.data());
        ASSERT_EQ(reader.ReadImage(t, c, &buffer), expected);
        ASSERT_TRUE(std::equal(plain.begin(), plain.end(), buffer.data()))
            << "frame " << t << " camera " << c << " compression " << static_cast<int>(compression);
        ++compared;
      }
    }
    EXPECT_EQ(compared, 20);
  }
}

// trial.frames.h5 in `dir`: `frames` frames of TwoCameras(), closed.
std::string WriteClosedFile(const test::TempDir& dir, int frames, const char* creator) {
  const std::string path = dir.File("trial.frames.h5");
  FramesWriter writer =
      FramesWriter::Create(path, TwoCameras(), FramesTrial(), test::SampleProvenance(creator));
  WriteFrames(&writer, 0, frames);
  writer.Close();
  return path;
}

TEST(FramesFile, ReadsFromMemory) {
  test::TempDir dir;
  const std::string path = WriteClosedFile(dir, 7, "mc-synth");
  std::ifstream in(path, std::ios::binary);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
  ExpectFrames(FramesReader::Open(h5::File::OpenFromMemory(bytes, "-")), 7);
}

// Runs `body` in a child process; `body` ends the child with _exit(0) while
// its writer is alive, skipping every destructor and Close() as a killed
// recorder would. Returns the child's pid.
template <typename Body>
pid_t RunAndDieInChild(Body body) {
  pid_t child = ::fork();
  if (child == 0) {
    try {
      body();
    } catch (...) {
      ::_exit(3);
    }
    ::_exit(4);  // body returned: its writer was destroyed
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child status " << status;
  return child;
}

TEST(FramesFile, AWriterThatNeverClosedIsReadableUpToItsLastFlush) {
  test::TempDir dir;
  std::string path = dir.File("trial.frames.h5");
  pid_t child = RunAndDieInChild([&] {
    FramesWriter writer = FramesWriter::Create(path, TwoCameras(), FramesTrial(),
                                               test::SampleProvenance("mc-record"));
    WriteFrames(&writer, 0, 6);
    writer.Flush();
    WriteFrames(&writer, 6, 3);  // written after the flush: not promised
    ::_exit(0);
  });
  EXPECT_FALSE(std::filesystem::exists(path));
  std::string leftover = dir.File(".trial.frames.h5.tmp-" + std::to_string(child));
  ASSERT_TRUE(std::filesystem::exists(leftover));
  EXPECT_EQ(FindUnfinishedFramesFiles(path), std::vector<std::string>{leftover});

  {
    FramesReader reader = FramesReader::Open(leftover);
    EXPECT_FALSE(reader.complete());
    ExpectFrames(reader, 6);
    EXPECT_EQ(ReadTrialInfo(leftover).frame_index.size(), 6u);
  }

  RecoverFramesFile(leftover, path);
  EXPECT_FALSE(std::filesystem::exists(leftover));
  EXPECT_TRUE(FindUnfinishedFramesFiles(path).empty());
  FramesReader recovered = FramesReader::Open(path);
  EXPECT_FALSE(recovered.complete());
  ExpectFrames(recovered, 6);
  h5::File file = h5::File::Open(path);
  EXPECT_EQ(file.OpenDataset("/cameras/cam01/images").dims()[0], 6u);
  EXPECT_EQ(file.OpenDataset("/frame_index").dims()[0], 6u);
  EXPECT_EQ(file.ReadStringAttribute("/", "recovered_from"),
            ".trial.frames.h5.tmp-" + std::to_string(child));

  // Recovering onto an existing file is refused.
  InputError error = ExpectInputError([&] { RecoverFramesFile(path, path); });
  EXPECT_CONTAINS(error.problem(), "already exists");
}

TEST(FramesFile, AWriterKilledBeforeItsFirstFrameLeavesAnEmptyReadableFile) {
  test::TempDir dir;
  std::string path = dir.File("empty.frames.h5");
  pid_t child = RunAndDieInChild([&] {
    FramesWriter writer = FramesWriter::Create(path, TwoCameras(), FramesTrial(),
                                               test::SampleProvenance("mc-record"));
    ::_exit(0);
  });
  std::vector<std::string> leftovers = FindUnfinishedFramesFiles(path);
  ASSERT_EQ(leftovers.size(), 1u);
  EXPECT_EQ(leftovers[0], dir.File(".empty.frames.h5.tmp-" + std::to_string(child)));
  FramesReader reader = FramesReader::Open(leftovers[0]);
  EXPECT_EQ(reader.num_frames(), 0);
  EXPECT_EQ(reader.num_cameras(), 2);
}

TEST(FramesFile, ThreadsReadAtOnceAndGetTheSameImages) {
  // Deflate chunks are decoded outside HDF5 (FramesReader::parallel_decode);
  // the raw files too. Two threads read every image at once, crosswise.
  for (FrameCompression compression : {FrameCompression::kDeflate, FrameCompression::kNone}) {
    test::TempDir dir;
    const std::string path = dir.File("trial.frames.h5");
    FramesWriterOptions options;
    options.compression = compression;
    FramesWriter writer = FramesWriter::Create(path, TwoCameras(), FramesTrial(),
                                               test::SampleProvenance("mc-synth"), options);
    WriteFrames(&writer, 0, 10);
    writer.Close();
    const FramesReader reader = FramesReader::Open(path);
    EXPECT_TRUE(reader.parallel_decode());
    const std::vector<FrameCameraInfo> cameras = TwoCameras();
    std::atomic<int> wrong{0};
    const auto read_all = [&](bool backwards) {
      for (int k = 0; k < 20 * 50; ++k) {
        const int item = backwards ? 19 - k % 20 : k % 20;
        const int t = item / 2, c = item % 2;
        if (Missing(t, c)) continue;
        std::vector<uint8_t> pixels(cameras[c].image_bytes());
        if (reader.ReadImage(t, c, pixels.data()) != ImageReadStatus::kOk ||
            pixels != MakeImage(cameras[c], t, c)) {
          ++wrong;
        }
      }
    };
    std::thread other(read_all, true);
    read_all(false);
    other.join();
    EXPECT_EQ(wrong.load(), 0);
  }
}

TEST(FramesFile, ADamagedChunkIsReportedForThatFrameAndCameraOnly) {
  test::TempDir dir;
  std::string path = dir.File("trial.frames.h5");
  FramesWriter writer =
      FramesWriter::Create(path, TwoCameras(), FramesTrial(), test::SampleProvenance("mc-record"));
  WriteFrames(&writer, 0, 3);
  writer.Close();
  test::DamageChunk(path, "/cameras/cam01/images", {1, 0, 0});
  if (HasFatalFailure()) return;
  FramesReader reader = FramesReader::Open(path);
  std::vector<uint8_t> pixels(64 * 48);
  std::string problem;
  EXPECT_EQ(reader.ReadImage(1, 0, pixels.data(), &problem), ImageReadStatus::kDamaged);
  EXPECT_EQ(pixels, std::vector<uint8_t>(pixels.size(), 0));
  EXPECT_CONTAINS(problem, path + ": /cameras/cam01/images: frame 1 (frame_index 101)");
  EXPECT_EQ(reader.ReadImage(0, 0, pixels.data()), ImageReadStatus::kOk);
  EXPECT_EQ(pixels, MakeImage(TwoCameras()[0], 0, 0));
  EXPECT_EQ(reader.ReadImage(2, 0, pixels.data()), ImageReadStatus::kOk);
  std::vector<uint8_t> other(40 * 30 * 2);
  EXPECT_EQ(reader.ReadImage(1, 1, other.data()), ImageReadStatus::kOk);
}

TEST(FramesFile, WithoutCloseNothingIsLeft) {
  test::TempDir dir;
  std::string path = dir.File("trial.frames.h5");
  std::string temp;
  {
    FramesWriter writer =
        FramesWriter::Create(path, TwoCameras(), FramesTrial(), test::SampleProvenance("mc-synth"));
    WriteFrames(&writer, 0, 2);
    temp = writer.temp_path();
    EXPECT_TRUE(std::filesystem::exists(temp));
  }
  EXPECT_FALSE(std::filesystem::exists(temp));
  EXPECT_FALSE(std::filesystem::exists(path));

  FramesWriter abandoned =
      FramesWriter::Create(path, TwoCameras(), FramesTrial(), test::SampleProvenance("mc-synth"));
  abandoned.Abandon();
  EXPECT_FALSE(std::filesystem::exists(abandoned.temp_path()));
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(FramesFile, TruthGoesIntoTheFileAtClose) {
  test::TempDir dir;
  std::string path = dir.File("synth.frames.h5");
  FramesWriter writer =
      FramesWriter::Create(path, TwoCameras(), FramesTrial(), test::SampleProvenance("mc-synth"));
  WriteFrames(&writer, 0, 4);
  TruthData truth = test::SampleTruth(4, 0, 0, 2);
  writer.Close(&truth);
  std::optional<TruthData> read = ReadTruth(path);
  ASSERT_TRUE(read.has_value());
  test::ExpectEqual(truth, *read);
  ExpectFrames(FramesReader::Open(path), 4);

  std::string copy = dir.File("copy.frames.h5");
  CopyWithoutTruth(path, copy);
  EXPECT_FALSE(ReadTruth(copy).has_value());
  FramesReader copied = FramesReader::Open(copy);
  EXPECT_TRUE(copied.complete());
  ExpectFrames(copied, 4);
}

TEST(FramesFile, ReaderRefusesOtherKindsAndInconsistentFiles) {
  test::TempDir dir;
  std::string centroids = dir.File("t.c2d.h5");
  WriteCentroidsFile(centroids, test::SampleCentroids(), test::SampleProvenance("mc-centroid"));
  InputError kind = ExpectInputError([&] { FramesReader::Open(centroids); });
  EXPECT_CONTAINS(kind.problem(), "is a mc.centroids file");
  EXPECT_CONTAINS(kind.problem(), "a mc.frames file is needed");

  std::string path = dir.File("trial.frames.h5");
  FramesWriter writer =
      FramesWriter::Create(path, TwoCameras(), FramesTrial(), test::SampleProvenance("mc-record"));
  WriteFrames(&writer, 0, 3);
  writer.Close();
  {
    h5::File file = h5::File::Open(path, h5::File::Mode::kReadWrite);
    file.OpenDataset("/cameras/cam02/host_timestamp_ns").Resize(2);
    file.Close();
  }
  InputError short_timestamps = ExpectInputError([&] { FramesReader::Open(path); });
  EXPECT_EQ(short_timestamps.place(), "/cameras/cam02/host_timestamp_ns");
  EXPECT_CONTAINS(short_timestamps.problem(), "has 2 frames, but frames_written is 3");
  {
    h5::File file = h5::File::Open(path, h5::File::Mode::kReadWrite);
    file.OpenDataset("/cameras/cam02/host_timestamp_ns").Resize(3);
    file.WriteNumberAttribute<int32_t>("/cameras/cam01", "bit_depth", 12);
    file.Close();
  }
  InputError depth = ExpectInputError([&] { FramesReader::Open(path); });
  EXPECT_EQ(depth.place(), "attribute 'bit_depth' of /cameras/cam01");
}

// mc-centroid opens frames files without the time stamps (half the dataset
// opens) and takes the provenance from the open file: the same images,
// status and provenance, and a damaged time stamp dataset, which it never
// reads, does not stop it.
TEST(FramesFile, OpenedWithoutTimestampsReadsTheSameImagesAndProvenance) {
  test::TempDir dir;
  const std::string path = WriteClosedFile(dir, 10, "mc-record");
  {
    const FramesReader full = FramesReader::Open(path);
    const FramesReader lean = FramesReader::Open(path, {.timestamps = false});
    ASSERT_EQ(lean.num_frames(), 10);
    EXPECT_EQ(lean.trial().frame_index, full.trial().frame_index);
    for (int t = 0; t < 10; ++t) {
      for (int c = 0; c < 2; ++c) {
        EXPECT_EQ(lean.status(t, c), full.status(t, c));
        std::vector<uint8_t> a(TwoCameras()[c].image_bytes()), b(a.size());
        EXPECT_EQ(lean.ReadImage(t, c, a.data()), full.ReadImage(t, c, b.data()));
        EXPECT_EQ(a, b) << "frame " << t << " camera " << c;
      }
    }
    const Provenance expected = ReadProvenance(path);
    const Provenance read = lean.provenance();
    EXPECT_EQ(read.creator, "mc-record");
    EXPECT_EQ(read.command_line, expected.command_line);
    EXPECT_EQ(read.created_utc, expected.created_utc);
    EXPECT_EQ(read.history, expected.history);
  }
  {
    h5::File file = h5::File::Open(path, h5::File::Mode::kReadWrite);
    file.OpenDataset("/cameras/cam02/host_timestamp_ns").Resize(2);
    file.Close();
  }
  EXPECT_EQ(FramesReader::Open(path, {.timestamps = false}).num_frames(), 10);
  EXPECT_EQ(ExpectInputError([&] { FramesReader::Open(path); }).place(),
            "/cameras/cam02/host_timestamp_ns");
}

TEST(FramesFileDeathTest, WrongUseIsABug) {
  test::TempDir dir;
  EXPECT_DEATH(
      {
        FramesWriter writer = FramesWriter::Create(dir.File("a.frames.h5"), TwoCameras(),
                                                   FramesTrial(), test::SampleProvenance("x"));
        WriteFrames(&writer, 0, 2);
        WriteFrames(&writer, 1, 1);
      },
      "frame_index 101 after 101");
  EXPECT_DEATH(
      {
        FramesWriter writer = FramesWriter::Create(dir.File("t.frames.h5"), TwoCameras(),
                                                   FramesTrial(), test::SampleProvenance("x"));
        WriteFrames(&writer, 0, 2);
        writer.Close();
        FramesReader::Open(dir.File("t.frames.h5"), {.timestamps = false}).host_timestamp_ns(0, 0);
      },
      "time stamps of a frames file opened without them");
  std::vector<FrameCameraInfo> bad = {{"cam/01", 4, 4, 8}};
  EXPECT_DEATH(FramesWriter::Create(dir.File("b.frames.h5"), bad, FramesTrial(),
                                    test::SampleProvenance("x")),
               "cannot be an HDF5 group name");
  // Options out of range: the Options contract's error, naming the field.
  FramesWriterOptions options;
  options.deflate_level = 12;
  EXPECT_CONTAINS(test::ExpectOptionsError([&] {
                    FramesWriter::Create(dir.File("c.frames.h5"), TwoCameras(), FramesTrial(),
                                         test::SampleProvenance("x"), options);
                  }),
                  "FramesWriterOptions.deflate_level is 12");
  EXPECT_FALSE(std::filesystem::exists(dir.File("c.frames.h5")));
}

}  // namespace
}  // namespace mc
