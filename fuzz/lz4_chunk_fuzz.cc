// LZ4 image chunks of frames files (formats/hdf5/lz4_chunk.h): Lz4DecodeChunk
// with the output size its header names (capped), and the block decoder
// Lz4DecodeBlock alone with the size the first two bytes name. Both must
// return false on bad input, never read or write outside their spans.

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "formats/hdf5/lz4_chunk.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::span<const uint8_t> input(data, size);
  if (size >= 8) {
    uint64_t original = 0;
    for (int i = 0; i < 8; ++i) original = (original << 8) | data[i];
    std::vector<uint8_t> out(static_cast<size_t>(std::min<uint64_t>(original, 1 << 20)));
    mc::h5::Lz4DecodeChunk(input, out);
  }
  if (size >= 2) {
    std::vector<uint8_t> out(static_cast<size_t>(data[0]) << 8 | data[1]);
    mc::h5::Lz4DecodeBlock(input.subspan(2), out);
  }
  return 0;
}
