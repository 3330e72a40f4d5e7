#pragma once

// mc.frames (*.frames.h5), written by mc-record and mc-synth: every camera's
// images, frame by frame, streamed to disk (formats/SPEC.md, "Frames file").
//
// Crash safety. The writer writes to the temporary of an AtomicOutputFile
// (".<name>.tmp-<pid>" beside the target) and renames it to the target in
// Close(), so the target name only ever holds a complete recording (what Make
// and every later stage rely on). Flush() makes the temporary a readable HDF5
// file as of that moment (HDF5's caches written, then fdatasync): a recorder
// that is killed or crashes leaves the temporary behind, readable up to its
// last Flush(). FindUnfinishedFramesFiles(target) lists such leftovers and
// RecoverFramesFile() turns one into a normal file (FramesReader reads the
// leftover as it is, too; complete() is false for both). A writer destroyed
// without Close() (an exception in the caller) removes its temporary, like
// every output; so does SIGINT/SIGTERM unless the program installed its own
// handler first (mc-record does, to stop and Close()).

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "formats/hdf5/lz4_chunk.h"
#include "formats/stage/provenance.h"
#include "formats/stage/trial_info.h"
#include "formats/stage/truth.h"

namespace mc {

namespace h5 {
class File;
}  // namespace h5

struct FrameCameraInfo {
  std::string id;             // the calibration's camera id; also the HDF5 group name
  int width = 0, height = 0;  // px
  // Significant bits per pixel, 1-16: up to 8 the images are uint8, above
  // uint16 (native byte order, the low bits significant).
  int bit_depth = 8;

  int bytes_per_pixel() const { return bit_depth <= 8 ? 1 : 2; }
  size_t image_bytes() const {
    return static_cast<size_t>(width) * static_cast<size_t>(height) * bytes_per_pixel();
  }
};

enum class FrameCompression {
  kNone,
  kDeflate,
  // LZ4 in the layout of the HDF5 LZ4 filter (id 32004; Debian's
  // hdf5-filter-plugin decodes it for every HDF5 reader): the caller encodes
  // each image (CameraFrame::chunk, e.g. tools/mc-record/lz4_chunk.h) and the
  // writer stores it as is. Readers need the plugin (FramesReader says so).
  kLz4,
};

struct FramesWriterOptions {
  // kDeflate: each image is zlib-compressed in-process (libdeflate, or by the
  // caller: CameraFrame::chunk) and written as a deflate-filtered chunk with
  // H5Dwrite_chunk, so any HDF5 reader reads it; images that do not shrink are
  // stored raw (filter skipped per chunk).
  FrameCompression compression = FrameCompression::kDeflate;
  int deflate_level = 1;      // 1-9; 1 is fast and shrinks dark marker images ~100×
  int num_threads = 1;        // threads compressing a frame's images (one per camera at most)
  bool sync_on_flush = true;  // Flush() also fdatasync()s (survives a power loss)
  // > 0: the caller zeroed every pixel below this value (mc-record --sparse;
  // lossless at and above it). Stored as attribute 'sparse_threshold' of each
  // camera group; 0 (lossless) writes no attribute.
  int sparse_threshold = 0;

  // Throws OptionsError naming the field and the rule it breaks.
  void Validate() const;
};

// One camera's part of one frame.
struct CameraFrame {
  // width × height pixels, row-major, uint8_t or uint16_t by bit depth;
  // nullptr exactly when status is kMissing.
  const void* pixels = nullptr;
  FrameStatus status = FrameStatus::kOk;
  int64_t device_timestamp_ns = 0;  // the camera's clock
  int64_t host_timestamp_ns = 0;    // the recording host's clock (CLOCK_REALTIME)
  // The encoded chunk of `pixels`, stored as is (so that callers encode in
  // their own worker threads), and 1 in `chunk_filter_mask` when it holds the
  // raw image (the filter skipped for this chunk, because it would not shrink
  // it). kLz4: required (h5::Lz4ChunkEncoder). kDeflate: optional
  // (h5::DeflateChunk at the writer's deflate_level); when empty the writer
  // compresses the frame's images itself, num_threads at a time. kNone: ignored.
  std::span<const uint8_t> chunk;
  uint32_t chunk_filter_mask = 0;
};

class FramesWriter {
 public:
  // Creates the temporary, writes the header (trial info without frame_index:
  // WriteFrame appends it) and flushes, so even a writer killed before its
  // first frame leaves a readable file. Throws InputError when the file cannot
  // be created; invalid cameras or options are a bug (MC_CHECK).
  static FramesWriter Create(const std::string& path, std::vector<FrameCameraInfo> cameras,
                             const TrialInfo& trial, const Provenance& provenance,
                             const FramesWriterOptions& options = {});

  FramesWriter(FramesWriter&&) noexcept;
  FramesWriter& operator=(FramesWriter&&) noexcept;
  ~FramesWriter();  // without Close(): the temporary is removed

  // Appends one frame: `frame_index` strictly increasing, one CameraFrame per
  // camera in the order given to Create.
  void WriteFrame(int64_t frame_index, std::span<const CameraFrame> cameras);
  // Everything written so far becomes readable in the temporary.
  void Flush();
  // Writes the rest (and `truth` into /truth, mc-synth), closes the file and
  // renames it to the target path.
  void Close(const TruthData* truth = nullptr);
  // Removes the temporary without writing the target.
  void Abandon();
  // After a failed write (a full disk): closes the file where it stands,
  // without writing anything more, and keeps the temporary (renamed to
  // "<temp>.kept", still found by FindUnfinishedFramesFiles) for reading or
  // RecoverFramesFile: it holds the frames up to the last Flush(). Returns its path.
  std::string Keep();

  int64_t num_frames() const;
  const std::string& path() const;
  const std::string& temp_path() const;
  const std::vector<FrameCameraInfo>& cameras() const;

 private:
  struct Impl;
  explicit FramesWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

enum class ImageReadStatus {
  kOk,       // the image is in `pixels`
  kMissing,  // no image was recorded (status kMissing); `pixels` zeroed
  kDamaged,  // the stored chunk cannot be decoded; `pixels` zeroed
};

// Pixels [x0, x1) of row y.
struct ImageSpan {
  int y = 0, x0 = 0, x1 = 0;
};

// An image buffer reused from one read to the next that knows which of its
// bytes may be non-zero: FramesReader::ReadImage into it decodes a sparse LZ4
// image onto zeros, clearing and writing only the bright bytes instead of the
// whole image (h5::Lz4DecodeChunkOntoZeros), and NonZeroSpans tells a
// detector which pixels it need not scan.
class ImageBuffer {
 public:
  explicit ImageBuffer(size_t bytes = 0);  // all zero
  // A buffer whose bytes are left as the allocator gives them (all_written():
  // any may be non-zero), for images read into it: a read that decodes onto
  // zeros (LZ4) zeroes it first, every other read writes each byte, so the
  // zeroing is only skipped where it would be overwritten. mc-centroid's
  // kept background samples: 80 MB zeroed a pass, 13 % of the bench's sparse
  // pass (tools/mc-centroid/README.md, thirteenth round).
  static ImageBuffer Uninitialized(size_t bytes);

  uint8_t* data() { return bytes_.data(); }
  const uint8_t* data() const { return bytes_.data(); }
  size_t size() const { return bytes_.size(); }
  // After writing data() other than through ReadImage(ImageBuffer*).
  void MarkAllWritten() { all_written_ = true; }
  // Makes every byte zero again, at the cost of the bytes written since.
  void Clear();
  // The spans of pixels that may be non-zero (by row, then column; apart),
  // for an image of `height` rows of `width` pixels of `bytes_per_pixel`
  // bytes at data(); every row whole when unknown.
  void NonZeroSpans(int width, int height, int bytes_per_pixel,
                    std::vector<ImageSpan>* spans) const;
  // Whether any byte may be non-zero; else only those in written().
  bool all_written() const { return all_written_; }
  // The byte ranges that may be non-zero (sorted, disjoint).
  const std::vector<h5::ByteRange>& written() const { return written_; }

 private:
  friend class FramesReader;
  // Constructs new bytes by default-initialisation: none is set unless asked.
  template <typename T>
  struct DefaultInitAllocator : std::allocator<T> {
    template <typename U>
    struct rebind {
      using other = DefaultInitAllocator<U>;
    };
    DefaultInitAllocator() = default;
    template <typename U>
    DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
    template <typename U>
    void construct(U* p) noexcept {
      ::new (static_cast<void*>(p)) U;
    }
    template <typename U, typename... Args>
    void construct(U* p, Args&&... args) {
      ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
  };
  std::vector<uint8_t, DefaultInitAllocator<uint8_t>> bytes_;
  std::vector<h5::ByteRange> written_;
  bool all_written_ = false;
  bool onto_zeros_ = false;  // the last read decoded onto zeros
};

// What FramesReader::Open reads besides the images' layout and status.
struct FramesReadOptions {
  // The cameras' device and host time stamps (two datasets per camera).
  // mc-centroid does not use them: skipping them is 20 of the 41 dataset
  // opens of a 10-camera file, work on one thread under HDF5's lock before
  // any image is read (tools/mc-centroid/README.md). When false, the time
  // stamp datasets are neither read nor checked, and device_timestamp_ns /
  // host_timestamp_ns must not be called.
  bool timestamps = true;
};

class FramesReader {
 public:
  // Opens and validates a frames file (also an unfinished one, see above).
  // Throws InputError naming the file and dataset.
  static FramesReader Open(const std::string& path, const FramesReadOptions& options = {});
  static FramesReader Open(h5::File file, const FramesReadOptions& options = {});

  FramesReader(FramesReader&&) noexcept;
  FramesReader& operator=(FramesReader&&) noexcept;
  ~FramesReader();

  int64_t num_frames() const;
  int num_cameras() const;
  const std::vector<FrameCameraInfo>& cameras() const;
  // The camera's index, or -1.
  int CameraIndex(const std::string& id) const;
  // frame_index holds num_frames() entries.
  const TrialInfo& trial() const;
  int64_t frame_index(int64_t frame) const;
  FrameStatus status(int64_t frame, int camera) const;
  int64_t device_timestamp_ns(int64_t frame, int camera) const;
  int64_t host_timestamp_ns(int64_t frame, int camera) const;
  // The file's provenance (root attributes), read from the open file.
  Provenance provenance() const;
  // False for the leftover of a writer that never closed (read up to its last
  // flush) and for a file made from one by RecoverFramesFile.
  bool complete() const;
  // Pixels below this value were zeroed when recording (attribute
  // 'sparse_threshold', mc-record --sparse); 0: the images are lossless.
  int sparse_threshold(int camera) const;

  // Reads one image into `pixels` (cameras()[camera].image_bytes() bytes). A
  // damaged chunk affects only this frame and camera: kDamaged, with the
  // reason in *problem when given. Safe to call from several threads: their
  // calls into HDF5 take turns, and chunks of the pipelines frames files use
  // (none, deflate, LZ4; one image per chunk) are decoded outside HDF5, at
  // once (libdeflate, liblz4; no LZ4 plugin needed then).
  ImageReadStatus ReadImage(int64_t frame, int camera, void* pixels,
                            std::string* problem = nullptr) const;
  // The same into a reused buffer (at least image_bytes() long): the same
  // pixels, sparse LZ4 images written onto zeros.
  ImageReadStatus ReadImage(int64_t frame, int camera, ImageBuffer* image,
                            std::string* problem = nullptr) const;
  // Whether every camera's images are decoded outside HDF5 (then reading
  // from several threads is faster than from one).
  bool parallel_decode() const;

 private:
  struct Impl;
  explicit FramesReader(std::unique_ptr<Impl> impl);
  ImageReadStatus Read(int64_t frame, int camera, void* pixels, ImageBuffer* image,
                       std::string* problem) const;
  std::unique_ptr<Impl> impl_;
};

// The temporaries that writers of `target_path` left behind (crashed or
// killed recorders), oldest name first; empty when none.
std::vector<std::string> FindUnfinishedFramesFiles(const std::string& target_path);

// Makes `unfinished_path` (a leftover temporary) a regular frames file at
// `target_path`: its datasets are cut to the last flushed frame, the root
// attribute `recovered_from` names the leftover, and it is renamed. Throws
// InputError when the leftover is unreadable or the target exists.
void RecoverFramesFile(const std::string& unfinished_path, const std::string& target_path);

}  // namespace mc
