#include "formats/hdf5/lz4_chunk.h"

#include <lz4.h>

#include <algorithm>
#include <cstring>
#include <optional>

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
  // A long zero run's length is hundreds of 255s: 8 of them at a time.
  uint64_t word = 0;
  while (end - in > 8 && (std::memcpy(&word, in, 8), word == ~uint64_t{0})) {
    *length += 8 * 255;
    in += 8;
  }
  uint8_t byte = 255;
  while (byte == 255) {
    if (in == end) return false;
    byte = *in++;
    *length += byte;
  }
  return true;
}

// Ranges closer than this are merged: noise around a blob stays one range
// instead of one per pixel (its zeros then count as written, which costs a
// few bytes of clearing, not correctness).
constexpr size_t kMergeGapBytes = 64;

// Appends [begin, end) to *ranges, merged with the last range when near it.
void AddRange(size_t begin, size_t end, std::vector<ByteRange>* ranges) {
  if (begin == end) return;
  if (!ranges->empty() && ranges->back().end + kMergeGapBytes >= begin) {
    ranges->back().end = std::max(ranges->back().end, end);
  } else {
    ranges->push_back({begin, end});
  }
}

// The index of the first of `ranges` (sorted, disjoint) that ends past
// `at`, or ranges.size(). A copy's source lies close behind it (a row or a
// few up), among the last ranges: galloping back from the end finds it in
// a few steps where a binary search of all took log2(all) mispredicted ones.
size_t FirstEndingAfter(const std::vector<ByteRange>& ranges, size_t at) {
  size_t high = ranges.size();  // ranges[high..] all end past `at`
  size_t step = 1;
  while (high > 0 && ranges[high - 1].end > at) {
    const size_t next = high > step ? high - step : 0;
    if (ranges[next].end <= at) {
      // The answer is in (next, high - 1].
      return std::upper_bound(ranges.begin() + next + 1, ranges.begin() + high, at,
                              [](size_t x, const ByteRange& r) { return x < r.end; }) -
             ranges.begin();
    }
    high = next;
    step *= 2;
  }
  return high;
}

// What a decode onto zeros has written of one block: the ranges (offsets of
// the whole chunk: `base` is the block's) and, to tell in O(1) that a match
// copies only zeros (most of a dark image's), a bit per 64 bytes of the
// block touched by a range.
class WrittenTracker {
 public:
  WrittenTracker(size_t base, size_t size, std::vector<ByteRange>* ranges)
      : base_(base), ranges_(ranges) {
    thread_local std::vector<uint64_t> bits;
    bits.assign(size / 4096 + 1, 0);
    bits_ = bits.data();
  }

  // [begin, end) of the block written.
  void Add(size_t begin, size_t end) {
    if (begin == end) return;
    AddRange(base_ + begin, base_ + end, ranges_);
    for (size_t b = begin >> 6; b <= (end - 1) >> 6; ++b) bits_[b >> 6] |= uint64_t{1} << (b & 63);
  }
  // Whether [begin, end) of the block may hold a written byte.
  bool MayBeWritten(size_t begin, size_t end) const {
    const size_t first = begin >> 6, last = (end - 1) >> 6;
    for (size_t w = first >> 6; w <= last >> 6; ++w) {
      uint64_t word = bits_[w];
      if (w == first >> 6) word &= ~uint64_t{0} << (first & 63);
      if (w == last >> 6) word &= ~uint64_t{0} >> (63 - (last & 63));
      if (word != 0) return true;
    }
    return false;
  }
  // Copies the written pieces of [from, from + length) of the block to
  // `offset` bytes further (not overlapping) and records them there.
  void CopyWritten(uint8_t* block, size_t from, size_t length, size_t offset) {
    const size_t begin = base_ + from, end = begin + length;
    for (size_t i = FirstEndingAfter(*ranges_, begin); i < ranges_->size(); ++i) {
      const ByteRange r = (*ranges_)[i];  // (Add may grow the last one)
      if (r.begin >= end) break;
      const size_t a = std::max(r.begin, begin) - base_, z = std::min(r.end, end) - base_;
      std::memcpy(block + a + offset, block + a, z - a);
      Add(a + offset, z + offset);
    }
  }

 private:
  size_t base_;
  std::vector<ByteRange>* ranges_;
  uint64_t* bits_;
};

// The decoder of Lz4DecodeBlock and, with kOntoZeros, of
// Lz4DecodeBlockOntoZeros: `out` then starts all zero, a match copies only
// what was written of its source (none for a run of zeros), and every range
// written is appended to *written (offsets of the chunk: the block starts at
// `base`). The fixed-size moves write up to 15 bytes past their end
// (`high_water`); a match not written in full clears them first.
template <bool kOntoZeros>
bool DecodeBlock(std::span<const uint8_t> block, std::span<uint8_t> out, size_t base,
                 std::vector<ByteRange>* written) {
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
  [[maybe_unused]] uint8_t* high_water = out_begin;
  std::optional<WrittenTracker> tracker;
  if constexpr (kOntoZeros) tracker.emplace(base, out.size(), written);
  const auto record = [&](uint8_t* begin, uint8_t* end, uint8_t* moved_to) {
    if constexpr (kOntoZeros) {
      tracker->Add(begin - out_begin, end - out_begin);
      high_water = std::max(high_water, moved_to);
    }
  };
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
      record(op, op + literals, op + 16);
    } else if (literals > 0) {  // (an empty `out` has no data pointer)
      std::memcpy(op, in, literals);
      record(op, op + literals, op + literals);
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
    if constexpr (kOntoZeros) {
      const size_t from = source - out_begin;
      // Overlapping matches repeat source[0, offset) (final, as every byte
      // before `op` is); the others copy source[0, length).
      const size_t span = std::min(offset, length);
      if (!tracker->MayBeWritten(from, from + span) ||
          (offset < length && std::all_of(source, static_cast<const uint8_t*>(op),
                                          [](uint8_t b) { return b == 0; }))) {
        // Only zeros: nothing to write but what the moves left (< 16 bytes;
        // zeros past it are harmless, nothing final lies there yet).
        if (high_water > op) {
          std::memset(op, 0, out_end - op >= 16 ? 16 : high_water - op);
          high_water = op;
        }
        op += length;
        continue;
      }
      // A long copy (of a row with its blob, say) copies only the pieces
      // written of its source, so that its zeros stay known; a short one is
      // written whole like any other (as cheap as tracking its pieces).
      if (offset >= length && length > kMergeGapBytes) {
        if (high_water > op) {
          std::memset(op, 0, out_end - op >= 16 ? 16 : high_water - op);
          high_water = op;
        }
        tracker->CopyWritten(out_begin, from, length, offset);
        op += length;
        continue;
      }
    }
    uint8_t* const match_begin = op;
    uint8_t* moved_to = nullptr;
    if (offset >= 16 && static_cast<size_t>(out_end - op) >= length + 16) {
      // 16 bytes at a time (each from at least 16 bytes back: already written).
      for (size_t i = 0; i < length; i += 16) std::memcpy(op + i, source + i, 16);
      moved_to = op + (length + 15) / 16 * 16;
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
    record(match_begin, op, moved_to != nullptr ? moved_to : op);
  }
}

}  // namespace

bool Lz4DecodeBlock(std::span<const uint8_t> block, std::span<uint8_t> out) {
  return DecodeBlock<false>(block, out, 0, nullptr);
}

bool Lz4DecodeBlockOntoZeros(std::span<const uint8_t> block, std::span<uint8_t> out,
                             std::vector<ByteRange>* written) {
  MC_CHECK(written != nullptr) << "Lz4DecodeBlockOntoZeros needs a range list";
  written->clear();
  return DecodeBlock<true>(block, out, 0, written);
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

namespace {

// Lz4DecodeChunk and, with `written`, Lz4DecodeChunkOntoZeros.
bool DecodeChunk(std::span<const uint8_t> chunk, std::span<uint8_t> out,
                 std::vector<ByteRange>* written) {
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
    const std::span<const uint8_t> bytes = chunk.subspan(in, compressed);
    const std::span<uint8_t> place = out.subspan(done, this_block);
    if (compressed * 8 < this_block && compressed != this_block) {
      // Dark images (shrunk > 8x: mostly runs) decode faster here, the rest
      // (noise: short repeats) in liblz4 with its wide copies.
      const bool ok = written != nullptr ? DecodeBlock<true>(bytes, place, done, written)
                                         : DecodeBlock<false>(bytes, place, 0, nullptr);
      if (!ok) return false;
    } else {
      if (compressed == this_block) {
        std::memcpy(place.data(), bytes.data(), this_block);
      } else if (LZ4_decompress_safe(reinterpret_cast<const char*>(bytes.data()),
                                     reinterpret_cast<char*>(place.data()),
                                     static_cast<int>(compressed), static_cast<int>(this_block)) !=
                 static_cast<int>(this_block)) {
        return false;
      }
      if (written != nullptr) AddRange(done, done + this_block, written);
    }
    in += compressed;
    done += this_block;
  }
  return in == chunk.size();
}

}  // namespace

bool Lz4DecodeChunk(std::span<const uint8_t> chunk, std::span<uint8_t> out) {
  return DecodeChunk(chunk, out, nullptr);
}

bool Lz4DecodeChunkOntoZeros(std::span<const uint8_t> chunk, std::span<uint8_t> out,
                             std::vector<ByteRange>* written) {
  MC_CHECK(written != nullptr) << "Lz4DecodeChunkOntoZeros needs a range list";
  written->clear();
  return DecodeChunk(chunk, out, written);
}

}  // namespace mc::h5
