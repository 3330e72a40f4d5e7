#pragma once

// Whole-dataset reads and writes of the stage files' bulk arrays (chunked
// along the first axis, byte shuffle + deflate, BulkOptions in
// formats/stage) without HDF5's filter pipeline: the chunks are shuffled and
// deflated in-process (libdeflate, several times faster than zlib) and
// written with H5Dwrite_chunk, or read with H5Dread_chunk and inflated the
// same way. The stored bytes are what HDF5's own filters read and write, so
// h5py, h5dump and MATLAB read the files as before, and the values read are
// the same bit for bit. Profiling the small stages (mc-triangulate ..
// mc-export on a 10 s trial) found zlib and HDF5's per-chunk buffers
// (1 MiB, zeroed) at 10-25 % of each process.

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace mc::h5 {

// Writes all `count` values of `dataset` (memory type `memory_type`) when its
// layout is one of those above and the memory type is the stored type; false
// (nothing written) otherwise, and the caller writes through H5Dwrite.
// A chunk is deflated only where a sample of it deflates below
// `deflate_below_ratio` of its size (DatasetOptions::deflate_below_ratio);
// otherwise it is stored shuffled, the deflate skipped in its filter mask.
// Throws nothing; a failing H5Dwrite_chunk also returns false.
bool WriteBulkChunks(hid_t dataset, hid_t memory_type, const void* values, size_t count,
                     double deflate_below_ratio = 1.0);

// While one is alive on a thread, WriteBulkChunks there plans each write
// (HDF5's layout query), copies the values and holds the dataset open, and
// Finish() encodes every queued chunk on `threads` threads (shuffle, the
// deflate sample, libdeflate: no HDF5 call) and then writes them in the
// order they came: the same stored chunks as writing them one by one, but
// the deflate of several datasets (one chunk each, e.g. the centroid
// columns) no longer runs on one thread. Without Finish() (an error on the
// way) the queue is dropped. Finish() throws InputError naming `file_name`
// and the dataset when a chunk cannot be written.
//
// Below `min_parallel_bytes` of queued values in all, Finish() encodes on
// the calling thread: there a thread start and the wait for the last chunk
// (~25 us + up to one chunk) cost more than half the deflate they spare it
// (~2.3 ns per byte of values). The chunks and their order are the same
// either way. Figures: tools/mc-centroid/README.md, "Issue 22, ninth round".
inline constexpr size_t kDeferredParallelMinBytes = size_t{64} << 10;
class DeferredBulkWrites {
 public:
  explicit DeferredBulkWrites(int threads, size_t min_parallel_bytes = kDeferredParallelMinBytes);
  ~DeferredBulkWrites();
  DeferredBulkWrites(const DeferredBulkWrites&) = delete;
  DeferredBulkWrites& operator=(const DeferredBulkWrites&) = delete;
  void Finish(const std::string& file_name);

  struct Queue;

 private:
  int threads_;
  size_t min_parallel_bytes_;
  std::unique_ptr<Queue> queue_;
};

// Whether deflating the (shuffled) chunk `data` of `size` bytes of elements
// of `element_size` bytes at `level` is predicted to shrink it below
// `ratio` of its size, from a sample: the first kDeflateSamplePerPlane bytes
// of each byte plane (of the chunk's start when not shuffled). Chunks of up
// to a sample's size are always deflated (true).
inline constexpr size_t kDeflateSamplePerPlane = 2048;
bool DeflateLikelyPays(const uint8_t* data, size_t size, size_t element_size, bool shuffled,
                       int level, double ratio);

// Reads all `count` values the same way; false when the layout does not fit
// or any chunk is missing, oversized or does not decode: the caller then reads
// through H5Dread, which reports what is wrong.
bool ReadBulkChunks(hid_t dataset, hid_t memory_type, void* values, size_t count);

// HDF5's byte shuffle (filter 2) of `size` bytes of elements of
// `element_size` bytes, and its inverse; bytes past the last whole element
// are copied as they are.
void ShuffleBytes(const void* in, size_t size, size_t element_size, void* out);
void UnshuffleBytes(const void* in, size_t size, size_t element_size, void* out);

}  // namespace mc::h5
