#include "formats/hdf5/lz4_chunk.h"

#include <lz4.h>

#include <algorithm>
#include <cstring>

#include "core/util/error.h"

namespace mc::h5 {
namespace {

constexpr size_t kHeaderBytes = 8 + 4;
constexpr size_t kBlockHeaderBytes = 4;
// The filter's own limit per block (its default block size is 1 GiB).
constexpr size_t kMaxBlockBytes = size_t{1} << 30;

void PutBigEndian(uint64_t value, int bytes, uint8_t* out) {
  for (int i = bytes - 1; i >= 0; --i) {
    out[i] = static_cast<uint8_t>(value & 0xff);
    value >>= 8;
  }
}

uint64_t GetBigEndian(const uint8_t* in, int bytes) {
  uint64_t value = 0;
  for (int i = 0; i < bytes; ++i) value = (value << 8) | in[i];
  return value;
}

}  // namespace

Lz4ChunkEncoder::Lz4ChunkEncoder(size_t max_bytes) : max_bytes_(max_bytes) {
  MC_CHECK(max_bytes > 0 && max_bytes <= kMaxBlockBytes) << max_bytes << " bytes per image";
  buffer_.resize(kHeaderBytes + kBlockHeaderBytes +
                 static_cast<size_t>(LZ4_compressBound(static_cast<int>(max_bytes))));
}

std::span<const uint8_t> Lz4ChunkEncoder::Encode(const void* data, size_t size,
                                                 uint32_t* filter_mask) {
  MC_CHECK(size > 0 && size <= max_bytes_) << size << " bytes for an encoder of " << max_bytes_;
  // One block: an image is far below the filter's 1 GiB block.
  uint8_t* out = buffer_.data();
  const int capacity = static_cast<int>(buffer_.size() - kHeaderBytes - kBlockHeaderBytes);
  const int compressed =
      LZ4_compress_default(static_cast<const char*>(data),
                           reinterpret_cast<char*>(out + kHeaderBytes + kBlockHeaderBytes),
                           static_cast<int>(size), capacity);
  const size_t total = kHeaderBytes + kBlockHeaderBytes + static_cast<size_t>(compressed);
  if (compressed <= 0 || total >= size) {
    *filter_mask = 1;  // stored raw, the LZ4 filter skipped for this chunk
    return {static_cast<const uint8_t*>(data), size};
  }
  PutBigEndian(size, 8, out);
  PutBigEndian(size, 4, out + 8);
  PutBigEndian(static_cast<uint64_t>(compressed), 4, out + kHeaderBytes);
  *filter_mask = 0;
  return {out, total};
}

bool Lz4DecodeChunk(std::span<const uint8_t> chunk, std::span<uint8_t> out) {
  if (chunk.size() < kHeaderBytes) return false;
  const uint64_t original = GetBigEndian(chunk.data(), 8);
  const uint64_t block = GetBigEndian(chunk.data() + 8, 4);
  if (original != out.size() || (original > 0 && block == 0)) return false;
  size_t in = kHeaderBytes, done = 0;
  while (done < original) {
    const size_t this_block = static_cast<size_t>(std::min<uint64_t>(block, original - done));
    if (chunk.size() - in < kBlockHeaderBytes) return false;
    const size_t compressed = GetBigEndian(chunk.data() + in, 4);
    in += kBlockHeaderBytes;
    if (compressed > chunk.size() - in) return false;
    if (compressed == this_block) {
      std::memcpy(out.data() + done, chunk.data() + in, this_block);
    } else {
      const int decoded =
          LZ4_decompress_safe(reinterpret_cast<const char*>(chunk.data() + in),
                              reinterpret_cast<char*>(out.data() + done),
                              static_cast<int>(compressed), static_cast<int>(this_block));
      if (decoded != static_cast<int>(this_block)) return false;
    }
    in += compressed;
    done += this_block;
  }
  return in == chunk.size();
}

}  // namespace mc::h5
