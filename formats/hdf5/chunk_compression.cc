#include "formats/hdf5/chunk_compression.h"

#include <libdeflate.h>

#include <cstring>
#include <memory>

#include "core/util/error.h"
#include "formats/hdf5/lz4_chunk.h"

namespace mc::h5 {

namespace {

struct CompressorDeleter {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

}  // namespace

uint32_t DeflateChunk(const void* data, size_t size, int level, std::vector<uint8_t>* out) {
  MC_CHECK(level >= 1 && level <= 9) << "deflate level " << level;
  // libdeflate writes the same zlib stream format as zlib's compress2, several
  // times faster; one compressor per thread and level, made once.
  thread_local std::unique_ptr<libdeflate_compressor, CompressorDeleter> compressors[10];
  std::unique_ptr<libdeflate_compressor, CompressorDeleter>& compressor = compressors[level];
  if (compressor == nullptr) compressor.reset(libdeflate_alloc_compressor(level));
  MC_CHECK(compressor != nullptr) << "libdeflate_alloc_compressor(" << level << ") failed";
  out->resize(libdeflate_zlib_compress_bound(compressor.get(), size));
  const size_t compressed =
      libdeflate_zlib_compress(compressor.get(), data, size, out->data(), out->size());
  if (compressed > 0 && compressed < size) {
    out->resize(compressed);
    return 0;
  }
  out->resize(size);
  std::memcpy(out->data(), data, size);
  return 1;
}

namespace {

constexpr int kDeflateFilterId = 1;  // H5Z_FILTER_DEFLATE

struct DecompressorDeleter {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

}  // namespace

bool InflateChunk(std::span<const uint8_t> chunk, std::span<uint8_t> out) {
  // One decompressor per thread, made once (it holds ~32 KB of tables).
  thread_local std::unique_ptr<libdeflate_decompressor, DecompressorDeleter> decompressor(
      libdeflate_alloc_decompressor());
  MC_CHECK(decompressor != nullptr) << "libdeflate_alloc_decompressor failed";
  size_t actual = 0;
  const libdeflate_result result = libdeflate_zlib_decompress(
      decompressor.get(), chunk.data(), chunk.size(), out.data(), out.size(), &actual);
  return result == LIBDEFLATE_SUCCESS && actual == out.size();
}

bool CanDecodeChunks(std::span<const int> filters) {
  return filters.size() <= 1 &&
         (filters.empty() || filters[0] == kDeflateFilterId || filters[0] == kLz4FilterId);
}

ChunkDecode DecodeChunk(std::span<const int> filters, uint32_t filter_mask,
                        std::span<const uint8_t> chunk, std::span<uint8_t> out) {
  if (!CanDecodeChunks(filters)) return ChunkDecode::kUnsupported;
  if (filters.empty() || (filter_mask & 1u)) {  // stored as is
    if (chunk.size() != out.size()) return ChunkDecode::kDamaged;
    std::memcpy(out.data(), chunk.data(), out.size());
    return ChunkDecode::kOk;
  }
  const bool ok =
      filters[0] == kDeflateFilterId ? InflateChunk(chunk, out) : Lz4DecodeChunk(chunk, out);
  return ok ? ChunkDecode::kOk : ChunkDecode::kDamaged;
}

bool DecodesOntoZeros(std::span<const int> filters, uint32_t filter_mask) {
  return CanDecodeChunks(filters) && !filters.empty() && filters[0] == kLz4FilterId &&
         !(filter_mask & 1u);
}

ChunkDecode DecodeChunkOntoZeros(std::span<const int> filters, uint32_t filter_mask,
                                 std::span<const uint8_t> chunk, std::span<uint8_t> out,
                                 std::vector<ByteRange>* written) {
  MC_CHECK(written != nullptr) << "DecodeChunkOntoZeros needs a range list";
  if (DecodesOntoZeros(filters, filter_mask)) {
    return Lz4DecodeChunkOntoZeros(chunk, out, written) ? ChunkDecode::kOk : ChunkDecode::kDamaged;
  }
  written->assign(1, ByteRange{0, out.size()});
  return DecodeChunk(filters, filter_mask, chunk, out);
}

}  // namespace mc::h5
