#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "formats/hdf5/lz4_chunk.h"

namespace mc::h5 {

// Compresses one chunk in-process for Dataset::WriteChunk into a dataset whose
// only filter is deflate (H5Pset_deflate): a zlib stream (libdeflate's, several
// times faster than zlib's compress2 at the same level), which HDF5's deflate
// filter reads back, so any HDF5 reader (h5py, h5dump, MATLAB) reads the chunk.
// Thread-safe. Returns the filter mask to pass to WriteChunk: 0
// when `out` holds the compressed chunk, 1 (deflate skipped for this chunk)
// when compression would not make it smaller and `out` holds the raw bytes.
uint32_t DeflateChunk(const void* data, size_t size, int level, std::vector<uint8_t>* out);

// Inflates the zlib stream of a deflate-filtered chunk (what HDF5's deflate
// filter and DeflateChunk write) into exactly out.size() bytes, with
// libdeflate (several times faster than zlib) and without HDF5, so threads
// decode chunks at once. Thread-safe. False when the stream is damaged or
// does not hold exactly out.size() bytes.
bool InflateChunk(std::span<const uint8_t> chunk, std::span<uint8_t> out);

// Decodes one stored chunk through a dataset's filter pipeline (`filters`,
// H5Z filter ids in pipeline order; bit i of `filter_mask` set: filter i
// was skipped for this chunk) into exactly out.size() bytes. Handles the
// pipelines frames files use: none, deflate (1), LZ4 (32004). Thread-safe.
enum class ChunkDecode { kOk, kDamaged, kUnsupported };
ChunkDecode DecodeChunk(std::span<const int> filters, uint32_t filter_mask,
                        std::span<const uint8_t> chunk, std::span<uint8_t> out);
bool CanDecodeChunks(std::span<const int> filters);

// The same onto an `out` that is all zero on entry (Lz4DecodeChunkOntoZeros):
// *written gets the ranges that may now be non-zero, the whole of `out` for
// any pipeline but LZ4. On kDamaged any byte of `out` may be non-zero.
ChunkDecode DecodeChunkOntoZeros(std::span<const int> filters, uint32_t filter_mask,
                                 std::span<const uint8_t> chunk, std::span<uint8_t> out,
                                 std::vector<ByteRange>* written);
// Whether DecodeChunkOntoZeros needs `out` zeroed for this chunk (an LZ4
// chunk); every other pipeline writes each byte of `out`, so the caller can
// skip making it zero first.
bool DecodesOntoZeros(std::span<const int> filters, uint32_t filter_mask);

}  // namespace mc::h5
