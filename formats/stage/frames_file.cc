#include "formats/stage/frames_file.h"
#include "core/util/options_check.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <optional>

#include "core/util/atomic_file.h"
#include "core/util/error.h"
#include "core/util/parallel.h"
#include "formats/hdf5/chunk_compression.h"
#include "formats/hdf5/hdf5_file.h"
#include "formats/hdf5/lz4_chunk.h"
#include "formats/hdf5/plugins.h"
#include "formats/stage/stage_internal.h"

namespace mc {
namespace {

// pread until `size` bytes are in; false on an error or the file's end.
bool ReadFully(int fd, uint8_t* out, size_t size, off_t offset) {
  while (size > 0) {
    const ssize_t got = ::pread(fd, out, size, offset);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return false;
    out += got;
    size -= static_cast<size_t>(got);
    offset += got;
  }
  return true;
}

using namespace stage_internal;  // NOLINT: the helpers of this file family

// Direct chunk writes bypass HDF5's type conversion: the uint16 images go to
// the file in memory order, which the dataset's type (native) must match, and
// SPEC.md promises little-endian files.
static_assert(std::endian::native == std::endian::little, "frames files are little-endian");

// Per-frame values (status, timestamps, frame_index) are buffered and
// appended in blocks of this many frames (and at every Flush).
constexpr size_t kPendingFrames = 1024;
constexpr hsize_t kSmallChunk = 4096;
// The HDF5 LZ4 filter's registered id (hdf5-filter-plugin's libh5lz4.so).

std::string CameraGroup(const std::string& id) { return "/cameras/" + id; }

h5::DatasetOptions Extendible(hsize_t chunk_rows) {
  h5::DatasetOptions options;
  options.extendible = true;
  options.chunk = {chunk_rows};
  return options;
}

h5::NumberType PixelType(int bytes_per_pixel) {
  return {h5::NumberKind::kUnsigned, static_cast<size_t>(bytes_per_pixel)};
}

MaybeProblem FindCameraProblem(const std::vector<FrameCameraInfo>& cameras) {
  std::vector<std::string> ids;
  for (const FrameCameraInfo& camera : cameras) {
    ids.push_back(camera.id);
    if (camera.width <= 0 || camera.height <= 0) {
      return Problem{CameraGroup(camera.id) + "/images",
                     "image size " + std::to_string(camera.width) + "×" +
                         std::to_string(camera.height) + " is not positive"};
    }
    if (camera.bit_depth < 1 || camera.bit_depth > 16) {
      return Problem{"attribute 'bit_depth' of " + CameraGroup(camera.id),
                     "is " + std::to_string(camera.bit_depth) + ", not 1 to 16"};
    }
  }
  return CheckNames("/camera_ids", ids, /*as_group_names=*/true);
}

// An images dataset whose chunks the LZ4 filter decodes. The filter is
// optional for HDF5 (H5Z_FLAG_OPTIONAL): the writer never runs it (direct
// chunk writes), so recording needs no plugin; reading does.
h5::Dataset CreateLz4Images(h5::File& file, const std::string& path, int bytes_per_pixel,
                            hsize_t height, hsize_t width) {
  const hsize_t dims[3] = {0, height, width};
  const hsize_t max_dims[3] = {H5S_UNLIMITED, height, width};
  const hsize_t chunk[3] = {1, height, width};
  const hid_t space = H5Screate_simple(3, dims, max_dims);
  const hid_t create = H5Pcreate(H5P_DATASET_CREATE);
  hid_t dataset = -1;
  if (space >= 0 && create >= 0 && H5Pset_chunk(create, 3, chunk) >= 0 &&
      H5Pset_filter(create, h5::kLz4FilterId, H5Z_FLAG_OPTIONAL, 0, nullptr) >= 0) {
    dataset = H5Dcreate2(file.id(), path.c_str(),
                         bytes_per_pixel == 1 ? H5T_NATIVE_UINT8 : H5T_NATIVE_UINT16, space,
                         H5P_DEFAULT, create, H5P_DEFAULT);
  }
  if (create >= 0) H5Pclose(create);
  if (space >= 0) H5Sclose(space);
  if (dataset < 0) {
    throw InputError(file.name(), path, "cannot create the LZ4-compressed images dataset",
                     "check the disk, or record with another compression");
  }
  H5Dclose(dataset);
  return file.OpenDataset(path);
}

}  // namespace

void FramesWriterOptions::Validate() const {
  constexpr const char* kName = "FramesWriterOptions";
  if (compression == FrameCompression::kDeflate && (deflate_level < 1 || deflate_level > 9)) {
    ThrowOptionsError(
        kName, "deflate_level",
        "is " + std::to_string(deflate_level) + "; it must be 1 to 9 (--deflate-level)");
  }
  if (sparse_threshold < 0 || sparse_threshold > 65535) {
    ThrowOptionsError(
        kName, "sparse_threshold",
        "is " + std::to_string(sparse_threshold) + "; it must be 0 to 65535 (--sparse)");
  }
  if (num_threads < 1) {
    ThrowOptionsError(kName, "num_threads",
                      "is " + std::to_string(num_threads) + "; it must be >= 1");
  }
}

// ---------------------------------------------------------------------------
// Writer

struct FramesWriter::Impl {
  struct Camera {
    h5::Dataset images, status, device_timestamp, host_timestamp;
    std::vector<uint8_t> chunk;  // the compressed image of the current frame
    uint32_t filter_mask = 0;
    std::vector<uint8_t> pending_status;
    std::vector<int64_t> pending_device, pending_host;
  };

  std::string path;
  // Declared before the file and the datasets: destroyed after them, so the
  // file is closed before an uncommitted temporary is removed.
  std::unique_ptr<AtomicOutputFile> output;
  h5::File file;
  std::vector<FrameCameraInfo> cameras;
  FramesWriterOptions options;
  std::vector<Camera> states;
  h5::Dataset frame_index;
  std::vector<int64_t> pending_frame_index;
  int64_t frames = 0;
  std::optional<int64_t> last_frame_index;
  bool done = false;

  void WritePending() {
    frame_index.Append<int64_t>(pending_frame_index);
    pending_frame_index.clear();
    for (Camera& camera : states) {
      camera.status.Append<uint8_t>(camera.pending_status);
      camera.device_timestamp.Append<int64_t>(camera.pending_device);
      camera.host_timestamp.Append<int64_t>(camera.pending_host);
      camera.pending_status.clear();
      camera.pending_device.clear();
      camera.pending_host.clear();
    }
  }

  void MarkWritten() { file.WriteNumberAttribute<int64_t>("/", "frames_written", frames); }
};

FramesWriter::FramesWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FramesWriter::FramesWriter(FramesWriter&&) noexcept = default;
FramesWriter& FramesWriter::operator=(FramesWriter&&) noexcept = default;
FramesWriter::~FramesWriter() = default;

FramesWriter FramesWriter::Create(const std::string& path, std::vector<FrameCameraInfo> cameras,
                                  const TrialInfo& trial, const Provenance& provenance,
                                  const FramesWriterOptions& options) {
  options.Validate();
  MC_CHECK(trial.frame_index.empty()) << "FramesWriter appends frame_index frame by frame";
  CheckForWrite(FindCameraProblem(cameras), "FramesWriter");
  CheckForWrite(CheckTrial(trial), "FramesWriter");

  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->output = std::make_unique<AtomicOutputFile>(path);
  impl->file = h5::File::Create(impl->output->temp_path(), path);
  impl->cameras = std::move(cameras);
  impl->options = options;
  h5::File& file = impl->file;
  WriteHeader(file, FileKind::kFrames, provenance, trial, /*write_frame_index=*/false);
  file.WriteNumberAttribute<uint8_t>("/", "complete", 0);
  impl->MarkWritten();
  impl->frame_index = file.CreateDataset<int64_t>("/frame_index", {0}, Extendible(kSmallChunk));
  std::vector<std::string> ids;
  for (const FrameCameraInfo& camera : impl->cameras) ids.push_back(camera.id);
  file.WriteStringList("/camera_ids", ids);
  for (const FrameCameraInfo& camera : impl->cameras) {
    std::string group = CameraGroup(camera.id);
    file.CreateGroup(group);
    file.WriteNumberAttribute<int32_t>(group, "bit_depth", camera.bit_depth);
    h5::DatasetOptions image_options;
    image_options.extendible = true;
    image_options.chunk = {1, static_cast<hsize_t>(camera.height),
                           static_cast<hsize_t>(camera.width)};
    image_options.shuffle = false;  // direct chunks hold plain zlib streams
    image_options.deflate_level =
        options.compression == FrameCompression::kDeflate ? options.deflate_level : 0;
    if (options.sparse_threshold > 0) {
      file.WriteNumberAttribute<int32_t>(group, "sparse_threshold", options.sparse_threshold);
    }
    Impl::Camera state;
    if (options.compression == FrameCompression::kLz4) {
      state.images =
          CreateLz4Images(file, group + "/images", camera.bytes_per_pixel(),
                          static_cast<hsize_t>(camera.height), static_cast<hsize_t>(camera.width));
    } else {
      state.images = file.CreateDataset(
          group + "/images", PixelType(camera.bytes_per_pixel()),
          {0, static_cast<hsize_t>(camera.height), static_cast<hsize_t>(camera.width)},
          image_options);
    }
    state.status = file.CreateDataset<uint8_t>(group + "/status", {0}, Extendible(kSmallChunk));
    state.device_timestamp =
        file.CreateDataset<int64_t>(group + "/device_timestamp_ns", {0}, Extendible(kSmallChunk));
    state.host_timestamp =
        file.CreateDataset<int64_t>(group + "/host_timestamp_ns", {0}, Extendible(kSmallChunk));
    impl->states.push_back(std::move(state));
  }
  FramesWriter writer(std::move(impl));
  writer.Flush();
  return writer;
}

void FramesWriter::WriteFrame(int64_t frame_index, std::span<const CameraFrame> frames) {
  Impl& impl = *impl_;
  MC_CHECK(!impl.done) << "WriteFrame after Close/Abandon of " << impl.path;
  MC_CHECK(frames.size() == impl.cameras.size())
      << frames.size() << " camera frames for " << impl.cameras.size() << " cameras";
  MC_CHECK(!impl.last_frame_index || frame_index > *impl.last_frame_index)
      << "frame_index " << frame_index << " after " << *impl.last_frame_index;
  for (size_t c = 0; c < frames.size(); ++c) {
    MC_CHECK((frames[c].pixels == nullptr) == (frames[c].status == FrameStatus::kMissing))
        << impl.cameras[c].id << ": pixels must be given exactly when the status is not kMissing";
    MC_CHECK(impl.options.compression != FrameCompression::kLz4 || frames[c].pixels == nullptr ||
             !frames[c].chunk.empty())
        << impl.cameras[c].id << ": kLz4 needs the encoded chunk of every image";
  }
  const bool deflate = impl.options.compression == FrameCompression::kDeflate;
  if (deflate) {
    ParallelFor(
        0, static_cast<int64_t>(frames.size()), impl.options.num_threads, [&](int64_t c, int) {
          if (frames[c].pixels == nullptr || !frames[c].chunk.empty()) return;
          Impl::Camera& state = impl.states[c];
          state.filter_mask = h5::DeflateChunk(frames[c].pixels, impl.cameras[c].image_bytes(),
                                               impl.options.deflate_level, &state.chunk);
        });
  }
  hsize_t row = static_cast<hsize_t>(impl.frames);
  for (size_t c = 0; c < frames.size(); ++c) {
    Impl::Camera& state = impl.states[c];
    state.images.Resize(row + 1);
    if (frames[c].pixels == nullptr) continue;  // no chunk: reads as zeros, status says missing
    if (deflate && frames[c].chunk.empty()) {
      state.images.WriteChunk({row, 0, 0}, state.chunk.data(), state.chunk.size(),
                              state.filter_mask);
    } else if (impl.options.compression != FrameCompression::kNone) {
      state.images.WriteChunk({row, 0, 0}, frames[c].chunk.data(), frames[c].chunk.size(),
                              frames[c].chunk_filter_mask);
    } else {
      state.images.WriteChunk({row, 0, 0}, frames[c].pixels, impl.cameras[c].image_bytes());
    }
  }
  for (size_t c = 0; c < frames.size(); ++c) {
    Impl::Camera& state = impl.states[c];
    state.pending_status.push_back(static_cast<uint8_t>(frames[c].status));
    state.pending_device.push_back(frames[c].device_timestamp_ns);
    state.pending_host.push_back(frames[c].host_timestamp_ns);
  }
  impl.pending_frame_index.push_back(frame_index);
  impl.last_frame_index = frame_index;
  ++impl.frames;
  if (impl.pending_frame_index.size() >= kPendingFrames) impl.WritePending();
}

void FramesWriter::Flush() {
  Impl& impl = *impl_;
  MC_CHECK(!impl.done) << "Flush after Close/Abandon of " << impl.path;
  impl.WritePending();
  impl.MarkWritten();
  if (impl.options.sync_on_flush) {
    impl.file.Sync();
  } else {
    impl.file.Flush();
  }
}

void FramesWriter::Close(const TruthData* truth) {
  Impl& impl = *impl_;
  MC_CHECK(!impl.done) << "Close after Close/Abandon of " << impl.path;
  impl.WritePending();
  // A WriteFrame that failed half way may have extended some images.
  for (Impl::Camera& state : impl.states) state.images.Resize(impl.frames);
  impl.MarkWritten();
  impl.file.WriteNumberAttribute<uint8_t>("/", "complete", 1);
  if (truth != nullptr) {
    WriteTruth(impl.file, *truth, {impl.frames, std::nullopt, std::nullopt});
  }
  impl.states.clear();
  impl.frame_index = h5::Dataset();
  impl.file.Close();
  impl.output->Commit();
  impl.done = true;
}

void FramesWriter::Abandon() {
  Impl& impl = *impl_;
  if (impl.done) return;
  impl.states.clear();
  impl.frame_index = h5::Dataset();
  impl.file = h5::File();
  impl.output->Abandon();
  impl.done = true;
}

std::string FramesWriter::Keep() {
  Impl& impl = *impl_;
  MC_CHECK(!impl.done) << "Keep after Close/Abandon of " << impl.path;
  impl.states.clear();
  impl.frame_index = h5::Dataset();
  // HDF5's close would write metadata describing frames that never reached
  // the disk, and a superblock whose end of file lies beyond what was written
  // (readers then refuse the file as truncated). So the file descriptor is
  // pointed at an anonymous in-memory file first: the close writes there, and
  // the file on disk stays as it was after the failure, readable up to the
  // last Flush().
  if (impl.file.is_open()) {
    void* handle = nullptr;
    const hid_t access = H5Fget_access_plist(impl.file.id());
    if (access >= 0 && H5Pget_driver(access) == H5FD_SEC2 &&
        H5Fget_vfd_handle(impl.file.id(), access, &handle) >= 0 && handle != nullptr) {
      const int scratch = ::memfd_create("frames-writer-keep", 0);
      if (scratch >= 0) {
        ::dup2(scratch, *static_cast<int*>(handle));
        ::close(scratch);
      }
    }
    if (access >= 0) H5Pclose(access);
  }
  impl.file = h5::File();  // closes quietly
  const std::string kept = impl.output->temp_path() + ".kept";
  std::error_code error;
  std::filesystem::rename(impl.output->temp_path(), kept, error);
  impl.output->Abandon();  // the temporary's name is gone; nothing is removed
  impl.done = true;
  return error ? impl.output->temp_path() : kept;
}

int64_t FramesWriter::num_frames() const { return impl_->frames; }
const std::string& FramesWriter::path() const { return impl_->path; }
const std::string& FramesWriter::temp_path() const { return impl_->output->temp_path(); }
const std::vector<FrameCameraInfo>& FramesWriter::cameras() const { return impl_->cameras; }

// ---------------------------------------------------------------------------
// Reader

struct FramesReader::Impl {
  h5::File file;
  TrialInfo trial;
  std::vector<FrameCameraInfo> cameras;
  std::vector<h5::Dataset> images;
  // Per camera: the images' filter pipeline, and whether it is decoded here
  // (one image per chunk, filters chunk_compression.h handles) rather than
  // by HDF5.
  std::vector<std::vector<int>> filters;
  std::vector<uint8_t> decode_here;
  // HDF5 runs one call at a time: ReadImage's calls into it take turns here,
  // and decoding runs outside.
  mutable std::mutex hdf5;
  // Where the stored chunks are read from outside HDF5 (pread): only their
  // place is looked up under the lock; -1: through HDF5 (files in memory).
  int chunk_fd = -1;
  std::vector<std::vector<uint8_t>> status;
  std::vector<std::vector<int64_t>> device_timestamp, host_timestamp;
  std::vector<int> sparse_threshold;
  int64_t frames = 0;
  bool complete = false;
  bool timestamps = false;  // device_timestamp, host_timestamp read
};

FramesReader::FramesReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FramesReader::FramesReader(FramesReader&&) noexcept = default;
FramesReader& FramesReader::operator=(FramesReader&&) noexcept = default;
FramesReader::~FramesReader() = default;

FramesReader FramesReader::Open(const std::string& path, const FramesReadOptions& options) {
  return Open(h5::File::Open(path), options);
}

FramesReader FramesReader::Open(h5::File file_to_read, const FramesReadOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->timestamps = options.timestamps;
  impl->file = std::move(file_to_read);
  const h5::File& file = impl->file;
  RequireKind(file, FileKind::kFrames);
  impl->trial = ReadTrial(file, /*read_frame_index=*/false);
  impl->complete = file.ReadNumberAttribute<uint8_t>("/", "complete") != 0;
  impl->chunk_fd = file.ChunkReadDescriptor();
  int64_t written = file.ReadNumberAttribute<int64_t>("/", "frames_written");
  if (written < 0) {
    throw InputError(file.name(), "root attribute 'frames_written'",
                     "is " + std::to_string(written) + ", not a frame count");
  }
  std::vector<std::string> ids = file.ReadStringList("/camera_ids");
  ThrowIfProblem(file, CheckNames("/camera_ids", ids, /*as_group_names=*/true));

  // Every per-frame dataset must reach frames_written; an unfinished file may
  // hold more (written after its last flush), which is ignored.
  // Per camera: images, status[, device and host time stamps].
  const size_t per_camera = options.timestamps ? 4 : 2;
  std::vector<h5::Dataset> per_frame;
  per_frame.push_back(file.OpenDataset("/frame_index"));
  for (const std::string& id : ids) {
    std::string group = CameraGroup(id);
    h5::Dataset images = file.OpenDataset(group + "/images");
    images.CheckDims({h5::kAnyDim, h5::kAnyDim, h5::kAnyDim});
    h5::DatatypeHandle type = images.StoredType();
    size_t size = H5Tget_size(type.get());
    if (H5Tget_class(type.get()) != H5T_INTEGER || H5Tget_sign(type.get()) != H5T_SGN_NONE ||
        (size != 1 && size != 2)) {
      throw InputError(file.name(), group + "/images",
                       "holds " + h5::DescribeDatatype(type.get()) +
                           " pixels, but 8-bit or 16-bit unsigned integers are expected");
    }
    h5::Dims dims = images.dims();
    FrameCameraInfo camera;
    camera.id = id;
    camera.height = static_cast<int>(dims[1]);
    camera.width = static_cast<int>(dims[2]);
    camera.bit_depth = file.ReadNumberAttribute<int32_t>(group, "bit_depth");
    if (camera.bit_depth < 1 || camera.bit_depth > 16 ||
        static_cast<size_t>(camera.bytes_per_pixel()) != size || camera.width <= 0 ||
        camera.height <= 0) {
      throw InputError(file.name(), "attribute 'bit_depth' of " + group,
                       "bit depth " + std::to_string(camera.bit_depth) + " does not fit " +
                           std::to_string(8 * size) + "-bit images of " + h5::ShapeText(dims));
    }
    h5::Dataset::ChunkLayout layout = images.Layout();
    std::vector<int> filters = std::move(layout.filter_ids);
    const h5::Dims& chunk = layout.chunk;
    const bool decode_here = h5::CanDecodeChunks(filters) && chunk.size() == 3 && chunk[0] == 1 &&
                             chunk[1] == dims[1] && chunk[2] == dims[2];
    // An LZ4 chunk decoded here needs no plugin; anything HDF5 decodes does.
    // Every filter must be available (a plugin may be missing): else every
    // image would read as damaged, one error per frame.
    if (!decode_here) h5::RequireFilters(images.id(), file.name(), images.path());
    impl->filters.push_back(std::move(filters));
    impl->decode_here.push_back(decode_here);
    impl->sparse_threshold.push_back(
        file.HasAttribute(group, "sparse_threshold")
            ? file.ReadNumberAttribute<int32_t>(group, "sparse_threshold")
            : 0);
    impl->cameras.push_back(camera);
    per_frame.push_back(std::move(images));
    per_frame.push_back(file.OpenDataset(group + "/status"));
    if (options.timestamps) {
      per_frame.push_back(file.OpenDataset(group + "/device_timestamp_ns"));
      per_frame.push_back(file.OpenDataset(group + "/host_timestamp_ns"));
    }
  }
  for (const h5::Dataset& dataset : per_frame) {
    h5::Dims dims = dataset.dims();
    if (dims.empty()) dataset.CheckDims({h5::kAnyDim});
    int64_t rows = static_cast<int64_t>(dims[0]);
    if (rows < written || (impl->complete && rows != written)) {
      throw InputError(file.name(), dataset.path(),
                       "has " + std::to_string(rows) + " frames, but frames_written is " +
                           std::to_string(written),
                       "the file is damaged; rebuild it, or recover an unfinished one with "
                       "RecoverFramesFile");
    }
  }
  int64_t frames = written;
  impl->frames = frames;
  for (size_t i = 0; i < per_frame.size(); ++i) {
    if (i % per_camera != 1) per_frame[i].CheckDims({h5::kAnyDim});  // all but the images are 1-D
  }
  impl->trial.frame_index.resize(frames);
  per_frame[0].ReadRows<int64_t>(0, frames, impl->trial.frame_index.data());
  ThrowIfProblem(file, CheckTrial(impl->trial));
  for (size_t c = 0; c < ids.size(); ++c) {
    const size_t first = 1 + per_camera * c;
    impl->images.push_back(std::move(per_frame[first]));
    std::vector<uint8_t> status(frames);
    per_frame[first + 1].ReadRows<uint8_t>(0, frames, status.data());
    ThrowIfProblem(file, CheckRange(CameraGroup(ids[c]) + "/status", status, 0, kMaxFrameStatus + 1,
                                    "a FrameStatus"));
    impl->status.push_back(std::move(status));
    if (!options.timestamps) continue;
    std::vector<int64_t> device(frames), host(frames);
    per_frame[first + 2].ReadRows<int64_t>(0, frames, device.data());
    per_frame[first + 3].ReadRows<int64_t>(0, frames, host.data());
    impl->device_timestamp.push_back(std::move(device));
    impl->host_timestamp.push_back(std::move(host));
  }
  return FramesReader(std::move(impl));
}

int64_t FramesReader::num_frames() const { return impl_->frames; }
int FramesReader::num_cameras() const { return static_cast<int>(impl_->cameras.size()); }
const std::vector<FrameCameraInfo>& FramesReader::cameras() const { return impl_->cameras; }
int FramesReader::CameraIndex(const std::string& id) const {
  for (size_t c = 0; c < impl_->cameras.size(); ++c) {
    if (impl_->cameras[c].id == id) return static_cast<int>(c);
  }
  return -1;
}
const TrialInfo& FramesReader::trial() const { return impl_->trial; }
int64_t FramesReader::frame_index(int64_t frame) const { return impl_->trial.frame_index[frame]; }
FrameStatus FramesReader::status(int64_t frame, int camera) const {
  return static_cast<FrameStatus>(impl_->status[camera][frame]);
}
int64_t FramesReader::device_timestamp_ns(int64_t frame, int camera) const {
  MC_CHECK(impl_->timestamps) << "time stamps of a frames file opened without them";
  return impl_->device_timestamp[camera][frame];
}
int64_t FramesReader::host_timestamp_ns(int64_t frame, int camera) const {
  MC_CHECK(impl_->timestamps) << "time stamps of a frames file opened without them";
  return impl_->host_timestamp[camera][frame];
}
Provenance FramesReader::provenance() const { return ReadProvenance(impl_->file); }
bool FramesReader::complete() const { return impl_->complete; }
bool FramesReader::parallel_decode() const {
  return std::all_of(impl_->decode_here.begin(), impl_->decode_here.end(),
                     [](uint8_t here) { return here != 0; });
}
int FramesReader::sparse_threshold(int camera) const { return impl_->sparse_threshold[camera]; }

ImageBuffer::ImageBuffer(size_t bytes) : bytes_(bytes, 0) {}

ImageBuffer ImageBuffer::Uninitialized(size_t bytes) {
  ImageBuffer buffer;
  buffer.bytes_.resize(bytes);  // default-initialised: not set
  buffer.all_written_ = true;   // so that Clear() zeroes every byte
  return buffer;
}

void ImageBuffer::Clear() {
  if (all_written_) {
    if (!bytes_.empty()) std::memset(bytes_.data(), 0, bytes_.size());
  } else {
    for (const h5::ByteRange& r : written_)
      std::memset(bytes_.data() + r.begin, 0, r.end - r.begin);
  }
  written_.clear();
  all_written_ = false;
}

void ImageBuffer::NonZeroSpans(int width, int height, int bytes_per_pixel,
                               std::vector<ImageSpan>* spans) const {
  spans->clear();
  if (all_written_) {
    for (int y = 0; y < height; ++y) spans->push_back({y, 0, width});
    return;
  }
  const size_t row_bytes = static_cast<size_t>(width) * bytes_per_pixel;
  const size_t image_bytes = row_bytes * height;
  for (const h5::ByteRange& r : written_) {
    if (r.begin >= image_bytes) break;
    const size_t end = std::min(r.end, image_bytes);
    // Rows the range touches, each clipped to it (in whole pixels).
    for (size_t y = r.begin / row_bytes; y * row_bytes < end; ++y) {
      const size_t row = y * row_bytes;
      const size_t a = std::max(r.begin, row) - row, z = std::min(end, row + row_bytes) - row;
      spans->push_back({static_cast<int>(y), static_cast<int>(a / bytes_per_pixel),
                        static_cast<int>((z + bytes_per_pixel - 1) / bytes_per_pixel)});
    }
  }
}

ImageReadStatus FramesReader::ReadImage(int64_t frame, int camera, void* pixels,
                                        std::string* problem) const {
  return Read(frame, camera, pixels, nullptr, problem);
}

ImageReadStatus FramesReader::ReadImage(int64_t frame, int camera, ImageBuffer* image,
                                        std::string* problem) const {
  MC_CHECK(image != nullptr && image->size() >= impl_->cameras[camera].image_bytes())
      << "an image buffer too small for camera " << camera;
  const ImageReadStatus status = Read(frame, camera, image->data(), image, problem);
  // Everything but an LZ4 decode onto zeros wrote the whole image.
  if (!image->onto_zeros_) image->MarkAllWritten();
  image->onto_zeros_ = false;
  return status;
}

ImageReadStatus FramesReader::Read(int64_t frame, int camera, void* pixels, ImageBuffer* image,
                                   std::string* problem) const {
  MC_CHECK(frame >= 0 && frame < impl_->frames) << "frame " << frame << " of " << impl_->frames;
  MC_CHECK(camera >= 0 && camera < num_cameras()) << "camera " << camera;
  const FrameCameraInfo& info = impl_->cameras[camera];
  if (status(frame, camera) == FrameStatus::kMissing) {
    std::memset(pixels, 0, info.image_bytes());
    return ImageReadStatus::kMissing;
  }
  const auto damaged = [&](const std::string& why) {
    std::memset(pixels, 0, info.image_bytes());
    if (problem != nullptr) {
      *problem = impl_->file.name() + ": " + CameraGroup(info.id) + "/images: frame " +
                 std::to_string(frame) + " (frame_index " + std::to_string(frame_index(frame)) +
                 ") cannot be decoded: " + why;
    }
    return ImageReadStatus::kDamaged;
  };
  try {
    if (!impl_->decode_here[camera]) {
      const std::lock_guard<std::mutex> lock(impl_->hdf5);
      impl_->images[camera].ReadRowsRaw(PixelType(info.bytes_per_pixel()),
                                        static_cast<hsize_t>(frame), 1, pixels);
      return ImageReadStatus::kOk;
    }
    // The stored chunk under HDF5's turn, decoded outside it (in parallel
    // when several threads read); one buffer per thread, grown once.
    thread_local std::vector<uint8_t> chunk;
    uint32_t filter_mask = 0;
    bool written = false;
    const h5::Dims offset = {static_cast<hsize_t>(frame), 0, 0};
    if (impl_->chunk_fd >= 0) {
      // Only the chunk's place under the lock; its bytes (1 MB for an
      // uncompressed image: a quarter of reading one, serial) outside.
      std::optional<h5::ChunkInfo> stored;
      {
        const std::lock_guard<std::mutex> lock(impl_->hdf5);
        stored = impl_->images[camera].ChunkAt(offset);
      }
      written = stored.has_value();
      if (written) {
        const bool raw = impl_->filters[camera].empty() && stored->size == info.image_bytes();
        if (!raw) chunk.resize(static_cast<size_t>(stored->size));
        uint8_t* target = raw ? static_cast<uint8_t*>(pixels) : chunk.data();
        if (!ReadFully(impl_->chunk_fd, target, static_cast<size_t>(stored->size),
                       static_cast<off_t>(stored->address))) {
          return damaged("its stored chunk cannot be read");
        }
        if (raw) return ImageReadStatus::kOk;
        filter_mask = stored->filter_mask;
      }
    } else {
      const std::lock_guard<std::mutex> lock(impl_->hdf5);
      const h5::Dataset& images = impl_->images[camera];
      if (impl_->filters[camera].empty()) {
        // Stored as is: straight into the caller's image, no copy (a whole
        // image's copy was a third of reading uncompressed frames).
        const std::optional<h5::ChunkInfo> stored = images.ChunkAt(offset);
        if (stored.has_value() && stored->size == info.image_bytes()) {
          uint32_t mask = 0;
          if (H5Dread_chunk(images.id(), H5P_DEFAULT, offset.data(), &mask, pixels) < 0) {
            return damaged("its stored chunk cannot be read");
          }
          return ImageReadStatus::kOk;
        }
      }
      written = images.ReadChunk(offset, &chunk, &filter_mask);
    }
    if (!written) {  // as HDF5 reads a chunk never written: the fill value
      std::memset(pixels, 0, info.image_bytes());
      return ImageReadStatus::kOk;
    }
    const std::span<uint8_t> out(static_cast<uint8_t*>(pixels), info.image_bytes());
    h5::ChunkDecode decoded;
    if (image != nullptr && h5::DecodesOntoZeros(impl_->filters[camera], filter_mask)) {
      // Back to zeros (the bytes the last image wrote), then only the
      // bright bytes of this one. Other pipelines write every byte: zeroing
      // first was ~6 % of a noisy deflated pass (callgrind).
      image->Clear();
      decoded = h5::DecodeChunkOntoZeros(impl_->filters[camera], filter_mask, chunk, out,
                                         &image->written_);
      image->onto_zeros_ = decoded == h5::ChunkDecode::kOk;
    } else {
      decoded = h5::DecodeChunk(impl_->filters[camera], filter_mask, chunk, out);
    }
    if (decoded != h5::ChunkDecode::kOk) return damaged("its stored chunk is corrupt");
  } catch (const InputError& error) {
    return damaged(error.problem());
  }
  return ImageReadStatus::kOk;
}

// ---------------------------------------------------------------------------
// Leftovers of writers that never closed

std::vector<std::string> FindUnfinishedFramesFiles(const std::string& target_path) {
  std::filesystem::path target(target_path);
  std::filesystem::path directory = target.parent_path();
  if (directory.empty()) directory = ".";
  // AtomicOutputFile's temporary: ".<name>.tmp-<pid>" beside the target.
  std::string prefix = "." + target.filename().string() + ".tmp-";
  std::vector<std::string> found;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(directory, error)) {
    std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) == 0 && entry.is_regular_file(error)) {
      found.push_back((target.parent_path() / name).string());
    }
  }
  std::sort(found.begin(), found.end());
  return found;
}

void RecoverFramesFile(const std::string& unfinished_path, const std::string& target_path) {
  std::error_code error;
  if (std::filesystem::exists(target_path, error)) {
    throw InputError(target_path, "", "already exists",
                     "move it away or recover into another name");
  }
  int64_t frames = 0;
  std::vector<std::string> ids;
  {
    FramesReader reader = FramesReader::Open(unfinished_path);
    frames = reader.num_frames();
    for (const FrameCameraInfo& camera : reader.cameras()) ids.push_back(camera.id);
  }
  h5::File file = h5::File::Open(unfinished_path, h5::File::Mode::kReadWrite);
  std::vector<std::string> paths = {"/frame_index"};
  for (const std::string& id : ids) {
    for (const char* name : {"/images", "/status", "/device_timestamp_ns", "/host_timestamp_ns"}) {
      paths.push_back(CameraGroup(id) + name);
    }
  }
  for (const std::string& path : paths) file.OpenDataset(path).Resize(static_cast<hsize_t>(frames));
  file.WriteStringAttribute("/", "recovered_from",
                            std::filesystem::path(unfinished_path).filename().string());
  file.Close();
  std::filesystem::rename(unfinished_path, target_path, error);
  if (error) {
    throw InputError(target_path, "", "cannot rename the recovered file: " + error.message(),
                     "check the directory's permissions");
  }
}

}  // namespace mc
