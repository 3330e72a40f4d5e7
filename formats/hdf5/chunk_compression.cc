#include "formats/hdf5/chunk_compression.h"

#include <zlib.h>

#include <cstring>

#include "core/util/error.h"

namespace mc::h5 {

uint32_t DeflateChunk(const void* data, size_t size, int level, std::vector<uint8_t>* out) {
  MC_CHECK(level >= 1 && level <= 9) << "deflate level " << level;
  uLongf bound = compressBound(static_cast<uLong>(size));
  out->resize(bound);
  uLongf compressed = bound;
  int result = compress2(out->data(), &compressed, static_cast<const Bytef*>(data),
                         static_cast<uLong>(size), level);
  MC_CHECK(result == Z_OK) << "zlib compress2 failed with " << result;
  if (compressed < size) {
    out->resize(compressed);
    return 0;
  }
  out->resize(size);
  std::memcpy(out->data(), data, size);
  return 1;
}

}  // namespace mc::h5
