#pragma once

// Images as chunks in the layout of the HDF5 LZ4 filter (id 32004,
// hdf5-filter-plugin), so that any HDF5 reader with the plugin decodes them,
// and FramesReader decodes them itself (outside HDF5's lock, in parallel):
//
//   8 bytes  original size (big-endian)
//   4 bytes  block size (big-endian)
//   per block: 4 bytes compressed size (big-endian), then the LZ4 block, or
//              the raw block when the compressed size equals the block size.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace mc::h5 {

inline constexpr int kLz4FilterId = 32004;

// Encodes images of at most `max_bytes` into one buffer allocated once.
class Lz4ChunkEncoder {
 public:
  explicit Lz4ChunkEncoder(size_t max_bytes);

  // The chunk of `data` (valid until the next Encode). Sets *filter_mask to 0
  // when it is LZ4-encoded, or to 1 when LZ4 would not make it smaller: the
  // chunk is then `data` itself, to be stored with the filter skipped.
  std::span<const uint8_t> Encode(const void* data, size_t size, uint32_t* filter_mask);

 private:
  size_t max_bytes_;
  std::vector<uint8_t> buffer_;
};

// A range [begin, end) of bytes of an image.
struct ByteRange {
  size_t begin = 0, end = 0;
};

// Decodes a chunk of that layout. False when it is malformed or does not
// decode to exactly out.size() bytes.
bool Lz4DecodeChunk(std::span<const uint8_t> chunk, std::span<uint8_t> out);

// Decodes one LZ4 block (the format LZ4_compress_default writes) into exactly
// out.size() bytes, never reading or writing outside the two spans; false
// when the block is malformed or decodes to another size. The same bytes as
// liblz4's LZ4_decompress_safe, ~3x faster on dark images: their zero runs
// (matches at offset 1) are a memset here, 8-byte steps there.
bool Lz4DecodeBlock(std::span<const uint8_t> block, std::span<uint8_t> out);

// The same onto an `out` that is all zero on entry, for images decoded into
// a buffer reused from one to the next: the zero runs of a sparse block are
// skipped, not written, and *written gets the ranges that may now be non-zero
// (sorted, disjoint; every byte outside them is zero). Clearing those ranges
// makes the buffer all zero again at a cost in the bright pixels, not in the
// image's size. On false (malformed) any byte of `out` may be non-zero.
bool Lz4DecodeBlockOntoZeros(std::span<const uint8_t> block, std::span<uint8_t> out,
                             std::vector<ByteRange>* written);
// A whole chunk so (blocks not shrunk > 8x decode as in Lz4DecodeChunk and
// count as written whole).
bool Lz4DecodeChunkOntoZeros(std::span<const uint8_t> chunk, std::span<uint8_t> out,
                             std::vector<ByteRange>* written);

}  // namespace mc::h5
