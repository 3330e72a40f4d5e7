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

// Reads an LZ4 length extension (bytes of 255 and a last one below) onto *length.
bool AddLengthBytes(const uint8_t*& in, const uint8_t* end, size_t* length) {
  uint8_t byte = 255;
  while (byte == 255) {
    if (in == end) return false;
    byte = *in++;
    *length += byte;
  }
  return true;
}

}  // namespace

bool Lz4DecodeBlock(std::span<const uint8_t> block, std::span<uint8_t> out) {
  // The LZ4 block format (lz4_Block_format.md): sequences of a token (4 bits
  // literal length, 4 bits match length - 4), literals, a 2-byte offset and
  // the match; the last sequence has literals only. liblz4 copies a match of
  // offset 1 (a run, what a dark image is made of) 8 bytes at a time; here it
  // is a memset, and every other overlapping match a doubling memcpy.
  const uint8_t* in = block.data();
  const uint8_t* const in_end = in + block.size();
  uint8_t* const out_begin = out.data();
  uint8_t* op = out_begin;
  uint8_t* const out_end = out_begin + out.size();
  while (true) {
    if (in == in_end) return false;
    const uint8_t token = *in++;
    size_t literals = token >> 4;
    if (literals == 15 && !AddLengthBytes(in, in_end, &literals)) return false;
    if (literals > static_cast<size_t>(in_end - in) ||
        literals > static_cast<size_t>(out_end - op)) {
      return false;
    }
    if (literals <= 16 && in_end - in >= 16 && out_end - op >= 16) {
      std::memcpy(op, in, 16);  // one fixed-size move; the bytes past `literals` are rewritten
    } else if (literals > 0) {  // (an empty `out` has no data pointer)
      std::memcpy(op, in, literals);
    }
    op += literals;
    in += literals;
    if (in == in_end) return op == out_end;  // the last sequence: literals only
    if (in_end - in < 2) return false;
    const size_t offset = static_cast<size_t>(in[0]) | (static_cast<size_t>(in[1]) << 8);
    in += 2;
    size_t length = token & 15;
    if (length == 15 && !AddLengthBytes(in, in_end, &length)) return false;
    length += 4;
    if (offset == 0 || offset > static_cast<size_t>(op - out_begin) ||
        length > static_cast<size_t>(out_end - op)) {
      return false;
    }
    const uint8_t* source = op - offset;
    if (offset >= 16 && static_cast<size_t>(out_end - op) >= length + 16) {
      // 16 bytes at a time (each from at least 16 bytes back: already written).
      for (size_t i = 0; i < length; i += 16) std::memcpy(op + i, source + i, 16);
      op += length;
    } else if (offset == 1) {
      std::memset(op, *source, length);
      op += length;
    } else if (length <= 32) {
      for (size_t i = 0; i < length; ++i) op[i] = source[i];  // short: byte by byte
      op += length;
    } else if (offset >= length) {
      std::memcpy(op, source, length);
      op += length;
    } else {
      // Overlapping: the bytes repeat with period `offset`; each copy takes
      // everything from `source` to `op`, so the step doubles.
      while (length > 0) {
        const size_t step = std::min(length, static_cast<size_t>(op - source));
        std::memcpy(op, source, step);
        op += step;
        length -= step;
      }
    }
  }
}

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
      // Dark images (shrunk > 8x: mostly runs) decode faster here, the rest
      // (noise: short repeats) in liblz4 with its wide copies.
      const std::span<const uint8_t> bytes = chunk.subspan(in, compressed);
      const std::span<uint8_t> place = out.subspan(done, this_block);
      if (compressed * 8 < this_block) {
        if (!Lz4DecodeBlock(bytes, place)) return false;
      } else if (LZ4_decompress_safe(reinterpret_cast<const char*>(bytes.data()),
                                     reinterpret_cast<char*>(place.data()),
                                     static_cast<int>(compressed), static_cast<int>(this_block)) !=
                 static_cast<int>(this_block)) {
        return false;
      }
    }
    in += compressed;
    done += this_block;
  }
  return in == chunk.size();
}

}  // namespace mc::h5
