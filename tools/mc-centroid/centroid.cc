#include "tools/mc-centroid/centroid.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>
#include <thread>

#include "core/util/error.h"
#include "core/util/log.h"
#include "core/util/options_check.h"
#include "core/util/parallel.h"
#include "core/util/progress.h"
#include "formats/stage/centroids_file.h"
#include "formats/stage/frames_file.h"
#include "formats/stage/stage_provenance.h"
#include "tools/mc-centroid/mask.h"
#include "tools/mc-centroid/threshold.h"

namespace mc {
namespace {

constexpr int kMaxDamagedLogged = 5;
// The background's sample images searched by SetThresholds (so that they
// are not decoded twice), all cameras together: 8 per camera of 1 MP 8-bit
// cameras for 32 cameras; beyond it a sample is decoded again by the search.
constexpr size_t kMaxKeptSampleBytes = size_t{256} << 20;

// Searches one camera's background sample (camera, frame, its image, the
// worker), called by SetThresholds once the camera's threshold is set.
using SampleSearch = std::function<void(int, int64_t, const ImageBuffer&, int)>;

ImageView ViewOf(const FrameCameraInfo& camera, const void* pixels) {
  ImageView view;
  view.pixels = pixels;
  view.width = camera.width;
  view.height = camera.height;
  view.bytes_per_pixel = camera.bytes_per_pixel();
  view.bit_depth = camera.bit_depth;
  return view;
}

double ContrastScale(int bit_depth) { return std::ldexp(1.0, bit_depth - 8); }

// The frames to estimate a camera's background from: up to `count` frames
// spread evenly over the trial whose image is there.
std::vector<int64_t> SampleFrames(const FrameSource& source, int camera, int count) {
  const int64_t frames = source.num_frames();
  std::vector<int64_t> picked;
  for (int k = 0; k < count; ++k) {
    int64_t t = (2 * k + 1) * frames / (2 * count);
    // The first usable frame from there on, not yet picked.
    while (t < frames && (source.status(t, camera) != FrameStatus::kOk ||
                          std::find(picked.begin(), picked.end(), t) != picked.end())) {
      ++t;
    }
    if (t < frames) picked.push_back(t);
  }
  return picked;
}

struct CameraSetup {
  ThresholdLevel level;
  bool auto_threshold = false;
  PixelMask mask;
};

// Background statistics and threshold of every camera. With `search_sample`,
// each camera's sample images (up to kMaxKeptSampleBytes in all) are held
// until its threshold is set and then searched, by the worker that decoded
// them: one camera's samples (8 MB on 1 MP cameras) are still in cache then,
// where the 80 MB kept for the search before went to memory and back
// (tools/mc-centroid/README.md, thirteenth round).
void SetThresholds(const CentroidOptions& options, const FrameSource& source,
                   std::vector<CameraSetup>* setup, const SampleSearch* search_sample) {
  const auto& cameras = source.cameras();
  const int C = static_cast<int>(cameras.size());
  std::map<std::string, int> fixed(options.camera_thresholds.begin(),
                                   options.camera_thresholds.end());
  for (const auto& [id, value] : fixed) {
    bool known = false;
    for (const FrameCameraInfo& camera : cameras) known |= camera.id == id;
    if (!known) {
      std::string list;
      for (const FrameCameraInfo& camera : cameras) list += (list.empty() ? "" : ", ") + camera.id;
      throw UsageError("--threshold " + id + "=" + std::to_string(value) +
                       ": the input has no camera '" + id + "' (cameras: " + list + ")");
    }
  }
  const int threads = source.parallel_reads() ? options.threads : 1;
  // Per worker, the buffers of the samples held (reused camera to camera).
  // Images are read whole into them, so they start uninitialised
  // (ImageBuffer::Uninitialized: zeroing them was 13 % of a sparse pass).
  std::vector<std::vector<ImageBuffer>> held_buffers(threads);
  ParallelFor(0, C, threads, [&](int64_t c, int worker) {
    const FrameCameraInfo& camera = cameras[c];
    BackgroundEstimator estimator(camera.bit_depth);
    // For the samples not held (sparse images decode onto zeros), made at
    // the first of them.
    ImageBuffer buffer;
    std::vector<ImageBuffer>& held = held_buffers[worker];
    std::vector<int64_t> held_frames;  // of held[0 .. size)
    size_t kept_bytes = 0;
    for (int64_t t : SampleFrames(source, static_cast<int>(c), options.background_frames)) {
      const bool keep = search_sample != nullptr && (kept_bytes += camera.image_bytes()) <=
                                                        kMaxKeptSampleBytes / cameras.size();
      ImageBuffer* image = &buffer;
      if (keep) {
        if (held.size() <= held_frames.size()) held.emplace_back();
        image = &held[held_frames.size()];
      }
      if (image->size() < camera.image_bytes())
        *image = ImageBuffer::Uninitialized(camera.image_bytes());
      if (source.ReadImage(t, static_cast<int>(c), image, nullptr) == ImageReadStatus::kOk) {
        estimator.Add(ViewOf(camera, image->data()));
        if (keep) held_frames.push_back(t);
      }  // else the search reads it again, and reports it
    }
    CameraSetup& s = (*setup)[c];
    estimator.Estimate(&s.level.background, &s.level.noise_sd);
    const int max_value = (1 << camera.bit_depth) - 1;
    if (auto it = fixed.find(camera.id); it != fixed.end()) {
      s.level.threshold = it->second;
    } else if (!options.auto_threshold) {
      s.level.threshold = options.threshold;
    } else {
      s.auto_threshold = true;
      s.level.threshold =
          AutoThreshold(s.level.background, s.level.noise_sd, options.threshold_sigmas,
                        options.min_contrast_dn * ContrastScale(camera.bit_depth), max_value);
    }
    if (s.level.threshold >= max_value) return;  // an error below
    for (size_t k = 0; k < held_frames.size(); ++k)
      (*search_sample)(static_cast<int>(c), held_frames[k], held[k], worker);
  });
  for (int c = 0; c < C; ++c) {
    const int max_value = (1 << cameras[c].bit_depth) - 1;
    if ((*setup)[c].level.threshold >= max_value) {
      throw UsageError("threshold " + std::to_string((*setup)[c].level.threshold) + " of camera " +
                       cameras[c].id + " is at or above its maximum pixel value " +
                       std::to_string(max_value) + ": nothing could be found");
    }
  }
}

void LoadMaskFile(const CentroidOptions& options, const FrameSource& source,
                  std::vector<CameraSetup>* setup) {
  const MaskFile file = ReadMaskFile(options.mask_path);
  const auto& cameras = source.cameras();
  for (const CameraMaskSpec& spec : file.cameras) {
    int c = -1;
    for (size_t k = 0; k < cameras.size(); ++k) {
      if (cameras[k].id == spec.id) c = static_cast<int>(k);
    }
    if (c < 0) {
      std::string list;
      for (const FrameCameraInfo& camera : cameras) list += (list.empty() ? "" : ", ") + camera.id;
      throw InputError(options.mask_path, "line " + std::to_string(spec.line),
                       "camera '" + spec.id + "' is not in the input (cameras: " + list + ")",
                       "use the input's camera ids");
    }
    (*setup)[c].mask.Add(BuildMask(file, spec, cameras[c].width, cameras[c].height));
  }
}

void LearnMasks(const CentroidOptions& options, const FrameSource& source,
                std::vector<CameraSetup>* setup) {
  const auto& cameras = source.cameras();
  const int C = static_cast<int>(cameras.size());
  for (const std::string& path : options.learn_mask_paths) {
    const FramesReader empty = FramesReader::Open(path);
    if (empty.num_frames() == 0) {
      throw InputError(path, "", "the empty-volume recording holds no frames",
                       "record a few seconds of the empty volume");
    }
    std::vector<int> index(C);
    for (int c = 0; c < C; ++c) {
      index[c] = empty.CameraIndex(cameras[c].id);
      if (index[c] < 0) {
        throw InputError(path, "/camera_ids", "has no camera '" + cameras[c].id + "'",
                         "record the empty volume with the trial's cameras");
      }
      const FrameCameraInfo& e = empty.cameras()[index[c]];
      if (e.width != cameras[c].width || e.height != cameras[c].height ||
          e.bit_depth != cameras[c].bit_depth) {
        throw InputError(path, "/cameras/" + e.id,
                         "images are " + std::to_string(e.width) + " x " +
                             std::to_string(e.height) + " at " + std::to_string(e.bit_depth) +
                             " bits, but the trial's are " + std::to_string(cameras[c].width) +
                             " x " + std::to_string(cameras[c].height) + " at " +
                             std::to_string(cameras[c].bit_depth) + " bits",
                         "record the empty volume with the same camera settings");
      }
    }
    // One thread: HDF5 reads one image at a time anyway (see FrameSource).
    ParallelFor(0, C, 1, [&](int64_t c, int) {
      const FrameCameraInfo& camera = cameras[c];
      MaskLearner learner(camera.width, camera.height);
      BlobDetector detector(options.detector);
      std::vector<uint8_t> buffer(camera.image_bytes());
      for (int64_t t = 0; t < empty.num_frames(); ++t) {
        if (empty.status(t, index[c]) != FrameStatus::kOk ||
            empty.ReadImage(t, index[c], buffer.data()) != ImageReadStatus::kOk) {
          continue;
        }
        detector.FindRuns(ViewOf(camera, buffer.data()), (*setup)[c].level.threshold, nullptr);
        for (const ForegroundRun& run : detector.runs())
          learner.AddForeground(run.y, run.x0, run.x1);
        learner.EndImage();
      }
      const int min_frames =
          static_cast<int>(std::ceil(options.learn_mask_fraction * std::max(1, learner.images())));
      (*setup)[c].mask.Add(learner.Learn(min_frames, options.mask_margin_px));
    });
    MC_LOG(kDebug) << "learned masks from " << path;
  }
}

}  // namespace

void CentroidOptions::Validate() const {
  if (input_path.empty() == images.cameras.empty()) {
    throw OptionsError(input_path.empty()
                           ? "no input: give a frames file, or image sequences with --images"
                           : "give either a frames file or --images, not both");
  }
  if (output_path.empty()) throw OptionsError("no output: give -o OUTPUT.c2d.h5");
  if (!images.cameras.empty()) {
    if (!(images.frame_rate_hz > 0)) throw OptionsError("--images needs --rate-hz HZ (> 0)");
    if (images.bit_depth != 0 && (images.bit_depth < 9 || images.bit_depth > 16))
      throw OptionsError("--bit-depth (of 16-bit image files) must be 9 to 16");
    for (size_t i = 0; i < images.cameras.size(); ++i) {
      if (images.cameras[i].camera_id.empty() || images.cameras[i].pattern.empty()) {
        throw OptionsError("--images needs ID=PATH (e.g. cam01=images/cam01)");
      }
      for (size_t j = 0; j < i; ++j) {
        if (images.cameras[j].camera_id == images.cameras[i].camera_id) {
          throw OptionsError("--images names camera '" + images.cameras[i].camera_id + "' twice");
        }
      }
    }
  } else if (images.frame_rate_hz != 0 || images.bit_depth != 0 ||
             !images.calibration_path.empty()) {
    throw OptionsError(
        "--rate-hz, --bit-depth and --calibration are for --images input only "
        "(a frames file carries them)");
  }
  if (!auto_threshold && threshold < 0 && camera_thresholds.empty()) {
    throw OptionsError("--threshold must be >= 0 DN");
  }
  if (threshold > 65535) throw OptionsError("--threshold must be at most 65535 DN");
  for (const auto& [id, value] : camera_thresholds) {
    if (value < 0 || value > 65535 || id.empty()) {
      throw OptionsError("--threshold ID=N needs a camera id and 0 <= N <= 65535");
    }
  }
  if (!(threshold_sigmas > 0)) throw OptionsError("--threshold-sigmas must be > 0");
  if (!(min_contrast_dn >= 0)) throw OptionsError("--min-contrast must be >= 0 DN");
  if (background_frames < 1) throw OptionsError("--background-frames must be >= 1");
  detector.Validate();
  if (!(learn_mask_fraction >= 0 && learn_mask_fraction <= 1))
    throw OptionsError("--learn-mask-fraction must be in [0, 1]");
  if (mask_margin_px < 0) throw OptionsError("--mask-margin-px must be >= 0 px");
  if (threads < 1) throw OptionsError("--threads must be >= 1");
}

std::string CentroidSummary::Report() const {
  std::ostringstream out;
  out << "mc-centroid: " << frames << " frames, " << cameras << " cameras, " << detect.centroids
      << " centroids in " << std::fixed << std::setprecision(2) << seconds << " s";
  if (seconds > 0) {
    out << " (" << std::setprecision(0) << processed / seconds << " camera-frames/s)";
  }
  out << "\n  camera-frames searched: " << processed << " of " << camera_frames
      << "; skipped: " << missing << " missing, " << incomplete << " incomplete, " << damaged
      << " damaged";
  out << "\n  blobs: " << detect.components << " components; dropped " << detect.too_small
      << " small, " << detect.too_large << " large, " << detect.not_round << " not round; "
      << detect.split_blobs << " merged split into " << detect.split_parts << ", " << detect.fitted
      << " circle-fitted";
  for (const CameraCentroidSummary& c : per_camera) {
    out << "\n  " << c.id << ": threshold " << c.threshold << (c.auto_threshold ? " (auto)" : "")
        << ", background " << std::setprecision(1) << c.background << " +- " << c.noise_sd
        << " DN, " << c.centroids << " centroids";
    if (c.masked_pixels > 0) out << ", " << c.masked_pixels << " px masked";
  }
  return out.str();
}

CentroidSummary RunCentroid(const CentroidOptions& options) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<FrameSource> source = options.input_path.empty()
                                            ? OpenImageSequences(options.images)
                                            : OpenFramesSource(options.input_path);
  const std::vector<FrameCameraInfo>& cameras = source->cameras();
  const int C = static_cast<int>(cameras.size());
  const int64_t T = source->num_frames();

  // The output is written in one go after the search. Its header is known
  // now, but writing it earlier gains nothing: beside the workers it was
  // 3-4 % slower on two cores (a third thread holding HDF5's lock, which the
  // workers' chunk lookups wait for), and beside this open it would only
  // take turns with it, since every HDF5 call holds the library's one lock
  // (tools/mc-centroid/README.md, tenth and eleventh rounds).
  CentroidsData data;
  data.trial = source->trial();
  for (const FrameCameraInfo& camera : cameras) {
    data.camera_ids.push_back(camera.id);
    data.image_sizes.push_back({camera.width, camera.height});
  }
  std::vector<std::string> inputs = source->inputs();
  inputs.push_back(options.mask_path);
  inputs.insert(inputs.end(), options.learn_mask_paths.begin(), options.learn_mask_paths.end());
  // The source has read its own provenance (image sources have none).
  Provenance provenance = StageProvenance("mc-centroid", options.command_line, inputs, {});
  if (const std::optional<Provenance> input = source->provenance()) {
    CarryHistory(*input, &provenance);
  }

  std::vector<CameraSetup> setup(C);
  for (int c = 0; c < C; ++c) setup[c].mask = PixelMask(cameras[c].width, cameras[c].height);
  // Sources that decode in parallel (image files, most frames files): each
  // worker reads and searches whole camera-frames with its own buffer and
  // detector. Other frames files (HDF5 reads one image at a time): a
  // pipeline of two slots, the calling thread reading one batch while the
  // other workers search the one before.
  const bool serial_reads = !source->parallel_reads();
  const int workers = std::max(1, options.threads);
  const bool pipelined = serial_reads && workers > 1;
  const int searchers = pipelined ? workers - 1 : workers;
  std::vector<BlobDetector> detectors(searchers, BlobDetector(options.detector));
  std::vector<DetectStats> stats(searchers);
  std::vector<std::vector<ImageSpan>> nonzero(searchers);  // per searcher
  auto detect = [&](int c, const ImageBuffer& image, int worker, std::vector<Centroid>* out) {
    const ImageView view = ViewOf(cameras[c], image.data());
    image.NonZeroSpans(view.width, view.height, view.bytes_per_pixel, &nonzero[worker]);
    detectors[worker].Detect(view, setup[c].level, setup[c].mask.empty() ? nullptr : &setup[c].mask,
                             out, &stats[worker], &nonzero[worker]);
  };
  // Parallel reads search the background's samples as soon as their
  // camera's threshold is set, instead of decoding them again: on the
  // bench's noisy 30-frame file they were 80 of 380 image decodes
  // (tools/mc-centroid/README.md). Not with learned masks (those need every
  // threshold first), nor for one-thread sources (they read in batches).
  struct SearchedSample {
    int64_t frame = -1;
    std::vector<Centroid> found;
  };
  std::vector<std::vector<SearchedSample>> searched(C);  // each camera's, by its worker
  const SampleSearch search_sample = [&](int c, int64_t t, const ImageBuffer& image, int worker) {
    SearchedSample& sample = searched[c].emplace_back();
    sample.frame = t;
    detect(c, image, worker, &sample.found);
  };
  const bool search_samples = !serial_reads && options.learn_mask_paths.empty();
  // The mask file first: the samples are searched with it.
  if (!options.mask_path.empty()) LoadMaskFile(options, *source, &setup);
  SetThresholds(options, *source, &setup, search_samples ? &search_sample : nullptr);
  LearnMasks(options, *source, &setup);
  if (!options.write_mask_path.empty()) {
    std::vector<std::string> ids;
    std::vector<PixelMask> masks;
    for (int c = 0; c < C; ++c) {
      ids.push_back(cameras[c].id);
      masks.push_back(setup[c].mask);
    }
    WriteMaskFile(options.write_mask_path, ids, masks);
  }

  CentroidSummary summary;
  summary.frames = T;
  summary.cameras = C;
  summary.camera_frames = T * C;

  data.offsets.reserve(static_cast<size_t>(T * C + 1));
  data.offsets.push_back(0);
  data.status.resize(static_cast<size_t>(T * C));

  // Work in batches of frames, each in a slot of buffers and results.
  MC_LOG(kDebug) << "mc-centroid: " << workers << " threads, "
                 << (serial_reads ? "images read by one thread (HDF5 decodes them)"
                                  : "images read and decoded by every thread");
  size_t max_bytes = 0;
  for (const FrameCameraInfo& camera : cameras)
    max_bytes = std::max(max_bytes, camera.image_bytes());
  // Serial reads hold a batch of images in memory: small batches. Parallel
  // reads hold one image per worker, and the workers start and meet once per
  // batch (a thread start and the slowest item each time): large batches, or
  // sparse images (~0.15 ms each) lost ~10 % of the second thread to it;
  // at 64 items per worker the bench's 30-frame sparse file still took three
  // batches (each a thread start and a wait for the last image, ~0.15 ms).
  const int64_t batch_items = (serial_reads ? 4 : 256) * workers;
  const int64_t batch = std::max<int64_t>(1, (batch_items + C - 1) / C);
  struct Slot {
    int64_t first = 0, count = 0;
    std::vector<ImageBuffer> buffers;
    std::vector<std::vector<Centroid>> found;
    std::vector<uint8_t> status, ready;
  };
  Slot slots[2];
  for (Slot& slot : slots) {
    // Parallel reads: each worker's buffer is made (zeroed) on its own thread
    // at its first image, not one after another here.
    slot.buffers.resize(serial_reads ? batch * C : workers);
    if (serial_reads) {
      for (ImageBuffer& buffer : slot.buffers) buffer = ImageBuffer(max_bytes);
    }
    slot.found.resize(batch * C);
    slot.status.resize(batch * C);
    slot.ready.resize(batch * C);
    if (!pipelined) break;  // one slot is enough
  }
  std::atomic<int64_t> missing{0}, incomplete{0}, damaged{0}, processed{0};
  std::vector<int64_t> per_camera(C, 0);

  // Reads camera-frame `item` of the slot's batch into `buffer`, or, with
  // `found`, takes its centroids into *found when SetThresholds searched it
  // (then *already = true); false when there is no usable image (counted,
  // status set).
  auto read = [&](Slot& slot, int64_t item, ImageBuffer* buffer, std::vector<Centroid>* found,
                  bool* already) {
    const int64_t t = slot.first + item / C;
    const int c = static_cast<int>(item % C);
    const FrameStatus status = source->status(t, c);
    slot.status[item] = static_cast<uint8_t>(status);
    if (status == FrameStatus::kMissing) {
      ++missing;
      return false;
    }
    if (status == FrameStatus::kIncomplete) {
      ++incomplete;
      return false;
    }
    if (found != nullptr) {
      for (SearchedSample& sample : searched[c]) {
        if (sample.frame == t) {  // each camera-frame is taken once, by one worker
          found->swap(sample.found);
          *already = true;
          ++processed;
          return true;
        }
      }
    }
    std::string problem;
    if (source->ReadImage(t, c, buffer, &problem) != ImageReadStatus::kOk) {
      // A damaged image is skipped and counted; the camera-frame is
      // recorded as incomplete (no centroids).
      slot.status[item] = static_cast<uint8_t>(FrameStatus::kIncomplete);
      if (damaged.fetch_add(1) < kMaxDamagedLogged) {
        MC_LOG(kWarning) << "skipped: " << problem;
      }
      return false;
    }
    ++processed;
    return true;
  };
  auto read_all = [&](Slot& slot, int64_t first) {
    slot.first = first;
    slot.count = std::min(batch, T - first);
    for (int64_t item = 0; item < slot.count * C; ++item) {
      slot.ready[item] = read(slot, item, &slot.buffers[item], nullptr, nullptr);
    }
  };
  auto search = [&](Slot& slot) {
    ParallelFor(0, slot.count * C, searchers, [&](int64_t item, int worker) {
      const int c = static_cast<int>(item % C);
      std::vector<Centroid>& out = slot.found[item];
      out.clear();
      ImageBuffer* buffer = &slot.buffers[serial_reads ? item : worker];
      if (buffer->size() < max_bytes) *buffer = ImageBuffer::Uninitialized(max_bytes);
      bool already = false;
      if (serial_reads ? !slot.ready[item] : !read(slot, item, buffer, &out, &already)) return;
      if (!already) detect(c, *buffer, worker, &out);
    });
  };

  Progress progress("centroids", T);
  int current = 0;
  if (serial_reads) read_all(slots[0], 0);
  for (int64_t first = 0; first < T; first += batch) {
    Slot& slot = slots[current];
    if (!serial_reads) {
      slot.first = first;
      slot.count = std::min(batch, T - first);
      search(slot);
    } else if (!pipelined) {
      if (first > 0) read_all(slot, first);
      search(slot);
    } else {
      // Search this batch on the other threads while this one reads the next.
      std::exception_ptr error;
      std::thread searcher([&] {
        try {
          search(slot);
        } catch (...) {
          error = std::current_exception();
        }
      });
      try {
        if (first + batch < T) read_all(slots[1 - current], first + batch);
      } catch (...) {
        searcher.join();
        throw;
      }
      searcher.join();
      if (error) std::rethrow_exception(error);
      current = 1 - current;
    }
    for (int64_t item = 0; item < slot.count * C; ++item) {
      const std::vector<Centroid>& out = slot.found[item];
      data.centroids.insert(data.centroids.end(), out.begin(), out.end());
      data.offsets.push_back(static_cast<int64_t>(data.centroids.size()));
      data.status[static_cast<size_t>(first * C + item)] = slot.status[item];
      per_camera[item % C] += static_cast<int64_t>(out.size());
    }
    progress.Advance(slot.count);
  }
  progress.Finish();
  if (damaged > kMaxDamagedLogged) {
    MC_LOG(kWarning) << "skipped " << damaged.load() << " damaged camera-frames in all";
  }

  // The output's deflate on every thread: on one it was the largest part of
  // the work outside the workers (~4 % of a run, tools/mc-centroid/README.md).
  WriteCentroidsFile(options.output_path, data, provenance, nullptr, options.threads);

  for (const DetectStats& s : stats) summary.detect.Add(s);
  summary.processed = processed;
  summary.missing = missing;
  summary.incomplete = incomplete;
  summary.damaged = damaged;
  for (int c = 0; c < C; ++c) {
    CameraCentroidSummary camera;
    camera.id = cameras[c].id;
    camera.threshold = setup[c].level.threshold;
    camera.background = setup[c].level.background;
    camera.noise_sd = setup[c].level.noise_sd;
    camera.auto_threshold = setup[c].auto_threshold;
    camera.masked_pixels = setup[c].mask.masked_pixels();
    camera.centroids = per_camera[c];
    summary.per_camera.push_back(camera);
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace mc
