// mc-centroid's blob detector against an OpenCV baseline, in one process on
// the same frames, on one core; then end to end from a frames file.
//
// Frames: 16 different 1024 x 1024 8-bit images rendered by the virtual
// studio's renderer, each with 40 markers (radius 1.3 to 4 px, Gaussian
// profile of sigma max(1, r/2), peak 220 DN) at random places and 2 DN
// sensor noise on every pixel. Both detectors cut at the same threshold
// (the default automatic one, 6 noise SD above the background) and report
// intensity-weighted centres with the threshold subtracted:
//
//   (a) mc-centroid: BlobDetector::Detect (default options: splitting and
//       circle fits on);
//   (b) OpenCV: cv::threshold + cv::connectedComponentsWithStats (8-connected)
//       + cv::moments of each component's ROI of (I - T) masked to it,
//       cv::setNumThreads(1).
//
// End to end: RunCentroid on a 10-camera frames file written here (deflated
// images, as mc-record and mc-synth write them), with --threads 1 and 2, and
// the read (decompression) alone.
//
//   build/bin/centroid_bench                      # all, then the summary lines
//   build/bin/centroid_bench --benchmark_filter=Detect

#include <benchmark/benchmark.h>
#include <unistd.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <vector>

#include "core/util/allocator.h"
#include "core/util/log.h"
#include "formats/hdf5/bulk_chunks.h"
#include "formats/hdf5/chunk_compression.h"
#include "formats/hdf5/hdf5_file.h"
#include "formats/hdf5/lz4_chunk.h"
#include "formats/stage/centroids_file.h"
#include "formats/stage/frames_file.h"
#include "tools/mc-centroid/centroid.h"
#include "tools/mc-centroid/detector.h"
#include "tools/mc-centroid/threshold.h"
#include "tools/mc-synth/render.h"

namespace mc {
namespace {

constexpr int kWidth = 1024, kHeight = 1024, kMarkers = 40, kFrames = 16;
constexpr int kFileFrames = 30, kFileCameras = 10;

struct Frames {
  std::vector<std::vector<uint8_t>> images;
  ThresholdLevel level;
};

std::vector<RenderBlob> RandomMarkers(std::mt19937_64* rng) {
  std::uniform_real_distribution<double> x(20, kWidth - 20), y(20, kHeight - 20), r(1.3, 4.0);
  std::vector<RenderBlob> blobs;
  for (int m = 0; m < kMarkers; ++m)
    blobs.push_back({Eigen::Vector2d(x(*rng), y(*rng)), r(*rng), 1.0});
  return blobs;
}

const Frames& TestFrames() {
  static const Frames frames = [] {
    Frames f;
    RenderOptions options;
    options.noise_dn = 2.0;
    options.noise_everywhere = true;
    Renderer renderer(kWidth, kHeight, options);
    std::mt19937_64 rng(2024);
    BackgroundEstimator estimator(8);
    for (int i = 0; i < kFrames; ++i) {
      f.images.emplace_back(static_cast<size_t>(kWidth) * kHeight);
      renderer.Render(RandomMarkers(&rng), rng(), f.images.back().data());
      ImageView view{f.images.back().data(), kWidth, kHeight, 1, 8, 0};
      estimator.Add(view);
    }
    estimator.Estimate(&f.level.background, &f.level.noise_sd);
    f.level.threshold = AutoThreshold(f.level.background, f.level.noise_sd, 6.0, 10.0, 255);
    return f;
  }();
  return frames;
}

// Arg: 1 = default options, 0 = no second looks (no splitting, no fits).
void BM_DetectMcCentroid(benchmark::State& state) {
  const Frames& frames = TestFrames();
  DetectorOptions options;
  options.split_merged = options.fit_partial = state.range(0) != 0;
  BlobDetector detector(options);
  std::vector<Centroid> out;
  DetectStats stats;
  int64_t i = 0, blobs = 0;
  for (auto _ : state) {
    out.clear();
    ImageView view{frames.images[i % kFrames].data(), kWidth, kHeight, 1, 8, 0};
    detector.Detect(view, frames.level, nullptr, &out, &stats);
    blobs += static_cast<int64_t>(out.size());
    benchmark::DoNotOptimize(out.data());
    ++i;
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(i), benchmark::Counter::kIsRate);
  state.counters["blobs_per_frame"] = static_cast<double>(blobs) / std::max<int64_t>(1, i);
  state.counters["refined_per_frame"] =
      static_cast<double>(stats.split_blobs + stats.fitted) / std::max<int64_t>(1, i);
}

void BM_DetectOpenCvBaseline(benchmark::State& state) {
  const Frames& frames = TestFrames();
  cv::setNumThreads(1);
  cv::Mat binary, labels, stats, centres, weights;
  std::vector<cv::Point2d> out;
  int64_t i = 0, blobs = 0;
  const double t = frames.level.threshold;
  for (auto _ : state) {
    const cv::Mat image(kHeight, kWidth, CV_8UC1,
                        const_cast<uint8_t*>(frames.images[i % kFrames].data()));
    cv::threshold(image, binary, t, 255, cv::THRESH_BINARY);  // I > T
    const int n = cv::connectedComponentsWithStats(binary, labels, stats, centres, 8, CV_32S);
    out.clear();
    for (int k = 1; k < n; ++k) {
      if (stats.at<int>(k, cv::CC_STAT_AREA) < 2) continue;  // the detector's min_area
      const cv::Rect box(stats.at<int>(k, cv::CC_STAT_LEFT), stats.at<int>(k, cv::CC_STAT_TOP),
                         stats.at<int>(k, cv::CC_STAT_WIDTH), stats.at<int>(k, cv::CC_STAT_HEIGHT));
      weights = cv::Mat::zeros(box.size(), CV_8UC1);
      cv::subtract(image(box), cv::Scalar(t), weights, labels(box) == k);
      const cv::Moments m = cv::moments(weights, false);
      out.emplace_back(box.x + m.m10 / m.m00, box.y + m.m01 / m.m00);
    }
    blobs += static_cast<int64_t>(out.size());
    benchmark::DoNotOptimize(out.data());
    ++i;
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(i), benchmark::Counter::kIsRate);
  state.counters["blobs_per_frame"] = static_cast<double>(blobs) / std::max<int64_t>(1, i);
}

// A read pass over the frame (the memory bound): the sum of its bytes, 64
// bytes a step (SSE2 sums of absolute differences).
void BM_ReadPass(benchmark::State& state) {
  const Frames& frames = TestFrames();
  int64_t i = 0;
  for (auto _ : state) {
    const uint8_t* p = frames.images[i % kFrames].data();
    uint64_t sum = 0;
#if defined(__SSE2__)
    __m128i acc = _mm_setzero_si128();
    const __m128i zero = _mm_setzero_si128();
    for (size_t k = 0; k < static_cast<size_t>(kWidth) * kHeight; k += 64) {
      const __m128i* v = reinterpret_cast<const __m128i*>(p + k);
      acc = _mm_add_epi64(acc, _mm_sad_epu8(_mm_loadu_si128(v), zero));
      acc = _mm_add_epi64(acc, _mm_sad_epu8(_mm_loadu_si128(v + 1), zero));
      acc = _mm_add_epi64(acc, _mm_sad_epu8(_mm_loadu_si128(v + 2), zero));
      acc = _mm_add_epi64(acc, _mm_sad_epu8(_mm_loadu_si128(v + 3), zero));
    }
    sum = static_cast<uint64_t>(_mm_cvtsi128_si64(acc)) +
          static_cast<uint64_t>(_mm_cvtsi128_si64(_mm_unpackhi_epi64(acc, acc)));
#else
    for (size_t k = 0; k < static_cast<size_t>(kWidth) * kHeight; ++k) sum += p[k];
#endif
    benchmark::DoNotOptimize(sum);
    ++i;
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(i), benchmark::Counter::kIsRate);
}

// ---------------------------------------------------------------------------
// End to end

struct BenchDir {
  std::filesystem::path path;
  BenchDir() {
    path = std::filesystem::temp_directory_path() /
           ("mc-centroid-bench-" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
  }
  ~BenchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

const std::filesystem::path& Dir() {
  static BenchDir dir;
  return dir.path;
}

// Frames files of kFileFrames frames of kFileCameras cameras, the rendered
// frames as they are ("noisy": noise on every pixel, deflate shrinks them
// ~3x) or with the pixels at or below the threshold zeroed ("sparse", as a
// recorder's sparse mode stores them, ~100x smaller).
// The encodings end to end runs from a file: 0 deflate (level 1, the
// writers' default), 1 LZ4, 2 none.
// 3 and 4: deflate at levels 6 and 9 (the layout table of formats/SPEC.md).
constexpr const char* kEncodingNames[] = {"deflate", "lz4", "none", "deflate6", "deflate9"};
FrameCompression EncodingOf(int encoding) {
  return encoding == 1 ? FrameCompression::kLz4
                       : (encoding == 2 ? FrameCompression::kNone : FrameCompression::kDeflate);
}
int DeflateLevelOf(int encoding) { return encoding == 3 ? 6 : (encoding == 4 ? 9 : 1); }

// The images as a writer stores them: sparse ones with the pixels at or
// below the threshold zeroed.
std::vector<std::vector<uint8_t>> StoredImages(bool sparse) {
  const Frames& frames = TestFrames();
  std::vector<std::vector<uint8_t>> images = frames.images;
  if (sparse) {
    for (auto& image : images) {
      for (uint8_t& v : image) v = v > frames.level.threshold ? v : 0;
    }
  }
  return images;
}

std::string WriteBenchFile(bool sparse, int encoding) {
  const std::string path = (Dir() / (std::string(sparse ? "sparse." : "noisy.") +
                                     kEncodingNames[encoding] + ".frames.h5"))
                               .string();
  {
    std::vector<FrameCameraInfo> cameras;
    for (int c = 0; c < kFileCameras; ++c) {
      cameras.push_back({"cam" + std::to_string(c + 1), kWidth, kHeight, 8});
    }
    TrialInfo trial;
    trial.frame_rate_hz = 30;
    Provenance provenance;
    provenance.creator = "centroid_bench";
    FramesWriterOptions options;
    options.sync_on_flush = false;
    options.compression = EncodingOf(encoding);
    options.deflate_level = DeflateLevelOf(encoding);
    FramesWriter writer = FramesWriter::Create(path, cameras, trial, provenance, options);
    const std::vector<std::vector<uint8_t>> images = StoredImages(sparse);
    std::vector<h5::Lz4ChunkEncoder> encoders(kFileCameras, h5::Lz4ChunkEncoder(images[0].size()));
    std::vector<CameraFrame> frame(kFileCameras);
    for (int t = 0; t < kFileFrames; ++t) {
      for (int c = 0; c < kFileCameras; ++c) {
        const std::vector<uint8_t>& image = images[(t * kFileCameras + c) % kFrames];
        frame[c].pixels = image.data();
        if (options.compression == FrameCompression::kLz4) {
          frame[c].chunk =
              encoders[c].Encode(image.data(), image.size(), &frame[c].chunk_filter_mask);
        }
      }
      writer.WriteFrame(t, frame);
    }
    writer.Close();
  }
  return path;
}

const std::string& BenchFramesFile(bool sparse, int encoding = 0) {
  static std::map<std::pair<bool, int>, std::string> files;
  std::string& path = files[{sparse, encoding}];
  if (path.empty()) path = WriteBenchFile(sparse, encoding);
  return path;
}

// Args: threads, sparse (0/1), encoding (kEncodingNames).
void BM_EndToEnd(benchmark::State& state) {
  const std::string& input = BenchFramesFile(state.range(1) != 0, static_cast<int>(state.range(2)));
  CentroidOptions options;
  options.input_path = input;
  options.output_path = (Dir() / "bench.c2d.h5").string();
  options.threads = static_cast<int>(state.range(0));
  int64_t camera_frames = 0;
  for (auto _ : state) {
    const CentroidSummary summary = RunCentroid(options);
    camera_frames += summary.processed;
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(camera_frames), benchmark::Counter::kIsRate);
}

// 1 -> 2 threads read in one process: `pairs` pairs of passes of the same
// file, one with --threads 1 and one with --threads 2, in ABBA order (a
// pair's first pass alternates) so that a drift of the machine's speed
// falls on both alike. Separate runs of EndToEnd/1 and EndToEnd/2 moved
// the one-thread pass 89-122 ms from round to round on the shared 2-core
// machine, which the ratio of two such runs carries whole; a pair's two
// passes lie ~0.1 s apart. Counters: the median of the per-pair ratios
// t1 / t2 (pair_ratio, with its quartiles), the ratio of the median pass
// times (median_ratio) and the median rates. Args: sparse (0/1), encoding
// (kEncodingNames), pairs.
void BM_ThreadScalingInterleaved(benchmark::State& state) {
  const std::string& input = BenchFramesFile(state.range(0) != 0, static_cast<int>(state.range(1)));
  const int pairs = static_cast<int>(state.range(2));
  CentroidOptions options;
  options.input_path = input;
  options.output_path = (Dir() / "scaling.c2d.h5").string();
  int64_t camera_frames = 0;
  const auto pass = [&](int threads) {
    options.threads = threads;
    const auto start = std::chrono::steady_clock::now();
    camera_frames = RunCentroid(options).processed;
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  };
  const auto quantile = [](std::vector<double> v, double q) {  // nearest rank
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
  };
  std::vector<double> one, two, ratio;
  for (auto _ : state) {
    pass(1);  // warms the page cache and the allocator, not counted
    one.clear();
    two.clear();
    ratio.clear();
    for (int p = 0; p < pairs; ++p) {
      double t1 = 0, t2 = 0;
      if (p % 2 == 0) {
        t1 = pass(1);
        t2 = pass(2);
      } else {
        t2 = pass(2);
        t1 = pass(1);
      }
      one.push_back(t1);
      two.push_back(t2);
      ratio.push_back(t1 / t2);
    }
  }
  const double frames = static_cast<double>(camera_frames);
  state.counters["pair_ratio"] = median(ratio);
  state.counters["pair_ratio_q1"] = quantile(ratio, 0.25);
  state.counters["pair_ratio_q3"] = quantile(ratio, 0.75);
  state.counters["median_ratio"] = median(one) / median(two);
  state.counters["t1_per_s"] = frames / median(one);
  state.counters["t2_per_s"] = frames / median(two);
}

// The centroids file's write on the calling thread with its columns'
// encoding queued (h5::DeferredBulkWrites), encoded on 1 or 2 threads: where
// the second thread starts to pay decides kDeferredParallelMinBytes. The
// data: the sparse file's centroids (12,000, 384 KB of values) tiled
// `copies` times along the frames, so the values are real ones.
// Args: encoding threads (1, 2), copies.
void BM_WriteCentroidsQueued(benchmark::State& state) {
  static const CentroidsData one = [] {
    CentroidOptions options;
    options.input_path = BenchFramesFile(true);
    options.output_path = (Dir() / "write_bench_source.c2d.h5").string();
    options.threads = 1;
    RunCentroid(options);
    return ReadCentroidsFile(options.output_path);
  }();
  const int copies = static_cast<int>(state.range(1));
  CentroidsData data = one;
  for (int k = 1; k < copies; ++k) {
    const int64_t frames = one.num_frames();
    for (int64_t t = 0; t < frames; ++t)
      data.trial.frame_index.push_back(k * frames + one.trial.frame_index[t]);
    const int64_t base = static_cast<int64_t>(data.centroids.size());
    data.centroids.insert(data.centroids.end(), one.centroids.begin(), one.centroids.end());
    for (size_t r = 1; r < one.offsets.size(); ++r) data.offsets.push_back(base + one.offsets[r]);
    data.status.insert(data.status.end(), one.status.begin(), one.status.end());
  }
  const std::string path = (Dir() / "write_bench.c2d.h5").string();
  const int threads = static_cast<int>(state.range(0));
  Provenance provenance;
  provenance.creator = "centroid_bench";
  for (auto _ : state) {
    h5::File file = h5::File::Create(path);
    h5::DeferredBulkWrites deferred(threads, /*min_parallel_bytes=*/0);
    WriteCentroids(file, data, provenance, nullptr);
    deferred.Finish(file.name());
    file.Close();
  }
  state.counters["centroids"] = static_cast<double>(data.centroids.size());
}

// The floor end to end is measured against: the same images' stored chunks
// decoded from memory (DecodeChunk, what FramesReader runs on each chunk it
// reads) and detected, one thread, no file. Args: sparse (0/1), encoding.
void BM_DecodeDetectFromMemory(benchmark::State& state) {
  const bool sparse = state.range(0) != 0;
  const int encoding = static_cast<int>(state.range(1));
  const std::vector<std::vector<uint8_t>> images = StoredImages(sparse);
  std::vector<std::vector<uint8_t>> chunks(images.size());
  std::vector<uint32_t> masks(images.size(), 0);
  std::vector<int> filters;
  h5::Lz4ChunkEncoder lz4(images[0].size());
  for (size_t i = 0; i < images.size(); ++i) {
    if (EncodingOf(encoding) == FrameCompression::kDeflate) {
      filters = {1};
      masks[i] = h5::DeflateChunk(images[i].data(), images[i].size(), DeflateLevelOf(encoding),
                                  &chunks[i]);
    } else if (encoding == 1) {
      filters = {h5::kLz4FilterId};
      const std::span<const uint8_t> chunk =
          lz4.Encode(images[i].data(), images[i].size(), &masks[i]);
      chunks[i].assign(chunk.begin(), chunk.end());
    } else {
      chunks[i] = images[i];
    }
  }
  const Frames& frames = TestFrames();
  BlobDetector detector{DetectorOptions()};
  std::vector<uint8_t> image(static_cast<size_t>(kWidth) * kHeight);
  std::vector<Centroid> out;
  DetectStats stats;
  int64_t i = 0;
  for (auto _ : state) {
    const size_t k = static_cast<size_t>(i % kFrames);
    if (h5::DecodeChunk(filters, masks[k], chunks[k], image) != h5::ChunkDecode::kOk) {
      state.SkipWithError("a chunk did not decode");
      return;
    }
    out.clear();
    ImageView view{image.data(), kWidth, kHeight, 1, 8, 0};
    detector.Detect(view, frames.level, nullptr, &out, &stats);
    benchmark::DoNotOptimize(out.data());
    ++i;
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(i), benchmark::Counter::kIsRate);
}

// What a writer pays per image to encode it (one thread) and the size ratio
// it gets: the other half of choosing a frames layout (formats/SPEC.md).
// Args: sparse (0/1), encoding (kEncodingNames; none is a copy).
void BM_EncodeChunk(benchmark::State& state) {
  const std::vector<std::vector<uint8_t>> images = StoredImages(state.range(0) != 0);
  const int encoding = static_cast<int>(state.range(1));
  h5::Lz4ChunkEncoder lz4(images[0].size());
  std::vector<uint8_t> out;
  int64_t i = 0;
  double stored = 0, raw = 0;
  for (auto _ : state) {
    const std::vector<uint8_t>& image = images[i % kFrames];
    uint32_t mask = 0;
    size_t size = 0;
    if (EncodingOf(encoding) == FrameCompression::kDeflate) {
      mask = h5::DeflateChunk(image.data(), image.size(), DeflateLevelOf(encoding), &out);
      size = out.size();
    } else if (encoding == 1) {
      size = lz4.Encode(image.data(), image.size(), &mask).size();
    } else {
      out.assign(image.begin(), image.end());
      size = out.size();
    }
    benchmark::DoNotOptimize(mask);
    stored += static_cast<double>(size);
    raw += static_cast<double>(image.size());
    ++i;
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(i), benchmark::Counter::kIsRate);
  state.counters["size_ratio"] = raw / std::max(1.0, stored);
}

// The part of reading a frames file that threads take turns at, per CPU
// second: FramesReader looks up each stored chunk's place under HDF5's lock
// (ChunkAt) and reads and decodes it outside; with Arg 3 = 1 also the raw
// chunk read through HDF5 (H5Dread_chunk), which the lock held before. With
// EndToEnd/1 per CPU second it gives the serial fraction s = (end-to-end
// rate) / (this rate) and Amdahl's bound on two threads, 2 / (1 + s), which
// the machine's load does not move. Args: sparse (0/1), encoding
// (kEncodingNames), with the read (0/1).
void BM_LockedChunkWork(benchmark::State& state) {
  const std::string& path = BenchFramesFile(state.range(0) != 0, static_cast<int>(state.range(1)));
  const bool with_read = state.range(2) != 0;
  const FramesReader reader = FramesReader::Open(path);
  const h5::File file = h5::File::Open(path);
  std::vector<h5::Dataset> images;
  for (const FrameCameraInfo& camera : reader.cameras()) {
    images.push_back(file.OpenDataset("/cameras/" + camera.id + "/images"));
  }
  std::vector<uint8_t> chunk;
  uint32_t mask = 0;
  int64_t done = 0;
  for (auto _ : state) {
    for (int64_t t = 0; t < reader.num_frames(); ++t) {
      for (h5::Dataset& camera : images) {
        const h5::Dims offset = {static_cast<hsize_t>(t), 0, 0};
        if (with_read) {
          camera.ReadChunk(offset, &chunk, &mask);
        } else {
          benchmark::DoNotOptimize(camera.ChunkAt(offset));
        }
        ++done;
      }
    }
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(done), benchmark::Counter::kIsRate);
}

// Arg: sparse (0/1).
void BM_ReadFramesFile(benchmark::State& state) {
  const FramesReader reader = FramesReader::Open(BenchFramesFile(state.range(0) != 0));
  std::vector<uint8_t> buffer(static_cast<size_t>(kWidth) * kHeight);
  int64_t images = 0;
  for (auto _ : state) {
    for (int64_t t = 0; t < reader.num_frames(); ++t) {
      for (int c = 0; c < reader.num_cameras(); ++c) {
        reader.ReadImage(t, c, buffer.data());
        ++images;
      }
    }
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(images), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_DetectMcCentroid)->Arg(1)->Arg(0)->MinTime(1.0);
BENCHMARK(BM_DetectOpenCvBaseline)->MinTime(1.0);
BENCHMARK(BM_ReadPass)->MinTime(0.5);
BENCHMARK(BM_ReadFramesFile)->Arg(0)->Arg(1)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_EndToEnd)
    ->Args({1, 0, 0})
    ->Args({2, 0, 0})
    ->Args({1, 1, 0})
    ->Args({2, 1, 0})
    ->UseRealTime()
    ->MinTime(2.0);
// Every encoding, one thread, against decoding + detecting from memory; both
// rates per CPU second of the process (all its threads), so that the load of
// the shared machine does not enter the ratio.
BENCHMARK(BM_EndToEnd)
    ->ArgsProduct({{1}, {0, 1}, {0, 1, 2}})
    ->MeasureProcessCPUTime()
    ->MinTime(1.0);
// Two threads per CPU second of the process: what the second thread costs in
// extra work (its waits cost no CPU); with LockedChunkWork the load-free view
// of the 1 -> 2 thread scaling.
BENCHMARK(BM_EndToEnd)->ArgsProduct({{2}, {0, 1}, {0}})->MeasureProcessCPUTime()->MinTime(1.0);
// 40 pairs of the sparse file (~5 s on the idle machine), 12 of the noisy one (~10 s).
BENCHMARK(BM_ThreadScalingInterleaved)
    ->Args({1, 0, 40})
    ->Args({0, 0, 12})
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);
BENCHMARK(BM_LockedChunkWork)
    ->ArgsProduct({{0, 1}, {0, 1, 2}, {0, 1}})
    ->MeasureProcessCPUTime()
    ->MinTime(0.5);
BENCHMARK(BM_WriteCentroidsQueued)
    ->ArgsProduct({{1, 2}, {1, 2, 4, 8}})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond)
    ->MinTime(0.5);
BENCHMARK(BM_EncodeChunk)->ArgsProduct({{0, 1}, {0, 1, 2, 3, 4}})->MinTime(0.5);
BENCHMARK(BM_DecodeDetectFromMemory)
    ->ArgsProduct({{0, 1}, {0, 1, 2, 3, 4}})
    ->MeasureProcessCPUTime()
    ->MinTime(1.0);

// Keeps every run's frames/s to print the comparison at the end.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      auto it = run.counters.find("frames_per_s");
      if (it != run.counters.end()) rates_[run.benchmark_name()] = it->second.value;
    }
    ConsoleReporter::ReportRuns(runs);
  }
  double Rate(const std::string& name) const {
    auto it = rates_.find(name);
    return it == rates_.end() ? 0 : it->second;
  }

 private:
  std::map<std::string, double> rates_;
};

}  // namespace
}  // namespace mc

int main(int argc, char** argv) {
  // As mc-centroid's main does: without it every pass page-faults its image
  // buffers in again, which the tool does not.
  mc::KeepFreedMemoryForReuse();
  mc::SetLogLevel(mc::LogLevel::kWarning);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  mc::SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const double ours = reporter.Rate("BM_DetectMcCentroid/1/min_time:1.000");
  const double theirs = reporter.Rate("BM_DetectOpenCvBaseline/min_time:1.000");
  const double pass = reporter.Rate("BM_ReadPass/min_time:0.500");
  std::printf("\nOne core, 1024x1024 8-bit frames with %d markers, threshold %d DN:\n",
              mc::kMarkers, mc::TestFrames().level.threshold);
  const double plain = reporter.Rate("BM_DetectMcCentroid/0/min_time:1.000");
  if (ours > 0) std::printf("  mc-centroid detector     %10.0f frames/s\n", ours);
  if (plain > 0) std::printf("  without second looks    %10.0f frames/s\n", plain);
  if (theirs > 0) std::printf("  OpenCV baseline          %10.0f frames/s\n", theirs);
  if (ours > 0 && theirs > 0) std::printf("  ratio                    %10.1f x\n", ours / theirs);
  if (pass > 0) std::printf("  one read pass            %10.0f frames/s\n", pass);
  for (const char* kind : {"noisy", "sparse"}) {
    const std::string s = std::string(kind) == "sparse" ? "1" : "0";
    const double read = reporter.Rate("BM_ReadFramesFile/" + s + "/min_time:1.000/real_time");
    const double e2e1 = reporter.Rate("BM_EndToEnd/1/" + s + "/0/min_time:2.000/real_time");
    const double e2e2 = reporter.Rate("BM_EndToEnd/2/" + s + "/0/min_time:2.000/real_time");
    if (read > 0) std::printf("  %-6s file: read alone     %10.0f camera-frames/s\n", kind, read);
    if (e2e1 > 0) std::printf("  %-6s file: --threads 1    %10.0f camera-frames/s\n", kind, e2e1);
    if (e2e2 > 0) std::printf("  %-6s file: --threads 2    %10.0f camera-frames/s\n", kind, e2e2);
  }
  std::printf(
      "One thread, per CPU second: end to end from a file against decode (from memory) + "
      "detect:\n");
  for (int sparse = 0; sparse <= 1; ++sparse) {
    for (int encoding = 0; encoding < 3; ++encoding) {
      const std::string args = std::to_string(sparse) + "/" + std::to_string(encoding);
      const double file = reporter.Rate("BM_EndToEnd/1/" + args + "/min_time:1.000/process_time");
      const double memory =
          reporter.Rate("BM_DecodeDetectFromMemory/" + args + "/min_time:1.000/process_time");
      if (file > 0 && memory > 0) {
        std::printf("  %-6s %-7s  file %8.0f, memory %8.0f camera-frames/s: %.2fx slower\n",
                    sparse ? "sparse" : "noisy", mc::kEncodingNames[encoding], file, memory,
                    memory / file);
      }
    }
  }
  return 0;
}
