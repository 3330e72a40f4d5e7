// LZ4 image chunks of frames files (formats/hdf5/lz4_chunk.h): Lz4DecodeChunk
// with the output size its header names (capped), and the block decoder
// Lz4DecodeBlock alone with the size the first two bytes name. Both must
// return false on bad input, never read or write outside their spans. The
// decoders onto zeros (Lz4DecodeBlockOntoZeros, Lz4DecodeChunkOntoZeros) must
// accept exactly what the plain ones accept, give the same bytes, and leave
// no non-zero byte outside the ranges they report.

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "formats/hdf5/lz4_chunk.h"

namespace {

void CheckOntoZeros(bool plain_ok, const std::vector<uint8_t>& plain, bool ok,
                    std::vector<uint8_t>* out, const std::vector<mc::h5::ByteRange>& written) {
  if (ok != plain_ok) __builtin_trap();
  if (!ok) return;
  if (*out != plain) __builtin_trap();
  size_t end = 0;
  for (const mc::h5::ByteRange& r : written) {
    if (r.begin < end || r.end <= r.begin || r.end > out->size()) __builtin_trap();
    std::fill(out->begin() + r.begin, out->begin() + r.end, 0);
    end = r.end;
  }
  if (std::any_of(out->begin(), out->end(), [](uint8_t b) { return b != 0; })) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::span<const uint8_t> input(data, size);
  if (size >= 8) {
    uint64_t original = 0;
    for (int i = 0; i < 8; ++i) original = (original << 8) | data[i];
    std::vector<uint8_t> out(static_cast<size_t>(std::min<uint64_t>(original, 1 << 20)));
    const bool plain_ok = mc::h5::Lz4DecodeChunk(input, out);
    std::vector<uint8_t> zeros(out.size(), 0);
    std::vector<mc::h5::ByteRange> written;
    const bool ok = mc::h5::Lz4DecodeChunkOntoZeros(input, zeros, &written);
    CheckOntoZeros(plain_ok, out, ok, &zeros, written);
  }
  if (size >= 2) {
    std::vector<uint8_t> out(static_cast<size_t>(data[0]) << 8 | data[1]);
    const bool plain_ok = mc::h5::Lz4DecodeBlock(input.subspan(2), out);
    std::vector<uint8_t> zeros(out.size(), 0);
    std::vector<mc::h5::ByteRange> written;
    const bool ok = mc::h5::Lz4DecodeBlockOntoZeros(input.subspan(2), zeros, &written);
    CheckOntoZeros(plain_ok, out, ok, &zeros, written);
  }
  return 0;
}
